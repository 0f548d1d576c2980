//! Importing a foreign FMU (book: fmi.md#importing-fmus): `tests/foreign/lag.c`, a first-order
//! lag in a few lines of C that shares no code with percussim, compiled here with the system's
//! `cc` and packed with its `modelDescription.xml`. Its steps match the closed form, and every
//! bad input — a missing file, a file that is not an archive, a missing or malformed
//! description, a missing binary, a wrong GUID, a call the FMU fails, a variable that does not
//! exist — is an error naming the FMU and the call or the variable.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use percussim_fmu::import::ImportedFmu;

fn foreign() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/foreign")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `lag.c` compiled into `dir/lag.so`.
fn compile_lag(dir: &Path) -> PathBuf {
    let library = dir.join("lag.so");
    let out = Command::new("cc")
        .args(["-shared", "-fPIC", "-O2", "-o"])
        .arg(&library)
        .arg(foreign().join("lag.c"))
        .arg("-lm")
        .output()
        .expect("a C compiler `cc` (CI's Rust toolchain needs one to link)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    library
}

/// An archive of `entries` (name, bytes) at `path`.
fn pack(path: &Path, entries: &[(&str, &[u8])]) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, bytes) in entries {
        zip.start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}

fn description() -> String {
    std::fs::read_to_string(foreign().join("modelDescription.xml")).unwrap()
}

/// The lag FMU with this description text.
fn lag_fmu(dir: &Path, name: &str, description: &str) -> PathBuf {
    let binary = std::fs::read(dir.join("lag.so")).unwrap();
    let fmu = dir.join(format!("{name}.fmu"));
    pack(
        &fmu,
        &[
            ("modelDescription.xml", description.as_bytes()),
            ("binaries/linux64/lag.so", &binary),
        ],
    );
    fmu
}

#[test]
fn a_foreign_fmu_steps_to_the_closed_form() {
    let dir = temp_dir("lag");
    compile_lag(&dir);
    let fmu = ImportedFmu::open(&lag_fmu(&dir, "lag", &description())).unwrap();
    let vr = |name: &str| fmu.variable(name).unwrap().value_reference;
    let (k, tau, u, y) = (vr("k"), vr("tau"), vr("u"), vr("y"));
    // Two instances in one process, with different inputs, stay apart.
    let mut a = fmu.instantiate("a", false).unwrap();
    let mut b = fmu.instantiate("b", false).unwrap();
    for (inst, input) in [(&mut a, 3.0), (&mut b, -1.0)] {
        inst.setup_experiment(0.0).unwrap();
        inst.set_real(&[k, tau], &[2.0, 0.01]).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real(&[u], &[input]).unwrap();
        inst.exit_initialization_mode().unwrap();
    }
    let h = 1e-3;
    let mut worst: f64 = 0.0;
    for n in 0..50 {
        let t = n as f64 * h;
        for (inst, input) in [(&mut a, 3.0), (&mut b, -1.0)] {
            inst.do_step(t, h).unwrap();
            let mut out = [0.0];
            inst.get_real(&[y], &mut out).unwrap();
            // tau·dy/dt = k·u − y from y = 0: y = k·u·(1 − e^(−t/tau)).
            let exact = 2.0 * input * (1.0 - (-(t + h) / 0.01).exp());
            worst = worst.max((out[0] - exact).abs() / exact.abs());
        }
    }
    assert!(
        worst < 1e-12,
        "the lag's output against the closed form: {worst:e}"
    );
    a.terminate().unwrap();
    b.terminate().unwrap();
}

#[test]
fn bad_fmus_and_failing_calls_are_errors_that_name_what_is_wrong() {
    let dir = temp_dir("bad");
    compile_lag(&dir);
    let open_err = |path: &Path| ImportedFmu::open(path).unwrap_err();

    let missing = dir.join("missing.fmu");
    let e = open_err(&missing);
    assert!(
        e.contains("missing.fmu") && e.contains("cannot open"),
        "{e}"
    );

    let not_zip = dir.join("not-zip.fmu");
    std::fs::write(&not_zip, b"not an archive").unwrap();
    let e = open_err(&not_zip);
    assert!(
        e.contains("not-zip.fmu is not an FMU (a ZIP archive)"),
        "{e}"
    );

    let no_description = dir.join("no-description.fmu");
    pack(&no_description, &[("binaries/linux64/lag.so", b"")]);
    let e = open_err(&no_description);
    assert!(
        e.contains("no-description.fmu has no modelDescription.xml"),
        "{e}"
    );

    let malformed = lag_fmu(
        &dir,
        "malformed",
        &description().replace("</ModelVariables>", ""),
    );
    let e = open_err(&malformed);
    assert!(e.contains("malformed.fmu") && e.contains("line"), "{e}");

    let no_binary = dir.join("no-binary.fmu");
    pack(
        &no_binary,
        &[
            ("modelDescription.xml", description().as_bytes()),
            ("binaries/win64/lag.dll", b"MZ"),
        ],
    );
    let e = open_err(&no_binary);
    assert!(
        e.contains("no-binary.fmu has no binary for this platform: binaries/linux64/lag.so")
            && e.contains("binaries/win64/lag.dll"),
        "{e}"
    );

    // The description's GUID is not the binary's: the FMU refuses, and says so.
    let wrong_guid = lag_fmu(
        &dir,
        "wrong-guid",
        &description().replace("{percussim-test-lag-1}", "{another}"),
    );
    let fmu = ImportedFmu::open(&wrong_guid).unwrap();
    let e = fmu.instantiate("x", false).unwrap_err();
    assert!(
        e.contains("wrong-guid.fmu (instance `x`): fmi2Instantiate failed")
            && e.contains("lag: wrong fmuType or GUID"),
        "{e}"
    );

    // A step the FMU fails: fmi2Error with its message; the steps before it stand.
    let fmu = ImportedFmu::open(&lag_fmu(&dir, "lag", &description())).unwrap();
    let vr = |name: &str| fmu.variable(name).unwrap().value_reference;
    let mut i = fmu.instantiate("failing", false).unwrap();
    i.setup_experiment(0.0).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real(&[vr("fail_after")], &[2e-3]).unwrap();
    i.exit_initialization_mode().unwrap();
    i.do_step(0.0, 1e-3).unwrap();
    i.do_step(1e-3, 1e-3).unwrap();
    let e = i.do_step(2e-3, 1e-3).unwrap_err();
    assert!(
        e.contains("lag.fmu (instance `failing`): fmi2DoStep failed, fmi2Error")
            && e.contains("lag: failing as asked (fail_after)"),
        "{e}"
    );
    let mut y = [0.0];
    i.get_real(&[vr("y")], &mut y).unwrap();
    let exact = 2.0 * (1.0 - (-2e-3_f64 / 0.01).exp());
    assert!(
        (y[0] - exact).abs() < 1e-12,
        "the output after two steps: {}",
        y[0]
    );
    // Setting an output is an error the FMU reports.
    let e = i.set_real(&[vr("y")], &[1.0]).unwrap_err();
    assert!(
        e.contains("fmi2SetReal failed") && e.contains("cannot set"),
        "{e}"
    );

    // fmi2Fatal: an error that says so, and the instance refuses every call after it (and is
    // not freed, as the standard allows no call after it).
    let mut i = fmu.instantiate("fatal", false).unwrap();
    i.setup_experiment(0.0).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real(&[vr("fail_after")], &[-1e-3]).unwrap();
    i.exit_initialization_mode().unwrap();
    i.do_step(0.0, 1e-3).unwrap();
    let e = i.do_step(1e-3, 1e-3).unwrap_err();
    assert!(
        e.contains("fmi2DoStep failed, fmi2Fatal") && e.contains("failing fatally as asked"),
        "{e}"
    );
    let e = i.get_real(&[vr("y")], &mut y).unwrap_err();
    assert!(
        e.contains("fmi2GetReal after the FMU failed fatally"),
        "{e}"
    );

    // A variable that does not exist.
    let e = fmu.variable("speed").unwrap_err();
    assert!(
        e.contains(
            "lag.fmu: the FMU has no variable `speed` (it has: k, tau, y0, fail_after, u, y)"
        ),
        "{e}"
    );
}

/// A model around the lag FMU: a constant input `u` into `fmi.cosim`, whose output is recorded.
fn lag_model(fmu: &Path, every: u32, start: &str) -> String {
    format!(
        r#"
[model]
name = "lag_import"

[simulation]
time_step_s = 1e-4
stop_time_s = 0.03
record_interval_s = 1e-4

[[component]]
name = "u"
type = "signal.constant"
parameters = {{ value = 3.0 }}

[[component]]
name = "lag"
type = "fmi.cosim"
parameters = {{ file = "{}", every = {every}, start = "{start}" }}

[network]
connections = [["u.out", "lag.u"]]

[record]
variables = ["lag.y"]
"#,
        fmu.display()
    )
}

/// Builds a model with the program's registry (the built-in components and `fmi.cosim`).
fn build(source: &str, name: &str) -> Result<percussim_core::model::BuiltModel, String> {
    let registry = percussim_fmu::import::component::builtin_registry_with_import();
    percussim_core::model::Model::parse(source, name)
        .and_then(|m| m.build(&registry))
        .map_err(|e| e.to_string())
}

#[test]
fn fmi_cosim_runs_a_foreign_fmu_in_a_model_every_step_or_every_kth() {
    let dir = temp_dir("component");
    compile_lag(&dir);
    let fmu = lag_fmu(&dir, "lag", &description());
    for every in [1, 5] {
        let mut built = build(&lag_model(&fmu, every, "k = 2, tau = 0.01"), "lag.toml").unwrap();
        built
            .simulation
            .run_until(built.stop_time_s, &mut |_| {})
            .unwrap();
        let r = &built.simulation.recorder.recording;
        let (t, y) = (
            r.column_by_name("time_s").unwrap(),
            r.column_by_name("lag.y").unwrap(),
        );
        assert_eq!(y.len(), 301);
        // The FMU steps over every·Δt from the step that starts at a multiple of it; its output
        // holds until the next call: after step n (time t = nΔt), the FMU has reached
        // ceil(n/every)·every·Δt, y = k·u·(1 − e^(−T/τ)) there.
        let mut worst: f64 = 0.0;
        for (ti, yi) in t.iter().zip(&y).skip(1) {
            let n = (ti / 1e-4).round() as u64;
            let reached = n.div_ceil(every as u64) * every as u64;
            let exact = 6.0 * (1.0 - (-(reached as f64 * 1e-4) / 0.01).exp());
            worst = worst.max((yi - exact).abs() / exact);
        }
        assert!(
            worst < 1e-12,
            "every = {every}: {worst:e} from the closed form"
        );
    }
}

#[test]
fn fmi_cosim_refuses_bad_setups_and_stops_the_run_where_the_fmu_fails() {
    let dir = temp_dir("component-bad");
    compile_lag(&dir);
    let fmu = lag_fmu(&dir, "lag", &description());
    let refused = |source: String| build(&source, "bad.toml").err().expect("refused");
    let e = refused(lag_model(&fmu, 1, "speed = 2"));
    assert!(
        e.contains("no variable `speed`") && e.contains("bad.toml"),
        "{e}"
    );
    let e = refused(lag_model(&fmu, 1, "k = fast"));
    assert!(
        e.contains("`start`: `fast` in `k = fast` is not a number"),
        "{e}"
    );
    let e = refused(lag_model(&fmu, 1, "y = 1"));
    assert!(
        e.contains("`y` has causality `output` and type Real"),
        "{e}"
    );
    let e = refused(lag_model(&dir.join("nowhere.fmu"), 1, ""));
    assert!(
        e.contains("nowhere.fmu") && e.contains("cannot open"),
        "{e}"
    );
    let e = refused(lag_model(&fmu, 1, "").replace("lag.u", "lag.v"));
    assert!(e.contains("`v`"), "{e}");
    let e = refused(lag_model(&fmu, 1, "").replace("\"fmi.cosim\"", "\"fmi.cosim_tlm\""));
    assert!(
        e.contains("lag.fmu has no TLM port") && e.contains("use fmi.cosim"),
        "{e}"
    );

    // fail_after = 2 ms: the run stops at the step that calls the failing doStep, with the
    // FMU's message, and what was recorded before stays.
    let mut built = build(&lag_model(&fmu, 1, "fail_after = 2e-3"), "lag.toml").unwrap();
    let e = built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("fmi2DoStep failed, fmi2Error")
            && e.contains("failing as asked")
            && e.contains("lag"),
        "{e}"
    );
    let r = &built.simulation.recorder.recording;
    let t = r.column_by_name("time_s").unwrap();
    assert!(
        (19..=21).contains(&t.len()) && (t[t.len() - 1] - 2e-3).abs() < 2e-4,
        "recorded up to the failure: {} rows, last {}",
        t.len(),
        t[t.len() - 1]
    );
}

#[test]
fn fmpy_finds_the_foreign_fmu_valid_and_steps_it_to_the_same_closed_form() {
    // The foreign FMU is a fair test of the importer only if it is a correct FMU: FMPy (an
    // independent importer; CI installs it) validates it and simulates it to the closed form.
    let has = Command::new("python3")
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set, and this check needs fmpy"
        );
        eprintln!("SKIPPED: python3 with fmpy is not there (CI makes it mandatory)");
        return;
    }
    let dir = temp_dir("fmpy");
    compile_lag(&dir);
    let fmu = lag_fmu(&dir, "lag", &description());
    let script = "import sys, math\n\
from fmpy import simulate_fmu\n\
from fmpy.validation import validate_fmu\n\
problems = validate_fmu(sys.argv[1])\n\
r = simulate_fmu(sys.argv[1], stop_time=0.05, output_interval=1e-3, start_values={'u': 3.0})\n\
exact = 6.0 * (1.0 - math.exp(-0.05 / 0.01))\n\
print(len(problems), abs(r['y'][-1] - exact) / exact)\n";
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(&fmu)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last: Vec<&str> = said.lines().last().unwrap().split(' ').collect();
    assert_eq!(last[0], "0", "fmpy validate found problems: {said}");
    let error: f64 = last[1].parse().unwrap();
    assert!(
        error < 1e-12,
        "FMPy's y(0.05) against the closed form: {error:e}"
    );
}
