//! `hydraulic.spool_valve` (Q): a 3-way spool valve, P → A (drive) and A → T (return).
//!
//! Opening areas (REF-200's control valve, book: theory/ref200.md#control-valve; book: theory/orifices-and-valves.md#spool-valve), `y`
//! the spool position (0 = fully return, `y_max` = fully drive):
//!
//! ```text
//! A_PA = f·π·d·max(0, y − ov_PA)            A_AT = f·π·d·max(0, (y_max − y) − ov_AT)
//! ```
//!
//! Each path is a sharp-edged orifice, `q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4)`. While a path
//! is covered its land leaks laminarly instead: concentric narrow annulus (Andersson (2022) Eq. 15; book: theory/sealing-gaps.md#concentric-narrow-annulus),
//! `q = π·d·h³·Δp/(12·μ·l)`, `l = max(remaining overlap, l_min)`.
//!
//! Both paths share port A, and REF-200's geometry has both open for `ov_PA < y < y_max − ov_AT`,
//! so they are solved together, exactly, rather than each against its own ports as Hopsan's
//! valves do (that is 1.5 % off the orifice law at mid-stroke). With `q1 = F1(Δp1)` (P → A),
//! `q2 = F2(Δp2)` (A → T) and the TLM port equations `pP = cP − ZP·q1`, `pA = cA + ZA·(q1 − q2)`,
//! `pT = cT + ZT·q2`, the unknowns `Δp1 = pP − pA`, `Δp2 = pA − pT` solve
//!
//! ```text
//! G1 = Δp1 − (cP − cA) + (ZP + ZA)·F1(Δp1) − ZA·F2(Δp2) = 0
//! G2 = Δp2 − (cA − cT) − ZA·F1(Δp1) + (ZA + ZT)·F2(Δp2) = 0
//! ```
//!
//! by damped Newton (the Jacobian's determinant is positive since F′ > 0), warm-started from the
//! linear extrapolation of the last two steps' pressure drops. Pressure floor: a port whose pressure would be negative gets `c = Zc = 0` and
//! the system is solved again (Hopsan's cavitation handling).

use std::f64::consts::PI;

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::{
    smooth_sqrt, smooth_sqrt_slope, turbulent_coefficient, WarmStart,
};
use percussim_core::physics::sealing_gap::narrow_annulus_conductance;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.spool_valve",
    kind: ComponentKind::Q,
    description: "3-way spool valve: A_PA = f·π·d·max(0, y − ov_PA), A_AT = f·π·d·max(0, y_max − y − ov_AT), \
                  sharp-edged paths; a covered land leaks laminarly (Eq. 15, length = remaining overlap ≥ \
                  l_min); both paths solved together against the c, Zc of P, A and T (damped 2D Newton), \
                  pressure floor (book: theory/orifices-and-valves.md#spool-valve).",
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

inventory::submit! { ComponentRegistration::new(&INFO, create) }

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
        warm_dp: [WarmStart::default(); 2],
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
    /// Warm starts of the pressure drops P → A and A → T, from the last two steps.
    warm_dp: [WarmStart; 2],
}

/// One path's flow law `F(Δp) = Ks·g(Δp) + Kl·Δp` and its slope.
#[derive(Clone, Copy)]
struct PathLaw {
    ks: f64,
    kl: f64,
    p_cr: f64,
}

impl PathLaw {
    #[inline]
    fn flow(&self, dp: f64) -> (f64, f64) {
        (
            self.ks * smooth_sqrt(dp, self.p_cr) + self.kl * dp,
            self.ks * smooth_sqrt_slope(dp, self.p_cr) + self.kl,
        )
    }
}

/// Solves the two coupled paths for `(Δp1, Δp2)` (module docs), from `start`.
#[inline]
fn solve_paths(f1: PathLaw, f2: PathLaw, c: &[f64; 3], zc: &[f64; 3], start: [f64; 2]) -> [f64; 2] {
    let (zp, za, zt) = (zc[0], zc[1], zc[2]);
    let (r1, r2) = (c[0] - c[1], c[1] - c[2]);
    let residual = |d: [f64; 2]| {
        let ((q1, s1), (q2, s2)) = (f1.flow(d[0]), f2.flow(d[1]));
        let g = [
            d[0] - r1 + (zp + za) * q1 - za * q2,
            d[1] - r2 - za * q1 + (za + zt) * q2,
        ];
        (g, s1, s2)
    };
    let scale = r1.abs() + r2.abs() + f1.p_cr;
    let mut d = start;
    let (mut g, mut s1, mut s2) = residual(d);
    for _ in 0..60 {
        let norm = g[0].abs().max(g[1].abs());
        if norm <= 1e-12 * scale {
            break;
        }
        let j11 = 1.0 + (zp + za) * s1;
        let j12 = -za * s2;
        let j21 = -za * s1;
        let j22 = 1.0 + (za + zt) * s2;
        let det = j11 * j22 - j12 * j21;
        let step = [
            (g[0] * j22 - g[1] * j12) / det,
            (j11 * g[1] - j21 * g[0]) / det,
        ];
        // Damped: halve the step until the residual decreases.
        let mut lambda = 1.0;
        loop {
            let trial = [d[0] - lambda * step[0], d[1] - lambda * step[1]];
            let (gt, t1, t2) = residual(trial);
            if gt[0].abs().max(gt[1].abs()) < norm || lambda < 1e-6 {
                d = trial;
                (g, s1, s2) = (gt, t1, t2);
                break;
            }
            lambda *= 0.5;
        }
    }
    d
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
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.y);
        state.f64(&mut self.q_pa);
        state.f64(&mut self.q_at);
        self.warm_dp[0].checkpoint(state);
        self.warm_dp[1].checkpoint(state);
        Ok(())
    }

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
        let f1 = PathLaw {
            ks: self.k * a_pa,
            kl: kl_pa,
            p_cr: self.p_cr,
        };
        let f2 = PathLaw {
            ks: self.k * a_at,
            kl: kl_at,
            p_cr: self.p_cr,
        };
        let mut c = [nodes[self.p].c, nodes[self.a].c, nodes[self.t].c];
        let mut zc = [nodes[self.p].zc, nodes[self.a].zc, nodes[self.t].zc];
        if !(c.iter().chain(&zc).all(|v| v.is_finite())) {
            // Let a non-finite state reach the nodes, where the scheduler's check reports it.
            for port in [self.p, self.a, self.t] {
                nodes[port].p = f64::NAN;
            }
            return;
        }
        let solve = |c: &[f64; 3], zc: &[f64; 3], start: [f64; 2]| {
            let dp = solve_paths(f1, f2, c, zc, start);
            let (q_pa, q_at) = (f1.flow(dp[0]).0, f2.flow(dp[1]).0);
            let q = [-q_pa, q_pa - q_at, q_at];
            let p = [
                c[0] + zc[0] * q[0],
                c[1] + zc[1] * q[1],
                c[2] + zc[2] * q[2],
            ];
            (dp, q_pa, q_at, q, p)
        };
        let start = [self.warm_dp[0].guess(), self.warm_dp[1].guess()];
        let (mut dp, mut q_pa, mut q_at, mut q, mut p) = solve(&c, &zc, start);
        if p.iter().any(|&x| x < 0.0) {
            // Pressure floor: cavitating ports get c = Zc = 0, then both paths again.
            for k in 0..3 {
                if p[k] < 0.0 {
                    c[k] = 0.0;
                    zc[k] = 0.0;
                }
            }
            (dp, q_pa, q_at, q, p) = solve(&c, &zc, dp);
        }
        self.warm_dp[0].push(dp[0]);
        self.warm_dp[1].push(dp[1]);
        for (k, port) in [self.p, self.a, self.t].into_iter().enumerate() {
            let n = &mut nodes[port];
            n.q = q[k];
            n.p = p[k].max(0.0);
        }
        self.q_pa = q_pa;
        self.q_at = q_at;
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q_PA" => 0,
            "q_AT" => 1,
            "A_PA" => 2,
            "A_AT" => 3,
            "y" => 4,
            "power_loss" => 5,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (pp, pa, pt) = (nodes[self.p].p, nodes[self.a].p, nodes[self.t].p);
        match id.0 {
            0 => self.q_pa,
            1 => self.q_at,
            2 => self.path(self.y - self.ov_pa).0,
            3 => self.path(self.y_max - self.y - self.ov_at).0,
            4 => self.y,
            _ => (pp - pa) * self.q_pa + (pa - pt) * self.q_at,
        }
    }
}
