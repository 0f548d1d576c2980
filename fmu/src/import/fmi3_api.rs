//! The `fmi3*` functions a co-simulation importer calls, resolved from an FMU's library.

use std::ffi::{c_char, c_void};

use crate::fmi3::{fmi3Instance, fmi3Status};

/// `fmi3LogMessageCallback`: `(instanceEnvironment, status, category, message)`.
pub type LogMessage = unsafe extern "C" fn(*mut c_void, fmi3Status, *const c_char, *const c_char);

/// `fmi3InstantiateCoSimulation`.
pub type InstantiateCoSimulation = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    bool,
    bool,
    bool,
    bool,
    *const u32,
    usize,
    *mut c_void,
    Option<LogMessage>,
    *const c_void,
) -> fmi3Instance;
/// `fmi3EnterInitializationMode`.
pub type EnterInitializationMode =
    unsafe extern "C" fn(fmi3Instance, bool, f64, f64, bool, f64) -> fmi3Status;
/// A call with the instance alone (`fmi3ExitInitializationMode`, `fmi3Terminate`).
pub type Simple = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
/// `fmi3GetFloat64`.
pub type GetFloat64 =
    unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut f64, usize) -> fmi3Status;
/// `fmi3SetFloat64`.
pub type SetFloat64 =
    unsafe extern "C" fn(fmi3Instance, *const u32, usize, *const f64, usize) -> fmi3Status;
/// `fmi3DoStep`.
pub type DoStep = unsafe extern "C" fn(
    fmi3Instance,
    f64,
    f64,
    bool,
    *mut bool,
    *mut bool,
    *mut bool,
    *mut f64,
) -> fmi3Status;
/// `fmi3FreeInstance`.
pub type FreeInstance = unsafe extern "C" fn(fmi3Instance);

/// The functions, resolved once when the FMU is opened.
pub struct Fmi3Api {
    pub instantiate: InstantiateCoSimulation,
    pub enter_initialization_mode: EnterInitializationMode,
    pub exit_initialization_mode: Simple,
    pub terminate: Simple,
    pub get_float64: GetFloat64,
    pub set_float64: SetFloat64,
    pub do_step: DoStep,
    pub free_instance: FreeInstance,
}

impl Fmi3Api {
    /// Resolves the functions in `library`; a missing one is an error naming it.
    pub fn resolve(library: &libloading::Library) -> Result<Fmi3Api, String> {
        use super::fmi2_api::symbol;
        Ok(Fmi3Api {
            instantiate: symbol(library, "fmi3InstantiateCoSimulation")?,
            enter_initialization_mode: symbol(library, "fmi3EnterInitializationMode")?,
            exit_initialization_mode: symbol(library, "fmi3ExitInitializationMode")?,
            terminate: symbol(library, "fmi3Terminate")?,
            get_float64: symbol(library, "fmi3GetFloat64")?,
            set_float64: symbol(library, "fmi3SetFloat64")?,
            do_step: symbol(library, "fmi3DoStep")?,
            free_instance: symbol(library, "fmi3FreeInstance")?,
        })
    }
}
