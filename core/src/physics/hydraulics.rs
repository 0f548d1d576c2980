//! Orifice flow laws solved against TLM boundary conditions, and the pressure floor.
//!
//! A Q-type two-port sees `p1 = c1 + Zc1·q1`, `p2 = c2 + Zc2·q2` with `q2 = q`, `q1 = −q` for a flow
//! `q` through the component from port 1 to port 2 (book: theory/tlm.md#sign-convention).

use crate::network::{HydraulicPort, Nodes};

/// `sqrt(2/ρ)·Cq·A`: the turbulent flow coefficient `Ks` of a sharp-edged orifice
/// (`q = Ks·sqrt(Δp)`, book: theory/orifices-and-valves.md#turbulent-orifice).
#[inline]
pub fn turbulent_coefficient(cq: f64, area: f64, rho: f64) -> f64 {
    cq * area * (2.0 / rho).sqrt()
}

/// The smooth orifice law of REF-200 (book: theory/orifices-and-valves.md#laminar-region): `g(Δp) = Δp/(Δp²+p_cr²)^(1/4)`, so that
/// `q = Ks·g(Δp)` is turbulent (`Ks·sqrt|Δp|`) for `|Δp| ≫ p_cr` and laminar near zero.
#[inline]
pub fn smooth_sqrt(dp: f64, p_cr: f64) -> f64 {
    dp / (dp * dp + p_cr * p_cr).sqrt().sqrt()
}

#[inline]
fn smooth_sqrt_derivative(dp: f64, p_cr: f64) -> f64 {
    // d/dx [x (x²+a²)^(-1/4)] = (x²/2 + a²)/(x²+a²)^(5/4)
    let s = dp * dp + p_cr * p_cr;
    (0.5 * dp * dp + p_cr * p_cr) / (s * s.sqrt().sqrt())
}

/// Flow from port 1 to port 2 of a sharp-edged orifice with flow coefficient `ks`
/// (`q = Ks·Δp/(Δp²+p_cr²)^(1/4)`) between TLM ports `(c1, Zc1)` and `(c2, Zc2)`
/// (book: theory/orifices-and-valves.md#solving-the-smooth-law).
///
/// With `Δp = Δc − Zs·q`, `Zs = Zc1+Zc2`, write `u = sqrt(Δp)`. The plain square-root law has the
/// closed-form root `u_t = Δc/(sqrt(Δc + (Ks·Zs)²/4) + Ks·Zs/2)`, `q_t = Ks·u_t` (Hopsan's turbulent
/// orifice). Where `ε = p_cr²/(4·u_t⁴) ≤ 2.5e-9` (Δp ≥ 1e4·p_cr) the smooth law is `sqrt` times
/// `1 − ε + O(ε²)`, and the root is that closed form with its first-order correction,
/// `q = Ks·(u_t − p_cr²/(2·u_t²·(2·u_t + Ks·Zs)))`, exact to round-off (the neglected terms are of
/// order ε² ≤ 1e-17).
///
/// Deep in the laminar region, where `Δp ≤ 1e-4·p_cr`, the law is `Kl·Δp·(1 − Δp²/(4·p_cr²))` to
/// round-off (`Kl = Ks/sqrt(p_cr)`), and the root is the laminar closed form
/// `x_l = Δc/(1 + Kl·Zs)`, `q = Kl·x_l` with its first-order correction
/// `q = Kl·x_l·(1 − x_l²/(4·p_cr²·(1 + Kl·Zs)))`.
///
/// Between the two it solves by Newton. The residual `f(q) = q − Ks·g(Δc − Zs·q)` is
/// convex and increasing in `q` (g is concave for Δp > 0), so Newton converges monotonically from
/// any point above the root and lands above it from any point below. Without a warm start it
/// starts from the smaller of two upper bounds: `q_t` (`g ≤ sqrt`) and the laminar closed form
/// `q = Kl·Δc/(1 + Kl·Zs)`, `Kl = Ks/sqrt(p_cr)` (`g ≤ Δp/sqrt(p_cr)`). `guess` (the previous
/// step's flow) warm-starts the iteration when it lies in `(0, Δc/Zs)`. It stops when the
/// remaining error, estimated from the step and a bound of the law's curvature, is below 1e-15
/// relative.
#[inline]
pub fn turbulent_flow(ks: f64, p_cr: f64, c1: f64, zc1: f64, c2: f64, zc2: f64, guess: f64) -> f64 {
    let dc = c1 - c2;
    if !dc.is_finite() || !zc1.is_finite() || !zc2.is_finite() {
        // Let a non-finite state reach the node, where the scheduler's check reports it.
        return f64::NAN;
    }
    if ks <= 0.0 || dc == 0.0 {
        return 0.0;
    }
    let sign = dc.signum();
    let dc = dc.abs();
    let zs = zc1 + zc2;
    if zs <= 0.0 {
        return sign * ks * smooth_sqrt(dc, p_cr);
    }
    let kz = ks * zs;
    let a2 = p_cr * p_cr;
    // u_t = sqrt(Δp) of the plain square-root law's root, without the cancellation of
    // sqrt(Δc + kz²/4) − kz/2. Δp_t ≤ Δc, so the closed form can only hold when a² ≤ 1e-8·Δc².
    let plain_u = || dc / ((dc + 0.25 * kz * kz).sqrt() + 0.5 * kz);
    let mut cold_start = None;
    if a2 <= 1e-8 * dc * dc {
        let u = plain_u();
        let u2 = u * u;
        if a2 <= 1e-8 * u2 * u2 {
            return sign * ks * (u - a2 / (2.0 * u2 * (2.0 * u + kz)));
        }
        cold_start = Some(ks * u);
    }
    // Deep in the laminar region (Δp ≤ 1e-4·p_cr) the law is `Kl·Δp·(1 − Δp²/(4a²) + …)`,
    // Kl = Ks/sqrt(p_cr). Its linear root `x_l = Δc/(1 + Kl·Zs)` (the laminar orifice's closed
    // form) bounds Δp from above, and with the first-order correction the root is
    // `q = Kl·x_l·(1 − x_l²/(4a²·(1 + Kl·Zs)))`, exact to round-off where x_l² ≤ 1e-8·a².
    let kl = ks / p_cr.sqrt();
    let laminar_x = dc / (1.0 + kl * zs);
    if laminar_x * laminar_x <= 1e-8 * a2 {
        return sign
            * kl
            * laminar_x
            * (1.0 - laminar_x * laminar_x / (4.0 * a2 * (1.0 + kl * zs)));
    }
    // Δp ≥ 0 bounds the root by Δc/Zs; Newton iterates stay in [0, Δc/Zs].
    let q_max = dc / zs;
    let g = sign * guess;
    let mut q = if g > 0.0 && g < q_max {
        g
    } else {
        let q_turbulent = cold_start.unwrap_or_else(|| ks * plain_u());
        q_turbulent.min(kl * laminar_x)
    };
    for _ in 0..40 {
        let dp = dc - zs * q;
        let s = dp * dp + a2;
        let r = s.sqrt().sqrt();
        let f = q - ks * dp / r;
        // f'(q) = 1 + Ks·Zs·g'(Δp), g'(x) = (x²/2 + a²)/(x²+a²)^(5/4)
        let df = 1.0 + kz * (0.5 * dp * dp + a2) / (s * r);
        let next = (q - f / df).clamp(0.0, q_max);
        let step = (next - q).abs();
        q = next;
        if step == 0.0 {
            break;
        }
        // Newton's error after a step δ is about max|f''|/(2f')·δ² over the step, with
        // f'' = Ks·Zs²·g''(Δp) and |g''(x)| = x·(x²/4 + 3a²/2)/(x²+a²)^(9/4) ≤ 0.48/max(x, a)^1.5,
        // which for every x ≥ Δp/2 is ≤ 2.3·r/s (r, s at Δp). Stop once the step is small
        // (≤ 1e-8·q, moving Δp by at most half) and that error is below 1e-15·q: a small step
        // alone stopped up to 2e-10 early in the laminar region behind stiff ports.
        if step <= 1e-8 * q
            && zs * step <= 0.5 * dp
            && 1.15 * kz * zs * r * step * step <= 1e-15 * q * df * s
        {
            break;
        }
    }
    sign * q
}

/// Lanes of [`turbulent_flow_lanes`]: four orifices at a time (one AVX register of `f64`).
pub const ORIFICE_LANES: usize = 4;

/// Four lanes of `f64` ([`wide::f64x4`]), the vector [`turbulent_flow_lanes`] works in.
pub use wide::f64x4;

/// [`turbulent_flow`] of [`ORIFICE_LANES`] orifices at once in one vector register, each lane
/// bit for bit what [`turbulent_flow`] returns for it: the same IEEE operations in the same
/// order (no fused multiply–add), the branches taken as selects and Newton's loop run until
/// every lane has stopped (a stopped lane keeps its flow), so that the divisions and square
/// roots of four orifices overlap. Returns the flows and a bit mask of the lanes that need
/// [`turbulent_flow`] itself (bit `l` set: ports of zero impedance on both sides, `Zs ≤ 0`).
/// Build the arguments from values in registers ([`f64x4::new`] of loads), not from arrays
/// written just before: a vector load of four fresh scalar stores stalls.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn turbulent_flow_lanes(
    ks: f64x4,
    p_cr: f64x4,
    c1: f64x4,
    zc1: f64x4,
    c2: f64x4,
    zc2: f64x4,
    guess: f64x4,
) -> (f64x4, i32) {
    use wide::{CmpEq, CmpGt, CmpLe, CmpLt};
    let k = f64x4::splat;
    let (zero, one) = (f64x4::ZERO, f64x4::ONE);
    let dc = c1 - c2;
    // The cases of `turbulent_flow` in its order: not finite, no flow, no impedance.
    let finite = dc.is_finite() & zc1.is_finite() & zc2.is_finite();
    let no_flow = ks.cmp_le(zero) | dc.cmp_eq(zero);
    let zs = zc1 + zc2;
    let no_impedance = zs.cmp_le(zero);
    let sign = dc.cmp_lt(zero).blend(k(-1.0), one);
    let dc = dc.abs();
    let kz = ks * zs;
    let a2 = p_cr * p_cr;
    // The plain square-root root and the turbulent closed form.
    let u = dc / ((dc + k(0.25) * kz * kz).sqrt() + k(0.5) * kz);
    let u2 = u * u;
    let closed = a2.cmp_le(k(1e-8) * dc * dc) & a2.cmp_le(k(1e-8) * u2 * u2);
    let q_closed = sign * ks * (u - a2 / (k(2.0) * u2 * (k(2.0) * u + kz)));
    let mut q = q_closed;
    // The rest (rare in a transient, none in a steady state) only where a lane needs it.
    let rest = finite & !no_flow & !no_impedance & !closed;
    if rest.any() {
        // The deep laminar closed form.
        let kl = ks / p_cr.sqrt();
        let x = dc / (one + kl * zs);
        let laminar = (x * x).cmp_le(k(1e-8) * a2);
        let q_laminar = sign * kl * x * (one - x * x / (k(4.0) * a2 * (one + kl * zs)));
        q = closed.blend(q_closed, q_laminar);
        let newton = rest & !laminar;
        if newton.any() {
            let q_max = dc / zs;
            let g = sign * guess;
            let mut qn = (g.cmp_gt(zero) & g.cmp_lt(q_max)).blend(g, (ks * u).min(kl * x));
            let mut active = newton;
            for _ in 0..40 {
                let dp = dc - zs * qn;
                let s = dp * dp + a2;
                let r = s.sqrt().sqrt();
                let f = qn - ks * dp / r;
                let df = one + kz * (k(0.5) * dp * dp + a2) / (s * r);
                // `clamp(0, q_max)`.
                let mut next = qn - f / df;
                next = next.cmp_lt(zero).blend(zero, next);
                next = next.cmp_gt(q_max).blend(q_max, next);
                let step = (next - qn).abs();
                // `turbulent_flow`'s two stopping rules.
                let stop = step.cmp_eq(zero)
                    | (step.cmp_le(k(1e-8) * next)
                        & (zs * step).cmp_le(k(0.5) * dp)
                        & (k(1.15) * kz * zs * r * step * step).cmp_le(k(1e-15) * next * df * s));
                qn = active.blend(next, qn);
                active &= !stop;
                if active.none() {
                    break;
                }
            }
            q = newton.blend(sign * qn, q);
        }
    }
    q = no_flow.blend(zero, q);
    q = finite.blend(q, k(f64::NAN));
    (q, (finite & !no_flow & no_impedance).move_mask())
}

/// The warm start of an iterative solve (a flow, a pressure drop): the linear extrapolation
/// `2·x_n − x_(n−1)` of the last two steps' solutions. In a smooth transient its error is second
/// order in the step, so the Newton solve of [`turbulent_flow`] mostly lands on the root in one
/// step.
#[derive(Clone, Copy, Debug, Default)]
pub struct WarmStart {
    last: f64,
    before: f64,
}

impl WarmStart {
    /// Saves or restores the last two solutions for a restart file (book:
    /// model-files.md#restart-files).
    pub fn checkpoint(&mut self, state: &mut crate::checkpoint::StateVisitor<'_>) {
        state.f64(&mut self.last);
        state.f64(&mut self.before);
    }

    /// The guess for this step's solution.
    #[inline]
    pub fn guess(&self) -> f64 {
        2.0 * self.last - self.before
    }
    /// Records this step's solution.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.before = self.last;
        self.last = x;
    }
}

/// Flow from port 1 to port 2 of a laminar restriction `q = Kc·Δp` (book: theory/orifices-and-valves.md#laminar-orifice):
/// `q = Kc·(c1−c2)/(1 + Kc·(Zc1+Zc2))`.
#[inline]
pub fn laminar_flow(kc: f64, c1: f64, zc1: f64, c2: f64, zc2: f64) -> f64 {
    kc * (c1 - c2) / (1.0 + kc * (zc1 + zc2))
}

/// Solves a two-port Q-type flow element and writes `p`, `q` at both ports, with the pressure floor.
///
/// `flow(c1, zc1, c2, zc2)` returns the flow from port 1 to port 2. When a resulting pressure would
/// be negative (cavitation), that port's `c` and `Zc` are set to zero and the flow is recomputed, as
/// Hopsan does, so no energy is pumped into a volume (book: theory/tlm.md#pressure-floor).
/// Returns the flow from port 1 to port 2.
#[inline]
pub fn solve_two_port(
    nodes: &mut Nodes,
    port1: HydraulicPort,
    port2: HydraulicPort,
    flow: impl Fn(f64, f64, f64, f64) -> f64,
) -> f64 {
    let (mut c1, mut zc1) = (nodes[port1].c, nodes[port1].zc);
    let (mut c2, mut zc2) = (nodes[port2].c, nodes[port2].zc);
    let mut q = flow(c1, zc1, c2, zc2);
    let mut p1 = c1 - zc1 * q;
    let mut p2 = c2 + zc2 * q;
    if p1 < 0.0 || p2 < 0.0 {
        if p1 < 0.0 {
            c1 = 0.0;
            zc1 = 0.0;
        }
        if p2 < 0.0 {
            c2 = 0.0;
            zc2 = 0.0;
        }
        q = flow(c1, zc1, c2, zc2);
        p1 = (c1 - zc1 * q).max(0.0);
        p2 = (c2 + zc2 * q).max(0.0);
    }
    let n1 = &mut nodes[port1];
    n1.q = -q;
    n1.p = p1;
    let n2 = &mut nodes[port2];
    n2.q = q;
    n2.p = p2;
    q
}

/// Hydraulic power dissipated in a two-port with flow `q` from 1 to 2 [W]: `(p1 − p2)·q`.
#[inline]
pub fn dissipated_power(nodes: &Nodes, port1: HydraulicPort, port2: HydraulicPort) -> f64 {
    (nodes[port1].p - nodes[port2].p) * nodes[port2].q
}

/// Solves `Δp + Zs·q(Δp) = Δc` for a flow law `q(Δp)` that is odd-symmetric in use, continuous
/// and nondecreasing, with `q(0) = 0`, and returns the flow from port 1 to port 2.
///
/// `law(Δp)` returns `(q, dq/dΔp)` for `Δp ≥ 0`. The TLM port equations of a two-port
/// (`p1 = c1 − Zc1·q`, `p2 = c2 + Zc2·q`, book: theory/orifices-and-valves.md#general-monotone-laws) give `Δp = Δc − Zs·q`, `Zs = Zc1 + Zc2`;
/// the left side is strictly increasing in `Δp`, so the root is unique and lies in `[0, Δc]`.
/// Safeguarded Newton: a step that leaves the current bracket is replaced by bisection.
/// For `Δc < 0` the law is applied to `−Δc` and the flow negated.
#[inline]
pub fn solve_pressure_drop_law(dc: f64, zs: f64, law: impl Fn(f64) -> (f64, f64)) -> f64 {
    solve_pressure_drop_law_from(dc, zs, f64::NAN, law)
}

/// [`solve_pressure_drop_law`] from the start `|Δp| = start` (e.g. a [`WarmStart`] of the
/// previous steps' pressure drops) when it lies in `(0, |Δc|)`; otherwise from the linearised law
/// at Δc, `Δp = Δc/(1 + Zs·q(Δc)/Δc)`.
#[inline]
pub fn solve_pressure_drop_law_from(
    dc: f64,
    zs: f64,
    start: f64,
    law: impl Fn(f64) -> (f64, f64),
) -> f64 {
    if dc == 0.0 {
        return 0.0;
    }
    let sign = dc.signum();
    let dc = dc.abs();
    if zs <= 0.0 {
        return sign * law(dc).0;
    }
    let (mut lo, mut hi) = (0.0_f64, dc);
    let start = start.abs();
    let mut dp = if start > 0.0 && start < dc {
        start
    } else {
        let (q_hi, _) = law(dc);
        dc / (1.0 + zs * q_hi / dc)
    };
    for _ in 0..60 {
        let (q, dq) = law(dp);
        let r = dp + zs * q - dc;
        if r == 0.0 {
            break;
        }
        if r > 0.0 {
            hi = dp;
        } else {
            lo = dp;
        }
        let mut next = dp - r / (1.0 + zs * dq.max(0.0));
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - dp).abs() <= 1e-14 * dc || hi - lo <= 1e-14 * dc {
            dp = next;
            break;
        }
        dp = next;
    }
    sign * (dc - dp) / zs
}

/// Flow from port 1 to port 2 of a sharp-edged orifice in parallel with a laminar leakage
/// (a control edge over a sealing-gap land, book: theory/orifices-and-valves.md#control-edges):
/// `q = Ks·Δp/(Δp²+p_cr²)^(1/4) + Kl·Δp` (the smooth orifice law plus Andersson (2022) Eq. 15),
/// solved against the TLM ports `(c1, Zc1)`, `(c2, Zc2)` in one monotone Newton solve
/// ([`solve_pressure_drop_law`]). `ks = 0` gives the closed-form laminar solution
/// [`laminar_flow`], `kl = 0` the orifice alone ([`turbulent_flow`]).
#[inline]
pub fn orifice_with_leakage_flow(
    ks: f64,
    p_cr: f64,
    kl: f64,
    c1: f64,
    zc1: f64,
    c2: f64,
    zc2: f64,
) -> f64 {
    orifice_with_leakage_flow_from(ks, p_cr, kl, [c1, zc1, c2, zc2], f64::NAN, f64::NAN)
}

/// [`orifice_with_leakage_flow`] between the ports `[c1, Zc1, c2, Zc2]`, warm-started with a
/// guess of the flow (used when the leakage is zero) and of the pressure drop (used by the
/// parallel law's solve); NaN guesses start cold.
#[inline]
pub fn orifice_with_leakage_flow_from(
    ks: f64,
    p_cr: f64,
    kl: f64,
    ports: [f64; 4],
    q_guess: f64,
    dp_guess: f64,
) -> f64 {
    let [c1, zc1, c2, zc2] = ports;
    let (ks, kl) = (ks.max(0.0), kl.max(0.0));
    if ks == 0.0 {
        return laminar_flow(kl, c1, zc1, c2, zc2);
    }
    if kl == 0.0 {
        let guess = if q_guess.is_nan() { 0.0 } else { q_guess };
        return turbulent_flow(ks, p_cr, c1, zc1, c2, zc2, guess);
    }
    solve_pressure_drop_law_from(c1 - c2, zc1 + zc2, dp_guess, |dp| {
        (
            ks * smooth_sqrt(dp, p_cr) + kl * dp,
            ks * smooth_sqrt_derivative(dp, p_cr) + kl,
        )
    })
}

/// The derivative `dg/dΔp` of [`smooth_sqrt`] (for Newton solves of laws built on it).
#[inline]
pub fn smooth_sqrt_slope(dp: f64, p_cr: f64) -> f64 {
    smooth_sqrt_derivative(dp, p_cr)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane of `turbulent_flow_lanes` is `turbulent_flow` bit for bit, over a grid of
    /// pressure differences (both signs, 1e-12 to 1e9 Pa: no flow, deep laminar, Newton, the
    /// closed form), impedances (one side zero, both zero: flagged for the scalar law),
    /// transition pressures and warm starts (none, near, far, of the wrong sign), with the lanes
    /// of one call in different cases; and non-finite inputs give NaN as the scalar law does.
    #[test]
    fn turbulent_flow_lanes_are_turbulent_flow_bit_for_bit() {
        const L: usize = ORIFICE_LANES;
        let ks = turbulent_coefficient(0.65, 1e-5, 870.0);
        let mut cases: Vec<[f64; 7]> = Vec::new();
        for &p_cr in &[1e-3, 1e4] {
            for e in -24..=36 {
                let dc = 10f64.powf(e as f64 / 4.0 - 3.0);
                for &sign in &[1.0, -1.0] {
                    for &(zc1, zc2) in &[
                        (1e10, 5e9),
                        (0.0, 2e8),
                        (1e6, 0.0),
                        (0.0, 0.0),
                        (1e14, 1e13),
                    ] {
                        let c2 = 1e5;
                        let c1 = c2 + sign * dc;
                        let exact = turbulent_flow(ks, p_cr, c1, zc1, c2, zc2, 0.0);
                        for guess in [0.0, exact, exact * (1.0 + 1e-7), exact * 1.3, -exact, 1e3] {
                            cases.push([ks, p_cr, c1, zc1, c2, zc2, guess]);
                        }
                    }
                }
            }
        }
        cases.push([ks, 1e4, f64::NAN, 1e9, 1e5, 1e9, 0.0]);
        cases.push([ks, 1e4, 2e5, f64::INFINITY, 1e5, 1e9, 0.0]);
        cases.push([0.0, 1e4, 2e5, 1e9, 1e5, 1e9, 0.0]);
        cases.push([ks, 1e4, 1e5, 1e9, 1e5, 1e9, 0.0]);
        // Lanes of one call from cases far apart (different cases of the law).
        let stride = cases.len() / L + 1;
        let (mut flagged, mut compared) = (0, 0);
        for start in 0..stride {
            let idx: [usize; L] = std::array::from_fn(|l| (start + l * stride) % cases.len());
            let col = |k: usize| -> [f64; L] { std::array::from_fn(|l| cases[idx[l]][k]) };
            let v = |k: usize| f64x4::new(col(k));
            let (q, alone) = turbulent_flow_lanes(v(0), v(1), v(2), v(3), v(4), v(5), v(6));
            let q = q.to_array();
            for l in 0..L {
                let [k, a, c1, z1, c2, z2, g] = cases[idx[l]];
                if alone & (1 << l) != 0 {
                    assert!(z1 + z2 <= 0.0, "lane {l} of case {}: flagged", idx[l]);
                    flagged += 1;
                    continue;
                }
                let want = turbulent_flow(k, a, c1, z1, c2, z2, g);
                assert_eq!(
                    q[l].to_bits(),
                    want.to_bits(),
                    "case {:?}: lanes {} against {}",
                    cases[idx[l]],
                    q[l],
                    want
                );
                compared += 1;
            }
        }
        // Every case in some lane (the last call wraps around to the first ones).
        assert!(
            flagged > 0 && flagged + compared >= cases.len(),
            "{flagged} flagged, {compared} compared of {}",
            cases.len()
        );
    }

    #[test]
    fn turbulent_flow_satisfies_the_orifice_law_and_port_equations() {
        let (ks, pcr) = (turbulent_coefficient(0.65, 1e-5, 870.0), 1e4);
        for &(c1, zc1, c2, zc2) in &[
            (150e5, 1e10, 3e5, 5e9),
            (1e5, 1e12, 2e5, 1e12),
            (2e6, 1e8, 1.99e6, 0.0),
            (5e5, 1e11, 5e5, 1e11),
        ] {
            let q = turbulent_flow(ks, pcr, c1, zc1, c2, zc2, 0.0);
            let dp = (c1 - zc1 * q) - (c2 + zc2 * q);
            let law = ks * smooth_sqrt(dp, pcr);
            assert!(
                (q - law).abs() <= 1e-9 * law.abs().max(1e-12),
                "q = {q}, law = {law}"
            );
        }
    }

    /// The orifice law solved by Newton from the turbulent upper bound until the step stops
    /// shrinking: the iterative solution without any closed-form shortcut or warm start.
    fn turbulent_flow_by_newton(ks: f64, p_cr: f64, dc: f64, zs: f64) -> f64 {
        let (sign, dc) = (dc.signum(), dc.abs());
        let kz = ks * zs;
        let mut q = ks * dc / ((dc + 0.25 * kz * kz).sqrt() + 0.5 * kz);
        for _ in 0..200 {
            let dp = dc - zs * q;
            let next =
                q - (q - ks * smooth_sqrt(dp, p_cr)) / (1.0 + kz * smooth_sqrt_slope(dp, p_cr));
            if next >= q {
                break; // monotone from above: no further decrease means converged
            }
            q = next;
        }
        sign * q
    }

    #[test]
    fn turbulent_flow_agrees_with_the_iterative_solution_over_the_whole_pressure_range() {
        // Δc from far inside the laminar region (1e-6·p_cr) through the switch to fully
        // turbulent (1e12·p_cr), both signs, with a stiff and a soft port impedance, for the
        // REF-200 transition pressure and the negligible one of the benchmark chain; cold and
        // warm (previous flow ±30 %) starts.
        let ks = turbulent_coefficient(0.67, 1e-5, 870.0);
        // Worst relative difference where the closed form holds (Δp_t ≥ 1e4·p_cr) and elsewhere.
        let (mut worst_closed, mut worst_newton): (f64, f64) = (0.0, 0.0);
        let (mut closed_cases, mut laminar_cases) = (0, 0);
        for &p_cr in &[1e4, 1e-3] {
            for &zs in &[1e8, 1e10, 1e12, 1e14] {
                let kz = ks * zs;
                for k in 0..=180 {
                    let dc = (p_cr * 10f64.powf(-6.0 + k as f64 * 0.1)).min(1e9);
                    let u_t = dc / ((dc + 0.25 * kz * kz).sqrt() + 0.5 * kz);
                    let kl = ks / p_cr.sqrt();
                    let laminar = (dc / (1.0 + kl * zs)).powi(2) <= 1e-8 * p_cr * p_cr;
                    let closed = laminar || p_cr * p_cr <= 1e-8 * u_t.powi(4);
                    closed_cases += usize::from(closed);
                    laminar_cases += usize::from(laminar);
                    for &sign in &[1.0, -1.0] {
                        let reference = turbulent_flow_by_newton(ks, p_cr, sign * dc, zs);
                        for &start in &[0.0, 0.7, 1.3] {
                            let (z1, z2, guess) = (zs / 2.0, zs / 2.0, start * reference);
                            let q = turbulent_flow(ks, p_cr, sign * dc, z1, 0.0, z2, guess);
                            let e = (q - reference).abs() / reference.abs();
                            let worst = if closed {
                                &mut worst_closed
                            } else {
                                &mut worst_newton
                            };
                            *worst = worst.max(e);
                        }
                    }
                }
            }
        }
        eprintln!(
            "worst relative difference: closed forms {worst_closed:e} ({closed_cases} cases, \
             {laminar_cases} laminar), Newton {worst_newton:e}"
        );
        assert!(worst_closed <= 1e-12, "closed form: {worst_closed:e}");
        assert!(worst_newton <= 1e-12, "Newton: {worst_newton:e}");
        // The sweep reaches well into the closed form's range.
        assert!(closed_cases > 200, "{closed_cases} closed-form cases");
        assert!(
            laminar_cases > 100,
            "{laminar_cases} laminar closed-form cases"
        );
    }

    #[test]
    fn laminar_flow_satisfies_the_port_equations() {
        let (kc, c1, zc1, c2, zc2) = (1e-11, 1e7, 3e9, 1e6, 7e9);
        let q = laminar_flow(kc, c1, zc1, c2, zc2);
        let dp = (c1 - zc1 * q) - (c2 + zc2 * q);
        assert!((q - kc * dp).abs() < 1e-15 * q.abs());
    }

    #[test]
    fn orifice_with_leakage_satisfies_the_parallel_law_and_port_equations() {
        let (ks, pcr) = (turbulent_coefficient(0.65, 2e-6, 870.0), 1e4);
        let kl = 4e-13;
        for &(c1, zc1, c2, zc2) in &[
            (150e5, 1e10, 3e5, 5e9),
            (3e5, 1e12, 150e5, 1e11),
            (2e6, 1e8, 1.99e6, 0.0),
            (1e7, 0.0, 1e5, 0.0),
            (0.0, 1e13, 1.0, 1e13),
        ] {
            let q = orifice_with_leakage_flow(ks, pcr, kl, c1, zc1, c2, zc2);
            let (p1, p2) = (c1 - zc1 * q, c2 + zc2 * q);
            let law = ks * smooth_sqrt(p1 - p2, pcr) + kl * (p1 - p2);
            assert!(
                (q - law).abs() <= 1e-9 * law.abs().max(1e-15),
                "q = {q}, law = {law}"
            );
        }
        // The limits are the single laws.
        let q = orifice_with_leakage_flow(0.0, pcr, kl, 1e7, 1e10, 1e5, 1e10);
        assert_eq!(q, laminar_flow(kl, 1e7, 1e10, 1e5, 1e10));
        let q = orifice_with_leakage_flow(ks, pcr, 0.0, 1e7, 1e10, 1e5, 1e10);
        assert_eq!(q, turbulent_flow(ks, pcr, 1e7, 1e10, 1e5, 1e10, 0.0));
    }
}
