//! The stable time step of thin and single-element parts: the element estimate `L_e/c` is the
//! plane-wave limit of a mesh interior, but where nodes are light the one-point hexahedron has a
//! faster volumetric mode (a free cube: `ω² = (12λ + 8μ)/(ρh²)`, `2.73 c/h` for ν = 0.3 against
//! `2 c/h`); the global estimate of the assembled mesh's highest mode covers it.

use percussim_core::structure::{
    mesher, IntegrationParameters, Mesh, PartOptions, Structure, StructureBuilder, StructureError,
};

use super::common::{rel, steel, steel_nu0};

fn free_part(mesh: Mesh, params: IntegrationParameters) -> Result<Structure, StructureError> {
    let mut b = StructureBuilder::new(params);
    b.add_material(steel()).unwrap();
    let opts = PartOptions {
        initial_velocity_m_s: [0.0, 0.0, 0.1],
        ..Default::default()
    };
    b.add_part("p", "steel", mesh, opts).unwrap();
    b.build()
}

/// Adds a small deterministic pseudo-random velocity to every node (seeds every mode, the fastest
/// included, far above round-off).
fn perturb(s: &mut Structure) {
    let mut seed = 2024u64;
    for i in 0..s.node_count() {
        let mut r = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e-3
        };
        let v = s.velocities()[i];
        s.set_node_velocity(i, [v[0] + r(), v[1] + r(), v[2] + r()]);
    }
}

/// A free 10 mm steel cube (ν = 0.3): its step is TSSFAC·2/ω of the volumetric mode (with the
/// linear bulk viscosity factor), 27 % below `0.9 L_e/c`; the element estimate is refused with
/// the reason, and at the stable step a perturbed cube runs 5000 steps with bounded energy.
#[test]
fn single_free_hex_steps_at_its_volumetric_mode() {
    let h = 0.01;
    let mat = steel();
    let (lambda, mu) = mat.lame();
    let omega = ((12.0 * lambda + 8.0 * mu) / (mat.density_kg_m3 * h * h)).sqrt();
    let q2 = IntegrationParameters::default().bulk_q2;
    let damping = q2 + (1.0 + q2 * q2).sqrt();
    let expected = 0.9 * 2.0 / (omega * damping);
    let element = 0.9 * h / (mat.wave_speed_m_s() * damping);
    let cube = || mesher::block([h; 3], [1, 1, 1]).unwrap();
    let mut s = free_part(cube(), IntegrationParameters::default()).unwrap();
    eprintln!(
        "single hex: stable step {:.6e} s vs 2/ω_vol·0.9 {expected:.6e} s ({:.2e}), element \
         estimate {element:.6e} s",
        s.time_step_s(),
        rel(s.time_step_s(), expected)
    );
    assert!(rel(s.time_step_s(), expected) < 1e-6);
    match free_part(
        cube(),
        IntegrationParameters {
            time_step_s: Some(element),
            ..Default::default()
        },
    ) {
        Err(StructureError::UnstableTimeStep { limit, .. }) => {
            assert!(limit.contains("assembled mesh"), "{limit}")
        }
        Err(e) => panic!("expected an unstable-step refusal, got {e}"),
        Ok(_) => panic!("the element estimate is not stable for a free cube with ν = 0.3"),
    }
    perturb(&mut s);
    let e0 = s.energy_report().kinetic_j;
    for _ in 0..5000 {
        s.step().unwrap();
    }
    assert!(s.energy_report().kinetic_j <= 1.001 * e0);
}

/// A 1 × 1 × 10 bar of cubes and a 2 × 2 × 1 plate (ν = 0.3), the shapes that blew up at the
/// element estimate, run 5000 perturbed steps with bounded energy at the default step.
#[test]
fn one_element_thick_parts_run_at_the_default_step() {
    for (div, name) in [([1, 1, 10], "bar of cubes"), ([2, 2, 1], "plate")] {
        let size = div.map(|d| 0.01 * d as f64);
        let mut s = free_part(
            mesher::block(size, div).unwrap(),
            IntegrationParameters::default(),
        )
        .unwrap();
        perturb(&mut s);
        let e0 = s.energy_report().kinetic_j;
        for _ in 0..5000 {
            s.step().unwrap_or_else(|e| panic!("{name} {div:?}: {e}"));
        }
        let e1 = s.energy_report().kinetic_j;
        eprintln!(
            "{name} {div:?}: step {:.4e} s, kinetic energy {e1:.4e} J after 5000 steps from {e0:.4e} J",
            s.time_step_s()
        );
        assert!(e1 <= 1.001 * e0, "{name}: {e1} J from {e0} J");
    }
}

/// Where the plane wave is the fastest mode the step stays the element estimate: the flat
/// elements (10 × 10 × 1 mm) of the bar tests, ν = 0.
#[test]
fn flat_bar_elements_keep_the_element_estimate() {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    let mat = steel_nu0();
    let q2 = IntegrationParameters::default().bulk_q2;
    let element = 0.9 * 0.001 / (mat.wave_speed_m_s() * (q2 + (1.0 + q2 * q2).sqrt()));
    b.add_material(mat).unwrap();
    b.add_part(
        "bar",
        "steel",
        mesher::block([0.01, 0.01, 0.1], [1, 1, 100]).unwrap(),
        PartOptions::default(),
    )
    .unwrap();
    let s = b.build().unwrap();
    eprintln!(
        "flat bar elements: step {:.6e} s vs element estimate {element:.6e} s",
        s.time_step_s()
    );
    assert!(rel(s.time_step_s(), element) < 1e-9);
}

/// The stiffness hourglass form has no viscous part (LS-DYNA IHQ 4): the step sized for bulk
/// viscosity alone is stable with it. A 20³-hex steel block clamped at one end under a sudden
/// 100 MPa end pressure at TSSFAC 0.9 (with a viscous hourglass term added to the stiffness form,
/// as an earlier version did, this ran away within 3.4 µs) runs 400 steps (53 µs, two round
/// trips of the dilatational wave) with kinetic, strain and hourglass energy bounded by the
/// external work and the energy balance kept.
#[test]
fn stiffness_hourglass_block_is_stable_at_tssfac_0_9() {
    use percussim_core::structure::{
        ConstraintSpec, HourglassForm, LoadSpec, Material, TimeFunction, DOF_XYZ,
    };
    let n = 20;
    let mut b = StructureBuilder::new(IntegrationParameters {
        tssfac: 0.9,
        ..Default::default()
    });
    b.add_material(Material::new("steel", 2.1e11, 0.3, 7850.0))
        .unwrap();
    let opts = PartOptions {
        hourglass: HourglassForm::Stiffness,
        ..Default::default()
    };
    b.add_part(
        "block",
        "steel",
        mesher::block([0.02; 3], [n; 3]).unwrap(),
        opts,
    )
    .unwrap();
    b.add_constraint(ConstraintSpec::Fixed {
        node_set: "block.zmin".into(),
        dofs: DOF_XYZ,
    });
    b.add_load(LoadSpec::Pressure {
        segment_set: "block.zmax".into(),
        pressure_pa: TimeFunction::Constant(1e8),
    });
    let mut s = b.build().unwrap();
    let (mut peak_work, mut peak_motion, mut peak_hourglass, mut worst_balance) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..400 {
        s.step().unwrap();
        let e = s.energy_report();
        peak_work = peak_work.max(e.external_work_j);
        peak_motion = peak_motion.max(e.kinetic_j + e.internal_j + e.hourglass_j);
        peak_hourglass = peak_hourglass.max(e.hourglass_j);
        worst_balance = worst_balance.max(e.balance_error_j.abs());
    }
    eprintln!(
        "stiffness hourglass block: dt {:.4e} s, t {:.3e} s, peak external work {peak_work:.4e} J, \
         peak kinetic+strain+hourglass {peak_motion:.4e} J, peak hourglass {peak_hourglass:.3e} J, \
         worst balance error {worst_balance:.2e} J",
        s.time_step_s(),
        s.energy_report().time_s,
    );
    // A sudden constant load on an elastic body does work F·u with u at most twice the static
    // displacement, so at most four times the static strain energy ½·p²·A·L/E of a free-sided
    // rod (0.19 J here; the clamp stiffens the block): a bounded run stays below that.
    let static_energy = 0.5 * 1e8f64.powi(2) * 0.02 * 0.02 * 0.02 / 2.1e11;
    assert!(peak_work > 0.1 * static_energy && peak_work < 4.0 * static_energy);
    // The balance of a load switched on suddenly closes to ~2 % in either hourglass form (the
    // viscous form's run: 1.4e-2 J of 0.67 J); the stored hourglass energy ½·k_h·g² stays
    // below 1 % of the work (counted with g_new·h·Δt it grew without bound, to 12 % here).
    assert!(peak_motion < 1.03 * peak_work);
    assert!(worst_balance < 0.03 * peak_work);
    assert!(peak_hourglass < 0.01 * peak_work);
}
