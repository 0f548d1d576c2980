//! The structure's files written by someone else's step loop: a caller that steps the structure
//! itself and records with a `StructureWriter` (`open / record / finish`) writes the same files,
//! byte for byte, as the run driver.

use std::path::{Path, PathBuf};

use percussim_core::structure::{RunSettings, StructureSection, StructureWriter};

#[derive(serde::Deserialize)]
struct Wrapper {
    structure: StructureSection,
}

fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("models")
}

fn read(dir: &Path, file: &Path) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

#[test]
fn a_caller_stepping_the_structure_writes_what_the_run_driver_writes() {
    // The oil-film example has history channels, a wear law and a sealing gap: every file kind.
    let text = std::fs::read_to_string(models_dir().join("piston_oil_film.toml")).unwrap();
    let w: Wrapper = toml::from_str(&text).unwrap();
    let settings = RunSettings {
        end_time_s: 2.0e-4,
        output_interval_s: Some(5.0e-5),
        history_interval_s: Some(1.0e-5),
        ..w.structure.run_settings()
    };
    let base = std::env::temp_dir().join(format!("percussim_writer_{}", std::process::id()));
    let (driver_dir, caller_dir) = (base.join("driver"), base.join("caller"));

    let mut s = w.structure.build(&models_dir()).unwrap();
    let summary = s.run_with(&settings, &driver_dir, &mut |_| {}).unwrap();

    // The caller's loop: evaluate the gaps where a history row is due, record after every step.
    let mut s = w.structure.build(&models_dir()).unwrap();
    s.update_gaps().unwrap();
    let mut writer = StructureWriter::open(&s, &settings, &caller_dir).unwrap();
    let mut rows = 0;
    for _ in 0..writer.total_steps() {
        s.step().unwrap();
        if writer.history_due(&s) {
            s.update_gaps().unwrap();
        }
        rows += usize::from(writer.record(&s).unwrap().history);
    }
    let written = writer.finish(&s).unwrap();
    assert!(rows >= 10, "{rows} history rows");

    assert_eq!(written.files, summary.files);
    assert!(written.files.len() >= 10, "{:?}", written.files);
    for f in &written.files {
        assert!(
            read(&driver_dir, f) == read(&caller_dir, f),
            "{} differs",
            f.display()
        );
    }
    assert_eq!(s.steps(), summary.steps);
    std::fs::remove_dir_all(&base).ok();
}
