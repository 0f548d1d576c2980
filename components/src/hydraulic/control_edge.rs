//! `hydraulic.control_edge` (Q): a sharp-edged control port between two parts sliding in each
//! other (piston and liner), with the sealing-gap leakage of its land always in parallel.
//!
//! The moving part's position is the signal `x`. With `direction = +1` the edge opens for
//! `x > x_open`, with `−1` for `x < x_open` (book: theory/orifices-and-valves.md#control-edges):
//!
//! ```text
//! A = min(A_max, f·π·d·max(0, direction·(x − x_open)))           sharp edge
//! Kl = π·d·h³/(12·μ·l)·(1 + 1.5·(e/h)²),  l = max(direction·(x_open − x), l_min)
//!                                                                  Andersson (2022) Eq. 15 × Eq. 14
//! q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4) + Kl·Δp
//! ```
//!
//! (REF-200: `A_BC = min(A_sig_max, π·d_edge·max(0, x − x_sw))`, land `max(x_sw − x, l_min)`.)
//! `h`, `e` are parameters or the optional signals `h_in`, `e_in` (from the structure's gap fitting,
//! Andersson (2022) Section 3.3.1; book: theory/gap-fitting.md); `e` is limited to `[0, h]`. The parallel law is solved against the TLM ports
//! in one monotone Newton solve (`orifice_with_leakage_flow`), with the pressure floor.

use std::f64::consts::PI;

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::{
    orifice_with_leakage_flow_from, solve_two_port, turbulent_coefficient, WarmStart,
};
use percussim_core::physics::sealing_gap::narrow_annulus_conductance;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.control_edge",
    kind: ComponentKind::Q,
    description: "Control edge: A = min(A_max, f·π·d·max(0, dir·(x − x_open))) sharp-edged, in parallel \
                  with the land leakage π·d·h³/(12μl)·(1 + 1.5(e/h)²), l = max(dir·(x_open − x), l_min) \
                  (Andersson (2022) Eq. 15 × 14; book: theory/orifices-and-valves.md#control-edges); one monotone Newton solve against TLM, pressure floor.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "port 1 (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "port 2"),
        PortSpec::signal_in("x", "position of the moving part [m]"),
        PortSpec::optional_signal_in("h_in", "radial clearance [m]; overrides `h`"),
        PortSpec::optional_signal_in("e_in", "eccentricity [m]; overrides `e`"),
    ],
    params: &[
        ParamSpec::real("x_open", "m", 0.0, -1e3, 1e3, "position at which the edge opens"),
        ParamSpec::real("direction", "-", 1.0, -1.0, 1.0, "+1: opens for x > x_open; −1: opens for x < x_open"),
        ParamSpec::real("d", "m", 68.4e-3, 1e-6, 10.0, "edge diameter"),
        ParamSpec::real("f", "-", 1.0, 0.0, 1.0, "fraction of the circumference cut by the edge"),
        ParamSpec::real("A_max", "m^2", 1.0, 0.0, 1.0, "largest port area"),
        ParamSpec::real("h", "m", 20e-6, 0.0, 1e-2, "radial clearance of the land"),
        ParamSpec::real("e", "m", 0.0, 0.0, 1e-2, "eccentricity (limited to h)"),
        ParamSpec::real("l_min", "m", 1e-3, 1e-9, 10.0, "shortest land length used in the leakage"),
        ParamSpec::real("mu", "Pa s", 0.04, 1e-6, 1e3, "dynamic viscosity"),
        ParamSpec::real("Cq", "-", 0.65, 0.0, 1.0, "discharge coefficient"),
        ParamSpec::real("rho", "kg/m^3", 870.0, 1.0, 2e4, "oil density"),
        ParamSpec::real("p_cr", "Pa", 1e4, 1e-3, 1e7, "laminar-transition pressure of the orifice law"),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2 (edge + leakage)"),
        VariableSpec::new("q_leak", "m^3/s", "leakage part Kl·(p1 − p2)"),
        VariableSpec::new("A", "m^2", "open port area"),
        VariableSpec::new("l_gap", "m", "land length used in the leakage"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let direction = setup.real("direction")?;
    if direction == 0.0 {
        return Err("`direction` must be +1 or −1".into());
    }
    Ok(Box::new(ControlEdge {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        x_in: setup.signal_required("x")?,
        h_in: setup.signal("h_in")?,
        e_in: setup.signal("e_in")?,
        x_open: setup.real("x_open")?,
        dir: direction.signum(),
        d: setup.real("d")?,
        width: setup.real("f")? * PI * setup.real("d")?,
        a_max: setup.real("A_max")?,
        h: setup.real("h")?,
        e: setup.real("e")?,
        l_min: setup.real("l_min")?,
        mu: setup.real("mu")?,
        k: turbulent_coefficient(setup.real("Cq")?, 1.0, setup.real("rho")?),
        p_cr: setup.real("p_cr")?,
        area: 0.0,
        kl: 0.0,
        l_gap: 0.0,
        warm_q: WarmStart::default(),
        warm_dp: WarmStart::default(),
    }))
}

struct ControlEdge {
    p1: HydraulicPort,
    p2: HydraulicPort,
    x_in: SignalPort,
    h_in: Option<SignalPort>,
    e_in: Option<SignalPort>,
    x_open: f64,
    dir: f64,
    d: f64,
    /// f·π·d.
    width: f64,
    a_max: f64,
    h: f64,
    e: f64,
    l_min: f64,
    mu: f64,
    /// Cq·sqrt(2/ρ).
    k: f64,
    p_cr: f64,
    area: f64,
    kl: f64,
    l_gap: f64,
    /// Warm starts of the flow and the pressure drop, from the last two steps.
    warm_q: WarmStart,
    warm_dp: WarmStart,
}

impl Component for ControlEdge {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.h);
        state.f64(&mut self.e);
        state.f64(&mut self.area);
        state.f64(&mut self.kl);
        state.f64(&mut self.l_gap);
        self.warm_q.checkpoint(state);
        self.warm_dp.checkpoint(state);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let x = ctx.nodes[self.x_in];
        if let Some(s) = self.h_in {
            self.h = ctx.nodes[s].max(0.0);
        }
        if let Some(s) = self.e_in {
            self.e = ctx.nodes[s].abs();
        }
        let opening = self.dir * (x - self.x_open);
        self.area = (self.width * opening.max(0.0)).min(self.a_max);
        self.l_gap = (-opening).max(self.l_min);
        self.kl = if self.h > 0.0 {
            // Andersson (2022) Eq. 15 × Eq. 14
            narrow_annulus_conductance(self.d, self.h, self.l_gap, self.mu, self.e.min(self.h))
        } else {
            0.0
        };
        let (ks, kl, p_cr) = (self.k * self.area, self.kl, self.p_cr);
        let (q_guess, dp_guess) = (self.warm_q.guess(), self.warm_dp.guess());
        let q = solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            orifice_with_leakage_flow_from(ks, p_cr, kl, [c1, zc1, c2, zc2], q_guess, dp_guess)
        });
        self.warm_q.push(q);
        self.warm_dp
            .push(ctx.nodes[self.p1].p - ctx.nodes[self.p2].p);
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "q_leak" => 1,
            "A" => 2,
            "l_gap" => 3,
            "dp" => 4,
            "power_loss" => 5,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        let dp = n1.p - n2.p;
        match id.0 {
            0 => n2.q,
            1 => self.kl * dp,
            2 => self.area,
            3 => self.l_gap,
            4 => dp,
            _ => dp * n2.q,
        }
    }
}
