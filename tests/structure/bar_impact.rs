//! Equal-impedance bar impact and a bar hitting a rigid wall (elementary 1D wave theory).

use percussim_core::structure::{
    ContactSpec, IntegrationParameters, Material, PartOptions, RigidConstraint, StructureBuilder,
};

use super::common::{bar, rel, steel_nu0};

/// Striker (L1 = 0.1 m, v0 = 10 m/s) hits a resting rod of the same section (3·L1): stress
/// plateau `E v0/(2 c0)`, duration `2 L1/c0`, and the Eq. 19 energy of the wave in the rod equals
/// the striker's kinetic energy `½ m v0²`.
#[test]
fn equal_impedance_bar_impact() {
    let mat = steel_nu0();
    let (e, rho) = (mat.youngs_modulus_pa, mat.density_kg_m3);
    let c0 = mat.bar_wave_speed_m_s();
    let (side, l1, v0) = (0.01, 0.1, 10.0);
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    let striker = PartOptions {
        initial_velocity_m_s: [0.0, 0.0, v0],
        unscalable: true,
        ..Default::default()
    };
    b.add_part("striker", "steel", bar(side, l1, 100, -l1), striker)
        .unwrap();
    b.add_part(
        "rod",
        "steel",
        bar(side, 3.0 * l1, 300, 0.0),
        PartOptions {
            unscalable: true,
            ..Default::default()
        },
    )
    .unwrap();
    b.add_contact(ContactSpec::penalty("impact", "striker.zmax", "rod.zmin"));
    let mut s = b.build().unwrap();
    let sec = s
        .select_section("rod", [0.0, 0.0, l1 + 0.0005], [0.0, 0.0, 1.0])
        .unwrap();
    let t_end = 4.0 * l1 / c0; // the reflection from the rod's far end returns at 5·L1/c0
    let mut hist = Vec::new();
    while s.time_s() < t_end {
        s.step().unwrap();
        hist.push((s.time_s(), s.section_mean_normal_stress_pa(&sec)));
    }
    let sigma = e * v0 / (2.0 * c0);
    let half: Vec<&(f64, f64)> = hist.iter().filter(|(_, x)| -x > 0.5 * sigma).collect();
    let (t1, t2) = (half.first().unwrap().0, half.last().unwrap().0);
    let duration = t2 - t1;
    let plateau: Vec<f64> = hist
        .iter()
        .filter(|(t, _)| *t > t1 + 0.25 * duration && *t < t2 - 0.25 * duration)
        .map(|(_, x)| -x)
        .collect();
    let mean = plateau.iter().sum::<f64>() / plateau.len() as f64;
    let dt = s.time_step_s();
    let w: f64 = (side * side * c0 / e) * hist.iter().map(|(_, x)| x * x * dt).sum::<f64>();
    let w0 = 0.5 * rho * side * side * l1 * v0 * v0;
    eprintln!(
        "bar impact: plateau {:.4e} Pa vs {:.4e} ({:.3} %), duration {:.4e} s vs {:.4e} ({:.3} %), W {:.5} J vs {:.5} ({:.3} %)",
        mean,
        sigma,
        100.0 * rel(mean, sigma),
        duration,
        2.0 * l1 / c0,
        100.0 * rel(duration, 2.0 * l1 / c0),
        w,
        w0,
        100.0 * rel(w, w0)
    );
    assert!(rel(mean, sigma) < 0.02);
    assert!(rel(duration, 2.0 * l1 / c0) < 0.02);
    assert!(rel(w, w0) < 0.03);
}

/// A bar (L = 0.1 m, v0 = 10 m/s) hits a fixed rigid block: stress `ρ c0 v0` at mid-length while
/// the compression front has passed and the unloading wave from the free end has not.
#[test]
fn bar_hits_rigid_wall() {
    let mat = steel_nu0();
    let (rho, c0) = (mat.density_kg_m3, mat.bar_wave_speed_m_s());
    let (side, l, v0) = (0.01, 0.1, 10.0);
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    b.add_material(Material::new("wall", 2.1e11, 0.3, 7850.0))
        .unwrap();
    let opts = PartOptions {
        initial_velocity_m_s: [0.0, 0.0, v0],
        ..Default::default()
    };
    b.add_part("bar", "steel", bar(side, l, 100, -l), opts)
        .unwrap();
    let mut wall = percussim_core::structure::mesher::block([0.03, 0.03, 0.01], [3, 3, 1]).unwrap();
    wall.translate([-0.01, -0.01, 0.0]);
    let wall_opts = PartOptions {
        rigid: true,
        rigid_constraint: RigidConstraint::Fixed,
        ..Default::default()
    };
    b.add_part("wall", "wall", wall, wall_opts).unwrap();
    b.add_contact(ContactSpec::penalty("wall", "bar.zmax", "wall.zmin"));
    let mut s = b.build().unwrap();
    let sec = s
        .select_section("bar", [0.0, 0.0, -0.5 * l + 0.0005], [0.0, 0.0, 1.0])
        .unwrap();
    let mut hist = Vec::new();
    while s.time_s() < 1.8 * l / c0 {
        s.step().unwrap();
        hist.push((s.time_s(), s.section_mean_normal_stress_pa(&sec)));
    }
    // Compression at mid-length from L/(2c0) to 3L/(2c0); average its middle half.
    let plateau: Vec<f64> = hist
        .iter()
        .filter(|(t, _)| *t > 0.75 * l / c0 && *t < 1.25 * l / c0)
        .map(|(_, x)| -x)
        .collect();
    let mean = plateau.iter().sum::<f64>() / plateau.len() as f64;
    let expect = rho * c0 * v0;
    eprintln!(
        "rigid wall: plateau {:.4e} Pa vs {:.4e} ({:.3} %)",
        mean,
        expect,
        100.0 * rel(mean, expect)
    );
    assert!(rel(mean, expect) < 0.02);
}
