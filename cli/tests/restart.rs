//! Restart files (issue 18, item 10): a run split at a restart file and continued with
//! `percussim run MODEL --restart DIR` gives the unsplit run's results bit for bit — for a
//! network (REF-200), coupled models (the oil column, REF-200 with a rigid FE piston) and
//! structure-only models (a bar impact, sliding wear with its history) — and a restart file
//! that does not fit is refused with a clear message.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percussim() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percussim"));
    cmd.env_remove("PERCUSSIM_PLUGIN_PATH");
    cmd
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-restart-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models")
}

/// `models/NAME.toml` with `[restart] times_s = [at]` appended, written into `dir`.
fn with_restart(dir: &Path, name: &str, at: f64) -> PathBuf {
    let text = std::fs::read_to_string(models().join(format!("{name}.toml"))).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, format!("{text}\n[restart]\ntimes_s = [{at:e}]\n")).unwrap();
    path
}

fn run(model: &Path, args: &[&str]) -> Output {
    let o = percussim()
        .arg("run")
        .arg(model)
        .args(["--no-plots", "-q"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&read(&dir.join("summary.json"))).unwrap()
}

/// The leaves of two summaries that differ, leaving out wall times, file lists and the
/// restart entry (which differ by nature).
fn differing_leaves(
    a: &serde_json::Value,
    b: &serde_json::Value,
    path: &str,
    out: &mut Vec<String>,
) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                if k.contains("wall")
                    || matches!(k.as_str(), "restart" | "files" | "element_cycles_per_s")
                {
                    continue;
                }
                differing_leaves(
                    v,
                    y.get(k).unwrap_or(&Value::Null),
                    &format!("{path}.{k}"),
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differing_leaves(u, v, &format!("{path}[{i}]"), out);
            }
        }
        _ if a != b => out.push(format!("{path}: {a} vs {b}")),
        _ => {}
    }
}

/// Runs `model` unsplit into `dir/a` (writing its restart file), then continues from that
/// file into `dir/a-continued`; checks the two summaries agree in every leaf and returns the
/// two folders.
fn split_and_continue(dir: &Path, model: &Path, stop: &[&str]) -> (PathBuf, PathBuf) {
    let a = dir.join("a");
    run(model, &[stop, &["--out", a.to_str().unwrap()]].concat());
    let files: Vec<_> = std::fs::read_dir(a.join("restart"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(files.len(), 1, "one restart file");
    run(model, &[stop, &["--restart", a.to_str().unwrap()]].concat());
    let b = dir.join("a-continued");
    let (sa, sb) = (summary(&a), summary(&b));
    let mut diff = Vec::new();
    differing_leaves(&sa, &sb, "", &mut diff);
    assert!(diff.is_empty(), "summaries differ:\n{}", diff.join("\n"));
    assert_eq!(sa["status"], "completed");
    assert!(
        sb["restart"]["continued_from"]
            .as_str()
            .unwrap()
            .ends_with(".restart"),
        "{sb}"
    );
    (a, b)
}

/// The continued run's CSV (from the restored state on) is the unsplit one's tail: its last
/// row equal, and every row after its first (the restored state, which need not be a row of
/// the unsplit run) a row of the unsplit file, in order.
fn assert_tail(a: &Path, b: &Path, file: &str) {
    let (ta, tb) = (read(&a.join(file)), read(&b.join(file)));
    let (la, lb): (Vec<_>, Vec<_>) = (ta.lines().collect(), tb.lines().collect());
    assert_eq!(la[0], lb[0], "{file}: header");
    assert!(lb.len() > 3, "{file}: the continued run wrote rows");
    let start = la
        .iter()
        .position(|r| *r == lb[2])
        .unwrap_or_else(|| panic!("{file}: {} not in the unsplit run", lb[2]));
    assert_eq!(&la[start..], &lb[2..], "{file}: the rows after the restart");
}

#[test]
fn a_network_run_continued_from_a_restart_file_is_the_unsplit_run_bit_for_bit() {
    let dir = temp_dir("network");
    // Blows are counted after the start-up (0.1 s): the restart falls between blows.
    let model = with_restart(&dir, "ref200", 0.17);
    let (a, b) = split_and_continue(&dir, &model, &["--stop-time", "0.25"]);
    // The continued run's time series is the whole run, every digit.
    assert_eq!(
        read(&a.join("timeseries.csv")),
        read(&b.join("timeseries.csv"))
    );
    let s = summary(&b);
    let times: Vec<f64> = s["impacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["time_s"].as_f64().unwrap())
        .collect();
    assert!(
        times.iter().any(|&t| t < 0.17) && times.iter().any(|&t| t > 0.17),
        "blows on both sides of the restart: {times:?}"
    );
    assert_eq!(s["restart"]["continued_from_time_s"], 0.17);
    // The first run's rows before 0.17 s (more than a stream block of them) are copied from its
    // timeseries.csv; with that file gone, the continued one starts near the restart and says so.
    let whole = read(&a.join("timeseries.csv"));
    std::fs::remove_file(a.join("timeseries.csv")).unwrap();
    let o = run(
        &model,
        &["--stop-time", "0.25", "--restart", a.to_str().unwrap()],
    );
    let err = stderr(&o);
    assert!(
        err.contains("rows before the restart are not in this run's timeseries.csv")
            && err.contains("timeseries.csv"),
        "{err}"
    );
    let part = read(&b.join("timeseries.csv"));
    let first_time: f64 = part
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        first_time > 0.1 && first_time <= 0.17,
        "starts at {first_time} s"
    );
    assert!(
        whole.ends_with(part.split_once('\n').unwrap().1),
        "the tail of the whole run"
    );
}

#[test]
fn coupled_runs_continue_bit_for_bit_with_their_structure() {
    // The oil column (a cavity coupling) and REF-200 with its FE piston (cavities, mechanical
    // ports, signals).
    // A lag of 16 steps keeps answers on their way across the restart (the ring).
    let lag = "cosim.exchange_lag_steps=16";
    for (name, at, stop, set) in [
        ("oil_column", 5e-3, "1e-2", None),
        ("ref200-rigid", 0.01, "0.02", None),
        ("ref200-rigid", 0.01, "0.02", Some(lag)),
    ] {
        let dir = temp_dir(&format!(
            "{name}{}",
            if set.is_some() { "-lag" } else { "" }
        ));
        let model = with_restart(&dir, name, at);
        let mut args = vec!["--stop-time", stop];
        if let Some(set) = set {
            args.extend(["--set", set]);
        }
        let (a, b) = split_and_continue(&dir, &model, &args);
        assert_eq!(
            read(&a.join("timeseries.csv")),
            read(&b.join("timeseries.csv")),
            "{name}"
        );
        assert_tail(&a, &b, "structure/energy.csv");
    }
}

#[test]
fn structure_runs_continue_bit_for_bit_with_contact_and_wear_history() {
    for (name, at) in [("bar_impact", 4e-5), ("sliding_wear", 1e-3)] {
        let dir = temp_dir(name);
        let model = with_restart(&dir, name, at);
        let (a, b) = split_and_continue(&dir, &model, &[]);
        assert_tail(&a, &b, "structure/history.csv");
        assert_tail(&a, &b, "structure/energy.csv");
        if name == "sliding_wear" {
            assert_tail(&a, &b, "structure/wear_sliding.csv");
        }
        // The final frame too: the same state, written the same way.
        let last = |d: &Path| {
            let mut f: Vec<_> = std::fs::read_dir(d.join("structure"))
                .unwrap()
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "vtu"))
                .collect();
            f.sort();
            std::fs::read(f.last().unwrap()).unwrap()
        };
        assert!(last(&a) == last(&b), "{name}: the final VTU frames differ");
    }
}

#[test]
fn a_restart_file_that_does_not_fit_is_refused_with_what_to_do() {
    let dir = temp_dir("refused");
    let model = with_restart(&dir, "ref200", 0.01);
    let a = dir.join("a");
    run(
        &model,
        &["--stop-time", "0.02", "--out", a.to_str().unwrap()],
    );
    let fail = |args: &[&str]| {
        let o = percussim()
            .arg("run")
            .arg(&model)
            .args(["--no-plots", "-q"])
            .args(args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        stderr(&o)
    };
    let a_str = a.to_str().unwrap();
    let e = fail(&[
        "--stop-time",
        "0.02",
        "--restart",
        a_str,
        "--set",
        "supply.p=140e5",
    ]);
    assert!(
        e.contains("written by another model") && e.contains("only the stop time"),
        "{e}"
    );
    let e = fail(&["--stop-time", "0.005", "--restart", a_str]);
    assert!(e.contains("not before the stop time"), "{e}");
    let e = fail(&["--stop-time", "0.02", "--restart", a_str, "--out", a_str]);
    assert!(e.contains("which this run would clean"), "{e}");
    // A cut file, a damaged one, and a file that is not a restart file.
    let file = std::fs::read_dir(a.join("restart"))
        .unwrap()
        .flatten()
        .next()
        .unwrap()
        .path();
    let bytes = std::fs::read(&file).unwrap();
    let bad = dir.join("bad.restart");
    let out = dir.join("b");
    let out = out.to_str().unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
    let e = fail(&[
        "--stop-time",
        "0.02",
        "--restart",
        bad.to_str().unwrap(),
        "--out",
        out,
    ]);
    assert!(e.contains("cut short or damaged"), "{e}");
    let mut flipped = bytes.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    std::fs::write(&bad, &flipped).unwrap();
    let e = fail(&[
        "--stop-time",
        "0.02",
        "--restart",
        bad.to_str().unwrap(),
        "--out",
        out,
    ]);
    assert!(e.contains("checksum"), "{e}");
    let e = fail(&[
        "--stop-time",
        "0.02",
        "--restart",
        model.to_str().unwrap(),
        "--out",
        out,
    ]);
    assert!(e.contains("not a percussim restart file"), "{e}");
    // A restart of a network model given to a structure model.
    let bar = with_restart(&dir, "bar_impact", 4e-5);
    let o = percussim()
        .arg("run")
        .arg(&bar)
        .args([
            "--no-plots",
            "-q",
            "--restart",
            file.to_str().unwrap(),
            "--out",
            out,
        ])
        .output()
        .unwrap();
    assert!(stderr(&o).contains("holds a network run"), "{}", stderr(&o));
    // A schedule beyond reason is refused before anything runs.
    let text = read(&model).replace("times_s = [1e-2]", "interval_s = 1e-9");
    let many = dir.join("many.toml");
    std::fs::write(&many, text).unwrap();
    for args in [&["run", "-q", "--out", out][..], &["check"]] {
        let o = percussim().args(args).arg(&many).output().unwrap();
        let e = stderr(&o);
        assert!(
            e.contains("at most 10000") && e.contains("interval_s"),
            "{args:?}: {e}"
        );
        // Located at the key.
        let line = read(&many)
            .lines()
            .position(|l| l.starts_with("interval_s"))
            .unwrap()
            + 1;
        assert!(e.contains(&format!("many.toml:{line}:")), "{args:?}: {e}");
    }
}
