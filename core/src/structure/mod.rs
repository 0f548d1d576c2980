//! Explicit finite-element structural solver (tracker issue 4).

// Kernels index several fixed-size arrays with one index (clearer than zips), and `!(x > 0.0)`
// deliberately rejects NaN as well as non-positive values.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
pub mod contact;
pub mod element;
pub mod error;
pub mod mesh;
pub mod mesher;
pub mod model;
pub mod rigid;
pub mod solver;
pub use contact::{ContactBatch, ContactLaw, PenaltyLaw};
pub use error::StructureError;
pub use mesh::Mesh;
pub use model::*;
pub use solver::{EnergyReport, PartEnergy, PartInfo, SectionSelection, Structure};
