//! TLM network: components against analytical solutions, model-file errors.

mod hydraulic;
mod mechanical;
mod coupling;
mod model_errors;
mod scheduler;
mod signal;
