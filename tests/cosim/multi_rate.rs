//! Multi-rate stepping: the elastic tube of `two_way_compliance` run with one and with four
//! structure sub-steps per network step. The network step is set at or below the structure's
//! stable step so that `k = 1` is allowed; the structure's step is then `Δt_n` or `Δt_n/4`.
//! Sub-stepping only refines the structure's time integration (the exchange with the network
//! stays once per network step), so the two runs must agree within 0.5 % in the quasi-static
//! pressure rise `dp/dD` (each also within 2 % of the Lamé closed form, see
//! `two_way_compliance`) and in the period of the dynamic part: the breathing of the tube and
//! the oil (about 87 kHz) that the rod's start excites, seen in `p` less its linear fit in time.

use super::common::{column, replace_once, run, slope, upward_crossings};
use super::two_way_compliance::pressure_rise;

const MODEL: &str = include_str!("two_way_compliance.toml");
/// Network step [s]: below the tube's stable step.
const DT_NETWORK: f64 = 2e-7;

/// The model with the network step `DT_NETWORK` and `k` structure sub-steps.
fn with_substeps(k: u32) -> String {
    let from = "time_step_s = 1e-6\nstop_time_s = 1e-3\nrecord_interval_s = 1e-6\n";
    replace_once(
        MODEL,
        from,
        &format!(
            "time_step_s = {DT_NETWORK:e}\nstop_time_s = 1e-3\nrecord_interval_s = {DT_NETWORK:e}\n\n\
             [cosim]\nstructure_substeps = {k}\n"
        ),
    )
}

#[test]
fn one_and_four_structure_substeps_agree() {
    let mut rates = Vec::new();
    let mut periods = Vec::new();
    for k in [1, 4] {
        let (built, report) = run(&with_substeps(k));
        assert_eq!(report.substeps, k);
        let (measured, closed, _) = pressure_rise(&built.simulation);
        let a = &report.audits[0];
        eprintln!(
            "multi_rate: k = {k}, structure step {:.3e} s (stable {:.3e} s): dp/dD = {measured:.6e} Pa/m³, \
             closed form {closed:.6e} ({:+.3} %), coupling residual {:.3e} relative",
            report.structure_time_step_s,
            report.structure_stable_step_s,
            100.0 * (measured / closed - 1.0),
            a.residual_relative
        );
        assert!((measured / closed - 1.0).abs() < 0.02);
        rates.push(measured);
        // The tube's breathing about the ramp: p less its linear fit in time.
        let sim = &built.simulation;
        let t = column(sim, "time_s");
        let p = column(sim, "column.p");
        let from = t.iter().position(|&s| s >= 1e-4).unwrap();
        let (t, p) = (&t[from..], &p[from..]);
        let b = slope(t, p);
        let (mt, mp) = (
            t.iter().sum::<f64>() / t.len() as f64,
            p.iter().sum::<f64>() / p.len() as f64,
        );
        let r: Vec<f64> = t
            .iter()
            .zip(p)
            .map(|(t, p)| p - mp - b * (t - mt))
            .collect();
        let rms = (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
        let up = upward_crossings(t, &r, 0.0);
        let period = (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64;
        eprintln!(
            "multi_rate: k = {k}: breathing rms {rms:.5e} Pa, period {period:.5e} s ({} crossings)",
            up.len()
        );
        assert!(up.len() > 20, "{} crossings of the breathing", up.len());
        periods.push(period);
    }
    let d = rates[1] / rates[0] - 1.0;
    eprintln!("multi_rate: k = 4 against k = 1: {:+.4} %", 100.0 * d);
    assert!(
        d.abs() < 5e-3,
        "dp/dD with k = 1 {:e}, with k = 4 {:e}",
        rates[0],
        rates[1]
    );
    let dp = periods[1] / periods[0] - 1.0;
    eprintln!(
        "multi_rate: breathing period, k = 4 against k = 1: {:+.4} %",
        100.0 * dp
    );
    assert!(
        dp.abs() < 5e-3,
        "breathing period with k = 1 {:e} s, with k = 4 {:e} s",
        periods[0],
        periods[1]
    );
}

/// The elastic REF-200 (`models/ref200-elastic.toml`, 5 408 hexes) over whole working cycles
/// with the structure at 2e-7 s: one sub-step per network step (network at 2e-7 s) against four
/// (network at 8e-7 s). Impact frequency and impact energy (from the piston's speed and by Eq. 19
/// from the tool gauge) agree within 0.5 % (issue: co-simulation, verification 4). Start-up is
/// cut at 0.06 s (the blows after the first are periodic to 0.02 % in the network model), so
/// 0.195 s holds three blows after it.
///
/// Long: 5·10⁹ element-cycles per run, about 47 minutes each on this 2-core machine (the two
/// runs go in parallel). Measured 2026-12-23 (the same two models through `percussim run`):
/// frequency 20.9123 / 20.9126 Hz (+0.0017 %), ½mv² 381.884 / 381.842 J (−0.011 %), Eq. 19
/// 375.863 / 375.826 J (−0.0098 %), coupling residuals ≤ 0.046 %. Run it with
///
///     cargo test --release -p percussim-tests --test verification -- --ignored --nocapture whole_cycles
#[test]
#[ignore = "long: about 47 minutes (two elastic REF-200 runs of 0.195 s)"]
fn the_elastic_hammer_over_whole_cycles_agrees_with_one_and_four_substeps() {
    use percussim_core::analysis::hammer_results;
    use percussim_core::model::BuiltModel;
    const ELASTIC: &str = include_str!("../../models/ref200-elastic.toml");
    let model = |dt: f64, k: u32| {
        let lines = format!("time_step_s = {dt:e}\nstop_time_s = 0.195\n");
        let edited = replace_once(ELASTIC, "time_step_s = 1e-6\nstop_time_s = 0.4\n", &lines);
        let edited = replace_once(&edited, "startup_time_s = 0.1\n", "startup_time_s = 0.06\n");
        // One thread each: the two runs go in parallel.
        replace_once(&edited, "threads = 2\n", "threads = 1\n")
            + &format!("\n[cosim]\nstructure_substeps = {k}\n")
    };
    let (one, four) = std::thread::scope(|s| {
        let one = s.spawn(|| run(&model(2e-7, 1)));
        let four = s.spawn(|| run(&model(8e-7, 4)));
        (one.join().unwrap(), four.join().unwrap())
    });
    let summary = |built: &BuiltModel| hammer_results(&built.simulation).unwrap().summary;
    let (a, b) = (summary(&one.0), summary(&four.0));
    for (k, (_, report)) in [(1, &one), (4, &four)] {
        assert_eq!(report.substeps, k);
        assert!((report.structure_time_step_s / 2e-7 - 1.0).abs() < 1e-12);
        for c in &report.audits {
            eprintln!(
                "whole cycles, k = {k}: coupling {:<16} residual {:.2e} relative of {:.3e} J",
                c.name, c.residual_relative, c.throughput_j
            );
            assert!(c.residual_relative.abs() < 5e-3, "{}", c.name);
        }
    }
    let rows = [
        (
            "impact frequency [Hz]",
            a.impact_frequency_Hz,
            b.impact_frequency_Hz,
        ),
        (
            "impact energy, ½mv² [J]",
            a.impact_energy_kinetic_J,
            b.impact_energy_kinetic_J,
        ),
        (
            "impact energy, Eq. 19 [J]",
            a.impact_energy_stress_J.unwrap(),
            b.impact_energy_stress_J.unwrap(),
        ),
    ];
    eprintln!(
        "whole cycles: {} / {} blows after start-up",
        a.n_impacts, b.n_impacts
    );
    for (name, x, y) in rows {
        eprintln!(
            "whole cycles: {name:<26} k = 1: {x:.6e}, k = 4: {y:.6e} ({:+.4} %)",
            100.0 * (y / x - 1.0)
        );
    }
    assert!(a.n_impacts >= 3 && b.n_impacts >= 3);
    for (name, x, y) in rows {
        assert!((y / x - 1.0).abs() < 5e-3, "{name}: {x} vs {y}");
    }
}
