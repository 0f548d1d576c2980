//! Hydraulic components (pressure / flow ports).

pub mod accumulator;
pub mod check_valve;
pub mod control_edge;
pub mod flow_source;
pub mod interface_c;
pub mod laminar_orifice;
pub mod line;
pub mod piston;
pub mod pressure_sensor;
pub mod pressure_source;
pub mod relief_valve;
pub mod sealing_gap;
pub mod spool_valve;
pub mod tank;
pub mod turbulent_orifice;
pub mod variable_orifice;
pub mod volume;
