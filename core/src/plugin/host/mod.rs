//! The host side: opening a plugin library, checking it, and adding its types to a registry
//! (component types in [`components`], law types in [`laws`]).

mod components;
mod elf;
mod laws;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use abi_stable::library::{lib_header_from_path, LibHeader};

use super::abi::PluginRootRef;
use super::{INTERFACE_SYMBOL, PLUGIN_INTERFACE_VERSION};
use crate::registry::{LawFactory, NameClash, Origin, Registry};

pub use components::{PluginBatch, PluginComponent, PluginType};

pub use laws::PluginLawType;

/// Why a plugin could not be loaded. `Display` gives the short message for a user.
#[derive(Debug, thiserror::Error)]
pub enum PluginError {
    /// The file is not a loadable library (missing, not ELF, wrong architecture, ...).
    #[error("cannot load `{file}`: {message}")]
    NotLoadable {
        /// The file.
        file: String,
        /// What the dynamic loader said.
        message: String,
    },
    /// A library without the `PERCUSSIM_PLUGIN_INTERFACE` symbol.
    #[error("`{file}` is not a percussim plugin (no PERCUSSIM_PLUGIN_INTERFACE symbol)")]
    NotAPlugin {
        /// The file.
        file: String,
    },
    /// A plugin built against another interface version.
    #[error(
        "`{file}` was built against percussim plugin interface v{found}; this program expects \
         v{expected}. Rebuild the plugin against this program's percussim-core {core_version} \
         (`percussim --version --verbose` shows its source)."
    )]
    InterfaceMismatch {
        /// The file.
        file: String,
        /// The plugin's interface version.
        found: u32,
        /// This program's interface version.
        expected: u32,
        /// This program's percussim-core version.
        core_version: &'static str,
    },
    /// The interface numbers agree but `abi_stable`'s layout or version check failed.
    #[error(
        "`{file}` does not match this program's plugin ABI: {cause}. Both say interface \
         v{expected}{versions}, but the layouts differ (layout hash {plugin_hash:#018x} in the \
         plugin, {host_hash:#018x} here): the plugin was built from other percussim-core sources. Rebuild it \
         against this program's (`percussim --version --verbose` shows their path); --verbose \
         adds the layout report."
    )]
    Incompatible {
        /// The file.
        file: String,
        /// The first difference, in one line, naming the type.
        cause: String,
        /// The interface version both claim.
        expected: u32,
        /// `" and percussim-core X"` when both sides have the same percussim-core version, else
        /// `" (percussim-core X here, Y in the plugin)"`.
        versions: String,
        /// The plugin's layout hash ([`super::layout::hash_of`] of its root module's layout).
        plugin_hash: u64,
        /// This program's layout hash ([`super::layout_hash`]).
        host_hash: u64,
        /// `abi_stable`'s full report (long; show it on request only).
        details: String,
    },
    /// A type name of the plugin is taken.
    #[error(transparent)]
    NameClash(#[from] NameClash),
    /// `PERCUSSIM_PLUGIN_PATH` names something that is not a readable directory.
    #[error("PERCUSSIM_PLUGIN_PATH names `{dir}`, which cannot be read: {message}")]
    BadSearchPath {
        /// The entry.
        dir: String,
        /// What went wrong.
        message: String,
    },
}

impl PluginError {
    /// The long report behind the short message, if any (`--verbose`).
    pub fn details(&self) -> Option<&str> {
        match self {
            PluginError::Incompatible { details, .. } => Some(details),
            _ => None,
        }
    }
}

/// What was loaded from one plugin library.
#[derive(Clone, Debug)]
pub struct LoadedPlugin {
    /// The file (canonical path).
    pub path: PathBuf,
    /// The plugin's name.
    pub name: String,
    /// The plugin's version.
    pub version: String,
    /// The component types it added.
    pub component_types: Vec<String>,
    /// The law types (contact laws, wear laws, gap parametrisers) it added.
    pub law_types: Vec<&'static str>,
}

/// Opens `path`, checks its interface version (a plain symbol) and then its layout
/// (`abi_stable`), and returns its root module. The library is never unloaded.
fn open(path: &Path) -> Result<(PluginRootRef, String), PluginError> {
    let file = path.display().to_string();
    let canonical = std::fs::canonicalize(path).map_err(|e| PluginError::NotLoadable {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let file = canonical.display().to_string();
    // A truncated library would be mapped past its end and die of SIGBUS inside `dlopen`.
    elf::check_elf_file(&canonical).map_err(|message| PluginError::NotLoadable {
        file: file.clone(),
        message,
    })?;
    // SAFETY: loading a library runs its initialisers; plugins are trusted code by design.
    let library =
        unsafe { libloading::Library::new(&canonical) }.map_err(|e| PluginError::NotLoadable {
            file: file.clone(),
            message: dl_message(&e, &canonical),
        })?;
    // SAFETY: the symbol, when present, is the `u32` static `export_plugin!` emits.
    let found = unsafe {
        match library.get::<*const u32>(INTERFACE_SYMBOL) {
            Ok(symbol) => **symbol,
            Err(_) => return Err(PluginError::NotAPlugin { file }),
        }
    };
    // Plugins are never unloaded: their code and static data back the registry's entries.
    std::mem::forget(library);
    if found != PLUGIN_INTERFACE_VERSION {
        return Err(PluginError::InterfaceMismatch {
            file,
            found,
            expected: PLUGIN_INTERFACE_VERSION,
            core_version: env!("CARGO_PKG_VERSION"),
        });
    }
    let header: &'static LibHeader =
        lib_header_from_path(&canonical).map_err(|e| PluginError::NotLoadable {
            file: file.clone(),
            message: format!("no usable abi_stable library header: {e}"),
        })?;
    match header.init_root_module::<PluginRootRef>() {
        Ok(root) => Ok((root, file)),
        Err(e) => Err(incompatible(file, header, e.to_string())),
    }
}

/// The error of a library whose interface number is this program's but whose layout is not.
fn incompatible(file: String, header: &'static LibHeader, details: String) -> PluginError {
    let plugin_layout = header.layout();
    let cause = super::layout::layout_mismatch(plugin_layout).unwrap_or_else(|| {
        // Not a layout difference (e.g. abi_stable's own version check): its first line.
        details
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("the layout check failed")
            .trim()
            .to_string()
    });
    let core_version = env!("CARGO_PKG_VERSION");
    let plugin_core = header.version_strings().version.as_str();
    let versions = if plugin_core == core_version {
        format!(" and percussim-core {core_version}")
    } else {
        format!(" (percussim-core {core_version} here, {plugin_core} in the plugin)")
    };
    PluginError::Incompatible {
        file,
        cause,
        expected: PLUGIN_INTERFACE_VERSION,
        versions,
        plugin_hash: plugin_layout.map_or(0, super::layout::hash_of),
        host_hash: super::layout::layout_hash(),
        details,
    }
}

/// The loader's message, without the path `dlerror` puts in front of it.
fn dl_message(e: &libloading::Error, path: &Path) -> String {
    use std::error::Error;
    let message = e
        .source()
        .map(|s| s.to_string())
        .unwrap_or_else(|| e.to_string());
    let prefix = format!("{}: ", path.display());
    message
        .strip_prefix(&prefix)
        .map(str::to_string)
        .unwrap_or(message)
}

/// Loads the plugin at `path` and adds its component and law types to `registry`.
///
/// Nothing is added when any of its type names is taken (the error names both origins).
pub fn load_plugin(registry: &mut Registry, path: &Path) -> Result<LoadedPlugin, PluginError> {
    let (root, file) = open(path)?;
    let origin = Origin::Plugin(file.clone());
    let types = (root.component_types())();
    let laws = (root.law_types())();
    let names = types
        .iter()
        .map(|t| t.type_name.as_str())
        .chain(laws.iter().map(|l| l.type_name.as_str()));
    for name in names {
        registry.check_free(name, &origin)?;
    }
    let file: Arc<str> = Arc::from(file.as_str());
    let mut names = Vec::new();
    for (index, t) in types.iter().enumerate() {
        let plugin_type = Arc::new(PluginType {
            root,
            index,
            file: file.clone(),
            info: Arc::new(t.to_info()),
        });
        names.push(plugin_type.info.type_name.to_string());
        registry.add_type(plugin_type, origin.clone())?;
    }
    let mut law_names = Vec::new();
    for (index, l) in laws.iter().enumerate() {
        let law = PluginLawType::new(root, index, file.clone(), l);
        let info = law.info;
        registry.add_law(info, LawFactory::Dynamic(Arc::new(law)), origin.clone())?;
        law_names.push(info.type_name);
    }
    Ok(LoadedPlugin {
        path: PathBuf::from(&*file),
        name: root.name().to_string(),
        version: root.version().to_string(),
        component_types: names,
        law_types: law_names,
    })
}

impl Registry {
    /// Loads the plugin library at `path` and adds its component and law types
    /// ([`load_plugin`]).
    ///
    /// Nothing is added when it fails: not a loadable library, not a percussim plugin, another
    /// interface version, a failed layout check, or a type name already taken (built-in or
    /// another plugin, or the same plugin loaded twice).
    pub fn load_plugin(&mut self, path: &Path) -> Result<LoadedPlugin, PluginError> {
        load_plugin(self, path)
    }
}

/// The plugin files named by `PERCUSSIM_PLUGIN_PATH` (a list of directories, separated as the
/// platform separates `PATH`: `:`, or `;` on Windows): every library in each
/// ([`is_library_file`]), sorted by name within a directory. Unset or empty: none.
pub fn plugins_from_env() -> Result<Vec<PathBuf>, PluginError> {
    match std::env::var_os(super::PLUGIN_PATH_VAR) {
        Some(value) => plugins_in_search_path(&value.to_string_lossy()),
        None => Ok(Vec::new()),
    }
}

/// Whether `path` is named like a dynamic library of this platform: it ends in
/// [`std::env::consts::DLL_SUFFIX`] (`.so` on Linux, `.dylib` on macOS, `.dll` on Windows).
pub fn is_library_file(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e == std::env::consts::DLL_EXTENSION)
}

/// The file name cargo gives the library of a `cdylib` crate `crate_name` on this platform:
/// `lib<name>.so`, `lib<name>.dylib` or `<name>.dll` (`-` in the crate name becomes `_`).
pub fn library_file_name(crate_name: &str) -> String {
    format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        crate_name.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    )
}

/// The libraries ([`is_library_file`]) in a list of directories separated as `PATH` is
/// (empty entries are skipped).
pub fn plugins_in_search_path(search_path: &str) -> Result<Vec<PathBuf>, PluginError> {
    let mut files = Vec::new();
    for dir in std::env::split_paths(search_path).filter(|d| !d.as_os_str().is_empty()) {
        let bad = |e: std::io::Error| PluginError::BadSearchPath {
            dir: dir.display().to_string(),
            message: e.to_string(),
        };
        let mut here: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(bad)?
            .filter_map(|entry| entry.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && is_library_file(p))
            .collect();
        here.sort();
        files.extend(here);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn library_names_follow_the_platform() {
        let name = library_file_name("my-plugin");
        assert!(name.contains("my_plugin"), "{name}");
        assert!(is_library_file(Path::new(&name)), "{name}");
        assert!(!is_library_file(Path::new("model.toml")));
        #[cfg(target_os = "linux")]
        assert_eq!(name, "libmy_plugin.so");
    }
}
