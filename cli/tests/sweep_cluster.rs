//! A parameter study beyond one machine: `--shard I/N` and `sweep merge` (a batch scheduler's job
//! array), and `sweep --mpi` across the ranks of an MPI job (feature `mpi`). Both must give the
//! tables of the sweep on one machine, bit for bit apart from wall times.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percussim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_percussim"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-cluster-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Six cases of REF-200 long enough for impacts: three supply pressures × a valid and an
/// out-of-range discharge coefficient (whose cases fail to build, and must be reported as such).
const STUDY: &[&str] = &[
    "--stop-time",
    "0.2",
    "--no-plots",
    "--grid",
    "supply.p=150e5,120e5,100e5",
    "--grid",
    "restrictor.Cq=0.65,2.0",
];

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn sweep(args: &[&str], out: &Path) -> Output {
    percussim()
        .arg("sweep")
        .args(STUDY)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// `sweep.csv` without its wall-time column and `sweep.md` without its "Ran as" line: what
/// must be the same however the sweep ran.
fn tables(dir: &Path) -> (Vec<Vec<String>>, Vec<String>) {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(dir.join("sweep.csv"))
        .unwrap();
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    let wall = rows[0].iter().position(|h| h == "wall_time_s").unwrap();
    let rows = rows
        .into_iter()
        .map(|mut row| {
            row.remove(wall);
            row
        })
        .collect();
    let md = std::fs::read_to_string(dir.join("sweep.md")).unwrap();
    let md = md
        .lines()
        .filter(|l| !l.starts_with("Ran as "))
        .map(String::from)
        .collect();
    (rows, md)
}

/// The whole sweep on this machine, checked to be a study worth comparing: three completed
/// cases with impacts, three failed ones.
fn whole_sweep(dir: &Path) -> (Vec<Vec<String>>, Vec<String>) {
    let full = dir.join("full");
    ok(
        &sweep(&["--quiet", "--jobs", "2"], &full),
        "the whole sweep",
    );
    let (rows, md) = tables(&full);
    assert_eq!(rows.len(), 7, "header + 6 cases");
    let status = rows[0].iter().position(|h| h == "status").unwrap();
    let impacts = rows[0].iter().position(|h| h == "n_impacts").unwrap();
    for (i, row) in rows[1..].iter().enumerate() {
        if i % 2 == 0 {
            assert_eq!(row[status], "completed", "{row:?}");
            assert!(row[impacts].parse::<f64>().unwrap() >= 2.0, "{row:?}");
        } else {
            assert_eq!(row[status], "failed", "{row:?}");
        }
    }
    (rows, md)
}

#[test]
fn shards_merged_give_the_whole_sweeps_tables() {
    let dir = temp_dir("shards");
    let (rows, md) = whole_sweep(&dir);
    // Four shards of six cases (2, 2, 1, 1), as four jobs of an array would run them.
    for i in 0..4 {
        let o = sweep(&["--shard", &format!("{i}/4")], &dir.join(format!("s{i}")));
        if i % 2 == 1 {
            // Shards 1/4 (cases 1, 5) and 3/4 (case 3) hold only failing cases: an error, as
            // for a whole sweep, with their results written all the same.
            refused(&o, &format!("of shard {i}/4 failed"));
        } else {
            ok(&o, "a shard");
            let said = String::from_utf8_lossy(&o.stdout);
            assert!(said.contains(&format!("shard {i}/4:")), "{said}");
        }
        assert!(dir.join(format!("s{i}")).join("sweep.json").is_file());
        assert!(!dir.join(format!("s{i}")).join("sweep.csv").exists());
    }
    let s1: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("s1").join("sweep.json")).unwrap())
            .unwrap();
    let indices: Vec<u64> = s1["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["index"].as_u64().unwrap())
        .collect();
    assert_eq!(
        indices,
        [1, 5],
        "shard 1/4 holds every fourth case from case 1"
    );

    let merged = dir.join("merged");
    let o = percussim()
        .args(["sweep", "merge"])
        .args(["s3", "s0", "s2", "s1"].map(|s| dir.join(s)))
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    ok(&o, "the merge");
    assert_eq!(tables(&merged), (rows, md));
    assert!(String::from_utf8_lossy(&o.stdout).contains("| Norm P_in |"));
    // Cases 0 and 4 ran in shard 0/4.
    for case in ["case_000_p=150e5_Cq=0.65", "case_004_p=100e5_Cq=0.65"] {
        let read = |d: &Path| std::fs::read_to_string(d.join(case).join("timeseries.csv")).unwrap();
        assert_eq!(
            read(&merged),
            read(&dir.join("s0")),
            "{case}'s time series is the shard's"
        );
    }
    let failed: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(merged.join("case_001_p=150e5_Cq=2.0").join("summary.json"))
            .unwrap(),
    )
    .unwrap();
    assert_eq!(failed["status"], "failed");
    assert!(merged.join("sweep_power.png").is_file());
    assert!(merged.join("sweep.json").is_file());

    // A merged folder is a whole sweep: merging it alone gives its tables again.
    let again = dir.join("again");
    let o = percussim()
        .args(["sweep", "merge", "--quiet"])
        .arg(&merged)
        .arg("--out")
        .arg(&again)
        .output()
        .unwrap();
    ok(&o, "merging a merged sweep");
    assert_eq!(tables(&again), tables(&merged));
}

fn merge(dir: &Path, from: &[&str], out: &str, extra: &[&str]) -> Output {
    percussim()
        .args(["sweep", "merge"])
        .args(from.iter().map(|s| dir.join(s)))
        .args(extra)
        .arg("--out")
        .arg(dir.join(out))
        .output()
        .unwrap()
}

fn refused(o: &Output, needle: &str) {
    assert!(!o.status.success(), "must fail: {needle}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(needle), "expected `{needle}` in:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn merge_refuses_what_is_not_one_whole_sweep() {
    let dir = temp_dir("mergebad");
    let quick = ["--stop-time", "0.01", "--no-plots", "--quiet"];
    let grid = ["--grid", "supply.p=150e5,100e5,80e5"];
    let shard = |i: usize, extra: &[&str], name: &str| {
        let o = percussim()
            .arg("sweep")
            .args(quick)
            .args(grid)
            .args(["--shard", &format!("{i}/2")])
            .args(extra)
            .arg("--out")
            .arg(dir.join(name))
            .output()
            .unwrap();
        ok(&o, name);
    };
    shard(0, &[], "s0");
    shard(1, &[], "s1");
    shard(1, &["--set", "restrictor.Cq=0.6"], "other");

    refused(
        &merge(&dir, &["s0"], "m", &[]),
        "1 of the sweep's 3 cases are in none of the folders: 1",
    );
    refused(&merge(&dir, &["s0", "s0"], "m", &[]), "case 0 is in both");
    refused(
        &merge(&dir, &["s0", "other"], "m", &[]),
        "are shards of different sweeps: their --set overrides differ",
    );
    refused(
        &merge(&dir, &["s0", "s1"], "s1", &[]),
        "is one of the folders to merge",
    );
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    refused(
        &merge(&dir, &["s0", "empty"], "m", &[]),
        "is not a sweep folder: it holds no sweep.json",
    );
    refused(
        &percussim()
            .arg("sweep")
            .args(grid)
            .args(["--shard", "2/2"])
            .output()
            .unwrap(),
        "expected I/N with 0 ≤ I < N",
    );
    assert!(!dir.join("m").join("sweep.csv").exists(), "nothing merged");

    // What is missing shows as not run with --partial.
    let o = merge(&dir, &["s0"], "partial", &["--partial", "--quiet"]);
    ok(&o, "a partial merge");
    let md = std::fs::read_to_string(dir.join("partial").join("sweep.md")).unwrap();
    assert_eq!(
        md.matches("not run: its shard was not merged").count(),
        1,
        "{md}"
    );

    // A sweep.json that was cut short, or names a folder the grid does not: refused, and no
    // folder from the file is used as a path.
    let json = dir.join("s1").join("sweep.json");
    let text = std::fs::read_to_string(&json).unwrap();
    std::fs::write(&json, &text[..text.len() / 2]).unwrap();
    refused(
        &merge(&dir, &["s0", "s1"], "m", &[]),
        "not a sweep.json percussim can read",
    );
    std::fs::write(&json, text.replace("case_001_p=100e5", "../../escaped")).unwrap();
    refused(
        &merge(&dir, &["s0", "s1"], "m", &[]),
        "case 1 is not the grid's case 1",
    );
    assert!(!dir.join("escaped").exists() && !dir.parent().unwrap().join("escaped").exists());
}

/// `mpirun` as the tests run it (as root in CI, more ranks than cores), or `None` when there is
/// no MPI on this machine — which CI does not allow.
#[cfg(feature = "mpi")]
fn mpirun(ranks: usize) -> Option<Command> {
    let found = Command::new("mpirun").arg("--version").output().is_ok();
    if !found {
        assert!(
            std::env::var_os("CI").is_none(),
            "mpirun is missing: .ci/run installs openmpi-bin"
        );
        eprintln!("skipped: no mpirun on this machine");
        return None;
    }
    let mut c = Command::new("mpirun");
    c.args(["--allow-run-as-root", "--oversubscribe", "-np"])
        .arg(ranks.to_string())
        .arg(env!("CARGO_BIN_EXE_percussim"));
    Some(c)
}

/// Runs `c`, killed after two minutes (a hung MPI job must fail the test, not stall CI).
#[cfg(feature = "mpi")]
fn output_within_two_minutes(mut c: Command) -> Output {
    use std::process::Stdio;
    let mut child = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the MPI job did not end within two minutes");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

#[cfg(feature = "mpi")]
#[test]
fn mpi_sweep_on_two_and_three_ranks_gives_the_whole_sweeps_tables() {
    let dir = temp_dir("mpi");
    let (rows, md) = whole_sweep(&dir);
    for ranks in [2, 3] {
        let Some(mut job) = mpirun(ranks) else {
            return;
        };
        let out = dir.join(format!("np{ranks}"));
        job.arg("sweep")
            .args(STUDY)
            .arg("--mpi")
            .arg("--out")
            .arg(&out);
        let o = output_within_two_minutes(job);
        ok(&o, &format!("the sweep on {ranks} ranks"));
        assert_eq!(tables(&out), (rows.clone(), md.clone()), "{ranks} ranks");
        let log = String::from_utf8_lossy(&o.stderr);
        // Each case is reported as it comes back, the failed ones with their error, and the
        // ranks that ran them went on to the next.
        assert_eq!(log.matches("] case_").count(), 6, "{log}");
        assert!(
            log.contains("case_001_p=150e5_Cq=2.0: failed on rank"),
            "{log}"
        );
        assert!(log.contains("outside its range"), "{log}");
        let ran = std::fs::read_to_string(out.join("sweep.md")).unwrap();
        assert!(ran.contains(&format!("Ran as MPI: {ranks} ranks")), "{ran}");
        for r in 1..ranks {
            assert!(
                log.contains(&format!("on rank {r}")),
                "rank {r} ran cases:\n{log}"
            );
        }
    }
}

#[cfg(not(feature = "mpi"))]
#[test]
fn mpi_without_the_feature_says_how_to_get_it() {
    let o = percussim()
        .args(["sweep", "--grid", "supply.p=1e7", "--mpi"])
        .output()
        .unwrap();
    refused(&o, "this percussim was built without MPI");
    assert!(String::from_utf8_lossy(&o.stderr).contains("--features mpi"));
}
