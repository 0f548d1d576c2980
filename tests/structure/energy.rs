//! Energy conservation of an undamped elastic vibration over 100 periods.

use percussim_core::structure::{mesher, IntegrationParameters, PartOptions, StructureBuilder};

use super::common::steel;

#[test]
fn undamped_vibration_conserves_energy() {
    let (l, side) = (0.1, 0.01);
    let mesh = mesher::block([side, side, l], [2, 2, 10]).unwrap();
    let nodes = mesh.nodes.clone();
    // No bulk viscosity: it is the only dissipation left in an undamped elastic model.
    let params = IntegrationParameters {
        bulk_q1: 0.0,
        bulk_q2: 0.0,
        ..Default::default()
    };
    let mut b = StructureBuilder::new(params);
    let mat = steel();
    let c0 = mat.bar_wave_speed_m_s();
    b.add_material(mat).unwrap();
    b.add_part("bar", "steel", mesh, PartOptions::default())
        .unwrap();
    let mut s = b.build().unwrap();
    // First free–free axial mode: v = V cos(π z / L).
    for (i, p) in nodes.iter().enumerate() {
        s.set_node_velocity(i, [0.0, 0.0, (std::f64::consts::PI * p[2] / l).cos()]);
    }
    let e0 = s.energy_report().total_j;
    let period = 2.0 * l / c0;
    let (mut worst, mut ke_min) = (0.0f64, f64::INFINITY);
    while s.time_s() < 100.0 * period {
        s.step().unwrap();
        let r = s.energy_report();
        worst = worst.max((r.total_j - e0).abs() / e0);
        ke_min = ke_min.min(r.kinetic_j / e0);
    }
    eprintln!(
        "energy: max |E − E0|/E0 = {:.3e} over 100 periods ({} steps), min KE/E0 = {:.3}",
        worst,
        s.steps(),
        ke_min
    );
    assert!(
        ke_min < 0.1,
        "the bar must vibrate (energy moving between kinetic and strain)"
    );
    assert!(worst < 0.01);
}
