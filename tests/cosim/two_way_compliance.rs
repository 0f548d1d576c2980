//! Two-way compliance: a closed oil column in an elastic steel tube, compressed by a rod driven at
//! constant speed. The chamber's stiffness is the oil's in series with the tube's:
//!
//! `dp/dD = β_eff/V`, `1/β_eff = 1/β + (1/V)·dV/dp`,
//!
//! with `D` the volume the rod has displaced, `V` the chamber's volume and `dV/dp` the bore's
//! compliance from Lamé's thick tube in plane strain: the bore is the whole inner wall of the tube
//! (the cavity's interval covers it, so the pressure loads it uniformly) and the tube's ends slide
//! on the planes z = 0 and z = L (symmetry constraints), which makes `ε_z = 0` and the
//! plane-strain Lamé field exact for the finite tube, with
//! `u(a)/p = (1 + ν)·a·((1 − 2ν)·a² + b²)/(E·(b² − a²))`; the bore's volume `V_b` (the mesh's
//! 24-gon times `L`) then changes by `dV/dp = V_b·2·u(a)/(a·p)`. The end planes are also where the
//! chamber ends: they take the oil's end load and do no work, so the coupling's energy audit
//! closes. (With free ends, σz = 0, the tube would shorten by `ε_z = −2ν·a²·p/(E·(b² − a²))`; the
//! cavity's volume, bounded by the bore's ends, would shrink with it, but no segment takes the
//! pressure on those ends: the audit then shows that `p·dV` as a residual, 5 % here.) The oil is
//! made stiff (β = 2·10¹⁰ Pa) so that the wall carries over a third of the chamber's compliance:
//! leaving it out (a one-way coupling, a rigid tube) would make the slope 58 % steeper.
//!
//! Checked: the slope `dp/dD` of the run against the closed form within 2 %, and the cavity
//! coupling creates less than 0.5 % of the work through it. The structure takes the fewest
//! stable sub-steps per network step (auto).

use super::common::{column, run, slope};

const MODEL: &str = include_str!("two_way_compliance.toml");
const BETA: f64 = 2e10;
const E: f64 = 2.1e11;
const NU: f64 = 0.3;
/// Bore and outer radius, tube length [m]; sides of the bore polygon.
const A: f64 = 0.01;
const B: f64 = 0.015;
const L: f64 = 0.02;
const N_BORE: f64 = 24.0;
/// Rod radius [m]; sides of its polygon (`4·core_divisions`).
const R_ROD: f64 = 0.006;
const N_ROD: f64 = 8.0;

/// Area of the regular `n`-gon inscribed in the circle of radius `r`.
fn polygon_area(n: f64, r: f64) -> f64 {
    0.5 * n * r * r * (2.0 * std::f64::consts::PI / n).sin()
}

/// The bore's compliance `dV/dp` [m³/Pa] (Lamé, plane strain).
pub(super) fn lame_bore_compliance() -> f64 {
    let u_per_p = (1.0 + NU) * A * ((1.0 - 2.0 * NU) * A * A + B * B) / (E * (B * B - A * A));
    polygon_area(N_BORE, A) * L * 2.0 * u_per_p / A
}

/// `(dp/dD from the run, its closed form, the mean chamber volume)` after the start (0.1 ms).
pub(super) fn pressure_rise(sim: &percussim_core::network::Simulation) -> (f64, f64, f64) {
    let t = column(sim, "time_s");
    let p = column(sim, "column.p");
    let v = column(sim, "column.V");
    let x = column(sim, "x_rod.value");
    let a_rod = polygon_area(N_ROD, R_ROD);
    let from = t.iter().position(|&t| t >= 1e-4).unwrap();
    let d: Vec<f64> = x[from..].iter().map(|xi| a_rod * (xi - x[0])).collect();
    let measured = slope(&d, &p[from..]);
    let v_mean = v[from..].iter().sum::<f64>() / (v.len() - from) as f64;
    let closed = 1.0 / (v_mean / BETA + lame_bore_compliance());
    (measured, closed, v_mean)
}

#[test]
fn an_elastic_tube_softens_the_oil_column_as_lame_says() {
    let (built, report) = run(MODEL);
    let sim = &built.simulation;
    let (measured, closed, v_mean) = pressure_rise(sim);
    let wall = lame_bore_compliance();
    let share = wall / (v_mean / BETA + wall);
    let rigid = BETA / v_mean;

    // The wall's compliance as the structure shows it: the chamber's volume change beyond the rod's
    // displacement, against the pressure (a diagnostic for the message).
    let t = column(sim, "time_s");
    let p = column(sim, "column.p");
    let v = column(sim, "column.V");
    let x = column(sim, "x_rod.value");
    let a_rod = polygon_area(N_ROD, R_ROD);
    let from = t.iter().position(|&t| t >= 1e-4).unwrap();
    // V of step n is the structure's volume at the end of step n − 1: pair it with p of step n − 1.
    let grown: Vec<f64> = (from..v.len())
        .map(|i| v[i] - v[0] + a_rod * (x[i - 1] - x[0]))
        .collect();
    let fe_wall = slope(&p[from - 1..v.len() - 1], &grown);
    eprintln!(
        "two_way_compliance: k = {} (structure step {:.3e} s, stable {:.3e} s); dp/dD = {measured:.5e} Pa/m³, \
         closed form {closed:.5e} ({:+.3} %), rigid tube {rigid:.5e}; wall share {:.1} %; \
         wall dV/dp from the run {fe_wall:.4e} m³/Pa, Lamé {wall:.4e} ({:+.2} %); p at the end {:.3e} Pa",
        report.substeps,
        report.structure_time_step_s,
        report.structure_stable_step_s,
        100.0 * (measured / closed - 1.0),
        100.0 * share,
        100.0 * (fe_wall / wall - 1.0),
        p[p.len() - 1],
    );
    assert!(share > 0.2, "the wall's share {share}");
    assert!(
        (measured / closed - 1.0).abs() < 0.02,
        "dp/dD = {measured:e} Pa/m³, closed form {closed:e} Pa/m³"
    );

    let a = &report.audits[0];
    assert_eq!(a.name, "column");
    assert!(
        a.throughput_j > 0.0 && a.residual_relative < 5e-3,
        "coupling residual {:e} J of {:e} J",
        a.residual_j,
        a.throughput_j
    );
    eprintln!(
        "two_way_compliance: coupling work {:.4e} J, residual {:.3e} J ({:.3e} relative)",
        a.throughput_j, a.residual_j, a.residual_relative
    );
    assert!(report.substeps > 1, "k = {}", report.substeps);
}
