//! Rigid equivalence (issue: co-simulation, verification 1): `models/ref200-rigid.toml` — REF-200
//! with a rigid FE piston and spool whose chambers are cavity couplings — against the network-only
//! `models/ref200.toml`, both run the full 0.4 s. Impact frequency, impact energy, supply flow and
//! efficiency agree within 1 %; every coupling's energy residual stays below 0.5 % of the work
//! through it; the network's own energy audit closes once the work into the structure is counted.

use percussim_core::analysis::{hammer_results, HammerSummary};
use percussim_core::model::Model;

use super::common::run;

const RIGID: &str = include_str!("../../models/ref200-rigid.toml");
const NETWORK: &str = include_str!("../../models/ref200.toml");

fn network_only() -> HammerSummary {
    let registry = percussim_components::builtin_registry();
    let mut built = Model::parse(NETWORK, "ref200.toml")
        .unwrap()
        .build(&registry)
        .unwrap();
    built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap();
    hammer_results(&built.simulation).unwrap().summary
}

#[test]
fn rigid_fe_piston_and_spool_reproduce_the_network_model() {
    let (built, report) = run(RIGID);
    let coupled = hammer_results(&built.simulation).unwrap();
    let (c, n) = (&coupled.summary, network_only());
    let rel = |a: f64, b: f64| a / b - 1.0;
    let rows = [
        (
            "impact frequency [Hz]",
            c.impact_frequency_Hz,
            n.impact_frequency_Hz,
        ),
        ("impact energy [J]", c.impact_energy_J, n.impact_energy_J),
        ("supply flow [l/min]", c.supply_flow_lpm, n.supply_flow_lpm),
        ("efficiency", c.efficiency, n.efficiency),
        (
            "impact velocity [m/s]",
            c.impact_velocity_m_s,
            n.impact_velocity_m_s,
        ),
        ("stroke [m]", c.stroke_m, n.stroke_m),
        ("HP mean [Pa]", c.hp_pressure_mean_Pa, n.hp_pressure_mean_Pa),
    ];
    for (name, a, b) in rows {
        eprintln!(
            "rigid equivalence: {name:<22} co-simulated {a:.6e}, network {b:.6e} ({:+.3} %)",
            100.0 * rel(a, b)
        );
    }
    assert!(
        c.n_impacts >= 5 && n.n_impacts >= 5,
        "{} / {} impacts",
        c.n_impacts,
        n.n_impacts
    );
    for (name, a, b) in &rows[..4] {
        assert!(rel(*a, *b).abs() < 0.01, "{name}: {a} vs {b}");
    }
    for a in &report.audits {
        eprintln!(
            "rigid equivalence: coupling {:<16} residual {:.3e} of {:.3e} J ({:.2e} relative)",
            a.name, a.residual_j, a.throughput_j, a.residual_relative
        );
        assert!(
            a.residual_relative.abs() < 5e-3,
            "{}: {}",
            a.name,
            a.residual_relative
        );
    }
    // The network's audit: what the chambers' walls took is energy that went into the
    // structure, so the residual is the network's own (its numerical damping α), as in ref200.
    let audit = &coupled.energy_audit;
    eprintln!(
        "rigid equivalence: network audit: supplied {:.2} J, to the structure {:.2} J, residual {:.3} %",
        audit.supply_J,
        audit.to_structure_J,
        100.0 * audit.residual_relative
    );
    assert!(audit.to_structure_J > 0.3 * audit.supply_J);
    assert!(
        audit.residual_relative.abs() < 0.01,
        "{}",
        audit.residual_relative
    );
}
