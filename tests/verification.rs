//! Verification of percussim against analytical solutions (DOMAIN.md §8).
//!
//! One test binary; each module is one subsystem.

mod docs;
mod hammer;
mod network;
mod plugins;
mod structure;
