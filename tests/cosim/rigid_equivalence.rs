//! Rigid equivalence (issue: co-simulation, verification 1): `models/ref200-rigid.toml` — REF-200
//! with a rigid FE piston and spool whose chambers are cavity couplings — against the network-only
//! `models/ref200.toml`, both run the full 0.4 s; and `models/ref200-fsi.toml` with its parts
//! rigid and its gaps constant against the same (issue: the seed's studies, verification 1). Impact frequency, impact energy, supply flow and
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

/// The co-simulated run's results beside the network's, printed with `label`: impact frequency,
/// impact energy, supply flow and efficiency first (what the tests hold to 1 %), then impact
/// velocity, stroke and HP mean.
fn compared(label: &str, c: &HammerSummary, n: &HammerSummary) -> Vec<(&'static str, f64, f64)> {
    let rows = vec![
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
    for (name, a, b) in &rows {
        eprintln!(
            "{label}: {name:<22} co-simulated {a:.6e}, network {b:.6e} ({:+.3} %)",
            100.0 * (a / b - 1.0)
        );
    }
    rows
}

#[test]
fn rigid_fe_piston_and_spool_reproduce_the_network_model() {
    let (built, report) = run(RIGID);
    let coupled = hammer_results(&built.simulation).unwrap();
    let (c, n) = (&coupled.summary, network_only());
    let rel = |a: f64, b: f64| a / b - 1.0;
    let rows = compared("rigid equivalence", c, &n);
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

const FSI: &str = include_str!("../../models/ref200-fsi.toml");

/// `models/ref200-fsi.toml` reduced to what the network model assumes: its piston rigid and
/// guided (held sideways and in rotation), its liner, front guide and tool rigid and fixed, the
/// sealing gaps constant (the gap signals' connections to the network's gap components taken
/// out, so those keep their `h = h₀` and `e = 0`, as the sealing-gap study's case I), and the
/// impact on the tool replaced by the 1D model's stop with restitution 0.1 on the piston's axis
/// (as `ref200-rigid.toml`); the housing springs and the tool's guide and rock go with the
/// parts they held. Everything else — the cavities from the FE surfaces, the oil films, the
/// spool, the control edges, the gap fits — is the model's own.
fn fsi_rigid_constant_gaps() -> String {
    let mut doc: toml::Table = toml::from_str(FSI).unwrap();
    // The rigid tool carries no stress wave: the impact energy is ½·m·v², as the network's.
    let analysis = doc["analysis"].as_table_mut().unwrap();
    for key in [
        "tool_stress",
        "tool_area_m2",
        "tool_youngs_modulus_pa",
        "tool_density_kg_m3",
    ] {
        assert!(analysis.remove(key).is_some(), "[analysis] {key}");
    }
    let net = doc["network"].as_table_mut().unwrap();
    let conns = net["connections"].as_array_mut().unwrap();
    let before = conns.len();
    conns.retain(|c| {
        let from = c.as_array().unwrap()[0].as_str().unwrap();
        !((from.starts_with("h_") || from.starts_with("e_")) && from.ends_with(".out"))
    });
    assert_eq!(
        before - conns.len(),
        8,
        "the six gap signals feed eight inputs"
    );
    let s = doc["structure"].as_table_mut().unwrap();
    for part in s["part"].as_array_mut().unwrap() {
        let p = part.as_table_mut().unwrap();
        match p["name"].as_str().unwrap() {
            "piston" => {
                p.insert("rigid".into(), true.into());
                p.insert("rigid_held_translations".into(), "xy".into());
                p.insert("rigid_held_rotations".into(), "xyz".into());
            }
            "liner" | "front_guide" | "tool" => {
                p.insert("rigid".into(), true.into());
                p.insert("rigid_fixed".into(), true.into());
            }
            _ => {}
        }
    }
    let on_fixed = |set: &str| {
        ["tool.", "liner.", "front_guide."]
            .iter()
            .any(|p| set.starts_with(p))
    };
    s["contact"]
        .as_array_mut()
        .unwrap()
        .retain(|c| c["name"].as_str() != Some("impact"));
    s["constraint"]
        .as_array_mut()
        .unwrap()
        .retain(|c| !on_fixed(c["node_set"].as_str().unwrap()));
    let discrete = s["discrete"].as_array_mut().unwrap();
    discrete.retain(|d| !on_fixed(d["node_set_a"].as_str().unwrap()));
    let stop: toml::Table = toml::from_str(
        "kind = \"stop\"\nnode_set_a = \"piston.axis\"\ndirection = [0.0, 0.0, -1.0]\n\
         stiffness_n_m = 1e11\nrestitution = 0.1\n",
    )
    .unwrap();
    discrete.push(stop.into());
    toml::to_string(&doc).unwrap()
}

/// Issue "the seed's studies", verification 1: with rigid parts and constant gaps
/// `ref200-fsi.toml` reproduces the network-only REF-200 over the full 0.4 s — the issue asks
/// for impact frequency and energy (½·m·v²) within 2 %; held here to 1 %, with the supply flow
/// and the efficiency (measured: f −0.22 %, ½·m·v² −0.07 %, v −0.04 %, Q −0.14 %, η −0.15 %).
/// Many minutes of wall time (33 on a busy 2-core machine;
/// the oil films' contact searches and the gap fits over the FE surfaces every step):
/// `cargo test -p percussim-tests --test verification fsi_model_with_rigid -- --ignored`.
#[test]
#[ignore = "minutes: the full 0.4 s of ref200-fsi with rigid parts"]
fn fsi_model_with_rigid_parts_and_constant_gaps_reproduces_the_network_model() {
    let (built, report) = run(&fsi_rigid_constant_gaps());
    let c = hammer_results(&built.simulation).unwrap().summary;
    let n = network_only();
    let rel = |a: f64, b: f64| a / b - 1.0;
    let rows = compared("ref200-fsi rigid", &c, &n);
    assert!(c.n_impacts >= 5, "{} impacts", c.n_impacts);
    for (name, a, b) in &rows[..4] {
        assert!(rel(*a, *b).abs() < 0.01, "{name}: {a} vs {b}");
    }
    for a in &report.audits {
        assert!(
            a.residual_relative.abs() < 5e-3,
            "{}: {}",
            a.name,
            a.residual_relative
        );
    }
}
