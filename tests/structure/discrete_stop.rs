//! One-sided stops (`[[structure.discrete]] kind = "stop"`): a rigid body thrown onto a stop
//! given by its restitution rebounds with `v_after = −e·v_before`; a cushion after free travel
//! turns the body at `travel + v·sqrt(m/k)` and gives it back its speed; with gravity the body
//! comes to rest on the stop at the static penetration `m·g/k`.

use percussim_core::structure::StructureSection;

use super::common::rel;

#[derive(serde::Deserialize)]
struct Wrapper {
    structure: StructureSection,
}

/// A 10 kg rigid puck (rigid_mass_kg) with one stop written in TOML as `stop`.
fn puck(v0: f64, gravity: f64, stop: &str) -> percussim_core::structure::Structure {
    try_puck(v0, gravity, stop, "").unwrap()
}

/// [`puck`] with more part keys (`part_extra`), as the build's result.
fn try_puck(
    v0: f64,
    gravity: f64,
    stop: &str,
    part_extra: &str,
) -> Result<percussim_core::structure::Structure, String> {
    let text = format!(
        r#"
[structure]
end_time_s = 1.0
time_step_s = 1e-6
gravity_m_s2 = [0.0, 0.0, {gravity}]

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0

[[structure.part]]
name = "puck"
material = "steel"
mesh = {{ kind = "shaft", sections = [{{ radius_m = 0.03, length_m = 0.02, axial_divisions = 1 }}, {{ radius_m = 0.02, length_m = 0.02, axial_divisions = 1 }}], core_divisions = 2, radial_divisions = 1 }}
rigid = true
rigid_mass_kg = 10.0
initial_velocity_m_s = [0.0, 0.0, {v0}]
{part_extra}

[[structure.discrete]]
{stop}
"#
    );
    let w: Wrapper = toml::from_str(&text).map_err(|e| e.to_string())?;
    w.structure
        .build(std::path::Path::new("."))
        .map_err(|e| e.to_string())
}

fn z(s: &percussim_core::structure::Structure) -> f64 {
    s.rigid_bodies()[0].com_m[2]
}
fn vz(s: &percussim_core::structure::Structure) -> f64 {
    s.rigid_bodies()[0].velocity_m_s[2]
}

/// Restitution 0.1 on a stiff stop (k = 1e9 N/m, contact ≈ 0.4 ms): the rebound speed is
/// 0.1 × the arrival speed, and the stop lets go where it engaged.
#[test]
fn restitution_stop_rebounds_with_its_coefficient() {
    for e in [0.1, 0.6] {
        let mut s = puck(
            -5.0,
            0.0,
            &format!(
                "kind = \"stop\"\nnode_set_a = \"puck.all\"\ndirection = [0.0, 0.0, -1.0]\n\
                 stiffness_n_m = 1e9\nrestitution = {e}"
            ),
        );
        let z0 = z(&s);
        let mut min_z = z0;
        while s.time_s() < 2e-3 {
            s.step().unwrap();
            min_z = min_z.min(z(&s));
        }
        let v = vz(&s);
        eprintln!(
            "stop e = {e}: rebound {v:.6} m/s ({:.4} % off {:.3}), deepest {:.4e} m",
            100.0 * rel(v, 5.0 * e),
            5.0 * e,
            z0 - min_z
        );
        assert!(rel(v, 5.0 * e) < 2e-3, "rebound {v} vs {}", 5.0 * e);
        assert!(z(&s) > z0, "the puck left the stop");
        // The deepest penetration lies below the undamped one, v·sqrt(m/k).
        assert!(z0 - min_z < 5.0 * (10.0f64 / 1e9).sqrt());
    }
}

/// An undamped cushion after 1 mm of free travel (upwards): the puck turns at
/// travel + v·sqrt(m/k) and leaves with its arrival speed reversed.
#[test]
fn cushion_after_free_travel_turns_the_body_elastically() {
    let (v0, k, travel): (f64, f64, f64) = (2.0, 1e7, 1e-3);
    let mut s = puck(
        v0,
        0.0,
        &format!(
            "kind = \"stop\"\nnode_set_a = \"puck.all\"\ndirection = [0.0, 0.0, 1.0]\n\
             travel_m = {travel}\nstiffness_n_m = {k}"
        ),
    );
    let z0 = z(&s);
    let mut max_z = z0;
    while s.time_s() < 8e-3 {
        s.step().unwrap();
        max_z = max_z.max(z(&s));
    }
    let turn = travel + v0 * (10.0 / k).sqrt();
    eprintln!(
        "cushion: turns at {:.6e} m vs {turn:.6e} ({:.4} %), leaves at {:.6} m/s",
        max_z - z0,
        100.0 * rel(max_z - z0, turn),
        vz(&s)
    );
    assert!(rel(max_z - z0, turn) < 1e-3);
    assert!(rel(vz(&s), -v0) < 1e-6);
    // Energy: the stop's work is back to zero once it has let go.
    assert!(s.energy_report().discrete_j.abs() < 1e-6 * 0.5 * 10.0 * v0 * v0);
}

/// Under gravity on a damped stop the puck settles at the static penetration m·g/k.
#[test]
fn body_rests_on_a_stop_at_the_static_penetration() {
    let k = 1e8;
    let mut s = puck(
        0.0,
        -9.81,
        &format!(
            "kind = \"stop\"\nnode_set_a = \"puck.all\"\ndirection = [0.0, 0.0, -1.0]\n\
             stiffness_n_m = {k}\ndamping_n_s_m = 2e4"
        ),
    );
    let z0 = z(&s);
    while s.time_s() < 0.02 {
        s.step().unwrap();
    }
    let sag = z0 - z(&s);
    assert!(rel(sag, 10.0 * 9.81 / k) < 1e-6, "{sag}");
    assert!(vz(&s).abs() < 1e-9);
}

/// Bad stops and guides are refused with what is wrong and where.
#[test]
fn bad_stops_and_guides_are_refused_clearly() {
    let stop = |extra: &str| {
        format!(
            "kind = \"stop\"\nnode_set_a = \"puck.all\"\ndirection = [0.0, 0.0, -1.0]\n\
             stiffness_n_m = 1e9\n{extra}"
        )
    };
    let err = |s: &str, part: &str| try_puck(0.0, 0.0, s, part).err().expect("refused");
    let e = err(&stop("restitution = 1.5"), "");
    assert!(e.contains("puck.all") && e.contains("[0, 1]"), "{e}");
    let e = err(&stop("restitution = 0.1\ndamping_n_s_m = 3.0"), "");
    assert!(e.contains("not both"), "{e}");
    let e = err(&stop("travel_m = -1e-3"), "");
    assert!(e.contains("travel_m"), "{e}");
    let e = err(&stop(""), "rigid_held_rotations = \"xq\"");
    assert!(
        e.contains("part 'puck' rigid_held_rotations") && e.contains("'xq'"),
        "{e}"
    );
}
