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
