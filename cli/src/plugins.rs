//! The registry the commands use: built-ins plus plugins from `PERCUSSIM_PLUGIN_PATH`,
//! `--plugin` and the model's `[plugins] paths`, in that order.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use miette::miette;
use percussim_core::model::Model;
use percussim_core::plugin::{plugins_from_env, PluginError};
use percussim_core::registry::Registry;

use crate::diagnostics::model_report;

/// Options every command takes (global: they may stand before or after the subcommand).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct PluginArgs {
    /// Load component and law types from a plugin library (repeatable). Plugins are also loaded
    /// from a model's `[plugins] paths` and from every library (`*.so`; `*.dylib` on macOS,
    /// `*.dll` on Windows) in the directories of PERCUSSIM_PLUGIN_PATH (separated like PATH).
    #[arg(long = "plugin", value_name = "PATH", global = true)]
    pub plugins: Vec<PathBuf>,
    /// Longer reports (e.g. the ABI layout report of a plugin that fails its layout check).
    #[arg(long, global = true)]
    pub verbose: bool,
}

static ARGS: OnceLock<PluginArgs> = OnceLock::new();

/// Records the command line's plugin options (once, from `main`).
pub fn set_args(args: PluginArgs) {
    let _ = ARGS.set(args);
}

fn args() -> &'static PluginArgs {
    ARGS.get_or_init(PluginArgs::default)
}

/// True with `--verbose`.
pub fn verbose() -> bool {
    args().verbose
}

/// The short message (its first line says what is wrong); with `--verbose` followed by
/// `abi_stable`'s layout report, if any.
fn report(error: &PluginError) -> miette::Report {
    match error.details() {
        Some(details) if args().verbose => {
            miette!("{error}\n\nabi_stable's layout report:\n{details}")
        }
        _ => miette!("{error}"),
    }
}

/// Loads one plugin; a plugin that adds no type is loaded with a warning (its registrations
/// were forgotten, or live in a crate that is not linked in).
fn load(registry: &mut Registry, path: &Path) -> Result<(), PluginError> {
    let loaded = registry.load_plugin(path)?;
    if loaded.component_types.is_empty() && loaded.law_types.is_empty() {
        eprintln!(
            "warning: plugin `{}` ({}) registers no types: no `inventory::submit!` of a \
             ComponentRegistration or LawRegistration reached its `export_plugin!` crate",
            loaded.path.display(),
            loaded.name
        );
    }
    Ok(())
}

/// True when `path` names a library already loaded (by its canonical path: the same file named
/// twice, or through a symbolic link, is loaded once). A path that cannot be resolved is new: the
/// loader reports it.
fn seen_before(loaded: &mut HashSet<PathBuf>, path: &Path) -> bool {
    match std::fs::canonicalize(path) {
        Ok(canonical) => !loaded.insert(canonical),
        Err(_) => false,
    }
}

/// The built-in registry plus every plugin named for this run (for `model`, when given); a
/// library named more than once is loaded once.
pub fn registry(model: Option<&Model>) -> miette::Result<Registry> {
    let mut registry = percussim_fmu::import::component::builtin_registry_with_import();
    let mut loaded = HashSet::new();
    let from_env = plugins_from_env().map_err(|e| report(&e))?;
    for path in from_env.iter().chain(&args().plugins) {
        if seen_before(&mut loaded, path) {
            continue;
        }
        load(&mut registry, path).map_err(|e| report(&e))?;
    }
    if let Some(model) = model {
        for (i, path) in model.plugin_paths().iter().enumerate() {
            if seen_before(&mut loaded, path) {
                continue;
            }
            if let Err(e) = load(&mut registry, path) {
                let _ = report(&e);
                return Err(model_report(model.plugin_error(i, &e)));
            }
        }
    }
    Ok(registry)
}
