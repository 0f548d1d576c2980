//! `hydraulic.tank` (C): a constant-pressure reservoir with any number of ports.
//!
//! `c = p`, `Zc = 0` at every port (Hopsan HydraulicTankC), so each port's pressure equals the
//! tank pressure whatever the flow.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.tank",
    kind: ComponentKind::C,
    description:
        "Constant-pressure tank, any number of ports: c = p, Zc = 0 (Hopsan HydraulicTankC).",
    ports: &[PortSpec::multi_power(
        "P1",
        Domain::Hydraulic,
        "ports (multiport: connect any number)",
    )],
    params: &[ParamSpec::real("p", "Pa", 1e5, 0.0, 1e10, "tank pressure")],
    variables: &[
        VariableSpec::new("p", "Pa", "tank pressure"),
        VariableSpec::new("q_in", "m^3/s", "net flow into the tank"),
        VariableSpec::new(
            "power",
            "W",
            "hydraulic power delivered into the network, −p·q_in",
        ),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Tank {
        ports: setup.hydraulic_multi("P1")?,
        p: setup.real("p")?,
    }))
}

struct Tank {
    ports: Vec<HydraulicPort>,
    p: f64,
}

impl Component for Tank {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.p);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        for &port in &self.ports {
            let n = &mut ctx.nodes[port];
            n.c = self.p;
            n.zc = 0.0;
            n.p = self.p;
            n.q = 0.0;
        }
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        for &port in &self.ports {
            let n = &mut ctx.nodes[port];
            n.c = self.p;
            n.zc = 0.0;
        }
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,
            "q_in" => 1,
            "power" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let q_in: f64 = self.ports.iter().map(|&p| nodes[p].q).sum();
        match id.0 {
            0 => self.p,
            1 => q_in,
            _ => -self.p * q_in,
        }
    }
}
