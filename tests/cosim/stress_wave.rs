//! Stress wave (issue: co-simulation, verification 3): `models/ref200-elastic.toml` — the
//! elastic FE piston hits the elastic FE tool — started 0.5 mm above the tool at 8.7 m/s (the
//! REF-200 impact speed) and run through one blow. The impact energy by Eq. 19 from the gauge
//! stress, `W = A·c0/E·∫σ² dt`, is within 3 % of `½·m·v²` of the piston just before impact (the
//! stepped piston keeps some of its energy as rebound and ringing, and the chamber pressure
//! brakes it during the blow), and the pulse, measured at half its peak, lasts `2·L_p/c0`
//! within 5 %. The rock under the tool is a dashpot of the tool's impedance, so the gauge sees
//! the incident pulse alone.

use percussim_core::analysis::hammer::impact_energy_from_stress;
use percussim_core::model::Model;

use super::common::{column, couple};

const MODEL: &str = include_str!("../../models/ref200-elastic.toml");
/// The piston's mass [kg] and length [m] (0.13 + 0.125 + 0.128382).
const M: f64 = 10.0;
const L_P: f64 = 0.383_381_778_097_453;
/// The tool's section [m²] and steel [Pa, kg/m³].
const A: f64 = 3.318_532_431_344_766e-3;
const E: f64 = 2.1e11;
const RHO: f64 = 7850.0;

/// The model started just before a blow: the piston 0.5 mm up, moving down at `v0`, recorded at
/// every network step for 0.6 ms.
fn just_before_impact(v0: f64) -> String {
    with_network_step(v0, None)
}

/// [`just_before_impact`] with the network step `dt` and the structure sub-steps `k`, recorded
/// every `dt` (`None`: the model's 1 µs and its default sub-steps, recorded every 1 µs).
fn with_network_step(v0: f64, dt_k: Option<(f64, u32)>) -> String {
    let rear = "  { radius_m = 0.031222906424080, length_m = 0.128381778097453, axial_divisions = 13 },  # rear stem Ø61.6\n] }\n";
    let run = "stop_time_s = 0.4\nrecord_interval_s = 2e-6";
    assert_eq!(
        MODEL.matches(rear).count(),
        1,
        "the piston's mesh line changed"
    );
    assert_eq!(MODEL.matches(run).count(), 1, "the run lines changed");
    MODEL
        .replace(
            rear,
            &format!(
                "{rear}offset_m = [0.0, 0.0, 0.0005]\ninitial_velocity_m_s = [0.0, 0.0, {v0}]\n"
            ),
        )
        .replace(
            run,
            &match dt_k {
                None => "stop_time_s = 6e-4\nrecord_interval_s = 1e-6".to_string(),
                Some((dt, _)) => format!("stop_time_s = 6e-4\nrecord_interval_s = {dt:e}"),
            },
        )
        .replace(
            "time_step_s = 1e-6\n",
            &match dt_k {
                None => "time_step_s = 1e-6\n".to_string(),
                Some((dt, _)) => format!("time_step_s = {dt:e}\n"),
            },
        )
        + &match dt_k {
            None => String::new(),
            Some((_, k)) => format!("\n[cosim]\nstructure_substeps = {k}\n"),
        }
}

/// One blow's Eq. 19 energy [J] and pulse length at half the peak [s].
fn blow(source: String) -> (f64, f64, f64) {
    let model = Model::parse(source, "ref200-elastic.toml").unwrap_or_else(|e| panic!("{e}"));
    let mut built = couple(&model).unwrap_or_else(|e| panic!("{e}"));
    let stop = built.stop_time_s;
    built
        .simulation
        .run_until(stop, &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let sim = &built.simulation;
    let (t, sigma) = (column(sim, "time_s"), column(sim, "gauge.value"));
    let x = column(sim, "x_piston.value");
    let hit = x
        .iter()
        .position(|&x| x <= 1e-6)
        .expect("the piston reaches the tool");
    let energy = impact_energy_from_stress(&t, &sigma, &[t[hit]], A, E, RHO)[0];
    let peak = sigma.iter().fold(0.0f64, |m, &s| m.min(s));
    let above: Vec<usize> = (0..sigma.len())
        .filter(|&i| sigma[i] < 0.5 * peak)
        .collect();
    (energy, t[*above.last().unwrap()] - t[above[0]], t[hit])
}

/// Multi-rate on the elastic model (issue: verification 4, one blow): the structure at its
/// 2e-7 s step with one sub-step per network step (network at 2e-7 s) and with four (network
/// at 8e-7 s) gives the same blow: Eq. 19 energy and pulse length within 0.5 %.
#[test]
fn one_and_four_substeps_give_the_same_blow() {
    let (e1, d1, t1) = blow(with_network_step(-8.7, Some((2e-7, 1))));
    let (e4, d4, t4) = blow(with_network_step(-8.7, Some((8e-7, 4))));
    eprintln!(
        "stress wave multi-rate: k = 1: {e1:.3} J, pulse {:.2} µs, hit at {:.2} µs; k = 4: {e4:.3} J \
         ({:+.3} %), pulse {:.2} µs ({:+.3} %), hit at {:.2} µs",
        d1 * 1e6,
        t1 * 1e6,
        100.0 * (e4 / e1 - 1.0),
        d4 * 1e6,
        100.0 * (d4 / d1 - 1.0),
        t4 * 1e6
    );
    assert!((e4 / e1 - 1.0).abs() < 5e-3);
    assert!(
        (d4 / d1 - 1.0).abs() < 5e-3 + 1.6e-6 / d1,
        "sampled at 0.8 µs"
    );
}

#[test]
fn the_tool_gauge_sees_the_pistons_kinetic_energy_in_a_pulse_two_piston_lengths_long() {
    let model = Model::parse(just_before_impact(-8.7), "ref200-elastic.toml")
        .unwrap_or_else(|e| panic!("{e}"));
    let mut built = couple(&model).unwrap_or_else(|e| panic!("{e}"));
    let stop = built.stop_time_s;
    built
        .simulation
        .run_until(stop, &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let sim = &built.simulation;
    let (t, sigma) = (column(sim, "time_s"), column(sim, "gauge.value"));
    let (x, v) = (column(sim, "x_piston.value"), column(sim, "v_piston.value"));
    // The blow: the impact face reaches the tool (x = 0); the speed is the last one before.
    let hit = x
        .iter()
        .position(|&x| x <= 1e-6)
        .expect("the piston reaches the tool");
    let v_impact = -v[hit - 1];
    let kinetic = 0.5 * M * v_impact * v_impact;
    let energy = impact_energy_from_stress(&t, &sigma, &[t[hit]], A, E, RHO)[0];
    // Pulse length at half the peak compression.
    let peak = sigma.iter().fold(0.0f64, |m, &s| m.min(s));
    let above: Vec<usize> = (0..sigma.len())
        .filter(|&i| sigma[i] < 0.5 * peak)
        .collect();
    let (first, last) = (above[0], *above.last().unwrap());
    assert!(
        (first..=last).all(|i| sigma[i] < 0.0),
        "one compressive pulse"
    );
    let duration = t[last] - t[first];
    let c0 = (E / RHO).sqrt();
    let expected = 2.0 * L_P / c0;
    let audits = &sim_report(&built).audits;
    eprintln!(
        "stress wave: v = {v_impact:.4} m/s, ½mv² = {kinetic:.2} J, Eq. 19 {energy:.2} J ({:+.2} %); \
         peak {:.1} MPa (ρ·c0·v/2 = {:.1} MPa); pulse {:.1} µs vs 2L_p/c0 = {:.1} µs ({:+.2} %)",
        100.0 * (energy / kinetic - 1.0),
        -peak / 1e6,
        RHO * c0 * v_impact / 2.0 / 1e6,
        duration * 1e6,
        expected * 1e6,
        100.0 * (duration / expected - 1.0)
    );
    assert!(
        (energy / kinetic - 1.0).abs() < 0.03,
        "{energy} J vs {kinetic} J"
    );
    assert!(
        (duration / expected - 1.0).abs() < 0.05,
        "{duration} s vs {expected} s"
    );
    // Equal impedances: the peak is ρ·c0·v/2 (within the piston's steps' ±5 % of impedance).
    assert!((-peak / (RHO * c0 * v_impact / 2.0) - 1.0).abs() < 0.1);
    for a in audits {
        eprintln!(
            "stress wave: coupling {:<16} residual {:.2e} relative of {:.3e} J",
            a.name, a.residual_relative, a.throughput_j
        );
        assert!(
            a.residual_relative.abs() < 5e-3,
            "{}: {}",
            a.name,
            a.residual_relative
        );
    }
}

fn sim_report(built: &percussim_core::model::BuiltModel) -> percussim_core::cosim::CouplerReport {
    built
        .simulation
        .hook::<percussim_core::cosim::Coupler>()
        .expect("coupled")
        .report()
}
