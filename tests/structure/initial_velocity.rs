//! Initial velocities on node sets, `v = v0 + ω × (x − x0)`: the momentum and kinetic energy of
//! the initial state against the hand calculation of the lumped masses, the precedence over the
//! part's velocity, and the impact of two halves of one bar set moving against each other
//! against wave theory (`σ = ρ c0 v0/2`, equal impedances).

use percussim_core::structure::{
    InitialVelocitySpec, IntegrationParameters, PartOptions, RigidConstraint, SetKind, SetSelector,
    SetSpec, Structure, StructureBuilder,
};

use super::common::{bar, rel, steel_nu0};

const A: f64 = 0.01;
const L: f64 = 0.1;
const N: usize = 10;

fn bar_with(part_v: [f64; 3], sets: Vec<InitialVelocitySpec>) -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    let opts = PartOptions {
        initial_velocity_m_s: part_v,
        ..PartOptions::default()
    };
    b.add_part("bar", "steel", bar(A, L, N, 0.0), opts).unwrap();
    for s in sets {
        b.add_initial_velocity(s);
    }
    b.build().unwrap()
}

#[test]
fn a_rotating_node_set_has_the_hand_calculated_momentum_and_energy() {
    // The whole bar: v0 along z and ω about its axis (x0 on the axis). Every node lies at
    // r² = A²/2 from the axis, and the corners of a layer cancel each other's ω × r: P = M v0,
    // T = ½ M v0² + ½ ω² M A²/2.
    let (v0, w) = (3.0, 200.0);
    let s = bar_with(
        [0.0, 0.0, 1.0],
        vec![InitialVelocitySpec {
            node_set: "bar.all".into(),
            velocity_m_s: [0.0, 0.0, v0],
            angular_velocity_rad_s: [0.0, 0.0, w],
            point_m: [0.5 * A, 0.5 * A, 0.0],
        }],
    );
    let m = steel_nu0().density_kg_m3 * A * A * L;
    let (p, t) = (s.momentum(), s.energy_report().kinetic_j);
    let t_hand = 0.5 * m * v0 * v0 + 0.5 * w * w * m * A * A / 2.0;
    eprintln!(
        "node-set velocity field: P {p:?} vs [0, 0, {:.6e}]; T {t:.9e} vs {t_hand:.9e} J ({:.1e})",
        m * v0,
        rel(t, t_hand)
    );
    assert!(p[0].abs() < 1e-15 && p[1].abs() < 1e-15);
    assert!(rel(p[2], m * v0) < 1e-13);
    assert!(rel(t, t_hand) < 1e-13);
    // The node at (A, 0, z): ω × (x − x0) = w ẑ × (A/2, −A/2, z) = (w A/2, w A/2, 0).
    let x = s.initial_positions();
    let i = (0..x.len())
        .find(|&i| x[i][0] == A && x[i][1] == 0.0)
        .unwrap();
    assert_eq!(s.velocities()[i], [w * 0.5 * A, w * 0.5 * A, v0]);
}

#[test]
fn a_node_set_velocity_replaces_the_parts_on_its_nodes() {
    // Part at u, its end face zmax (half an element layer: M/(2N)) at v: P = M u + M/(2N) (v − u).
    let (u, v) = (1.0, 3.0);
    let s = bar_with(
        [0.0, 0.0, u],
        vec![
            InitialVelocitySpec::uniform("bar.zmin", [0.0, 0.0, -5.0]),
            // A later entry wins on the nodes they share: zmin ends at v too.
            InitialVelocitySpec::uniform("bar.zmax", [0.0, 0.0, v]),
            InitialVelocitySpec::uniform("bar.zmin", [0.0, 0.0, v]),
        ],
    );
    let m = steel_nu0().density_kg_m3 * A * A * L;
    let me = m / (2.0 * N as f64);
    let p_hand = m * u + 2.0 * me * (v - u);
    let t_hand = 0.5 * (m - 2.0 * me) * u * u + 0.5 * 2.0 * me * v * v;
    let (p, t) = (s.momentum()[2], s.energy_report().kinetic_j);
    eprintln!("node-set precedence: P {p:.9e} vs {p_hand:.9e}; T {t:.9e} vs {t_hand:.9e} J");
    assert!(rel(p, p_hand) < 1e-13 && rel(t, t_hand) < 1e-13);
}

#[test]
fn two_halves_of_one_bar_meeting_launch_half_rho_c0_v() {
    // One bar (1 mm elements, L = 0.2 m), the nodes below L/2 at v0 towards the rest: the two
    // halves meet as two equal bars do, σ = −ρ c0 v0/2 on both sides for L/c0.
    let (len, n, v0) = (0.2, 200, 2.0);
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    b.add_part("bar", "steel", bar(A, len, n, 0.0), PartOptions::default())
        .unwrap();
    b.add_set(SetSpec {
        name: "striker".into(),
        kind: SetKind::Nodes,
        select: SetSelector::Box {
            part: Some("bar".into()),
            min_m: [-1.0, -1.0, -1.0],
            max_m: [1.0, 1.0, 0.5 * len - 1e-6],
        },
    });
    b.add_initial_velocity(InitialVelocitySpec::uniform("striker", [0.0, 0.0, v0]));
    let mut s = b.build().unwrap();
    let mat = steel_nu0();
    let c0 = mat.bar_wave_speed_m_s();
    let sigma = -0.5 * mat.density_kg_m3 * c0 * v0;
    // At z = 0.6 L the front arrives at 0.1 L/c0, the unloading from the striker's free end at
    // 0.9 L/c0 (the one from the rod's free end later, 1.3 L/c0).
    let sec = s
        .select_section("bar", [0.0, 0.0, 0.6 * len + 0.0005], [0.0, 0.0, 1.0])
        .unwrap();
    let mut rows = Vec::new();
    while s.time_s() < 0.9 * len / c0 {
        s.step().unwrap();
        rows.push((s.time_s(), s.section_mean_normal_stress_pa(&sec)));
    }
    let (a, z) = (0.3 * len / c0, 0.7 * len / c0);
    let w: Vec<f64> = rows
        .iter()
        .filter(|r| r.0 > a && r.0 < z)
        .map(|r| r.1)
        .collect();
    let plateau = w.iter().sum::<f64>() / w.len() as f64;
    let report = s.energy_report();
    eprintln!(
        "halves meeting: σ(0.6 L) {plateau:.5e} vs {sigma:.5e} Pa ({:.3} %); energy balance \
         {:.2e} of the initial kinetic energy",
        100.0 * rel(plateau, sigma),
        report.balance_error_j.abs() / (report.total_j - report.balance_error_j)
    );
    assert!(rel(plateau, sigma) < 0.02);
    assert!(report.balance_error_j.abs() < 0.01 * (report.total_j - report.balance_error_j));
}

#[test]
fn rigid_nodes_take_the_parts_velocity() {
    let mut b = StructureBuilder::new(IntegrationParameters {
        time_step_s: Some(1e-7),
        ..Default::default()
    });
    b.add_material(steel_nu0()).unwrap();
    let rigid = PartOptions {
        rigid: true,
        rigid_constraint: RigidConstraint::Free,
        ..PartOptions::default()
    };
    b.add_part("hammer", "steel", bar(A, L, N, 0.0), rigid)
        .unwrap();
    b.add_initial_velocity(InitialVelocitySpec::uniform("hammer.zmax", [0.0, 0.0, 1.0]));
    let e = b.build().err().expect("refused").to_string();
    assert!(
        e.contains("initial velocity on 'hammer.zmax'")
            && e.contains("of part 'hammer'")
            && e.contains("rigid part"),
        "{e}"
    );
    let e = bar_with_err(vec![InitialVelocitySpec::uniform("bar.nowhere", [0.0; 3])]);
    assert!(e.contains("unknown node set 'bar.nowhere'"), "{e}");
}

fn bar_with_err(sets: Vec<InitialVelocitySpec>) -> String {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    b.add_part("bar", "steel", bar(A, L, N, 0.0), PartOptions::default())
        .unwrap();
    for s in sets {
        b.add_initial_velocity(s);
    }
    b.build().err().expect("refused").to_string()
}
