//! A rigid body in free flight with spin conserves momentum and angular momentum.

use percussim_core::structure::{mesher, IntegrationParameters, PartOptions, StructureBuilder};

use super::common::steel;

#[test]
fn rigid_free_flight_conserves_momenta() {
    let mut mesh = mesher::block([0.1, 0.05, 0.02], [4, 3, 2]).unwrap();
    mesh.translate([0.3, -0.2, 0.1]);
    let params = IntegrationParameters {
        time_step_s: Some(1e-5),
        ..Default::default()
    };
    let mut b = StructureBuilder::new(params);
    b.add_material(steel()).unwrap();
    let opts = PartOptions {
        rigid: true,
        initial_velocity_m_s: [1.0, -2.0, 3.0],
        initial_angular_velocity_rad_s: [40.0, 150.0, -25.0],
        ..Default::default()
    };
    b.add_part("block", "steel", mesh, opts).unwrap();
    let mut s = b.build().unwrap();
    let (p0, l0) = (s.momentum(), s.angular_momentum());
    let e0 = s.energy_report().kinetic_j;
    let mut moved = 0.0f64;
    for _ in 0..5000 {
        s.step().unwrap();
    }
    let (p1, l1) = (s.momentum(), s.angular_momentum());
    let pn = p0.iter().map(|x| x * x).sum::<f64>().sqrt();
    let ln = l0.iter().map(|x| x * x).sum::<f64>().sqrt();
    let dp = (0..3).map(|k| (p1[k] - p0[k]).powi(2)).sum::<f64>().sqrt() / pn;
    let dl = (0..3).map(|k| (l1[k] - l0[k]).powi(2)).sum::<f64>().sqrt() / ln;
    let b0 = &s.rigid_bodies()[0];
    moved = moved.max(b0.rotation.angle());
    let de = (s.energy_report().kinetic_j - e0).abs() / e0;
    eprintln!("rigid flight: |ΔP|/|P| = {dp:.2e}, |ΔL|/|L| = {dl:.2e}, ΔE/E = {de:.2e}, rotated {moved:.2} rad");
    assert!(moved > 0.1, "the body must have rotated");
    assert!(dp < 1e-12);
    assert!(dl < 1e-11);
}

/// A guided rigid body (x and y held, every rotation held) under an oblique force off its centre
/// accelerates along z alone at F_z/m, and neither turns nor drifts sideways.
#[test]
fn guided_rigid_body_moves_along_its_free_direction_only() {
    use percussim_core::structure::{LoadSpec, RigidConstraint, TimeFunction};
    let mesh = mesher::block([0.1, 0.05, 0.02], [2, 2, 2]).unwrap();
    let mut b = StructureBuilder::new(IntegrationParameters {
        time_step_s: Some(1e-5),
        ..Default::default()
    });
    b.add_material(steel()).unwrap();
    let opts = PartOptions {
        rigid: true,
        rigid_mass_kg: Some(2.0),
        rigid_constraint: RigidConstraint::Guided {
            translations: [true, true, false],
            rotations: [true, true, true],
        },
        initial_velocity_m_s: [0.5, 0.5, 0.0],
        initial_angular_velocity_rad_s: [0.0, 0.0, 10.0],
        ..Default::default()
    };
    b.add_part("block", "steel", mesh, opts).unwrap();
    // A force on the block's end face (off the centre of mass): it would push it sideways and
    // turn it.
    b.add_load(LoadSpec::NodeForce {
        node_set: "block.xmax".into(),
        force_n: [30.0, -20.0, 8.0],
        scale: TimeFunction::Constant(1.0),
    });
    let mut s = b.build().unwrap();
    let z0 = s.rigid_bodies()[0].com_m;
    for _ in 0..1000 {
        s.step().unwrap();
    }
    let body = &s.rigid_bodies()[0];
    let t = s.time_s();
    let dz = body.com_m[2] - z0[2];
    // Leapfrog from rest under a constant force: x_n = a·Δt²·n(n+1)/2 (½at² to O(Δt)).
    let n = (t / 1e-5).round();
    let expected = (8.0 / 2.0) * 1e-10 * n * (n + 1.0) / 2.0;
    eprintln!(
        "guided body: Δz {dz:.6e} vs {expected:.6e}, sideways {:.1e} {:.1e}, turned {:.1e} rad",
        body.com_m[0] - z0[0],
        body.com_m[1] - z0[1],
        body.rotation.angle()
    );
    assert!((dz / expected - 1.0).abs() < 1e-9);
    assert_eq!(body.com_m[0], z0[0]);
    assert_eq!(body.com_m[1], z0[1]);
    assert_eq!(body.rotation.angle(), 0.0);
}
