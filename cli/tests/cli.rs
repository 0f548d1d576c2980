//! The command-line program as a user meets it: exit codes, messages, files written.

mod common;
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

const GOOD: &str = common::SMALL_MODEL;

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

/// `--set` on the model's tables: the network's step, and the structure's parameters (a
/// material of the list `[[structure.material]]` named by its `name`), each with the component
/// overrides kept whatever the order.
#[test]
fn set_edits_the_simulation_and_structure_tables() {
    let dir = temp_dir("settables");
    let model = dir.join("m.toml");
    std::fs::write(&model, GOOD).unwrap();
    let out = dir.join("out");
    let o = percussim()
        .args(["run", "--quiet", "--set", "supply.p=50e5"])
        .args(["--set", "simulation.time_step_s=2e-6"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["time_step_s"], 2e-6);
    assert_eq!(summary["steps"], 1000);
    let p = summary["final_values"]["chamber.p"].as_f64().unwrap();
    assert!(p < 50e5, "the supply override survives the table edit: {p}");

    // The bar impact with a softer rod material, 2 threads and a shorter end time.
    let bar = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/bar_impact.toml");
    let text = std::fs::read_to_string(bar)
        .unwrap()
        .replace("material = \"steel\"\nmesh = { kind = \"block\", size_m = [0.01, 0.01, 0.3]",
                 "material = \"soft\"\nmesh = { kind = \"block\", size_m = [0.01, 0.01, 0.3]")
        + "\n[[structure.material]]\nname = \"soft\"\nyoungs_modulus_pa = 2.1e11\npoisson_ratio = 0.0\ndensity_kg_m3 = 7850.0\n";
    let model = dir.join("bar.toml");
    std::fs::write(&model, text).unwrap();
    let run = |sets: &[&str], out: &std::path::Path| {
        let mut c = percussim();
        c.args(["run", "--quiet"]);
        for s in sets {
            c.args(["--set", s]);
        }
        let o = c.arg(&model).arg("--out").arg(out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        s
    };
    let base = run(&["structure.end_time_s=2e-5"], &dir.join("b0"));
    let soft = run(
        &[
            "structure.end_time_s=2e-5",
            "structure.threads=2",
            "structure.material.soft.youngs_modulus_pa=0.5e11",
        ],
        &dir.join("b1"),
    );
    let end = |s: &serde_json::Value| s["structure"]["end_time_s"].as_f64().unwrap();
    assert_eq!(end(&base), 2e-5);
    assert_eq!(end(&soft), 2e-5);
    // A softer rod has a slower wave (c = sqrt(E/ρ)): the stable step grows with it only if the
    // rod limits it, so compare the rod's energy instead: a softer rod takes less of the
    // striker's energy in the same time (impedance mismatch).
    let rod = |s: &serde_json::Value| {
        s["structure"]["energy"]["parts"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == "rod")
            .map(|p| p["kinetic_j"].as_f64().unwrap() + p["internal_j"].as_f64().unwrap())
            .unwrap()
    };
    assert!(
        rod(&soft) < 0.95 * rod(&base),
        "soft rod {} J vs {} J",
        rod(&soft),
        rod(&base)
    );

    // A wrong path names what is there.
    let o = percussim()
        .args(["check", "--set", "structure.material.brass.density_kg_m3=1"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no entry named `brass`") && err.contains("steel, soft"),
        "{err}"
    );
    // An unknown key of the structure is refused at its line.
    let o = percussim()
        .args(["check", "--set", "structure.thread=2"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("thread"), "{err}");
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
    let registry = percussim_fmu::import::component::builtin_registry_with_import();
    // Component types, then the structure law types.
    let n = registry.len() + registry.laws().count();
    assert!(registry.law("archard").is_some() && registry.law("cylinder_fit").is_some());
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

/// The text listing names every recordable variable of a type, as a `record` list writes it
/// (the README says it does; it listed ports and parameters only).
#[test]
fn components_text_lists_the_recordable_variables() {
    let registry = percussim_fmu::import::component::builtin_registry_with_import();
    let text = percussim().args(["components"]).output().unwrap();
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);
    let mut checked = 0;
    for reg in registry.iter() {
        let info = &reg.info;
        let block = text
            .split("\n\n")
            .find(|b| b.trim_start().starts_with(&format!("{} (", info.type_name)))
            .unwrap_or_else(|| panic!("{} not listed", info.type_name));
        for v in info.variables.iter() {
            assert!(
                block.contains(&format!(
                    "    var   {:<10} {:<8} {}",
                    v.name, v.unit, v.description
                )),
                "{}: variable {} missing in\n{block}",
                info.type_name,
                v.name
            );
            checked += 1;
        }
    }
    assert!(checked > 10, "only {checked} variables in the built-ins");
    let volume = text
        .split("\n\n")
        .find(|b| b.starts_with("hydraulic.volume ("))
        .unwrap();
    assert!(volume.contains("var   P1.{p,q,c,zc}"), "{volume}");
    let mass = text
        .split("\n\n")
        .find(|b| b.starts_with("mechanical.mass ("))
        .unwrap();
    assert!(mass.contains("{f,v,x,c,zc}"), "{mass}");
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

/// True when the file starts with the PNG signature and is more than a blank image.
fn assert_png(path: &std::path::Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 10_000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
}

const HAMMER_PLOTS: [&str; 4] = [
    "piston.png",
    "spool.png",
    "pressures.png",
    "supply_flow.png",
];

#[test]
fn hammer_run_writes_plots_and_plot_redraws_them() {
    let dir = temp_dir("plots");
    let out = dir.join("ref");
    let o = percussim()
        .args(["run", "--quiet", "--stop-time", "0.15", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["analysis"]["spool_position"], "spool_mass.x");
    assert_eq!(summary["analysis"]["pressure_c"], "spool_pilot.p2");
    assert_eq!(summary["analysis"]["filter_cutoff_hz"], 500.0);
    for f in HAMMER_PLOTS {
        assert_png(&out.join("plots").join(f));
    }

    // `percussim plot DIR` draws them again from the files alone.
    std::fs::remove_dir_all(out.join("plots")).unwrap();
    let o = percussim().arg("plot").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in HAMMER_PLOTS {
        assert_png(&out.join("plots").join(f));
    }
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 4);
}

#[test]
fn no_plots_skips_them_and_a_missing_column_is_a_note() {
    let dir = temp_dir("noplots");
    let out = dir.join("ref");
    let o = percussim()
        .args([
            "run",
            "--quiet",
            "--no-plots",
            "--stop-time",
            "0.02",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("plots").exists());

    // A results folder whose analysis names a column that was not recorded.
    let path = out.join("summary.json");
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    summary["analysis"]["pressure_c"] = "nosuch.p".into();
    std::fs::write(&path, summary.to_string()).unwrap();
    let o = percussim().arg("plot").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`nosuch.p` is not in timeseries.csv"), "{err}");
    assert_png(&out.join("plots").join("pressures.png"));
}

#[test]
fn plot_of_a_non_hammer_run_and_of_a_missing_folder() {
    let dir = temp_dir("plotgeneric");
    let model = dir.join("m.toml");
    std::fs::write(&model, GOOD).unwrap();
    let out = dir.join("out");
    let o = percussim()
        .args(["run", "--quiet"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_png(&out.join("plots").join("timeseries.png"));

    let o = percussim()
        .args(["plot", "/nonexistent/results"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cannot read /nonexistent/results/summary.json"),
        "{err}"
    );
}

/// A long run's file is plotted from evenly spaced rows, read in bounded memory (it was read
/// whole).
#[test]
fn plot_of_a_long_file_thins_it_and_says_so() {
    let dir = temp_dir("plotlong");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(
        out.join("summary.json"),
        r#"{"model": "long", "status": "completed", "end_time_s": 4.5}"#,
    )
    .unwrap();
    let mut csv = String::from("time_s,body.x\n");
    for i in 0..450_001u32 {
        let t = f64::from(i) * 1e-5;
        csv += &format!("{t},{}\n", (t * 10.0).sin());
    }
    std::fs::write(out.join("timeseries.csv"), csv).unwrap();
    let o = percussim().arg("plot").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    // 450 001 rows, at most 2 × 200 000 held: one in two is drawn.
    assert!(
        err.contains("one row in 2 of the part shown is drawn"),
        "{err}"
    );
    assert_png(&out.join("plots").join("timeseries.png"));
}

fn read_csv(path: &std::path::Path) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap();
    r.records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect()
}

fn column(rows: &[Vec<String>], name: &str) -> usize {
    rows[0]
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", rows[0]))
}

#[test]
fn sweep_of_two_by_two_writes_four_cases_and_normalises_to_the_first() {
    let dir = temp_dir("sweep");
    let out = dir.join("sweep");
    let o = percussim()
        .args([
            "sweep",
            "--quiet",
            "--stop-time",
            "0.2",
            "--grid",
            "supply.p=150e5,100e5",
            "--grid",
            "restrictor.A=2.827433e-5,2.290221e-5",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut cases: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("case_"))
        .collect();
    cases.sort();
    assert_eq!(
        cases,
        [
            "case_000_p=150e5_A=2.827433e-5",
            "case_001_p=150e5_A=2.290221e-5",
            "case_002_p=100e5_A=2.827433e-5",
            "case_003_p=100e5_A=2.290221e-5"
        ]
    );
    for c in &cases {
        let case = out.join(c);
        assert!(case.join("timeseries.csv").is_file() && case.join("summary.json").is_file());
        assert_png(&case.join("plots").join("pressures.png"));
    }
    let rows = read_csv(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 1 + 4, "header + 4 cases");
    let (status, p, a) = (
        column(&rows, "status"),
        column(&rows, "supply.p"),
        column(&rows, "restrictor.A"),
    );
    assert!(
        rows[1..].iter().all(|r| r[status] == "completed"),
        "{rows:?}"
    );
    assert_eq!(
        (rows[3][p].as_str(), rows[3][a].as_str()),
        ("10000000", "0.00002827433")
    );
    for name in [
        "norm_power_in",
        "norm_power_out",
        "norm_frequency",
        "norm_impact_energy",
    ] {
        assert_eq!(rows[1][column(&rows, name)], "1", "{name} of case 0");
    }
    // Lower supply pressure: less input and output power (Andersson (2022), Fig. 24 trend).
    let n_in = column(&rows, "norm_power_in");
    let v: f64 = rows[3][n_in].parse().unwrap();
    assert!(v > 0.3 && v < 0.8, "norm P_in at 100 bar: {v}");
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(md.contains("| Norm P_in | Norm P_out |"), "{md}");
    assert_eq!(md.matches("| completed |").count(), 4, "{md}");
    let table: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(table.len(), 2 + 4);
    let cells = |l: &str| l.matches('|').count();
    assert!(
        table.iter().all(|l| cells(l) == cells(table[0])),
        "every table row has the header's columns:\n{md}"
    );
    assert_png(&out.join("sweep_power.png"));
}

#[test]
fn sweep_reports_a_failed_case_and_completes_the_others() {
    let dir = temp_dir("sweepfail");
    let out = dir.join("sweep");
    let o = percussim()
        .args([
            "sweep",
            "--quiet",
            "--no-plots",
            "--jobs",
            "2",
            "--stop-time",
            "0.05",
            "--grid",
            "restrictor.Cq=0.65,2.0",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = read_csv(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 3);
    let (status, message) = (column(&rows, "status"), column(&rows, "message"));
    assert_eq!(rows[1][status], "completed");
    assert_eq!(rows[2][status], "failed");
    assert!(rows[2][message].contains("outside its range"), "{rows:?}");
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(
        md.contains("failed: ") && md.contains("outside its range"),
        "{md}"
    );
    assert!(out
        .join("case_000_Cq=0.65")
        .join("timeseries.csv")
        .is_file());
    let failed: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("case_001_Cq=2.0").join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(failed["status"], "failed");

    // Every case failing is an error.
    let o = percussim()
        .args(["sweep", "--quiet", "--grid", "restrictor.Cq=2,3", "--out"])
        .arg(dir.join("allfail"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("all 2 cases of the sweep failed"));
}

#[test]
fn sweep_rejects_a_malformed_grid_with_a_clear_message() {
    let dir = temp_dir("sweepbad");
    for (grid, needle) in [
        ("supply.p", "--grid supply.p: no `=`"),
        ("supply.p=1,x", "`x` is not a finite number"),
        ("supply=1", "is not `component.parameter`"),
        ("nosuch.p=1", "no component named `nosuch`"),
        ("supply.q2=1", "has no parameter `q2`"),
    ] {
        let o = percussim()
            .args(["sweep", "--grid", grid, "--out"])
            .arg(dir.join("out"))
            .output()
            .unwrap();
        assert!(!o.status.success(), "{grid} must fail");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{grid}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(
        !dir.join("out").exists(),
        "nothing is run for a malformed grid"
    );
    let o = percussim().args(["sweep"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("at least one `--grid"));
}

#[test]
fn structure_only_model_runs_and_writes_paraview_files() {
    let dir = temp_dir("structure");
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/bar_impact.toml");
    let out = dir.join("out");
    let o = percussim()
        .args(["run", "--quiet", "--stop-time", "2e-5"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    let end = summary["structure"]["end_time_s"].as_f64().unwrap();
    assert!((2e-5..2e-5 + 2e-7).contains(&end), "end time {end}");
    assert!(out.join("structure/structure.pvd").exists());
    let check = percussim().arg("check").arg(&model).output().unwrap();
    assert!(check.status.success());
    assert!(String::from_utf8_lossy(&check.stdout).contains("ok — structure"));
}

#[test]
fn bad_structure_model_names_the_table_and_line() {
    let dir = temp_dir("badstructure");
    let model = dir.join("bad.toml");
    std::fs::write(
        &model,
        "[structure]\nend_time_s = 1e-5\n\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
         mesh = { kind = \"block\", size_m = [0.01, 0.01, 0.1], divisions = [1, 1, 10] }\n",
    )
    .unwrap();
    let o = percussim().arg("check").arg(&model).output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml:6:12: [structure]: unknown material 'steel'"),
        "{err}"
    );
}

#[test]
fn a_coupled_model_writes_network_structure_and_coupling_results() {
    let dir = temp_dir("coupled");
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/oil_column.toml");
    let out = percussim()
        .args(["run", model, "--stop-time", "3e-3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("coupling column"), "{stdout}");
    for f in [
        "timeseries.csv",
        "summary.json",
        "structure/structure.pvd",
        "structure/history.csv",
        "structure/energy.csv",
        "structure/frame_00000.vtu",
    ] {
        assert!(dir.join(f).exists(), "{f} not written");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "completed");
    let c = &s["coupling"]["column"];
    assert_eq!(c["kind"], "cavity");
    assert!(c["throughput_j"].as_f64().unwrap() > 0.1, "{c}");
    assert!(c["residual_relative"].as_f64().unwrap() < 5e-3, "{c}");
    assert_eq!(s["cosim"]["structure_substeps"], 1);
    // The structure ran to the network's stop time.
    let end = s["structure"]["end_time_s"].as_f64().unwrap();
    assert!((end - 3e-3).abs() < 1e-9, "structure end time {end}");

    // `check` reports the coupled model as such.
    let out = percussim().args(["check", model]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("coupled") && stdout.contains("2 couplings"),
        "{stdout}"
    );
}

/// `components --format json` gives a parameter's default as the value itself (it was
/// `{"Real": 6000000.0}`), null where the model must give it.
#[test]
fn components_json_defaults_are_plain_values() {
    let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .args(["components", "--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let list: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let accumulator = list
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["type_name"] == "hydraulic.accumulator")
        .expect("the accumulator is listed");
    let p0 = accumulator["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "p0")
        .unwrap();
    assert_eq!(p0["default"], serde_json::json!(6e6), "{p0}");
    assert!(!String::from_utf8_lossy(&o.stdout).contains("\"Real\""));
}

/// A reader that stops early (`percussim components | head -1`) ends the listing quietly; it
/// used to panic with "failed printing to stdout: Broken pipe". The JSON listing (66 kB) is
/// longer than a pipe holds (64 KiB), so the writer meets the closed pipe.
#[test]
fn components_into_a_closed_pipe_ends_quietly() {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .args(["components", "--format", "json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(o.status.success(), "{err}");
}

/// A semantic error in `[structure]` (a name that does not exist, a bad `dofs`, a step above the
/// stable one) is reported at the line and column where the name or key is written, not at the
/// table's first line.
#[test]
fn structure_errors_point_at_the_offending_line() {
    let dir = temp_dir("structerr");
    let bar = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/bar_impact.toml");
    let text = std::fs::read_to_string(bar).unwrap();
    let line_of = |t: &str, needle: &str| t[..t.find(needle).unwrap()].matches('\n').count() + 1;
    let cases = [
        (
            text.replace("surface_b = \"rod.zmin\"", "surface_b = \"rod.zmni\""),
            "\"rod.zmni\"",
            "unknown",
        ),
        (
            text.clone()
                + "\n[[structure.constraint]]\nkind = \"fixed\"\nnode_set = \"rod.zmax\"\ndofs = \"w\"\n",
            "\"w\"",
            "dofs",
        ),
        (
            text.replace("end_time_s = 8.0e-5", "end_time_s = 8.0e-5\ntime_step_s = 1.0e-6"),
            "time_step_s",
            "exceeds the stable step",
        ),
    ];
    for (i, (model_text, needle, what)) in cases.iter().enumerate() {
        let model = dir.join(format!("m{i}.toml"));
        std::fs::write(&model, model_text).unwrap();
        let o = percussim().arg("check").arg(&model).output().unwrap();
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        let line = line_of(model_text, needle);
        let col = model_text
            .lines()
            .nth(line - 1)
            .unwrap()
            .find(needle)
            .unwrap()
            + 1;
        assert!(
            err.contains(&format!("m{i}.toml:{line}:{col}")) && err.contains(what),
            "case {i}: expected m{i}.toml:{line}:{col}:\n{err}"
        );
    }
}

/// Every command whose output goes into a pipe already closed (`percussim … | true`) ends
/// quietly and successfully: no panic message, no backtrace (a closed stdout is no error of the
/// program). The pipe's read end is closed before the program starts, so its first write meets
/// EPIPE.
#[test]
fn every_command_into_a_closed_pipe_ends_quietly() {
    let dir = temp_dir("closed-pipe");
    let model = dir.join("m.toml");
    std::fs::write(&model, GOOD).unwrap();
    let m = model.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let new = dir.join("new-plugin");
    let n = new.to_str().unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec!["--version", "--verbose"],
        vec!["check", m],
        vec!["run", m, "--no-plots", "--out", o],
        vec!["components"],
        vec!["components", "--format", "markdown"],
        vec!["plugin", "new", "closed-pipe", "--kind", "gap", "--path", n],
    ];
    for args in cases {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let run = Command::new(env!("CARGO_BIN_EXE_percussim"))
            .args(&args)
            .env_remove("PERCUSSIM_PLUGIN_PATH")
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!err.contains("Broken pipe"), "{args:?}: {err}");
        assert!(run.status.success(), "{args:?}: {:?} {err}", run.status);
    }
}

/// `--version --verbose` names what a plugin must match: the interface, its layout hash and the
/// percussim-core sources (the path `percussim plugin new` depends on).
#[test]
fn version_verbose_names_the_interface_layout_and_sources() {
    let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .args(["--version", "--verbose"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with(&format!("percussim {}\n", env!("CARGO_PKG_VERSION"))),
        "{text}"
    );
    let hash = percussim_core::plugin::hash_text(percussim_core::plugin::layout_hash());
    assert!(
        text.contains(&format!(
            "plugin interface: v{}, layout hash {hash}",
            percussim_core::plugin::PLUGIN_INTERFACE_VERSION
        )),
        "{text}"
    );
    let core = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .join("core");
    assert!(text.contains(&core.display().to_string()), "{text}");
    // Plain --version is one line.
    let o = Command::new(env!("CARGO_BIN_EXE_percussim"))
        .arg("-V")
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        format!("percussim {}\n", env!("CARGO_PKG_VERSION"))
    );
}

/// A structure run with a `"radiation"` history: a block in rigid harmonic motion at 2 kHz
/// (every node's velocity prescribed through a sine table); the run writes the ERP columns, the
/// band spectrum with its peak in the 2 kHz band, and draws it as `plots/erp_housing.png`.
#[test]
fn a_radiation_history_writes_the_erp_spectrum_and_its_plot() {
    let dir = temp_dir("erp");
    let (f, cycles) = (2000.0, 40.0);
    let points: Vec<String> = (0..=(400.0 * cycles) as usize)
        .map(|i| {
            let t = i as f64 / (400.0 * f);
            format!("[{t:e}, {:e}]", (2.0 * std::f64::consts::PI * f * t).sin())
        })
        .collect();
    let model = format!(
        r#"
[structure]
end_time_s = {end:e}
history_interval_s = 1e-5
vtu = {{ enabled = false }}

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.0
density_kg_m3 = 7850.0

[[structure.part]]
name = "housing"
material = "steel"
mesh = {{ kind = "block", size_m = [0.02, 0.02, 0.05], divisions = [1, 1, 5] }}

[[structure.constraint]]
kind = "velocity"
node_set = "housing.all"
dofs = "xyz"
velocity_m_s = [0.0, 0.0, 0.1]
scale = [{points}]

[[structure.history]]
kind = "radiation"
name = "housing"
surface = "housing.zmax"
spectrum_min_hz = 200.0
spectrum_max_hz = 20000.0
"#,
        end = cycles / f,
        points = points.join(", ")
    );
    let path = dir.join("erp.toml");
    std::fs::write(&path, model).unwrap();
    let out = dir.join("out");
    let o = percussim()
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let history = std::fs::read_to_string(out.join("structure/history.csv")).unwrap();
    assert!(history.starts_with("time_s,housing.erp_w,housing.erp_level_db\n"));
    let bands = read_csv(&out.join("structure/erp_housing_bands.csv"));
    let erp = column(&bands, "erp_w");
    let peak = bands[1..]
        .iter()
        .max_by(|a, b| {
            let v = |r: &Vec<String>| r[erp].parse::<f64>().unwrap();
            v(a).total_cmp(&v(b))
        })
        .unwrap();
    let centre: f64 = peak[0].parse().unwrap();
    assert!(
        (centre / 1995.26 - 1.0).abs() < 1e-3,
        "peak band {centre} Hz"
    );
    assert_png(&out.join("plots/erp_housing.png"));
}

/// `percussim run --static-preload` starts a structure-only model from the static equilibrium
/// under its loads at t = 0: the run prints it, `summary.json` records it (the end of a bar
/// pressed by `p` moves `pL/E`), and the explicit run stays at rest; a model whose structure is
/// free to move gets an error that says so.
#[test]
fn static_preload_starts_a_structure_at_rest_under_its_loads() {
    let dir = temp_dir("preload");
    let model = |support: &str| {
        format!(
            r#"
[structure]
end_time_s = 2e-5
vtu = {{ enabled = false }}

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0

[[structure.part]]
name = "bar"
material = "steel"
mesh = {{ kind = "block", size_m = [0.02, 0.02, 0.2], divisions = [2, 2, 10] }}

[[structure.load]]
kind = "pressure"
segment_set = "bar.zmax"
pressure_pa = 5.0e7
{support}
"#
        )
    };
    let held = r#"
[[structure.constraint]]
kind = "symmetry"
node_set = "bar.xmin"
axis = "x"

[[structure.constraint]]
kind = "symmetry"
node_set = "bar.ymin"
axis = "y"

[[structure.constraint]]
kind = "symmetry"
node_set = "bar.zmin"
axis = "z"
"#;
    let path = dir.join("bar.toml");
    std::fs::write(&path, model(held)).unwrap();
    let out = dir.join("out");
    let o = percussim()
        .args(["run", "--static-preload", "--out"])
        .arg(&out)
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("static preload: "), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let preload = &summary["structure"]["static_preload"];
    let u_max = preload["max_displacement_m"].as_f64().unwrap();
    // The corner of the loaded end: axial pL/E and lateral ν·p·a/E (a = 0.02 m).
    let (axial, lateral): (f64, f64) = (5.0e7 * 0.2 / 2.1e11, 0.3 * 5.0e7 * 0.02 / 2.1e11);
    let expected = (axial * axial + 2.0 * lateral * lateral).sqrt();
    assert!(
        (u_max - expected).abs() < 1e-9 * expected,
        "{u_max} vs {expected}"
    );
    let kinetic = summary["structure"]["energy"]["kinetic_j"]
        .as_f64()
        .unwrap();
    let stored = preload["stored_energy_j"].as_f64().unwrap();
    assert!(kinetic < 1e-9 * stored, "{kinetic} vs {stored}");

    // Without supports: a clear error, naming the cause.
    std::fs::write(&path, model("")).unwrap();
    let o = percussim()
        .args(["run", "--static-preload", "--out"])
        .arg(&out)
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(stderr.contains("rigid body"), "{stderr}");
}
