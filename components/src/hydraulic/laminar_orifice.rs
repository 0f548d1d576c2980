//! `hydraulic.laminar_orifice` (Q): a linear (laminar) restriction.
//!
//! `q = Kc·Δp`, solved in closed form against the TLM ports (book: theory/orifices-and-valves.md#laminar-orifice; Hopsan
//! HydraulicLaminarOrifice): `q = Kc·(c1 − c2)/(1 + Kc·(Zc1 + Zc2))`, with the pressure floor.
//! `Kc` is the parameter, or the signal `Kc_in` (clamped ≥ 0) when connected.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::{laminar_flow, solve_two_port};
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.laminar_orifice",
    kind: ComponentKind::Q,
    description: "Laminar restriction q = Kc·Δp, TLM closed form q = Kc(c1−c2)/(1+Kc(Zc1+Zc2)) \
                  (Hopsan HydraulicLaminarOrifice; book: theory/orifices-and-valves.md#laminar-orifice), pressure floor at 0 Pa.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "inlet (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "outlet"),
        PortSpec::optional_signal_in(
            "Kc_in",
            "flow-pressure coefficient [m^3/(s Pa)]; overrides `Kc`",
        ),
    ],
    params: &[ParamSpec::real(
        "Kc",
        "m^3/(s Pa)",
        1e-11,
        0.0,
        1.0,
        "flow-pressure coefficient",
    )],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(LaminarOrifice {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        kc_in: setup.signal("Kc_in")?,
        kc: setup.real("Kc")?,
    }))
}

struct LaminarOrifice {
    p1: HydraulicPort,
    p2: HydraulicPort,
    kc_in: Option<SignalPort>,
    kc: f64,
}

impl Component for LaminarOrifice {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.kc);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let kc = match self.kc_in {
            Some(s) => ctx.nodes[s].max(0.0),
            None => self.kc,
        };
        solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            laminar_flow(kc, c1, zc1, c2, zc2)
        });
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "dp" => 1,
            "power_loss" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        match id.0 {
            0 => n2.q,
            1 => n1.p - n2.p,
            _ => (n1.p - n2.p) * n2.q,
        }
    }
}
