//! What an FMI instance handle points at, for both FMI versions: the [`Instance`], the
//! importer's logger, and the guard every entry point runs its body under.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use crate::instance::{Instance, Phase};

/// `fmi2OK` / `fmi3OK`.
pub const OK: c_int = 0;
/// `fmi2Warning` / `fmi3Warning`.
pub const WARNING: c_int = 1;
/// `fmi2Discard` / `fmi3Discard`.
pub const DISCARD: c_int = 2;
/// `fmi2Error` / `fmi3Error`.
pub const ERROR: c_int = 3;
/// `fmi2Fatal` / `fmi3Fatal`.
pub const FATAL: c_int = 4;

/// FMI 2.0's logger: `(env, instanceName, status, category, message, ...)`, printf-style.
pub type Fmi2Logger = Option<
    unsafe extern "C" fn(
        env: *mut c_void,
        instance_name: *const c_char,
        status: c_int,
        category: *const c_char,
        message: *const c_char,
        ...
    ),
>;

/// FMI 3.0's logger: `(env, status, category, message)`.
pub type Fmi3Logger = Option<
    unsafe extern "C" fn(
        env: *mut c_void,
        status: c_int,
        category: *const c_char,
        message: *const c_char,
    ),
>;

/// The importer's logger, as its FMI version calls it.
pub enum Logger {
    /// FMI 2.0, with the instance's name.
    Fmi2(Fmi2Logger, *mut c_void, CString),
    /// FMI 3.0.
    Fmi3(Fmi3Logger, *mut c_void),
}

/// An instance handle's target.
pub struct Handle {
    /// The instance (`None` once it could not be made).
    pub instance: Option<Instance>,
    /// Where messages go.
    pub logger: Logger,
    /// Whether `OK` messages are logged too (errors always are).
    pub logging_on: bool,
}

impl Handle {
    /// Sends `message` to the importer's logger.
    pub fn log(&self, status: c_int, message: &str) {
        if status == OK && !self.logging_on {
            return;
        }
        let category = match status {
            OK => c"logAll",
            WARNING => c"logStatusWarning",
            DISCARD => c"logStatusDiscard",
            ERROR => c"logStatusError",
            _ => c"logStatusFatal",
        };
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        match &self.logger {
            // SAFETY: the importer's logger for this instance; "%s" with one C string.
            Logger::Fmi2(Some(log), env, name) => unsafe {
                log(
                    *env,
                    name.as_ptr(),
                    status,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    text.as_ptr(),
                )
            },
            // SAFETY: the importer's logger for this instance.
            Logger::Fmi3(Some(log), env) => unsafe {
                log(*env, status, category.as_ptr(), text.as_ptr())
            },
            _ => {}
        }
    }
}

/// Runs `body` on the instance behind `c`: a null handle is an error; an `Err` is logged as an
/// error naming `call`; a panic is fatal (logged, and the instance is failed).
pub fn with_instance(
    c: *mut c_void,
    call: &str,
    body: impl FnOnce(&mut Instance) -> Result<c_int, String>,
) -> c_int {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null instance is a handle this library returned from an instantiate call
    // and the importer has not freed (FMI: valid until the free call).
    let handle = unsafe { &mut *(c as *mut Handle) };
    let Some(instance) = handle.instance.as_mut() else {
        handle.log(ERROR, &format!("{call}: the instance is not usable"));
        return ERROR;
    };
    match catch_unwind(AssertUnwindSafe(|| body(instance))) {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            handle.log(ERROR, &format!("{call}: {message}"));
            ERROR
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into());
            if let Some(i) = handle.instance.as_mut() {
                i.phase = Phase::Failed;
            }
            handle.log(FATAL, &format!("{call}: internal error: {what}"));
            FATAL
        }
    }
}

/// Makes an instance of the model in `resources` (a directory holding `model.toml`), checking
/// `token` against it; the handle, or null after logging why.
pub fn instantiate(
    call: &str,
    logger: Logger,
    logging_on: bool,
    token: &str,
    resources: Result<PathBuf, String>,
) -> *mut c_void {
    let mut handle = Box::new(Handle {
        instance: None,
        logger,
        logging_on,
    });
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Instance, String> {
        let path = resources?.join("model.toml");
        let source = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read the FMU's model {}: {e}", path.display()))?;
        let own = crate::guid(&source);
        if token != own {
            return Err(format!(
                "the instantiation token (GUID) {token} is not this FMU's ({own}): the modelDescription.xml and resources/model.toml are from different exports"
            ));
        }
        let model = percussim_core::model::Model::parse(source, path.display().to_string())
            .map_err(|e| format!("the FMU's model does not parse: {e}"))?;
        let resources = path.parent().unwrap_or(&path);
        let registry = crate::package::registry_with_packed_plugins(resources)?;
        let remote = crate::package::remote_structure_of(resources)?;
        Instance::new(model, registry, remote)
    }));
    match made {
        Ok(Ok(instance)) => {
            handle.instance = Some(instance);
            Box::into_raw(handle) as *mut c_void
        }
        Ok(Err(message)) => {
            handle.log(ERROR, &format!("{call}: {message}"));
            std::ptr::null_mut()
        }
        Err(_) => {
            handle.log(FATAL, &format!("{call}: internal error (a panic)"));
            std::ptr::null_mut()
        }
    }
}

/// Frees a handle from [`instantiate`].
///
/// # Safety
/// `c` is null or a handle from [`instantiate`] not freed before.
pub unsafe fn free(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: as the caller promises.
        let handle = unsafe { Box::from_raw(c as *mut Handle) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(handle)));
    }
}

/// Sets whether `OK` messages are logged.
pub fn set_logging(c: *mut c_void, on: bool) -> c_int {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: as in `with_instance`.
    let handle = unsafe { &mut *(c as *mut Handle) };
    handle.logging_on = on;
    OK
}

/// The path of a `file:` URI (`file:///a/b`, `file:/a/b`, `file://localhost/a/b`), decoded.
pub fn path_of_uri(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .ok_or_else(|| format!("the resource location `{uri}` is not a file: URI"))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap_or("");
            if let Ok(b) = u8::from_str_radix(hex, 16) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    Ok(PathBuf::from(String::from_utf8_lossy(&out).into_owned()))
}

/// A C string argument, or `""` for null.
///
/// # Safety
/// `s` is null or a NUL-terminated string.
pub unsafe fn text(s: *const c_char) -> String {
    if s.is_null() {
        String::new()
    } else {
        // SAFETY: as the caller promises.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// Reads `n` value references and hands each, with its position, to `each`.
///
/// # Safety
/// `vr` holds `n` value references when `n > 0`.
pub unsafe fn for_each_reference(
    vr: *const u32,
    n: usize,
    mut each: impl FnMut(usize, u32) -> Result<(), String>,
) -> Result<(), String> {
    if n == 0 {
        return Ok(());
    }
    if vr.is_null() {
        return Err("a null value-reference array".into());
    }
    // SAFETY: as the caller promises.
    let refs = unsafe { std::slice::from_raw_parts(vr, n) };
    for (k, &r) in refs.iter().enumerate() {
        each(k, r)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::path_of_uri;
    use std::path::PathBuf;

    #[test]
    fn file_uris_become_paths() {
        assert_eq!(
            path_of_uri("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
        assert_eq!(path_of_uri("file:/x/y").unwrap(), PathBuf::from("/x/y"));
        assert_eq!(
            path_of_uri("file://localhost/x").unwrap(),
            PathBuf::from("/x")
        );
        assert!(path_of_uri("http://x").is_err());
    }
}
