//! Stress wave (issue: co-simulation, verification 3): `models/ref200-elastic.toml` — the
//! elastic FE piston hits the elastic FE tool — started 0.5 mm above the tool at 8.7 m/s (the
//! REF-200 impact speed) and run through one blow. The impact energy by Eq. 19 from the gauge
//! stress, `W = A·c0/E·∫σ² dt`, is within 3 % of `½·m·v²` of the piston just before impact (the
//! stepped piston keeps some of its energy as rebound and ringing, and the chamber pressure
//! brakes it during the blow), and the pulse, measured at half its peak, lasts `2·L_p/c0`
//! within 5 %. The rock under the tool is a dashpot of the tool's impedance, so the gauge sees
//! the incident pulse alone.

use percussim_core::analysis::hammer::impact_energy_from_stress;

use super::common::{column, run};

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

/// What one blow gives at the gauge.
struct Blow {
    /// Piston speed just before contact [m/s].
    v_impact: f64,
    /// Eq. 19 energy [J].
    energy: f64,
    /// Duration of the compression above half its peak [s].
    duration: f64,
    /// Peak compression [Pa] (negative).
    peak: f64,
    /// Time of contact [s].
    hit: f64,
    /// The couplings' energy audits.
    audits: Vec<percussim_core::cosim::CouplingAudit>,
}

/// Runs a model of one blow and measures it at the gauge.
fn blow(source: &str) -> Blow {
    let (built, report) = run(source);
    let sim = &built.simulation;
    let (t, sigma) = (column(sim, "time_s"), column(sim, "gauge.value"));
    let (x, v) = (column(sim, "x_piston.value"), column(sim, "v_piston.value"));
    // The blow: the impact face reaches the tool (x = 0); the speed is the last one before.
    let hit = x
        .iter()
        .position(|&x| x <= 1e-6)
        .expect("the piston reaches the tool");
    let energy = impact_energy_from_stress(&t, &sigma, &[t[hit]], A, E, RHO)[0];
    let peak = sigma.iter().fold(0.0f64, |m, &s| m.min(s));
    let above: Vec<usize> = (0..sigma.len())
        .filter(|&i| sigma[i] < 0.5 * peak)
        .collect();
    let (first, last) = (above[0], *above.last().unwrap());
    assert!(
        (first..=last).all(|i| sigma[i] < 0.0),
        "one compressive pulse"
    );
    Blow {
        v_impact: -v[hit - 1],
        energy,
        duration: t[last] - t[first],
        peak,
        hit: t[hit],
        audits: report.audits,
    }
}

/// Multi-rate on the elastic model (issue: verification 4, one blow): the structure at its
/// 2e-7 s step with one sub-step per network step (network at 2e-7 s) and with four (network
/// at 8e-7 s) gives the same blow: Eq. 19 energy and pulse length within 0.5 %.
#[test]
fn one_and_four_substeps_give_the_same_blow() {
    let one = blow(&with_network_step(-8.7, Some((2e-7, 1))));
    let four = blow(&with_network_step(-8.7, Some((8e-7, 4))));
    eprintln!(
        "stress wave multi-rate: k = 1: {:.3} J, pulse {:.2} µs, hit at {:.2} µs; k = 4: {:.3} J \
         ({:+.3} %), pulse {:.2} µs ({:+.3} %), hit at {:.2} µs",
        one.energy,
        one.duration * 1e6,
        one.hit * 1e6,
        four.energy,
        100.0 * (four.energy / one.energy - 1.0),
        four.duration * 1e6,
        100.0 * (four.duration / one.duration - 1.0),
        four.hit * 1e6
    );
    assert!((four.energy / one.energy - 1.0).abs() < 5e-3);
    // Sampled every 0.8 µs: the half-peak crossings are known to two samples.
    assert!((four.duration / one.duration - 1.0).abs() < 5e-3 + 1.6e-6 / one.duration);
}

#[test]
fn the_tool_gauge_sees_the_pistons_kinetic_energy_in_a_pulse_two_piston_lengths_long() {
    let b = blow(&just_before_impact(-8.7));
    let kinetic = 0.5 * M * b.v_impact * b.v_impact;
    let c0 = (E / RHO).sqrt();
    let expected = 2.0 * L_P / c0;
    eprintln!(
        "stress wave: v = {:.4} m/s, ½mv² = {kinetic:.2} J, Eq. 19 {:.2} J ({:+.2} %); \
         peak {:.1} MPa (ρ·c0·v/2 = {:.1} MPa); pulse {:.1} µs vs 2L_p/c0 = {:.1} µs ({:+.2} %)",
        b.v_impact,
        b.energy,
        100.0 * (b.energy / kinetic - 1.0),
        -b.peak / 1e6,
        RHO * c0 * b.v_impact / 2.0 / 1e6,
        b.duration * 1e6,
        expected * 1e6,
        100.0 * (b.duration / expected - 1.0)
    );
    assert!(
        (b.energy / kinetic - 1.0).abs() < 0.03,
        "{} J vs {kinetic} J",
        b.energy
    );
    assert!(
        (b.duration / expected - 1.0).abs() < 0.05,
        "{} s vs {expected} s",
        b.duration
    );
    // Equal impedances: the peak is ρ·c0·v/2 (within the piston's steps' ±5 % of impedance).
    assert!((-b.peak / (RHO * c0 * b.v_impact / 2.0) - 1.0).abs() < 0.1);
    for a in &b.audits {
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
