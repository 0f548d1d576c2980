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
    let rec = run(&format!(r#"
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
    "#));
    let p = rec.column_by_name("vol.p").unwrap();
    let t = rec.column(0);
    let n = p.len();
    let slope = (p[n - 1] - p[n / 2]) / (t[n - 1] - t[n / 2]);
    let expected = beta * q / v;
    assert!(rel(slope, expected) < 0.01, "dp/dt = {slope}, expected {expected}");
}
