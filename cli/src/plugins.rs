//! The registry the commands use: built-ins plus plugins from `PERCUSSIM_PLUGIN_PATH`,
//! `--plugin` and the model's `[plugins] paths`, in that order.

use std::path::PathBuf;
use std::sync::OnceLock;

use miette::miette;
use percussim_core::model::Model;
use percussim_core::plugin::{plugins_from_env, PluginError};
use percussim_core::registry::Registry;

use crate::diagnostics::model_report;

/// Options every command takes (global: they may stand before or after the subcommand).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct PluginArgs {
    /// Load component types from a plugin library (repeatable). Plugins are also loaded from a
    /// model's `[plugins] paths` and from every `*.so` in the `:`-separated directories of
    /// PERCUSSIM_PLUGIN_PATH.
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

fn report(error: &PluginError) -> miette::Report {
    if args().verbose {
        if let Some(details) = error.details() {
            eprintln!("{details}");
        }
    }
    miette!("{error}")
}

/// The built-in registry plus every plugin named for this run (for `model`, when given).
pub fn registry(model: Option<&Model>) -> miette::Result<Registry> {
    let mut registry = percussim_components::builtin_registry();
    let from_env = plugins_from_env().map_err(|e| report(&e))?;
    for path in from_env.iter().chain(&args().plugins) {
        registry.load_plugin(path).map_err(|e| report(&e))?;
    }
    if let Some(model) = model {
        for (i, path) in model.plugin_paths().iter().enumerate() {
            if let Err(e) = registry.load_plugin(path) {
                let _ = report(&e);
                return Err(model_report(model.plugin_error(i, &e)));
            }
        }
    }
    Ok(registry)
}
