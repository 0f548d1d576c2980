//! Pinned results: `percussim run` of every model in `models/` must give the same `summary.json`
//! numbers, bit for bit, as the golden files in `cli/tests/pinned/`.
//!
//! A refactoring must not change results. A change that is meant to change results (a new or
//! corrected physics model) re-blesses the golden files on purpose and says so in its commit:
//!
//!     PERCUSSIM_BLESS=1 cargo test -p percussim --test pinned_results
//!
//! Every numeric leaf is compared by its JSON text, which for an `f64` is the shortest string
//! that reads back to the same bits, so equal text means identical bits. Wall-clock times are
//! not results and are skipped, as are the element throughput and the model's path (it depends on
//! where the test runs). The bytes of `timeseries.csv` and the structure's `history.csv` and
//! `energy.csv` are pinned by a digest.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("cli/ has a parent")
        .to_path_buf()
}

/// Keys whose values are not simulation results.
fn is_volatile(key: &str) -> bool {
    key.contains("wall") || key == "element_cycles_per_s" || key == "model"
}

/// FNV-1a digest of a results file, so the recorded series are pinned as well as the summary.
fn digest(path: &Path) -> Option<String> {
    let bytes = std::fs::read(path).ok()?;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    Some(format!("{h:016x}"))
}

/// The results files whose bytes are pinned (those a run writes).
const PINNED_FILES: &[&str] = &[
    "timeseries.csv",
    "structure/history.csv",
    "structure/energy.csv",
];

/// Models too long for the suite run their first part only (`--stop-time`): the elastic
/// co-simulated REF-200 takes minutes for its 0.4 s, the fluid–structure one longer.
const SLICES: &[(&str, f64)] = &[("ref200-elastic", 2e-3), ("ref200-fsi", 3e-4)];

/// Flattens a JSON value to `path = text` lines, skipping volatile keys.
fn flatten(value: &Value, path: &str, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                if is_volatile(k) {
                    continue;
                }
                flatten(v, &format!("{path}/{k}"), out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                flatten(v, &format!("{path}[{i}]"), out);
            }
        }
        other => out.push(format!("{path} = {other}")),
    }
}

fn run_model(model: &Path, out: &Path) -> (Value, Vec<String>) {
    let _ = std::fs::remove_dir_all(out);
    let stem = model.file_stem().unwrap_or_default().to_string_lossy();
    let mut command = Command::new(env!("CARGO_BIN_EXE_percussim"));
    command
        .arg("run")
        .arg(model)
        .arg("--out")
        .arg(out)
        .args(["--no-plots", "--quiet"]);
    if let Some((_, stop)) = SLICES.iter().find(|(s, _)| *s == stem) {
        command.args(["--stop-time", &stop.to_string()]);
    }
    let o = command.output().expect("percussim runs");
    assert!(
        o.status.success(),
        "{} failed: {}",
        model.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    let files = PINNED_FILES
        .iter()
        .filter_map(|f| digest(&out.join(f)).map(|d| format!("file {f} fnv1a = {d}")))
        .collect();
    (
        serde_json::from_str(&text).expect("summary.json is JSON"),
        files,
    )
}

#[test]
fn every_model_reproduces_its_pinned_summary() {
    let root = workspace_root();
    let pinned_dir = root.join("cli/tests/pinned");
    let bless = std::env::var_os("PERCUSSIM_BLESS").is_some();
    let mut models: Vec<PathBuf> = std::fs::read_dir(root.join("models"))
        .expect("models/ exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    models.sort();
    assert!(!models.is_empty(), "no models found in models/");
    let tmp = std::env::temp_dir().join(format!("percussim-pinned-{}", std::process::id()));
    let mut failures = Vec::new();
    for model in &models {
        let stem = model.file_stem().unwrap().to_string_lossy().into_owned();
        let (summary, files) = run_model(model, &tmp.join(&stem));
        let mut lines = Vec::new();
        flatten(&summary, "", &mut lines);
        lines.extend(files);
        let actual = lines.join("\n") + "\n";
        let golden = pinned_dir.join(format!("{stem}.txt"));
        if bless {
            std::fs::create_dir_all(&pinned_dir).unwrap();
            std::fs::write(&golden, &actual).unwrap();
            continue;
        }
        let Ok(expected) = std::fs::read_to_string(&golden) else {
            failures.push(format!(
                "{stem}: no pinned summary {} (bless it with PERCUSSIM_BLESS=1)",
                golden.display()
            ));
            continue;
        };
        if expected != actual {
            let diff: Vec<String> = expected
                .lines()
                .zip(actual.lines())
                .filter(|(e, a)| e != a)
                .take(10)
                .map(|(e, a)| format!("  pinned {e}\n  now    {a}"))
                .collect();
            failures.push(format!(
                "{stem}: summary.json differs from {} ({} vs {} lines):\n{}",
                golden.display(),
                expected.lines().count(),
                actual.lines().count(),
                diff.join("\n")
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
