//! One instance of an imported FMU: the FMI 2.0 or 3.0 co-simulation calls, each checked.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Arc, Mutex};

use super::fmi2_api::{percussim_fmi2_logger, LogEnvironment};
use super::{Api, ImportedFmu};
use crate::fmi2::{fmi2CallbackFunctions, fmi2Component, fmi2Status};
use crate::handle::{DISCARD, ERROR, FATAL, OK, WARNING};

/// `fmi2CoSimulation`.
const CO_SIMULATION: c_int = 1;
/// The messages an instance keeps between two [`FmuInstance::take_messages`] (the oldest go).
const MAX_MESSAGES: usize = 1000;

/// An instance of an [`ImportedFmu`]. Its calls return `Ok` for an OK or warning status (a
/// warning's message is kept with the others) and an error naming the FMU, the instance, the
/// call and the messages the FMU logged for anything else. After a fatal status the instance
/// refuses every call and is not freed (the standard allows no call after it). The calls are
/// named as FMI 2.0 names them; an FMI 3.0 FMU gets its version's (`fmi3SetFloat64` for
/// [`FmuInstance::set_real`]; FMI 3.0 has no `SetupExperiment`, its start time goes with
/// `fmi3EnterInitializationMode`).
pub struct FmuInstance {
    fmu: Arc<ImportedFmu>,
    component: fmi2Component,
    name: String,
    fatal: bool,
    /// The start time (FMI 3.0 takes it when initialisation starts).
    start_time: f64,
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

/// The C logger's sink (FMI 2.0) and FMI 3.0's logger: one message into the instance's list.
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
        let (name, guid, location) = (
            text(instance_name),
            text(&self.info.guid),
            text(&self.resource_location()),
        );
        let (component, call) = match &self.api {
            // SAFETY: valid C strings and callbacks that outlive the instance (boxed in it).
            Api::Fmi2(api) => unsafe {
                let c = (api.instantiate)(
                    name.as_ptr(),
                    CO_SIMULATION,
                    guid.as_ptr(),
                    location.as_ptr(),
                    &*callbacks,
                    0,
                    logging_on as c_int,
                );
                (c, "fmi2Instantiate")
            },
            // SAFETY: as above; FMI 3.0 hands `environment.data` (the message list) back to
            // the logger `collect`, which takes it as its data.
            Api::Fmi3(api) => unsafe {
                let c = (api.instantiate)(
                    name.as_ptr(),
                    guid.as_ptr(),
                    location.as_ptr(),
                    false,
                    logging_on,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    environment.data,
                    Some(collect),
                    std::ptr::null(),
                );
                (c, "fmi3InstantiateCoSimulation")
            },
        };
        let mut instance = FmuInstance {
            fmu: self.clone(),
            component,
            name: instance_name.to_string(),
            fatal: false,
            start_time: 0.0,
            _callbacks: callbacks,
            _environment: environment,
            messages,
        };
        if component.is_null() {
            instance.fatal = true;
            return Err(instance.failure(call, None));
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
            Some(s) => {
                let v = self.version();
                match s {
                    DISCARD => format!("{v}Discard"),
                    ERROR => format!("{v}Error"),
                    FATAL => format!("{v}Fatal"),
                    s => format!("status {s}"),
                }
            }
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

    /// `fmi2` or `fmi3`: the prefix of the FMU's calls.
    fn version(&self) -> &'static str {
        match self.fmu.api {
            Api::Fmi2(_) => "fmi2",
            Api::Fmi3(_) => "fmi3",
        }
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

    /// `fmi2SetupExperiment` from `start_time`, without tolerance or stop time (FMI 3.0: the
    /// start time is kept for `fmi3EnterInitializationMode`).
    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), String> {
        self.alive("fmi2SetupExperiment")?;
        self.start_time = start_time;
        let s = match &self.fmu.api {
            // SAFETY: a live instance of this FMU.
            Api::Fmi2(api) => unsafe {
                (api.setup_experiment)(self.component, 0, 0.0, start_time, 0, 0.0)
            },
            Api::Fmi3(_) => OK,
        };
        self.check("fmi2SetupExperiment", s)
    }

    /// `fmi2EnterInitializationMode` (`fmi3EnterInitializationMode` with the start time).
    pub fn enter_initialization_mode(&mut self) -> Result<(), String> {
        let call = self.call_of("fmi2EnterInitializationMode", "fmi3EnterInitializationMode");
        self.alive(call)?;
        let s = match &self.fmu.api {
            // SAFETY: a live instance of this FMU.
            Api::Fmi2(api) => unsafe { (api.enter_initialization_mode)(self.component) },
            // SAFETY: as above.
            Api::Fmi3(api) => unsafe {
                (api.enter_initialization_mode)(
                    self.component,
                    false,
                    0.0,
                    self.start_time,
                    false,
                    0.0,
                )
            },
        };
        self.check(call, s)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), String> {
        let call = self.call_of("fmi2ExitInitializationMode", "fmi3ExitInitializationMode");
        self.alive(call)?;
        let s = match &self.fmu.api {
            // SAFETY: a live instance of this FMU.
            Api::Fmi2(api) => unsafe { (api.exit_initialization_mode)(self.component) },
            // SAFETY: as above.
            Api::Fmi3(api) => unsafe { (api.exit_initialization_mode)(self.component) },
        };
        self.check(call, s)
    }

    /// `fmi2SetReal` (`fmi3SetFloat64`) of `values` at `references` (the same length).
    pub fn set_real(&mut self, references: &[u32], values: &[f64]) -> Result<(), String> {
        let call = self.call_of("fmi2SetReal", "fmi3SetFloat64");
        self.alive(call)?;
        assert_eq!(references.len(), values.len(), "one value per reference");
        let (r, n, v) = (references.as_ptr(), references.len(), values.as_ptr());
        let s = match &self.fmu.api {
            // SAFETY: a live instance; the arrays hold `n` elements each.
            Api::Fmi2(api) => unsafe { (api.set_real)(self.component, r, n, v) },
            // SAFETY: as above (scalars: one value per reference).
            Api::Fmi3(api) => unsafe { (api.set_float64)(self.component, r, n, v, n) },
        };
        self.check(call, s)
    }

    /// `fmi2GetReal` (`fmi3GetFloat64`) of `references` into `values` (the same length).
    pub fn get_real(&mut self, references: &[u32], values: &mut [f64]) -> Result<(), String> {
        let call = self.call_of("fmi2GetReal", "fmi3GetFloat64");
        self.alive(call)?;
        assert_eq!(references.len(), values.len(), "one value per reference");
        let (r, n, v) = (references.as_ptr(), references.len(), values.as_mut_ptr());
        let s = match &self.fmu.api {
            // SAFETY: a live instance; the arrays hold `n` elements each.
            Api::Fmi2(api) => unsafe { (api.get_real)(self.component, r, n, v) },
            // SAFETY: as above (scalars: one value per reference).
            Api::Fmi3(api) => unsafe { (api.get_float64)(self.component, r, n, v, n) },
        };
        self.check(call, s)
    }

    /// `fmi2DoStep` from `time` over `step`. An FMI 3.0 FMU that asks to end the simulation
    /// (`terminateSimulation`) is an error at the time it reached.
    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        let call = self.call_of("fmi2DoStep", "fmi3DoStep");
        self.alive(call)?;
        let (s, terminate, reached) = match &self.fmu.api {
            // SAFETY: a live instance of this FMU.
            Api::Fmi2(api) => unsafe { ((api.do_step)(self.component, time, step, 1), false, 0.0) },
            // SAFETY: as above; the flags are this frame's.
            Api::Fmi3(api) => unsafe {
                let (mut event, mut terminate, mut early, mut reached) = (false, false, false, 0.0);
                let s = (api.do_step)(
                    self.component,
                    time,
                    step,
                    true,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut reached,
                );
                (s, terminate, reached)
            },
        };
        self.check(call, s)?;
        if terminate {
            return Err(format!(
                "FMU {} (instance `{}`): {call} asks to end the simulation at t = {reached} s",
                self.fmu.path.display(),
                self.name
            ));
        }
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), String> {
        let call = self.call_of("fmi2Terminate", "fmi3Terminate");
        self.alive(call)?;
        let s = match &self.fmu.api {
            // SAFETY: a live instance of this FMU.
            Api::Fmi2(api) => unsafe { (api.terminate)(self.component) },
            // SAFETY: as above.
            Api::Fmi3(api) => unsafe { (api.terminate)(self.component) },
        };
        self.check(call, s)
    }

    /// The call's name in the FMU's version: `fmi2` in FMI 2.0, `fmi3` in FMI 3.0.
    fn call_of(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str {
        match self.fmu.api {
            Api::Fmi2(_) => fmi2,
            Api::Fmi3(_) => fmi3,
        }
    }
}

impl Drop for FmuInstance {
    fn drop(&mut self) {
        if !self.fatal && !self.component.is_null() {
            match &self.fmu.api {
                // SAFETY: a live instance of this FMU, freed once.
                Api::Fmi2(api) => unsafe { (api.free_instance)(self.component) },
                // SAFETY: as above.
                Api::Fmi3(api) => unsafe { (api.free_instance)(self.component) },
            }
        }
    }
}
