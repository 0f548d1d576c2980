//! The subcommands.

pub mod check;
pub mod components;
pub mod cosim;
pub mod fmu;
pub mod plot;
pub mod report;
pub mod restart;
pub mod run;
pub mod serve;
pub mod structure_run;
pub mod study;
pub mod sweep;

use std::path::Path;

use percussim_core::model::Model;

/// The reference model embedded in the binary (REF-200 hammer).
pub const DEFAULT_MODEL: &str = include_str!("../../../models/ref200.toml");
/// Its name in messages.
pub const DEFAULT_MODEL_NAME: &str = "ref200.toml (embedded)";

/// Loads a model file, or the embedded default.
pub fn load_model(path: Option<&Path>) -> miette::Result<Model> {
    match path {
        Some(p) => Model::load(p).map_err(crate::diagnostics::model_report),
        None => Model::parse(DEFAULT_MODEL, DEFAULT_MODEL_NAME)
            .map_err(crate::diagnostics::model_report),
    }
}
