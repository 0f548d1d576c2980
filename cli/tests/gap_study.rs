//! Studies of `models/ref200-fsi.toml`: `percussim study gaps`, the four sealing-gap cases of
//! Andersson (2022) Paper IV, Table 5, in a 50 µs slice (chamber B at 150 bar from the start, so
//! the liner's bore opens as Lamé says while the network runs each case's gaps), and a
//! `percussim sweep` of the coupled model (the running conditions of Section 4.4).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percussim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_percussim"))
}

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-gaps-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(o: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// All four cases: the tables, the plots, and what each case gave the network: I and II the
/// constants (q/q0 = 1 and 2.5 exactly), III and IV the fitted gaps (the collar's lands open by
/// the pressure in chamber B, the front guide, outside it, stays within 2 %).
#[test]
fn gap_study_runs_the_four_cases_and_tabulates_them() {
    let out = temp_dir("all");
    let o = percussim()
        .args(["study", "gaps"])
        .arg(model("ref200-fsi.toml"))
        .args(["--stop-time", "5e-5", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    for case in [
        "I_constant_concentric",
        "II_constant_eccentric",
        "III_dynamic_straight",
        "IV_dynamic_misaligned",
    ] {
        assert!(out.join(case).join("summary.json").is_file(), "{case}");
        assert!(
            out.join(case).join("structure/gaps.csv").is_file(),
            "{case}"
        );
    }
    for gap in ["front", "land_b", "land_a"] {
        let png = out.join("plots").join(format!("gaps_{gap}.png"));
        assert!(std::fs::metadata(&png).unwrap().len() > 10_000, "{png:?}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("gap_study.json")).unwrap())
            .unwrap();
    let at = |case: &str, gap: &str, what: &str, stat: &str| {
        json["cases"][case]["gaps"][gap][what][stat]
            .as_f64()
            .unwrap_or_else(|| panic!("{case} {gap} {what} {stat}: {json}"))
    };
    for gap in ["front", "land_b", "land_a"] {
        assert!((at("I", gap, "leakage_ratio", "max") - 1.0).abs() < 1e-9);
        assert!((at("I", gap, "leakage_ratio", "min") - 1.0).abs() < 1e-9);
        assert_eq!(at("I", gap, "e_over_h", "max"), 0.0);
        assert!((at("II", gap, "leakage_ratio", "mean") - 2.5).abs() < 1e-9);
        assert_eq!(at("II", gap, "e_over_h", "end"), 1.0);
    }
    for case in ["III", "IV"] {
        for gap in ["land_b", "land_a"] {
            assert!(at(case, gap, "h_over_h0", "max") > 1.1, "{case} {gap}");
        }
        assert!((at(case, "front", "h_over_h0", "max") - 1.0).abs() < 0.02);
        assert_eq!(json["cases"][case]["status"], "completed");
    }
    // What the network did with them: at t = 0 every case has the same pressures, so the
    // leakage flows compare as the conductances, (1 + 1.5·ε²) of Eq. 14 — 2.5 for case II's
    // ε = 1 (within 1e-3, the issue asks 2 %: the closed form q = K·Δc/(1 + K·ΣZc) puts the
    // ratio 1.5·K·ΣZc below 2.5, 1e-4 for the control edge into the small chamber C; an ε of
    // 0.99 would be 1.2 % off) — and the fitted
    // gaps of III and IV are the clearance itself then (the same flow as case I).
    let first_row = |case: &str| -> std::collections::HashMap<String, f64> {
        let text = std::fs::read_to_string(out.join(case).join("timeseries.csv")).unwrap();
        let mut lines = text.lines();
        let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let values = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse::<f64>().unwrap());
        names.into_iter().zip(values).collect()
    };
    let one = first_row("I_constant_concentric");
    let two = first_row("II_constant_eccentric");
    let three = first_row("III_dynamic_straight");
    let four = first_row("IV_dynamic_misaligned");
    for flow in ["seal_b_tank.q", "seal_b_a.q", "edge_bc.q"] {
        let ratio = two[flow] / one[flow];
        eprintln!(
            "{flow} at t = 0: II/I = {ratio:.6}, III/I = {:.12}",
            three[flow] / one[flow]
        );
        assert!((ratio / 2.5 - 1.0).abs() < 1e-3, "{flow}: {ratio}");
        assert!((three[flow] / one[flow] - 1.0).abs() < 1e-9, "{flow}");
        assert!((four[flow] / one[flow] - 1.0).abs() < 1e-9, "{flow}");
    }
    let csv = std::fs::read_to_string(out.join("gap_study.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "case,gap,time_s,h_m,e_m,h_over_h0,e_over_h,leakage_ratio"
    );
    // 4 cases × 3 gaps × the history rows (t = 0, 10, ..., 50 µs).
    assert_eq!(lines.count(), 4 * 3 * 6);
    let md = std::fs::read_to_string(out.join("gap_study.md")).unwrap();
    assert!(
        md.contains("| II | land_b | 1.0000 | 1.0000 | 1.0000 | 1.0000 | 2.5000 | 2.5000 |"),
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// A network model has no gaps to study; an unknown case is named; a misalignment naming a part
/// the model lacks stops before anything runs.
#[test]
fn gap_study_refuses_what_it_cannot_run() {
    let out = temp_dir("refused");
    let o = percussim()
        .args(["study", "gaps"])
        .arg(model("ref200.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(text(&o).contains("needs a coupled model"), "{}", text(&o));
    let o = percussim()
        .args(["study", "gaps"])
        .arg(model("ref200-fsi.toml"))
        .args(["--cases", "I,V"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(text(&o).contains("I, II, III or IV"), "{}", text(&o));
    let o = percussim()
        .args(["study", "gaps"])
        .arg(model("ref200-fsi.toml"))
        .args([
            "--cases",
            "IV",
            "--misaligned",
            "structure.part.chisel.rotation_deg=[0, 1, 0]",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(text(&o).contains("chisel"), "{}", text(&o));
    assert!(!out.join("IV_dynamic_misaligned").exists(), "nothing runs");
    let _ = std::fs::remove_dir_all(&out);
}

/// A sweep of the coupled model: its cases run one at a time by default (each structure on
/// its own threads), each a complete coupled run with its structure files, tabulated as a
/// network model's sweep is.
#[test]
fn a_coupled_model_sweeps_one_case_at_a_time() {
    let out = temp_dir("sweep");
    let o = percussim()
        .arg("sweep")
        .arg(model("ref200-fsi.toml"))
        .args([
            "--grid",
            "supply.p=150e5,100e5",
            "--stop-time",
            "3e-5",
            "--no-plots",
            "--quiet",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(md.contains("2 cases (2 × supply.p), 0 failed."), "{md}");
    assert!(md.contains("Ran as 1 parallel jobs"), "{md}");
    for case in ["case_000_p=150e5", "case_001_p=100e5"] {
        let dir = out.join(case);
        assert!(dir.join("structure/gaps.csv").is_file(), "{case}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["end_time_s"].as_f64(), Some(3e-5), "{case}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
