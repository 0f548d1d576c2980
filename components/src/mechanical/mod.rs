//! Mechanical (translational) components (force / velocity ports).

pub mod fixed;
pub mod mass;
pub mod spring;
