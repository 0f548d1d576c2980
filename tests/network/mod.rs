//! TLM network: components against analytical solutions, model-file errors.

mod batches;
mod checkpoint;
mod coupling;
mod hydraulic;
mod mechanical;
mod model_errors;
mod scheduler;
mod signal;
mod tlm_chain;
