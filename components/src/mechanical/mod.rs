//! Mechanical (translational) components (force / velocity ports).
//!
//! Sign convention (book: theory/tlm.md#sign-convention): `F = c + Zc·v`, F compressive positive, v (and x) positive out
//! of the node's Q-type component into its C-type component.

pub mod damper;
pub mod fixed;
pub mod force_source;
pub mod interface_c;
pub mod mass;
pub mod position_sensor;
pub mod spring;
pub mod velocity_sensor;
