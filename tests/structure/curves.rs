//! Named load curves: a curve scaled and shifted (`time_scale`, `value_scale`, `time_offset_s`,
//! `value_offset`) drives a node force, a pressure and a prescribed velocity; the impulse it
//! gives a free body is the force times the area under the transformed curve, and a curve name
//! gives the run of the inline table it stands for. A misspelt name is a located error that
//! suggests the right one.

use percussim_core::model::Model;
use percussim_core::structure::{
    mesher, CurveSpec, IntegrationParameters, LoadSpec, PartOptions, Structure, StructureBuilder,
    TimeFunction,
};

use super::common::{rel, steel_nu0};

/// A triangle pulse 0 → 1 → 0 over [0, 2] (area 1), stretched by 2e-5 s per unit, doubled,
/// starting 1e-5 s late: the force rises from 0 at 1e-5 s to 2 at 3e-5 s and is 0 again at
/// 5e-5 s — area 2 · 4e-5/2 = 4e-5 s.
fn pulse() -> CurveSpec {
    CurveSpec {
        time_scale: 2e-5,
        value_scale: 2.0,
        time_offset_s: 1e-5,
        ..CurveSpec::new("pulse", vec![[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    }
}

fn pushed_block(scale: TimeFunction) -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel_nu0()).unwrap();
    let mesh = mesher::block([0.01, 0.01, 0.01], [2, 2, 2]).unwrap();
    b.add_part("blk", "steel", mesh, PartOptions::default())
        .unwrap();
    b.add_curve(pulse()).unwrap();
    b.add_load(LoadSpec::NodeForce {
        node_set: "blk.all".into(),
        force_n: [0.0, 0.0, 100.0],
        scale,
    });
    b.build().unwrap()
}

#[test]
fn a_curve_gives_the_impulse_of_its_scaled_shifted_area() {
    let mut s = pushed_block(TimeFunction::Curve("pulse".into()));
    let mut inline = pushed_block(TimeFunction::Table(vec![
        [1e-5, 0.0],
        [3e-5, 2.0],
        [5e-5, 0.0],
    ]));
    while s.time_s() < 8e-5 {
        s.step().unwrap();
        inline.step().unwrap();
    }
    let impulse = 100.0 * 4e-5;
    let p = s.momentum()[2];
    eprintln!(
        "curve pulse: impulse {p:.6e} vs F·area {impulse:.6e} N·s ({:.2e}); work {:.6e} J, \
         energy balance {:.1e} J",
        rel(p, impulse),
        s.energy_report().external_work_j,
        s.energy_report().balance_error_j
    );
    // The step samples the force at t_n: the sum of samples of a piecewise linear pulse is its
    // area to O(Δt·ΔF) at the three kinks.
    assert!(rel(p, impulse) < 2e-3);
    // The inline table of the transformed points gives the same run (to the round-off of
    // 2e-5·1 + 1e-5 against 3e-5).
    let q = inline.momentum()[2];
    eprintln!("curve pulse: named vs inline table {:.1e}", rel(p, q));
    assert!(rel(p, q) < 1e-12, "the name is its table");
}

#[test]
fn a_prescribed_velocity_added_after_the_build_may_name_a_curve() {
    let mut s = pushed_block(TimeFunction::Constant(0.0));
    let n = s.node_set("blk.zmin").unwrap()[0] as usize;
    s.add_prescribed_velocity(
        n,
        0b100,
        [0.0, 0.0, 1.0],
        TimeFunction::Curve("pulse".into()),
    )
    .unwrap();
    // The pulse at its peak, 3e-5 s: the node moves at 2 m/s.
    while s.time_s() + 0.5 * s.time_step_s() < 3e-5 {
        s.step().unwrap();
    }
    let v = s.velocities()[n][2];
    let t_mid = s.time_s() - 0.5 * s.time_step_s();
    let expect = 2.0 * (1.0 - (t_mid - 3e-5).abs() / 2e-5);
    eprintln!("prescribed by a curve: v {v:.6} vs {expect:.6} m/s at t = {t_mid:.4e} s");
    assert!((v - expect).abs() < 1e-12);
    let e = s
        .add_prescribed_velocity(n, 0b001, [1.0; 3], TimeFunction::Curve("puls".into()))
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("unknown curve 'puls' (in prescribed velocity scale); did you mean 'pulse'? known: pulse"),
        "{e}"
    );
}

const MODEL: &str = r#"
[structure]
end_time_s = 2.0e-5

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.0
density_kg_m3 = 7850.0

[[structure.part]]
name = "bar"
material = "steel"
mesh = { kind = "block", size_m = [0.01, 0.01, 0.05], divisions = [1, 1, 10] }

[[structure.curve]]
name = "ramp"
points = [[0.0, 0.0], [1.0, 1.0]]
time_scale = 1.0e-5

[[structure.curve]]
name = "hold"
points = [[0.0, 1.0e6]]

[[structure.load]]
kind = "pressure"
segment_set = "bar.zmax"
pressure_pa = "hold"

[[structure.load]]
kind = "node_force"
node_set = "bar.zmin"
force_n = [0.0, 0.0, 10.0]
scale = "ramp"

[[structure.constraint]]
kind = "velocity"
node_set = "bar.all"
dofs = "xy"
velocity_m_s = [0.0, 0.0, 0.0]
scale = "ramp"
"#;

#[test]
fn curve_names_in_a_model_file_and_their_located_errors() {
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(MODEL, "curves.toml").unwrap_or_else(|e| panic!("{e}"));
    let built = model.build(&registry).unwrap_or_else(|e| panic!("{e}"));
    let s = built.structure.as_ref().expect("a structure");
    assert!(s.time_step_s() > 0.0);
    // A misspelt name: the error points at it and suggests the curve meant.
    let bad = MODEL.replace(
        "scale = \"ramp\"\n\n[[structure.constraint]]",
        "scale = \"rmap\"\n\n[[structure.constraint]]",
    );
    assert_ne!(bad, MODEL);
    let e = Model::parse(bad.as_str(), "curves.toml")
        .unwrap()
        .build(&registry)
        .err()
        .expect("refused");
    let line = bad.lines().position(|l| l.contains("\"rmap\"")).unwrap() + 1;
    eprintln!("{}:{:?}:{:?}: {}", e.file, e.line, e.column, e.message);
    assert!(
        e.message.contains("unknown curve 'rmap'")
            && e.message.contains("node force on 'bar.zmin' scale")
            && e.message.contains("did you mean 'ramp'?"),
        "{}",
        e.message
    );
    assert_eq!((e.line, e.column), (Some(line), Some(9)), "{}", e.message);
    // Times going back: refused naming the curve, at its name.
    let bad = MODEL.replace(
        "[[0.0, 0.0], [1.0, 1.0]]",
        "[[0.0, 0.0], [1.0, 1.0], [0.5, 2.0]]",
    );
    let e = Model::parse(bad.as_str(), "curves.toml")
        .unwrap()
        .build(&registry)
        .err()
        .expect("refused");
    assert!(
        e.message.contains("curve 'ramp'")
            && e.message.contains("point 2 at t = 0.5 s follows t = 1 s"),
        "{}",
        e.message
    );
    assert!(e.line.is_some());
    // A string where a number or table is expected elsewhere still parses as a name; a
    // boolean is refused by the parser, saying what was expected.
    let bad = MODEL.replace("pressure_pa = \"hold\"", "pressure_pa = true");
    let e = Model::parse(bad.as_str(), "curves.toml").expect_err("refused");
    assert!(e.message.contains("curve name"), "{}", e.message);
}
