//! Half models (`[structure] half_model = true`, book: structure.md#half-models): a model
//! symmetric about the plane y = 0 run on its half at y ≥ 0 must give the whole model's motion
//! to round-off. The explicit scheme keeps a symmetric state symmetric, and on the plane the
//! whole model's nodes already move in it, so the half with the plane's y velocity held is the
//! same system — provided the half takes half of every total given for the whole machine: a
//! node force, a spring–damper and a mass spread over node sets (a node on the plane counting
//! half), a rigid part's given mass, a stop's restitution damping.
//!
//! The machine here has all of them: an elastic tube (16 hexes around, nodes on the plane at
//! 0° and 180°) on spring–dampers to ground over its outer surface, carrying a discrete mass
//! there and pushed along z by a node force on its top ring, a pressure in its bore, and a free
//! rigid slug inside (given mass, started at 3 m/s) caught by a stop with restitution 0.5.

use percussim_core::structure::{Structure, StructureSection};

use super::common::structure_from_toml;

#[derive(serde::Deserialize)]
struct Wrapper {
    structure: StructureSection,
}

const MACHINE: &str = r#"
[structure]
end_time_s = 4e-4

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0

[[structure.part]]
name = "tube"
material = "steel"
mesh = { kind = "tube", inner_radius_m = 0.01, outer_radius_m = 0.02, length_m = 0.03, circumferential_divisions = 16, radial_divisions = 2, axial_divisions = 3 }

[[structure.part]]
name = "slug"
material = "steel"
rigid = true
rigid_mass_kg = 0.2
initial_velocity_m_s = [0.0, 0.0, 3.0]
mesh = { kind = "shaft", core_divisions = 2, radial_divisions = 1, sections = [ { radius_m = 0.008, length_m = 0.01, axial_divisions = 1 } ] }
offset_m = [0.0, 0.0, 0.01]

[[structure.discrete]]
kind = "spring"
node_set_a = "tube.outer"
stiffness_n_m = 4e8
damping_n_s_m = 2e3

[[structure.discrete]]
kind = "mass"
node_set = "tube.outer"
mass_kg = 0.05

[[structure.discrete]]
kind = "stop"
node_set_a = "slug.axis"
direction = [0.0, 0.0, 1.0]
travel_m = 2e-4
stiffness_n_m = 1e8
restitution = 0.5

[[structure.load]]
kind = "node_force"
node_set = "tube.zmax"
force_n = [0.0, 0.0, 2e4]

[[structure.load]]
kind = "pressure"
segment_set = "tube.inner"
pressure_pa = 5e6
"#;

fn machine(half: bool) -> Structure {
    let text = if half {
        MACHINE.replace("end_time_s = 4e-4", "end_time_s = 4e-4\nhalf_model = true")
    } else {
        MACHINE.to_string()
    };
    structure_from_toml(&text, std::path::Path::new("."))
}

/// The index in `s` of the node initially at `x` (within 1 nm).
fn node_at(s: &Structure, x: [f64; 3]) -> usize {
    s.initial_positions()
        .iter()
        .position(|p| (0..3).all(|k| (p[k] - x[k]).abs() < 1e-9))
        .unwrap_or_else(|| panic!("no node at {x:?}"))
}

#[test]
fn a_half_model_moves_as_its_whole_model() {
    let (mut whole, mut half) = (machine(false), machine(true));
    assert!(half.is_half_model() && !whole.is_half_model());
    assert_eq!(half.mirror_count(), 2.0);
    // The half keeps 8 of the tube's 16 columns of hexes and the slug's elements at y ≥ 0.
    let count = |s: &Structure, part: &str| s.parts()[s.part_index(part).unwrap()].elements.len();
    assert_eq!(2 * count(&half, "tube"), count(&whole, "tube"));
    assert_eq!(2 * count(&half, "slug"), count(&whole, "slug"));
    // The half's stable step is at least the whole's (its modes are the whole's symmetric
    // ones); both run the whole's.
    assert!(
        half.stable_time_step_s() >= whole.stable_time_step_s() * (1.0 - 1e-6),
        "half {:e} s, whole {:e} s",
        half.stable_time_step_s(),
        whole.stable_time_step_s()
    );
    half.set_time_step_s(whole.time_step_s()).unwrap();
    // Watched: a bore node on the plane (0°), one off it (90°), the outer wall at the top, and
    // the slug.
    let watched = [
        [0.01, 0.0, 0.0],
        [0.0, 0.01, 0.01],
        [
            0.02 * (std::f64::consts::PI / 4.0).cos(),
            0.02 * (std::f64::consts::PI / 4.0).sin(),
            0.03,
        ],
        [0.0, 0.0, 0.02],
    ];
    let (iw, ih) = (
        watched.map(|x| node_at(&whole, x)),
        watched.map(|x| node_at(&half, x)),
    );
    let (mut worst, mut scale) = ([0.0f64; 4], [0.0f64; 4]);
    let mut slug_turned = false;
    while whole.time_s() < 4e-4 {
        whole.step().unwrap();
        half.step().unwrap();
        for (i, (a, b)) in iw.iter().zip(&ih).enumerate() {
            let (uw, uh) = (displacement(&whole, *a), displacement(&half, *b));
            for k in 0..3 {
                worst[i] = worst[i].max((uw[k] - uh[k]).abs());
                scale[i] = scale[i].max(uw[k].abs());
            }
        }
        slug_turned |= whole.velocities()[iw[3]][2] < 0.0;
    }
    // The slug was caught and thrown back within the run, so the stop's damping counted.
    assert!(slug_turned, "the slug never reached its stop");
    for (i, what) in ["bore at 0°", "bore at 90°", "outer top at 45°", "slug"]
        .iter()
        .enumerate()
    {
        eprintln!(
            "half model, {what}: largest difference {:.3e} m of {:.3e} m",
            worst[i], scale[i]
        );
        assert!(
            worst[i] <= 1e-9 * scale[i],
            "{what}: the half model departs from the whole by {:e} m (displacements up to {:e} m)",
            worst[i],
            scale[i]
        );
    }
    // The energies are the half's: half the whole's.
    let (ew, eh) = (whole.energy_report(), half.energy_report());
    for (what, w, h) in [
        ("kinetic", ew.kinetic_j, eh.kinetic_j),
        ("internal", ew.internal_j, eh.internal_j),
        ("external work", ew.external_work_j, eh.external_work_j),
    ] {
        assert!(
            (2.0 * h / w - 1.0).abs() < 1e-8,
            "{what}: half {h:e} J, whole {w:e} J"
        );
    }
}

fn displacement(s: &Structure, n: usize) -> [f64; 3] {
    let (x, x0) = (s.positions()[n], s.initial_positions()[n]);
    [x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]]
}

/// A mesh that has no node plane at y = 0 (an odd number of hexes around) cannot be halved: the
/// error names the part and the element across the plane.
#[test]
fn a_mesh_across_the_plane_is_refused() {
    let text = MACHINE
        .replace("end_time_s = 4e-4", "end_time_s = 4e-4\nhalf_model = true")
        .replace(
            "circumferential_divisions = 16",
            "circumferential_divisions = 15",
        );
    let w: Wrapper = toml::from_str(&text).unwrap();
    let e = w
        .structure
        .build(std::path::Path::new("."))
        .err()
        .expect("refused")
        .to_string();
    for says in [
        "part 'tube' in the half model",
        "crosses the symmetry plane y = 0",
        "node plane at y = 0",
    ] {
        assert!(e.contains(says), "`{says}` in: {e}");
    }
}

/// The sealing gaps of a half model are fitted to the whole surfaces (each node off the plane
/// with its mirror image): a piston 50 µm off centre along x and tilted 0.1° about y in a bore
/// whose x > 0 half was set moving at 2 m/s (so that the bore is no longer a cylinder after
/// 5 µs) gives the whole model's clearance, eccentricity and tilt. Fitted to the half arcs alone
/// the least-squares cylinder is another one (here h comes out 3.3 µm and e 0.3 µm off).
#[test]
fn a_half_model_fits_its_gaps_to_the_whole_surfaces() {
    const GAP: &str = r#"
[structure]
end_time_s = 1e-5

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0

[[structure.part]]
name = "liner"
material = "steel"
mesh = { kind = "tube", inner_radius_m = 0.0102, outer_radius_m = 0.02, length_m = 0.04, circumferential_divisions = 16, radial_divisions = 1, axial_divisions = 4 }

[[structure.part]]
name = "piston"
material = "steel"
mesh = { kind = "shaft", core_divisions = 4, radial_divisions = 1, sections = [ { radius_m = 0.01, length_m = 0.03, axial_divisions = 3 } ] }
offset_m = [5e-5, 0.0, 0.005]
rotation_deg = [0.0, 0.1, 0.0]
rotation_point_m = [5e-5, 0.0, 0.02]

[[structure.gap]]
name = "seal"
liner = "liner.inner"
piston = "piston.outer"

[[structure.set]]
name = "liner_right"
part = "liner"
box = { min_m = [1e-4, -1.0, -1.0], max_m = [1.0, 1.0, 1.0] }

[[structure.initial_velocity]]
node_set = "liner_right"
velocity_m_s = [2.0, 0.0, 0.0]
"#;
    let build = |half: bool| {
        let text = if half {
            GAP.replace("end_time_s = 1e-5", "end_time_s = 1e-5\nhalf_model = true")
        } else {
            GAP.to_string()
        };
        let mut s = structure_from_toml(&text, std::path::Path::new("."));
        s.set_time_step_s(1e-7).unwrap();
        while s.time_s() < 5e-6 - 1e-12 {
            s.step().unwrap();
        }
        s.update_gaps().unwrap();
        s.gap_signals(s.gap_id("seal").unwrap())
    };
    let (whole, half) = (build(false), build(true));
    eprintln!("gap whole {whole:?}, half {half:?}");
    // The bore moved and changed shape: e is no longer the piston's 50 µm offset.
    assert!((whole[1] - 5e-5).abs() > 1e-6, "whole e {:e}", whole[1]);
    for (k, what) in ["h", "e", "tilt", "overlap"].iter().enumerate() {
        assert!(
            (half[k] - whole[k]).abs() <= 1e-9 * whole[k].abs().max(1e-9),
            "{what}: half {:e}, whole {:e}",
            half[k],
            whole[k]
        );
    }
}
