//! Energy audit: energy delivered by the sources against impacts, losses per component and the
//! change of stored energy, integrated at full step resolution.
//!
//! Components take part through the names of their recordable variables (the library's
//! convention): `power` — power delivered into the network [W] (sources positive, a tank
//! negative when oil returns to it); `power_loss` — dissipated power [W]; `energy` — stored energy
//! [J]; `energy_loss` — cumulative dissipated energy [J] (impacts, stops); `power_coupled` —
//! power leaving the network into a coupled structure [W] (`cosim.cavity`'s wall).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::network::recorder::{read_probe, Probe};
use crate::network::{Network, Observer};

#[derive(Clone, Copy, Debug, PartialEq)]
enum TermKind {
    Power,
    PowerLoss,
    Energy,
    EnergyLoss,
    Coupled,
}

#[derive(Clone, Debug)]
struct Term {
    component: String,
    kind: TermKind,
    probe: Probe,
    first: f64,
    last: f64,
    integral: f64,
}

/// The audit's result.
// Field names are the `summary.json` keys, with their units as written there (`_Hz`, `_J`, `_Pa`).
#[allow(non_snake_case)]
#[derive(Clone, Debug, Default, Serialize)]
pub struct EnergyAudit {
    /// Energy delivered by the supply [J].
    pub supply_J: f64,
    /// Energy carried back to tanks [J] (positive when oil returns to tank).
    pub returned_to_tank_J: f64,
    /// Energy delivered by other sources [J].
    pub other_sources_J: f64,
    /// Energy delivered in impacts [J] (cumulative `energy_loss` of the impact component).
    pub impacts_J: f64,
    /// Energy that left the network into a coupled structure [J] (co-simulation: the work of
    /// the chambers' pressure on the structure's walls; the impacts then happen there).
    pub to_structure_J: f64,
    /// Dissipated energy per component [J].
    pub losses_J: BTreeMap<String, f64>,
    /// Sum of `losses_J` [J].
    pub losses_total_J: f64,
    /// Change of stored energy (oil compression, gas, kinetic and potential) [J].
    pub stored_change_J: f64,
    /// `supply − returned − impacts − to_structure − losses − stored + other sources` [J].
    pub residual_J: f64,
    /// `residual / supply`.
    pub residual_relative: f64,
}

/// Integrates the audit terms every step.
#[derive(Clone, Debug)]
pub struct EnergyAuditObserver {
    terms: Vec<Term>,
    supply_component: String,
    impact_component: String,
    last_time: Option<f64>,
}

impl EnergyAuditObserver {
    /// Finds every audit variable of `network`. `supply_component` delivers the input energy;
    /// `impact_component`'s `energy_loss` counts as impact energy.
    pub fn new(network: &Network, supply_component: &str, impact_component: &str) -> Self {
        let mut terms = Vec::new();
        for m in &network.instances {
            for v in m.info.variables.iter() {
                let kind = match &*v.name {
                    "power" => TermKind::Power,
                    "power_loss" => TermKind::PowerLoss,
                    "energy" => TermKind::Energy,
                    "energy_loss" => TermKind::EnergyLoss,
                    "power_coupled" => TermKind::Coupled,
                    _ => continue,
                };
                let Some(bound) = network.bind_variable(m, &v.name) else {
                    continue;
                };
                terms.push(Term {
                    component: m.name.clone(),
                    kind,
                    probe: Probe::Variable(bound),
                    first: f64::NAN,
                    last: f64::NAN,
                    integral: 0.0,
                });
            }
        }
        EnergyAuditObserver {
            terms,
            supply_component: supply_component.to_string(),
            impact_component: impact_component.to_string(),
            last_time: None,
        }
    }

    /// The audit so far.
    pub fn audit(&self) -> EnergyAudit {
        let mut a = EnergyAudit::default();
        for t in &self.terms {
            match t.kind {
                TermKind::Power if t.component == self.supply_component => a.supply_J += t.integral,
                TermKind::Power if t.integral < 0.0 => a.returned_to_tank_J -= t.integral,
                TermKind::Power => a.other_sources_J += t.integral,
                TermKind::Coupled => a.to_structure_J += t.integral,
                TermKind::PowerLoss => {
                    *a.losses_J.entry(t.component.clone()).or_default() += t.integral
                }
                TermKind::Energy => a.stored_change_J += t.last - t.first,
                TermKind::EnergyLoss if t.component == self.impact_component => {
                    a.impacts_J += t.last - t.first
                }
                TermKind::EnergyLoss => {
                    *a.losses_J.entry(t.component.clone()).or_default() += t.last - t.first
                }
            }
        }
        a.losses_total_J = a.losses_J.values().sum();
        a.residual_J = a.supply_J + a.other_sources_J
            - a.returned_to_tank_J
            - a.impacts_J
            - a.to_structure_J
            - a.losses_total_J
            - a.stored_change_J;
        a.residual_relative = a.residual_J / a.supply_J;
        a
    }
}

impl Observer for EnergyAuditObserver {
    /// The running integrals of every term (book: model-files.md#restart-files).
    fn checkpoint(
        &mut self,
        state: &mut crate::checkpoint::StateVisitor<'_>,
    ) -> Result<(), crate::checkpoint::NotCheckpointable> {
        state.option_with(&mut self.last_time, || 0.0, |s, t| s.f64(t));
        let mut n = self.terms.len();
        state.usize(&mut n);
        if n != self.terms.len() {
            state.fail(format!(
                "{n} audit terms in the file, {} here",
                self.terms.len()
            ));
            return Ok(());
        }
        for t in &mut self.terms {
            state.f64(&mut t.first);
            state.f64(&mut t.last);
            state.f64(&mut t.integral);
        }
        Ok(())
    }

    fn observe(&mut self, time: f64, network: &Network) {
        let dt = self.last_time.map(|t0| time - t0).unwrap_or(0.0);
        self.last_time = Some(time);
        for t in &mut self.terms {
            let v = read_probe(network, &t.probe);
            match t.kind {
                // Trapezoidal rule over the step.
                TermKind::Power | TermKind::PowerLoss | TermKind::Coupled => {
                    if t.last.is_finite() {
                        t.integral += 0.5 * (t.last + v) * dt;
                    }
                }
                TermKind::Energy | TermKind::EnergyLoss => {
                    if t.first.is_nan() {
                        t.first = v;
                    }
                }
            }
            t.last = v;
        }
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
