//! Shared physics: the closed-form TLM solutions and flow laws that several components (and
//! plugins) use. Every function names the equation it implements.

pub mod chamber;
pub mod hydraulics;
pub mod sealing_gap;
pub mod step_time;
