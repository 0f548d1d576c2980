//! The energy ledger: what the step accumulates for the energy balance.

use std::cell::Cell;

/// Kinetic energy per part and the running work and dissipation sums [J].
pub(crate) struct EnergyLedger {
    /// Kinetic energy per part at the last step.
    pub ke_part: Vec<f64>,
    /// Mass-damping dissipation per part.
    pub damp_part: Vec<f64>,
    pub gravity_work: f64,
    /// Work of prescribed-velocity reactions (constraints and `add_prescribed_velocity`).
    pub reaction_work: f64,
    pub discrete_energy: f64,
    /// Sum of the absolute values of all external work increments (the blow-up check's scale).
    pub abs_work: f64,
    /// Kinetic energy of the initial state.
    pub initial_energy: f64,
    /// Peak internal energy per part seen by the energy reports (the hourglass warning's
    /// reference; updated by `energy_report(&self)`, hence a `Cell`).
    pub peak_internal_part: Vec<Cell<f64>>,
}

impl EnergyLedger {
    pub fn new(parts: usize) -> Self {
        EnergyLedger {
            ke_part: vec![0.0; parts],
            damp_part: vec![0.0; parts],
            gravity_work: 0.0,
            reaction_work: 0.0,
            discrete_energy: 0.0,
            abs_work: 0.0,
            initial_energy: 0.0,
            peak_internal_part: vec![Cell::new(0.0); parts],
        }
    }
}
