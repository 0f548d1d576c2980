//! Thick-walled tube under internal pressure (Lamé, open ends): bore displacement.

use percussim_core::structure::{
    mesher, IntegrationParameters, LoadSpec, PartOptions, StructureBuilder, TimeFunction,
};

use super::common::{rel, steel};

#[test]
fn lame_thick_tube_bore_displacement() {
    let mat = steel();
    let (e, nu) = (mat.youngs_modulus_pa, mat.poisson_ratio);
    let (a, bo, p) = (0.01, 0.02, 100e6);
    let mesh = mesher::tube(a, bo, 0.005, 36, 6, 1).unwrap();
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    // Quasi-static: slow ramp plus mass damping (ζ ≈ 0.4 on the breathing mode ω ≈ 3.6e5 rad/s).
    b.add_part(
        "tube",
        "steel",
        mesh,
        PartOptions {
            damping_per_s: 3e5,
            ..Default::default()
        },
    )
    .unwrap();
    b.add_load(LoadSpec::Pressure {
        segment_set: "tube.inner".into(),
        pressure_pa: TimeFunction::Table(vec![[0.0, 0.0], [5e-5, p], [1.0, p]]),
    });
    let mut s = b.build().unwrap();
    while s.time_s() < 1.5e-4 {
        s.step().unwrap();
    }
    let inner = s.node_set("tube.inner").unwrap();
    let mut u = 0.0;
    for &n in inner {
        let (x0, x) = (s.initial_positions()[n as usize], s.positions()[n as usize]);
        let r0 = x0[0].hypot(x0[1]);
        u += ((x[0] - x0[0]) * x0[0] + (x[1] - x0[1]) * x0[1]) / r0;
    }
    u /= inner.len() as f64;
    let exact = p * a / e * ((bo * bo + a * a) / (bo * bo - a * a) + nu);
    eprintln!(
        "Lamé: u(a) = {:.5e} m vs {:.5e} ({:.3} %)",
        u,
        exact,
        100.0 * rel(u, exact)
    );
    assert!(rel(u, exact) < 0.03);
}

/// Sealing gap opened by pressure: a tube (the liner) under internal pressure around a fixed rigid
/// piston; the cylinder-fit gap height grows by the Lamé bore displacement.
#[test]
fn lame_pressure_opens_fitted_gap() {
    use percussim_core::structure::{GapSpec, RigidConstraint};
    let mat = steel();
    let (e, nu) = (mat.youngs_modulus_pa, mat.poisson_ratio);
    let (a, bo, p, h0) = (0.01, 0.02, 100e6, 20e-6);
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(mat).unwrap();
    b.add_part(
        "liner",
        "steel",
        mesher::tube(a, bo, 0.005, 36, 6, 1).unwrap(),
        PartOptions {
            damping_per_s: 3e5,
            ..Default::default()
        },
    )
    .unwrap();
    b.add_part(
        "piston",
        "steel",
        mesher::tube(a - h0 - 0.004, a - h0, 0.005, 36, 1, 1).unwrap(),
        PartOptions {
            rigid: true,
            rigid_constraint: RigidConstraint::Fixed,
            ..Default::default()
        },
    )
    .unwrap();
    b.add_load(LoadSpec::Pressure {
        segment_set: "liner.inner".into(),
        pressure_pa: TimeFunction::Table(vec![[0.0, 0.0], [5e-5, p], [1.0, p]]),
    });
    b.add_gap(GapSpec::cylinder_fit("seal", "liner.inner", "piston.outer"));
    let mut s = b.build().unwrap();
    let seal = s.gap_id("seal").unwrap();
    assert_eq!(seal.index(), 0);
    assert!(s.gap_id("no-such-gap").is_err());
    s.update_gaps().unwrap();
    let g0 = s.gap_signals(seal);
    while s.time_s() < 1.5e-4 {
        s.step().unwrap();
    }
    s.update_gaps().unwrap();
    let g1 = s.gap_signals(seal);
    let exact = p * a / e * ((bo * bo + a * a) / (bo * bo - a * a) + nu);
    let dh = g1[0] - g0[0];
    eprintln!(
        "Lamé gap: h0 = {:.6e} m, Δh = {:.5e} m vs u(a) = {:.5e} ({:.3} %), e = {:.2e} m, overlap = {:.4e} m",
        g0[0],
        dh,
        exact,
        100.0 * rel(dh, exact),
        g1[1],
        g1[3]
    );
    assert!(rel(g0[0], h0) < 1e-9);
    assert!(rel(dh, exact) < 0.05);
    // Axisymmetric load: the axes stay coincident (e far below the growth of h).
    assert!(g1[1] < 1e-3 * exact);
    assert!((g1[3] - 0.005).abs() < 1e-6);
}
