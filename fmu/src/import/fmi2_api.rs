//! The `fmi2*` functions an importer calls, resolved from an FMU's library.

use std::ffi::{c_char, c_int, c_void};

use crate::fmi2::{fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Status};

/// `fmi2Instantiate`.
pub type Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
/// `fmi2SetupExperiment`.
pub type SetupExperiment =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
/// A call with the instance alone (`fmi2EnterInitializationMode`, `fmi2Terminate`, ...).
pub type Simple = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
/// `fmi2GetReal`.
pub type GetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status;
/// `fmi2SetReal`.
pub type SetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status;
/// `fmi2DoStep`.
pub type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
/// `fmi2FreeInstance`.
pub type FreeInstance = unsafe extern "C" fn(fmi2Component);

/// One symbol, copied out of the library (it stays loaded as long as the API is used). `T` must
/// be the standard's signature of the named function.
pub(super) fn symbol<T: Copy>(library: &libloading::Library, name: &str) -> Result<T, String> {
    // SAFETY: the callers name each function with its signature in the FMI standard.
    unsafe { library.get::<T>(name.as_bytes()) }
        .map(|s| *s)
        .map_err(|e| format!("its library has no `{name}`: {e}"))
}

/// The functions, resolved once when the FMU is opened.
pub struct Fmi2Api {
    pub instantiate: Instantiate,
    pub setup_experiment: SetupExperiment,
    pub enter_initialization_mode: Simple,
    pub exit_initialization_mode: Simple,
    pub terminate: Simple,
    pub get_real: GetReal,
    pub set_real: SetReal,
    pub do_step: DoStep,
    pub free_instance: FreeInstance,
}

impl Fmi2Api {
    /// Resolves the functions in `library`; a missing one is an error naming it.
    pub fn resolve(library: &libloading::Library) -> Result<Fmi2Api, String> {
        Ok(Fmi2Api {
            instantiate: symbol(library, "fmi2Instantiate")?,
            setup_experiment: symbol(library, "fmi2SetupExperiment")?,
            enter_initialization_mode: symbol(library, "fmi2EnterInitializationMode")?,
            exit_initialization_mode: symbol(library, "fmi2ExitInitializationMode")?,
            terminate: symbol(library, "fmi2Terminate")?,
            get_real: symbol(library, "fmi2GetReal")?,
            set_real: symbol(library, "fmi2SetReal")?,
            do_step: symbol(library, "fmi2DoStep")?,
            free_instance: symbol(library, "fmi2FreeInstance")?,
        })
    }
}

/// The environment handed to the FMU with the callbacks: the C logger's sink first (its layout
/// is `struct percussim_fmi_environment` of `logger.c`), then the messages it collects.
#[repr(C)]
pub struct LogEnvironment {
    pub sink: unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char),
    pub data: *mut c_void,
}

extern "C" {
    /// The C logger (`logger.c`), printf-style.
    pub fn percussim_fmi2_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: fmi2Status,
        category: *const c_char,
        format: *const c_char,
        ...
    );
}
