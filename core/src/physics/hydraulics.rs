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
/// (`q = Ks·Δp/(Δp²+p_cr²)^(1/4)`) between TLM ports `(c1, Zc1)` and `(c2, Zc2)`.
///
/// With `Δp = Δc − Zs·q`, `Zs = Zc1+Zc2`, the residual `f(q) = q − Ks·g(Δc − Zs·q)` is convex and
/// increasing in `q` (g is concave for Δp > 0), so Newton converges monotonically from any point
/// above the root, and lands above it from any point below. Without a warm start it starts from
/// the smaller of two closed forms that bound the root from above: the turbulent TLM solution
/// `q = Ks·(sqrt(Δc + Zs²Ks²/4) − Ks·Zs/2)` (book: theory/orifices-and-valves.md#turbulent-orifice; `g ≤ sqrt`) and the laminar one
/// `q = Kl·Δc/(1 + Kl·Zs)`, `Kl = Ks/sqrt(p_cr)` (`g ≤ Δp/sqrt(p_cr)`). `guess` (the previous
/// step's flow) warm-starts the iteration when it lies in `(0, Δc/Zs)`.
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
    // Δp ≥ 0 bounds the root by Δc/Zs; Newton iterates stay in [0, Δc/Zs].
    let q_max = dc / zs;
    let g = sign * guess;
    let mut q = if g > 0.0 && g < q_max {
        g
    } else {
        let q_turbulent = ks * ((dc + 0.25 * kz * kz).sqrt() - 0.5 * kz);
        let kl = ks / p_cr.sqrt();
        q_turbulent.min(kl * dc / (1.0 + kl * zs))
    };
    for _ in 0..40 {
        let dp = dc - zs * q;
        let s = dp * dp + p_cr * p_cr;
        let r = s.sqrt().sqrt();
        let f = q - ks * dp / r;
        // f'(q) = 1 + Ks·Zs·g'(Δp), g'(x) = (x²/2 + a²)/(x²+a²)^(5/4)
        let df = 1.0 + kz * (0.5 * dp * dp + p_cr * p_cr) / (s * r);
        let next = (q - f / df).clamp(0.0, q_max);
        let step = (next - q).abs();
        q = next;
        // Quadratic convergence: after a step of 1e-8·q the error is of order 1e-16·q.
        if step <= 1e-8 * q {
            break;
        }
    }
    sign * q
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
    if dc == 0.0 {
        return 0.0;
    }
    let sign = dc.signum();
    let dc = dc.abs();
    if zs <= 0.0 {
        return sign * law(dc).0;
    }
    let (mut lo, mut hi) = (0.0_f64, dc);
    // First guess: the linearised law at Δc, Δp = Δc/(1 + Zs·q(Δc)/Δc).
    let (q_hi, _) = law(dc);
    let mut dp = dc / (1.0 + zs * q_hi / dc);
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
    let (ks, kl) = (ks.max(0.0), kl.max(0.0));
    if ks == 0.0 {
        return laminar_flow(kl, c1, zc1, c2, zc2);
    }
    if kl == 0.0 {
        return turbulent_flow(ks, p_cr, c1, zc1, c2, zc2, 0.0);
    }
    solve_pressure_drop_law(c1 - c2, zc1 + zc2, |dp| {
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
