//! Archard wear (Andersson (2022) Eq. 18; book: theory/wear.md#archards-law): a block sliding on a plate under a known pressure wears to
//! `w = k·p·v·t/H`; its sliding distance is `v·t`.

use percussim_core::structure::{
    mesher, ArchardWear, ConstraintSpec, ContactSpec, IntegrationParameters, LoadSpec, PartOptions,
    RigidConstraint, Structure, StructureBuilder, TimeFunction, WearLaw,
};

use super::common::{rel, steel};

/// Pressure on the block [Pa], sliding speed [m/s], hardness [Pa], ramp time and end time [s] of
/// [`sliding_block_run`].
pub const P: f64 = 20e6;
/// Sliding speed [m/s].
pub const V: f64 = 2.0;
/// Hardness [Pa].
pub const HARDNESS: f64 = 2e9;
/// Load ramp time [s].
pub const T_RAMP: f64 = 5e-5;

/// A 10 mm steel block pressed onto a fixed rigid plate by `P` (ramped over `T_RAMP`, then held)
/// and sliding at `V` for `t_end`, with `wear` on the block's face; returns the structure after
/// the run.
pub fn sliding_block_run(wear: Box<dyn WearLaw>, t_end: f64) -> Structure {
    let (p, v, hardness, t_ramp) = (P, V, HARDNESS, T_RAMP);
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel().with_hardness(hardness)).unwrap();
    // Block 10 × 10 × 10 mm resting on the plate's top face (z = 0), sliding along x.
    let mut block = mesher::block([0.01, 0.01, 0.01], [2, 2, 2]).unwrap();
    block.translate([0.005, 0.005, 0.0]);
    let mut plate = mesher::block([0.04, 0.02, 0.004], [8, 4, 1]).unwrap();
    plate.translate([0.0, 0.0, -0.004]);
    b.add_part(
        "block",
        "steel",
        block,
        PartOptions {
            // ζ ≈ 0.2 on the block's axial mode (ω ≈ π c /(2L) ≈ 5e5 rad/s) and a slow ramp:
            // quasi-static.
            damping_per_s: 2e5,
            initial_velocity_m_s: [v, 0.0, 0.0],
            ..Default::default()
        },
    )
    .unwrap();
    b.add_part(
        "plate",
        "steel",
        plate,
        PartOptions {
            rigid: true,
            rigid_constraint: RigidConstraint::Fixed,
            ..Default::default()
        },
    )
    .unwrap();
    b.add_constraint(ConstraintSpec::Velocity {
        node_set: "block.all".into(),
        dofs: 0b001,
        velocity_m_s: [v, 0.0, 0.0],
        scale: TimeFunction::Constant(1.0),
    });
    b.add_load(LoadSpec::Pressure {
        segment_set: "block.zmax".into(),
        pressure_pa: TimeFunction::Table(vec![[0.0, 0.0], [t_ramp, p], [1.0, p]]),
    });
    let mut c = ContactSpec::penalty("sliding", "block.zmin", "plate.zmax");
    c.two_way = false; // wear on the block's face, carrying the whole pressure
    c.wear = Some(wear);
    b.add_contact(c);
    let mut s = b.build().unwrap();
    let n = (t_end / s.time_step_s()).round() as usize;
    for _ in 0..n {
        s.step().unwrap();
    }
    s
}

#[test]
fn archard_block_on_plate() {
    let (p, v, k, hardness, t_ramp) = (P, V, 1e-3, HARDNESS, T_RAMP);
    let s = sliding_block_run(Box::new(ArchardWear::new(k)), 1e-3);
    let t = s.time_s();
    // ∫p dt of the ramp-and-hold load.
    let exact = k * v * p * (t - 0.5 * t_ramp) / hardness;
    let side = &s.contacts()[0].sides[0];
    let wear = side.wear.as_ref().unwrap();
    let summary = s.contacts()[0].wear_summary().unwrap();
    let area: f64 = side.slave_area_m2.iter().sum();
    let mean = summary.worn_volume_m3 / area;
    let (dmin, dmax) = wear
        .depth_m
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
    eprintln!(
        "Archard: mean depth {:.6e} m vs {:.6e} ({:.3} %), nodal {:.6e}..{:.6e} ({:.3} %, {:.3} %), area {:.4e} m²",
        mean,
        exact,
        100.0 * rel(mean, exact),
        dmin,
        dmax,
        100.0 * rel(dmin, exact),
        100.0 * rel(dmax, exact),
        summary.worn_area_m2
    );
    assert!(rel(mean, exact) < 0.02);
    assert!(rel(dmin, exact) < 0.02 && rel(dmax, exact) < 0.02);
    assert!(rel(summary.worn_area_m2, 1e-4) < 1e-9);
    // Sliding distance v·t: exact at the face centre; elsewhere the Poisson expansion of the
    // compressed block adds a lateral slip of second order (|v_t| = √(v² + v_y²)).
    let centre = side
        .slave_nodes
        .iter()
        .position(|&n| {
            let x = s.initial_positions()[n as usize];
            (x[0] - 0.01).abs() < 1e-9 && (x[1] - 0.01).abs() < 1e-9
        })
        .unwrap();
    let dc = wear.sliding_distance_m[centre];
    eprintln!(
        "sliding distance: centre {:.12e} m vs v·t = {:.12e} ({:.2e})",
        dc,
        v * t,
        rel(dc, v * t)
    );
    assert!(rel(dc, v * t) < 1e-12);
    for d in &wear.sliding_distance_m {
        assert!(rel(*d, v * t) < 1e-5, "sliding distance {d} vs {}", v * t);
    }
}
