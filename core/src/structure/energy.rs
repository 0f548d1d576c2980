//! The energy balance: kinetic energy, the report per part and in total.

use super::mesh::dot;
use super::solver::Structure;

/// Energies of one part [J].
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct PartEnergy {
    /// Part name.
    pub name: String,
    /// Kinetic energy.
    pub kinetic_j: f64,
    /// Internal (strain + bulk-viscous) energy.
    pub internal_j: f64,
    /// Hourglass energy.
    pub hourglass_j: f64,
    /// Energy dissipated by mass damping.
    pub damping_j: f64,
}

/// Energy report: per part and totals [J].
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct EnergyReport {
    /// Time [s].
    pub time_s: f64,
    /// Per part.
    pub parts: Vec<PartEnergy>,
    /// Kinetic energy, all parts.
    pub kinetic_j: f64,
    /// Internal energy, all parts.
    pub internal_j: f64,
    /// Hourglass energy, all parts.
    pub hourglass_j: f64,
    /// Damping dissipation, all parts.
    pub damping_j: f64,
    /// Work absorbed by contact interfaces (penalty energy plus friction).
    pub contact_j: f64,
    /// Energy of discrete springs and dampers.
    pub discrete_j: f64,
    /// External work (loads, cavities, gravity, prescribed-velocity reactions, the coupling's
    /// node-set forces and velocities).
    pub external_work_j: f64,
    /// Sum of the energies.
    pub total_j: f64,
    /// `total − initial − external work`.
    pub balance_error_j: f64,
    /// Parts whose hourglass energy matters ([`hourglass_warning`]).
    pub hourglass_warnings: Vec<String>,
}

impl Structure {
    /// Kinetic energy of part `part` at the last step [J].
    pub(crate) fn ke_part_value(&self, part: usize) -> f64 {
        self.energy.ke_part[part]
    }

    /// Kinetic energy per part from the current velocities (rigid parts: from the body).
    pub(crate) fn compute_kinetic_energy_now(&mut self) {
        for (pi, p) in self.topo.parts.iter().enumerate() {
            self.energy.ke_part[pi] = match p.rigid {
                Some(b) => self.rigid[b].kinetic_energy_j(),
                None => p
                    .nodes
                    .clone()
                    .map(|i| 0.5 * self.nodes.mass[i] * dot(self.nodes.vel[i], self.nodes.vel[i]))
                    .sum(),
            };
        }
    }

    /// Energies per part and totals, with hourglass warnings ([`hourglass_warning`]: against
    /// the part's peak internal energy so far, seen at the calls of this function, and the
    /// system's energy).
    pub fn energy_report(&self) -> EnergyReport {
        let mut r = EnergyReport {
            time_s: self.clock.time,
            ..Default::default()
        };
        for (pi, p) in self.topo.parts.iter().enumerate() {
            let (mut ie, mut he) = (0.0, 0.0);
            for e in p.elements.clone() {
                ie += self.elements.state[e].internal_energy_j;
                he += self.elements.state[e].hourglass_energy_j;
            }
            let peak = self.energy.peak_internal_part[pi].get().max(ie);
            self.energy.peak_internal_part[pi].set(peak);
            let system = self.energy.initial_energy + self.energy.abs_work;
            if let Some(w) = hourglass_warning(&p.name, he, peak, system) {
                r.hourglass_warnings.push(w);
            }
            r.parts.push(PartEnergy {
                name: p.name.clone(),
                kinetic_j: self.energy.ke_part[pi],
                internal_j: ie,
                hourglass_j: he,
                damping_j: self.energy.damp_part[pi],
            });
        }
        r.kinetic_j = r.parts.iter().map(|p| p.kinetic_j).sum();
        r.internal_j = r.parts.iter().map(|p| p.internal_j).sum();
        r.hourglass_j = r.parts.iter().map(|p| p.hourglass_j).sum();
        r.damping_j = r.parts.iter().map(|p| p.damping_j).sum();
        r.contact_j = self.contacts.iter().map(|c| c.energy_j).sum();
        r.discrete_j = self.energy.discrete_energy;
        r.external_work_j = self.energy.gravity_work
            + self.energy.reaction_work
            + self
                .loads
                .pressure
                .iter()
                .map(|l| l.load.work_j)
                .sum::<f64>()
            + self
                .loads
                .cavities
                .iter()
                .map(|c| c.load.work_j)
                .sum::<f64>()
            + self.loads.node_forces.iter().map(|l| l.work_j).sum::<f64>();
        // The coupling's node-set forces and velocities (added only where there are any, so a
        // structure without them reports exactly what it did before they existed).
        let coupled = &self.loads;
        if !coupled.coupled_forces.is_empty() {
            r.external_work_j += coupled.coupled_forces.iter().map(|l| l.work_j).sum::<f64>();
        }
        if !coupled.coupled_pressures.is_empty() {
            r.external_work_j += coupled
                .coupled_pressures
                .iter()
                .map(|l| l.load.work_j)
                .sum::<f64>();
        }
        if !coupled.coupled_velocities.is_empty() {
            r.external_work_j += coupled
                .coupled_velocities
                .iter()
                .map(|l| l.work_j)
                .sum::<f64>();
        }
        r.total_j =
            r.kinetic_j + r.internal_j + r.hourglass_j + r.damping_j + r.contact_j + r.discrete_j;
        r.balance_error_j = r.total_j - self.energy.initial_energy - r.external_work_j;
        r
    }
}

/// The hourglass warning of a part, when its hourglass energy `he` matters: above 10 % of the
/// part's **peak** internal energy so far and above 1 % of the system's energy scale (initial
/// energy plus the absolute external work). The peak, not the current internal energy: in an
/// impact the internal energy falls back towards zero as the wave leaves a part, and the ratio
/// to it would rise without the hourglass energy having grown. The 1 %: hourglass modes that
/// hold a hundredth of the energy in play change no global result.
pub fn hourglass_warning(
    part: &str,
    he: f64,
    peak_internal_j: f64,
    system_j: f64,
) -> Option<String> {
    (he > 0.1 * peak_internal_j.abs() && he > 0.01 * system_j && he > 0.0).then(|| {
        format!(
            "part '{part}': hourglass energy {he:.4e} J is {:.1} % of its peak internal energy {peak_internal_j:.4e} J (> 10 %) and {:.1} % of the system's energy {system_j:.4e} J (> 1 %)",
            100.0 * he / peak_internal_j.abs().max(f64::MIN_POSITIVE),
            100.0 * he / system_j.max(f64::MIN_POSITIVE),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::hourglass_warning;

    #[test]
    fn hourglass_warning_needs_the_peak_and_the_system_share() {
        // The case: 12 % of the internal energy at its minimum, 0.85 % of the total, the
        // peak internal energy ten times the current one: no warning.
        assert!(hourglass_warning("p", 0.85, 10.0 * 0.85 / 0.12, 100.0).is_none());
        // 20 % of the peak, 5 % of the system: a warning naming both shares.
        let w = hourglass_warning("p", 5.0, 25.0, 100.0).unwrap();
        assert!(
            w.contains("20.0 % of its peak") && w.contains("5.0 % of the system"),
            "{w}"
        );
        // Above the peak share but negligible for the system.
        assert!(hourglass_warning("p", 0.5, 2.0, 100.0).is_none());
        assert!(hourglass_warning("p", 0.0, 0.0, 0.0).is_none());
    }
}
