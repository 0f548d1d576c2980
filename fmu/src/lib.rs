//! percussim models as FMI 2.0 co-simulation FMUs (book: fmi.md).
//!
//! - [`fmi2`], [`fmi3`]: the FMU's shared library — the `fmi2*` and `fmi3*` C functions, each
//!   catching panics and reporting through the importer's logger. The library reads its model
//!   from the FMU's `resources/model.toml` when it is instantiated.
//! - [`description`]: the `modelDescription.xml` of a model's `[fmu]` interface.
//! - [`package`]: `percussim fmu export` — the FMU archive.
//! - [`info`]: `percussim fmu info` — an FMU's variables, read from its archive.
//! - [`import`]: FMI 2.0 co-simulation FMUs from elsewhere, loaded and stepped.

pub mod description;
pub mod fmi2;
pub mod fmi3;
mod handle;
pub mod import;
pub mod info;
mod instance;
pub mod package;

/// The registry every FMU builds its model with: the built-in components.
fn registry() -> percussim_core::registry::Registry {
    percussim_components::builtin_registry()
}

/// The instantiation token of a model text: the FMU's `guid`, which the library checks
/// against its own `resources/model.toml` (a stale or mixed archive is refused).
pub fn guid(model_text: &str) -> String {
    format!(
        "{{percussim-{:08x}-{:016x}}}",
        crc32fast::hash(model_text.as_bytes()),
        model_text.len()
    )
}
