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
         v{expected}. Rebuild the plugin against percussim-core {core_version}."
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
        "`{file}` does not match this program's plugin ABI although both say interface v{expected} \
         (layout check failed). Rebuild the plugin against percussim-core {core_version}; run with \
         --verbose for the layout report."
    )]
    Incompatible {
        /// The file.
        file: String,
        /// The interface version both claim.
        expected: u32,
        /// This program's percussim-core version.
        core_version: &'static str,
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
    let incompatible = |details: String| PluginError::Incompatible {
        file: file.clone(),
        expected: PLUGIN_INTERFACE_VERSION,
        core_version: env!("CARGO_PKG_VERSION"),
        details,
    };
    let header: &'static LibHeader =
        lib_header_from_path(&canonical).map_err(|e| incompatible(e.to_string()))?;
    let root = header
        .init_root_module::<PluginRootRef>()
        .map_err(|e| incompatible(e.to_string()))?;
    Ok((root, file))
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

/// The plugin files named by `PERCUSSIM_PLUGIN_PATH` (a `:`-separated list of directories):
/// every `*.so` in each, sorted by name within a directory. Unset or empty: none.
pub fn plugins_from_env() -> Result<Vec<PathBuf>, PluginError> {
    match std::env::var_os(super::PLUGIN_PATH_VAR) {
        Some(value) => plugins_in_search_path(&value.to_string_lossy()),
        None => Ok(Vec::new()),
    }
}

/// The `*.so` files in a `:`-separated list of directories (empty entries are skipped).
pub fn plugins_in_search_path(search_path: &str) -> Result<Vec<PathBuf>, PluginError> {
    let mut files = Vec::new();
    for dir in search_path.split(':').filter(|d| !d.is_empty()) {
        let bad = |e: std::io::Error| PluginError::BadSearchPath {
            dir: dir.to_string(),
            message: e.to_string(),
        };
        let mut here: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(bad)?
            .filter_map(|entry| entry.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "so"))
            .collect();
        here.sort();
        files.extend(here);
    }
    Ok(files)
}
