//! # percussim-core
//!
//! The SDK of percussim, a co-simulation tool for hydraulic percussion units (hydraulic hammers,
//! rock drills): a 1D fluid network solved by transmission line modelling (TLM), the component
//! traits and registry, the model format, results I/O and analysis.
//!
//! Start with [`network`] (nodes, the [`network::Component`] trait, assembly and the scheduler),
//! [`registry`] (the table of component types) and [`model`] (TOML model files).

pub mod analysis;
pub mod checkpoint;
pub mod cosim;
pub mod model;
pub mod network;
pub mod physics;
pub mod plugin;
pub mod reference;
pub mod registry;
pub mod results;
pub mod structure;

pub use inventory;
