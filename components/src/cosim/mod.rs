//! Co-simulation components: the network side of a coupling to the finite-element structure
//! (book: theory/coupling.md).
//!
//! - `cosim.cavity` (C): a fluid chamber one of whose walls is a structure cavity; the coupling
//!   acts on its wall port `W` as the Q-type side.
//! - `cosim.structure_signal` (S): a signal the coupling sets from the structure (a position, a
//!   velocity, a gap height, a section stress).

pub mod cavity;
pub mod structure_signal;
