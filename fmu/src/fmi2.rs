//! The FMI 2.0 co-simulation C API (FMI 2.0.4, chapters 2 and 4): every `fmi2*` function the
//! standard's header declares for co-simulation, exported unmangled from the cdylib.
//!
//! Each entry point runs its body under `catch_unwind`: a panic becomes `fmi2Fatal` and a
//! message through the importer's logger, never an unwind across the C boundary. Functions the
//! FMU does not support (FMU state, directional derivatives, input derivatives, asynchronous
//! steps) answer `fmi2Error` with a message, as the flags in `modelDescription.xml` announce.

#![allow(non_snake_case, non_camel_case_types)]
// The C ABI hands raw pointers; every dereference is checked for null and documented below.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_uint, c_void};

use crate::handle::{for_each_reference, path_of_uri, text, with_instance, Fmi2Logger, Logger};
pub use crate::handle::{DISCARD, ERROR, FATAL, OK, WARNING};

/// `fmi2Status`.
pub type fmi2Status = c_int;
/// `fmi2ValueReference`.
pub type fmi2ValueReference = c_uint;
/// `fmi2Boolean`.
pub type fmi2Boolean = c_int;
/// `fmi2Component`.
pub type fmi2Component = *mut c_void;
/// `fmi2FMUstate`.
pub type fmi2FMUstate = *mut c_void;

/// `fmi2CallbackLogger`: `(env, instanceName, status, category, message, ...)`, printf-style.
pub type fmi2CallbackLogger = Fmi2Logger;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct fmi2CallbackFunctions {
    /// The importer's logger.
    pub logger: fmi2CallbackLogger,
    /// `allocateMemory` (unused: the FMU allocates with Rust's allocator).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (unused: steps are synchronous).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, fmi2Status)>,
    /// Handed back to the logger.
    pub component_environment: *mut c_void,
}

/// `fmi2GetTypesPlatform`.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`: turns the logging of `OK` messages on or off (errors are always
/// logged).
#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> fmi2Status {
    crate::handle::set_logging(c, logging_on != 0)
}

/// `fmi2Instantiate`: reads `resources/model.toml` under `resource_location` (a `file:` URI),
/// checks the GUID against it and builds the model once. Returns null (after logging why) on
/// any failure.
///
/// # Safety
/// The strings are null or NUL-terminated; `functions` is null or valid for the instance's life.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    resource_location: *const c_char,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: null-checked; FMI strings are NUL-terminated.
    let (name, guid, location) =
        unsafe { (text(instance_name), text(fmu_guid), text(resource_location)) };
    let (logger, env) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        // SAFETY: the importer's callback struct, valid for the instance's life.
        let f = unsafe { &*functions };
        (f.logger, f.component_environment)
    };
    let name = std::ffi::CString::new(name.replace('\0', " ")).unwrap_or_default();
    let resources = if fmu_type != 1 {
        Err(format!(
            "fmuType {fmu_type}: this FMU is for co-simulation (fmi2CoSimulation = 1) only"
        ))
    } else {
        path_of_uri(&location)
    };
    crate::handle::instantiate(
        "fmi2Instantiate",
        Logger::Fmi2(logger, env, name),
        logging_on != 0,
        &guid,
        resources,
    )
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` is null or an instance of this library not freed before.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // SAFETY: as the caller promises.
    unsafe { crate::handle::free(c) }
}

/// `fmi2SetupExperiment`: the start time must be 0; tolerance and stop time are not used.
#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: fmi2Boolean,
    _stop_time: f64,
) -> fmi2Status {
    with_instance(c, "fmi2SetupExperiment", |i| {
        i.setup(start_time)?;
        Ok(OK)
    })
}

/// `fmi2EnterInitializationMode`.
#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization()?;
        Ok(OK)
    })
}

/// `fmi2ExitInitializationMode`: builds the model with the parameters as set.
#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization()?;
        Ok(OK)
    })
}

/// `fmi2Terminate`.
#[no_mangle]
pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Terminate", |i| {
        i.terminate()?;
        Ok(OK)
    })
}

/// `fmi2Reset`: back to the state after instantiation.
#[no_mangle]
pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with_instance(c, "fmi2Reset", |i| {
        i.reset();
        Ok(OK)
    })
}

/// `fmi2GetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut f64,
) -> fmi2Status {
    with_instance(c, "fmi2GetReal", |i| {
        if n > 0 && value.is_null() {
            return Err("a null value array".into());
        }
        // SAFETY: `value` holds `n` reals (FMI 2.0, 2.1.7), checked non-null.
        unsafe {
            for_each_reference(vr, n, |k, r| {
                *value.add(k) = i.get(r)?;
                Ok(())
            })?
        };
        Ok(OK)
    })
}

/// `fmi2SetReal`: parameters, before initialisation ends.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const f64,
) -> fmi2Status {
    with_instance(c, "fmi2SetReal", |i| {
        if n > 0 && value.is_null() {
            return Err("a null value array".into());
        }
        // SAFETY: `value` holds `n` reals, checked non-null.
        unsafe { for_each_reference(vr, n, |k, r| i.set(r, *value.add(k)))? };
        Ok(OK)
    })
}

/// The FMU has only real variables: integer, boolean and string references do not exist.
fn no_such_variables(
    c: fmi2Component,
    call: &str,
    vr: *const fmi2ValueReference,
    n: usize,
) -> fmi2Status {
    with_instance(c, call, |_| {
        if n == 0 {
            return Ok(OK);
        }
        // SAFETY: `vr` holds `n` references when non-null.
        let first = if vr.is_null() { 0 } else { unsafe { *vr } };
        Err(format!(
            "value reference {first}: this FMU has real variables only"
        ))
    })
}

/// `fmi2GetInteger`.
#[no_mangle]
pub extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *mut c_int,
) -> fmi2Status {
    no_such_variables(c, "fmi2GetInteger", vr, n)
}

/// `fmi2GetBoolean`.
#[no_mangle]
pub extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *mut fmi2Boolean,
) -> fmi2Status {
    no_such_variables(c, "fmi2GetBoolean", vr, n)
}

/// `fmi2GetString`.
#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *mut *const c_char,
) -> fmi2Status {
    no_such_variables(c, "fmi2GetString", vr, n)
}

/// `fmi2SetInteger`.
#[no_mangle]
pub extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *const c_int,
) -> fmi2Status {
    no_such_variables(c, "fmi2SetInteger", vr, n)
}

/// `fmi2SetBoolean`.
#[no_mangle]
pub extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *const fmi2Boolean,
) -> fmi2Status {
    no_such_variables(c, "fmi2SetBoolean", vr, n)
}

/// `fmi2SetString`.
#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *const *const c_char,
) -> fmi2Status {
    no_such_variables(c, "fmi2SetString", vr, n)
}

/// A function the FMU does not support (its capability flag is false).
fn unsupported(c: fmi2Component, call: &str) -> fmi2Status {
    with_instance(c, call, |_| {
        Err("not supported by this FMU (see its capability flags)".into())
    })
}

/// `fmi2GetFMUstate` (not supported: `canGetAndSetFMUstate="false"`).
#[no_mangle]
pub extern "C" fn fmi2GetFMUstate(c: fmi2Component, _state: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2GetFMUstate")
}

/// `fmi2SetFMUstate` (not supported).
#[no_mangle]
pub extern "C" fn fmi2SetFMUstate(c: fmi2Component, _state: fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2SetFMUstate")
}

/// `fmi2FreeFMUstate` (not supported).
#[no_mangle]
pub extern "C" fn fmi2FreeFMUstate(c: fmi2Component, _state: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2FreeFMUstate")
}

/// `fmi2SerializedFMUstateSize` (not supported).
#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    _state: fmi2FMUstate,
    _size: *mut usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializedFMUstateSize")
}

/// `fmi2SerializeFMUstate` (not supported).
#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    _state: fmi2FMUstate,
    _bytes: *mut c_char,
    _size: usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializeFMUstate")
}

/// `fmi2DeSerializeFMUstate` (not supported).
#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    _bytes: *const c_char,
    _size: usize,
    _state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsupported(c, "fmi2DeSerializeFMUstate")
}

/// `fmi2GetDirectionalDerivative` (not supported: `providesDirectionalDerivative="false"`).
#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> fmi2Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

/// `fmi2SetRealInputDerivatives` (not supported: `canInterpolateInputs="false"`).
#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> fmi2Status {
    unsupported(c, "fmi2SetRealInputDerivatives")
}

/// `fmi2GetRealOutputDerivatives` (not supported: `maxOutputDerivativeOrder="0"`).
#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> fmi2Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

/// `fmi2DoStep`: the model's steps from `current` to `current + h` (a whole number of them).
#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: fmi2Component,
    current: f64,
    h: f64,
    _no_set_state_prior: fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2DoStep", |i| {
        i.step(current, h)?;
        Ok(OK)
    })
}

/// `fmi2CancelStep` (steps are synchronous: nothing to cancel).
#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsupported(c, "fmi2CancelStep")
}

/// `fmi2GetStatus` (no asynchronous steps: `fmi2Discard` per the standard).
#[no_mangle]
pub extern "C" fn fmi2GetStatus(c: fmi2Component, _kind: c_int, _value: *mut c_int) -> fmi2Status {
    with_instance(c, "fmi2GetStatus", |_| Ok(DISCARD))
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` (kind 2) is the time reached.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut f64,
) -> fmi2Status {
    with_instance(c, "fmi2GetRealStatus", |i| {
        if kind != 2 || value.is_null() {
            return Ok(DISCARD);
        }
        // SAFETY: checked non-null; one real.
        unsafe { *value = i.time() };
        Ok(OK)
    })
}

/// `fmi2GetIntegerStatus` (none).
#[no_mangle]
pub extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _kind: c_int,
    _value: *mut c_int,
) -> fmi2Status {
    with_instance(c, "fmi2GetIntegerStatus", |_| Ok(DISCARD))
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (kind 3) is false, the model runs as far as stepped.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance(c, "fmi2GetBooleanStatus", |_| {
        if kind != 3 || value.is_null() {
            return Ok(DISCARD);
        }
        // SAFETY: checked non-null; one boolean.
        unsafe { *value = 0 };
        Ok(OK)
    })
}

/// `fmi2GetStringStatus` (none).
#[no_mangle]
pub extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _kind: c_int,
    _value: *mut *const c_char,
) -> fmi2Status {
    with_instance(c, "fmi2GetStringStatus", |_| Ok(DISCARD))
}
