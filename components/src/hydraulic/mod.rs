//! Hydraulic components (pressure / flow ports).

pub mod flow_source;
pub mod laminar_orifice;
pub mod line;
pub mod pressure_source;
pub mod tank;
pub mod turbulent_orifice;
pub mod volume;
