//! `hydraulic.interface_c` (C): a TLM interface of an exported model — the end of a transmission
//! line that lies outside the model (book: fmi.md#tlm-interfaces).
//!
//! Hopsan's HydraulicInterfaceC: the component itself computes nothing. Its host (an FMU's
//! importer, through `[fmu] tlm` or `[fmu] effort_flow`) writes the wave variable `c` and the
//! characteristic impedance `Zc` of the outside line into the node before each communication
//! step; the Q-type component on the other side of the node answers with `p = c + Zc·q` and the
//! flow `q`, which the host reads back. `q` is positive out of the model into the interface. In a
//! plain `percussim run` the node keeps `c0` and `Zc0`: a pressure source `c0` behind the
//! impedance `Zc0`.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// The component type's name.
pub const TYPE_NAME: &str = "hydraulic.interface_c";

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: TYPE_NAME,
    kind: ComponentKind::C,
    description: "TLM interface (Hopsan HydraulicInterfaceC): c and Zc set from outside the \
                  model (an FMU's TLM port), c0 and Zc0 until then (book: fmi.md#tlm-interfaces).",
    ports: &[PortSpec::power(
        "P1",
        Domain::Hydraulic,
        "the interface (q positive out of the model)",
    )],
    params: &[
        ParamSpec::real(
            "c0",
            "Pa",
            1e5,
            -1e10,
            1e10,
            "start wave variable (the start pressure at zero flow)",
        ),
        ParamSpec::real(
            "Zc0",
            "Pa s/m^3",
            0.0,
            0.0,
            1e20,
            "start characteristic impedance",
        ),
    ],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(InterfaceC {
        port: setup.hydraulic("P1")?,
        c0: setup.real("c0")?,
        zc0: setup.real("Zc0")?,
    }))
}

struct InterfaceC {
    port: HydraulicPort,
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
        n.p = self.c0;
        Ok(())
    }

    /// Leaves `c` and `Zc` as the host wrote them.
    fn step(&mut self, _ctx: &mut StepContext<'_>) {}
}
