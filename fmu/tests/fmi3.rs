//! The FMI 3.0 entry points called as an importer calls them, in process: an instance of the
//! REF-200 steps as the model does, bit for bit, with a parameter set; `time` (value reference 0)
//! follows the steps; a wrong instantiation token, model exchange, event mode and an unsupported
//! function are errors with a message through the logger.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::Path;
use std::sync::Mutex;

use percussim_fmu::fmi3::*;

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn logger(
    _env: *mut c_void,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the FMU logs NUL-terminated messages.
    let m = unsafe { CStr::from_ptr(message) };
    LOG.lock()
        .unwrap()
        .push(format!("{status}: {}", m.to_string_lossy()));
}

fn logged_since(n: usize) -> String {
    LOG.lock().unwrap()[n..].join("\n")
}

fn log_len() -> usize {
    LOG.lock().unwrap().len()
}

fn model_source() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ref200.toml"))
        .unwrap()
}

fn resources(name: &str) -> CString {
    let dir = std::env::temp_dir().join(format!(
        "percussim-fmi3-{}-{name}/resources",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("model.toml"), model_source()).unwrap();
    CString::new(format!("{}/", dir.display())).unwrap()
}

fn instantiate(token: &str, path: &CString, event_mode: bool) -> fmi3Instance {
    let token = CString::new(token).unwrap();
    // SAFETY: valid strings and a logger that lives for the test.
    unsafe {
        fmi3InstantiateCoSimulation(
            c"test".as_ptr(),
            token.as_ptr(),
            path.as_ptr(),
            false,
            false,
            event_mode,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(logger),
            std::ptr::null(),
        )
    }
}

fn get(c: fmi3Instance, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    // SAFETY: one reference, one value.
    let s = unsafe { fmi3GetFloat64(c, [vr].as_ptr(), 1, v.as_mut_ptr(), 1) };
    assert_eq!(s, 0, "{}", logged_since(0));
    v[0]
}

#[test]
fn an_fmi3_instance_steps_as_the_model_does() {
    let path = resources("steps");
    let c = instantiate(&percussim_fmu::guid(&model_source()), &path, false);
    assert!(!c.is_null(), "{}", logged_since(0));
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi3SetFloat64(c, [1].as_ptr(), 1, [100e5].as_ptr(), 1) },
        0
    );
    assert_eq!(
        fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
        0
    );
    assert_eq!(fmi3ExitInitializationMode(c), 0);
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    for k in 0..10 {
        // SAFETY: valid out-pointers.
        let s = unsafe {
            fmi3DoStep(
                c,
                k as f64 * 2e-4,
                2e-4,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        assert_eq!(s, 0, "{}", logged_since(0));
    }
    assert!(!event && !terminate && !early);
    assert_eq!(last, get(c, 0));
    assert!((get(c, 0) - 2e-3).abs() < 1e-12, "time {}", get(c, 0));

    let mut model = percussim_core::model::Model::parse(model_source(), "ref200.toml").unwrap();
    model.set_parameter("supply.p=100e5").unwrap();
    let mut built = model
        .build(&percussim_components::builtin_registry())
        .unwrap();
    for _ in 0..2000 {
        built.simulation.step().unwrap();
    }
    let net = &built.simulation.network;
    let p = percussim_core::network::recorder::resolve_probe(net, "hp.p").unwrap();
    assert_eq!(
        get(c, 4),
        percussim_core::network::recorder::read_probe(net, &p)
    );
    assert_eq!(fmi3Terminate(c), 0);
    // SAFETY: freed once.
    unsafe { fmi3FreeInstance(c) };
}

#[test]
fn fmi3_misuse_is_an_error_that_names_the_call() {
    let path = resources("misuse");
    let n = log_len();
    assert!(instantiate("{other}", &path, false).is_null());
    assert!(
        logged_since(n).contains("instantiation token"),
        "{}",
        logged_since(n)
    );
    let n = log_len();
    assert!(instantiate(&percussim_fmu::guid(&model_source()), &path, true).is_null());
    assert!(
        logged_since(n).contains("no event mode"),
        "{}",
        logged_since(n)
    );
    let n = log_len();
    let me = fmi3InstantiateModelExchange(
        c"test".as_ptr(),
        c"".as_ptr(),
        path.as_ptr(),
        false,
        false,
        std::ptr::null_mut(),
        Some(logger),
    );
    assert!(me.is_null());
    assert!(logged_since(n).contains("co-simulation only"));
    let c = instantiate(&percussim_fmu::guid(&model_source()), &path, false);
    let n = log_len();
    assert_eq!(fmi3GetFMUState(c), 3);
    assert!(logged_since(n).contains("fmi3GetFMUState: not supported"));
    // SAFETY: one reference, one value.
    assert_eq!(
        unsafe { fmi3SetFloat64(c, [0].as_ptr(), 1, [1.0].as_ptr(), 1) },
        3
    );
    assert!(logged_since(n).contains("time (value reference 0) cannot be set"));
    // SAFETY: freed once.
    unsafe { fmi3FreeInstance(c) };
}
