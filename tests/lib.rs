//! Shared helpers of the verification suite.

use percussim_core::model::{BuiltModel, Model};
use percussim_core::network::Recording;

/// Builds a model from TOML source with the built-in registry; panics with the model error.
pub fn build(source: &str) -> BuiltModel {
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(source, "test.toml").unwrap_or_else(|e| panic!("{e}"));
    model.build(&registry).unwrap_or_else(|e| panic!("{e}"))
}

/// Builds and runs a model to its stop time; returns the recording.
pub fn run(source: &str) -> Recording {
    let mut built = build(source);
    built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    built.simulation.recorder.recording
}

/// The error a model gives when built, as text (`file:line:col: message`).
pub fn build_error(source: &str) -> percussim_core::model::ModelError {
    let registry = percussim_components::builtin_registry();
    match Model::parse(source, "bad.toml").and_then(|m| m.build(&registry).map(|_| ())) {
        Ok(()) => panic!("model was accepted but should be refused"),
        Err(e) => e,
    }
}

/// Relative difference `|a/b − 1|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

/// The SDK book's concept chapter: its Rust samples compile as doc-tests of this crate.
#[doc = include_str!("../sdk-docs/src/concepts.md")]
pub mod book_concepts {}
