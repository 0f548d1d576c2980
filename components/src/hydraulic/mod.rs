//! Hydraulic components (pressure / flow ports).

pub mod pressure_source;
pub mod turbulent_orifice;
pub mod volume;
