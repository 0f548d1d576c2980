//! Tied contacts (`*CONTACT_TIED_NODES_TO_SURFACE`): a bar cut in two and glued back carries the
//! wave of the uncut bar. Driven at one end at velocity V, the compression `σ = ρ c0 V`
//! (elementary 1D wave theory) crosses the tie unchanged: a conforming tie gives the one-part
//! bar's run to round-off, a fine mesh tied to a coarse one the plateau within a fraction of a
//! percent. A free tied pair keeps its momentum to round-off; bad ties are refused by name.

use percussim_core::structure::{
    mesher, ConstraintSpec, InitialVelocitySpec, IntegrationParameters, Mesh, PartOptions,
    RigidConstraint, Structure, StructureBuilder, TieSpec, TimeFunction, DOF_XYZ,
};

use super::common::{rel, steel_nu0};

const SIDE: f64 = 0.01;
const L: f64 = 0.1;
/// Elements along the whole bar (1 mm long).
const N: usize = 100;
const V: f64 = 2.0;

fn block(size: [f64; 3], div: [usize; 3], z0: f64) -> Mesh {
    let mut m = mesher::block(size, div).unwrap();
    m.translate([0.0, 0.0, z0]);
    m
}

/// The bar z ∈ [0, L] driven at +V along z at z = 0: one part (`cut = None`), or two parts `a`
/// (z ≤ L/2, `fine` × `fine` elements across) and `b` (z ≥ L/2, `coarse` × `coarse`) with a's
/// end face tied to b's (`cut = Some((fine, coarse))`).
fn driven_bar(cut: Option<(usize, usize)>) -> Structure {
    // One step for all (the global estimate of the cut bar differs from the uncut one's in the
    // 14th digit): 0.9 of the element step L_e/c0 = 1 mm / 5172 m/s is 1.74e-7 s.
    let mut b = StructureBuilder::new(IntegrationParameters {
        time_step_s: Some(1.6e-7),
        ..Default::default()
    });
    b.add_material(steel_nu0()).unwrap();
    let driven = match cut {
        None => {
            b.add_part(
                "bar",
                "steel",
                block([SIDE, SIDE, L], [1, 1, N], 0.0),
                PartOptions::default(),
            )
            .unwrap();
            "bar.zmin"
        }
        Some((fine, coarse)) => {
            let half = [SIDE, SIDE, 0.5 * L];
            b.add_part(
                "a",
                "steel",
                block(half, [fine, fine, N / 2], 0.0),
                PartOptions::default(),
            )
            .unwrap();
            b.add_part(
                "b",
                "steel",
                block(half, [coarse, coarse, N / 2], 0.5 * L),
                PartOptions::default(),
            )
            .unwrap();
            b.add_tie(TieSpec::new("glue", "a.zmax", "b.zmin"));
            "a.zmin"
        }
    };
    b.add_constraint(ConstraintSpec::Velocity {
        node_set: driven.into(),
        dofs: 0b100,
        velocity_m_s: [0.0, 0.0, V],
        scale: TimeFunction::Constant(1.0),
    });
    b.build().unwrap()
}

/// Runs to just before the reflection from the free end returns to z = 0.75 L (at 1.25 L/c0):
/// rows (t, σ(0.25 L), σ(0.75 L)) and the largest energy balance error relative to the work.
fn run(s: &mut Structure, part_lo: &str, part_hi: &str) -> (Vec<(f64, f64, f64)>, f64) {
    let c0 = steel_nu0().bar_wave_speed_m_s();
    let lo = s
        .select_section(part_lo, [0.0, 0.0, 0.25 * L + 0.0005], [0.0, 0.0, 1.0])
        .unwrap();
    let hi = s
        .select_section(part_hi, [0.0, 0.0, 0.75 * L + 0.0005], [0.0, 0.0, 1.0])
        .unwrap();
    let mut rows = Vec::new();
    let mut balance: f64 = 0.0;
    while s.time_s() < 1.2 * L / c0 {
        s.step().unwrap();
        rows.push((
            s.time_s(),
            s.section_mean_normal_stress_pa(&lo),
            s.section_mean_normal_stress_pa(&hi),
        ));
        balance = balance.max(s.energy_report().balance_error_j.abs());
    }
    let work = s.energy_report().external_work_j;
    (rows, balance / work)
}

/// The mean of column `col` over the middle half of the plateau at z = f·L, between the front's
/// arrival f·L/c0 and the end of the run.
fn plateau(rows: &[(f64, f64, f64)], f: f64, col: usize) -> f64 {
    let c0 = steel_nu0().bar_wave_speed_m_s();
    let (t0, t1) = (f * L / c0, 1.2 * L / c0);
    let (a, b) = (t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0));
    let w: Vec<f64> = rows
        .iter()
        .filter(|r| r.0 > a && r.0 < b)
        .map(|r| if col == 1 { r.1 } else { r.2 })
        .collect();
    w.iter().sum::<f64>() / w.len() as f64
}

#[test]
fn conforming_tie_is_the_uncut_bar() {
    let mat = steel_nu0();
    let sigma = -mat.density_kg_m3 * mat.bar_wave_speed_m_s() * V;
    let mut one = driven_bar(None);
    let mut two = driven_bar(Some((1, 1)));
    assert_eq!(one.time_step_s(), two.time_step_s());
    let (r1, _) = run(&mut one, "bar", "bar");
    let (r2, balance) = run(&mut two, "a", "b");
    let dev = r1
        .iter()
        .zip(&r2)
        .map(|(x, y)| (x.1 - y.1).abs().max((x.2 - y.2).abs()))
        .fold(0.0, f64::max);
    let (lo, hi) = (plateau(&r2, 0.25, 1), plateau(&r2, 0.75, 2));
    eprintln!(
        "conforming tie: σ(L/4) {lo:.5e} ({:.3} %), σ(3L/4) {hi:.5e} ({:.3} %) vs {sigma:.5e} Pa; \
         max |σ_tied − σ_one part| {dev:.2e} Pa ({:.1e} of σ); energy balance {balance:.2e} of \
         the work",
        100.0 * rel(lo, sigma),
        100.0 * rel(hi, sigma),
        dev / sigma.abs()
    );
    assert!(rel(lo, sigma) < 0.02 && rel(hi, sigma) < 0.02);
    // A slave on a master node is that node: the same masses, forces and motion.
    assert!(dev <= 1e-9 * sigma.abs(), "tied vs one part: {dev:e} Pa");
    assert!(balance < 0.01);
    let slaves = two.node_set("a.zmax").unwrap();
    let masters = two.node_set("b.zmin").unwrap();
    for (&s, &m) in slaves.iter().zip(masters) {
        assert_eq!(two.positions()[s as usize], two.positions()[m as usize]);
        assert_eq!(two.velocities()[s as usize], two.velocities()[m as usize]);
    }
}

#[test]
fn fine_mesh_tied_to_a_coarse_one_carries_the_wave() {
    let mat = steel_nu0();
    let sigma = -mat.density_kg_m3 * mat.bar_wave_speed_m_s() * V;
    // 3 × 3 across glued to 2 × 2: the slaves at 1/3 and 2/3 lie inside the master segments;
    // 4 × 4 glued to one segment. The fine side is the slave: the slaves follow the master
    // surface, so a coarse slave would leave the fine master's nodes between its own free.
    for (fine, coarse) in [(3, 2), (4, 1)] {
        let mut s = driven_bar(Some((fine, coarse)));
        let (rows, balance) = run(&mut s, "a", "b");
        let (lo, hi) = (plateau(&rows, 0.25, 1), plateau(&rows, 0.75, 2));
        // The wave transmitted past the tie: the stress at 3L/4 against the one at L/4 (same
        // wave, before and after the interface) and against theory.
        eprintln!(
            "tie {fine}×{fine} slave on {coarse}×{coarse} master: σ(L/4) {lo:.5e} ({:.3} %), \
             σ(3L/4) {hi:.5e} ({:.3} %) vs {sigma:.5e} Pa; transmitted/incident {:.5}; energy \
             balance {balance:.2e} of the work",
            100.0 * rel(lo, sigma),
            100.0 * rel(hi, sigma),
            hi / lo
        );
        assert!(rel(lo, sigma) < 0.02, "incident {lo}");
        assert!(rel(hi, sigma) < 0.02, "transmitted {hi}");
        assert!(rel(hi, lo) < 0.01, "transmitted/incident {}", hi / lo);
        assert!(balance < 0.01, "energy balance {balance:e}");
    }
}

#[test]
fn a_fine_cylinder_tied_to_a_coarse_one_transmits_as_an_area_change() {
    // Andersson (2022)'s glued surface mesh, on a round bar: a fine O-grid cylinder (16 facets
    // around) driven at V, tied to a coarse one (8 facets). Their faces are the inscribed
    // polygons, A_n = (n/2)·R²·sin(2π/n), so the tie is an area change from A1 = A_16 to
    // A2 = A_8 and elementary wave theory transmits F_t = 2 Z2/(Z1 + Z2)·F_i, Z = ρ c0 A:
    // σ_t = σ_i·2 A1/(A1 + A2) = 1.0396 σ_i. The fine rim overhangs the coarse polygon by up to
    // its sagitta R (1 − cos 22.5°) = 0.76 mm, which the tolerance admits.
    let r = 0.01;
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    let fine = mesher::cylinder(r, 0.5 * L, 4, 2, N / 2).unwrap();
    let mut coarse = mesher::cylinder(r, 0.5 * L, 2, 1, N / 2).unwrap();
    coarse.translate([0.0, 0.0, 0.5 * L]);
    b.add_part("a", "steel", fine, PartOptions::default())
        .unwrap();
    b.add_part("b", "steel", coarse, PartOptions::default())
        .unwrap();
    b.add_tie(TieSpec {
        tolerance_m: Some(1e-3),
        ..TieSpec::new("glue", "a.zmax", "b.zmin")
    });
    b.add_constraint(ConstraintSpec::Velocity {
        node_set: "a.zmin".into(),
        dofs: 0b100,
        velocity_m_s: [0.0, 0.0, V],
        scale: TimeFunction::Constant(1.0),
    });
    let mut s = b.build().unwrap();
    let (rows, balance) = run(&mut s, "a", "b");
    let mat = steel_nu0();
    let sigma_i = -mat.density_kg_m3 * mat.bar_wave_speed_m_s() * V;
    let area = |n: f64| 0.5 * n * r * r * (2.0 * std::f64::consts::PI / n).sin();
    let (a1, a2) = (area(16.0), area(8.0));
    let sigma_t = sigma_i * 2.0 * a1 / (a1 + a2);
    let hi = plateau(&rows, 0.75, 2);
    eprintln!(
        "cylinder 16 facets tied to 8: σ(3L/4) {hi:.5e} vs σ_t {sigma_t:.5e} Pa ({:.3} %; \
         σ_i {sigma_i:.5e}, the area change {:.2} %); energy balance {balance:.2e} of the work",
        100.0 * rel(hi, sigma_t),
        100.0 * (sigma_t / sigma_i - 1.0)
    );
    assert!(rel(hi, sigma_t) < 0.01, "transmitted {hi:e} vs {sigma_t:e}");
    assert!(balance < 0.01);
}

#[test]
fn a_free_tied_pair_keeps_its_momentum() {
    // Part a (3 × 3 × 4 elements, z ∈ [0, 4 mm]) tied end to end to part b (2 × 2 × 3, z ∈
    // [4, 10] mm), or conforming (2 × 2 on 2 × 2), or one part (2 × 2 × 7), spinning at ω about
    // the x-axis through the centre of mass while moving at v0: a continuous field that the tie
    // interpolates exactly (it is linear), which then stretches the pair. No load acts: the tie
    // is internal, so Σ m v stays M v0 to round-off, and the energy balance is the one part's.
    let (v0, w) = ([0.3, -0.2, 1.0], [2000.0, 0.0, 0.0]);
    let centre = [0.5 * SIDE, 0.5 * SIDE, 0.005];
    let run = |tied: u8| {
        let mut b = StructureBuilder::new(IntegrationParameters {
            time_step_s: Some(1.5e-7),
            ..Default::default()
        });
        b.add_material(steel_nu0()).unwrap();
        if tied == 2 {
            b.add_part(
                "a",
                "steel",
                block([SIDE, SIDE, 0.01], [2, 2, 7], 0.0),
                PartOptions::default(),
            )
            .unwrap();
            b.add_initial_velocity(InitialVelocitySpec {
                node_set: "a.all".into(),
                velocity_m_s: v0,
                angular_velocity_rad_s: w,
                point_m: centre,
            });
            return b.build().unwrap();
        }
        let (fa, fb) = if tied == 1 { (3, 2) } else { (2, 2) };
        b.add_part(
            "a",
            "steel",
            block([SIDE, SIDE, 0.004], [fa, fa, 4], 0.0),
            PartOptions::default(),
        )
        .unwrap();
        b.add_part(
            "b",
            "steel",
            block([SIDE, SIDE, 0.006], [fb, fb, 3], 0.004),
            PartOptions::default(),
        )
        .unwrap();
        b.add_tie(TieSpec::new("glue", "a.zmax", "b.zmin"));
        for set in ["a.all", "b.all"] {
            b.add_initial_velocity(InitialVelocitySpec {
                node_set: set.into(),
                velocity_m_s: v0,
                angular_velocity_rad_s: w,
                point_m: centre,
            });
        }
        b.build().unwrap()
    };
    let mut balances = Vec::new();
    for tied_fine in [1u8, 0, 2] {
        let mut s = run(tied_fine);
        let m = steel_nu0().density_kg_m3 * SIDE * SIDE * 0.01;
        let total: f64 = s.masses().iter().sum();
        let p0 = s.momentum();
        assert!(rel(total, m) < 1e-13, "mass {total} vs {m}");
        for k in 0..3 {
            assert!((p0[k] - m * v0[k]).abs() < 1e-13 * m, "P0 {p0:?}");
        }
        let ke0 = s.energy_report().kinetic_j;
        let (mut dp, mut balance, mut ie): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for _ in 0..2000 {
            s.step().unwrap();
            let p = s.momentum();
            for k in 0..3 {
                dp = dp.max((p[k] - p0[k]).abs());
            }
            let r = s.energy_report();
            balance = balance.max(r.balance_error_j.abs());
            ie = ie.max(r.internal_j);
        }
        eprintln!(
            "free tied pair ({}), 2000 steps ({:.2} rad): max |P − P0| {dp:.2e} kg·m/s ({:.1e} of \
             M·1 m/s); peak internal energy {ie:.3e} J; max energy balance error {balance:.2e} J \
             ({:.1e} of the initial kinetic energy)",
            ["conforming 2×2", "3×3 on 2×2", "one part"][tied_fine as usize],
            w[0] * s.time_s(),
            dp / m,
            balance / ke0,
        );
        assert!(dp < 1e-14 * m, "momentum drift {dp:e}");
        balances.push(balance / ke0);
    }
    // The central difference's own error on a spinning body (the kinetic energy of the mean of
    // the half-step velocities) is the one-part run's; the ties add nothing measurable to it.
    let one_part = balances[2];
    assert!(one_part < 2.5e-4, "one part: {one_part:e}");
    for b in &balances[..2] {
        assert!(
            rel(*b, one_part) < 0.1,
            "tied {b:e} vs one part {one_part:e}"
        );
    }
}

fn tie_error(edit: impl Fn(&mut StructureBuilder)) -> String {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    b.add_part(
        "fine",
        "steel",
        block([SIDE, SIDE, 0.005], [3, 3, 2], 0.0),
        PartOptions::default(),
    )
    .unwrap();
    edit(&mut b);
    match b.build() {
        Err(e) => e.to_string(),
        Ok(_) => panic!("the tie was accepted"),
    }
}

#[test]
fn bad_ties_are_refused_by_name() {
    let coarse = |b: &mut StructureBuilder, z0: f64, opts: PartOptions| {
        b.add_part(
            "coarse",
            "steel",
            block([SIDE, SIDE, 0.005], [2, 2, 1], z0),
            opts,
        )
        .unwrap();
    };
    // The master face 0.5 mm above the slave face: the master segments are 5 mm wide, so the
    // default tolerance, 5 % of sqrt(A), is 0.25 mm.
    let e = tie_error(|b| {
        coarse(b, 0.0055, PartOptions::default());
        b.add_tie(TieSpec::new("glue", "fine.zmax", "coarse.zmin"));
    });
    assert!(
        e.contains("tie 'glue'")
            && e.contains("node 32 of part 'fine'")
            && e.contains("5.0000e-4 m from the nearest segment of 'coarse.zmin'")
            && e.contains("tolerance 2.5000e-4 m"),
        "{e}"
    );
    // The same gap within a given tolerance is accepted (and kept as the slaves' offset).
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    b.add_part(
        "fine",
        "steel",
        block([SIDE, SIDE, 0.005], [3, 3, 2], 0.0),
        PartOptions::default(),
    )
    .unwrap();
    coarse(&mut b, 0.0055, PartOptions::default());
    b.add_tie(TieSpec {
        tolerance_m: Some(6e-4),
        ..TieSpec::new("glue", "fine.zmax", "coarse.zmin")
    });
    let mut s = b.build().unwrap();
    assert_eq!(s.positions(), s.initial_positions(), "tying moves no node");
    let t = &s.tie_summaries()[0];
    assert_eq!((t.name.as_str(), t.slaves), ("glue", 16));
    assert!((t.max_offset_m - 5e-4).abs() < 1e-15, "{t:?}");
    // A tied slave moves with its masters: the coupling cannot prescribe it.
    let e = s
        .add_node_set_velocity("fine.zmax", DOF_XYZ)
        .expect_err("refused")
        .to_string();
    assert!(e.contains("is a tied slave node"), "{e}");
    let slave = s.node_set("fine.zmax").unwrap()[0] as usize;
    let e = s
        .add_prescribed_velocity(slave, DOF_XYZ, [0.0; 3], TimeFunction::Constant(1.0))
        .expect_err("refused")
        .to_string();
    assert!(e.contains("is a tied slave node"), "{e}");
    // A rigid master.
    let e = tie_error(|b| {
        let rigid = PartOptions {
            rigid: true,
            rigid_constraint: RigidConstraint::Free,
            ..PartOptions::default()
        };
        coarse(b, 0.005, rigid);
        b.add_tie(TieSpec::new("glue", "fine.zmax", "coarse.zmin"));
    });
    assert!(
        e.contains("tie 'glue'") && e.contains("of part 'coarse'") && e.contains("rigid part"),
        "{e}"
    );
    // A fixed slave.
    let e = tie_error(|b| {
        coarse(b, 0.005, PartOptions::default());
        b.add_constraint(ConstraintSpec::Fixed {
            node_set: "fine.zmax".into(),
            dofs: 0b001,
        });
        b.add_tie(TieSpec::new("glue", "fine.zmax", "coarse.zmin"));
    });
    assert!(e.contains("is fixed or has a prescribed velocity"), "{e}");
    // A surface tied to itself, and an unknown set.
    let e = tie_error(|b| {
        b.add_tie(TieSpec::new("self", "fine.zmax", "fine.zmax"));
    });
    assert!(e.contains("cannot also be a master"), "{e}");
    let e = tie_error(|b| {
        b.add_tie(TieSpec::new("glue", "fine.zmax", "coarse.zmin"));
    });
    assert!(e.contains("unknown segment set 'coarse.zmin'"), "{e}");
}

const TIED_MODEL: &str = r#"
[structure]
end_time_s = 1.0e-5

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.0
density_kg_m3 = 7850.0

[[structure.part]]
name = "fine"
material = "steel"
mesh = { kind = "block", size_m = [0.01, 0.01, 0.005], divisions = [3, 3, 2] }

[[structure.part]]
name = "coarse"
material = "steel"
mesh = { kind = "block", size_m = [0.01, 0.01, 0.005], divisions = [2, 2, 1] }
offset_m = [0.0, 0.0, 0.005]

[[structure.tie]]
name = "glue"
slave = "fine.zmax"
master = "coarse.zmin"
"#;

#[test]
fn a_tie_in_a_model_file_and_its_located_error() {
    use percussim_core::model::Model;
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(TIED_MODEL, "tied.toml").unwrap_or_else(|e| panic!("{e}"));
    let mut built = model.build(&registry).unwrap_or_else(|e| panic!("{e}"));
    let s = built.structure.as_mut().expect("a structure");
    let m: f64 = s.masses().iter().sum();
    assert!(rel(m, 7850.0 * 0.01 * 0.01 * 0.01) < 1e-13);
    // The coarse part 1 mm away: the error points at the tie's name.
    let bad = TIED_MODEL.replace("[0.0, 0.0, 0.005]", "[0.0, 0.0, 0.006]");
    let e = Model::parse(bad.as_str(), "tied.toml")
        .unwrap()
        .build(&registry)
        .err()
        .expect("refused");
    let line = bad.lines().position(|l| l == "name = \"glue\"").unwrap() + 1;
    eprintln!("{}:{:?}:{:?}: {}", e.file, e.line, e.column, e.message);
    assert!(
        e.message.contains("tie 'glue'") && e.message.contains("node 32 of part 'fine'"),
        "{}",
        e.message
    );
    assert_eq!((e.line, e.column), (Some(line), Some(8)));
}
