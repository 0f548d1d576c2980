//! # percussim-components
//!
//! The built-in component library: hydraulic, mechanical and signal components, each in one small
//! file with its equations and their source. Every type registers itself with `inventory`; call
//! [`link`] once so the linker keeps this crate's registrations.
