//! Verification of percussim against analytical solutions (book: theory/verification.md).
//!
//! One test binary; each module is one subsystem.

mod cosim;
mod docs;
mod hammer;
mod network;
mod plugins;
mod structure;
