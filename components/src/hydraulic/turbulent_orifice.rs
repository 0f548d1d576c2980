//! `hydraulic.turbulent_orifice` (Q): a sharp-edged orifice.
//!
//! `q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4)` (book: theory/orifices-and-valves.md#laminar-region; turbulent for |Δp| ≫ p_cr,
//! laminar near zero), solved against the TLM port equations in closed form in its turbulent and
//! laminar regions and by Newton, warm-started by extrapolation, between them
//! (book: theory/orifices-and-valves.md#solving-the-smooth-law), with the pressure floor.
//!
//! Hopsan parity: Hopsan's `HydraulicTurbulentOrifice` has the plain square root and no laminar
//! region; for `p_cr ≪ Δp` (e.g. `p_cr = 1e-3 Pa` and Δp ≥ 10 Pa) this is its law and its closed
//! form to round-off.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::{
    solve_two_port, turbulent_coefficient, turbulent_flow, WarmStart,
};
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.turbulent_orifice",
    kind: ComponentKind::Q,
    description:
        "Sharp-edged orifice q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4), closed-form TLM solution \
                  in the turbulent and laminar regions, Newton between \
                  (book: theory/orifices-and-valves.md#solving-the-smooth-law), pressure floor at 0 Pa.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "inlet (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "outlet"),
    ],
    params: &[
        ParamSpec::real("A", "m^2", 1e-5, 0.0, 1.0, "opening area"),
        ParamSpec::real("Cq", "-", 0.65, 0.0, 1.0, "discharge coefficient"),
        ParamSpec::real("rho", "kg/m^3", 870.0, 1.0, 2e4, "oil density"),
        ParamSpec::real("p_cr", "Pa", 1e4, 1e-3, 1e7, "laminar-transition pressure"),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(TurbulentOrifice {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        ks: turbulent_coefficient(setup.real("Cq")?, setup.real("A")?, setup.real("rho")?),
        p_cr: setup.real("p_cr")?,
        warm_start: WarmStart::default(),
    }))
}

struct TurbulentOrifice {
    p1: HydraulicPort,
    p2: HydraulicPort,
    ks: f64,
    p_cr: f64,
    /// The Newton solve's warm start, from the last two steps' flows.
    warm_start: WarmStart,
}

impl Component for TurbulentOrifice {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.warm_start.checkpoint(state);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let (ks, p_cr, guess) = (self.ks, self.p_cr, self.warm_start.guess());
        let q = solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            turbulent_flow(ks, p_cr, c1, zc1, c2, zc2, guess)
        });
        self.warm_start.push(q);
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
