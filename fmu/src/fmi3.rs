//! The FMI 3.0 co-simulation C API (FMI 3.0.1, chapters 2 and 4): the same instance as
//! [`crate::fmi2`] behind the 3.0 functions. Importers resolve every `fmi3*` symbol when they
//! load the library, so all of them are exported; those this FMU does not support (model
//! exchange, scheduled execution, event mode, clocks, types other than `Float64`, FMU state,
//! derivatives) log why and return `fmi3Error`.
//!
//! The value reference 0 is the independent variable `time`; the interface's variables follow
//! from 1, as in the FMI 2.0 export.

#![allow(non_snake_case, non_camel_case_types)]

use std::ffi::{c_char, c_int, c_void};

use crate::handle::{
    for_each_reference, instantiate, set_logging, text, with_instance, Fmi3Logger, Logger, ERROR,
    OK,
};

/// `fmi3Instance`.
pub type fmi3Instance = *mut c_void;
/// `fmi3Status`.
pub type fmi3Status = c_int;

/// `fmi3GetVersion`.
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`.
#[no_mangle]
pub extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> fmi3Status {
    set_logging(instance, logging_on)
}

/// `fmi3InstantiateCoSimulation`: reads `<resourcePath>/model.toml` (`resourcePath` is a
/// directory path, not a URI, in FMI 3.0), checks the token and builds the model once. Event
/// mode and early return are not offered (`hasEventMode="false"`, `canReturnEarlyAfterIntermediateUpdate="false"`).
///
/// # Safety
/// The strings are null or NUL-terminated; the logger is valid for the instance's life.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    _instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Fmi3Logger,
    _intermediate_update: *const c_void,
) -> fmi3Instance {
    // SAFETY: null-checked NUL-terminated strings.
    let (token, path) = unsafe { (text(instantiation_token), text(resource_path)) };
    let resources = if event_mode_used {
        Err("eventModeUsed: this FMU has no event mode (hasEventMode=\"false\")".to_string())
    } else if path.is_empty() {
        Err("no resource path: the FMU's model is in its resources/".to_string())
    } else {
        Ok(std::path::PathBuf::from(path))
    };
    instantiate(
        "fmi3InstantiateCoSimulation",
        Logger::Fmi3(log_message, instance_environment),
        logging_on,
        &token,
        resources,
    )
}

/// `fmi3InstantiateModelExchange`: not offered (co-simulation only); logs why, returns null.
#[no_mangle]
pub extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Fmi3Logger,
) -> fmi3Instance {
    co_simulation_only(
        "fmi3InstantiateModelExchange",
        logging_on,
        instance_environment,
        log_message,
    )
}

/// `fmi3InstantiateScheduledExecution`: not offered; logs why, returns null.
#[no_mangle]
pub extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Fmi3Logger,
) -> fmi3Instance {
    co_simulation_only(
        "fmi3InstantiateScheduledExecution",
        logging_on,
        instance_environment,
        log_message,
    )
}

/// Refuses an instantiation of another kind than co-simulation: logs why, returns null.
fn co_simulation_only(
    call: &str,
    logging_on: bool,
    env: *mut c_void,
    log: Fmi3Logger,
) -> fmi3Instance {
    instantiate(
        call,
        Logger::Fmi3(log, env),
        logging_on,
        "",
        Err("this FMU is for co-simulation only".into()),
    )
}

/// `fmi3FreeInstance`.
///
/// # Safety
/// `instance` is null or an instance of this library not freed before.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    // SAFETY: as the caller promises.
    unsafe { crate::handle::free(instance) }
}

/// `fmi3EnterInitializationMode`: the start time must be 0.
#[no_mangle]
pub extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> fmi3Status {
    with_instance(instance, "fmi3EnterInitializationMode", |i| {
        i.setup(start_time)?;
        i.enter_initialization()?;
        Ok(OK)
    })
}

/// `fmi3ExitInitializationMode`: builds the model with the parameters as set; the instance is
/// then in step mode.
#[no_mangle]
pub extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    with_instance(instance, "fmi3ExitInitializationMode", |i| {
        i.exit_initialization()?;
        Ok(OK)
    })
}

/// `fmi3Terminate`.
#[no_mangle]
pub extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    with_instance(instance, "fmi3Terminate", |i| {
        i.terminate()?;
        Ok(OK)
    })
}

/// `fmi3Reset`.
#[no_mangle]
pub extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    with_instance(instance, "fmi3Reset", |i| {
        i.reset();
        Ok(OK)
    })
}

/// `fmi3GetFloat64`: 0 is the time; parameters as set; outputs as the last step left them.
///
/// # Safety
/// `vr` holds `n_vr` references and `values` room for `n_values` reals.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    values: *mut f64,
    n_values: usize,
) -> fmi3Status {
    with_instance(instance, "fmi3GetFloat64", |i| {
        scalar_values(n_vr, n_values, values.is_null())?;
        // SAFETY: as the caller promises, checked non-null.
        unsafe {
            for_each_reference(vr, n_vr, |k, r| {
                *values.add(k) = if r == 0 { i.time() } else { i.get(r)? };
                Ok(())
            })?
        };
        Ok(OK)
    })
}

/// Scalar variables take one value each, in an array that is there.
fn scalar_values(n_vr: usize, n_values: usize, null: bool) -> Result<(), String> {
    if n_values != n_vr || (n_vr > 0 && null) {
        return Err(format!(
            "{n_values} values for {n_vr} scalar variables (a null array?)"
        ));
    }
    Ok(())
}

/// `fmi3SetFloat64`: parameters, before initialisation ends.
///
/// # Safety
/// `vr` holds `n_vr` references and `values` `n_values` reals.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    values: *const f64,
    n_values: usize,
) -> fmi3Status {
    with_instance(instance, "fmi3SetFloat64", |i| {
        scalar_values(n_vr, n_values, values.is_null())?;
        // SAFETY: as the caller promises, checked non-null.
        unsafe {
            for_each_reference(vr, n_vr, |k, r| {
                if r == 0 {
                    return Err("time (value reference 0) cannot be set".into());
                }
                i.set(r, *values.add(k))
            })?
        };
        Ok(OK)
    })
}

/// `fmi3DoStep`: the model's steps from `current` to `current + h`; no events, no early return.
///
/// # Safety
/// The four out-pointers are null or point at writable values.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    current: f64,
    h: f64,
    _no_set_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> fmi3Status {
    with_instance(instance, "fmi3DoStep", |i| {
        let result = i.step(current, h);
        // SAFETY: each out-pointer null-checked.
        unsafe {
            for flag in [event_handling_needed, terminate_simulation, early_return] {
                if !flag.is_null() {
                    *flag = false;
                }
            }
            if !last_successful_time.is_null() {
                *last_successful_time = i.time();
            }
        }
        result?;
        Ok(OK)
    })
}

fn unsupported(instance: fmi3Instance, call: &str) -> fmi3Status {
    if instance.is_null() {
        return ERROR;
    }
    with_instance(instance, call, |_| {
        Err("not supported by this FMU (see its capability flags in modelDescription.xml)".into())
    })
}

/// Functions the FMU does not support. Each reads only its first argument, the instance: the
/// C calling conventions of x86-64 and AArch64 leave the caller's further arguments unread and
/// harmless, and each logs that it is not supported and returns `fmi3Error`.
macro_rules! unsupported_functions {
    ($($name:ident),* $(,)?) => {
        $(
            #[doc = concat!("`", stringify!($name), "` (not supported: `fmi3Error`).")]
            #[no_mangle]
            pub extern "C" fn $name(instance: fmi3Instance) -> fmi3Status {
                unsupported(instance, stringify!($name))
            }
        )*
    };
}

unsupported_functions!(
    fmi3EnterEventMode,
    fmi3EnterStepMode,
    fmi3GetFloat32,
    fmi3GetInt8,
    fmi3GetUInt8,
    fmi3GetInt16,
    fmi3GetUInt16,
    fmi3GetInt32,
    fmi3GetUInt32,
    fmi3GetInt64,
    fmi3GetUInt64,
    fmi3GetBoolean,
    fmi3GetString,
    fmi3GetBinary,
    fmi3GetClock,
    fmi3SetFloat32,
    fmi3SetInt8,
    fmi3SetUInt8,
    fmi3SetInt16,
    fmi3SetUInt16,
    fmi3SetInt32,
    fmi3SetUInt32,
    fmi3SetInt64,
    fmi3SetUInt64,
    fmi3SetBoolean,
    fmi3SetString,
    fmi3SetBinary,
    fmi3SetClock,
    fmi3GetNumberOfVariableDependencies,
    fmi3GetVariableDependencies,
    fmi3GetFMUState,
    fmi3SetFMUState,
    fmi3FreeFMUState,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState,
    fmi3GetDirectionalDerivative,
    fmi3GetAdjointDerivative,
    fmi3EnterConfigurationMode,
    fmi3ExitConfigurationMode,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3EvaluateDiscreteStates,
    fmi3UpdateDiscreteStates,
    fmi3EnterContinuousTimeMode,
    fmi3CompletedIntegratorStep,
    fmi3SetTime,
    fmi3SetContinuousStates,
    fmi3GetContinuousStateDerivatives,
    fmi3GetEventIndicators,
    fmi3GetContinuousStates,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetNumberOfEventIndicators,
    fmi3GetNumberOfContinuousStates,
    fmi3GetOutputDerivatives,
    fmi3ActivateModelPartition,
);
