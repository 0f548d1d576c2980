//! Analysis of simulation results: the hammer quantities (impact energy, frequency, stroke,
//! power, efficiency), the energy audit, zero-phase filtering, and the normalisation of a
//! parameter study (book: theory/hammer-analysis.md).

pub mod audit;
pub mod filter;
pub mod hammer;
pub mod study;

pub use audit::{EnergyAudit, EnergyAuditObserver};
pub use hammer::{HammerAnalysisSpec, HammerObserver, HammerSummary};
pub use study::{normalise, reference_case, Normalised, StudyCase};

use serde::Serialize;

use crate::network::Simulation;

/// The hammer results of a finished (or stopped) run.
#[derive(Clone, Debug, Serialize)]
pub struct HammerResults {
    /// Impacts, frequency, energy, powers.
    pub summary: HammerSummary,
    /// The energy audit.
    pub energy_audit: EnergyAudit,
}

/// The hammer results of a simulation built from a model with an `[analysis]` table.
pub fn hammer_results(simulation: &Simulation) -> Option<HammerResults> {
    let hammer = simulation.observer::<HammerObserver>()?;
    let audit = simulation.observer::<EnergyAuditObserver>()?.audit();
    let spec = hammer.spec();
    let stress = match (
        &spec.tool_stress,
        spec.tool_area_m2,
        spec.tool_youngs_modulus_pa,
        spec.tool_density_kg_m3,
    ) {
        (Some(name), Some(a), Some(e), Some(rho)) => {
            // Kept whole also when the recorder streams its rows (the model asks for it).
            let rec = &simulation.recorder;
            rec.whole_column(name)
                .zip(rec.whole_column("time_s"))
                .map(|(sigma, time)| {
                    let times: Vec<f64> = hammer.all_impacts().iter().map(|i| i.time_s).collect();
                    hammer::impact_energy_from_stress(&time, &sigma, &times, a, e, rho)
                })
        }
        _ => None,
    };
    Some(HammerResults {
        summary: hammer.summary(stress.as_deref()),
        energy_audit: audit,
    })
}
