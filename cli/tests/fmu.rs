//! FMI 2.0 and 3.0 export (issue 15): `percussim fmu export` and `percussim fmu info` through the
//! built binary, and FMPy (an independent importer, `pip install fmpy`; `.ci/run` installs it)
//! checking the exported REF-200: `fmpy validate` finds no problem, and simulating it gives the
//! numbers of `percussim run` at every communication point, bit for bit — also with a parameter
//! set; libcosim runs it too; and REF-200 cut into two TLM FMUs, joined by a Python master
//! (`tests/fmu/tlm_master.py`), reproduces the uncut model.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percussim() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percussim"));
    cmd.env_remove("PERCUSSIM_PLUGIN_PATH")
        .env_remove("PERCUSSIM_FMU_LIBRARY");
    cmd
}

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-fmu-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn ok(o: Output) -> String {
    assert!(o.status.success(), "{}{}", text(&o.stdout), text(&o.stderr));
    text(&o.stdout)
}

fn failed(o: Output) -> String {
    assert!(
        !o.status.success(),
        "expected a failure: {}",
        text(&o.stdout)
    );
    text(&o.stderr)
}

fn export(model: Option<&Path>, fmu: &Path) -> Output {
    let mut cmd = percussim();
    cmd.args(["fmu", "export"]);
    if let Some(m) = model {
        cmd.arg(m);
    }
    cmd.arg("--output").arg(fmu).output().unwrap()
}

/// `percussim fmu export MODEL --fmi FMI --output FMU`, which must succeed.
fn export_version(model: &Path, fmi: &str, fmu: &Path) {
    ok(percussim()
        .args(["fmu", "export"])
        .arg(model)
        .args(["--fmi", fmi, "--output"])
        .arg(fmu)
        .output()
        .unwrap());
}

/// `percussim run MODEL --quiet --no-plots --out OUT` with `extra` arguments, which must succeed.
fn run_into(model: &Path, out: &Path, extra: &[&str]) {
    ok(percussim()
        .arg("run")
        .arg(model)
        .args(["--quiet", "--no-plots", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap());
}

/// The column `name` of a results CSV.
fn column(series: &Path, name: &str) -> Vec<f64> {
    let mut reader = csv::Reader::from_path(series).unwrap();
    let j = reader.headers().unwrap().iter().position(|h| h == name);
    let j = j.unwrap_or_else(|| panic!("{} has no column {name}", series.display()));
    reader
        .records()
        .map(|r| r.unwrap()[j].parse().unwrap())
        .collect()
}

#[test]
fn the_exported_ref200_declares_its_interface_with_the_models_values() {
    let dir = temp_dir("info");
    let fmu = dir.join("ref200.fmu");
    // The embedded REF-200 (no model named).
    let said = ok(export(None, &fmu));
    assert!(
        said.contains("model identifier ref200, 8 variables"),
        "{said}"
    );
    let i = percussim_fmu::info::read(&fmu).unwrap();
    assert_eq!(i.fmi_version, "2.0");
    assert_eq!(i.model_name, "REF-200");
    assert_eq!(i.cosimulation.as_deref(), Some("ref200"));
    assert_eq!(
        i.binary,
        Some(("binaries/linux64/ref200.so".to_string(), true))
    );
    let source = std::fs::read_to_string(models().join("ref200.toml")).unwrap();
    assert_eq!(i.guid, percussim_fmu::guid(&source));
    let names: Vec<_> = i.variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "supply.p",
            "piston_mass.x",
            "piston_mass.v",
            "hp.p",
            "supply.q",
            "piston.p1",
            "piston.p2",
            "spool_mass.x"
        ]
    );
    let p = &i.variables[0];
    assert_eq!(
        (
            p.value_reference,
            p.causality.as_str(),
            p.variability.as_str()
        ),
        (1, "parameter", "tunable")
    );
    // The model's value (`parameters = { p = 150e5 }`) and the component's unit.
    assert_eq!(
        (p.start.parse::<f64>().unwrap(), p.unit.as_str()),
        (150e5, "Pa")
    );
    let q = &i.variables[4];
    assert_eq!(
        (q.causality.as_str(), q.unit.as_str(), q.start.as_str()),
        ("output", "m^3/s", "")
    );
    // The CLI's listing.
    let listed = ok(percussim()
        .args(["fmu", "info"])
        .arg(&fmu)
        .output()
        .unwrap());
    assert!(listed.contains("8 variables"), "{listed}");
    assert!(
        listed.contains("supply.p") && listed.contains("15000000.0"),
        "{listed}"
    );
}

/// FMPy's verdict and comparison, or `None` when python3 with `fmpy` is not there and `CI` is
/// not set (said on stderr; under `CI` that is a failure).
fn fmpy_compare(
    fmu: &Path,
    series: &Path,
    stop: &str,
    start: &[&str],
) -> Option<serde_json::Value> {
    if !python_has("fmpy", "the FMPy check") {
        return None;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmu/simulate.py");
    let o = Command::new("python3")
        .arg(script)
        .arg(fmu)
        .arg(series)
        .args([stop, "1e-5"])
        .args(start)
        .output()
        .unwrap();
    let out = ok(o);
    Some(serde_json::from_str(out.lines().last().unwrap_or("")).unwrap())
}

#[test]
fn fmpy_validates_the_fmi2_and_fmi3_fmus_and_they_reproduce_percussim_run_bit_for_bit() {
    let dir = temp_dir("fmpy");
    let fmu2 = dir.join("ref200.fmu");
    ok(export(Some(&models().join("ref200.toml")), &fmu2));
    let fmu3 = dir.join("ref200-fmi3.fmu");
    let said = ok(percussim()
        .args(["fmu", "export", "--fmi", "3", "--output"])
        .arg(&fmu3)
        .output()
        .unwrap());
    assert!(said.contains("FMI 3.0 co-simulation"), "{said}");
    let i = percussim_fmu::info::read(&fmu3).unwrap();
    assert_eq!(i.fmi_version, "3.0");
    assert_eq!(
        i.binary,
        Some(("binaries/x86_64-linux/ref200.so".to_string(), true))
    );
    assert_eq!(
        (
            i.variables[0].name.as_str(),
            i.variables[0].causality.as_str()
        ),
        ("time", "independent")
    );
    for (case, set, fmu) in [
        ("default", None, &fmu2),
        ("100 bar", Some("supply.p=100e5"), &fmu2),
        ("fmi3 100 bar", Some("supply.p=100e5"), &fmu3),
    ] {
        let out = dir.join(case);
        let mut run = percussim();
        run.arg("run")
            .arg(models().join("ref200.toml"))
            .args(["--stop-time", "0.02", "--quiet", "--no-plots", "--out"])
            .arg(&out);
        if let Some(s) = set {
            run.args(["--set", s]);
        }
        ok(run.output().unwrap());
        let start: Vec<&str> = set.into_iter().collect();
        let Some(r) = fmpy_compare(fmu, &out.join("timeseries.csv"), "0.02", &start) else {
            return;
        };
        // 0.02 s at 1e-5: 2 001 communication points, every one compared.
        assert_fmpy_reproduces(&r, 2001, 7, case);
    }
}

/// FMPy's verdict of `fmpy_compare`: no validation problem, `points` communication points
/// compared, `outputs` outputs compared at each, and every one the same number as in the run.
fn assert_fmpy_reproduces(r: &serde_json::Value, points: u64, outputs: usize, case: &str) {
    assert_eq!(
        r["problems"],
        serde_json::json!([]),
        "{case}: fmpy validate: {r}"
    );
    assert_eq!(r["points"], points, "{case}: {r}");
    let diffs = r["max_abs_diff"].as_object().unwrap();
    assert_eq!(diffs.len(), outputs, "{case}: every output compared: {r}");
    for (name, d) in diffs {
        assert_eq!(d.as_f64(), Some(0.0), "{case}: {name} differs by {d}: {r}");
    }
}

/// Whether python3 has `module`; when not, `CI` must not be set (said on stderr).
fn python_has(module: &str, check: &str) -> bool {
    let has = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set, and {check} needs python3 with `pip install {module}` (.ci/run installs it)"
        );
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: {check} (python3 with the `{module}` package is not there; CI makes it mandatory)"
        );
    }
    has
}

#[test]
fn fmus_with_inputs_tunable_parameters_and_tlm_ports_validate_in_both_versions() {
    if !python_has("fmpy", "the FMPy check") {
        return;
    }
    let dir = temp_dir("input");
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fmu/tests/models");
    for (name, variable, causality, variability, start) in [
        ("gain", "command", "input", "continuous", "1.5"),
        ("tlm_ports", "tank.p", "parameter", "tunable", "300000.0"),
        ("tlm_ports", "line_end.Zc", "input", "continuous", "0.0"),
    ] {
        for fmi in ["2", "3"] {
            let fmu = dir.join(format!("{name}{fmi}.fmu"));
            export_version(&models.join(format!("{name}.toml")), fmi, &fmu);
            let i = percussim_fmu::info::read(&fmu).unwrap();
            let v = i.variables.iter().find(|v| v.name == variable).unwrap();
            assert_eq!(
                (v.causality.as_str(), v.variability.as_str()),
                (causality, variability),
                "FMI {fmi}: {variable}"
            );
            assert_eq!(v.start.parse::<f64>(), start.parse::<f64>(), "{variable}");
            let said = ok(Command::new("python3")
                .args(["-m", "fmpy", "validate"])
                .arg(&fmu)
                .output()
                .unwrap());
            assert!(
                said.contains("No problems found"),
                "{name} FMI {fmi}: {said}"
            );
        }
    }
}

#[test]
fn libcosim_runs_the_fmi2_fmu_to_percussim_runs_numbers() {
    if !python_has("libcosimpy", "the libcosim check") {
        return;
    }
    let dir = temp_dir("libcosim");
    let fmu = dir.join("ref200.fmu");
    ok(export(Some(&models().join("ref200.toml")), &fmu));
    let out = dir.join("run");
    run_into(
        &models().join("ref200.toml"),
        &out,
        &["--stop-time", "0.02"],
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmu/libcosim.py");
    let said = ok(Command::new("python3")
        .arg(script)
        .arg(&fmu)
        .arg(out.join("timeseries.csv"))
        .arg("0.02")
        .output()
        .unwrap());
    // libcosim logs to stdout too: the result is the line of JSON.
    let line = said
        .lines()
        .find(|l| l.starts_with('{'))
        .expect("a JSON line");
    let r: serde_json::Value = serde_json::from_str(line).unwrap();
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(r["time"], 0.02, "{r}");
    let diffs = r["diff"].as_object().unwrap();
    assert_eq!(diffs.len(), 7, "{r}");
    for (name, d) in diffs {
        assert_eq!(d.as_f64(), Some(0.0), "{name} differs by {d}: {r}");
    }
}

#[test]
fn bad_models_and_bad_fmus_are_refused_with_what_is_wrong() {
    let dir = temp_dir("bad");
    let source = std::fs::read_to_string(models().join("ref200.toml")).unwrap();
    let cut = source.find("\n[fmu]").expect("ref200.toml has [fmu]");

    // No [fmu] table.
    let none = dir.join("no-fmu.toml");
    std::fs::write(&none, &source[..cut]).unwrap();
    let e = failed(export(Some(&none), &dir.join("x.fmu")));
    assert!(e.contains("no [fmu] table"), "{e}");
    assert!(!dir.join("x.fmu").exists(), "no archive is left");

    // An output that does not exist: the file, line and column, and what there is.
    let wrong = dir.join("wrong-output.toml");
    std::fs::write(
        &wrong,
        format!("{}\n[fmu]\noutputs = [\"piston_mass.y\"]\n", &source[..cut]),
    )
    .unwrap();
    let e = failed(export(Some(&wrong), &dir.join("x.fmu")));
    assert!(e.contains("wrong-output.toml:"), "{e}");
    assert!(
        e.contains("piston_mass.y") && e.contains("piston_mass.x"),
        "{e}"
    );

    // A parameter that is not one, and one listed twice.
    let p = dir.join("wrong-parameter.toml");
    std::fs::write(
        &p,
        format!(
            "{}\n[fmu]\nparameters = [\"supply.pressure\"]\n",
            &source[..cut]
        ),
    )
    .unwrap();
    let e = failed(export(Some(&p), &dir.join("x.fmu")));
    assert!(
        e.contains("has no parameter `pressure`") && e.contains("its parameters: p"),
        "{e}"
    );
    std::fs::write(
        &p,
        format!(
            "{}\n[fmu]\nparameters = [\"supply.p\", \"supply.p\"]\n",
            &source[..cut]
        ),
    )
    .unwrap();
    let e = failed(export(Some(&p), &dir.join("x.fmu")));
    assert!(e.contains("listed twice"), "{e}");

    // A structure beside a network without couplings: nothing would step it.
    let uncoupled = dir.join("uncoupled.toml");
    std::fs::write(
        &uncoupled,
        std::fs::read_to_string(models().join("bar_impact.toml")).unwrap()
            + "\n[[component]]\nname = \"k\"\ntype = \"signal.constant\"\n\n[fmu]\noutputs = [\"k.out\"]\n",
    )
    .unwrap();
    let e = failed(export(Some(&uncoupled), &dir.join("x.fmu")));
    assert!(e.contains("no [[coupling]] between them"), "{e}");
    // A thin client of a model without couplings.
    let e = failed(
        percussim()
            .args(["fmu", "export"])
            .arg(models().join("ref200.toml"))
            .args(["--remote-structure", "tcp://127.0.0.1:9", "--output"])
            .arg(dir.join("x.fmu"))
            .output()
            .unwrap(),
    );
    assert!(
        e.contains("--remote-structure: the model has no [[coupling]] tables"),
        "{e}"
    );
    let e = failed(
        percussim()
            .args(["fmu", "export", "--remote-structure", "nowhere", "--output"])
            .arg(dir.join("x.fmu"))
            .output()
            .unwrap(),
    );
    assert!(e.contains("nowhere"), "{e}");

    // An FMI version percussim does not write.
    let o = percussim()
        .args(["fmu", "export", "--fmi", "1", "--output"])
        .arg(dir.join("x.fmu"))
        .output()
        .unwrap();
    assert!(failed(o).contains("FMI version 1"));

    // A library that is not there.
    let o = percussim()
        .args(["fmu", "export", "--output"])
        .arg(dir.join("x.fmu"))
        .args(["--library", "/nonexistent/lib.so"])
        .output()
        .unwrap();
    assert!(failed(o).contains("/nonexistent/lib.so"));

    // `fmu info` on what is not an FMU, an archive without a description, a broken description,
    // and one without this platform's binary.
    let info = |f: &Path| percussim().args(["fmu", "info"]).arg(f).output().unwrap();
    let garbage = dir.join("garbage.fmu");
    std::fs::write(&garbage, b"not a zip").unwrap();
    assert!(failed(info(&garbage)).contains("is not an FMU"));
    let zip_with = |name: &str, entries: &[(&str, &str)]| {
        let path = dir.join(name);
        let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        for (n, body) in entries {
            z.start_file(*n, zip::write::SimpleFileOptions::default())
                .unwrap();
            z.write_all(body.as_bytes()).unwrap();
        }
        z.finish().unwrap();
        path
    };
    let empty = zip_with("empty.fmu", &[("resources/model.toml", "")]);
    assert!(failed(info(&empty)).contains("has no modelDescription.xml"));
    let broken = zip_with(
        "broken.fmu",
        &[(
            "modelDescription.xml",
            "<fmiModelDescription fmiVersion=\"2.0\"\n  modelName=\"m\">\n<oops a=1/>",
        )],
    );
    let e = failed(info(&broken));
    assert!(
        e.contains("broken.fmu: modelDescription.xml: at line "),
        "{e}"
    );
    let no_binary = zip_with(
        "no-binary.fmu",
        &[(
            "modelDescription.xml",
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><CoSimulation modelIdentifier="m"/></fmiModelDescription>"#,
        )],
    );
    let said = ok(info(&no_binary));
    assert!(said.contains("binaries/linux64/m.so MISSING"), "{said}");
}

/// The line joining the two halves of REF-200 in the TLM check: 10 µs of 10 mm hose, so that its
/// delay is one communication step of the master. Zc = ρ·a/A, a = √(β/ρ) (book: theory/tlm.md).
const HOSE_DELAY_S: f64 = 1e-5;
const HOSE_D_M: f64 = 10e-3;
const OIL_RHO: f64 = 870.0;
const OIL_BETA: f64 = 1.4e9;

/// REF-200 with a hose between the restrictor and a fitting before the HP node (`uncut`), and the
/// same cut in the middle of the hose into a pump half (supply, restrictor, TLM port `pump_port`)
/// and a hammer half (TLM port `hammer_port`, fitting, the rest).
fn ref200_cut_at_the_hp_line() -> (String, String, String) {
    use toml_edit::{value, Array, DocumentMut, Item, Table};
    let source = std::fs::read_to_string(models().join("ref200.toml")).unwrap();
    let wave_speed = (OIL_BETA / OIL_RHO).sqrt();
    let table = |pairs: &[(&str, Item)]| {
        let mut t = Table::new();
        for (k, v) in pairs {
            t[*k] = v.clone();
        }
        t
    };
    let component = |name: &str, kind: &str, parameters: &[(&str, f64)]| {
        let mut p = toml_edit::InlineTable::new();
        for (k, v) in parameters {
            p.insert(*k, (*v).into());
        }
        table(&[
            ("name", value(name)),
            ("type", value(kind)),
            ("parameters", value(p)),
        ])
    };
    let fitting = component(
        "fitting",
        "hydraulic.turbulent_orifice",
        &[
            ("A", 7.853982e-5),
            ("Cq", 0.65),
            ("rho", OIL_RHO),
            ("p_cr", 1e4),
        ],
    );
    let port = |name: &str| {
        let zc = OIL_RHO * wave_speed / (std::f64::consts::PI * HOSE_D_M * HOSE_D_M / 4.0);
        component(name, "hydraulic.interface_c", &[("c0", 150e5), ("Zc0", zc)])
    };
    let pairs = |list: &[(&str, &str)]| {
        let mut a = Array::new();
        for (x, y) in list {
            a.push(Array::from_iter([*x, *y]));
        }
        a
    };
    let strings = |list: &[&str]| value(Array::from_iter(list.iter().copied()));
    let components = |doc: &mut DocumentMut| {
        doc["component"]
            .as_array_of_tables_mut()
            .unwrap()
            .iter()
            .map(|t| t["name"].as_str().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    let connections = |doc: &DocumentMut| -> Vec<(String, String)> {
        doc["network"]["connections"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                let c = c.as_array().unwrap();
                let s = |i: usize| c.get(i).unwrap().as_str().unwrap().to_string();
                (s(0), s(1))
            })
            .collect()
    };
    let set_connections = |doc: &mut DocumentMut, list: Vec<(String, String)>| {
        let list: Vec<(&str, &str)> = list.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
        doc["network"]["connections"] = value(pairs(&list));
    };
    let hp_feed = ("restrictor.P2".to_string(), "hp.P1".to_string());

    // The uncut model: restrictor → hose → fitting → HP.
    let mut uncut: DocumentMut = source.parse().unwrap();
    assert!(components(&mut uncut).contains(&"restrictor".to_string()));
    let tables = uncut["component"].as_array_of_tables_mut().unwrap();
    tables.push(component(
        "hose",
        "hydraulic.line",
        &[
            ("L", wave_speed * HOSE_DELAY_S),
            ("d", HOSE_D_M),
            ("beta", OIL_BETA),
            ("rho", OIL_RHO),
            ("p0", 150e5),
        ],
    ));
    tables.push(fitting.clone());
    let mut list = connections(&uncut);
    let at = list
        .iter()
        .position(|c| *c == hp_feed)
        .expect("restrictor → HP");
    list.splice(
        at..=at,
        [
            ("restrictor.P2", "hose.P1"),
            ("hose.P2", "fitting.P1"),
            ("fitting.P2", "hp.P1"),
        ]
        .map(|(a, b)| (a.to_string(), b.to_string())),
    );
    set_connections(&mut uncut, list.clone());
    uncut.remove("fmu");

    // The hammer half: everything but the supply and the restrictor, the hose's end as a TLM port.
    let mut hammer: DocumentMut = uncut.to_string().parse().unwrap();
    let pump_side = ["supply", "restrictor", "hose"];
    hammer["component"]
        .as_array_of_tables_mut()
        .unwrap()
        .retain(|t| !pump_side.contains(&t["name"].as_str().unwrap()));
    hammer["component"]
        .as_array_of_tables_mut()
        .unwrap()
        .push(port("hammer_port"));
    let on_pump_side = |(a, b): &(String, String)| {
        [a, b]
            .iter()
            .any(|e| pump_side.iter().any(|c| e.starts_with(&format!("{c}."))))
    };
    let mut list: Vec<_> = list.into_iter().filter(|c| !on_pump_side(c)).collect();
    list.insert(0, ("hammer_port.P1".into(), "fitting.P1".into()));
    set_connections(&mut hammer, list);
    hammer.remove("analysis");
    hammer["record"]["variables"] = strings(&["piston_mass.x", "piston_mass.v", "hp.p"]);
    hammer["fmu"] = Item::Table(table(&[
        (
            "outputs",
            strings(&["piston_mass.x", "piston_mass.v", "hp.p"]),
        ),
        ("tlm", strings(&["hammer_port"])),
    ]));
    hammer["model"]["name"] = value("REF-200 hammer half");

    // The pump half: the supply and the restrictor, the hose's other end as a TLM port.
    let mut pump: DocumentMut = uncut.to_string().parse().unwrap();
    pump["component"]
        .as_array_of_tables_mut()
        .unwrap()
        .retain(|t| ["supply", "restrictor"].contains(&t["name"].as_str().unwrap()));
    pump["component"]
        .as_array_of_tables_mut()
        .unwrap()
        .push(port("pump_port"));
    set_connections(
        &mut pump,
        vec![
            ("supply.P1".into(), "restrictor.P1".into()),
            ("restrictor.P2".into(), "pump_port.P1".into()),
        ],
    );
    pump.remove("analysis");
    pump["record"]["variables"] = strings(&["supply.q"]);
    pump["fmu"] = Item::Table(table(&[
        ("outputs", strings(&["supply.q"])),
        ("tlm", strings(&["pump_port"])),
    ]));
    pump["model"]["name"] = value("REF-200 pump half");
    (uncut.to_string(), pump.to_string(), hammer.to_string())
}

#[test]
fn two_tlm_fmus_joined_by_a_python_master_reproduce_the_uncut_ref200() {
    let dir = temp_dir("tlm");
    let (uncut, pump, hammer) = ref200_cut_at_the_hp_line();
    for (name, text) in [("uncut", &uncut), ("pump", &pump), ("hammer", &hammer)] {
        std::fs::write(dir.join(format!("{name}.toml")), text).unwrap();
    }
    let out = dir.join("uncut");
    run_into(&dir.join("uncut.toml"), &out, &[]);
    for half in ["pump", "hammer"] {
        ok(export(
            Some(&dir.join(format!("{half}.toml"))),
            &dir.join(format!("{half}.fmu")),
        ));
    }
    if !python_has("fmpy", "the TLM master") {
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmu/tlm_master.py");
    let said = ok(Command::new("python3")
        .arg(script)
        .arg(dir.join("pump.fmu"))
        .arg(dir.join("hammer.fmu"))
        .arg(out.join("timeseries.csv"))
        .args(["0.4", &format!("{HOSE_DELAY_S:e}")])
        .output()
        .unwrap());
    let r: serde_json::Value = serde_json::from_str(said.trim()).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let number = |v: &serde_json::Value, key: &str| v[key].as_f64().unwrap_or(f64::NAN);
    let relative = |a: f64, b: f64| (a - b).abs() / b.abs();
    // The script's impact finder, on the uncut model's recorded series, agrees with percussim's
    // analysis (which sees every step): the same impacts, frequency and energy to 0.1 %.
    let uncut = &r["uncut"];
    assert!(number(&summary, "n_impacts") >= 5.0, "{summary}");
    assert_eq!(uncut["n_impacts"], summary["n_impacts"], "{r}");
    for key in ["impact_frequency_Hz", "impact_energy_J"] {
        let e = relative(number(uncut, key), number(&summary, key));
        assert!(e < 1e-3, "{key}: the script's {uncut} against {summary}");
    }
    // The two FMUs joined by the master: the uncut model's impacts within 0.5 % (issue 15).
    let master = &r["master"];
    assert_eq!(master["n_impacts"], uncut["n_impacts"], "{r}");
    for key in ["impact_frequency_Hz", "impact_energy_J"] {
        let e = relative(number(master, key), number(uncut, key));
        assert!(
            e < 5e-3,
            "{key}: the master's {master} against the uncut {uncut}"
        );
        let _ = writeln!(
            std::io::stderr(),
            "TLM master {key}: {e:.2e} relative to uncut"
        );
    }
}

#[test]
fn an_exported_fmu_imported_again_steps_as_its_model() {
    // The importer (percussim_fmu::import) on percussim's own export: the gain model's output
    // follows the input set between steps, out = 2·command, in two instances at once; and the
    // tlm_ports model's orifice answers in closed form through the imported FMU.
    let dir = temp_dir("import");
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fmu/tests/models");
    let fmu_path = dir.join("gain.fmu");
    ok(export(Some(&models.join("gain.toml")), &fmu_path));
    let fmu = percussim_fmu::import::ImportedFmu::open(&fmu_path).unwrap();
    let (command, out) = (
        fmu.variable("command").unwrap().value_reference,
        fmu.variable("gain.out").unwrap().value_reference,
    );
    let mut instances: Vec<_> = ["a", "b"]
        .iter()
        .map(|n| {
            let mut i = fmu.instantiate(n, false).unwrap();
            i.setup_experiment(0.0).unwrap();
            i.enter_initialization_mode().unwrap();
            i.exit_initialization_mode().unwrap();
            i
        })
        .collect();
    for (n, value) in [4.0, -2.5, 0.25].into_iter().enumerate() {
        for (k, i) in instances.iter_mut().enumerate() {
            let input = value + k as f64;
            i.set_real(&[command], &[input]).unwrap();
            i.do_step(n as f64 * 1e-3, 1e-3).unwrap();
            let mut y = [0.0];
            i.get_real(&[out], &mut y).unwrap();
            assert_eq!(y[0], 2.0 * input, "instance {k}, step {n}");
        }
    }
    // A step that is not a whole number of the model's steps: percussim's FMU refuses it, and
    // the importer's error carries the FMU's message.
    let e = instances[0].do_step(3e-3, 0.5e-3).unwrap_err();
    assert!(
        e.contains("fmi2DoStep failed, fmi2Error") && e.contains("fmi2DoStep"),
        "{e}"
    );
    for i in &mut instances {
        let _ = i.terminate();
    }
}

/// A sine through a low-pass filter, natively or with the filter as an exported FMU.
const FILTER_NATIVE: &str = r#"
[model]
name = "filter_native"
[simulation]
time_step_s = 1e-4
stop_time_s = 0.2
[[component]]
name = "wave"
type = "signal.sine"
parameters = { amplitude = 2.0, frequency = 25.0, offset = 0.5 }
[[component]]
name = "filter"
type = "signal.low_pass"
parameters = { f_c = 40.0 }
[network]
connections = [["wave.out", "filter.in"]]
[record]
variables = ["filter.out"]
"#;

#[test]
fn an_exported_fmu_imported_into_another_model_reproduces_the_native_result_in_both_versions() {
    let dir = temp_dir("reimport");
    // The filter alone, exported: its input `u` drives the low-pass.
    let inner = r#"
[model]
name = "filter"
[simulation]
time_step_s = 1e-4
stop_time_s = 0.2
[[component]]
name = "u"
type = "signal.input"
[[component]]
name = "filter"
type = "signal.low_pass"
parameters = { f_c = 40.0 }
[network]
connections = [["u.out", "filter.in"]]
[fmu]
inputs = ["u"]
outputs = ["filter.out"]
"#;
    std::fs::write(dir.join("filter.toml"), inner).unwrap();
    ok(export(
        Some(&dir.join("filter.toml")),
        &dir.join("filter.fmu"),
    ));
    export_version(&dir.join("filter.toml"), "3", &dir.join("filter3.fmu"));
    // The outer model names the FMU relative to its own folder.
    let outer = FILTER_NATIVE
        .replace("name = \"filter_native\"", "name = \"filter_imported\"")
        .replace(
            "type = \"signal.low_pass\"\nparameters = { f_c = 40.0 }",
            "type = \"fmi.cosim\"\nparameters = { file = \"filter.fmu\" }",
        )
        .replace("filter.in", "filter.u")
        .replace("\"filter.out\"", "\"filter.filter_out\"");
    std::fs::write(dir.join("native.toml"), FILTER_NATIVE).unwrap();
    std::fs::write(dir.join("imported.toml"), &outer).unwrap();
    std::fs::write(
        dir.join("imported3.toml"),
        outer.replace("filter.fmu", "filter3.fmu"),
    )
    .unwrap();
    let mut series = Vec::new();
    for (name, column) in [
        ("native", "filter.out"),
        ("imported", "filter.filter_out"),
        ("imported3", "filter.filter_out"),
    ] {
        let out = dir.join(format!("{name}-run"));
        run_into(&dir.join(format!("{name}.toml")), &out, &[]);
        series.push(self::column(&out.join("timeseries.csv"), column));
    }
    assert_eq!(series[0].len(), 2001);
    assert_eq!(
        series[0], series[1],
        "the imported filter against the native one"
    );
    assert_eq!(
        series[0], series[2],
        "the imported FMI 3.0 filter against the native one"
    );
    assert!(series[0].iter().any(|v| v.abs() > 1.0), "the filter moves");
    // An FMI 3.0 call the FMU fails names the FMI 3.0 call and carries the FMU's message.
    let fmu = percussim_fmu::import::ImportedFmu::open(&dir.join("filter3.fmu")).unwrap();
    let mut i = fmu.instantiate("three", false).unwrap();
    i.setup_experiment(0.0).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    let e = i.do_step(0.0, 0.5e-4).unwrap_err();
    assert!(
        e.contains("(instance `three`): fmi3DoStep failed, fmi3Error: error")
            && e.contains("is not a whole number of the model's steps"),
        "{e}"
    );
}

#[test]
fn an_imported_tlm_fmu_is_the_q_side_of_its_node_as_the_native_components_are() {
    // REF-200 with the hose (as the TLM master test builds it), and the same with its supply and
    // restrictor replaced by the exported pump half under fmi.cosim_tlm at the hose's end: the
    // FMU takes the hose's c and Zc each step and answers p and q, as the restrictor did.
    use toml_edit::{value, Array, DocumentMut};
    let dir = temp_dir("tlm-import");
    let (uncut, pump, _) = ref200_cut_at_the_hp_line();
    std::fs::write(dir.join("uncut.toml"), &uncut).unwrap();
    std::fs::write(dir.join("pump.toml"), &pump).unwrap();
    ok(export(Some(&dir.join("pump.toml")), &dir.join("pump.fmu")));
    let mut doc: DocumentMut = uncut.parse().unwrap();
    let pump_side = ["supply", "restrictor"];
    let tables = doc["component"].as_array_of_tables_mut().unwrap();
    tables.retain(|t| !pump_side.contains(&t["name"].as_str().unwrap()));
    let mut fmu = toml_edit::Table::new();
    fmu["name"] = value("pump");
    fmu["type"] = value("fmi.cosim_tlm");
    let mut parameters = toml_edit::InlineTable::new();
    parameters.insert("file", "pump.fmu".into());
    fmu["parameters"] = value(parameters);
    tables.push(fmu);
    let mut connections = Array::new();
    connections.push(Array::from_iter(["pump.pump_port", "hose.P1"]));
    for c in doc["network"]["connections"].as_array().unwrap() {
        let ends: Vec<&str> = c
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e.as_str().unwrap())
            .collect();
        if !ends
            .iter()
            .any(|e| pump_side.iter().any(|p| e.starts_with(&format!("{p}."))))
        {
            connections.push(Array::from_iter(ends));
        }
    }
    doc["network"]["connections"] = value(connections);
    doc.remove("analysis");
    let kept = [
        "piston_mass.x",
        "piston_mass.v",
        "hp.p",
        "piston.p1",
        "spool_mass.x",
    ];
    doc["record"]["variables"] = value(Array::from_iter(kept));
    std::fs::write(dir.join("imported.toml"), doc.to_string()).unwrap();
    let series = ["uncut", "imported"].map(|name| {
        let out = dir.join(format!("{name}-run"));
        run_into(
            &dir.join(format!("{name}.toml")),
            &out,
            &["--stop-time", "0.1"],
        );
        out.join("timeseries.csv")
    });
    for name in kept {
        let (native, imported) = (column(&series[0], name), column(&series[1], name));
        assert_eq!(native.len(), 10_001, "{name}");
        assert_eq!(
            native, imported,
            "{name}: the imported pump against the native one"
        );
    }
    let x = column(&series[0], "piston_mass.x");
    assert!(x.iter().any(|&v| v > 0.02), "the piston moves");
}

/// One hexahedron, 0.01 m on a side, in Gmsh MSH 4.1 ASCII.
const ONE_HEX_MSH: &str = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 1\n\
1 0 0 0 0.01 0.01 0.01 0 0\n$EndEntities\n$Nodes\n1 8 1 8\n3 1 0 8\n1\n2\n3\n4\n5\n6\n7\n8\n\
0 0 0\n0.01 0 0\n0.01 0.01 0\n0 0.01 0\n0 0 0.01\n0.01 0 0.01\n0.01 0.01 0.01\n0 0.01 0.01\n\
$EndNodes\n$Elements\n1 1 1 1\n3 1 5 1\n1 1 2 3 4 5 6 7 8\n$EndElements\n";

#[test]
fn a_coupled_structure_exports_as_an_fmu_with_a_tlm_port_that_fmpy_validates_and_reproduces() {
    // models/oil_column.toml (a rigid FE piston on an oil column, cavity coupling) with its plug
    // replaced by a TLM port behind an inlet orifice: the FE piston as a component with a
    // hydraulic port. In both FMI versions, FMPy validates it and, with the port's start values
    // (100 bar, no impedance), reproduces `percussim run` at every point, bit for bit.
    let dir = temp_dir("coupled");
    let source = std::fs::read_to_string(models().join("oil_column.toml")).unwrap();
    let plug = "name = \"plug\"\ntype = \"hydraulic.flow_source\"\nparameters = { q = 0.0 }";
    assert!(source.contains(plug));
    let model = source
        .replace(
            plug,
            "name = \"port\"\ntype = \"hydraulic.interface_c\"\nparameters = { c0 = 10e6 }\n\n\
             [[component]]\nname = \"inlet\"\ntype = \"hydraulic.laminar_orifice\"\n\
             parameters = { Kc = 1e-12 }",
        )
        .replace(
            "connections = [[\"plug.P1\", \"column.P1\"]]",
            "connections = [[\"port.P1\", \"inlet.P1\"], [\"inlet.P2\", \"column.P1\"]]",
        )
        .replace("stop_time_s = 10e-3", "stop_time_s = 2e-3")
        .replace("record_interval_s = 1e-6", "record_interval_s = 1e-5")
        + "\n[fmu]\noutputs = [\"column.p\", \"column.V\", \"x_piston.value\"]\ntlm = [\"port\"]\n"
        // A fixed block from a Gmsh file beside the model, away from the column: the FMU must
        // carry the file to build the structure.
        + "\n[[structure.part]]\nname = \"block\"\nmaterial = \"steel\"\n\
           mesh = { kind = \"gmsh\", file = \"meshes/block.msh\" }\n\
           offset_m = [1.0, 0.0, 0.0]\nrigid = true\nrigid_fixed = true\n";
    let path = dir.join("oil_column_port.toml");
    std::fs::write(&path, &model).unwrap();
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(dir.join("meshes/block.msh"), ONE_HEX_MSH).unwrap();
    let out = dir.join("run");
    run_into(&path, &out, &[]);
    // A mesh file outside the model's folder cannot be carried.
    let outside = dir.join("outside.toml");
    std::fs::write(&outside, model.replace("meshes/block.msh", "../block.msh")).unwrap();
    let e = failed(export(Some(&outside), &dir.join("outside.fmu")));
    assert!(
        e.contains("`../block.msh` is not inside the model file's folder"),
        "{e}"
    );
    for fmi in ["2", "3"] {
        let fmu = dir.join(format!("oil_column{fmi}.fmu"));
        export_version(&path, fmi, &fmu);
        let Some(r) = fmpy_compare(&fmu, &out.join("timeseries.csv"), "2e-3", &[]) else {
            return;
        };
        assert_fmpy_reproduces(&r, 201, 3, &format!("FMI {fmi}"));
    }

    // The thin client: the FMU exported with --remote-structure couples to a `percussim serve`
    // of the same model, which runs the structure; the numbers are the same.
    use std::io::BufRead;
    let mut server = percussim()
        .arg("serve")
        .arg(&path)
        .args([
            "--listen",
            "tcp://127.0.0.1:0",
            "--once",
            "--quiet",
            "--out",
        ])
        .arg(dir.join("server"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(server.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .trim()
        .rsplit_once("listening on ")
        .map(|(_, a)| a.to_string())
        .unwrap_or_else(|| panic!("the server did not start: {line}"));
    let fmu = dir.join("oil_column_remote.fmu");
    ok(percussim()
        .args(["fmu", "export"])
        .arg(&path)
        .args(["--remote-structure", &address, "--output"])
        .arg(&fmu)
        .output()
        .unwrap());
    let r = fmpy_compare(&fmu, &out.join("timeseries.csv"), "2e-3", &[]);
    let served = server.wait_with_output().unwrap();
    let r = r.expect("fmpy is there: it was above");
    assert!(
        served.status.success(),
        "the server: {}",
        text(&served.stderr)
    );
    assert_fmpy_reproduces(&r, 201, 3, "the thin client");
    // Nobody at the address any more: the FMU cannot initialise, and says where it looked.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmu/simulate.py");
    let o = Command::new("python3")
        .arg(script)
        .arg(&fmu)
        .arg(out.join("timeseries.csv"))
        .args(["2e-3", "1e-5"])
        .output()
        .unwrap();
    let said = format!("{}{}", text(&o.stdout), text(&o.stderr));
    assert!(
        !o.status.success() && said.contains(&format!("the structure server at {address}")),
        "a thin client without its server: {said}"
    );
}

#[test]
fn an_fmus_tlm_port_can_be_a_mechanical_coupling_of_the_structure() {
    // fmu/tests/models/rod_coupled.toml: a rigid FE rod (2 kg) whose mechanical coupling binds
    // the model's TLM port itself, so the FE part is the Q side of the FMU's port. Behind c0 = 50 N
    // and Zc0 = 20 N s/m it answers in closed form (within one network step of lag),
    // m dv/dt = −(c + Zc·v) from rest:
    // v = −(c/Zc)(1 − e^(−t/τ)), x = −(c/Zc)(t − τ(1 − e^(−t/τ))), τ = m/Zc = 0.1 s, F = c + Zc·v.
    let dir = temp_dir("rod");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fmu/tests/models/rod_coupled.toml");
    let out = dir.join("run");
    run_into(&model, &out, &[]);
    let series = out.join("timeseries.csv");
    let [time, f, v, x] = ["time_s", "rod_end.P1.f", "rod_end.P1.v", "rod_end.P1.x"]
        .map(|name| column(&series, name));
    let (c, zc, tau) = (50.0, 20.0, 0.1);
    let mut rows = 0;
    // From the first recorded step on (at t = 0 both are at rest).
    for k in 1..time.len() {
        let t = time[k];
        let v_exact = -(c / zc) * (1.0 - (-t / tau).exp());
        let x_exact = -(c / zc) * (t - tau * (1.0 - (-t / tau).exp()));
        // The coupling's exchange is explicit: the rod answers up to one network step (Δt =
        // 1e-5 s) behind the closed form, so the error is at most |dv/dt|·Δt (|v|·Δt for x).
        let dv_dt = (c / zc) / tau * (-t / tau).exp();
        assert!(
            (v[k] - v_exact).abs() < dv_dt * 1e-5,
            "v at {t}: {} against {v_exact}",
            v[k]
        );
        assert!(
            (x[k] - x_exact).abs() < v_exact.abs() * 1e-5,
            "x at {t}: {} against {x_exact}",
            x[k]
        );
        assert!((f[k] - (c + zc * v[k])).abs() < 1e-9, "F = c + Zc·v at {t}");
        rows += 1;
    }
    assert_eq!(rows, 200);
    for fmi in ["2", "3"] {
        let fmu = dir.join(format!("rod{fmi}.fmu"));
        export_version(&model, fmi, &fmu);
        let i = percussim_fmu::info::read(&fmu).unwrap();
        let names: Vec<_> = i.variables.iter().map(|v| v.name.as_str()).collect();
        for port_variable in [
            "rod_end.c",
            "rod_end.Zc",
            "rod_end.f",
            "rod_end.v",
            "rod_end.x",
        ] {
            assert!(names.contains(&port_variable), "FMI {fmi}: {names:?}");
        }
        let Some(r) = fmpy_compare(&fmu, &out.join("timeseries.csv"), "0.2", &[]) else {
            return;
        };
        assert_fmpy_reproduces(&r, 201, 2, &format!("FMI {fmi}"));
    }
}
