//! `percussim study ...`: the seed's studies on a co-simulated model, each a set of runs of one
//! model file that differ in a few settings, with the tables and plots that compare them
//! (book: studies.md).

pub mod gaps;
pub mod wear;

pub use gaps::{gap_study, GapStudyArgs};
pub use wear::{wear_study, WearStudyArgs};
