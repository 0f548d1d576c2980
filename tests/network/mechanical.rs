//! Mechanical components against analytical solutions.

use std::f64::consts::PI;

use percussim_tests::{build_error, rel, run};

/// Times at which `y` crosses zero upwards, linearly interpolated between samples.
fn upward_zero_crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    (1..y.len())
        .filter(|&i| y[i - 1] < 0.0 && y[i] >= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (-y[i - 1]) / (y[i] - y[i - 1]))
        .collect()
}

/// Mean period between the first and the last upward zero crossing.
fn mean_period(t: &[f64], y: &[f64]) -> f64 {
    let z = upward_zero_crossings(t, y);
    assert!(z.len() >= 3, "too few zero crossings: {}", z.len());
    (z[z.len() - 1] - z[0]) / (z.len() - 1) as f64
}

fn max_rel_deviation(values: &[f64], reference: f64) -> f64 {
    values
        .iter()
        .map(|v| rel(*v, reference))
        .fold(0.0, f64::max)
}

/// Free mass on its own spring to ground: `f = sqrt(k/m)/2π` within 1 %.
#[test]
fn mass_with_own_spring_natural_frequency() {
    let (m, k): (f64, f64) = (2.0, 5e4);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 0.5
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = {{ m = {m}, k = {k}, x0 = 0.01 }}
        [record]
        variables = ["mass.x", "mass.energy"]
    "#
    ));
    let (t, x) = (rec.column(0), rec.column_by_name("mass.x").unwrap());
    let f = 1.0 / mean_period(&t, &x);
    let expected = (k / m).sqrt() / (2.0 * PI);
    let err = rel(f, expected);
    println!("mass_with_own_spring_natural_frequency: f = {f} Hz, expected {expected} Hz, error {err:.2e}");
    assert!(err < 0.01, "f = {f}, expected {expected}");
}

/// Mass + TLM spring + fixed wall: `f = sqrt(k/m)/2π` within 1 %.
#[test]
fn mass_spring_fixed_natural_frequency() {
    let (m, k): (f64, f64) = (1.0, 1e4);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 0.7
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = {{ m = {m}, v0 = 1.0 }}
        [[component]]
        name = "spring"
        type = "mechanical.spring"
        parameters = {{ k = {k} }}
        [[component]]
        name = "wall"
        type = "mechanical.fixed"
        [network]
        connections = [["mass.P2", "spring.P1"], ["spring.P2", "wall.P1"]]
        [record]
        variables = ["mass.x"]
    "#
    ));
    let (t, x) = (rec.column(0), rec.column_by_name("mass.x").unwrap());
    let f = 1.0 / mean_period(&t, &x);
    let expected = (k / m).sqrt() / (2.0 * PI);
    let err = rel(f, expected);
    println!(
        "mass_spring_fixed_natural_frequency: f = {f} Hz, expected {expected} Hz, error {err:.2e}"
    );
    assert!(err < 0.01, "f = {f}, expected {expected}");
}

/// Undamped mass on its own spring keeps ½mv² + ½kx² within 1 % over 100 periods.
#[test]
fn mass_own_spring_energy_over_100_periods() {
    let (m, k, x0): (f64, f64, f64) = (1.0, 4e4, 0.02);
    let period = 2.0 * PI * (m / k).sqrt();
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = {stop}
        record_interval_s = 1e-4
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = {{ m = {m}, k = {k}, x0 = {x0} }}
        [record]
        variables = ["mass.energy"]
    "#,
        stop = 100.0 * period
    ));
    let e = rec.column_by_name("mass.energy").unwrap();
    let e0 = 0.5 * k * x0 * x0;
    let err = max_rel_deviation(&e, e0);
    println!("mass_own_spring_energy_over_100_periods: max energy deviation {err:.2e}");
    assert!(err < 0.01, "energy deviates by {err}");
}

/// Mass + TLM spring + wall: mass energy + spring energy stays within 1 % over 100 periods.
#[test]
fn mass_spring_fixed_energy_over_100_periods() {
    let (m, k, v0): (f64, f64, f64) = (1.0, 1e4, 1.0);
    let period = 2.0 * PI * (m / k).sqrt();
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = {stop}
        record_interval_s = 1e-4
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = {{ m = {m}, v0 = {v0} }}
        [[component]]
        name = "spring"
        type = "mechanical.spring"
        parameters = {{ k = {k} }}
        [[component]]
        name = "wall"
        type = "mechanical.fixed"
        [network]
        connections = [["mass.P2", "spring.P1"], ["spring.P2", "wall.P1"]]
        [record]
        variables = ["mass.energy", "spring.energy"]
    "#,
        stop = 100.0 * period
    ));
    let em = rec.column_by_name("mass.energy").unwrap();
    let es = rec.column_by_name("spring.energy").unwrap();
    let total: Vec<f64> = em.iter().zip(&es).map(|(a, b)| a + b).collect();
    let e0 = 0.5 * m * v0 * v0;
    let err = max_rel_deviation(&total, e0);
    // The spring really stores energy (it is not a trivially zero column).
    let es_max = es.iter().cloned().fold(0.0, f64::max);
    println!("mass_spring_fixed_energy_over_100_periods: max deviation {err:.2e}, spring peak {es_max} J");
    assert!(
        rel(es_max, e0) < 0.01,
        "spring peak energy {es_max}, expected {e0}"
    );
    assert!(err < 0.01, "total energy deviates by {err}");
}

/// Mass dropped onto a hard stop under gravity: impact speed `sqrt(2gh)`, rebound speed `e·v`,
/// energy lost `½m(1−e²)v²`, each within 1 %; exactly one impact.
#[test]
fn hard_stop_rebound_speed() {
    let (m, g, h, e): (f64, f64, f64, f64) = (3.0, 9.81, 0.05, 0.5);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 0.15
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = {{ m = {m}, g = {g_neg}, x0 = {h}, x_min = 0.0, e_min = {e} }}
        [record]
        variables = ["mass.x", "mass.v", "mass.n_impacts", "mass.v_impact", "mass.energy_loss", "mass.energy"]
    "#,
        g_neg = -g
    ));
    let v = rec.column_by_name("mass.v").unwrap();
    let n = rec.column_by_name("mass.n_impacts").unwrap();
    let v_impact = *rec.column_by_name("mass.v_impact").unwrap().last().unwrap();
    let loss = *rec
        .column_by_name("mass.energy_loss")
        .unwrap()
        .last()
        .unwrap();
    let energy = rec.column_by_name("mass.energy").unwrap();
    let x = rec.column_by_name("mass.x").unwrap();
    assert_eq!(*n.last().unwrap(), 1.0, "one impact expected");
    let i = n.iter().position(|&k| k == 1.0).unwrap();
    let expected_impact = (2.0 * g * h).sqrt();
    let (err_impact, err_rebound) = (
        rel(v_impact, expected_impact),
        rel(v[i], e * expected_impact),
    );
    let err_loss = rel(loss, 0.5 * m * (1.0 - e * e) * expected_impact.powi(2));
    // Energy audit: stored energy + impact loss is constant (no other loss here).
    let err_audit = rel(energy.last().unwrap() + loss, energy[0]);
    println!(
        "hard_stop_rebound_speed: impact {v_impact} (err {err_impact:.2e}), rebound {} (err {err_rebound:.2e}), \
         loss {loss} J (err {err_loss:.2e}), audit err {err_audit:.2e}",
        v[i]
    );
    assert!(
        err_impact < 0.01,
        "impact speed {v_impact}, expected {expected_impact}"
    );
    assert!(
        err_rebound < 0.01,
        "rebound speed {}, expected {}",
        v[i],
        e * expected_impact
    );
    assert!(x[i] == 0.0, "position clamped to the stop, got {}", x[i]);
    assert!(err_loss < 0.01, "energy loss {loss}");
    assert!(err_audit < 1e-3, "energy audit off by {err_audit}");
}

/// Hard upper stop hit without gravity: rebound speed exactly `e·v`.
#[test]
fn hard_upper_stop_rebound_speed() {
    let (v0, e) = (4.0, 0.3);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 2e-3
        [[component]]
        name = "spool"
        type = "mechanical.mass"
        parameters = {{ m = 0.15, v0 = {v0}, x_max = 5e-3, e_max = {e} }}
        [record]
        variables = ["spool.v", "spool.x", "spool.n_impacts", "spool.v_impact"]
    "#
    ));
    let v_end = *rec.column_by_name("spool.v").unwrap().last().unwrap();
    let x_max = rec
        .column_by_name("spool.x")
        .unwrap()
        .iter()
        .cloned()
        .fold(f64::MIN, f64::max);
    let err = rel(-v_end, e * v0);
    println!("hard_upper_stop_rebound_speed: rebound {v_end} m/s, error {err:.2e}");
    assert_eq!(
        *rec.column_by_name("spool.n_impacts")
            .unwrap()
            .last()
            .unwrap(),
        1.0
    );
    assert!(
        rel(
            *rec.column_by_name("spool.v_impact")
                .unwrap()
                .last()
                .unwrap(),
            v0
        ) < 1e-9
    );
    assert!(err < 0.01, "rebound {v_end}, expected {}", -e * v0);
    assert!(x_max <= 5e-3, "position beyond the hard stop: {x_max}");
}

/// REF-200 spool resting on its soft lower stop (k = 5e7, b = 5e3, m = 0.15, Δt = 1e-6) under
/// gravity: static deflection `m·g/k_stop` within 1 %.
#[test]
fn soft_stop_static_deflection() {
    let (m, g, k) = (0.15, 9.81, 5e7);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 0.02
        [[component]]
        name = "spool"
        type = "mechanical.mass"
        parameters = {{ m = {m}, g = -9.81, B = 60.0, x0 = 1e-4, x_min = 0.0, x_max = 5e-3, k_stop_min = {k}, b_stop_min = 5e3, k_stop_max = {k}, b_stop_max = 5e3 }}
        [record]
        variables = ["spool.x", "spool.f_stop"]
    "#
    ));
    let x = *rec.column_by_name("spool.x").unwrap().last().unwrap();
    let f = *rec.column_by_name("spool.f_stop").unwrap().last().unwrap();
    let expected = -m * g / k;
    let err = rel(x, expected);
    println!("soft_stop_static_deflection: x = {x:e} m, expected {expected:e} m, error {err:.2e}");
    assert!(err < 0.01, "deflection {x}, expected {expected}");
    assert!(rel(f, m * g) < 0.01, "stop force {f}, expected {}", m * g);
}

/// Undamped soft stop at REF-200 stiffness: elastic rebound (speed kept within 1 %) and maximum
/// penetration `v·sqrt(m/k)` within 1 %, stable at Δt = 1e-6.
#[test]
fn soft_stop_elastic_rebound_and_penetration() {
    let (m, k, v0): (f64, f64, f64) = (0.15, 5e7, 3.0);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 3e-3
        [[component]]
        name = "spool"
        type = "mechanical.mass"
        parameters = {{ m = {m}, v0 = {v0}, x0 = 4e-3, x_max = 5e-3, k_stop_max = {k} }}
        [record]
        variables = ["spool.x", "spool.v"]
    "#
    ));
    let x = rec.column_by_name("spool.x").unwrap();
    let v_end = *rec.column_by_name("spool.v").unwrap().last().unwrap();
    let penetration = x.iter().cloned().fold(f64::MIN, f64::max) - 5e-3;
    let expected = v0 * (m / k).sqrt();
    let (err_pen, err_v) = (rel(penetration, expected), rel(-v_end, v0));
    println!("soft_stop_elastic_rebound_and_penetration: penetration err {err_pen:.2e}, rebound err {err_v:.2e}");
    assert!(
        err_pen < 0.01,
        "penetration {penetration}, expected {expected}"
    );
    assert!(err_v < 0.01, "rebound {v_end}, expected {}", -v0);
}

/// The mass refuses a start position outside its hard stops.
#[test]
fn mass_refuses_start_outside_hard_stops() {
    let err = build_error(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 1e-3
        [[component]]
        name = "piston"
        type = "mechanical.mass"
        parameters = { x0 = -0.01, x_min = 0.0 }
    "#,
    );
    assert!(
        err.to_string().contains("outside the hard end stops"),
        "{err}"
    );
}

/// Sensors read what the mass writes: the position sensor on P2 reads `x`, the velocity sensor on
/// P1 reads `−v`, both one step late (signal blocks run before the Q side); the mass's own signal
/// outputs carry x, v, a of the same step.
#[test]
fn sensors_read_what_the_mass_writes() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-4
        stop_time_s = 0.05
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = { m = 0.5, k = 2e3, x0 = 0.01, v0 = 0.3 }
        [[component]]
        name = "pos"
        type = "mechanical.position_sensor"
        [[component]]
        name = "vel"
        type = "mechanical.velocity_sensor"
        [network]
        connections = [["pos.P1", "mass.P2"], ["vel.P1", "mass.P1"]]
        [record]
        variables = ["mass.x", "mass.v", "mass.a", "pos.out", "vel.out", "mass.x_out", "mass.v_out", "mass.a_out"]
    "#);
    let col = |n: &str| rec.column_by_name(n).unwrap();
    let (x, v, a) = (col("mass.x"), col("mass.v"), col("mass.a"));
    let (pos, vel) = (col("pos.out"), col("vel.out"));
    assert_eq!(x[0], 0.01);
    assert_eq!(v[0], 0.3);
    // The motion is not trivial: x changes sign.
    assert!(x.iter().any(|&x| x < -0.005), "the mass oscillates");
    for n in 1..x.len() {
        assert_eq!(pos[n], x[n - 1], "position sensor at row {n}");
        assert_eq!(vel[n], -v[n - 1], "velocity sensor at row {n}");
    }
    assert_eq!(col("mass.x_out"), x);
    assert_eq!(col("mass.v_out"), v);
    assert_eq!(col("mass.a_out"), a);
    // a = −k·x/m at every step (no other force).
    let err = x
        .iter()
        .zip(&a)
        .map(|(x, a)| (a + 2e3 * x / 0.5).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-9, "a = −kx/m off by {err}");
}

/// Force source on a free mass (F from a signal step): `v = F·t/m`, `x = x0 + F·t²/(2m)`,
/// delivered power `F·v`.
#[test]
fn force_source_accelerates_free_mass() {
    let (f, m) = (6.0, 1.5);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-4
        stop_time_s = 0.2
        [[component]]
        name = "force"
        type = "signal.step"
        parameters = {{ y_before = 0.0, y_after = {f}, t_step = 0.0 }}
        [[component]]
        name = "src"
        type = "mechanical.force_source"
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = {{ m = {m}, x0 = 0.1 }}
        [network]
        connections = [["force.out", "src.F_in"], ["src.P1", "mass.P1"]]
        [record]
        variables = ["mass.x", "mass.v", "src.power"]
    "#
    ));
    let t = rec.column(0);
    let n = t.len() - 1;
    let (x, v) = (
        rec.column_by_name("mass.x").unwrap(),
        rec.column_by_name("mass.v").unwrap(),
    );
    let p = rec.column_by_name("src.power").unwrap();
    let (ev, ex, ep) = (
        rel(v[n], f * t[n] / m),
        rel(x[n], 0.1 + f * t[n] * t[n] / (2.0 * m)),
        rel(p[n], f * f * t[n] / m),
    );
    println!(
        "force_source_accelerates_free_mass: v err {ev:.2e}, x err {ex:.2e}, power err {ep:.2e}"
    );
    assert!(
        ev < 1e-9 && ex < 1e-9 && ep < 1e-9,
        "v {ev}, x {ex}, power {ep}"
    );
}

/// Mass on its own spring, tied to a wall through stiff springs and a damper: decay rate
/// `B/(2m)` and damped frequency `ω·sqrt(1 − ζ²)` within 1 %; energy audit (mass + springs +
/// ∫ damper power_loss) within 1 %.
#[test]
fn mass_damper_decay_and_energy_audit() {
    let (m, k, b, v0): (f64, f64, f64, f64) = (1.0, 1e4, 20.0, 1.0);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 0.4
        [[component]]
        name = "mass"
        type = "mechanical.mass"
        parameters = {{ m = {m}, k = {k}, v0 = {v0} }}
        [[component]]
        name = "s1"
        type = "mechanical.spring"
        parameters = {{ k = 1e7 }}
        [[component]]
        name = "damper"
        type = "mechanical.damper"
        parameters = {{ B = {b} }}
        [[component]]
        name = "s2"
        type = "mechanical.spring"
        parameters = {{ k = 1e7 }}
        [[component]]
        name = "wall"
        type = "mechanical.fixed"
        [network]
        connections = [["mass.P2", "s1.P1"], ["s1.P2", "damper.P1"], ["damper.P2", "s2.P1"], ["s2.P2", "wall.P1"]]
        [record]
        variables = ["mass.x", "mass.energy", "s1.energy", "s2.energy", "damper.power_loss"]
    "#
    ));
    let t = rec.column(0);
    let col = |n: &str| rec.column_by_name(n).unwrap();
    let x = col("mass.x");
    // One peak per period: the maximum between successive upward zero crossings (robust to the
    // ~1e-9 m ripple of the stiff-spring sub-network).
    let z = upward_zero_crossings(&t, &x);
    let peaks: Vec<(f64, f64)> = z
        .windows(2)
        .map(|w| {
            let (i0, i1) = (
                t.partition_point(|&ti| ti < w[0]),
                t.partition_point(|&ti| ti < w[1]),
            );
            let i = (i0..i1).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
            (t[i], x[i])
        })
        .collect();
    assert!(peaks.len() >= 5, "{} peaks", peaks.len());
    let (p0, p4) = (peaks[0], peaks[4]);
    let sigma = (p0.1 / p4.1).ln() / (p4.0 - p0.0);
    let omega_d = 2.0 * PI * 4.0 / (p4.0 - p0.0);
    let zeta = b / (2.0 * (k * m).sqrt());
    let (err_sigma, err_omega) = (
        rel(sigma, b / (2.0 * m)),
        rel(omega_d, (k / m).sqrt() * (1.0 - zeta * zeta).sqrt()),
    );
    // Energy audit.
    let (em, e1, e2, pl) = (
        col("mass.energy"),
        col("s1.energy"),
        col("s2.energy"),
        col("damper.power_loss"),
    );
    let e0 = 0.5 * m * v0 * v0;
    let mut dissipated = 0.0;
    let mut worst = 0.0_f64;
    for i in 1..t.len() {
        dissipated += 0.5 * (pl[i] + pl[i - 1]) * (t[i] - t[i - 1]);
        worst = worst.max(((em[i] + e1[i] + e2[i] + dissipated) - e0).abs() / e0);
    }
    println!(
        "mass_damper_decay_and_energy_audit: decay rate err {err_sigma:.2e}, damped frequency err {err_omega:.2e}, \
         energy audit err {worst:.2e}, dissipated {dissipated:.4} J of {e0} J"
    );
    assert!(
        err_sigma < 0.01,
        "decay rate {sigma}, expected {}",
        b / (2.0 * m)
    );
    assert!(err_omega < 0.01, "damped frequency {omega_d}");
    assert!(
        dissipated > 0.9 * e0,
        "most of the energy is dissipated: {dissipated}"
    );
    assert!(worst < 0.01, "energy audit off by {worst}");
}

/// Force source pushing through a damper into a spring on a wall: the spring carries F, the
/// source end creeps at F/B, and the source's power equals the damper's loss. (A lossless one-step
/// spring between an ideal force and a wall rings for ever at a period of four steps, a TLM
/// artefact; α = 0.5 damps it out so the steady state can be checked.)
#[test]
fn damper_creep_under_constant_force() {
    let (f, b, k) = (50.0, 200.0, 1e5);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 0.05
        [[component]]
        name = "src"
        type = "mechanical.force_source"
        parameters = {{ F = {f} }}
        [[component]]
        name = "damper"
        type = "mechanical.damper"
        parameters = {{ B = {b} }}
        [[component]]
        name = "spring"
        type = "mechanical.spring"
        parameters = {{ k = {k}, alpha = 0.5 }}
        [[component]]
        name = "wall"
        type = "mechanical.fixed"
        [network]
        connections = [["src.P1", "damper.P1"], ["damper.P2", "spring.P1"], ["spring.P2", "wall.P1"]]
        [record]
        variables = ["damper.P1.v", "damper.P1.x", "damper.P2.x", "spring.f", "src.power", "damper.power_loss", "wall.f"]
    "#
    ));
    let last = |n: &str| *rec.column_by_name(n).unwrap().last().unwrap();
    let t_end = *rec.column(0).last().unwrap();
    let (v1, x1, x2) = (
        last("damper.P1.v"),
        last("damper.P1.x"),
        last("damper.P2.x"),
    );
    let err_v = rel(-v1, f / b);
    // The damper's length changes by ∫(v1 + v2) = −F/B·t.
    let err_x = rel(-(x1 + x2), f / b * t_end);
    println!("damper_creep_under_constant_force: creep speed err {err_v:.2e}, shortening err {err_x:.2e}");
    assert!(err_v < 1e-9, "creep speed {v1}, expected {}", -f / b);
    assert!(
        err_x < 1e-9,
        "damper shortening {}, expected {}",
        -(x1 + x2),
        f / b * t_end
    );
    assert!(
        rel(last("spring.f"), f) < 1e-9,
        "spring force {}",
        last("spring.f")
    );
    assert!(
        rel(last("wall.f"), f) < 1e-9,
        "wall reaction {}",
        last("wall.f")
    );
    assert!(
        rel(last("src.power"), f * f / b) < 1e-9,
        "source power {}",
        last("src.power")
    );
    assert!(
        rel(last("damper.power_loss"), f * f / b) < 1e-9,
        "damper loss {}",
        last("damper.power_loss")
    );
}

/// REF-200 piston upper cushion (m = 10 kg, k = 2e7 N/m, b = 2e4 N·s/m beyond x_geo = 0.110 m,
/// Δt = 1e-6), entered at 5 m/s without other forces: the damped half-cycle gives the exit speed
/// `v0·exp(−π·ζ/sqrt(1 − ζ²))` and the time inside `π/ω_d`, each within 1 %.
#[test]
fn soft_stop_damped_cushion_exit_speed() {
    let (m, k, b, v0): (f64, f64, f64, f64) = (10.0, 2e7, 2e4, 5.0);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 8e-3
        [[component]]
        name = "piston"
        type = "mechanical.mass"
        parameters = {{ m = {m}, v0 = {v0}, x0 = 0.1, x_min = 0.0, e_min = 0.1, x_max = 0.110, k_stop_max = {k}, b_stop_max = {b} }}
        [record]
        variables = ["piston.x", "piston.v", "piston.energy", "piston.power_loss"]
    "#
    ));
    let (t, x) = (rec.column(0), rec.column_by_name("piston.x").unwrap());
    let v = rec.column_by_name("piston.v").unwrap();
    let inside: Vec<usize> = (0..x.len()).filter(|&i| x[i] > 0.110).collect();
    let (first, last) = (inside[0], *inside.last().unwrap());
    assert!(last + 1 < x.len(), "the piston leaves the cushion");
    let zeta = b / (2.0 * (k * m).sqrt());
    let omega_d = (k / m).sqrt() * (1.0 - zeta * zeta).sqrt();
    let expected_exit = v0 * (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    let exit = -v[last + 1];
    let time_inside = t[last + 1] - t[first];
    let (err_v, err_t) = (rel(exit, expected_exit), rel(time_inside, PI / omega_d));
    // Energy audit: kinetic energy lost = ∫ power_loss dt.
    let (e, pl) = (
        rec.column_by_name("piston.energy").unwrap(),
        rec.column_by_name("piston.power_loss").unwrap(),
    );
    let dissipated: f64 = (1..t.len())
        .map(|i| 0.5 * (pl[i] + pl[i - 1]) * (t[i] - t[i - 1]))
        .sum();
    let n = last + 1;
    let err_audit = rel(e[0] - e[n], dissipated);
    println!(
        "soft_stop_damped_cushion_exit_speed: exit {exit} m/s (err {err_v:.2e}), time inside err {err_t:.2e}, \
         audit err {err_audit:.2e}"
    );
    assert!(err_v < 0.01, "exit speed {exit}, expected {expected_exit}");
    assert!(
        err_t < 0.01,
        "time inside {time_inside}, expected {}",
        PI / omega_d
    );
    assert!(
        err_audit < 0.01,
        "energy lost {} vs dissipated {dissipated}",
        e[0] - e[n]
    );
}

/// Bouncing under gravity on a hard stop with e = 0.5 and v_contact = 0.3 m/s: impacts at
/// sqrt(2gh) ≈ 0.99 and 0.495 m/s count, the third arrival (0.2475 m/s) is resting contact; the
/// mass then rests on the stop, and stored energy + energy_loss equals the start energy.
#[test]
fn hard_stop_bounces_come_to_rest() {
    let (g, h, e): (f64, f64, f64) = (9.81, 0.05, 0.5);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 0.4
        [[component]]
        name = "ball"
        type = "mechanical.mass"
        parameters = {{ m = 2.0, g = {g_neg}, x0 = {h}, x_min = 0.0, e_min = {e}, v_contact = 0.3 }}
        [record]
        variables = ["ball.x", "ball.v", "ball.a", "ball.n_impacts", "ball.t_impact", "ball.energy", "ball.energy_loss"]
    "#,
        g_neg = -g
    ));
    let last = |n: &str| *rec.column_by_name(n).unwrap().last().unwrap();
    let e0 = rec.column_by_name("ball.energy").unwrap()[0];
    let t1 = (2.0 * h / g).sqrt();
    let t2 = t1 + 2.0 * e * (2.0 * g * h).sqrt() / g;
    let err_t2 = rel(last("ball.t_impact"), t2);
    let err_audit = rel(last("ball.energy") + last("ball.energy_loss"), e0);
    println!("hard_stop_bounces_come_to_rest: second impact time err {err_t2:.2e}, audit err {err_audit:.2e}");
    assert_eq!(last("ball.n_impacts"), 2.0);
    assert!(
        err_t2 < 0.01,
        "second impact at {}, expected {t2}",
        last("ball.t_impact")
    );
    assert_eq!(
        (last("ball.x"), last("ball.v"), last("ball.a")),
        (0.0, 0.0, 0.0),
        "at rest on the stop"
    );
    assert!(err_audit < 1e-6, "energy audit off by {err_audit}");
}
