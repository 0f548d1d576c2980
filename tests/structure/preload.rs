//! The static preload (book: structure.md#static-preload): the linear static solve `K·u = f`
//! against a bar under an end load (σ = F/A, δ = FL/EA, lateral strain −ν·σ/E), against dynamic
//! relaxation of the same cantilever (mass-damped explicit run to rest), and the installed state
//! as an equilibrium of the explicit run.

use percussim_core::structure::{
    mesher, ConstraintSpec, HourglassForm, IntegrationParameters, LoadSpec, PartOptions, Structure,
    StructureBuilder, TimeFunction, DOF_XYZ,
};

use super::common::{bar, rel, steel};

const SIDE: f64 = 0.02;
const L: f64 = 0.2;
const P: f64 = 50e6;

/// The quarter of a square bar (2 × 2 × 10 hexes, ν = 0.3) on three symmetry planes, its end
/// face pressed by `P` (compression σ_zz = −P).
fn pressed_bar() -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel()).unwrap();
    let mesh = mesher::block([SIDE, SIDE, L], [2, 2, 10]).unwrap();
    b.add_part("bar", "steel", mesh, PartOptions::default())
        .unwrap();
    for (set, axis) in [("bar.xmin", 0), ("bar.ymin", 1), ("bar.zmin", 2)] {
        b.add_constraint(ConstraintSpec::Symmetry {
            node_set: set.into(),
            axis,
        });
    }
    b.add_load(LoadSpec::Pressure {
        segment_set: "bar.zmax".into(),
        pressure_pa: TimeFunction::Constant(P),
    });
    b.build().unwrap()
}

/// Mean displacement of a node set in direction `k` [m].
fn set_displacement(s: &Structure, set: &str, k: usize) -> f64 {
    let nodes = s.node_set(set).unwrap().to_vec();
    let (x, x0) = (s.positions(), s.initial_positions());
    nodes
        .iter()
        .map(|&n| x[n as usize][k] - x0[n as usize][k])
        .sum::<f64>()
        / nodes.len() as f64
}

#[test]
fn a_bar_under_an_end_load_has_sigma_f_over_a_and_delta_fl_over_ea() {
    let mut s = pressed_bar();
    let report = s.apply_static_preload().unwrap();
    eprintln!("{report}");
    let mat = steel();
    let (e, nu) = (mat.youngs_modulus_pa, mat.poisson_ratio);
    // F = P·A on the end face; uniaxial: σ_zz = −F/A, δ = −F·L/(E·A), ε_xx = ν·F/(E·A).
    assert!(rel(-report.load_n[2], P * SIDE * SIDE) < 1e-12, "{report}");
    let delta = set_displacement(&s, "bar.zmax", 2);
    let lateral = set_displacement(&s, "bar.xmax", 0);
    eprintln!(
        "bar under end load: δ = {delta:.9e} m vs {:.9e}, lateral {lateral:.9e} m vs {:.9e}",
        -P * L / e,
        nu * P * SIDE / e
    );
    assert!(rel(delta, -P * L / e) < 1e-9, "{delta}");
    assert!(rel(lateral, nu * P * SIDE / e) < 1e-9, "{lateral}");
    for (i, st) in s.element_states().iter().enumerate() {
        assert!(rel(st.stress[2], -P) < 1e-9, "element {i}: {:?}", st.stress);
        for k in [0, 1, 3, 4, 5] {
            assert!(
                st.stress[k].abs() < 1e-9 * P,
                "element {i}: {:?}",
                st.stress
            );
        }
    }
    // The stored energy is the work of the load, ½·F·δ.
    let half_f_delta = 0.5 * P * SIDE * SIDE * delta.abs();
    assert!(rel(report.stored_energy_j, half_f_delta) < 1e-9, "{report}");
}

/// Kinetic energy after `steps` explicit steps [J].
fn kinetic_after(s: &mut Structure, steps: usize) -> f64 {
    for _ in 0..steps {
        s.step().unwrap();
    }
    s.energy_report().kinetic_j
}

/// Started from the preload, the explicit run stays at rest: its kinetic energy after 2000 steps
/// is a tiny fraction of what the load suddenly applied to the unloaded bar puts in.
#[test]
fn the_preloaded_state_is_an_equilibrium_of_the_explicit_run() {
    let mut preloaded = pressed_bar();
    let report = preloaded.apply_static_preload().unwrap();
    let ke_preloaded = kinetic_after(&mut preloaded, 2000);
    let ke_sudden = kinetic_after(&mut pressed_bar(), 2000);
    let balance = preloaded.energy_report().balance_error_j;
    eprintln!(
        "after 2000 steps: KE {ke_preloaded:.3e} J from the preload, {ke_sudden:.3e} J under the \
         sudden load; stored {:.3e} J; energy balance error {balance:.1e} J",
        report.stored_energy_j
    );
    assert!(ke_sudden > 0.1 * report.stored_energy_j, "{ke_sudden}");
    assert!(
        ke_preloaded < 1e-6 * ke_sudden,
        "{ke_preloaded} vs {ke_sudden}"
    );
    assert!(balance.abs() < 1e-6 * report.stored_energy_j, "{balance}");
}

/// A steel cantilever (0.15 × 0.01 × 0.01 m, 15 × 2 × 2 hexes — coarse across, so the hourglass
/// stiffness carries part of the bending) clamped at x = 0, a tip force along z, the stiffness
/// hourglass form (the viscous form has no static stiffness in hourglass modes for dynamic
/// relaxation to converge to); the part's mass damping is `alpha` [1/s].
fn cantilever(alpha: f64) -> StructureBuilder {
    let mesh = mesher::block([0.15, 0.01, 0.01], [15, 2, 2]).unwrap();
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel()).unwrap();
    let opts = PartOptions {
        damping_per_s: alpha,
        hourglass: HourglassForm::Stiffness,
        ..Default::default()
    };
    b.add_part("beam", "steel", mesh, opts).unwrap();
    b.add_constraint(ConstraintSpec::Fixed {
        node_set: "beam.xmin".into(),
        dofs: DOF_XYZ,
    });
    b.add_load(LoadSpec::NodeForce {
        node_set: "beam.xmax".into(),
        force_n: [0.0, 0.0, -200.0],
        scale: TimeFunction::Constant(1.0),
    });
    b
}

#[test]
fn the_preload_agrees_with_dynamic_relaxation_of_the_same_cantilever() {
    let mut solved = cantilever(0.0).build().unwrap();
    let report = solved.apply_static_preload().unwrap();
    eprintln!("{report}");
    // Dynamic relaxation: the same model, mass-damped near the critical damping of its first
    // bending mode (f1 ≈ 370 Hz, α = 2·ω1), run until it rests.
    let mut relaxed = cantilever(2.0 * 2.0 * std::f64::consts::PI * 370.0)
        .build()
        .unwrap();
    while relaxed.time_s() < 0.03 {
        relaxed.step().unwrap();
    }
    let ke = relaxed.energy_report().kinetic_j;
    let mut worst = 0.0f64;
    let (u_static, u_relaxed) = (solved.positions(), relaxed.positions());
    let x0 = solved.initial_positions();
    let tip = set_displacement(&solved, "beam.xmax", 2);
    for n in 0..x0.len() {
        for k in 0..3 {
            let (a, b) = (u_static[n][k] - x0[n][k], u_relaxed[n][k] - x0[n][k]);
            worst = worst.max((a - b).abs() / tip.abs());
        }
    }
    eprintln!(
        "cantilever: tip {tip:.6e} m static vs {:.6e} m relaxed (KE left {ke:.1e} J); largest \
         difference {:.3} % of the tip displacement",
        set_displacement(&relaxed, "beam.xmax", 2),
        100.0 * worst
    );
    assert!(worst < 0.01, "{worst}");
    assert!(ke < 1e-6 * report.stored_energy_j, "{ke}");
}

/// The preload error of a bar (5 hexes) pulled at its end, its end face held in `dofs` (none:
/// nothing holds it).
fn preload_error_of_a_bar_held_in(dofs: Option<u8>) -> String {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel()).unwrap();
    b.add_part(
        "bar",
        "steel",
        bar(0.01, 0.1, 5, 0.0),
        PartOptions::default(),
    )
    .unwrap();
    b.add_load(LoadSpec::NodeForce {
        node_set: "bar.zmax".into(),
        force_n: [0.0, 0.0, 100.0],
        scale: TimeFunction::Constant(1.0),
    });
    if let Some(dofs) = dofs {
        b.add_constraint(ConstraintSpec::Fixed {
            node_set: "bar.zmin".into(),
            dofs,
        });
    }
    let err = b.build().unwrap().apply_static_preload().unwrap_err();
    err.to_string()
}

#[test]
fn a_structure_free_to_move_is_refused_with_a_hint() {
    let err = preload_error_of_a_bar_held_in(None);
    eprintln!("{err}");
    assert!(
        err.contains("free to move as a rigid body under the preload: part 'bar' along x, y, z (")
            && err.contains("[[structure.constraint]]"),
        "{err}"
    );
    // Held across its axis only (as a piston in its guides): free along z, and said so.
    let err = preload_error_of_a_bar_held_in(Some(0b011));
    assert!(err.contains(": part 'bar' along z ("), "{err}");
    let mut stepped = cantilever(0.0).build().unwrap();
    stepped.step().unwrap();
    let err = stepped.apply_static_preload().unwrap_err().to_string();
    assert!(err.contains("before the first step"), "{err}");
}
