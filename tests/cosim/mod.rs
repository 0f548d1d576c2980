//! Co-simulation of the network and the structure (book: theory/coupling.md): closed forms for cavity
//! and mechanical couplings, the energy audit of every coupling, multi-rate stepping, and the
//! located errors of bad `[[coupling]]` input.

mod common;
mod errors;
mod fsi;
mod half_model;
mod mechanical_coupling;
mod multi_rate;
mod rigid_equivalence;
mod rigid_oscillator;
mod stress_wave;
mod surface_pressure;
mod two_way_compliance;
