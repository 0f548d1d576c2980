//! Plugins through the command line: `--plugin`, `[plugins] paths`, `PERCUSSIM_PLUGIN_PATH`,
//! short errors with a non-zero exit code, and a panicking plugin whose results are kept.
//!
//! The plugin crates are built on first use into `target/plugin-build` (see the helper).

#[path = "../../tests/plugins/build.rs"]
mod build;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use build::{plugin, wrong_interface_plugin, wrong_layout_plugin};

fn percussim() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percussim"));
    cmd.env_remove("PERCUSSIM_PLUGIN_PATH");
    cmd
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-plugins-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `percussim run` of `model` with the test-panicking plugin, results into `out_dir`; the run
/// must fail. Returns its stderr.
fn run_failing_with_panicking_plugin(model: &Path, out_dir: &Path) -> String {
    let out = percussim()
        .arg("run")
        .arg("--quiet")
        .arg("--no-plots")
        .arg("--plugin")
        .arg(plugin("test-panicking"))
        .arg(model)
        .arg("--out")
        .arg(out_dir)
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    eprintln!("{stderr}");
    assert!(!out.status.success(), "the run must fail");
    stderr
}

/// The time (first column) of the last row of a results CSV.
fn last_time(csv: &Path) -> f64 {
    let text = std::fs::read_to_string(csv).unwrap();
    text.lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{}: no last row with a time", csv.display()))
}

/// A model with one tabulated plugin orifice filling a volume.
const TABULATED: &str = r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 1e-3

[[component]]
name = "supply"
type = "hydraulic.pressure_source"
parameters = { p = 100e5 }

[[component]]
name = "orifice"
type = "plugin.tabulated_orifice"
parameters = { dp = [0, 1e5, 1e7], q = [0, 1e-6, 1e-5] }

[[component]]
name = "chamber"
type = "hydraulic.volume"
parameters = { V = 1e-4, p0 = 1e5 }

[network]
connections = [["supply.P1", "orifice.P1"], ["orifice.P2", "chamber.P1"]]
"#;

fn check_with_plugin(lib: &Path, verbose: bool) -> Output {
    // A folder of its own per call: the tests run in parallel, and a shared one was emptied by
    // one test while another read its model.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = temp_dir(&format!("check-{n}"));
    let model = dir.join("model.toml");
    std::fs::write(&model, TABULATED).unwrap();
    let mut cmd = percussim();
    cmd.arg("check").arg("--plugin").arg(lib).arg(&model);
    if verbose {
        cmd.arg("--verbose");
    }
    cmd.output().unwrap()
}

#[test]
fn plugin_option_makes_types_available() {
    let out = check_with_plugin(&plugin("tabulated-orifice"), false);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.contains("ok"), "{stdout}");
}

#[test]
fn wrong_interface_is_a_short_error() {
    let lib = wrong_interface_plugin();
    for verbose in [false, true] {
        let out = check_with_plugin(&lib, verbose);
        let (_, stderr) = text(&out);
        eprintln!("{stderr}");
        assert!(!out.status.success());
        assert!(
            stderr.contains("libpercussim_plugin_test_wrong_interface.so"),
            "{stderr}"
        );
        let v = percussim_core::plugin::PLUGIN_INTERFACE_VERSION;
        assert!(
            stderr.contains(&format!(
                "was built against percussim plugin interface v{}",
                v + 1
            )),
            "{stderr}"
        );
        assert!(
            stderr.contains(&format!("this program expects v{v}")),
            "{stderr}"
        );
        assert!(stderr.len() < 800, "short, no layout dump: {stderr}");
    }
}

#[test]
fn non_plugin_and_garbage_files_are_short_errors() {
    let dir = temp_dir("garbage");
    let garbage = dir.join("x.so");
    std::fs::write(&garbage, b"not a library").unwrap();
    let mut cases = vec![(garbage, "cannot load")];
    if let Some(libm) = [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/usr/lib/x86_64-linux-gnu/libm.so.6",
    ]
    .into_iter()
    .map(PathBuf::from)
    .find(|p| p.is_file())
    {
        cases.push((libm, "is not a percussim plugin"));
    }
    for (lib, expected) in cases {
        let out = check_with_plugin(&lib, false);
        let (_, stderr) = text(&out);
        eprintln!("{stderr}");
        assert!(!out.status.success());
        assert!(stderr.contains(expected), "{stderr}");
        assert!(stderr.len() < 600, "{stderr}");
    }
}

#[test]
fn panicking_plugin_stops_run_and_keeps_results() {
    let dir = temp_dir("panic");
    let model = dir.join("model.toml");
    std::fs::write(
        &model,
        r#"
[simulation]
time_step_s = 1e-5
stop_time_s = 5e-3

[[component]]
name = "bomb"
type = "plugin.panic_at"
parameters = { t_panic = 1e-3 }

[[component]]
name = "gain"
type = "signal.gain"

[network]
connections = [["bomb.out", "gain.in"]]
"#,
    )
    .unwrap();
    let out_dir = dir.join("results");
    let stderr = run_failing_with_panicking_plugin(&model, &out_dir);
    assert!(stderr.contains("`bomb`"), "{stderr}");
    assert!(stderr.contains("1.000000e-3 s"), "{stderr}");
    assert!(stderr.contains("panic in plugin"), "{stderr}");
    assert!(
        stderr.contains("libpercussim_plugin_test_panicking.so"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("RUST_BACKTRACE"),
        "no Rust panic report: {stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "failed", "{summary}");
    let last = last_time(&out_dir.join("timeseries.csv"));
    eprintln!("last row at t = {last}");
    assert!((1e-3 - 1.5e-5..1e-3).contains(&last), "last row at {last}");
}

#[test]
fn panicking_wear_law_stops_structure_run_and_keeps_results() {
    let dir = temp_dir("panic-wear");
    let model = dir.join("model.toml");
    // A block pressed onto a plate, the wear law panicking at 20 µs.
    std::fs::write(
        &model,
        r#"
[structure]
end_time_s = 1e-4
history_interval_s = 1e-6

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0
hardness_pa = 2e9

[[structure.part]]
name = "block"
material = "steel"
mesh = { kind = "block", size_m = [0.01, 0.01, 0.01], divisions = [2, 2, 2] }

[[structure.part]]
name = "plate"
material = "steel"
mesh = { kind = "block", size_m = [0.02, 0.02, 0.004], divisions = [4, 4, 1] }
offset_m = [-0.005, -0.005, -0.004]
rigid = true
rigid_fixed = true

[[structure.load]]
kind = "pressure"
segment_set = "block.zmax"
pressure_pa = 1e6

[[structure.contact]]
name = "sliding"
surface_a = "block.zmin"
surface_b = "plate.zmax"
one_way = true
wear = { law = "plugin.panic_wear", parameters = { t_panic = 2e-5 } }

[[structure.history]]
kind = "part"
name = "block"
part = "block"
"#,
    )
    .unwrap();
    let out_dir = dir.join("results");
    let stderr = run_failing_with_panicking_plugin(&model, &out_dir);
    assert!(
        stderr.contains("wear law 'plugin.panic_wear' of contact 'sliding' failed at t = 2."),
        "{stderr}"
    );
    assert!(stderr.contains("panic in plugin"), "{stderr}");
    assert!(
        stderr.contains("libpercussim_plugin_test_panicking.so"),
        "{stderr}"
    );
    assert!(stderr.contains("deliberate test panic"), "{stderr}");
    let last = last_time(&out_dir.join("structure/history.csv"));
    eprintln!("history to t = {last}");
    assert!((1.8e-5..2.05e-5).contains(&last), "last row at {last}");
    assert!(out_dir.join("structure/structure.pvd").is_file());
}

#[test]
fn model_plugins_section_and_env_path() {
    let dir = temp_dir("section");
    std::fs::create_dir_all(dir.join("libs")).unwrap();
    std::fs::copy(
        plugin("tabulated-orifice"),
        dir.join("libs/libtabulated.so"),
    )
    .unwrap();
    let model = dir.join("model.toml");
    std::fs::write(
        &model,
        format!("[plugins]\npaths = [\"libs/libtabulated.so\"]\n{TABULATED}"),
    )
    .unwrap();
    let out = percussim().arg("check").arg(&model).output().unwrap();
    let (_, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");

    // A bad entry is reported at its line and column.
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        format!("[plugins]\npaths = [\"libs/missing.so\"]\n{TABULATED}"),
    )
    .unwrap();
    let out = percussim().arg("check").arg(&bad).output().unwrap();
    let (_, stderr) = text(&out);
    eprintln!("{stderr}");
    assert!(!out.status.success());
    assert!(stderr.contains("bad.toml:2:10"), "{stderr}");
    assert!(stderr.contains("missing.so"), "{stderr}");

    // PERCUSSIM_PLUGIN_PATH: every *.so of the directories; `components` shows the origin.
    let out = percussim()
        .arg("components")
        .env(
            "PERCUSSIM_PLUGIN_PATH",
            format!("/nonexistent-is-not-skipped:{}", dir.join("libs").display()),
        )
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    assert!(
        !out.status.success(),
        "a directory that cannot be read is an error"
    );
    assert!(stderr.contains("PERCUSSIM_PLUGIN_PATH"), "{stderr}");
    let out = percussim()
        .arg("components")
        .env("PERCUSSIM_PLUGIN_PATH", dir.join("libs"))
        .output()
        .unwrap();
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("plugin.tabulated_orifice"))
        .unwrap_or_else(|| panic!("not listed:\n{stdout}"));
    assert!(
        line.contains("plugin ") && line.contains("libtabulated.so"),
        "{line}"
    );
}

#[test]
fn a_truncated_plugin_is_a_short_error_not_a_crash() {
    use std::os::unix::process::ExitStatusExt;
    let full = std::fs::read(plugin("tabulated-orifice")).unwrap();
    let dir = temp_dir("truncated");
    let model = dir.join("model.toml");
    std::fs::write(&model, TABULATED).unwrap();
    // Once: SIGBUS inside dlopen, no message.
    for kib in [4, 384, 600] {
        assert!(
            full.len() > kib * 1024,
            "the plugin is {} bytes",
            full.len()
        );
        let lib = dir.join(format!("libcut{kib}k.so"));
        std::fs::write(&lib, &full[..kib * 1024]).unwrap();
        let out = percussim()
            .arg("check")
            .arg("--plugin")
            .arg(&lib)
            .arg(&model)
            .output()
            .unwrap();
        let (_, stderr) = text(&out);
        eprintln!("{kib} KiB: {stderr}");
        assert_eq!(out.status.signal(), None, "{kib} KiB: killed by a signal");
        assert_eq!(out.status.code(), Some(1), "{kib} KiB: {stderr}");
        assert!(
            stderr.contains(&format!("cannot load `{}`", lib.display())),
            "{stderr}"
        );
        assert!(stderr.contains("truncated or damaged"), "{stderr}");
        assert!(stderr.len() < 600, "short: {stderr}");
    }
}

#[test]
fn the_same_plugin_named_twice_is_loaded_once() {
    let lib = plugin("tabulated-orifice");
    let dir = temp_dir("twice");
    let link = dir.join("liblink.so");
    std::os::unix::fs::symlink(&lib, &link).unwrap();
    let model = dir.join("model.toml");
    // Once more from the model file (through a symbolic link), and once from the command line twice.
    std::fs::write(
        &model,
        format!("[plugins]\npaths = [\"liblink.so\"]\n{TABULATED}"),
    )
    .unwrap();
    let out = percussim()
        .arg("check")
        .arg("--plugin")
        .arg(&lib)
        .arg("--plugin")
        .arg(&lib)
        .arg(&model)
        .output()
        .unwrap();
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("clashes"), "{stderr}");
    assert!(stdout.contains("ok"), "{stdout}");
}

/// A plugin from other percussim-core sources under the same interface number: the message
/// says first, in one line, what differs and in which type, and names both layout hashes;
/// `--verbose` adds abi_stable's report after it, not before.
#[test]
fn wrong_layout_is_one_line_first_and_the_report_follows_with_verbose() {
    let lib = wrong_layout_plugin();
    for verbose in [false, true] {
        let out = check_with_plugin(&lib, verbose);
        let (_, stderr) = text(&out);
        assert!(!out.status.success());
        let cause = stderr
            .find("does not match this program's plugin ABI: ")
            .unwrap_or_else(|| panic!("{stderr}"));
        let line = stderr[cause..].lines().next().unwrap();
        eprintln!(
            "verbose = {verbose}: {} lines; {line}",
            stderr.lines().count()
        );
        assert!(line.contains("FfiWearBatch"), "{line}");
        assert!(line.contains("layout hash"), "{line}");
        if verbose {
            let report = stderr
                .find("abi_stable's layout report")
                .expect("the report with --verbose");
            assert!(cause < report, "the cause comes first");
            assert!(stderr.lines().count() > 50, "the long report follows");
        } else {
            assert!(stderr.lines().count() < 12, "short: {stderr}");
            assert!(!stderr.contains("layout report:"), "{stderr}");
        }
    }
}

/// A plugin that registers no types loads with a warning.
#[test]
fn a_plugin_without_types_is_a_warning() {
    let dir = temp_dir("empty");
    let model = dir.join("model.toml");
    std::fs::write(
        &model,
        TABULATED
            .replace("plugin.tabulated_orifice", "hydraulic.turbulent_orifice")
            .replace("dp = [0, 1e5, 1e7], q = [0, 1e-6, 1e-5]", "A = 1e-6"),
    )
    .unwrap();
    let out = percussim()
        .arg("check")
        .arg("--plugin")
        .arg(plugin("test-empty"))
        .arg(&model)
        .output()
        .unwrap();
    let (stdout, stderr) = text(&out);
    eprintln!("{stderr}");
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.contains("ok"), "{stdout}");
    assert!(stderr.contains("warning: plugin `"), "{stderr}");
    assert!(stderr.contains("registers no types"), "{stderr}");
    assert!(
        stderr.contains("libpercussim_plugin_test_empty"),
        "{stderr}"
    );
    // A plugin with types: no warning.
    let out = check_with_plugin(&plugin("tabulated-orifice"), false);
    let (_, stderr) = text(&out);
    assert!(!stderr.contains("registers no types"), "{stderr}");
}

#[test]
fn a_model_with_plugin_components_exports_as_an_fmu_that_carries_its_plugins() {
    // The tabulated orifice model as an FMU: the export packs the plugin library into the
    // archive, so the FMU runs where the library is not (here: after it is deleted), and its
    // chamber pressure is percussim run's, bit for bit.
    let dir = temp_dir("fmu-export");
    std::fs::create_dir_all(dir.join("libs")).unwrap();
    std::fs::copy(
        plugin("tabulated-orifice"),
        dir.join("libs/libtabulated.so"),
    )
    .unwrap();
    let model = dir.join("tabulated.toml");
    std::fs::write(
        &model,
        format!(
            "[plugins]\npaths = [\"libs/libtabulated.so\"]\n{TABULATED}\n[fmu]\noutputs = [\"chamber.p\"]\n"
        ),
    )
    .unwrap();
    let run = dir.join("run");
    let out = percussim()
        .args(["run", "--quiet", "--no-plots", "--out"])
        .arg(&run)
        .arg(&model)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out).1);
    let fmu_path = dir.join("tabulated.fmu");
    let out = percussim()
        .args(["fmu", "export"])
        .arg(&model)
        .arg("--output")
        .arg(&fmu_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out).1);
    std::fs::remove_dir_all(dir.join("libs")).unwrap();

    let fmu = percussim_fmu::import::ImportedFmu::open(&fmu_path).unwrap();
    let p = fmu.variable("chamber.p").unwrap().value_reference;
    let mut i = fmu.instantiate("tabulated", false).unwrap();
    i.setup_experiment(0.0).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    for k in 0..10 {
        i.do_step(k as f64 * 1e-4, 1e-4).unwrap();
    }
    let mut value = [0.0];
    i.get_real(&[p], &mut value).unwrap();
    let series = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    let j = header.iter().position(|h| *h == "chamber.p").unwrap();
    let last: Vec<&str> = series.lines().last().unwrap().split(',').collect();
    assert_eq!(last[0].parse::<f64>().unwrap(), 1e-3);
    assert_eq!(
        value[0],
        last[j].parse::<f64>().unwrap(),
        "chamber.p at 1 ms"
    );
    assert!(value[0] > 1.5e5, "the chamber fills: {}", value[0]);
}
