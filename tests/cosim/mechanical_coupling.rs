//! A mechanical coupling: a rigid FE block of mass `m` on a network spring `mechanical.spring`
//! (stiffness `k`, its other end on `mechanical.fixed`), bound to the spring's `P1` with the axis
//! along which the block compresses the spring. Started at the spring's rest length with the
//! velocity `v0`, the block obeys `m·ẍ = −k·x`:
//!
//! `x(t) = (v0/ω)·sin(ωt)`, `ω = √(k/m)`.
//!
//! Checked: the period from the upward crossings of the start position against `2π/ω` within
//! 0.5 %, the amplitude against `v0/ω` within 0.5 % (a force of the wrong sign would push the block
//! away, never back: no crossing, a growing amplitude), the spring's force against `k·x`, and the
//! coupling creates less than 0.5 % of the work through it.

use super::common::{column, run, upward_crossings};

const MODEL: &str = include_str!("mechanical_coupling.toml");
const K: f64 = 2e6;
const MASS: f64 = 2.0;
const V0: f64 = 0.5;

#[test]
fn a_rigid_block_on_a_network_spring_oscillates_at_sqrt_k_over_m() {
    let (built, report) = run(MODEL);
    let sim = &built.simulation;
    let t = column(sim, "time_s");
    let x = column(sim, "x_block.value");
    let f = column(sim, "spring.f");
    let omega = (K / MASS).sqrt();
    let x0 = x[0];

    let up = upward_crossings(&t, &x, x0);
    assert!(
        up.len() >= 3,
        "{} upward crossings (a wrong sign never returns)",
        up.len()
    );
    let period = (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64;
    let expected = 2.0 * std::f64::consts::PI / omega;
    let (hi, lo) = x
        .iter()
        .fold((f64::MIN, f64::MAX), |(h, l), &x| (h.max(x), l.min(x)));
    let amplitude = 0.5 * (hi - lo);
    let amp_expected = V0 / omega;
    // The spring's force follows the block: F = k·(x − x0) (compressive positive), one network
    // step behind at most: off by no more than k·v0·Δt.
    let worst_f = (1..x.len())
        .map(|i| (f[i] - K * (x[i - 1] - x0)).abs())
        .fold(0.0, f64::max);
    let a = &report.audits[0];
    eprintln!(
        "mechanical_coupling: period {period:.6e} s vs 2π/ω {expected:.6e} s ({:+.4} %), amplitude \
         {amplitude:.6e} m vs v0/ω {amp_expected:.6e} m ({:+.4} %), |F − k·x| ≤ {worst_f:.3e} N of {:.3e} N; \
         k = {}; coupling work {:.4e} J, residual {:.3e} J ({:.3e} relative)",
        100.0 * (period / expected - 1.0),
        100.0 * (amplitude / amp_expected - 1.0),
        K * amp_expected,
        report.substeps,
        a.throughput_j,
        a.residual_j,
        a.residual_relative
    );
    assert!(
        (period / expected - 1.0).abs() < 5e-3,
        "period {period:e} s, closed form {expected:e} s"
    );
    assert!(
        (amplitude / amp_expected - 1.0).abs() < 5e-3,
        "amplitude {amplitude:e} m, closed form {amp_expected:e} m"
    );
    let dt = t[1] - t[0];
    assert!(
        worst_f < K * V0 * dt,
        "spring force off k·x by up to {worst_f:e} N"
    );

    assert_eq!(a.name, "spring.P1");
    assert!(
        a.throughput_j > 0.0 && a.residual_relative < 5e-3,
        "coupling residual {:e} J of {:e} J",
        a.residual_j,
        a.throughput_j
    );
}
