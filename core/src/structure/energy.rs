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
    /// Parts whose hourglass energy exceeds 10 % of their internal energy.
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

    /// Energies per part and totals, with hourglass warnings (> 10 % of internal energy).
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
            if he > 0.1 * ie.abs()
                && he > 1e-9 * (self.energy.initial_energy + self.energy.abs_work)
                && he > 0.0
            {
                r.hourglass_warnings.push(format!(
                    "part '{}': hourglass energy {:.4e} J is {:.1} % of its internal energy {:.4e} J (> 10 %)",
                    p.name,
                    he,
                    100.0 * he / ie.abs().max(f64::MIN_POSITIVE),
                    ie
                ));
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
