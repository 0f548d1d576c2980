//! `mechanical.fixed` (Q): a fixed point (wall, housing).
//!
//! Hopsan MechanicFixedPosition: `v = 0`, so `F = c` (the reaction force is whatever the C-side
//! component pushes with); the position is the constant `x0`.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "mechanical.fixed",
    kind: ComponentKind::Q,
    description: "Fixed point: v = 0, F = c, x = x0 (Hopsan MechanicFixedPosition).",
    ports: &[PortSpec::power("P1", Domain::Mechanical, "the fixed port")],
    params: &[
        ParamSpec::real("x0", "m", 0.0, -1e30, 1e30, "position of the fixed point"),
        ParamSpec::real(
            "me",
            "kg",
            1.0,
            0.0,
            1e12,
            "equivalent mass reported to the C-side component",
        ),
    ],
    variables: &[VariableSpec::new(
        "f",
        "N",
        "reaction force, compressive positive",
    )],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Fixed {
        port: setup.mechanical("P1")?,
        x0: setup.real("x0")?,
        me: setup.real("me")?,
    }))
}

struct Fixed {
    port: MechanicalPort,
    x0: f64,
    me: f64,
}

impl Component for Fixed {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let n = &mut ctx.nodes[self.port];
        n.v = 0.0;
        n.x = self.x0;
        n.f = n.c;
        n.me = self.me;
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "f" => 0,
            _ => return None,
        }))
    }

    fn read_variable(&self, _id: VariableId, nodes: &NodesRef) -> f64 {
        nodes[self.port].f
    }
}
