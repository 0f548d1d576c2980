//! A network pressure on a structure surface (`kind = "surface_pressure"`): a thick steel tube
//! (a = 10 mm, b = 20 mm, 5 mm long, ends free) under an outside pressure that a network pressure
//! source ramps up to 200 bar and a `hydraulic.pressure_sensor` reads; the coupling applies half
//! of it (`scale = 0.5`). The bore closes as Lamé's open-ended tube under external pressure says,
//! `u(a) = −2·p_o·b²·a/(E·(b² − a²))`, and the outer wall by
//! `u(b) = −p_o·b/E·((b² + a²)/(b² − a²) − ν)` (plane stress: free ends). The structure counts
//! the load's work as external work, so its energy balance closes.

use super::common::{column, run};

const MODEL: &str = r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 2e-4
record_interval_s = 1e-6

[[component]]
name = "ramp"
type = "signal.ramp"
parameters = { y_start = 0.0, y_end = 200e5, t_start = 0.0, t_end = 5e-5 }

[[component]]
name = "channel"
type = "hydraulic.pressure_source"

[[component]]
name = "plug"
type = "hydraulic.flow_source"
parameters = { q = 0.0 }

[[component]]
name = "p_channel"
type = "hydraulic.pressure_sensor"

[network]
connections = [
  ["ramp.out", "channel.p_in"],
  ["channel.P1", "plug.P1"],
  ["p_channel.P1", "plug.P1"],
]

[record]
variables = ["channel.p", "p_channel.out"]

[[coupling]]
kind = "surface_pressure"
name = "housing"
segment_set = "tube.outer"
signal = "p_channel.out"
scale = 0.5

[structure]
end_time_s = 2e-4
history_interval_s = 1e-5

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0

# Quasi-static: the slow ramp and mass damping (ζ ≈ 0.4 on the breathing mode).
[[structure.part]]
name = "tube"
material = "steel"
damping_per_s = 3e5
mesh = { kind = "tube", inner_radius_m = 0.01, outer_radius_m = 0.02, length_m = 0.005, circumferential_divisions = 36, radial_divisions = 6, axial_divisions = 1 }
"#;

const E: f64 = 2.1e11;
const NU: f64 = 0.3;
const A: f64 = 0.01;
const B: f64 = 0.02;

/// Mean radial displacement of the nodes of `set` [m].
fn radial(s: &percussim_core::structure::Structure, set: &str) -> f64 {
    let nodes = s.node_set(set).unwrap();
    let mut u = 0.0;
    for &n in nodes {
        let (x0, x) = (s.initial_positions()[n as usize], s.positions()[n as usize]);
        let r0 = x0[0].hypot(x0[1]);
        u += ((x[0] - x0[0]) * x0[0] + (x[1] - x0[1]) * x0[1]) / r0;
    }
    u / nodes.len() as f64
}

#[test]
fn a_network_pressure_on_the_outside_closes_the_bore_as_lame_says() {
    let (built, report) = run(MODEL);
    let sim = &built.simulation;
    // The sensor reads the channel's pressure, one step late (signal blocks run first).
    let (p, read) = (column(sim, "channel.p"), column(sim, "p_channel.out"));
    for n in 1..p.len() {
        assert_eq!(read[n], p[n - 1], "sensor at row {n}");
    }
    let p_end = p[p.len() - 1];
    assert_eq!(p_end, 200e5);
    let coupler = sim
        .hook::<percussim_core::cosim::Coupler>()
        .expect("coupler");
    let s = coupler.structure();
    let p_o = 0.5 * p_end;
    let bore_exact = -2.0 * p_o * B * B * A / (E * (B * B - A * A));
    let outer_exact = -p_o * B / E * ((B * B + A * A) / (B * B - A * A) - NU);
    let (bore, outer) = (radial(s, "tube.inner"), radial(s, "tube.outer"));
    let energy = s.energy_report();
    eprintln!(
        "surface_pressure: u(a) = {bore:.5e} m vs Lamé {bore_exact:.5e} ({:+.3} %), u(b) = {outer:.5e} m vs {outer_exact:.5e} ({:+.3} %); \
         internal {:.4e} J, external work {:.4e} J, balance {:.2e} J",
        100.0 * (bore / bore_exact - 1.0),
        100.0 * (outer / outer_exact - 1.0),
        energy.internal_j,
        energy.external_work_j,
        energy.balance_error_j,
    );
    assert!(
        (bore / bore_exact - 1.0).abs() < 0.03,
        "bore {bore:e} vs {bore_exact:e}"
    );
    assert!(
        (outer / outer_exact - 1.0).abs() < 0.03,
        "outer {outer:e} vs {outer_exact:e}"
    );
    // The stored elastic energy is half the load times the wall's travel (Clapeyron), with the
    // outer wall's area that of the mesh's 36-gon.
    let perimeter = 36.0 * 2.0 * B * (std::f64::consts::PI / 36.0).sin();
    let clapeyron = 0.5 * p_o * outer.abs() * perimeter * 0.005;
    assert!(
        (energy.internal_j / clapeyron - 1.0).abs() < 0.03,
        "internal energy {:e} J vs ½·p·ΔV {clapeyron:e} J",
        energy.internal_j
    );
    assert!(
        energy.balance_error_j.abs() < 1e-2 * energy.external_work_j,
        "balance {:e} J of {:e} J",
        energy.balance_error_j,
        energy.external_work_j
    );
    assert!(report.audits.iter().all(|a| a.name != "housing"));
}

/// Bad entries are refused at their line: an unknown segment set (the error lists the known
/// ones), a scale that is not finite, a signal that is no output.
#[test]
fn a_bad_surface_pressure_is_a_located_error() {
    use super::common::{build, parse, replace_once};
    for (from, to, says) in [
        (
            "segment_set = \"tube.outer\"",
            "segment_set = \"tube.outside\"",
            "tube.outer",
        ),
        ("scale = 0.5", "scale = inf", "`scale` must be finite"),
        (
            "signal = \"p_channel.out\"",
            "signal = \"p_chanel.out\"",
            "p_chanel",
        ),
    ] {
        let source = replace_once(MODEL, from, to);
        let e = build(&parse(&source)).err().expect("the model is refused");
        let line = source[..source.find(to).unwrap()].matches('\n').count() + 1;
        assert_eq!(e.line, Some(line), "{e}");
        assert!(
            e.message.contains(says),
            "`{}` should say `{says}`",
            e.message
        );
    }
}
