//! The FMI 2.0 entry points called as an importer calls them, in process: an instance of the
//! REF-200 steps as `percussim run` does, bit for bit; parameters set before initialisation take
//! effect; two instances are independent; and every misuse — a wrong GUID, a missing model, a
//! step that is not a whole number of model steps or does not start where the model is, an
//! unknown value reference, setting an output — is `fmi2Error` with a message through the
//! logger that names the call.

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use percussim_fmu::fmi2::*;

/// Messages the logger got, in order.
static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// The logger, as a non-variadic function: on x86-64 and AArch64 Linux a variadic call of
/// `(env, name, status, category, "%s", text)` passes `text` where this function reads it.
unsafe extern "C" fn logger(
    _env: *mut c_void,
    _name: *const c_char,
    status: fmi2Status,
    _category: *const c_char,
    format: *const c_char,
    text: *const c_char,
) {
    // SAFETY: the FMU logs with the format "%s" and one C string.
    let (format, text) = unsafe { (CStr::from_ptr(format), CStr::from_ptr(text)) };
    assert_eq!(format.to_str().unwrap(), "%s");
    LOG.lock()
        .unwrap()
        .push(format!("{status}: {}", text.to_string_lossy()));
}

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see `logger`.
        logger: Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    fmi2Status,
                    *const c_char,
                    *const c_char,
                    *const c_char,
                ),
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    fmi2Status,
                    *const c_char,
                    *const c_char,
                    ...
                ),
            >(logger)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

fn model_source() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ref200.toml"))
        .unwrap()
}

/// A resources folder holding `source` as model.toml; its `file:` URI.
fn resources(name: &str, source: &str) -> (PathBuf, CString) {
    let dir = std::env::temp_dir().join(format!(
        "percussim-fmi2-{}-{name}/resources",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("model.toml"), source).unwrap();
    let uri = CString::new(format!("file://{}", dir.display())).unwrap();
    (dir, uri)
}

fn instantiate(guid: &str, uri: &CString, cb: &fmi2CallbackFunctions) -> fmi2Component {
    let (name, guid) = (c"test".to_owned(), CString::new(guid).unwrap());
    // SAFETY: valid C strings and callbacks that outlive the instance.
    unsafe { fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), cb, 0, 0) }
}

fn logged_since(n: usize) -> String {
    LOG.lock().unwrap()[n..].join("\n")
}

fn log_len() -> usize {
    LOG.lock().unwrap().len()
}

fn get(c: fmi2Component, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi2GetReal(c, [vr].as_ptr(), 1, v.as_mut_ptr()) },
        OK
    );
    v[0]
}

fn start(c: fmi2Component) {
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
}

/// The model run in process for `steps` network steps (with `set` applied): piston_mass.x and
/// hp.p at the end.
fn reference(set: Option<&str>, steps: u64) -> (f64, f64) {
    let mut model = percussim_core::model::Model::parse(model_source(), "ref200.toml").unwrap();
    if let Some(s) = set {
        model.set_parameter(s).unwrap();
    }
    let mut built = model
        .build(&percussim_components::builtin_registry())
        .unwrap();
    for _ in 0..steps {
        built.simulation.step().unwrap();
    }
    let net = &built.simulation.network;
    let read = |n: &str| {
        let p = percussim_core::network::recorder::resolve_probe(net, n).unwrap();
        percussim_core::network::recorder::read_probe(net, &p)
    };
    (read("piston_mass.x"), read("hp.p"))
}

#[test]
fn an_instance_steps_as_the_model_does_and_takes_its_parameters() {
    let source = model_source();
    let guid = percussim_fmu::guid(&source);
    let (_dir, uri) = resources("steps", &source);
    let cb = callbacks();
    let a = instantiate(&guid, &uri, &cb);
    let b = instantiate(&guid, &uri, &cb);
    assert!(!a.is_null() && !b.is_null(), "{}", logged_since(0));
    // Value references: 1 supply.p, 2 piston_mass.x, 4 hp.p.
    assert_eq!(get(a, 1), 150e5);
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi2SetReal(b, [1].as_ptr(), 1, [100e5].as_ptr()) },
        OK
    );
    start(a);
    start(b);
    // 2 000 steps of 1 µs as 20 communication steps of 100 µs (a), 4 of 500 µs (b).
    for k in 0..20 {
        assert_eq!(
            fmi2DoStep(a, k as f64 * 1e-4, 1e-4, 1),
            OK,
            "{}",
            logged_since(0)
        );
    }
    for k in 0..4 {
        assert_eq!(
            fmi2DoStep(b, k as f64 * 5e-4, 5e-4, 1),
            OK,
            "{}",
            logged_since(0)
        );
    }
    let (x, p) = reference(None, 2000);
    assert_eq!((get(a, 2), get(a, 4)), (x, p));
    let (x, p) = reference(Some("supply.p=100e5"), 2000);
    assert_eq!((get(b, 2), get(b, 4)), (x, p));
    assert_ne!(get(a, 4), get(b, 4), "the instances are independent");
    // Reset: the parameter is back at its start value, and the model runs again from 0.
    assert_eq!(fmi2Reset(b), OK);
    assert_eq!(get(b, 1), 150e5);
    start(b);
    assert_eq!(fmi2DoStep(b, 0.0, 2e-3, 1), OK);
    assert_eq!(get(b, 4), get(a, 4));
    for c in [a, b] {
        assert_eq!(fmi2Terminate(c), OK);
        // SAFETY: freed once.
        unsafe { fmi2FreeInstance(c) };
    }
}

#[test]
fn misuse_is_an_error_that_names_the_call() {
    let source = model_source();
    let (_dir, uri) = resources("misuse", &source);
    let cb = callbacks();

    let n = log_len();
    assert!(instantiate("{not-this-one}", &uri, &cb).is_null());
    let said = logged_since(n);
    assert!(
        said.contains("fmi2Instantiate") && said.contains("instantiation token"),
        "{said}"
    );

    let n = log_len();
    let (_d, missing) = resources("missing", "");
    std::fs::remove_file(_d.join("model.toml")).unwrap();
    assert!(instantiate(&percussim_fmu::guid(""), &missing, &cb).is_null());
    assert!(
        logged_since(n).contains("cannot read the FMU's model"),
        "{}",
        logged_since(n)
    );

    let c = instantiate(&percussim_fmu::guid(&source), &uri, &cb);
    assert!(!c.is_null());
    let n = log_len();
    // Stepping before initialisation.
    assert_eq!(fmi2DoStep(c, 0.0, 1e-6, 1), ERROR);
    assert!(logged_since(n).contains("fmi2DoStep: called in phase Instantiated"));
    start(c);
    let n = log_len();
    // Not a whole number of steps of 1 µs; not from where the model is.
    assert_eq!(fmi2DoStep(c, 0.0, 1.5e-6, 1), ERROR);
    assert!(
        logged_since(n).contains("not a whole number"),
        "{}",
        logged_since(n)
    );
    assert_eq!(fmi2Reset(c), OK);
    start(c);
    let n = log_len();
    assert_eq!(fmi2DoStep(c, 1e-3, 1e-6, 1), ERROR);
    assert!(
        logged_since(n).contains("the model is at t = 0"),
        "{}",
        logged_since(n)
    );
    assert_eq!(fmi2Reset(c), OK);
    start(c);
    let n = log_len();
    let mut v = [0.0];
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi2GetReal(c, [99].as_ptr(), 1, v.as_mut_ptr()) },
        ERROR
    );
    assert!(
        logged_since(n).contains("fmi2GetReal: no variable with value reference 99"),
        "{}",
        logged_since(n)
    );
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi2SetReal(c, [2].as_ptr(), 1, [1.0].as_ptr()) },
        ERROR
    );
    assert!(logged_since(n).contains("piston_mass.x is an output"));
    // supply.p is tunable, within its range [0, 1e10] Pa.
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi2SetReal(c, [1].as_ptr(), 1, [-1.0].as_ptr()) },
        ERROR
    );
    assert!(
        logged_since(n)
            .contains("tunable parameter supply.p = -1: outside its range [0, 10000000000]"),
        "{}",
        logged_since(n)
    );
    assert_eq!(fmi2GetFMUstate(c, std::ptr::null_mut()), ERROR);
    assert!(logged_since(n).contains("fmi2GetFMUstate: not supported"));
    // A null handle.
    assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-6, 1), ERROR);
    // SAFETY: freed once.
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn an_input_set_between_steps_drives_the_model() {
    let source = include_str!("models/gain.toml");
    let (_dir, uri) = resources("input", source);
    let cb = callbacks();
    let c = instantiate(&percussim_fmu::guid(source), &uri, &cb);
    assert!(!c.is_null(), "{}", logged_since(0));
    // 1 command (input, value0 = 1.5), 2 gain.out.
    assert_eq!(get(c, 1), 1.5);
    start(c);
    assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), OK);
    assert_eq!(get(c, 2), 3.0);
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi2SetReal(c, [1].as_ptr(), 1, [4.0].as_ptr()) },
        OK
    );
    assert_eq!(fmi2DoStep(c, 1e-3, 2e-3, 1), OK);
    assert_eq!((get(c, 1), get(c, 2)), (4.0, 8.0));
    let n = log_len();
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi2SetReal(c, [1].as_ptr(), 1, [f64::NAN].as_ptr()) },
        ERROR
    );
    assert!(logged_since(n).contains("not a finite number"));
    // SAFETY: freed once.
    unsafe { fmi2FreeInstance(c) };

    // An input that is not a signal.input.
    let model = percussim_core::model::Model::parse(
        source.replace("inputs = [\"command\"]", "inputs = [\"gain\"]"),
        "gain.toml",
    )
    .unwrap();
    let Err(e) = model.build_fmu(&percussim_components::builtin_registry()) else {
        panic!("an input that is not a signal.input is refused");
    };
    let e = e.to_string();
    assert!(
        e.contains("`gain` is a signal.gain, not a signal.input") && e.contains("command"),
        "{e}"
    );
}

fn set(c: fmi2Component, vr: u32, value: f64) -> fmi2Status {
    // SAFETY: one reference, one value.
    unsafe { fmi2SetReal(c, [vr].as_ptr(), 1, [value].as_ptr()) }
}

/// Relative difference.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn tlm_ports_answer_in_closed_form_and_tunable_parameters_change_between_steps() {
    let source = include_str!("models/tlm_ports.toml");
    let (_dir, uri) = resources("tlm", source);
    let cb = callbacks();
    let c = instantiate(&percussim_fmu::guid(source), &uri, &cb);
    assert!(!c.is_null(), "{}", logged_since(0));
    // 1 orifice.Kc, 2 tank.p (tunable), 3 line_end.c, 4 line_end.Zc, 5 rod_end.c, 6 rod_end.Zc,
    // 7 line_end.p, 8 line_end.q, 9 rod_end.f, 10 rod_end.v, 11 rod_end.x.
    assert_eq!(
        (get(c, 1), get(c, 2), get(c, 3), get(c, 4)),
        (1e-10, 3e5, 1e5, 0.0)
    );
    let (kc, zc, wave) = (2e-10, 1e9, 20e5);
    let (z_rod, f_rod, m) = (20.0, 50.0, 2.0);
    for (vr, v) in [(1, kc), (3, wave), (4, zc), (5, f_rod), (6, z_rod)] {
        assert_eq!(set(c, vr, v), OK, "{}", logged_since(0));
    }
    start(c);
    // The orifice between the line (c, Zc) and the tank: the node flow out of the model is
    // q = Kc·(p_tank − c)/(1 + Kc·Zc), and p = c + Zc·q (Hopsan's laminar orifice, closed form).
    let hydraulic = |c: fmi2Component, p_tank: f64| {
        let q = kc * (p_tank - wave) / (1.0 + kc * zc);
        assert!(rel(get(c, 8), q) < 1e-12, "q {} against {q}", get(c, 8));
        assert!(rel(get(c, 7), wave + zc * q) < 1e-12, "p {}", get(c, 7));
    };
    assert_eq!(fmi2DoStep(c, 0.0, 1e-4, 1), OK, "{}", logged_since(0));
    hydraulic(c, 3e5);
    // The tank pressure tuned between steps holds from the next step.
    assert_eq!(set(c, 2, 50e5), OK, "{}", logged_since(0));
    assert_eq!(get(c, 2), 50e5);
    assert_eq!(fmi2DoStep(c, 1e-4, 1e-3, 1), OK, "{}", logged_since(0));
    hydraulic(c, 50e5);
    // The mass pushed by F = c + Zc·v through the port: m·dv/dt = −(c + Zc·v) from rest, so
    // v = −(c/Zc)·(1 − e^(−t/τ)), x = −(c/Zc)·(t − τ·(1 − e^(−t/τ))), τ = m/Zc = 0.1 s.
    assert_eq!(fmi2DoStep(c, 1.1e-3, 0.1989, 1), OK, "{}", logged_since(0));
    let (t, tau, v_end) = (0.2, m / z_rod, -f_rod / z_rod);
    let v = v_end * (1.0 - (-t / tau).exp());
    let x = v_end * (t - tau * (1.0 - (-t / tau).exp()));
    assert!(rel(get(c, 10), v) < 1e-5, "v {} against {v}", get(c, 10));
    assert!(rel(get(c, 11), x) < 1e-4, "x {} against {x}", get(c, 11));
    assert!(
        (get(c, 9) - (f_rod + z_rod * get(c, 10))).abs() < 1e-9,
        "F = c + Zc·v at the port"
    );
    // A fixed parameter is fixed; an impedance is not negative; a tunable parameter stays in
    // its range.
    let n = log_len();
    assert_eq!(set(c, 1, 1e-9), ERROR);
    assert!(logged_since(n).contains("orifice.Kc is fixed once initialisation has ended"));
    assert_eq!(set(c, 4, -1.0), ERROR);
    assert!(logged_since(n).contains("input line_end.Zc = -1: outside its range [0, inf]"));
    assert_eq!(set(c, 2, 2e10), ERROR);
    assert!(logged_since(n).contains("tank.p = 20000000000: outside its range"));
    assert_eq!(fmi2Terminate(c), OK);
    // SAFETY: freed once.
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn an_effort_flow_port_takes_the_pressure_and_answers_the_flow() {
    // The hydraulic port of tlm_ports as an effort-in, flow-out port: no impedance input, and
    // the orifice sees the pressure set, q = Kc·(p_tank − p).
    let source = include_str!("models/tlm_ports.toml").replace(
        "tlm = [\"line_end\", \"rod_end\"]",
        "tlm = [\"rod_end\"]\neffort_flow = [\"line_end\"]",
    );
    let model = percussim_core::model::Model::parse(source.clone(), "effort_flow.toml").unwrap();
    let (_, interface) = model
        .build_fmu(&percussim_components::builtin_registry())
        .unwrap();
    let vr = |name: &str| {
        interface
            .variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no {name}"))
            .value_reference
    };
    assert!(interface.variables.iter().all(|v| v.name != "line_end.Zc"));
    let (p, q) = (vr("line_end.p"), vr("line_end.q"));
    let (_dir, uri) = resources("effort_flow", &source);
    let cb = callbacks();
    let c = instantiate(&percussim_fmu::guid(&source), &uri, &cb);
    assert!(!c.is_null(), "{}", logged_since(0));
    assert_eq!(get(c, p), 1e5, "the start pressure c0");
    start(c);
    for (k, pressure) in [(0, 10e5), (1, 2e5)] {
        assert_eq!(set(c, p, pressure), OK, "{}", logged_since(0));
        assert_eq!(fmi2DoStep(c, k as f64 * 1e-4, 1e-4, 1), OK);
        let expected = 1e-10 * (3e5 - pressure);
        assert!(
            rel(get(c, q), expected) < 1e-12,
            "q {} against {expected}",
            get(c, q)
        );
    }
    assert_eq!(fmi2Terminate(c), OK);
    // SAFETY: freed once.
    unsafe { fmi2FreeInstance(c) };
    // An effort-in port has no impedance to start from.
    let with_zc = source.replace(
        "parameters = { c0 = 1e5 }",
        "parameters = { c0 = 1e5, Zc0 = 1e9 }",
    );
    let Err(e) = percussim_core::model::Model::parse(with_zc, "zc.toml")
        .unwrap()
        .build_fmu(&percussim_components::builtin_registry())
    else {
        panic!("an effort-flow port with an impedance is refused");
    };
    assert!(
        e.to_string()
            .contains("effort–flow port `line_end` has Zc0 = 1000000000"),
        "{e}"
    );
}
