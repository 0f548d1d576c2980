//! Reliability (issue 13): inputs that once crashed the program or lost results, and the
//! messages a user sees for them — each through the built binary, as a user meets it.

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percussim() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percussim"));
    cmd.env_remove("PERCUSSIM_PLUGIN_PATH");
    cmd
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "percussim-reliability-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The run failed with exit code 1 — an error message, not a signal or an abort.
fn assert_clean_failure(o: &Output) {
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(o.status.signal(), None, "killed by a signal: {}", stderr(o));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(o));
}

/// `percussim check` of `text` written to `dir/name`.
fn check(dir: &Path, name: &str, text: &str) -> Output {
    let model = dir.join(name);
    std::fs::write(&model, text).unwrap();
    percussim().arg("check").arg(&model).output().unwrap()
}

/// `check` of `text` with `from` replaced by `to` (once) fails cleanly with `says` located at the
/// line of `to`: `m.toml:LINE:COLUMN: says` with `column`, else `m.toml:LINE:` and `says`.
fn assert_refused_at(
    dir: &Path,
    text: &str,
    (from, to): (&str, &str),
    column: Option<usize>,
    says: &str,
) {
    assert_eq!(text.matches(from).count(), 1, "{from}");
    let text = text.replace(from, to);
    let line = text[..text.find(to).unwrap()].lines().count() + 1;
    let o = check(dir, "m.toml", &text);
    assert_clean_failure(&o);
    let err = stderr(&o);
    let located = match column {
        Some(c) => err.contains(&format!("m.toml:{line}:{c}: {says}")),
        None => err.contains(&format!("m.toml:{line}:")) && err.contains(says),
    };
    assert!(located, "{to}: {err}");
}

const STEEL: &str = r#"
[structure]
end_time_s = 1e-5

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0
"#;

/// `check` of a steel part meshed by the Gmsh file `file` holding `mesh`: it fails cleanly;
/// returns its stderr.
fn gmsh_part_refused(dir: &Path, file: &str, mesh: &str) -> String {
    std::fs::write(dir.join(file), mesh).unwrap();
    let o = check(
        dir,
        "m.toml",
        &format!(
            "{STEEL}\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
             mesh = {{ kind = \"gmsh\", file = \"{file}\" }}\n"
        ),
    );
    assert_clean_failure(&o);
    stderr(&o)
}

// --- item 2: counts from files and flags are not trusted for an allocation ---

#[test]
fn a_gmsh_count_the_file_cannot_hold_is_a_located_error() {
    let dir = temp_dir("gmsh-count");
    // The header claims 10^12 nodes (once: `memory allocation of 8000000000000 bytes failed`).
    let err = gmsh_part_refused(
        &dir,
        "huge.msh",
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1000000000000 1 1000000000000\n\
         3 1 0 1000000000000\n1\n0 0 0\n$EndNodes\n",
    );
    assert!(
        err.contains(
            "huge.msh: line 6: node block's node count 1000000000000 is more than the file holds"
        ),
        "{err}"
    );
}

#[test]
fn mesh_divisions_of_too_many_elements_are_refused() {
    let dir = temp_dir("divisions");
    let o = check(
        &dir,
        "m.toml",
        &format!(
            "{STEEL}\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
             mesh = {{ kind = \"block\", size_m = [0.01, 0.01, 0.1], divisions = [100000, 100000, 100000] }}\n"
        ),
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("m.toml:") && err.contains("block divisions: they make 1000000000000000 elements, more than the 10000000 one mesh may have"),
        "{err}"
    );
}

#[test]
fn a_thread_count_and_gap_points_beyond_reason_are_refused() {
    let dir = temp_dir("threads");
    let part = "\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
                mesh = { kind = \"block\", size_m = [0.01, 0.01, 0.1], divisions = [1, 1, 2] }\n";
    let o = check(
        &dir,
        "m.toml",
        &format!(
            "{}{part}",
            STEEL.replace("end_time_s = 1e-5", "end_time_s = 1e-5\nthreads = 1000000")
        ),
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("1000000 threads asked for; at most 1024"),
        "{err}"
    );

    let film = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/piston_oil_film.toml"
    ))
    .unwrap()
    .replace(
        "max_pressure_pa = 1.0e8 }",
        "max_pressure_pa = 1.0e8, gap_points = 1000000000000 }",
    );
    assert!(film.contains("gap_points"));
    let o = check(&dir, "film.toml", &film);
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("gap_points from 2 to 100000 (got 1000000000000)"),
        "{err}"
    );
}

#[test]
fn a_line_whose_delay_is_too_many_steps_is_refused() {
    let dir = temp_dir("line");
    // T = L/a = 1e5 m / sqrt(1e3/2e4) m/s = 4.5e5 s: 4.5e11 steps of 1 µs (once: an abort).
    let o = check(
        &dir,
        "m.toml",
        r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 1e-3

[[component]]
name = "supply"
type = "hydraulic.pressure_source"
parameters = { p = 100e5 }

[[component]]
name = "inlet"
type = "hydraulic.turbulent_orifice"
parameters = { A = 1e-6 }

[[component]]
name = "pipe"
type = "hydraulic.line"
parameters = { L = 1e5, beta = 1e3, rho = 2e4 }

[[component]]
name = "outlet"
type = "hydraulic.turbulent_orifice"
parameters = { A = 1e-6 }

[[component]]
name = "tank"
type = "hydraulic.tank"

[network]
connections = [
  ["supply.P1", "inlet.P1"],
  ["inlet.P2", "pipe.P1"],
  ["pipe.P2", "outlet.P1"],
  ["outlet.P2", "tank.P1"],
]
"#,
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(err.contains("pipe"), "{err}");
    assert!(
        err.contains("more than the 16777216 a line may hold"),
        "{err}"
    );
}

// --- item 4: Ctrl-C and SIGTERM keep what was recorded ---

/// Starts `cmd`, waits until `ready` says the run is under way, sends `signals` (`INT`,
/// `TERM`) 50 ms apart and waits for the end (at most a minute). Returns its output.
fn interrupt(mut cmd: Command, ready: impl Fn() -> bool, signals: &[&str]) -> Output {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::{Duration, Instant};
    // Output into files: a pipe nobody reads while waiting could fill and block the child.
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let base = std::env::temp_dir().join(format!(
        "percussim-reliability-{}-interrupt-{}",
        std::process::id(),
        CALLS.fetch_add(1, Ordering::Relaxed)
    ));
    let (out_path, err_path) = (base.with_extension("out"), base.with_extension("err"));
    let mut child = cmd
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("ended before it was interrupted: {status}");
        }
        assert!(start.elapsed() < Duration::from_secs(60), "never got ready");
        std::thread::sleep(Duration::from_millis(20));
    }
    // The step loop is under way shortly after the folder appears.
    std::thread::sleep(Duration::from_millis(300));
    for sig in signals {
        let kill = Command::new("kill")
            .arg(format!("-{sig}"))
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(kill.success());
        std::thread::sleep(Duration::from_millis(50));
    }
    let sent = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if sent.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("did not stop within a minute of the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Output {
        status: child.wait().unwrap(),
        stdout: std::fs::read(&out_path).unwrap(),
        stderr: std::fs::read(&err_path).unwrap(),
    }
}

fn summary(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Rows of a CSV below its header.
fn data_rows(path: &Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count() - 1
}

fn assert_exit(o: &Output, code: i32) {
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(o.status.signal(), None, "killed: {}", stderr(o));
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
}

fn interrupted_run(name: &str, signals: &[&str]) -> (Output, PathBuf) {
    interrupted_run_with(name, &[], signals)
}

/// [`interrupted_run`] of the long model with more `run` options.
fn interrupted_run_with(name: &str, options: &[&str], signals: &[&str]) -> (Output, PathBuf) {
    let dir = temp_dir(name);
    let model = dir.join("long.toml");
    std::fs::write(&model, common::long_model()).unwrap();
    let out = dir.join("out");
    let mut cmd = percussim();
    cmd.arg("run")
        .arg(&model)
        .args(options)
        .arg("--out")
        .arg(&out);
    let o = interrupt(cmd, || out.is_dir(), signals);
    (o, out)
}

fn assert_interrupted_network_run(o: &Output, out: &Path, signal: &str) {
    let err = stderr(o);
    assert!(
        err.contains(&format!("interrupted by {signal} at t = ")),
        "{err}"
    );
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert_eq!(s["interrupted_by"], signal, "{s}");
    let t = s["end_time_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1000.0, "{s}");
    let rows = data_rows(&out.join("timeseries.csv"));
    eprintln!("{signal}: t = {t} s, {rows} rows");
    // A row every ms from t = 0.
    assert!(
        rows >= 2 && rows.abs_diff((t / 1e-3) as usize + 1) <= 1,
        "{rows} rows to {t} s"
    );
    assert!(
        s["final_values"]["chamber.p"].as_f64().unwrap() > 1e5,
        "{s}"
    );
}

#[test]
fn ctrl_c_stops_a_run_and_writes_what_it_recorded() {
    let (o, out) = interrupted_run("sigint", &["INT"]);
    assert_exit(&o, 130);
    assert_interrupted_network_run(&o, &out, "SIGINT");
}

/// Ctrl-C also writes a restart file (item 10 of issue 18): the run continued from it to a
/// later stop time gives, bit for bit, the time series of a run to that stop time unsplit.
#[test]
fn ctrl_c_writes_a_restart_file_that_continues_the_run_bit_for_bit() {
    let (o, out) = interrupted_run("sigint-restart", &["INT"]);
    assert_exit(&o, 130);
    let s = summary(&out.join("summary.json"));
    let t = s["end_time_s"].as_f64().unwrap();
    let files = s["restart"]["files_written"].as_array().unwrap();
    assert_eq!(files.len(), 1, "{s}");
    let file = PathBuf::from(files[0].as_str().unwrap());
    let header = std::fs::read(&file).unwrap();
    let header = String::from_utf8_lossy(&header[..400]);
    assert!(header.contains("\"reason\":\"interrupted\""), "{header}");

    let dir = out.parent().unwrap();
    let model = dir.join("long.toml");
    let stop = format!("{:e}", t + 0.01);
    let run = |extra: &[&str], to: &Path| {
        let o = percussim()
            .arg("run")
            .arg(&model)
            .args(["-q", "--stop-time", &stop, "--out"])
            .arg(to)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run(
        &["--restart", file.to_str().unwrap()],
        &dir.join("continued"),
    );
    run(&[], &dir.join("unsplit"));
    let series = |d: &str| std::fs::read_to_string(dir.join(d).join("timeseries.csv")).unwrap();
    let (a, b) = (series("unsplit"), series("continued"));
    assert!(a.lines().count() > 100, "{} rows", a.lines().count());
    assert!(a == b, "the continued run departs from the unsplit one");
}

#[test]
fn sigterm_stops_a_run_with_exit_code_143() {
    let (o, out) = interrupted_run("sigterm", &["TERM"]);
    assert_exit(&o, 143);
    assert_interrupted_network_run(&o, &out, "SIGTERM");
}

#[test]
fn a_second_ctrl_c_exits_at_once_with_130() {
    let (o, _) = interrupted_run("sigint2", &["INT", "INT"]);
    assert_exit(&o, 130);
}

#[test]
fn sigterm_stops_a_structure_run_and_keeps_its_files() {
    let dir = temp_dir("structure-sigterm");
    let model = dir.join("block.toml");
    std::fs::write(
        &model,
        format!(
            "{}\n[[structure.part]]\nname = \"block\"\nmaterial = \"steel\"\n\
             mesh = {{ kind = \"block\", size_m = [0.01, 0.01, 0.01], divisions = [2, 2, 2] }}\n\
             initial_velocity_m_s = [0.0, 0.0, 1.0]\n\n\
             [[structure.history]]\nkind = \"part\"\nname = \"block\"\npart = \"block\"\n",
            STEEL.replace(
                "end_time_s = 1e-5",
                "end_time_s = 100.0\nhistory_interval_s = 1e-5"
            )
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let mut cmd = percussim();
    cmd.arg("run").arg(&model).arg("--out").arg(&out);
    let structure = out.join("structure");
    let o = interrupt(cmd, || structure.is_dir(), &["TERM"]);
    assert_exit(&o, 143);
    let err = stderr(&o);
    assert!(err.contains("interrupted by SIGTERM at t = "), "{err}");
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert_eq!(s["interrupted_by"], "SIGTERM", "{s}");
    let t = s["structure"]["end_time_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 100.0, "{s}");
    assert!(data_rows(&structure.join("history.csv")) >= 2);
    assert!(structure.join("structure.pvd").is_file());
}

#[test]
fn ctrl_c_stops_a_sweep_from_starting_cases_and_it_reports() {
    let dir = temp_dir("sweep-sigint");
    let model = dir.join("long.toml");
    std::fs::write(&model, common::long_model()).unwrap();
    let out = dir.join("sweep");
    let mut cmd = percussim();
    cmd.arg("sweep")
        .arg(&model)
        .args([
            "--grid",
            "supply.p=100e5,50e5,20e5",
            "--jobs",
            "1",
            "--no-plots",
            "--out",
        ])
        .arg(&out);
    let started = || {
        std::fs::read_dir(&out).is_ok_and(|mut d| {
            d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with("case_000")))
        })
    };
    let o = interrupt(cmd, started, &["INT"]);
    assert_exit(&o, 130);
    let err = stderr(&o);
    assert!(
        err.contains(
            "sweep interrupted by SIGINT: 0 of 3 cases completed, 1 interrupted, 2 not run"
        ),
        "{err}"
    );
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let status: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap())
        .collect();
    assert_eq!(status, ["interrupted", "not run", "not run"], "{csv}");
    let case = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("case_000")
        })
        .unwrap();
    assert_eq!(summary(&case.join("summary.json"))["status"], "interrupted");
    assert!(data_rows(&case.join("timeseries.csv")) >= 2);
}

// --- item 5: one run per results folder, files renamed into place, no stale outputs ---

/// A small network model that runs in a moment.
const SHORT: &str = common::SMALL_MODEL;

/// Every file under `dir`, relative to it.
fn files_under(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_second_run_into_a_busy_folder_is_refused_naming_the_other_process() {
    use std::process::Stdio;
    let dir = temp_dir("busy");
    let long = dir.join("long.toml");
    std::fs::write(&long, common::long_model()).unwrap();
    let short = dir.join("short.toml");
    std::fs::write(&short, SHORT).unwrap();
    let out = dir.join("out");
    let mut first = percussim()
        .arg("run")
        .arg(&long)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = first.id().to_string();
    let lock = out.join(".percussim.lock");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&lock).unwrap_or_default() != pid {
        assert!(
            start.elapsed().as_secs() < 60,
            "the first run never took the lock"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    for args in [&["run"][..], &["sweep", "--grid", "supply.p=1e6,2e6"][..]] {
        let second = percussim()
            .args(args)
            .arg(&short)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_clean_failure(&second);
        let err = stderr(&second);
        assert!(
            err.contains(&format!(
                "{} is in use by another percussim run (process {pid})",
                out.display()
            )),
            "{err}"
        );
    }
    let _ = Command::new("kill").args(["-INT", &pid]).status();
    let status = first.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    // The first run's results are whole: every row has its three columns.
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.lines().count() > 2);
    assert!(csv.lines().all(|l| l.split(',').count() == 3), "mixed rows");
    assert_eq!(summary(&out.join("summary.json"))["status"], "interrupted");
    // Free again: a run into it works.
    let third = percussim()
        .args(["run", "--no-plots"])
        .arg(&short)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(third.status.success(), "{}", stderr(&third));
}

#[test]
fn a_rerun_removes_the_earlier_runs_stale_outputs_but_nothing_else() {
    let dir = temp_dir("stale");
    let model = dir.join("short.toml");
    std::fs::write(&model, SHORT).unwrap();
    let out = dir.join("out");
    let run = || {
        let o = percussim()
            .args(["run", "--quiet"])
            .arg(&model)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run();
    assert!(out.join("plots/timeseries.png").is_file());
    // What an earlier hammer run, a structure run and a sweep into the folder left, a temporary
    // file of a killed run, and the user's own files.
    let plant = |rel: &str, text: &str| {
        let p = out.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    };
    plant("plots/piston.png", "stale");
    plant("structure/frame_00007.vtu", "stale");
    plant("structure/history.csv", "stale");
    plant(
        "case_003_p=1e6/summary.json",
        r#"{"model": "m", "status": "completed"}"#,
    );
    plant("case_003_p=1e6/timeseries.csv", "stale");
    plant("sweep.md", "stale");
    plant(".percussim-tmp-abc123.csv", "half");
    plant("plots/mine.png", "mine");
    plant("notes.txt", "mine");
    plant("structure/my_notes.txt", "mine");
    run();
    assert_eq!(
        files_under(&out),
        [
            ".percussim.lock",
            "notes.txt",
            "plots/mine.png",
            "plots/timeseries.png",
            "structure/my_notes.txt",
            "summary.json",
            "timeseries.csv",
        ]
    );
}

#[test]
fn a_folder_no_run_has_used_keeps_its_files() {
    let dir = temp_dir("foreign");
    let model = dir.join("short.toml");
    std::fs::write(&model, SHORT).unwrap();
    let out = dir.join("mine");
    std::fs::create_dir_all(out.join("structure")).unwrap();
    std::fs::write(out.join("sweep.md"), "my notes").unwrap();
    std::fs::write(out.join("structure/history.csv"), "my data").unwrap();
    let o = percussim()
        .args(["run", "--quiet", "--no-plots"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.md")).unwrap(),
        "my notes"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("structure/history.csv")).unwrap(),
        "my data"
    );
}

#[test]
fn a_smaller_sweep_into_the_same_folder_leaves_no_stale_case() {
    let dir = temp_dir("sweep-stale");
    let model = dir.join("short.toml");
    std::fs::write(&model, SHORT).unwrap();
    let out = dir.join("sweep");
    let sweep = |values: &str| {
        let o = percussim()
            .args(["sweep", "--quiet", "--no-plots", "--grid"])
            .arg(format!("supply.p={values}"))
            .arg(&model)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let mut cases: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("case_"))
            .collect();
        cases.sort();
        cases
    };
    assert_eq!(sweep("1e6,2e6,3e6").len(), 3);
    assert_eq!(sweep("4e6,5e6"), ["case_000_p=4e6", "case_001_p=5e6"]);
    // Every file was renamed into place: no temporary file is left.
    let left: Vec<String> = files_under(&out)
        .into_iter()
        .filter(|f| f.contains(".percussim-tmp-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

// --- item 10: numbers that would give nonsense are located errors ---

/// `[analysis]` numbers are checked where they are written (a NaN mass gave `NaN J`; a negative
/// cut-off was ignored while the plot legend still said 500 Hz).
#[test]
fn analysis_numbers_that_make_no_sense_are_located_errors() {
    let dir = temp_dir("analysis-values");
    let reference = include_str!("../../models/ref200.toml");
    for (from, to, says) in [
        (
            "piston_mass_kg = 10.0",
            "piston_mass_kg = nan",
            "[analysis]: `piston_mass_kg` must be a positive number (the piston's mass for ½mv² [kg]); got NaN",
        ),
        (
            "filter_cutoff_hz = 500.0",
            "filter_cutoff_hz = -5",
            "[analysis]: `filter_cutoff_hz` must be a positive number (the plots' low-pass cut-off [Hz]); got -5",
        ),
        (
            "startup_time_s = 0.1",
            "startup_time_s = -0.1",
            "[analysis]: `startup_time_s` must be a number ≥ 0",
        ),
    ] {
        assert_refused_at(&dir, reference, (from, to), Some(1), says);
    }
}

/// `check` refused nothing of a structure whose end time is NaN ("ok — end time NaN s") while
/// `run` refused it without a location; `nan` and `inf` anywhere in `[structure]` and in Gmsh
/// node coordinates are refused where they are written.
#[test]
fn structure_numbers_that_are_not_finite_or_not_positive_are_located_errors() {
    let dir = temp_dir("structure-values");
    let part = "\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
                mesh = { kind = \"block\", size_m = [0.01, 0.01, 0.1], divisions = [1, 1, 2] }\n";
    let model = format!("{STEEL}{part}");
    for (from, to, says) in [
        (
            "end_time_s = 1e-5",
            "end_time_s = nan",
            "[structure]: `structure.end_time_s` is NaN; every number of the structure must be finite",
        ),
        (
            "end_time_s = 1e-5",
            "end_time_s = -1e-5",
            "[structure]: invalid end_time_s: must be a positive number of seconds, got -0.00001",
        ),
        (
            "divisions = [1, 1, 2] }",
            "divisions = [1, 1, 2] }\noffset_m = [0.0, inf, 0.0]",
            "[structure]: `structure.part[0].offset_m[1]` is inf",
        ),
    ] {
        assert_refused_at(&dir, &model, (from, to), None, says);
    }
    let err = gmsh_part_refused(
        &dir,
        "nan.msh",
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n3 1 0 1\n1\n0 nan 0\n$EndNodes\n",
    );
    assert!(
        err.contains("nan.msh: line 8: node coordinates must be finite numbers, found 0 NaN 0"),
        "{err}"
    );
}

// --- item 11: messages ---

/// Two signal blocks, `a` and `b`, feeding each other (`b` of type `b_type`).
fn signal_loop(b_type: &str) -> String {
    format!(
        r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 1e-3

[[component]]
name = "a"
type = "signal.gain"

[[component]]
name = "b"
type = "{b_type}"

[[component]]
name = "after"
type = "signal.gain"

[network]
connections = [["a.out", "b.in"], ["b.out", "a.in"], ["b.out", "after.in"]]
"#
    )
}

#[test]
fn the_advice_for_a_signal_loop_accounts_for_what_is_in_it() {
    let dir = temp_dir("signal-loop");
    let o = check(&dir, "filtered.toml", &signal_loop("signal.low_pass"));
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("algebraic loop among signal blocks: a → b → a")
            || err.contains("algebraic loop among signal blocks: b → a → b"),
        "{err}"
    );
    assert!(err.contains("waiting on it: after"), "{err}");
    assert!(
        err.contains("the low-pass `b` in the loop does not break it"),
        "{err}"
    );
    assert!(
        !err.contains("break the loop with a dynamic block such as signal.low_pass"),
        "{err}"
    );
    assert!(
        err.contains("close the feedback through the network"),
        "{err}"
    );

    let o = check(&dir, "gains.toml", &signal_loop("signal.gain"));
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(err.contains("no signal block breaks a loop"), "{err}");
}

#[test]
fn a_value_of_the_wrong_kind_says_what_was_expected_where() {
    let dir = temp_dir("wrong-kind");
    let o = check(
        &dir,
        "bool.toml",
        &SHORT.replace("parameters = { p = 100e5 }", "parameters = { p = true }"),
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("bool.toml:10:20: invalid type: boolean `true`, expected a number, a list of numbers or a text"),
        "{err}"
    );
    assert!(!err.contains("untagged"), "{err}");
    let o = check(
        &dir,
        "list.toml",
        &SHORT.replace(
            "parameters = { p = 100e5 }",
            "parameters = { p = [1, \"2\"] }",
        ),
    );
    let err = stderr(&o);
    assert!(
        err.contains("list.toml:10:24: invalid type: string \"2\", expected a number (a list parameter holds numbers only)"),
        "{err}"
    );
    // A string for a structure load's number.
    let o = check(
        &dir,
        "load.toml",
        &format!(
            "{STEEL}\n[[structure.part]]\nname = \"rod\"\nmaterial = \"steel\"\n\
             mesh = {{ kind = \"block\", size_m = [0.01, 0.01, 0.1], divisions = [1, 1, 2] }}\n\n\
             [[structure.load]]\nkind = \"pressure\"\nsegment_set = \"rod.zmax\"\npressure_pa = \"1e6\"\n"
        ),
    );
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("\"1e6\" is text, not a number: write 1e6 without quotes"),
        "{err}"
    );
    assert!(err.contains("load.toml:"), "{err}");
    assert!(!err.contains("untagged"), "{err}");
}

#[test]
fn an_io_error_names_its_file() {
    let dir = temp_dir("io-error");
    let model = dir.join("short.toml");
    std::fs::write(&model, SHORT).unwrap();
    let out = dir.join("out");
    // summary.json cannot be written where a folder of that name stands (once: `Is a directory
    // (os error 21)`, no file named).
    std::fs::create_dir_all(out.join("summary.json")).unwrap();
    let o = percussim()
        .args(["run", "--no-plots"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains(&format!(
            "cannot write {}",
            out.join("summary.json").display()
        )),
        "{err}"
    );
}

#[test]
fn an_unknown_component_type_suggests_the_nearest() {
    let dir = temp_dir("suggest");
    for (written, near) in [
        ("hydraulic.volum", "hydraulic.volume"),
        ("volume", "hydraulic.volume"),
        ("hydraulic.turbulent_orifise", "hydraulic.turbulent_orifice"),
    ] {
        let o = check(
            &dir,
            "m.toml",
            &SHORT.replace(
                "type = \"hydraulic.volume\"",
                &format!("type = \"{written}\""),
            ),
        );
        assert_clean_failure(&o);
        let err = stderr(&o);
        assert!(
            err.contains(&format!("unknown component type `{written}`")),
            "{err}"
        );
        assert!(
            err.contains(&format!("help: did you mean `{near}`? known types:")),
            "{err}"
        );
    }
    // Nothing near: the list alone.
    let o = check(
        &dir,
        "m.toml",
        &SHORT.replace("type = \"hydraulic.volume\"", "type = \"qqqqqqqq\""),
    );
    let err = stderr(&o);
    assert!(err.contains("help: known types:"), "{err}");
}

// --- item 12: sweep sizes ---

#[test]
fn sweep_jobs_are_clamped_to_the_cases() {
    let dir = temp_dir("jobs");
    let model = dir.join("short.toml");
    std::fs::write(&model, SHORT).unwrap();
    let out = dir.join("sweep");
    let o = percussim()
        .args([
            "sweep",
            "--no-plots",
            "--jobs",
            "100000",
            "--grid",
            "supply.p=1e6,2e6",
        ])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("--jobs 100000 lowered to 2 (the sweep has 2 cases"),
        "{err}"
    );
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(
        md.contains("2 cases (2 × supply.p), 0 failed.\nRan as 2 parallel jobs"),
        "{md}"
    );
}

/// `--grid component.parameter=` with `n` values `1·unit`, `2·unit`, ...
fn grid_of(target: &str, n: usize, unit: &str) -> String {
    let values: Vec<String> = (1..=n).map(|i| format!("{i}{unit}")).collect();
    format!("{target}={}", values.join(","))
}

#[test]
fn a_huge_sweep_needs_yes_and_a_large_one_is_announced() {
    let dir = temp_dir("huge-grid");
    let model = dir.join("short.toml");
    std::fs::write(&model, SHORT).unwrap();
    let out = dir.join("sweep");
    let o = percussim()
        .arg("sweep")
        .arg("--grid")
        .arg(grid_of("supply.p", 1000, "e3"))
        .arg("--grid")
        .arg(grid_of("orifice.A", 1000, "e-9"))
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(
        err.contains("the grid has 1000000 cases (1000 × 1000), more than 100000: give --yes to run them all"),
        "{err}"
    );
    assert!(!out.exists(), "nothing was run");

    // 101 × 100 cases: announced, then run (stopped here after its first case started).
    let mut cmd = percussim();
    cmd.arg("sweep")
        .args(["--no-plots", "--jobs", "1", "--grid"])
        .arg(grid_of("supply.p", 101, "e3"))
        .arg("--grid")
        .arg(grid_of("chamber.V", 100, "e-6"))
        .arg(&model)
        .arg("--out")
        .arg(&out);
    let o = interrupt(cmd, || out.is_dir(), &["INT"]);
    assert_exit(&o, 130);
    let err = stderr(&o);
    assert!(
        err.contains("warning: the grid has 10100 cases (101 × 100): this takes a while"),
        "{err}"
    );
}

/// A stop time far beyond what could be recorded up front (1e9 s: 1e12 rows) starts and is
/// stoppable; it used to abort at once with `memory allocation of … bytes failed` (exit 134).
#[test]
fn a_huge_stop_time_runs_and_stops_on_ctrl_c() {
    let (o, out) = interrupted_run_with("huge-stop", &["--stop-time", "1e9"], &["INT"]);
    assert_exit(&o, 130);
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert!(s["end_time_s"].as_f64().unwrap() > 0.0, "{s}");
    // `check` builds the same model, with the stop time in the file, without running it.
    let huge = out.with_file_name("huge.toml");
    std::fs::write(
        &huge,
        common::long_model().replace("stop_time_s = 1000.0", "stop_time_s = 1e9"),
    )
    .unwrap();
    let o = percussim().arg("check").arg(&huge).output().unwrap();
    assert_exit(&o, 0);
}

/// Issue 13 item 1: a long run streams its rows to `timeseries.csv` as it goes and keeps only a
/// block of them in memory. A row every step of the small model for 1e6 s: once the CSV being
/// written holds 100 MB, the process's peak memory must be below a fifth of it (kept in memory,
/// its values alone would take 8 of every ~19 bytes of text). SIGTERM then ends the run with
/// every row written and renamed into place.
#[test]
fn a_long_run_streams_its_rows_in_bounded_memory() {
    use std::time::{Duration, Instant};
    let dir = temp_dir("streaming");
    let model = dir.join("every_step.toml");
    std::fs::write(
        &model,
        common::SMALL_MODEL.replace(
            "stop_time_s = 2e-3\nrecord_interval_s = 1e-4",
            "stop_time_s = 1e6\nrecord_interval_s = 1e-6",
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let err_path = dir.join("stderr.txt");
    let mut child = percussim()
        .arg("run")
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .arg("--no-plots")
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    // The CSV is written under a temporary name until the run ends.
    let csv_being_written = || -> u64 {
        std::fs::read_dir(&out)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(".percussim-tmp-") && n.ends_with(".csv")
            })
            .map(|e| e.metadata().map(|m| m.len()).unwrap_or(0))
            .max()
            .unwrap_or(0)
    };
    let start = Instant::now();
    while csv_being_written() < 100_000_000 {
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "ended before 100 MB were written: {status}: {}",
                std::fs::read_to_string(&err_path).unwrap()
            );
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "wrote {} bytes in two minutes",
            csv_being_written()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let written = csv_being_written();
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap();
    let peak_kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM in /proc/PID/status");
    eprintln!("{written} bytes of CSV written, peak memory {peak_kb} kB");
    assert!(
        peak_kb * 1024 < written / 5,
        "peak memory {peak_kb} kB with {written} bytes of rows written: the rows are kept"
    );
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        Some(143),
        "{}",
        std::fs::read_to_string(&err_path).unwrap()
    );
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    // Every step's row, the start's too, each complete.
    let text = std::fs::read(out.join("timeseries.csv")).unwrap();
    assert_eq!(text.last(), Some(&b'\n'));
    let rows = text.iter().filter(|&&b| b == b'\n').count() as u64 - 1;
    assert_eq!(rows, s["steps"].as_u64().unwrap() + 1, "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 8: unstable models that never reach NaN.

/// A closed volume fed by a constant flow: `p(t) = β·q·t/V` climbs without bound.
const FED_VOLUME: &str = r#"
[simulation]
time_step_s = 1e-5
stop_time_s = 0.2

[[component]]
name = "pump"
type = "hydraulic.flow_source"
parameters = { q = 1e-4 }

[[component]]
name = "chamber"
type = "hydraulic.volume"
parameters = { V = 1e-6, beta = 1e9 }

[network]
connections = [["pump.P1", "chamber.P1"]]

[record]
variables = ["chamber.p"]
"#;

/// A mass on a TLM spring to a wall: `ω·Δt = sqrt(k/m)·Δt`.
fn mass_spring(m: f64, k: f64, dt: f64, extra: &str) -> String {
    format!(
        r#"
[simulation]
time_step_s = {dt:e}
stop_time_s = {stop:e}
{extra}
[[component]]
name = "body"
type = "mechanical.mass"
parameters = {{ m = {m:e}, v0 = 1.0 }}

[[component]]
name = "spring"
type = "mechanical.spring"
parameters = {{ k = {k:e} }}

[[component]]
name = "wall"
type = "mechanical.fixed"

[network]
connections = [["body.P2", "spring.P1"], ["spring.P2", "wall.P1"]]

[record]
variables = ["body.x", "body.v"]
"#,
        stop = 50.0 * dt
    )
}

/// A mass pushed by a force proportional to its own position, `F = K·x`: `x` grows as
/// `cosh(sqrt(K/m)·t)`.
const POSITIVE_FEEDBACK: &str = r#"
[simulation]
time_step_s = 1e-5
stop_time_s = 1.0

[[component]]
name = "body"
type = "mechanical.mass"
parameters = { m = 1.0, x0 = 1e-3 }

[[component]]
name = "loop_gain"
type = "signal.gain"
parameters = { k = -1e4 }

[[component]]
name = "actuator"
type = "mechanical.force_source"

[network]
connections = [
  ["body.x_out", "loop_gain.in"],
  ["loop_gain.out", "actuator.F_in"],
  ["actuator.P1", "body.P2"],
]

[record]
variables = ["body.x"]
"#;

fn run_model(dir: &Path, text: &str) -> (Output, PathBuf) {
    let model = dir.join("m.toml");
    std::fs::write(&model, text).unwrap();
    let out = dir.join("out");
    let o = percussim()
        .args(["run", "--quiet", "--no-plots"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (o, out)
}

/// The error's time, `at t = T s`.
fn time_in(err: &str) -> f64 {
    let rest = &err[err.find("at t = ").expect(err) + 7..];
    rest[..rest.find(' ').unwrap()].parse().unwrap()
}

#[test]
fn a_volume_pumped_beyond_any_pressure_stops_as_diverged_when_it_passes_the_limit() {
    let dir = temp_dir("diverged-volume");
    let (o, out) = run_model(&dir, FED_VOLUME);
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(err.contains("diverged"), "{err}");
    assert!(
        err.contains("hydraulic `p`") && err.contains("chamber.P1"),
        "{err}"
    );
    // p = β·q·t/V passes 1e10 Pa at t = 1e10·V/(β·q) = 0.1 s.
    let t = time_in(&err);
    eprintln!("diverged at t = {t} s (p = β·q·t/V passes 1e10 Pa at 0.1 s)");
    assert!((t - 0.1).abs() <= 2e-5, "{t}");
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().unwrap().contains("diverged"));
    // Every step up to the failing one is kept, and the values are the physics': p = βqt/V.
    let rows = data_rows(&out.join("timeseries.csv"));
    assert!((rows as f64 - 1e4).abs() <= 3.0, "{rows}");

    // Looser limits let it run on: the check is the limits', not a guess.
    let looser = FED_VOLUME.replace(
        "stop_time_s = 0.2\n",
        "stop_time_s = 0.2\n[simulation.limits]\npressure_pa = 1e12\n",
    );
    let (o, out) = run_model(&dir, &looser);
    assert!(o.status.success(), "{}", stderr(&o));
    let p = summary(&out.join("summary.json"))["final_values"]["chamber.p"]
        .as_f64()
        .unwrap();
    assert!((p / 2e10 - 1.0).abs() < 1e-3, "{p}");

    // As a warning, the run completes and says so once.
    let warned = FED_VOLUME.replace(
        "stop_time_s = 0.2\n",
        "stop_time_s = 0.2\ndivergence_check = \"warning\"\n",
    );
    let (o, out) = run_model(&dir, &warned);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).matches("warning: simulation diverged").count(),
        1
    );
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "completed");
    let warnings = s["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].as_str().unwrap().contains("chamber.P1"));
}

#[test]
fn a_positive_feedback_loop_stops_as_diverged_naming_the_body() {
    let dir = temp_dir("diverged-loop");
    let (o, out) = run_model(&dir, POSITIVE_FEEDBACK);
    assert_clean_failure(&o);
    let err = stderr(&o);
    assert!(err.contains("diverged") && err.contains("body.P2"), "{err}");
    // x = x0·cosh(ω·t), ω = sqrt(K/m) = 100 /s: v = x0·ω·sinh(ω·t) passes 1e4 m/s at
    // t = asinh(1e4/(x0·ω))/ω = 0.1221 s, before x passes 1e3 m (0.1451 s). The loop's signal
    // is one step old, so the discrete growth is a little slower.
    assert!(err.contains("mechanical `v`"), "{err}");
    let t = time_in(&err);
    let expected = (1e4f64 / (1e-3 * 100.0)).asinh() / 100.0;
    eprintln!("diverged at t = {t} s, x0·ω·sinh(ωt) passes 1e4 m/s at {expected} s");
    assert!((t - expected).abs() < 1e-3 * expected, "{t} vs {expected}");
    assert_eq!(summary(&out.join("summary.json"))["status"], "failed");
}

#[test]
fn a_step_that_does_not_resolve_a_mass_on_a_spring_is_a_located_error() {
    let dir = temp_dir("step-check");
    // ω·Δt = sqrt(1e12/1e-3)·1e-3 = 3.2e4.
    let text = mass_spring(1e-3, 1e12, 1e-3, "");
    let o = check(&dir, "m.toml", &text);
    assert_clean_failure(&o);
    let err = stderr(&o);
    let line = text[..text.find("time_step_s").unwrap()].lines().count() + 1;
    assert!(err.contains(&format!("m.toml:{line}:")), "{err}");
    assert!(err.contains("`body`") && err.contains("3.162e4"), "{err}");
    // The step it proposes (1/ω = 3.16e-8 s) passes, and the numbers are right there: the
    // period is resolved, f = ω/2π within 1 %.
    assert!(err.contains("at most 3.16e-8 s"), "{err}");
    let ok = mass_spring(1e-3, 1e12, 3.16e-8, "");
    let o = check(&dir, "m.toml", &ok);
    assert!(o.status.success(), "{}", stderr(&o));
    // ω·Δt = 1 is the limit: just below passes, just above is refused.
    let omega: f64 = (1e12f64 / 1e-3).sqrt();
    for (dt, passes) in [(0.99 / omega, true), (1.01 / omega, false)] {
        let o = check(&dir, "m.toml", &mass_spring(1e-3, 1e12, dt, ""));
        assert_eq!(o.status.success(), passes, "Δt = {dt}: {}", stderr(&o));
    }
    // Its own spring to ground counts too.
    let own = "[[component]]\nname = \"solo\"\ntype = \"mechanical.mass\"\nparameters = { m = 1.0, k = 1e12 }\n";
    let o = check(
        &dir,
        "m.toml",
        &format!("[simulation]\ntime_step_s = 1e-5\nstop_time_s = 1e-3\n{own}"),
    );
    assert_clean_failure(&o);
    assert!(
        stderr(&o).contains("`solo`") && stderr(&o).contains("1.000e1"),
        "{}",
        stderr(&o)
    );
    // … at the step it is integrated with: ω·Δt = 1e6 · 2e-6 = 2 is refused, and with 4
    // internal steps (ω·Δt/4 = 0.5) it passes.
    let solo = |substeps: &str| {
        format!(
            "[simulation]\ntime_step_s = 2e-6\nstop_time_s = 1e-4\n[[component]]\nname = \"solo\"\n\
             type = \"mechanical.mass\"\nparameters = {{ m = 1.0, k = 1e12 }}\n{substeps}"
        )
    };
    assert_clean_failure(&check(&dir, "m.toml", &solo("")));
    let o = check(&dir, "m.toml", &solo("substeps = 4\n"));
    assert!(o.status.success(), "{}", stderr(&o));

    // As a warning the model runs, and the warning is in the summary.
    let warned = mass_spring(1e-3, 1e12, 1e-3, "step_check = \"warning\"");
    let (o, out) = run_model(&dir, &warned);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: the step does not resolve `body`"),
        "{}",
        stderr(&o)
    );
    let s = summary(&out.join("summary.json"));
    assert!(s["warnings"][0].as_str().unwrap().contains("`body`"), "{s}");
}

#[test]
fn check_levels_and_limits_are_validated_where_written() {
    let dir = temp_dir("check-levels");
    for (added, key, says) in [
        (
            "step_check = \"warn\"\n",
            "step_check",
            "unknown variant `warn`, expected `error` or `warning`",
        ),
        (
            "[simulation.limits]\nvelocity_m_s = -1\n",
            "velocity_m_s",
            "[simulation.limits] velocity_m_s must be a positive number",
        ),
        (
            "[simulation.limits]\nspeed = 3\n",
            "speed",
            "unknown field `speed`",
        ),
    ] {
        let text = FED_VOLUME.replace(
            "stop_time_s = 0.2\n",
            &format!("stop_time_s = 0.2\n{added}"),
        );
        let line = text[..text.find(&format!("{key} =")).unwrap()]
            .lines()
            .count()
            + 1;
        let o = check(&dir, "m.toml", &text);
        assert_clean_failure(&o);
        let err = stderr(&o);
        assert!(
            err.contains(&format!("m.toml:{line}:")) && err.contains(says),
            "{added}: {err}"
        );
    }
}
