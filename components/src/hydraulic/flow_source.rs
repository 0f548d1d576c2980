//! `hydraulic.flow_source` (Q): an ideal flow source.
//!
//! Writes the flow `q` into its node (positive into the C-type component on the node,
//! book: theory/tlm.md#sign-convention; Hopsan HydraulicFlowSourceQ) and the pressure from the TLM relation `p = c + Zc·q`.
//! The flow is the parameter `q`, or the signal `q_in` when connected. Pressure floor: a flow
//! drawn out of the node (`q < 0`) is reduced so that `p` does not fall below 0 Pa
//! (`q = −c/Zc`, the source cavitates); the pressure is clamped at 0 Pa in any case.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.flow_source",
    kind: ComponentKind::Q,
    description: "Ideal flow source: writes q into the node (positive into the connected C-type \
                  component) and p = c + Zc·q; a drawn flow is reduced so that p ≥ 0 (Hopsan \
                  HydraulicFlowSourceQ).",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "flow port"),
        PortSpec::optional_signal_in("q_in", "flow [m^3/s]; overrides `q` when connected"),
    ],
    params: &[ParamSpec::real(
        "q",
        "m^3/s",
        0.0,
        -1e3,
        1e3,
        "delivered flow (negative: drawn)",
    )],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow delivered into the network"),
        VariableSpec::new("p", "Pa", "pressure at the port"),
        VariableSpec::new("power", "W", "hydraulic power delivered p·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(FlowSource {
        port: setup.hydraulic("P1")?,
        q_in: setup.signal("q_in")?,
        q: setup.real("q")?,
    }))
}

struct FlowSource {
    port: HydraulicPort,
    q_in: Option<SignalPort>,
    q: f64,
}

impl Component for FlowSource {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.q);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let q_set = match self.q_in {
            Some(s) => ctx.nodes[s],
            None => self.q,
        };
        let n = &mut ctx.nodes[self.port];
        let mut q = q_set;
        let mut p = n.c + n.zc * q;
        if p < 0.0 {
            // Pressure floor: the source can draw no more than brings p to 0.
            if n.zc > 0.0 {
                q = (-n.c / n.zc).clamp(q.min(0.0), 0.0);
            }
            p = (n.c + n.zc * q).max(0.0);
        }
        n.q = q;
        n.p = p;
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "p" => 1,
            "power" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let n = nodes[self.port];
        match id.0 {
            0 => n.q,
            1 => n.p,
            _ => n.p * n.q,
        }
    }
}
