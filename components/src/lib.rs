//! # percussim-components
//!
//! The built-in component library: hydraulic, mechanical and signal components, each in one small
//! file with its equations and their source. Every type registers itself with `inventory`; call
//! [`link`] once (the CLI and the tests do) so the linker keeps this crate's registrations, then
//! build the registry with [`percussim_core::registry::Registry::with_builtins`].

pub mod bench_models;
pub mod cosim;
pub mod hydraulic;
pub mod mechanical;
pub mod signal;

/// Keeps this crate linked so its `inventory` registrations reach the registry.
///
/// Returns the number of built-in component types.
pub fn link() -> usize {
    percussim_core::registry::Registry::with_builtins().len()
}

/// The registry of all built-in types.
pub fn builtin_registry() -> percussim_core::registry::Registry {
    link();
    percussim_core::registry::Registry::with_builtins()
}
