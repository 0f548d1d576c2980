//! The command-line program as a user meets it: exit codes, messages, files written.

use std::path::PathBuf;
use std::process::Command;

fn percussim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_percussim"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const GOOD: &str = r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 2e-3
record_interval_s = 1e-4

[[component]]
name = "supply"
type = "hydraulic.pressure_source"
parameters = { p = 100e5 }

[[component]]
name = "orifice"
type = "hydraulic.turbulent_orifice"
parameters = { A = 1e-6 }

[[component]]
name = "chamber"
type = "hydraulic.volume"
parameters = { V = 1e-4, p0 = 1e5 }

[network]
connections = [["supply.P1", "orifice.P1"], ["orifice.P2", "chamber.P1"]]

[record]
variables = ["chamber.p", "orifice.q"]
"#;

#[test]
fn run_writes_timeseries_and_summary() {
    let dir = temp_dir("run");
    let model = dir.join("m.toml");
    std::fs::write(&model, GOOD).unwrap();
    let out = dir.join("out");
    let o = percussim()
        .args(["run"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with("time_s,chamber.p,orifice.q\n"), "{csv}");
    assert_eq!(
        csv.lines().count(),
        1 + 21,
        "header + 21 rows (t = 0 .. 2 ms every 0.1 ms)"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 2000);
    assert_eq!(summary["time_step_s"], 1e-6);
    assert_eq!(summary["status"], "completed");
    assert!(summary["final_values"]["chamber.p"].as_f64().unwrap() > 1e5);
}

#[test]
fn set_and_stop_time_override_the_model() {
    let dir = temp_dir("set");
    let model = dir.join("m.toml");
    std::fs::write(&model, GOOD).unwrap();
    let out = dir.join("out");
    let o = percussim()
        .args([
            "run",
            "--quiet",
            "--set",
            "supply.p=50e5",
            "--stop-time",
            "1e-3",
        ])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 1000);
    let p = summary["final_values"]["chamber.p"].as_f64().unwrap();
    assert!(
        p > 1e5 && p < 50e5,
        "chamber pressure {p} must stay below the lowered supply"
    );
}

#[test]
fn bad_set_is_an_error() {
    let dir = temp_dir("badset");
    let model = dir.join("m.toml");
    std::fs::write(&model, GOOD).unwrap();
    let o = percussim()
        .args(["run", "--set", "nosuch.p=1"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no component named `nosuch`"), "{err}");
}

#[test]
fn bad_model_exits_nonzero_with_file_line_column() {
    let dir = temp_dir("bad");
    let model = dir.join("bad.toml");
    std::fs::write(&model, GOOD.replace("hydraulic.volume", "hydraulic.volum")).unwrap();
    for cmd in ["run", "check"] {
        let o = percussim().arg(cmd).arg(&model).output().unwrap();
        assert!(!o.status.success(), "{cmd} must fail");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("bad.toml:19:8: unknown component type `hydraulic.volum`"),
            "{cmd}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn syntax_error_exits_nonzero() {
    let dir = temp_dir("syntax");
    let model = dir.join("syntax.toml");
    std::fs::write(&model, "[simulation\n").unwrap();
    let o = percussim().arg("check").arg(&model).output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("syntax.toml:1:"), "{err}");
}

#[test]
fn check_accepts_a_good_model() {
    let dir = temp_dir("check");
    let model = dir.join("m.toml");
    std::fs::write(&model, GOOD).unwrap();
    let o = percussim().arg("check").arg(&model).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("ok — 3 components"));
}

#[test]
fn components_lists_every_builtin_in_each_format() {
    let n = percussim_components::builtin_registry().len();
    let md = percussim()
        .args(["components", "--format", "markdown"])
        .output()
        .unwrap();
    assert!(md.status.success());
    let md = String::from_utf8_lossy(&md.stdout);
    assert_eq!(md.matches("\n## `").count(), n);
    let json = percussim()
        .args(["components", "--format", "json"])
        .output()
        .unwrap();
    let list: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(list.as_array().unwrap().len(), n);
    assert!(list[0]["ports"].is_array() && list[0]["params"].is_array());
}

#[test]
fn missing_model_file_is_a_clear_error() {
    let o = percussim()
        .args(["run", "/nonexistent/model.toml"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read model file"));
}
