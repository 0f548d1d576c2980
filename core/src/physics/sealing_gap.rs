//! Leakage through the narrow annulus of a sealing gap (seed Section 3.3, DOMAIN.md §3).

use std::f64::consts::PI;

/// Laminar conductance `K = Q/Δp` of a concentric narrow annulus, Eq. 15 (seed, Massey):
/// `Q = π·D·h³·Δp/(12·μ·l)`, times the eccentricity factor of Eq. 14 (seed, White):
/// `Q_ecc/Q = 1 + 1.5·(e/h)²`.
#[inline]
pub fn narrow_annulus_conductance(diameter: f64, height: f64, length: f64, viscosity: f64, eccentricity: f64) -> f64 {
    let eps = eccentricity / height;
    PI * diameter * height.powi(3) / (12.0 * viscosity * length) * (1.0 + 1.5 * eps * eps)
}

/// Exact laminar conductance of an eccentric annulus, Eq. 12–13 (seed; White, *Viscous Fluid
/// Flow*): liner (outer) radius `rc`, piston (inner) radius `rp`, axis offset `e`.
///
/// For `e → 0` it uses the exact concentric formula
/// `Q = πΔp/(8μl)·[rc⁴ − rp⁴ − (rc² − rp²)²/ln(rc/rp)]`.
pub fn white_annulus_conductance(rc: f64, rp: f64, eccentricity: f64, length: f64, viscosity: f64) -> f64 {
    let pre = PI / (8.0 * viscosity * length);
    let e = eccentricity.abs();
    let h = rc - rp;
    if e <= 1e-9 * h {
        let d = rc * rc - rp * rp;
        return pre * (rc.powi(4) - rp.powi(4) - d * d / (rc / rp).ln());
    }
    // Eq. 13a,b
    let b = (rc * rc - rp * rp + e * e) / (2.0 * e);
    let a = (b * b - rc * rc).sqrt();
    // Eq. 13c,d
    let alpha = 0.5 * ((b + a) / (b - a)).ln();
    let beta = 0.5 * ((b - e + a) / (b - e - a)).ln();
    let e2a2 = e * e * a * a;
    // Eq. 12: the series converges like exp(−2nα); sum until the terms stop counting.
    let mut sum = 0.0;
    let mut n = 1.0_f64;
    loop {
        let term = n * (-n * (beta + alpha)).exp() / (n * (beta - alpha)).sinh();
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() || n > 1e6 {
            break;
        }
        n += 1.0;
    }
    pre * (rc.powi(4) - rp.powi(4) - 4.0 * e2a2 / (beta - alpha) - 8.0 * e2a2 * sum)
}

/// Couette (drag) flow of a narrow annulus whose inner wall moves axially at `wall_speed` relative
/// to the outer one (DOMAIN.md §3): `Q_c = π·D·h·U/2`, in the direction of the motion.
#[inline]
pub fn couette_flow(diameter: f64, height: f64, wall_speed: f64) -> f64 {
    0.5 * PI * diameter * height * wall_speed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_concentric_limit_matches_eq15_for_a_narrow_gap() {
        let (r, h) = (0.03, 20e-6);
        let exact = white_annulus_conductance(r + h / 2.0, r - h / 2.0, 0.0, 0.04, 0.04);
        let eq15 = narrow_annulus_conductance(2.0 * r, h, 0.04, 0.04, 0.0);
        assert!((exact / eq15 - 1.0).abs() < 1e-6, "{exact} vs {eq15}");
    }

    #[test]
    fn white_is_continuous_towards_zero_eccentricity() {
        let (rc, rp) = (0.0342 + 20e-6, 0.0342);
        let k0 = white_annulus_conductance(rc, rp, 0.0, 0.01, 0.04);
        let k1 = white_annulus_conductance(rc, rp, 1e-3 * 20e-6, 0.01, 0.04);
        assert!((k1 / k0 - 1.0).abs() < 1e-4, "{k1} vs {k0}");
    }
}
