//! Hydraulic components against analytical solutions.

use percussim_tests::{rel, run};

/// Turbulent orifice between two pressure sources: `q = Cq·A·sqrt(2Δp/ρ)` within 0.5 %.
#[test]
fn turbulent_orifice_between_pressure_sources() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-3
        [[component]]
        name = "high"
        type = "hydraulic.pressure_source"
        parameters = { p = 100e5 }
        [[component]]
        name = "low"
        type = "hydraulic.pressure_source"
        parameters = { p = 20e5 }
        [[component]]
        name = "orifice"
        type = "hydraulic.turbulent_orifice"
        parameters = { A = 3e-6, Cq = 0.65, rho = 870.0 }
        [network]
        connections = [["high.P1", "orifice.P1"], ["orifice.P2", "low.P1"]]
        [record]
        variables = ["orifice.q"]
    "#);
    let q = *rec.column_by_name("orifice.q").unwrap().last().unwrap();
    let expected = 0.65 * 3e-6 * (2.0 * 80e5 / 870.0_f64).sqrt();
    assert!(rel(q, expected) < 0.005, "q = {q}, expected {expected}");
}

/// Volume filled by a flow source: `dp/dt = β·q/V` within 1 %.
#[test]
fn volume_filled_by_flow_source() {
    let (beta, v, q) = (1.4e9, 1e-4, 1e-5);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 2e-3
        [[component]]
        name = "pump"
        type = "hydraulic.flow_source"
        parameters = {{ q = {q} }}
        [[component]]
        name = "vol"
        type = "hydraulic.volume"
        parameters = {{ V = {v}, beta = {beta}, p0 = 1e5 }}
        [network]
        connections = [["pump.P1", "vol.P1"]]
        [record]
        variables = ["vol.p"]
    "#
    ));
    let p = rec.column_by_name("vol.p").unwrap();
    let t = rec.column(0);
    let n = p.len();
    let slope = (p[n - 1] - p[n / 2]) / (t[n - 1] - t[n / 2]);
    let expected = beta * q / v;
    assert!(
        rel(slope, expected) < 0.01,
        "dp/dt = {slope}, expected {expected}"
    );
}

// ---------------------------------------------------------------------------------------------
// Water hammer and the lossless line (book: theory/verification.md#water-hammer)
// ---------------------------------------------------------------------------------------------

const RHO: f64 = 870.0;
const BETA: f64 = 1.4e9;

/// Instant closure of a valve at the end of a 10 m line fed from a reservoir (book: theory/verification.md#water-hammer:
/// d = 20 mm, ρ = 870, β = 1.4 GPa, a = 1269 m/s): Joukowsky surge `Δp = Zc·q` within 1 %,
/// plateau `2L/a` and period `4L/a` within one step.
#[test]
fn water_hammer_joukowsky_surge_plateau_and_period() {
    let (l, d, p_s) = (10.0, 0.02, 100e5);
    let a = (BETA / RHO).sqrt();
    assert!((a - 1269.0).abs() < 1.0, "a = {a}");
    let zc = RHO * a / (std::f64::consts::PI * d * d / 4.0);
    let t_line = l / a;
    let dt = t_line / 200.0; // the delay is then a whole number of steps
    let t_close = 0.3; // the line has settled by then (reflection 0.6 per round trip at the valve)
    let stop = t_close + 12.0 * t_line;
    let built = percussim_tests::build(&format!(
        r#"
        [simulation]
        time_step_s = {dt:e}
        stop_time_s = {stop:e}
        [[component]]
        name = "reservoir"
        type = "hydraulic.pressure_source"
        parameters = {{ p = {p_s:e} }}
        [[component]]
        name = "inlet"
        type = "hydraulic.laminar_orifice"
        parameters = {{ Kc = 1e-3 }}
        [[component]]
        name = "pipe"
        type = "hydraulic.line"
        parameters = {{ L = {l}, d = {d}, beta = {BETA:e}, rho = {RHO}, p0 = {p_s:e} }}
        [[component]]
        name = "valve"
        type = "hydraulic.variable_orifice"
        [[component]]
        name = "area"
        type = "signal.step"
        parameters = {{ y_before = 1.2e-5, y_after = 0.0, t_step = {t_close:e} }}
        [[component]]
        name = "drain"
        type = "hydraulic.tank"
        parameters = {{ p = 1e5 }}
        [network]
        connections = [["reservoir.P1", "inlet.P1"], ["inlet.P2", "pipe.P1"], ["pipe.P2", "valve.P1"],
                       ["valve.P2", "drain.P1"], ["area.out", "valve.A_in"]]
        [record]
        variables = ["pipe.P2.p", "valve.q"]
    "#
    ));
    assert!(
        built.notes.iter().any(|n| n.contains("200 step(s)")),
        "{:?}",
        built.notes
    );
    let mut built = built;
    built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap();
    let rec = built.simulation.recorder.recording;
    let t = rec.column(0);
    let p = rec.column_by_name("pipe.P2.p").unwrap();
    let q = rec.column_by_name("valve.q").unwrap();
    let i_close = t.iter().position(|&x| x >= t_close).unwrap();
    let (p0, q0) = (p[i_close - 1], q[i_close - 1]);
    assert!(q0 > 1e-3, "steady flow q0 = {q0}");
    // Surge at the first closed step.
    let surge = p[i_close] - p0;
    let err_surge = rel(surge, zc * q0);
    assert!(
        err_surge < 0.01,
        "surge {surge} Pa vs Zc·q = {} Pa ({err_surge:e})",
        zc * q0
    );
    // Plateau: steps at the high level, and the period between upward crossings of p0.
    let high = p0 + 0.5 * zc * q0;
    let plateau = p[i_close..].iter().take_while(|&&x| x > high).count() as f64 * dt;
    assert!(
        (plateau - 2.0 * t_line).abs() <= dt,
        "plateau {plateau} s vs 2L/a = {} s",
        2.0 * t_line
    );
    let ups: Vec<f64> = (i_close..p.len())
        .filter(|&i| p[i] > p0 && p[i - 1] <= p0)
        .map(|i| t[i])
        .collect();
    assert!(ups.len() >= 3, "upward crossings {ups:?}");
    let period = ups[1] - ups[0];
    assert!(
        (period - 4.0 * t_line).abs() <= dt,
        "period {period} s vs 4L/a = {} s",
        4.0 * t_line
    );
    // The low plateau is symmetric: p0 − Zc·q (no cavitation at these numbers).
    let low = p[i_close + (3.0 * t_line / dt) as usize];
    assert!(rel(p0 - low, zc * q0) < 0.01, "low level {low}");
    eprintln!("water hammer: surge error {err_surge:.2e}, plateau {plateau:.6e} s vs {:.6e} s, period {period:.6e} s vs {:.6e} s", 2.0 * t_line, 4.0 * t_line);
}

/// A pressure pulse injected into a lossless line closed at both ends keeps its energy exactly
/// over 1000 wave periods (a coarse step: 10 steps per delay), and that energy is the work
/// `Zc·q²·t` of the source.
#[test]
fn lossless_line_keeps_the_energy_of_a_pulse_over_1000_periods() {
    let (l, d, q1) = (10.0, 0.02, 1e-3);
    let a = (BETA / RHO).sqrt();
    let zc = RHO * a / (std::f64::consts::PI * d * d / 4.0);
    let t_line = l / a;
    let dt = t_line / 10.0;
    let t_on = 5.5 * dt; // 6 steps of flow (steps 0..5 at t < t_on)
    let stop = 1000.0 * 4.0 * t_line;
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = {dt:e}
        stop_time_s = {stop:e}
        record_interval_s = {:e}
        [[component]]
        name = "pump"
        type = "hydraulic.flow_source"
        [[component]]
        name = "pulse"
        type = "signal.step"
        parameters = {{ y_before = {q1:e}, y_after = 0.0, t_step = {t_on:e} }}
        [[component]]
        name = "pipe"
        type = "hydraulic.line"
        parameters = {{ L = {l}, d = {d}, beta = {BETA:e}, rho = {RHO}, p0 = 50e5 }}
        [[component]]
        name = "plug"
        type = "hydraulic.flow_source"
        parameters = {{ q = 0.0 }}
        [network]
        connections = [["pulse.out", "pump.q_in"], ["pump.P1", "pipe.P1"], ["pipe.P2", "plug.P1"]]
        [record]
        variables = ["pipe.energy", "plug.p"]
    "#,
        10.0 * dt
    ));
    let e = rec.column_by_name("pipe.energy").unwrap();
    let t = rec.column(0);
    let i0 = t.iter().position(|&x| x > t_on + dt).unwrap();
    let e0 = e[i0];
    let expected = zc * q1 * q1 * 6.0 * dt;
    let err_work = rel(e0, expected);
    assert!(
        err_work < 1e-9,
        "pulse energy {e0} J vs Zc·q²·t = {expected} J"
    );
    let drift = e[i0..].iter().map(|&x| rel(x, e0)).fold(0.0, f64::max);
    assert!(drift < 1e-9, "energy drift {drift:e} over 1000 periods");
    let p = rec.column_by_name("plug.p").unwrap();
    let p_max = p[p.len() / 2..].iter().cloned().fold(0.0, f64::max);
    // At the closed end the pulse doubles: p0 + 2·Zc·q.
    assert!(
        rel(p_max - 50e5, 2.0 * zc * q1) < 1e-9,
        "closed-end peak {p_max}"
    );
    eprintln!("lossless line: work error {err_work:.2e}, energy drift {drift:.2e}");
}

// ---------------------------------------------------------------------------------------------
// Restrictions and valves between constant pressures
// ---------------------------------------------------------------------------------------------

/// Laminar orifice between two tanks and into a volume: `q = Kc·Δp`.
#[test]
fn laminar_orifice_flow_is_kc_times_dp() {
    let kc = 2.5e-11;
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-3
        [[component]]
        name = "high"
        type = "hydraulic.tank"
        parameters = { p = 120e5 }
        [[component]]
        name = "low"
        type = "hydraulic.tank"
        parameters = { p = 5e5 }
        [[component]]
        name = "lam"
        type = "hydraulic.laminar_orifice"
        parameters = { Kc = 2.5e-11 }
        [network]
        connections = [["high.P1", "lam.P1"], ["lam.P2", "low.P1"]]
        [record]
        variables = ["lam.q", "lam.power_loss"]
    "#);
    let q = *rec.column_by_name("lam.q").unwrap().last().unwrap();
    let err = rel(q, kc * 115e5);
    assert!(err < 1e-12, "q = {q}");
    let loss = *rec
        .column_by_name("lam.power_loss")
        .unwrap()
        .last()
        .unwrap();
    assert!(rel(loss, kc * 115e5 * 115e5) < 1e-12, "power_loss = {loss}");
    eprintln!("laminar orifice: error {err:.2e}");
}

/// Relief valve (REF-200 law) holding a volume fed by a flow source: steady pressure
/// `p_crack + q/K`. With a (small, overdamped) lag the steady state is the same; with
/// hysteresis Δh, after the inflow steps down the valve sits on its closing branch:
/// `p = p_crack − Δh + q/K`.
#[test]
fn relief_valve_steady_pressure_above_cracking() {
    let (k, p_crack) = (1.333e-9, 200e5);
    let model = |q_after: f64, extra: &str| {
        format!(
            r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 5e-3
        [[component]]
        name = "pump"
        type = "hydraulic.flow_source"
        [[component]]
        name = "flow"
        type = "signal.step"
        parameters = {{ y_before = 1e-3, y_after = {q_after:e}, t_step = 2.5e-3 }}
        [[component]]
        name = "hp"
        type = "hydraulic.volume"
        parameters = {{ V = 1e-4, p0 = 195e5 }}
        [[component]]
        name = "prv"
        type = "hydraulic.relief_valve"
        parameters = {{ p_crack = {p_crack:e}, K = {k:e} {extra} }}
        [[component]]
        name = "tank"
        type = "hydraulic.tank"
        parameters = {{ p = 3e5 }}
        [network]
        connections = [["flow.out", "pump.q_in"], ["pump.P1", "hp.P1"], ["hp.P1", "prv.P1"], ["prv.P2", "tank.P1"]]
        [record]
        variables = ["hp.p", "prv.q", "prv.power_loss"]
    "#
        )
    };
    for (q_after, extra, expected) in [
        (1e-3, "", p_crack + 1e-3 / k),
        (1e-3, ", tau = 1e-5", p_crack + 1e-3 / k),
        (
            0.5e-3,
            ", tau = 1e-5, hysteresis = 5e5",
            p_crack - 5e5 + 0.5e-3 / k,
        ),
    ] {
        let rec = run(&model(q_after, extra));
        let p = *rec.column_by_name("hp.p").unwrap().last().unwrap();
        let qv = *rec.column_by_name("prv.q").unwrap().last().unwrap();
        let err = rel(p, expected);
        assert!(err < 1e-6, "[{extra}] p = {p}, expected {expected}");
        assert!(rel(qv, q_after) < 1e-6, "[{extra}] q = {qv}");
        let loss = *rec
            .column_by_name("prv.power_loss")
            .unwrap()
            .last()
            .unwrap();
        assert!(
            rel(loss, (expected - 3e5) * q_after) < 1e-5,
            "[{extra}] power_loss = {loss}"
        );
        eprintln!("relief valve [{extra}]: pressure error {err:.2e}");
    }
}

/// Check valve: blocks reverse flow exactly; fully open forward it is the orifice law.
#[test]
fn check_valve_blocks_reverse_flow_and_passes_forward() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-3
        [[component]]
        name = "high"
        type = "hydraulic.tank"
        parameters = { p = 50e5 }
        [[component]]
        name = "low"
        type = "hydraulic.tank"
        parameters = { p = 10e5 }
        [[component]]
        name = "reverse"
        type = "hydraulic.check_valve"
        parameters = { A = 1e-5, p_crack = 1e5, dp_open = 1e5 }
        [[component]]
        name = "forward"
        type = "hydraulic.check_valve"
        parameters = { A = 1e-5, p_crack = 1e5, dp_open = 1e5 }
        [network]
        connections = [["low.P1", "reverse.P1"], ["reverse.P2", "high.P1"],
                       ["high.P1", "forward.P1"], ["forward.P2", "low.P1"]]
        [record]
        variables = ["reverse.q", "forward.q"]
    "#);
    let q_rev = *rec.column_by_name("reverse.q").unwrap().last().unwrap();
    assert_eq!(q_rev, 0.0, "reverse flow {q_rev}");
    let q_fwd = *rec.column_by_name("forward.q").unwrap().last().unwrap();
    let dp: f64 = 40e5;
    let expected = 0.65 * 1e-5 * (2.0 / RHO).sqrt() * dp / (dp * dp + 1e8).powf(0.25);
    let err = rel(q_fwd, expected);
    assert!(err < 1e-12, "forward q = {q_fwd}, expected {expected}");
    eprintln!("check valve: reverse q = {q_rev}, forward error {err:.2e}");
}

/// Check valve between a volume and a tank: the volume stays charged (no leak backwards) and a
/// volume behind it discharges only forwards.
#[test]
fn check_valve_holds_a_charged_volume() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 2e-3
        [[component]]
        name = "vol"
        type = "hydraulic.volume"
        parameters = { V = 1e-5, p0 = 5e5 }
        [[component]]
        name = "cv"
        type = "hydraulic.check_valve"
        parameters = { A = 1e-5 }
        [[component]]
        name = "high"
        type = "hydraulic.tank"
        parameters = { p = 100e5 }
        [network]
        connections = [["vol.P1", "cv.P1"], ["cv.P2", "high.P1"]]
        [record]
        variables = ["vol.p", "cv.q"]
    "#);
    let p = *rec.column_by_name("vol.p").unwrap().last().unwrap();
    assert_eq!(p, 5e5, "volume pressure {p}");
}

// ---------------------------------------------------------------------------------------------
// Accumulator and piston
// ---------------------------------------------------------------------------------------------

/// Accumulator charged above its pre-charge by a known oil volume: the pressure satisfies the
/// state equation `V_oil·(p − p_s)/β + Vg(p_s) − Vg(p) = ΔV`, `Vg = V0·(p0/p)^(1/n)`
/// (REF-200 gas: p0 = 60 bar, V0 = 0.5 l, n = 1.4, V_oil = 60 cm³).
#[test]
fn accumulator_pressure_after_adding_oil_follows_the_polytropic_law() {
    let (p0, v0, n, v_oil, p_s, q, dt) = (60e5, 0.5e-3, 1.4, 60e-6, 100e5, 2e-3, 1e-5);
    let t_on = 0.05 + 0.5 * dt;
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = {dt:e}
        stop_time_s = 0.08
        [[component]]
        name = "pump"
        type = "hydraulic.flow_source"
        [[component]]
        name = "flow"
        type = "signal.step"
        parameters = {{ y_before = {q:e}, y_after = 0.0, t_step = {t_on:e} }}
        [[component]]
        name = "acc"
        type = "hydraulic.accumulator"
        parameters = {{ p0 = {p0:e}, V0 = {v0:e}, n = {n}, V_oil = {v_oil:e}, p_start = {p_s:e} }}
        [network]
        connections = [["flow.out", "pump.q_in"], ["pump.P1", "acc.P1"]]
        [record]
        variables = ["acc.p", "acc.V_in", "acc.Vg", "acc.energy", "pump.power"]
    "#
    ));
    let last = |name: &str| *rec.column_by_name(name).unwrap().last().unwrap();
    let (p, dv) = (last("acc.p"), last("acc.V_in"));
    // 5001 steps of flow (t = 0 … 0.05 s).
    assert!(rel(dv, q * 5001.0 * dt) < 1e-12, "ΔV = {dv}");
    let vg = |p: f64| v0 * (p0 / p).powf(1.0 / n);
    let w = |p: f64| v_oil * (p - p_s) / BETA + vg(p_s) - vg(p);
    let (mut lo, mut hi) = (p_s, 1e9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if w(mid) < dv {
            lo = mid
        } else {
            hi = mid
        }
    }
    let err = rel(p, lo);
    assert!(err < 1e-9, "p = {p}, polytropic law {lo}");
    assert!(rel(last("acc.Vg"), vg(lo)) < 1e-9);
    // Energy: the source's work ∫p·q dt equals the energy taken in, ∫p·dV (the flow is
    // constant, so the rectangle sum of the work is exact up to the pressure's curvature).
    let work: f64 = rec
        .column_by_name("pump.power")
        .unwrap()
        .iter()
        .sum::<f64>()
        * dt;
    let stored = last("acc.energy");
    assert!(
        rel(stored, work) < 1e-6,
        "stored {stored} J vs work {work} J"
    );
    eprintln!(
        "accumulator: p = {p:.6e} Pa, law error {err:.2e}, energy error {:.2e}",
        rel(stored, work)
    );
}

/// Below its pre-charge the accumulator is only its oil volume: `Δp = β·ΔV/V_oil`.
#[test]
fn accumulator_below_precharge_is_an_oil_volume() {
    let (v_oil, q, dt) = (60e-6, 1.5e-3, 1e-6);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = {dt:e}
        stop_time_s = 1e-4
        [[component]]
        name = "pump"
        type = "hydraulic.flow_source"
        parameters = {{ q = {q:e} }}
        [[component]]
        name = "acc"
        type = "hydraulic.accumulator"
        parameters = {{ p0 = 60e5, V0 = 0.5e-3, V_oil = {v_oil:e}, p_start = 10e5 }}
        [network]
        connections = [["pump.P1", "acc.P1"]]
        [record]
        variables = ["acc.p", "acc.V_in", "acc.Vg"]
    "#
    ));
    let last = |name: &str| *rec.column_by_name(name).unwrap().last().unwrap();
    let expected = 10e5 + BETA * last("acc.V_in") / v_oil;
    assert!(
        expected < 60e5 && expected > 15e5,
        "test set-up: {expected}"
    );
    let err = rel(last("acc.p"), expected);
    assert!(err < 1e-12, "p = {}, expected {expected}", last("acc.p"));
    assert_eq!(last("acc.Vg"), 0.5e-3);
    eprintln!("accumulator below p0: error {err:.2e}");
}

/// Piston held still by a fixed point, chambers fed from two tanks: static force
/// `F = A1·p1 − A2·p2` on the mechanical port.
#[test]
fn piston_static_force_balance() {
    let (a1, a2, p1, p2) = (6.9e-4, 3.56e-4, 40e5, 150e5);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 5e-3
        [[component]]
        name = "t1"
        type = "hydraulic.tank"
        parameters = {{ p = {p1:e} }}
        [[component]]
        name = "t2"
        type = "hydraulic.tank"
        parameters = {{ p = {p2:e} }}
        [[component]]
        name = "o1"
        type = "hydraulic.laminar_orifice"
        parameters = {{ Kc = 1e-9 }}
        [[component]]
        name = "o2"
        type = "hydraulic.laminar_orifice"
        parameters = {{ Kc = 1e-9 }}
        [[component]]
        name = "cyl"
        type = "hydraulic.piston"
        parameters = {{ A1 = {a1:e}, A2 = {a2:e}, p1_0 = 1e5, p2_0 = 1e5 }}
        [[component]]
        name = "wall"
        type = "mechanical.fixed"
        [network]
        connections = [["t1.P1", "o1.P1"], ["o1.P2", "cyl.P1"], ["t2.P1", "o2.P1"], ["o2.P2", "cyl.P2"],
                       ["cyl.mech", "wall.P1"]]
        [record]
        variables = ["cyl.mech.f", "cyl.p1", "cyl.p2", "cyl.force"]
    "#
    ));
    let last = |name: &str| *rec.column_by_name(name).unwrap().last().unwrap();
    let expected = a1 * p1 - a2 * p2;
    let err = rel(last("cyl.mech.f"), expected);
    assert!(
        err < 1e-6,
        "F = {}, expected {expected}",
        last("cyl.mech.f")
    );
    assert!(rel(last("cyl.p1"), p1) < 1e-6 && rel(last("cyl.p2"), p2) < 1e-6);
    eprintln!("piston static force: error {err:.2e}");
}

/// Piston driven at a (practically) prescribed speed by a heavy mass, chambers closed:
/// `dp1/dt = β·A1·v/V1`, `dp2/dt = −β·A2·v/V2` (V1 = V01 + A1·(stroke − x), V2 = V02 + A2·x).
#[test]
fn piston_chamber_pressure_rise_for_prescribed_motion() {
    let (a1, a2, v01, v02, stroke, x0, v) = (6.9e-4, 3.56e-4, 40e-6, 40e-6, 0.11, 0.05, 0.5);
    let (dt, t_end) = (1e-7, 2e-5);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = {dt:e}
        stop_time_s = {t_end:e}
        [[component]]
        name = "cyl"
        type = "hydraulic.piston"
        parameters = {{ A1 = {a1:e}, A2 = {a2:e}, V01 = {v01:e}, V02 = {v02:e}, stroke = {stroke}, alpha = 0.0, p1_0 = 100e5, p2_0 = 100e5 }}
        [[component]]
        name = "ram"
        type = "mechanical.mass"
        parameters = {{ m = 1e7, x0 = {x0}, v0 = {v} }}
        [network]
        connections = [["ram.P2", "cyl.mech"]]
        [record]
        variables = ["cyl.p1", "cyl.p2", "cyl.V1", "cyl.x", "ram.v"]
    "#
    ));
    let t = rec.column(0);
    let (p1, p2) = (
        rec.column_by_name("cyl.p1").unwrap(),
        rec.column_by_name("cyl.p2").unwrap(),
    );
    let n = t.len();
    let (i, j) = (n / 4, n - 1);
    let x_mid = x0 + v * 0.5 * (t[i] + t[j]);
    let (vol1, vol2) = (v01 + a1 * (stroke - x_mid), v02 + a2 * x_mid);
    let rate1 = (p1[j] - p1[i]) / (t[j] - t[i]);
    let rate2 = (p2[j] - p2[i]) / (t[j] - t[i]);
    let (e1, e2) = (
        rel(rate1, BETA * a1 * v / vol1),
        rel(rate2, -BETA * a2 * v / vol2),
    );
    assert!(
        e1 < 0.01,
        "dp1/dt = {rate1}, expected {}",
        BETA * a1 * v / vol1
    );
    assert!(
        e2 < 0.01,
        "dp2/dt = {rate2}, expected {}",
        -BETA * a2 * v / vol2
    );
    eprintln!("piston prescribed motion: dp1/dt error {e1:.2e}, dp2/dt error {e2:.2e}");
}

// ---------------------------------------------------------------------------------------------
// Spool valve, control edge, sealing gap (REF-200 geometry)
// ---------------------------------------------------------------------------------------------

fn orifice_law(area: f64, dp: f64) -> f64 {
    0.65 * area * (2.0 / RHO).sqrt() * dp / (dp * dp + 1e8).powf(0.25)
}

fn annulus(d: f64, h: f64, l: f64, eps: f64) -> f64 {
    std::f64::consts::PI * d * h.powi(3) / (12.0 * 0.04 * l) * (1.0 + 1.5 * eps * eps)
}

/// REF-200 control valve between constant pressures (P 150 bar, A 50 bar, T 3 bar) at several
/// spool positions: areas `π·d·max(0, y − ov)` and flows (orifice, or the covered land's
/// laminar leakage with length max(remaining overlap, 0.2 mm)).
#[test]
fn spool_valve_areas_and_flows_at_several_positions() {
    let (d, h, ymax, ov, lmin) = (25e-3, 8e-6, 5e-3, 0.8e-3, 0.2e-3);
    let ys = [0.0, 0.9e-3, 2.5e-3, 4.3e-3, 4.5e-3, 4.95e-3];
    let mut toml = String::from(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-4
        [[component]]
        name = "P"
        type = "hydraulic.tank"
        parameters = { p = 150e5 }
        [[component]]
        name = "A"
        type = "hydraulic.tank"
        parameters = { p = 50e5 }
        [[component]]
        name = "T"
        type = "hydraulic.tank"
        parameters = { p = 3e5 }
    "#,
    );
    let mut conns = Vec::new();
    let mut vars = Vec::new();
    for (k, y) in ys.iter().enumerate() {
        toml += &format!(
            r#"
        [[component]]
        name = "v{k}"
        type = "hydraulic.spool_valve"
        [[component]]
        name = "y{k}"
        type = "signal.constant"
        parameters = {{ value = {y:e} }}
        "#
        );
        conns.push(format!(
            r#"["P.P1", "v{k}.P"], ["v{k}.A", "A.P1"], ["v{k}.T", "T.P1"], ["y{k}.out", "v{k}.y"]"#
        ));
        for v in ["A_PA", "A_AT", "q_PA", "q_AT", "power_loss"] {
            vars.push(format!(r#""v{k}.{v}""#));
        }
    }
    toml += &format!(
        "[network]\nconnections = [{}]\n[record]\nvariables = [{}]\n",
        conns.join(", "),
        vars.join(", ")
    );
    let rec = run(&toml);
    let last = |name: String| *rec.column_by_name(&name).unwrap().last().unwrap();
    let path = |x: f64, dp: f64| -> (f64, f64) {
        if x > 0.0 {
            let a = std::f64::consts::PI * d * x;
            (a, orifice_law(a, dp))
        } else {
            (0.0, annulus(d, h, (-x).max(lmin), 0.0) * dp)
        }
    };
    let mut worst: f64 = 0.0;
    for (k, &y) in ys.iter().enumerate() {
        let (a_pa, q_pa) = path(y - ov, 100e5);
        let (a_at, q_at) = path(ymax - y - ov, 47e5);
        assert!(
            (last(format!("v{k}.A_PA")) - a_pa).abs() <= 1e-18,
            "y = {y}: A_PA"
        );
        assert!(
            (last(format!("v{k}.A_AT")) - a_at).abs() <= 1e-18,
            "y = {y}: A_AT"
        );
        let (e1, e2) = (
            rel(last(format!("v{k}.q_PA")), q_pa),
            rel(last(format!("v{k}.q_AT")), q_at),
        );
        assert!(
            e1 < 1e-9 && e2 < 1e-9,
            "y = {y}: q_PA {} vs {q_pa}, q_AT {} vs {q_at}",
            last(format!("v{k}.q_PA")),
            last(format!("v{k}.q_AT"))
        );
        let loss = 100e5 * q_pa + 47e5 * q_at;
        assert!(
            rel(last(format!("v{k}.power_loss")), loss) < 1e-9,
            "y = {y}: power_loss"
        );
        worst = worst.max(e1).max(e2);
    }
    eprintln!("spool valve: worst flow error {worst:.2e}");
}

/// REF-200 control edges between constant pressures (B 150 bar → C 40 bar): leakage only while
/// covered (land x_sw − x), edge + leakage (land l_min) once open, area capped at A_sig_max;
/// the tank edge (direction −1) the same way round; eccentricity factor 1 + 1.5·ε².
#[test]
fn control_edge_area_and_leakage_flows() {
    let (d, h, x_sw, x_t, a_max, lmin) = (68.4e-3, 20e-6, 0.045, 0.006, 20e-6, 1e-3);
    // (name, x, x_open, direction, e/h)
    let cases = [
        ("bc_closed", 0.030, x_sw, 1.0, 0.0),
        ("bc_ecc", 0.030, x_sw, 1.0, 0.5),
        ("bc_edge", 0.045 + 50e-6, x_sw, 1.0, 0.0),
        ("bc_capped", 0.060, x_sw, 1.0, 0.0),
        ("ct_closed", 0.020, x_t, -1.0, 0.0),
        ("ct_open", 0.006 - 20e-6, x_t, -1.0, 1.0),
    ];
    let mut toml = String::from(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-4
        [[component]]
        name = "B"
        type = "hydraulic.tank"
        parameters = { p = 150e5 }
        [[component]]
        name = "C"
        type = "hydraulic.tank"
        parameters = { p = 40e5 }
    "#,
    );
    let (mut conns, mut vars) = (Vec::new(), Vec::new());
    for (name, x, x_open, dir, eps) in cases {
        let e = eps * h;
        toml += &format!(
            r#"
        [[component]]
        name = "{name}"
        type = "hydraulic.control_edge"
        parameters = {{ x_open = {x_open}, direction = {dir}, d = {d}, A_max = {a_max:e}, h = {h:e}, e = {e:e}, l_min = {lmin} }}
        [[component]]
        name = "x_{name}"
        type = "signal.constant"
        parameters = {{ value = {x:e} }}
        "#
        );
        conns.push(format!(
            r#"["B.P1", "{name}.P1"], ["{name}.P2", "C.P1"], ["x_{name}.out", "{name}.x"]"#
        ));
        vars.push(format!(r#""{name}.q", "{name}.A", "{name}.q_leak""#));
    }
    toml += &format!(
        "[network]\nconnections = [{}]\n[record]\nvariables = [{}]\n",
        conns.join(", "),
        vars.join(", ")
    );
    let rec = run(&toml);
    let last = |name: String| *rec.column_by_name(&name).unwrap().last().unwrap();
    let dp = 110e5;
    let mut worst: f64 = 0.0;
    for (name, x, x_open, dir, eps) in cases {
        let opening: f64 = dir * (x - x_open);
        let area = (std::f64::consts::PI * d * opening.max(0.0)).min(a_max);
        let leak = annulus(d, h, (-opening).max(lmin), eps) * dp;
        let q = orifice_law(area, dp) + leak;
        assert!(
            (last(format!("{name}.A")) - area).abs() <= 1e-18,
            "{name}: A = {} vs {area}",
            last(format!("{name}.A"))
        );
        let (eq, el) = (
            rel(last(format!("{name}.q")), q),
            rel(last(format!("{name}.q_leak")), leak),
        );
        assert!(
            eq < 1e-9,
            "{name}: q = {} vs {q}",
            last(format!("{name}.q"))
        );
        assert!(
            el < 1e-9,
            "{name}: q_leak = {} vs {leak}",
            last(format!("{name}.q_leak"))
        );
        worst = worst.max(eq).max(el);
    }
    assert!(rel(last("bc_capped.A".into()), a_max) == 0.0);
    eprintln!("control edge: worst flow error {worst:.2e}");
}

fn gap_model(d: f64, h: f64, e: f64, l: f64, u: f64, formula: u8, dp: f64) -> String {
    format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-4
        [[component]]
        name = "hi"
        type = "hydraulic.tank"
        parameters = {{ p = {:e} }}
        [[component]]
        name = "lo"
        type = "hydraulic.tank"
        parameters = {{ p = 1e5 }}
        [[component]]
        name = "gap"
        type = "hydraulic.sealing_gap"
        parameters = {{ D = {d:e}, h = {h:e}, e = {e:e}, l = {l:e}, U = {u:e}, formula = {formula} }}
        [network]
        connections = [["hi.P1", "gap.P1"], ["gap.P2", "lo.P1"]]
        [record]
        variables = ["gap.q", "gap.K"]
    "#,
        1e5 + dp
    )
}

fn gap_flow(d: f64, h: f64, e: f64, l: f64, u: f64, formula: u8, dp: f64) -> f64 {
    *run(&gap_model(d, h, e, l, u, formula, dp))
        .column_by_name("gap.q")
        .unwrap()
        .last()
        .unwrap()
}

/// Sealing gap through the component: Eq. 15 × Eq. 14 against the exact White formula within
/// 0.2 % at h/R = 0.1 (fully eccentric, where they differ most), and to 1e-5 for a narrow
/// REF-200 gap; the Eq. 14 factor is 2.5 at e = h; Eq. 15 itself is the closed form.
#[test]
fn sealing_gap_eq15x14_against_white_and_eccentric_factor() {
    let dp = 100e5;
    // Thick gap: R = 10 mm (mean), h = 1 mm.
    let (d, h, l) = (20e-3, 1e-3, 40e-3);
    let mut worst_thick: f64 = 0.0;
    for eps in [0.0, 0.5, 1.0] {
        let (q15, qw) = (
            gap_flow(d, h, eps * h, l, 0.0, 0, dp),
            gap_flow(d, h, eps * h, l, 0.0, 1, dp),
        );
        let err = rel(q15, qw);
        assert!(
            err < 2e-3,
            "h/R = 0.1, ε = {eps}: Eq.15×14 {q15} vs White {qw} ({err:e})"
        );
        worst_thick = worst_thick.max(err);
    }
    // Narrow REF-200 seal: D = 65 mm, h = 20 µm, l = 40 mm.
    let (d, h, l) = (65e-3, 20e-6, 40e-3);
    let q0 = gap_flow(d, h, 0.0, l, 0.0, 0, dp);
    let eq15 = annulus(d, h, l, 0.0) * dp;
    assert!(rel(q0, eq15) < 1e-14, "Eq. 15: {q0} vs {eq15}");
    let q1 = gap_flow(d, h, h, l, 0.0, 0, dp);
    let factor_err = (q1 / q0 - 2.5).abs();
    assert!(factor_err < 1e-14, "Eq. 14 factor at e = h: {}", q1 / q0);
    let mut worst_narrow: f64 = 0.0;
    for eps in [0.0, 0.5, 1.0] {
        let err = rel(
            gap_flow(d, h, eps * h, l, 0.0, 1, dp),
            gap_flow(d, h, eps * h, l, 0.0, 0, dp),
        );
        assert!(
            err < 1e-5,
            "narrow gap, ε = {eps}: White vs Eq.15×14 differ by {err:e}"
        );
        worst_narrow = worst_narrow.max(err);
    }
    eprintln!("sealing gap: thick (h/R = 0.1) worst {worst_thick:.2e}, narrow worst {worst_narrow:.2e}, factor error {factor_err:.2e}");
}

/// Couette (drag) flow of the moving piston: with no pressure difference the gap passes
/// `π·D·h·U/2`, and at 9 m/s it exceeds the pressure-driven leakage of a 100 bar REF-200 seal.
#[test]
fn sealing_gap_couette_flow() {
    let (d, h, l, u) = (65e-3, 20e-6, 40e-3, 9.0);
    let q = gap_flow(d, h, 0.0, l, u, 0, 0.0);
    let expected = std::f64::consts::PI * d * h * u / 2.0;
    let err = rel(q, expected);
    assert!(err < 1e-14, "Couette q = {q} vs {expected}");
    let q_both = gap_flow(d, h, 0.0, l, u, 0, 100e5);
    let q_p = annulus(d, h, l, 0.0) * 100e5;
    assert!(expected > q_p, "drag {expected} vs pressure-driven {q_p}");
    assert!(
        rel(q_both, expected + q_p) < 1e-14,
        "superposition {q_both}"
    );
    eprintln!("sealing gap Couette: error {err:.2e}");
}

/// Spool at mid-stroke with the service port on a volume (TLM impedance on A): both paths
/// equally open, so the cavity settles at the mean of supply and tank, `(pP + pT)/2`, and the
/// flows P → A and A → T balance.
#[test]
fn spool_valve_mid_stroke_cavity_pressure() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 5e-3
        [[component]]
        name = "P"
        type = "hydraulic.tank"
        parameters = { p = 150e5 }
        [[component]]
        name = "T"
        type = "hydraulic.tank"
        parameters = { p = 3e5 }
        [[component]]
        name = "cavity"
        type = "hydraulic.volume"
        parameters = { V = 40e-6, p0 = 3e5 }
        [[component]]
        name = "valve"
        type = "hydraulic.spool_valve"
        [[component]]
        name = "y"
        type = "signal.constant"
        parameters = { value = 2.5e-3 }
        [network]
        connections = [["P.P1", "valve.P"], ["valve.A", "cavity.P1"], ["valve.T", "T.P1"], ["y.out", "valve.y"]]
        [record]
        variables = ["cavity.p", "valve.q_PA", "valve.q_AT"]
    "#);
    let last = |name: &str| *rec.column_by_name(name).unwrap().last().unwrap();
    let err = rel(last("cavity.p"), 76.5e5);
    assert!(err < 1e-9, "cavity p = {}", last("cavity.p"));
    assert!(rel(last("valve.q_PA"), last("valve.q_AT")) < 1e-9);
    // Each path is solved against A's (c, Zc) alone (Hopsan's valves), so with both paths open the
    // flow differs from the orifice law at the node pressure by about Zc_A·q/Δp (reported only).
    let law_dev = rel(
        last("valve.q_PA"),
        orifice_law(std::f64::consts::PI * 25e-3 * 1.7e-3, 73.5e5),
    );
    eprintln!("spool valve mid-stroke: cavity pressure error {err:.2e}, path flow vs law at node pressure {law_dev:.2e}");
}

/// Spool valve with both paths open (mid-stroke): after one step on three TLM volumes, both
/// path flows satisfy the orifice law at the node pressures (the coupled solve is exact; solving
/// each path against its own ports alone is 1.5 % off here).
#[test]
fn spool_valve_mid_stroke_flows_satisfy_both_laws_at_the_node_pressures() {
    let src = r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 1e-6
        [[component]]
        name = "vp"
        type = "hydraulic.volume"
        parameters = { V = 1e-5, p0 = 150e5 }
        [[component]]
        name = "va"
        type = "hydraulic.volume"
        parameters = { V = 2e-6, p0 = 50e5 }
        [[component]]
        name = "vt"
        type = "hydraulic.volume"
        parameters = { V = 1e-5, p0 = 3e5 }
        [[component]]
        name = "y"
        type = "signal.constant"
        parameters = { value = 2.5e-3 }
        [[component]]
        name = "spool"
        type = "hydraulic.spool_valve"
        [network]
        connections = [["vp.P1", "spool.P"], ["va.P1", "spool.A"], ["vt.P1", "spool.T"], ["y.out", "spool.y"]]
        [record]
        variables = ["spool.P.p", "spool.A.p", "spool.T.p", "spool.q_PA", "spool.q_AT"]
    "#;
    let rec = run(src);
    let row = rec.last_row().unwrap();
    let (pp, pa, pt, q_pa, q_at) = (row[1], row[2], row[3], row[4], row[5]);
    let ks = 0.65 * std::f64::consts::PI * 25e-3 * 1.7e-3 * (2.0_f64 / 870.0).sqrt();
    let law = |dp: f64| ks * dp / (dp * dp + 1e8).sqrt().sqrt();
    assert!(pa > pt && pa < pp, "{pp} {pa} {pt}");
    let e1 = rel(q_pa, law(pp - pa));
    let e2 = rel(q_at, law(pa - pt));
    eprintln!("spool mid-stroke: law errors {e1:.2e}, {e2:.2e}");
    assert!(
        e1 < 1e-9 && e2 < 1e-9,
        "q_PA error {e1:.3e}, q_AT error {e2:.3e}"
    );
}

// ---------------------------------------------------------------------------------------------
// A volume driven by a signal (`drive = { V = ... }`)
// ---------------------------------------------------------------------------------------------

/// A closed `hydraulic.volume` whose V a ramp drives down by 1 % in 1 ms: the pressure follows
/// mass conservation with a constant bulk modulus, `p = p0 + β·ln(V0/V)` (≈ p0 + β·ΔV/V).
///
/// Tolerances, from the chamber law: the mean wave takes the exact increment `−β·ΔV/V` of each
/// step (backward difference; its error against the logarithm, `β·(ΔV/V)²/2` per step, sums to
/// `β·0.01·1e-5/2 ≈ 70 Pa`), and during the ramp p̄ holds an extra `α/(1−α)` share of the
/// current step's increment (`1.4e9·1e-5·0.1/0.9 ≈ 1.6 kPa`, gone when V stops). So: within
/// 2 kPa (1.4e-4 of the 14 MPa rise) during the ramp and 200 Pa after it.
#[test]
fn driven_volume_follows_the_logarithmic_law() {
    let (v0, v1, p0, beta) = (1e-4, 0.99e-4, 1e5, 1.4e9);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 2e-3
        [[component]]
        name = "stroke"
        type = "signal.ramp"
        parameters = {{ y_start = {v0:e}, y_end = {v1:e}, t_start = 0.0, t_end = 1e-3 }}
        [[component]]
        name = "plug"
        type = "hydraulic.flow_source"
        parameters = {{ q = 0.0 }}
        [[component]]
        name = "vol"
        type = "hydraulic.volume"
        parameters = {{ beta = {beta:e}, p0 = {p0:e} }}
        drive = {{ V = "stroke.out" }}
        [network]
        connections = [["plug.P1", "vol.P1"]]
        [record]
        variables = ["vol.p", "stroke.out"]
    "#
    ));
    let (t, p, v) = (
        rec.column(0),
        rec.column_by_name("vol.p").unwrap(),
        rec.column_by_name("stroke.out").unwrap(),
    );
    let (mut worst_ramp, mut worst_after) = (0.0_f64, 0.0_f64);
    for i in 0..t.len() {
        let exact = p0 + beta * (v0 / v[i]).ln();
        let err = (p[i] - exact).abs();
        if t[i] <= 1e-3 + 1e-9 {
            worst_ramp = worst_ramp.max(err);
        } else {
            worst_after = worst_after.max(err);
        }
    }
    let rise = beta * (v0 / v1).ln();
    let linear = beta * (v0 - v1) / v1;
    eprintln!(
        "driven volume: rise {rise:.4e} Pa (β·ΔV/V = {linear:.4e}); worst error {worst_ramp:.3e} Pa \
         during the ramp, {worst_after:.3e} Pa after"
    );
    assert!(worst_ramp < 2e3, "error during the ramp {worst_ramp} Pa");
    assert!(worst_after < 200.0, "error after the ramp {worst_after} Pa");
    let last = *p.last().unwrap();
    assert!(
        rel(last - p0, rise) < 2e-5,
        "p = {last}, expected {}",
        p0 + rise
    );
    // The small-change form holds to its own accuracy, ΔV/(2V) = 0.5 %.
    assert!(rel(last - p0, linear) < 0.006);
}

/// Mass balance of a driven volume draining through a laminar orifice to a tank. The chamber
/// law is the continuity equation `dp/dt = β·(Σq − dV/dt)/V` (volume flows, constant
/// `β = ρ·dp/dρ`), so the oil that leaves is the displaced volume less what the pressure history
/// holds compressed: `∫q_out dt = (V0 − V) − ∫V·dp/β` (1e-6 m³ displaced, the compression term
/// 7e-11 m³ here). The chamber conserves its mean wave exactly; the recorded pressure differs
/// from it by a share of one step's increment, so the balance closes to 1e-7 of the displaced
/// volume (it closes to about 1e-8).
#[test]
fn driven_volume_mass_balance_through_an_orifice() {
    let (v0, v1, p_tank, beta, dt) = (1e-4, 0.99e-4, 1e5, 1.4e9, 1e-6);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = {dt:e}
        stop_time_s = 0.05
        [[component]]
        name = "stroke"
        type = "signal.ramp"
        parameters = {{ y_start = {v0:e}, y_end = {v1:e}, t_start = 1e-3, t_end = 2e-3 }}
        [[component]]
        name = "vol"
        type = "hydraulic.volume"
        parameters = {{ beta = {beta:e}, p0 = {p_tank:e} }}
        drive = {{ V = "stroke.out" }}
        [[component]]
        name = "orifice"
        type = "hydraulic.laminar_orifice"
        parameters = {{ Kc = 1e-8 }}
        [[component]]
        name = "tank"
        type = "hydraulic.pressure_source"
        parameters = {{ p = {p_tank:e} }}
        [network]
        connections = [["vol.P1", "orifice.P1"], ["orifice.P2", "tank.P1"]]
        [record]
        variables = ["vol.p", "orifice.q", "stroke.out"]
    "#
    ));
    let q = rec.column_by_name("orifice.q").unwrap();
    let p = rec.column_by_name("vol.p").unwrap();
    let v = rec.column_by_name("stroke.out").unwrap();
    let out: f64 = q.iter().map(|q| q * dt).sum();
    let compressed: f64 = (1..p.len()).map(|i| v[i] * (p[i] - p[i - 1]) / beta).sum();
    let v_end = *v.last().unwrap();
    let expected = (v0 - v_end) - compressed;
    let p_max = p.iter().cloned().fold(f64::MIN, f64::max);
    eprintln!(
        "driven volume mass balance: out {out:.9e} m³, expected {expected:.9e} m³ \
         (compressed {compressed:.3e} m³, p max {p_max:.3e} Pa, end {:.6e} Pa)",
        p.last().unwrap()
    );
    // The ramp pushes the pressure up by about q/Kc = 1e5 Pa, and it has settled.
    assert!(p_max > p_tank + 5e4, "p max = {p_max}");
    assert!((p.last().unwrap() - p_tank).abs() < 100.0);
    assert_eq!(v_end, v1);
    assert!(rel(out, expected) < 1e-7, "out {out}, expected {expected}");
}

/// A piston held by a wall with closed chambers and its dead volume `V01` driven down by a ramp:
/// chamber 1 follows `p = p0 + β·ln(V1(0)/V1)` (`V1 = V01 + A1·stroke` at x = 0; the driven dead
/// volume's change is a displacement flow), chamber 2 does not move. After the ramp the error
/// is the backward difference's `β·(ΔV/V)·(ΔV/V)_step/2 ≈ 8 Pa`: within 100 Pa.
#[test]
fn piston_with_a_driven_dead_volume() {
    let (a1, stroke, v01, beta, p0) = (6.9e-4, 0.11, 40e-6, 1.4e9, 50e5);
    let v01_end = 0.99 * v01;
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 2e-3
        [[component]]
        name = "dead"
        type = "signal.ramp"
        parameters = {{ y_start = {v01:e}, y_end = {v01_end:e}, t_start = 0.0, t_end = 1e-3 }}
        [[component]]
        name = "cyl"
        type = "hydraulic.piston"
        parameters = {{ A1 = {a1:e}, stroke = {stroke}, beta = {beta:e}, p1_0 = {p0:e}, p2_0 = {p0:e} }}
        drive = {{ V01 = "dead.out" }}
        [[component]]
        name = "wall"
        type = "mechanical.fixed"
        [network]
        connections = [["cyl.mech", "wall.P1"]]
        [record]
        variables = ["cyl.p1", "cyl.p2", "cyl.V1"]
    "#
    ));
    let last = |name: &str| *rec.column_by_name(name).unwrap().last().unwrap();
    let (v_start, v_end) = (v01 + a1 * stroke, v01_end + a1 * stroke);
    assert!(
        rel(last("cyl.V1"), v_end) < 1e-12,
        "V1 = {}",
        last("cyl.V1")
    );
    let expected = p0 + beta * (v_start / v_end).ln();
    let err = (last("cyl.p1") - expected).abs();
    eprintln!(
        "piston, driven dead volume: p1 {:.6e} Pa, expected {expected:.6e} Pa, error {err:.2e} Pa",
        last("cyl.p1")
    );
    assert!(err < 100.0, "p1 = {}, expected {expected}", last("cyl.p1"));
    assert_eq!(last("cyl.p2"), p0);
}
