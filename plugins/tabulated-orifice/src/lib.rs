//! # percussim example plugin: tabulated orifice
//!
//! A plugin is an ordinary Rust crate of type `cdylib` that depends on `percussim-core` only.
//! Each component type lives in its own small file, written exactly like a built-in: metadata
//! ([`percussim_core::network::ComponentInfo`]), a constructor, and an implementation of
//! [`percussim_core::network::Component`], registered with `inventory::submit!`. The single
//! `export_plugin!` line below turns every registration of the crate into a plugin type.
//!
//! Build it with `cargo build -p percussim-plugin-tabulated-orifice` and load
//! `target/debug/libpercussim_plugin_tabulated_orifice.so` with `percussim run --plugin PATH`,
//! `[plugins] paths = [...]` in a model, or a directory in `PERCUSSIM_PLUGIN_PATH`.
//!
//! Types:
//! - `plugin.tabulated_orifice` (Q): an orifice with a user-defined characteristic `q(Δp)`.
//! - `plugin.turbulent_orifice` (Q): a copy of the built-in `hydraulic.turbulent_orifice`, for
//!   measuring the cost of the plugin boundary against the built-in.

mod tabulated;
mod turbulent;

percussim_core::export_plugin!(name = "tabulated-orifice");
