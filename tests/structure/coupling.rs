//! The per-step coupling interface against closed forms: the enclosed volume of a cavity (a
//! meshed bore is its inscribed polygon's prism; a piston face moving by dx changes it by
//! −A·dx), its change over an exchange, node-set forces (Newton: momentum = F·t), prescribed
//! node-set velocities and their reactions (M·a; a spring's k·u), and the errors for bad names.

use percussim_core::structure::{
    mesher, CavitySpec, DiscreteSpec, IntegrationParameters, LoadSpec, PartOptions,
    RigidConstraint, Structure, StructureBuilder, TimeFunction, DOF_XYZ,
};

use super::common::{rel, steel};

/// Area of the polygon of `n` vertices inscribed in a circle of radius `r`.
fn inscribed_polygon_area(r: f64, n: usize) -> f64 {
    0.5 * n as f64 * r * r * (2.0 * std::f64::consts::PI / n as f64).sin()
}

const R: f64 = 0.01;
const N_THETA: usize = 32;
const TUBE_LENGTH: f64 = 0.04;

/// A fixed rigid tube (bore radius R, axis z, z ∈ [0, 0.04]) and, with `piston`, a free rigid
/// square block `side × side × 0.02` centred on the axis from z = 0 moving along +z at `v`.
/// The cavity `chamber` wets the bore and, with the piston, its side faces and top face.
fn bore_and_piston(piston: Option<(f64, f64)>, interval: [f64; 2]) -> Structure {
    bore_and_guided_piston(piston, interval, RigidConstraint::Free)
}

/// [`bore_and_piston`] with the piston's rigid constraint `constraint`.
fn bore_and_guided_piston(
    piston: Option<(f64, f64)>,
    interval: [f64; 2],
    constraint: RigidConstraint,
) -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters {
        time_step_s: Some(1e-6),
        ..Default::default()
    });
    b.add_material(steel()).unwrap();
    let tube = mesher::tube(R, R + 0.003, TUBE_LENGTH, N_THETA, 1, 8).unwrap();
    let fixed = PartOptions {
        rigid: true,
        rigid_constraint: RigidConstraint::Fixed,
        ..Default::default()
    };
    b.add_part("liner", "steel", tube, fixed).unwrap();
    let mut sets = vec!["liner.inner".to_string()];
    if let Some((side, v)) = piston {
        let mut m = mesher::block([side, side, 0.02], [2, 2, 4]).unwrap();
        m.translate([-0.5 * side, -0.5 * side, 0.0]);
        let free = PartOptions {
            rigid: true,
            initial_velocity_m_s: [0.0, 0.0, v],
            rigid_constraint: constraint,
            ..Default::default()
        };
        b.add_part("piston", "steel", m, free).unwrap();
        for f in ["xmin", "xmax", "ymin", "ymax", "zmax"] {
            sets.push(format!("piston.{f}"));
        }
    }
    b.add_cavity(CavitySpec {
        name: "chamber".into(),
        segment_sets: sets,
        axis_origin_m: [0.0; 3],
        axis_direction: [0.0, 0.0, 1.0],
        interval_m: interval,
        initial_pressure_pa: 0.0,
    });
    b.build().unwrap()
}

#[test]
fn a_meshed_bore_encloses_its_polygon_prism_clipped_to_the_interval() {
    let polygon = inscribed_polygon_area(R, N_THETA);
    for (interval, length) in [
        ([-1.0, 1.0], TUBE_LENGTH),
        ([0.005, 0.0123], 0.0123 - 0.005),
        ([0.035, 0.5], TUBE_LENGTH - 0.035),
    ] {
        let s = bore_and_piston(None, interval);
        let cav = s.cavity_id("chamber").unwrap();
        let v = s.cavity_volume_m3(cav);
        // Exact for the mesh (the segments are planar; the interval cuts them exactly) ...
        assert!(
            rel(v, polygon * length) < 1e-12,
            "{interval:?}: V = {v:e}, polygon prism {:e}",
            polygon * length
        );
        // ... and π r² L within the inscribed polygon's deficit (0.64 % at 32 sides).
        let circle = std::f64::consts::PI * R * R * length;
        let deficit = 1.0 - polygon / (std::f64::consts::PI * R * R);
        assert!((rel(v, circle) - deficit).abs() < 1e-12);
        assert!(deficit < 0.0065);
        // Nothing has moved since assembly.
        assert_eq!(s.volume_change_since_exchange_m3(cav), 0.0);
    }
}

#[test]
fn a_piston_moving_by_dx_changes_the_volume_by_minus_a_dx() {
    let (side, v, interval) = (0.01, 10.0, [0.005, 0.035]);
    let mut s = bore_and_piston(Some((side, v)), interval);
    let cav = s.cavity_id("chamber").unwrap();
    let area = side * side;
    // The bore over the interval minus the piston below its top face (z = 0.02) — both walls
    // cut exactly by the interval's lower plane; the top face itself adds nothing.
    let v0 = inscribed_polygon_area(R, N_THETA) * (interval[1] - interval[0])
        - area * (0.02 - interval[0]);
    assert!(rel(s.cavity_volume_m3(cav), v0) < 1e-12);
    let top = s.node_set("piston.zmax").unwrap()[0] as usize;
    let z0 = s.positions()[top][2];
    let dt = s.time_step_s();
    let mut rate_integral = 0.0;
    for exchange in 0..4 {
        s.begin_exchange();
        let v_begin = s.cavity_volume_m3(cav);
        let z_begin = s.positions()[top][2];
        for _ in 0..50 {
            s.step().unwrap();
            rate_integral += s.cavity_volume_rate_m3_s(cav) * dt;
        }
        let dx = s.positions()[top][2] - z_begin;
        assert!(rel(dx, v * 50.0 * dt) < 1e-9, "the piston moves freely");
        let dv = s.volume_change_since_exchange_m3(cav);
        assert!(
            rel(dv, -area * dx) < 1e-9,
            "exchange {exchange}: ΔV = {dv:e}, −A·dx = {:e}",
            -area * dx
        );
        assert_eq!(dv, s.cavity_volume_m3(cav) - v_begin);
    }
    // The volume and the volume rate (the flow the walls displace) agree over the run.
    let dx = s.positions()[top][2] - z0;
    assert!(rel(s.cavity_volume_m3(cav) - v0, -area * dx) < 1e-9);
    assert!(rel(rate_integral, -area * dx) < 1e-9);
}

/// A piston guided along the cavity's axis (its volume, loads, volume rate and work taken from
/// the body's axial profile) gives what the same piston free gives (every segment clipped and
/// loaded node by node), step by step to round-off, with the cavity pressurised so that the
/// pistons accelerate; the volume follows −A·dx as for the free one.
#[test]
fn a_guided_piston_matches_the_free_one_step_by_step() {
    let (side, v, interval) = (0.01, 10.0, [0.005, 0.035]);
    let guided = RigidConstraint::Guided {
        translations: [true, true, false],
        rotations: [true; 3],
    };
    let mut fast = bore_and_guided_piston(Some((side, v)), interval, guided);
    let mut free = bore_and_piston(Some((side, v)), interval);
    let (cf, cs) = (
        fast.cavity_id("chamber").unwrap(),
        free.cavity_id("chamber").unwrap(),
    );
    let top = free.node_set("piston.zmax").unwrap()[0] as usize;
    let z0 = free.positions()[top][2];
    let v0 = free.cavity_volume_m3(cs);
    assert!(rel(fast.cavity_volume_m3(cf), v0) < 1e-12);
    // 16 exchanges: the piston's lower end stays below the interval (so the volume follows
    // −A·dx), and its side segments' centroids cross the interval's lower end on the way.
    for exchange in 0..16 {
        for s in [&mut fast, &mut free] {
            s.begin_exchange();
            let c = s.cavity_id("chamber").unwrap();
            s.set_cavity_pressure(c, 5e5);
            for _ in 0..25 {
                s.step().unwrap();
            }
        }
        let (vf, vs) = (fast.cavity_volume_m3(cf), free.cavity_volume_m3(cs));
        assert!(rel(vf, vs) < 1e-12, "exchange {exchange}: {vf:e} vs {vs:e}");
        let (df, ds) = (
            fast.volume_change_since_exchange_m3(cf),
            free.volume_change_since_exchange_m3(cs),
        );
        let dv_scale = side * side * v * 25.0 * free.time_step_s();
        assert!(
            (df - ds).abs() < 1e-9 * dv_scale,
            "exchange {exchange}: ΔV {df:e} vs {ds:e}"
        );
        let (rf, rs) = (
            fast.cavity_volume_rate_m3_s(cf),
            free.cavity_volume_rate_m3_s(cs),
        );
        assert!(
            rel(rf, rs) < 1e-12,
            "exchange {exchange}: rate {rf:e} vs {rs:e}"
        );
        let (wf, ws) = (fast.cavity_load_work_j(cf), free.cavity_load_work_j(cs));
        assert!(
            rel(wf, ws) < 1e-12,
            "exchange {exchange}: work {wf:e} vs {ws:e}"
        );
        let (pf, ps) = (fast.positions()[top], free.positions()[top]);
        for k in 0..3 {
            assert!((pf[k] - ps[k]).abs() < 1e-14, "{pf:?} vs {ps:?}");
        }
    }
    // The pressure on the top face drove the piston back; the volume is still −A·dx.
    let dx = fast.positions()[top][2] - z0;
    assert!(fast.velocities()[top][2] < v);
    assert!(rel(fast.cavity_volume_m3(cf) - v0, -side * side * dx) < 1e-9);
}

/// A free steel block 0.02 × 0.02 × 0.04 (2 × 2 × 4 hexes, part `block`), no gravity.
fn free_block_builder() -> StructureBuilder {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel()).unwrap();
    let m = mesher::block([0.02, 0.02, 0.04], [2, 2, 4]).unwrap();
    b.add_part("block", "steel", m, PartOptions::default())
        .unwrap();
    b
}

/// [`free_block_builder`], with a spring of total stiffness `k_spring` from all its nodes to
/// the ground.
fn free_block(k_spring: Option<f64>) -> Structure {
    let mut b = free_block_builder();
    if let Some(k) = k_spring {
        b.add_discrete(DiscreteSpec {
            node_set_a: "block.all".into(),
            node_set_b: None,
            stiffness_n_m: k,
            damping_n_s_m: 0.0,
            direction: None,
        });
    }
    b.build().unwrap()
}

fn total_mass(s: &Structure) -> f64 {
    s.masses().iter().sum()
}

#[test]
fn a_node_set_force_acts_every_step_until_changed() {
    let f = [3.0, -2.0, 50.0];
    // The same force as a constant node-force load, for comparison.
    let mut loaded = {
        let mut b = free_block_builder();
        b.add_load(LoadSpec::NodeForce {
            node_set: "block.zmax".into(),
            force_n: f,
            scale: TimeFunction::Constant(1.0),
        });
        b.build().unwrap()
    };
    let mut s = free_block(None);
    let top = s.add_node_set_force("block.zmax").unwrap();
    s.set_node_set_force(top, f);
    assert_eq!(s.node_set_force(top), f);
    let (n1, n2) = (40, 25);
    for _ in 0..n1 {
        s.step().unwrap();
        loaded.step().unwrap();
    }
    // It acts exactly as the load does, its work included in the energy balance.
    assert_eq!(s.positions(), loaded.positions());
    let (r, r_load) = (s.energy_report(), loaded.energy_report());
    assert!(r.external_work_j > 0.0);
    assert_eq!(r.external_work_j, r_load.external_work_j);
    assert_eq!(r.balance_error_j, r_load.balance_error_j);
    s.set_node_set_force(top, [0.0; 3]);
    for _ in 0..n2 {
        s.step().unwrap();
    }
    // Newton: the momentum is the impulse F·n1·Δt, then stays.
    let dt = s.time_step_s();
    let p = s.momentum();
    for k in 0..3 {
        assert!(
            rel(p[k], f[k] * n1 as f64 * dt) < 1e-9,
            "momentum {p:?}, impulse {:?}",
            f.map(|x| x * n1 as f64 * dt)
        );
    }
}

#[test]
fn a_prescribed_node_set_velocity_reacts_with_m_a() {
    let mut s = free_block(None);
    let all = s.add_node_set_velocity("block.all", DOF_XYZ).unwrap();
    let (a, dt, m) = ([0.0, 0.0, 2.0e4], s.time_step_s(), total_mass(&s));
    // v(t) = a·t at the half steps: after the first step every step changes v by a·Δt.
    let mut steps = 0;
    let ramp = |s: &mut Structure, n: u64| {
        let t = (n as f64 + 0.5) * dt;
        s.set_node_set_velocity(all, a.map(|x| x * t));
    };
    ramp(&mut s, 0);
    s.step().unwrap();
    steps += 1;
    s.begin_exchange();
    for _ in 0..30 {
        ramp(&mut s, steps);
        s.step().unwrap();
        steps += 1;
        let r = s.node_set_reaction_force(all);
        assert!(rel(r[2], m * a[2]) < 1e-9, "R = {r:?}, M·a = {}", m * a[2]);
        assert!(r[0].abs() < 1e-9 * m * a[2] && r[1].abs() < 1e-9 * m * a[2]);
    }
    let j = s.reaction_impulse_since_exchange_n_s(all);
    assert!(rel(j[2], m * a[2] * 30.0 * dt) < 1e-9);
    // Every node moves with the prescribed velocity.
    let v_now = a[2] * (steps as f64 - 0.5) * dt;
    assert!(s.velocities().iter().all(|v| rel(v[2], v_now) < 1e-12));
}

#[test]
fn a_node_set_held_at_constant_velocity_against_a_spring_reads_k_u() {
    let k = 2.0e5;
    let mut s = free_block(Some(k));
    let all = s.add_node_set_velocity("block.all", DOF_XYZ).unwrap();
    let v = [0.0, 1.0, 0.0];
    s.set_node_set_velocity(all, v);
    let nodes = s.node_set("block.all").unwrap().to_vec();
    for step in 0..40 {
        // The spring force of this step acts at the positions the step starts from.
        let u: f64 = nodes
            .iter()
            .map(|&n| s.positions()[n as usize][1] - s.initial_positions()[n as usize][1])
            .sum::<f64>()
            / nodes.len() as f64;
        s.step().unwrap();
        let r = s.node_set_reaction_force(all);
        if step == 0 {
            continue; // the first step also accelerates the block from rest to v
        }
        assert!(
            rel(r[1], k * u) < 1e-9,
            "step {step}: R = {r:?}, k·u = {}",
            k * u
        );
    }
}

#[test]
fn coupling_handles_are_resolved_by_name_with_clear_errors() {
    let mut s = free_block(None);
    let e = s.add_node_set_force("block.top").unwrap_err().to_string();
    assert!(e.contains("block.top") && e.contains("block.zmax"), "{e}");
    s.add_node_set_force("block.zmax").unwrap();
    let e = s.add_node_set_force("block.zmax").unwrap_err().to_string();
    assert!(e.contains("already"), "{e}");
    let e = s
        .add_node_set_velocity("block.zmin", 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dofs"), "{e}");
    s.add_node_set_velocity("block.zmin", 0b100).unwrap();
    // block.all shares the bottom nodes, whose z is prescribed already; x is free.
    let e = s
        .add_node_set_velocity("block.all", DOF_XYZ)
        .unwrap_err()
        .to_string();
    assert!(e.contains("already has a fixed or prescribed"), "{e}");
    s.add_node_set_velocity("block.all", 0b001).unwrap();
    let e = s.cavity_id("nope").unwrap_err().to_string();
    assert!(e.contains("nope"), "{e}");
    // Nodes of rigid parts are driven through their body only.
    let mut rigid = bore_and_piston(None, [0.0, 1.0]);
    let e = rigid
        .add_node_set_velocity("liner.all", DOF_XYZ)
        .unwrap_err()
        .to_string();
    assert!(e.contains("rigid"), "{e}");
}
