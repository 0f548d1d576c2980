//! `mechanical.force_source` (C): an ideal force source.
//!
//! `c = F`, `Zc = 0` at its port (Hopsan MechanicForceTransformer), so the node force equals `F`
//! whatever the velocity; F is compressive positive, i.e. it pushes into the Q-side component. The
//! force is the parameter `F`, or the signal `F_in` when connected.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "mechanical.force_source",
    kind: ComponentKind::C,
    description: "Ideal force source: c = F, Zc = 0 (Hopsan MechanicForceTransformer); F pushes into the Q-side \
                  component.",
    ports: &[
        PortSpec::power("P1", Domain::Mechanical, "force port"),
        PortSpec::optional_signal_in("F_in", "force [N]; overrides `F` when connected"),
    ],
    params: &[ParamSpec::real("F", "N", 0.0, -1e12, 1e12, "force, compressive positive")],
    variables: &[
        VariableSpec::new("F", "N", "source force"),
        VariableSpec::new("power", "W", "power delivered into the network −F·v"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(ForceSource {
        port: setup.mechanical("P1")?,
        f_in: setup.signal("F_in")?,
        f: setup.real("F")?,
    }))
}

struct ForceSource {
    port: MechanicalPort,
    f_in: Option<SignalPort>,
    f: f64,
}

impl ForceSource {
    fn write(&mut self, nodes: &mut Nodes) {
        if let Some(s) = self.f_in {
            self.f = nodes[s];
        }
        let n = &mut nodes[self.port];
        n.c = self.f;
        n.zc = 0.0;
    }
}

impl Component for ForceSource {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.f);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.write(ctx.nodes);
        ctx.nodes[self.port].f = self.f;
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        self.write(ctx.nodes);
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "F" => 0,
            "power" => 1,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.f,
            // v is positive from the Q side into this component: the source delivers −F·v.
            _ => -self.f * nodes[self.port].v,
        }
    }
}
