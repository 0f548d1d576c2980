//! A rigid piston on a closed oil column, coupled through a cavity: the structure's rigid piston
//! (mass m) closes a `cosim.cavity` of volume V0; a constant force balances the start pressure.
//! Closed form: `m·ẍ = −(β·A²/V0)·x`, so `ω² = β·A²/(m·V0)` with `A` the piston face (the mesh's
//! inscribed octagon, `2√2·r²`). Checked: the volume follows the piston (`V = V0 − A·Δx̄`,
//! centred, one step behind), the chamber's pressure follows its volume (`dp/dV = −β/V0`), the
//! piston's motion obeys `ẍ = −ω²·x` to 0.1 %, the period from the upward crossings matches
//! `2π/ω` to 0.2 %, the amplitude keeps to 0.05 % from the first cycle to the last, and the
//! coupling creates less than 0.05 % of the work through it.

use super::common::{column, run, slope, upward_crossings};

const MODEL: &str = include_str!("rigid_oscillator.toml");
const BETA: f64 = 1.4e9;
const MASS: f64 = 5.0;
const R: f64 = 0.02;

#[test]
fn rigid_piston_on_an_oil_column_oscillates_at_the_closed_form_frequency() {
    let (built, report) = run(MODEL);
    let sim = &built.simulation;
    let t = column(sim, "time_s");
    let p = column(sim, "column.p");
    let v = column(sim, "column.V");
    let x = column(sim, "x_piston.value");
    let area = 2.0 * 2f64.sqrt() * R * R;
    let v0 = v.iter().sum::<f64>() / v.len() as f64;

    // The chamber's volume follows the FE piston: the chamber of step n has the volume the
    // structure had at the time of its last load (the TLM delay), the mean of its volumes at the
    // ends of steps n − 1 and n − 2: V = V0 − A·(½(x[n−1] + x[n−2]) − x0).
    let worst = (1..x.len() - 1)
        .map(|i| (v[i + 1] - v[0] + area * (0.5 * (x[i] + x[i - 1]) - x[0])).abs())
        .fold((v[1] - v[0]).abs(), f64::max);
    assert!(worst < 1e-9 * v0, "|V − (V0 − A·Δx)| up to {worst:e} m³");
    // Its pressure follows its volume with the oil's bulk modulus.
    let beta = -slope(&v, &p) * v0;
    assert!((beta / BETA - 1.0).abs() < 1e-4, "β from p(V) = {beta:e}");

    // ẍ = −ω²·(x − x_eq) with ω² = βA²/(mV0).
    let omega2 = BETA * area * area / (MASS * v0);
    let dt = t[1] - t[0];
    let acc: Vec<f64> = (1..x.len() - 1)
        .map(|i| (x[i + 1] - 2.0 * x[i] + x[i - 1]) / (dt * dt))
        .collect();
    let k = -slope(&x[1..x.len() - 1], &acc);
    assert!(
        (k / omega2 - 1.0).abs() < 1e-3,
        "ω² from the motion {k:e}, closed form {omega2:e}"
    );
    // The period, from the upward crossings of the start position (the equilibrium).
    let up = upward_crossings(&t, &x, x[0]);
    assert!(up.len() >= 3, "{} upward crossings", up.len());
    let period = (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64;
    let expected = 2.0 * std::f64::consts::PI / omega2.sqrt();
    assert!(
        (period / expected - 1.0).abs() < 2e-3,
        "period {period:e} s, closed form {expected:e} s"
    );

    // No damping: the amplitude of the last full cycle is that of the first (a coupling that
    // handed the network the forward volume change would lose π·ω·Δt of the energy a period,
    // 0.37 % of the amplitude a cycle here).
    let amplitude = |a: f64, b: f64| {
        let (i, j) = (
            t.iter().position(|&s| s >= a).unwrap(),
            t.iter().position(|&s| s >= b).unwrap(),
        );
        let (hi, lo) = x[i..j]
            .iter()
            .fold((f64::MIN, f64::MAX), |(h, l), &x| (h.max(x), l.min(x)));
        0.5 * (hi - lo)
    };
    let (first, last) = (
        amplitude(up[0], up[1]),
        amplitude(up[up.len() - 2], up[up.len() - 1]),
    );
    assert!(
        (last / first - 1.0).abs() < 5e-4,
        "amplitude {first:e} m in the first cycle, {last:e} m in the last"
    );

    // The coupling's energy audit.
    let a = &report.audits[0];
    assert_eq!(a.name, "column");
    assert!(
        a.throughput_j > 1.0,
        "work through the coupling {:e} J",
        a.throughput_j
    );
    assert!(
        a.residual_relative < 5e-4,
        "coupling residual {:e} J of {:e} J",
        a.residual_j,
        a.throughput_j
    );
    assert_eq!(report.substeps, 1);
}

/// With an exchange lag of 16 steps the structure's answer reaches the chamber 16 µs late, as
/// over a lossless line. Such a line of the chamber's impedance would hold 8 times the chamber's
/// capacitance and make the column ring at a third of its frequency; the chamber takes the line
/// into its impedance (book: theory/coupling.md#exchange-lag), so the closed-form period holds
/// to 0.2 %, the amplitude to 0.05 % a run, and the coupling creates less than 0.05 % of the
/// work through it.
#[test]
fn a_lagged_exchange_leaves_the_oil_columns_frequency_and_amplitude() {
    let (built, report) = run(&format!("{MODEL}\n[cosim]\nexchange_lag_steps = 16\n"));
    let sim = &built.simulation;
    assert_eq!(
        sim.hook::<percussim_core::cosim::Coupler>()
            .unwrap()
            .lag_steps(),
        16
    );
    let t = column(sim, "time_s");
    let v = column(sim, "column.V");
    let x = column(sim, "x_piston.value");
    let area = 2.0 * 2f64.sqrt() * R * R;
    let v0 = v.iter().sum::<f64>() / v.len() as f64;
    let omega = (BETA * area * area / (MASS * v0)).sqrt();
    let up = upward_crossings(&t, &x, x[0]);
    assert!(up.len() >= 3, "{} upward crossings", up.len());
    let period = (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64;
    let expected = 2.0 * std::f64::consts::PI / omega;
    assert!(
        (period / expected - 1.0).abs() < 2e-3,
        "period {period:e} s, closed form {expected:e} s"
    );
    let half_range = |a: &[f64]| {
        let (hi, lo) = a
            .iter()
            .fold((f64::MIN, f64::MAX), |(h, l), &x| (h.max(x), l.min(x)));
        0.5 * (hi - lo)
    };
    let at = |s: f64| t.iter().position(|&u| u >= s).unwrap();
    let (first, last) = (
        half_range(&x[at(up[0])..at(up[1])]),
        half_range(&x[at(up[up.len() - 2])..at(up[up.len() - 1])]),
    );
    assert!(
        (last / first - 1.0).abs() < 5e-4,
        "amplitude {first:e} m in the first cycle, {last:e} m in the last"
    );
    let a = &report.audits[0];
    assert!(
        a.residual_relative.abs() < 5e-4,
        "coupling residual {:e} J of {:e} J",
        a.residual_j,
        a.throughput_j
    );
}
