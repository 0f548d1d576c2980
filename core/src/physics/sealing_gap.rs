//! Leakage through the narrow annulus of a sealing gap (Andersson (2022) Section 3.3; book: theory/sealing-gaps.md).

use std::f64::consts::PI;

/// Laminar conductance `K = Q/Δp` of a concentric narrow annulus, Andersson (2022) Eq. 15 (Massey;
/// book: theory/sealing-gaps.md#concentric-narrow-annulus):
/// `Q = π·D·h³·Δp/(12·μ·l)`, times the eccentricity factor of Andersson (2022) Eq. 14 (White;
/// book: theory/sealing-gaps.md#eccentric-factor):
/// `Q_ecc/Q = 1 + 1.5·(e/h)²`.
#[inline]
pub fn narrow_annulus_conductance(
    diameter: f64,
    height: f64,
    length: f64,
    viscosity: f64,
    eccentricity: f64,
) -> f64 {
    let eps = eccentricity / height;
    PI * diameter * height.powi(3) / (12.0 * viscosity * length) * (1.0 + 1.5 * eps * eps)
}

/// Exact laminar conductance of an eccentric annulus, Andersson (2022) Eq. 12–13 (White, *Viscous
/// Fluid Flow*; book: theory/sealing-gaps.md#exact-eccentric-annulus): liner (outer) radius `rc`, piston (inner) radius `rp`, axis offset `e`.
///
/// For `e → 0` it uses the exact concentric formula
/// `Q = πΔp/(8μl)·[rc⁴ − rp⁴ − (rc² − rp²)²/ln(rc/rp)]`.
///
/// Evaluated in a cancellation-free form (narrow gaps have `F ≫ rc`, where the textbook form
/// loses every digit): with `F = (rc² − rp² + e²)/(2e)` and `M = sqrt(F² − rc²)` (Eq. 13a,b),
/// `F − M = rc²/(F + M)` and `F − e − M = rp²/(F − e + M)`, so Eq. 13c,d become
/// `α = ln((F+M)/rc)`, `β = ln((F−e+M)/rp)` and `β − α = ln(1 + h/rp) + ln(1 − e/(F+M))`
/// (`h = rc − rp`), computed with `ln_1p`. The series term of Eq. 12,
/// `n·e^(−n(β+α))/sinh(n(β−α))`, is written `2n·e^(−2nβ)/(1 − e^(−2n(β−α)))`.
pub fn white_annulus_conductance(
    rc: f64,
    rp: f64,
    eccentricity: f64,
    length: f64,
    viscosity: f64,
) -> f64 {
    let pre = PI / (8.0 * viscosity * length);
    let h = rc - rp;
    // Touching walls (e = h) make Eq. 13 singular (0/0); its limit is taken at e = (1 − 1e-6)·h,
    // which changes the conductance by about 1e-6 relative.
    let e = eccentricity.abs().min((1.0 - 1e-6) * h);
    let d = h * (rc + rp); // rc² − rp², without cancellation
    let r4 = d * (rc * rc + rp * rp); // rc⁴ − rp⁴
    if e <= 1e-9 * h {
        return pre * (r4 - d * d / (h / rp).ln_1p());
    }
    // Eq. 13a,b
    let f = (d + e * e) / (2.0 * e);
    let m2 = (f - rc) * (f + rc);
    let m = m2.sqrt();
    // Eq. 13c,d in the stable form above (α itself is only needed through β − α)
    let beta = ((f - e + m) / rp).ln();
    let beta_minus_alpha = (h / rp).ln_1p() + (-e / (f + m)).ln_1p();
    let e2m2 = e * e * m2;
    // Eq. 12: the series converges like exp(−2nβ); sum until the terms stop counting.
    let mut sum = 0.0;
    let mut n = 1.0_f64;
    loop {
        let term = 2.0 * n * (-2.0 * n * beta).exp() / -(-2.0 * n * beta_minus_alpha).exp_m1();
        sum += term;
        if term.is_nan() || term.abs() <= 1e-17 * sum.abs() || n > 1e6 {
            break;
        }
        n += 1.0;
    }
    pre * (r4 - 4.0 * e2m2 / beta_minus_alpha - 8.0 * e2m2 * sum)
}

/// Couette (drag) flow of a narrow annulus whose inner wall moves axially at `wall_speed` relative
/// to the outer one (book: theory/sealing-gaps.md#couette-term): `Q_c = π·D·h·U/2`, in the direction of the motion.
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

    #[test]
    fn white_matches_eq14_factor_for_a_narrow_gap() {
        // h/R = 6e-4: White's exact eccentric annulus reproduces the 1 + 1.5·ε² factor (Eq. 14).
        let (rp, h, l, mu) = (0.0342, 20e-6, 0.01, 0.04);
        let k0 = white_annulus_conductance(rp + h, rp, 0.0, l, mu);
        for &eps in &[0.25, 0.5, 0.9, 0.99, 1.0] {
            let k = white_annulus_conductance(rp + h, rp, eps * h, l, mu);
            let factor = 1.0 + 1.5 * eps * eps;
            assert!(
                (k / k0 / factor - 1.0).abs() < 1e-5,
                "ε = {eps}: {} vs {factor}",
                k / k0
            );
        }
    }
}
