//! The plugin SDK: loading, equivalence with built-ins, errors, panics, name clashes.
//!
//! The example plugins are built by [`build`] into `target/plugin-build` on first use.

pub mod build;
mod equivalence;
mod errors;
mod interface;
mod laws;

use std::path::Path;

use percussim_core::model::{BuiltModel, Model};
use percussim_core::network::Recording;
use percussim_core::registry::Registry;

/// The built-in registry plus the given plugins.
pub fn registry_with(plugins: &[&Path]) -> Registry {
    let mut registry = percussim_components::builtin_registry();
    for p in plugins {
        registry
            .load_plugin(p)
            .unwrap_or_else(|e| panic!("loading {}: {e}", p.display()));
    }
    registry
}

/// Builds a model with `registry`.
pub fn build_with(source: &str, registry: &Registry) -> BuiltModel {
    let model = Model::parse(source, "test.toml").unwrap_or_else(|e| panic!("{e}"));
    model.build(registry).unwrap_or_else(|e| panic!("{e}"))
}

/// Builds and runs a model with `registry`.
pub fn run_with(source: &str, registry: &Registry) -> Recording {
    let mut built = build_with(source, registry);
    built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    built.simulation.recorder.recording
}

/// The largest relative difference of column `name` between two recordings, relative to the
/// column's largest magnitude in `b`.
pub fn max_rel_diff(a: &Recording, b: &Recording, name_a: &str, name_b: &str) -> f64 {
    let (ca, cb) = (column(a, name_a), column(b, name_b));
    assert_eq!(ca.len(), cb.len());
    let scale = cb.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
    ca.iter()
        .zip(&cb)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs() / scale))
}

/// One column of a recording.
pub fn column(rec: &Recording, name: &str) -> Vec<f64> {
    let w = rec.names.len();
    let j = rec
        .names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {:?}", rec.names));
    rec.data.chunks(w).map(|row| row[j]).collect()
}
