//! REF-200 consistency (issue 3): steady cycling, energy audit, trends with supply pressure,
//! time-step convergence. Each case runs the full 0.4 s of the reference model.

use percussim_core::analysis::{hammer_results, HammerResults};
use percussim_core::model::Model;

const REF200: &str = include_str!("../../models/ref200.toml");

fn run_ref200(overrides: &[&str]) -> HammerResults {
    let registry = percussim_components::builtin_registry();
    let mut model = Model::parse(REF200, "ref200.toml").unwrap_or_else(|e| panic!("{e}"));
    for o in overrides {
        model.set_parameter(o).unwrap_or_else(|e| panic!("{e}"));
    }
    let mut built = model.build(&registry).unwrap_or_else(|e| panic!("{e}"));
    built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    hammer_results(&built.simulation).expect("REF-200 has an [analysis] table")
}

fn with_dt(dt: f64) -> HammerResults {
    let registry = percussim_components::builtin_registry();
    assert!(
        REF200.contains("time_step_s = 1e-6\n"),
        "the model's time step line changed; update this test"
    );
    let src = REF200.replace("time_step_s = 1e-6\n", &format!("time_step_s = {dt:e}\n"));
    let mut built = Model::parse(src, "ref200.toml")
        .unwrap()
        .build(&registry)
        .unwrap();
    built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap();
    hammer_results(&built.simulation).unwrap()
}

#[test]
fn cycles_steadily_and_its_energy_audit_closes() {
    let r = run_ref200(&[]);
    let s = &r.summary;
    assert!(s.n_impacts >= 5, "{} impacts after start-up", s.n_impacts);
    // Impact intervals vary < 2 % over the cycles after start-up.
    assert!(
        s.impact_interval_spread < 0.02,
        "interval spread {}",
        s.impact_interval_spread
    );
    // The machine class of REF-200 (a 200 kg class hammer): 15–25 Hz, 250–500 J, 50–80 l/min.
    assert!(
        (15.0..=25.0).contains(&s.impact_frequency_Hz),
        "{} Hz",
        s.impact_frequency_Hz
    );
    assert!(
        (250.0..=500.0).contains(&s.impact_energy_J),
        "{} J",
        s.impact_energy_J
    );
    assert!(
        (50.0..=80.0).contains(&s.supply_flow_lpm),
        "{} l/min",
        s.supply_flow_lpm
    );
    assert!(
        s.stroke_m > 0.045 && s.stroke_m < 0.110 + 1e-3,
        "stroke {} m passes x_sw, stays below the cushion",
        s.stroke_m
    );
    assert!(s.efficiency > 0.0 && s.efficiency < 1.0);
    // Energy: source = impacts + losses + stored (+ returned to tank) within 2 %.
    let a = &r.energy_audit;
    eprintln!(
        "REF-200: {:.3} Hz, {:.2} J, spread {:.4} %, audit residual {:.3} %",
        s.impact_frequency_Hz,
        s.impact_energy_J,
        s.impact_interval_spread * 100.0,
        a.residual_relative * 100.0
    );
    assert!(
        a.residual_relative.abs() < 0.02,
        "audit residual {:.3} % of {:.1} J",
        a.residual_relative * 100.0,
        a.supply_J
    );
    assert!(
        a.impacts_J > 0.3 * a.supply_J,
        "impacts {} of {}",
        a.impacts_J,
        a.supply_J
    );
}

#[test]
fn impact_energy_and_frequency_rise_with_supply_pressure() {
    let low = run_ref200(&["supply.p=100e5"]).summary;
    let high = run_ref200(&["supply.p=150e5"]).summary;
    assert!(low.n_impacts >= 3 && high.n_impacts >= 3);
    eprintln!(
        "REF-200 100 → 150 bar: {:.2} → {:.2} J, {:.3} → {:.3} Hz",
        low.impact_energy_J,
        high.impact_energy_J,
        low.impact_frequency_Hz,
        high.impact_frequency_Hz
    );
    assert!(
        high.impact_energy_J > low.impact_energy_J * 1.05,
        "{} J vs {} J",
        high.impact_energy_J,
        low.impact_energy_J
    );
    assert!(
        high.impact_frequency_Hz > low.impact_frequency_Hz * 1.02,
        "{} Hz vs {} Hz",
        high.impact_frequency_Hz,
        low.impact_frequency_Hz
    );
}

#[test]
fn halving_the_time_step_changes_frequency_and_energy_by_less_than_one_percent() {
    let (coarse, fine) = std::thread::scope(|s| {
        let a = s.spawn(|| with_dt(1e-6));
        let b = s.spawn(|| with_dt(0.5e-6));
        (a.join().unwrap(), b.join().unwrap())
    });
    let (c, f) = (&coarse.summary, &fine.summary);
    let df = (c.impact_frequency_Hz / f.impact_frequency_Hz - 1.0).abs();
    let dw = (c.impact_energy_J / f.impact_energy_J - 1.0).abs();
    eprintln!(
        "REF-200 Δt 1 µs → 0.5 µs: frequency {:.4} %, energy {:.4} %",
        df * 100.0,
        dw * 100.0
    );
    assert!(
        df < 0.01,
        "frequency {} Hz vs {} Hz ({:.3} %)",
        c.impact_frequency_Hz,
        f.impact_frequency_Hz,
        df * 100.0
    );
    assert!(
        dw < 0.01,
        "energy {} J vs {} J ({:.3} %)",
        c.impact_energy_J,
        f.impact_energy_J,
        dw * 100.0
    );
}
