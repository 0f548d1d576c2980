//! # percussim example plugin: aerated cavity
//!
//! `plugin.aerated_volume` (C): a TLM fluid volume whose effective bulk modulus follows the
//! pressure, as in an oil with entrained air. See [`aerated_volume`] for the equations and the
//! scheme. Like every plugin, it is written against the same `Component` trait and metadata as
//! the built-ins and exported with one `export_plugin!` line.

pub mod aerated_volume;

percussim_core::export_plugin!(name = "aerated-cavity");
