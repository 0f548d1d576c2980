//! `hydraulic.variable_orifice` (Q): a sharp-edged orifice whose area is a signal.
//!
//! As `hydraulic.turbulent_orifice`, `q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4)`
//! (book: theory/orifices-and-valves.md#laminar-region), with the area `A = max(0, A_in)` read every step from the signal
//! `A_in` [m²] (the parameter `A` when unconnected); solved against the TLM ports in closed
//! form refined by Newton (book: theory/orifices-and-valves.md#turbulent-orifice), with the pressure floor. `A = 0` closes it exactly
//! (`q = 0`, `p = c` on both sides).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::{
    solve_two_port, turbulent_coefficient, turbulent_flow, WarmStart,
};
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.variable_orifice",
    kind: ComponentKind::Q,
    description: "Sharp-edged orifice with area from the signal A_in (clamped ≥ 0): \
                  q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4), TLM closed form + Newton, pressure floor.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "inlet (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "outlet"),
        PortSpec::optional_signal_in("A_in", "opening area [m^2]; the parameter `A` when unconnected"),
    ],
    params: &[
        ParamSpec::real("A", "m^2", 0.0, 0.0, 1.0, "opening area when A_in is not connected"),
        ParamSpec::real("Cq", "-", 0.65, 0.0, 1.0, "discharge coefficient"),
        ParamSpec::real("rho", "kg/m^3", 870.0, 1.0, 2e4, "oil density"),
        ParamSpec::real("p_cr", "Pa", 1e4, 1e-3, 1e7, "laminar-transition pressure"),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("A", "m^2", "opening area used"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(VariableOrifice {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        a_in: setup.signal("A_in")?,
        area: setup.real("A")?,
        k: turbulent_coefficient(setup.real("Cq")?, 1.0, setup.real("rho")?),
        p_cr: setup.real("p_cr")?,
        warm_start: WarmStart::default(),
    }))
}

struct VariableOrifice {
    p1: HydraulicPort,
    p2: HydraulicPort,
    a_in: Option<SignalPort>,
    area: f64,
    /// Cq·sqrt(2/ρ): Ks per unit area.
    k: f64,
    p_cr: f64,
    /// The Newton solve's warm start, from the last two steps' flows.
    warm_start: WarmStart,
}

impl Component for VariableOrifice {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.area);
        self.warm_start.checkpoint(state);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        if let Some(s) = self.a_in {
            // max() also maps NaN to 0.
            self.area = ctx.nodes[s].max(0.0);
        }
        let (ks, p_cr, guess) = (self.k * self.area, self.p_cr, self.warm_start.guess());
        let q = solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            turbulent_flow(ks, p_cr, c1, zc1, c2, zc2, guess)
        });
        self.warm_start.push(q);
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "dp" => 1,
            "A" => 2,
            "power_loss" => 3,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        match id.0 {
            0 => n2.q,
            1 => n1.p - n2.p,
            2 => self.area,
            _ => (n1.p - n2.p) * n2.q,
        }
    }
}
