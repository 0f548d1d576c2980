//! `mechanical.interface_c` (C): a TLM interface of an exported model — the end of a mechanical
//! transmission line that lies outside the model (book: fmi.md#tlm-interfaces).
//!
//! Hopsan's MechanicInterfaceC: the component computes nothing. Its host (an FMU's importer,
//! through `[fmu] tlm` or `[fmu] effort_flow`) writes the wave variable `c` and the characteristic
//! impedance `Zc` of the outside line into the node before each communication step; the Q-type
//! component on the other side answers with `F = c + Zc·v`, the velocity `v` and the position
//! `x`, which the host reads back. `v` is positive out of the model into the interface, `F`
//! compressive. In a plain `percussim run` the node keeps `c0` and `Zc0`: a force `c0` behind
//! the damper `Zc0`.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// The component type's name.
pub const TYPE_NAME: &str = "mechanical.interface_c";

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: TYPE_NAME,
    kind: ComponentKind::C,
    description: "TLM interface (Hopsan MechanicInterfaceC): c and Zc set from outside the \
                  model (an FMU's TLM port), c0 and Zc0 until then (book: fmi.md#tlm-interfaces).",
    ports: &[PortSpec::power(
        "P1",
        Domain::Mechanical,
        "the interface (v positive out of the model)",
    )],
    params: &[
        ParamSpec::real(
            "c0",
            "N",
            0.0,
            -1e12,
            1e12,
            "start wave variable (the start force at rest)",
        ),
        ParamSpec::real(
            "Zc0",
            "N s/m",
            0.0,
            0.0,
            1e15,
            "start characteristic impedance",
        ),
    ],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(InterfaceC {
        port: setup.mechanical("P1")?,
        c0: setup.real("c0")?,
        zc0: setup.real("Zc0")?,
    }))
}

struct InterfaceC {
    port: MechanicalPort,
    c0: f64,
    zc0: f64,
}

impl Component for InterfaceC {
    /// `c` and `Zc` live in the node, which the network's checkpoint keeps.
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let n = &mut ctx.nodes[self.port];
        n.c = self.c0;
        n.zc = self.zc0;
        n.f = self.c0;
        Ok(())
    }

    /// Leaves `c` and `Zc` as the host wrote them.
    fn step(&mut self, _ctx: &mut StepContext<'_>) {}
}
