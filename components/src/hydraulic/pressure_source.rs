//! `hydraulic.pressure_source` (C): an ideal pressure source.
//!
//! `c = p`, `Zc = 0` at its port (Hopsan's HydraulicPressureSourceC), so the node pressure equals
//! the source pressure whatever the flow. The pressure is the parameter `p` (drivable, and so
//! tunable in an exported FMU), or the signal `p_in` when connected.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.pressure_source",
    kind: ComponentKind::C,
    description: "Ideal pressure source: c = p, Zc = 0 (Hopsan HydraulicPressureSourceC).",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "pressure port"),
        PortSpec::optional_signal_in("p_in", "pressure [Pa]; overrides `p` when connected"),
    ],
    params: &[ParamSpec::real("p", "Pa", 1e5, 0.0, 1e10, "source pressure").drivable()],
    variables: &[
        VariableSpec::new("p", "Pa", "source pressure"),
        VariableSpec::new(
            "q",
            "m^3/s",
            "flow delivered by the source into the network",
        ),
        VariableSpec::new(
            "power",
            "W",
            "hydraulic power delivered into the network p·q",
        ),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(PressureSource {
        port: setup.hydraulic("P1")?,
        p_in: setup.signal("p_in")?,
        p_param: setup.driven("p")?,
        p: 0.0,
    }))
}

struct PressureSource {
    port: HydraulicPort,
    p_in: Option<SignalPort>,
    p_param: DrivenParam,
    /// The pressure of the current step.
    p: f64,
}

impl PressureSource {
    /// Writes `c = p`, `Zc = 0` for the pressure `self.p` of this step.
    fn write(&mut self, nodes: &mut Nodes) {
        let n = &mut nodes[self.port];
        n.c = self.p;
        n.zc = 0.0;
    }
}

impl Component for PressureSource {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.p);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.p = match self.p_in {
            Some(s) => ctx.nodes[s],
            None => self.p_param.initial(&ctx.nodes.as_ref())?,
        };
        self.write(ctx.nodes);
        ctx.nodes[self.port].p = self.p;
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        self.p = match self.p_in {
            Some(s) => ctx.nodes[s],
            None => self.p_param.get(ctx),
        };
        self.write(ctx.nodes);
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,
            "q" => 1,
            "power" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        // q is positive from the Q-side into this C-side component: the source delivers −q.
        let n = &nodes[self.port];
        match id.0 {
            0 => self.p,
            1 => -n.q,
            _ => -n.p * n.q,
        }
    }
}
