//! `hydraulic.spool_valve` (Q): a 3-way spool valve, P → A (drive) and A → T (return).
//!
//! Opening areas (reference-hammer.md, control valve; DOMAIN.md §2 "spool valve areas"), `y`
//! the spool position (0 = fully return, `y_max` = fully drive):
//!
//! ```text
//! A_PA = f·π·d·max(0, y − ov_PA)            A_AT = f·π·d·max(0, (y_max − y) − ov_AT)
//! ```
//!
//! Each path is a sharp-edged orifice, `q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4)`. While a path
//! is covered its land leaks laminarly instead: concentric narrow annulus (Eq. 15),
//! `q = π·d·h³·Δp/(12·μ·l)`, `l = max(remaining overlap, l_min)`. Each path is solved against
//! its own two ports' `(c, Zc)` as Hopsan's valves do (HydraulicValve33/43: `qpa`, `qat` from
//! the TLM closed forms, then `qA = qPA − qAT`), by the one monotone solve of
//! `orifice_with_leakage_flow`; the port pressures follow from `p = c + Zc·q` with the summed
//! flows. Pressure floor: a port whose pressure would be negative gets `c = Zc = 0` and both
//! paths are solved again (Hopsan's cavitation handling).

use std::f64::consts::PI;

use percussim_core::network::*;
use percussim_core::physics::hydraulics::{orifice_with_leakage_flow, turbulent_coefficient};
use percussim_core::physics::sealing_gap::narrow_annulus_conductance;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: ComponentInfo = ComponentInfo {
    type_name: "hydraulic.spool_valve",
    kind: ComponentKind::Q,
    description: "3-way spool valve: A_PA = f·π·d·max(0, y − ov_PA), A_AT = f·π·d·max(0, y_max − y − ov_AT), \
                  sharp-edged paths; a covered land leaks laminarly (Eq. 15, length = remaining overlap ≥ \
                  l_min); each path solved against its ports' c, Zc (Hopsan valves), pressure floor \
                  (reference-hammer.md).",
    ports: &[
        PortSpec::power("P", Domain::Hydraulic, "supply (high pressure)"),
        PortSpec::power("A", Domain::Hydraulic, "service port (cavity)"),
        PortSpec::power("T", Domain::Hydraulic, "return (tank)"),
        PortSpec::signal_in("y", "spool position [m]: 0 = fully return … y_max = fully drive"),
    ],
    params: &[
        ParamSpec::real("d", "m", 25e-3, 1e-6, 10.0, "spool diameter"),
        ParamSpec::real("f", "-", 1.0, 0.0, 1.0, "fraction of the circumference cut by the edges"),
        ParamSpec::real("y_max", "m", 5e-3, 0.0, 10.0, "spool stroke"),
        ParamSpec::real("ov_PA", "m", 0.8e-3, 0.0, 10.0, "overlap of the P → A edge"),
        ParamSpec::real("ov_AT", "m", 0.8e-3, 0.0, 10.0, "overlap of the A → T edge"),
        ParamSpec::real("h", "m", 8e-6, 0.0, 1e-2, "radial clearance of the lands"),
        ParamSpec::real("mu", "Pa s", 0.04, 1e-6, 1e3, "dynamic viscosity"),
        ParamSpec::real("l_min", "m", 0.2e-3, 1e-9, 10.0, "shortest land length used in the leakage"),
        ParamSpec::real("Cq", "-", 0.65, 0.0, 1.0, "discharge coefficient"),
        ParamSpec::real("rho", "kg/m^3", 870.0, 1.0, 2e4, "oil density"),
        ParamSpec::real("p_cr", "Pa", 1e4, 1e-3, 1e7, "laminar-transition pressure of the orifice law"),
    ],
    variables: &[
        VariableSpec::new("q_PA", "m^3/s", "flow P → A"),
        VariableSpec::new("q_AT", "m^3/s", "flow A → T"),
        VariableSpec::new("A_PA", "m^2", "opening area P → A"),
        VariableSpec::new("A_AT", "m^2", "opening area A → T"),
        VariableSpec::new("y", "m", "spool position used"),
        VariableSpec::new("power_loss", "W", "dissipated power (pP − pA)·q_PA + (pA − pT)·q_AT"),
    ],
};

inventory::submit! { ComponentRegistration { info: &INFO, factory: create } }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let (d, f) = (setup.real("d")?, setup.real("f")?);
    Ok(Box::new(SpoolValve {
        p: setup.hydraulic("P")?,
        a: setup.hydraulic("A")?,
        t: setup.hydraulic("T")?,
        y_in: setup.signal_required("y")?,
        width: f * PI * d,
        d,
        y_max: setup.real("y_max")?,
        ov_pa: setup.real("ov_PA")?,
        ov_at: setup.real("ov_AT")?,
        h: setup.real("h")?,
        mu: setup.real("mu")?,
        l_min: setup.real("l_min")?,
        k: turbulent_coefficient(setup.real("Cq")?, 1.0, setup.real("rho")?),
        p_cr: setup.real("p_cr")?,
        y: 0.0,
        q_pa: 0.0,
        q_at: 0.0,
    }))
}

struct SpoolValve {
    p: HydraulicPort,
    a: HydraulicPort,
    t: HydraulicPort,
    y_in: SignalPort,
    /// f·π·d: area per opening.
    width: f64,
    d: f64,
    y_max: f64,
    ov_pa: f64,
    ov_at: f64,
    h: f64,
    mu: f64,
    l_min: f64,
    /// Cq·sqrt(2/ρ).
    k: f64,
    p_cr: f64,
    y: f64,
    q_pa: f64,
    q_at: f64,
}

impl SpoolValve {
    /// Area of an edge with opening `x` (negative: covered), and its land's leakage conductance.
    #[inline]
    fn path(&self, x: f64) -> (f64, f64) {
        if x > 0.0 {
            (self.width * x, 0.0)
        } else {
            (
                0.0,
                narrow_annulus_conductance(self.d, self.h, (-x).max(self.l_min), self.mu, 0.0),
            )
        }
    }
}

impl Component for SpoolValve {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let nodes = &mut *ctx.nodes;
        let y = nodes[self.y_in];
        self.y = if y.is_finite() { y } else { 0.0 };
        let (a_pa, kl_pa) = self.path(self.y - self.ov_pa);
        let (a_at, kl_at) = self.path(self.y_max - self.y - self.ov_at);
        let (ks_pa, ks_at, p_cr) = (self.k * a_pa, self.k * a_at, self.p_cr);
        let mut c = [nodes[self.p].c, nodes[self.a].c, nodes[self.t].c];
        let mut zc = [nodes[self.p].zc, nodes[self.a].zc, nodes[self.t].zc];
        let solve = |c: &[f64; 3], zc: &[f64; 3]| {
            let q_pa = orifice_with_leakage_flow(ks_pa, p_cr, kl_pa, c[0], zc[0], c[1], zc[1]);
            let q_at = orifice_with_leakage_flow(ks_at, p_cr, kl_at, c[1], zc[1], c[2], zc[2]);
            let q = [-q_pa, q_pa - q_at, q_at];
            (
                q_pa,
                q_at,
                q,
                [
                    c[0] + zc[0] * q[0],
                    c[1] + zc[1] * q[1],
                    c[2] + zc[2] * q[2],
                ],
            )
        };
        let (mut q_pa, mut q_at, mut q, mut p) = solve(&c, &zc);
        if p.iter().any(|&x| x < 0.0) {
            // Pressure floor: cavitating ports get c = Zc = 0, then both paths again.
            for k in 0..3 {
                if p[k] < 0.0 {
                    c[k] = 0.0;
                    zc[k] = 0.0;
                }
            }
            (q_pa, q_at, q, p) = solve(&c, &zc);
        }
        for (k, port) in [self.p, self.a, self.t].into_iter().enumerate() {
            let n = &mut nodes[port];
            n.q = q[k];
            n.p = p[k].max(0.0);
        }
        self.q_pa = q_pa;
        self.q_at = q_at;
    }

    fn variable(&self, index: usize, nodes: &Nodes) -> f64 {
        let (pp, pa, pt) = (nodes[self.p].p, nodes[self.a].p, nodes[self.t].p);
        match index {
            0 => self.q_pa,
            1 => self.q_at,
            2 => self.path(self.y - self.ov_pa).0,
            3 => self.path(self.y_max - self.y - self.ov_at).0,
            4 => self.y,
            _ => (pp - pa) * self.q_pa + (pa - pt) * self.q_at,
        }
    }
}
