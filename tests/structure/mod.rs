//! Verification of the explicit FE structural solver against analytical solutions.
//!
//! Bars use ν = 0: the hexahedral bar is then exactly one-dimensional (no lateral inertia, no
//! Poisson coupling), its dilatational speed equals the bar speed c0 = sqrt(E/ρ), and the 1D
//! elementary wave theory is the exact reference.

mod bar_impact;
mod cantilever;
mod cavity;
mod coarse_mesh_step;
pub(crate) mod common;
mod coupling;
mod curves;
mod discrete_damper;
mod discrete_mass;
mod discrete_spring;
mod discrete_stop;
mod energy;
mod friction;
mod gap_fit;
mod gmsh_import;
mod half_model;
mod history_outputs;
mod initial_velocity;
mod lame;
mod mass_scaling;
mod model_file;
pub(crate) mod oil_film;
mod output_times;
mod patch;
mod preload;
mod prescribed_velocity;
mod radiation;
mod resting_contact;
mod rigid_body;
mod shaft_rings;
mod soft_contact;
mod stable_step;
mod symmetry;
mod threads;
mod tie;
mod two_way_contact;
mod user_sets;
mod vtu_reader;
pub(crate) mod wear;
mod writer;
