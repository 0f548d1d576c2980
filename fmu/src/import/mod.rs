//! Importing FMI 2.0 and 3.0 co-simulation FMUs (book: fmi.md#importing-fmus):
//! [`ImportedFmu::open`] unpacks an archive, reads its `modelDescription.xml` and loads its
//! binary for this platform;
//! [`ImportedFmu::instantiate`] makes an [`FmuInstance`] that sets and gets real variables and
//! steps.
//!
//! Every failure is an error naming the FMU and the call or the variable: a file that is not
//! there or not a ZIP archive, a missing or malformed description, a description without
//! co-simulation, a missing binary (listing the binaries the archive has), a missing `fmi2*` or
//! `fmi3*` function, an instantiation the FMU refuses, and a call that returns an error or fatal
//! status (with the messages the FMU logged). The FMU's own messages reach the caller through
//! [`FmuInstance::take_messages`]; FMI 2.0's logger that collects them is C
//! (`src/import/logger.c`), since an FMI 2.0 FMU logs printf-style.

pub mod component;
mod fmi2_api;
mod fmi3_api;
mod instance;

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use instance::FmuInstance;

use crate::info::{FmuInfo, VariableInfo};
use fmi2_api::Fmi2Api;
use fmi3_api::Fmi3Api;

/// The platform folder of an FMI 2.0 and of an FMI 3.0 archive's binaries, and the library's
/// suffix.
const FMI2_PLATFORM: &str = "linux64";
const FMI3_PLATFORM: &str = "x86_64-linux";
const LIBRARY_SUFFIX: &str = ".so";
/// The largest archive entry unpacked (an FMU's binary and resources are megabytes).
const MAX_ENTRY_BYTES: u64 = 4 << 30;

/// An FMU, unpacked and loaded: its description and its library's functions. Instances share it
/// through an `Arc`; the unpacked folder is removed when the last is dropped.
pub struct ImportedFmu {
    /// The archive, as named.
    path: PathBuf,
    /// The description.
    info: FmuInfo,
    /// The co-simulation model identifier (the binary's name).
    model_identifier: String,
    /// The `fmi2*` or `fmi3*` functions, resolved once.
    api: Api,
    /// The library the functions live in (kept loaded while `api` is used).
    _library: libloading::Library,
    /// The unpacked archive (its `resources/` is the instances' resource location).
    unpacked: tempfile::TempDir,
}

impl std::fmt::Debug for ImportedFmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImportedFmu")
            .field("path", &self.path)
            .field("model", &self.info.model_name)
            .finish_non_exhaustive()
    }
}

/// The functions of the FMI version the FMU implements.
enum Api {
    Fmi2(Fmi2Api),
    Fmi3(Fmi3Api),
}

impl ImportedFmu {
    /// Opens the FMU at `path`: reads its description, unpacks it into a temporary folder and
    /// loads its FMI 2.0 or 3.0 co-simulation binary for this platform.
    pub fn open(path: &Path) -> Result<Arc<ImportedFmu>, String> {
        let at = path.display().to_string();
        let info = crate::info::read(path)?;
        let fmi3 = match info.fmi_version.as_str() {
            "2.0" => false,
            v if v.starts_with("3.") => true,
            v => {
                return Err(format!(
                    "{at}: FMI {v}: FMI 2.0 and 3.0 FMUs can be imported"
                ))
            }
        };
        let Some(model_identifier) = info.cosimulation.clone() else {
            return Err(format!(
                "{at}: the FMU has no <CoSimulation> (model exchange FMUs cannot be imported)"
            ));
        };
        let unpacked = tempfile::Builder::new()
            .prefix("percussim-fmu-import-")
            .tempdir()
            .map_err(|e| format!("{at}: cannot make a folder to unpack it in: {e}"))?;
        unpack(path, unpacked.path()).map_err(|e| format!("{at}: {e}"))?;
        let binary = Path::new("binaries")
            .join(if fmi3 { FMI3_PLATFORM } else { FMI2_PLATFORM })
            .join(format!("{model_identifier}{LIBRARY_SUFFIX}"));
        let library_path = unpacked.path().join(&binary);
        if !library_path.is_file() {
            return Err(format!(
                "{at} has no binary for this platform: {} is not in the archive (it has: {})",
                binary.display(),
                binaries_in(unpacked.path())
            ));
        }
        // SAFETY: loading a library runs its initialisers; an FMU's binary is code the user
        // chose to run, as a plugin is.
        let library = unsafe { libloading::Library::new(&library_path) }
            .map_err(|e| format!("{at}: cannot load {}: {e}", binary.display()))?;
        let api = if fmi3 {
            Fmi3Api::resolve(&library).map(Api::Fmi3)
        } else {
            Fmi2Api::resolve(&library).map(Api::Fmi2)
        }
        .map_err(|e| format!("{at}: {e}"))?;
        Ok(Arc::new(ImportedFmu {
            path: path.to_path_buf(),
            info,
            model_identifier,
            api,
            _library: library,
            unpacked,
        }))
    }

    /// The archive's path, as named.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The description.
    pub fn info(&self) -> &FmuInfo {
        &self.info
    }

    /// The co-simulation model identifier.
    pub fn model_identifier(&self) -> &str {
        &self.model_identifier
    }

    /// The variable named `name`, or an error naming the FMU and listing its variables.
    pub fn variable(&self, name: &str) -> Result<&VariableInfo, String> {
        self.info
            .variables
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| {
                let names: Vec<_> = self
                    .info
                    .variables
                    .iter()
                    .map(|v| v.name.as_str())
                    .collect();
                format!(
                    "{}: the FMU has no variable `{name}` (it has: {})",
                    self.path.display(),
                    names.join(", ")
                )
            })
    }

    /// The unpacked `resources/` folder as the FMU's version wants it: FMI 2.0 a `file:` URI,
    /// FMI 3.0 a path with a trailing separator.
    fn resource_location(&self) -> String {
        let folder = self.unpacked.path().join("resources");
        match self.api {
            Api::Fmi2(_) => format!("file://{}", folder.display()),
            Api::Fmi3(_) => format!("{}/", folder.display()),
        }
    }
}

/// Unpacks the archive at `path` into `dir`, refusing entries that would land outside it and
/// entries beyond [`MAX_ENTRY_BYTES`].
fn unpack(path: &Path, dir: &Path) -> Result<(), String> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot open it: {e}"))?;
    let mut zip =
        zip::ZipArchive::new(file).map_err(|e| format!("not an FMU (a ZIP archive): {e}"))?;
    for i in 0..zip.len() {
        let mut entry = zip
            .by_index(i)
            .map_err(|e| format!("entry {i} cannot be read: {e}"))?;
        let Some(relative) = entry.enclosed_name() else {
            return Err(format!(
                "entry `{}` would unpack outside the FMU's folder",
                entry.name()
            ));
        };
        if entry.size() > MAX_ENTRY_BYTES {
            return Err(format!(
                "entry `{}` claims {} bytes (at most {MAX_ENTRY_BYTES})",
                entry.name(),
                entry.size()
            ));
        }
        let target = dir.join(relative);
        if entry.is_dir() {
            std::fs::create_dir_all(&target)
                .map_err(|e| format!("cannot unpack `{}`: {e}", entry.name()))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("cannot unpack `{}`: {e}", entry.name()))?;
        }
        let mut out = std::fs::File::create(&target)
            .map_err(|e| format!("cannot unpack `{}`: {e}", entry.name()))?;
        std::io::copy(&mut (&mut entry).take(MAX_ENTRY_BYTES), &mut out)
            .map_err(|e| format!("cannot unpack `{}`: {e}", entry.name()))?;
    }
    Ok(())
}

/// The files under `binaries/` of an unpacked archive, for an error message.
fn binaries_in(dir: &Path) -> String {
    let mut found = Vec::new();
    let root = dir.join("binaries");
    if let Ok(platforms) = std::fs::read_dir(&root) {
        for platform in platforms.flatten() {
            if let Ok(files) = std::fs::read_dir(platform.path()) {
                for file in files.flatten() {
                    if let Ok(relative) = file.path().strip_prefix(dir) {
                        found.push(relative.display().to_string());
                    }
                }
            }
        }
    }
    found.sort();
    if found.is_empty() {
        "no binaries".into()
    } else {
        found.join(", ")
    }
}
