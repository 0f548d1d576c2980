//! One instance of an imported FMU: the FMI 2.0 co-simulation calls, each checked.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Arc, Mutex};

use super::fmi2_api::{percussim_fmi2_logger, LogEnvironment};
use super::ImportedFmu;
use crate::fmi2::{fmi2CallbackFunctions, fmi2Component, fmi2Status};
use crate::handle::{DISCARD, ERROR, FATAL, OK, WARNING};

/// `fmi2CoSimulation`.
const CO_SIMULATION: c_int = 1;
/// The messages an instance keeps between two [`FmuInstance::take_messages`] (the oldest go).
const MAX_MESSAGES: usize = 1000;

/// An instance of an [`ImportedFmu`]. Its calls return `Ok` for `fmi2OK` and `fmi2Warning` (a
/// warning's message is kept with the others) and an error naming the FMU, the instance, the
/// call and the messages the FMU logged for anything else. After `fmi2Fatal` the instance
/// refuses every call and is not freed (the standard allows no call after it).
pub struct FmuInstance {
    fmu: Arc<ImportedFmu>,
    component: fmi2Component,
    name: String,
    fatal: bool,
    /// What the FMU holds pointers to, for the instance's life.
    _callbacks: Box<fmi2CallbackFunctions>,
    _environment: Box<LogEnvironment>,
    messages: Box<Mutex<Vec<String>>>,
}

impl std::fmt::Debug for FmuInstance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuInstance")
            .field("fmu", &self.fmu.path)
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

// SAFETY: an FMI 2.0 instance may be called from any thread, one call at a time; `&mut self`
// on every call gives that.
unsafe impl Send for FmuInstance {}

/// The C logger's sink: one formatted message into the instance's list.
unsafe extern "C" fn collect(
    data: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if data.is_null() || message.is_null() {
        return;
    }
    // SAFETY: `data` is the instance's message list, alive while the FMU may log; the strings
    // are the C logger's, NUL-terminated.
    let (messages, category, message) = unsafe {
        (
            &*(data as *const Mutex<Vec<String>>),
            CStr::from_ptr(category).to_string_lossy(),
            CStr::from_ptr(message).to_string_lossy(),
        )
    };
    let level = match status {
        OK => "info",
        WARNING => "warning",
        DISCARD => "discard",
        ERROR => "error",
        FATAL => "fatal",
        _ => "status ?",
    };
    if let Ok(mut list) = messages.lock() {
        if list.len() == MAX_MESSAGES {
            list.remove(0);
        }
        list.push(format!("{level} [{category}]: {message}"));
    }
}

impl ImportedFmu {
    /// Instantiates the FMU for co-simulation as `instance_name`, with its logging on or off.
    pub fn instantiate(
        self: &Arc<Self>,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<FmuInstance, String> {
        let messages = Box::new(Mutex::new(Vec::new()));
        let mut environment = Box::new(LogEnvironment {
            sink: collect,
            data: &*messages as *const Mutex<Vec<String>> as *mut c_void,
        });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(percussim_fmi2_logger),
            allocate_memory: Some(allocate),
            free_memory: Some(free),
            step_finished: None,
            component_environment: &mut *environment as *mut LogEnvironment as *mut c_void,
        });
        let text = |s: &str| CString::new(s.replace('\0', " ")).unwrap_or_default();
        let (name, guid, uri) = (
            text(instance_name),
            text(&self.info.guid),
            text(&self.resource_uri()),
        );
        // SAFETY: valid C strings and callbacks that outlive the instance (boxed in it).
        let component = unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                0,
                logging_on as c_int,
            )
        };
        let mut instance = FmuInstance {
            fmu: self.clone(),
            component,
            name: instance_name.to_string(),
            fatal: false,
            _callbacks: callbacks,
            _environment: environment,
            messages,
        };
        if component.is_null() {
            instance.fatal = true;
            return Err(instance.failure("fmi2Instantiate", None));
        }
        Ok(instance)
    }
}

/// `allocateMemory` for FMUs that use it: zeroed, as `calloc`.
unsafe extern "C" fn allocate(count: usize, size: usize) -> *mut c_void {
    extern "C" {
        fn calloc(count: usize, size: usize) -> *mut c_void;
    }
    // SAFETY: the C library's calloc.
    unsafe { calloc(count, size) }
}

/// `freeMemory`.
unsafe extern "C" fn free(pointer: *mut c_void) {
    extern "C" {
        #[link_name = "free"]
        fn c_free(pointer: *mut c_void);
    }
    // SAFETY: memory from `allocate` (or null).
    unsafe { c_free(pointer) }
}

impl FmuInstance {
    /// The FMU it is an instance of.
    pub fn fmu(&self) -> &Arc<ImportedFmu> {
        &self.fmu
    }

    /// The messages the FMU logged since the last call.
    pub fn take_messages(&mut self) -> Vec<String> {
        self.messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    /// The error of a failed call: the FMU, the instance, the call, its status and what the
    /// FMU logged.
    fn failure(&mut self, call: &str, status: Option<fmi2Status>) -> String {
        let status = match status {
            None => "it returned no instance".to_string(),
            Some(DISCARD) => "fmi2Discard".into(),
            Some(ERROR) => "fmi2Error".into(),
            Some(FATAL) => "fmi2Fatal".into(),
            Some(s) => format!("status {s}"),
        };
        let logged = self.take_messages();
        let logged = if logged.is_empty() {
            " (the FMU logged nothing)".to_string()
        } else {
            format!(": {}", logged.join("; "))
        };
        format!(
            "FMU {} (instance `{}`): {call} failed, {status}{logged}",
            self.fmu.path.display(),
            self.name
        )
    }

    /// Checks a call's status.
    fn check(&mut self, call: &str, status: fmi2Status) -> Result<(), String> {
        match status {
            OK | WARNING => Ok(()),
            s => {
                if s == FATAL {
                    self.fatal = true;
                }
                Err(self.failure(call, Some(s)))
            }
        }
    }

    /// Refuses a call after `fmi2Fatal`.
    fn alive(&self, call: &str) -> Result<(), String> {
        if self.fatal {
            return Err(format!(
                "FMU {} (instance `{}`): {call} after the FMU failed fatally",
                self.fmu.path.display(),
                self.name
            ));
        }
        Ok(())
    }

    /// `fmi2SetupExperiment` from `start_time`, without tolerance or stop time.
    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), String> {
        self.alive("fmi2SetupExperiment")?;
        // SAFETY: a live instance of this FMU.
        let s =
            unsafe { (self.fmu.api.setup_experiment)(self.component, 0, 0.0, start_time, 0, 0.0) };
        self.check("fmi2SetupExperiment", s)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), String> {
        self.alive("fmi2EnterInitializationMode")?;
        // SAFETY: a live instance of this FMU.
        let s = unsafe { (self.fmu.api.enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", s)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), String> {
        self.alive("fmi2ExitInitializationMode")?;
        // SAFETY: a live instance of this FMU.
        let s = unsafe { (self.fmu.api.exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", s)
    }

    /// `fmi2SetReal` of `values` at `references` (the same length).
    pub fn set_real(&mut self, references: &[u32], values: &[f64]) -> Result<(), String> {
        self.alive("fmi2SetReal")?;
        assert_eq!(references.len(), values.len(), "one value per reference");
        // SAFETY: a live instance; the arrays hold `len` elements each.
        let s = unsafe {
            (self.fmu.api.set_real)(
                self.component,
                references.as_ptr(),
                references.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetReal", s)
    }

    /// `fmi2GetReal` of `references` into `values` (the same length).
    pub fn get_real(&mut self, references: &[u32], values: &mut [f64]) -> Result<(), String> {
        self.alive("fmi2GetReal")?;
        assert_eq!(references.len(), values.len(), "one value per reference");
        // SAFETY: a live instance; the arrays hold `len` elements each.
        let s = unsafe {
            (self.fmu.api.get_real)(
                self.component,
                references.as_ptr(),
                references.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetReal", s)
    }

    /// `fmi2DoStep` from `time` over `step`.
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        self.alive("fmi2DoStep")?;
        // SAFETY: a live instance of this FMU.
        let s = unsafe { (self.fmu.api.do_step)(self.component, time, step, 1) };
        self.check("fmi2DoStep", s)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.alive("fmi2Terminate")?;
        // SAFETY: a live instance of this FMU.
        let s = unsafe { (self.fmu.api.terminate)(self.component) };
        self.check("fmi2Terminate", s)
    }
}

impl Drop for FmuInstance {
    fn drop(&mut self) {
        if !self.fatal && !self.component.is_null() {
            // SAFETY: a live instance of this FMU, freed once.
            unsafe { (self.fmu.api.free_instance)(self.component) };
        }
    }
}
