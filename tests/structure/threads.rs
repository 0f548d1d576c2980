//! Results do not depend on the thread count: `models/piston_oil_film.toml` (a piston sliding in
//! an elastic liner under a stacked oil film and a wearing metal contact) on one and on two
//! threads gives the same positions, contact pressures and wear, bit for bit. The elements run
//! in coloured chunks in one order on any count, and the contacts' searches run concurrently
//! but add their forces in the contacts' order (book: structure.md#threads).

use percussim_core::structure::{Structure, StructureSection};

use super::common::structure_from_toml;

fn model_text(threads: usize) -> String {
    let text = std::fs::read_to_string(models_dir().join("piston_oil_film.toml")).unwrap();
    text.replacen(
        "[structure]\n",
        &format!("[structure]\nthreads = {threads}\n"),
        1,
    )
}

fn models_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models")
}

fn build(threads: usize) -> Structure {
    structure_from_toml(&model_text(threads), &models_dir())
}

#[test]
fn one_and_two_threads_give_the_same_run() {
    let (mut one, mut two) = (build(1), build(2));
    assert!(one.contacts().len() >= 2, "the model stacks two contacts");
    for _ in 0..400 {
        one.step().unwrap();
        two.step().unwrap();
    }
    assert_eq!(one.positions(), two.positions());
    assert_eq!(one.velocities(), two.velocities());
    let mut touched = 0;
    for (a, b) in one.contacts().iter().zip(two.contacts()) {
        for (sa, sb) in a.sides.iter().zip(&b.sides) {
            assert_eq!(sa.pressure_pa, sb.pressure_pa, "contact '{}'", a.name);
            touched += sa.pressure_pa.iter().filter(|&&p| p > 0.0).count();
        }
        assert_eq!(
            a.wear_summary().map(|w| w.max_depth_m),
            b.wear_summary().map(|w| w.max_depth_m)
        );
    }
    assert!(
        touched > 0,
        "no contact pressure: the test would not test the contacts"
    );
}

/// A whole structure-only run (`Structure::run_with`, as `percussim run` on a structure model:
/// its steps in bursts on the structure's pool) writes the same files on one and two threads,
/// and tells its progress up to the end.
#[test]
fn one_and_two_threads_write_the_same_files() {
    #[derive(serde::Deserialize)]
    struct Wrapper {
        structure: StructureSection,
    }
    let out = tempfile::tempdir().unwrap();
    for threads in [1, 2] {
        let w: Wrapper = toml::from_str(&model_text(threads)).unwrap();
        let mut s = w.structure.build(&models_dir()).unwrap();
        let mut last = 0.0;
        s.run_with(
            &w.structure.run_settings(),
            &out.path().join(threads.to_string()),
            &mut |f| last = f,
        )
        .unwrap();
        assert!((last - 1.0).abs() < 1e-12, "progress ended at {last}");
    }
    let dir = |n: &str| out.path().join(n).join("structure");
    let mut compared = 0;
    for entry in std::fs::read_dir(dir("1")).unwrap() {
        let name = entry.unwrap().file_name();
        let name = name.to_string_lossy();
        if name.ends_with(".csv") {
            let a = std::fs::read(dir("1").join(&*name)).unwrap();
            let b = std::fs::read(dir("2").join(&*name)).unwrap();
            assert!(a == b, "{name} differs between one and two threads");
            compared += 1;
        }
    }
    assert!(compared >= 3, "compared {compared} CSV files");
}
