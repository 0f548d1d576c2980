//! # @CRATE@: a percussim plugin
//!
//! `@TYPE@` (@KIND_LABEL@), in [`@MODULE@`].
//!
//! The one `export_plugin!` line below exports every type the crate registers with
//! `percussim_core::inventory::submit!`, components and laws alike.

pub mod @MODULE@;

percussim_core::export_plugin!(name = "@CRATE@");
