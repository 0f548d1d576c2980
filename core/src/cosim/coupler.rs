//! The [`Coupler`]: the structure as a Q-type participant of the network's step, in process.

use std::path::Path;

use super::audit::CouplingAudit;
use super::exchange::{ExchangeLayout, ExchangeRing, NetworkPorts};
use super::plan::CouplingPlan;
use super::structure_side::{CouplerReport, StructureSide};
use crate::checkpoint::{NotCheckpointable, StateVisitor};
use crate::model::{BuiltModel, Model};
use crate::network::{ExchangeHook, Nodes, NodesRef};
use crate::structure::{RunSettings, Structure};

/// The structure coupled to a network in one process: an [`ExchangeHook`] that, after the
/// network's C stage, reads the coupled nodes ([`NetworkPorts::gather`]), advances the
/// [`StructureSide`] `k` sub-steps and writes its answer back ([`NetworkPorts::scatter`]); see
/// the module documentation of [`crate::cosim`].
pub struct Coupler {
    side: StructureSide,
    ports: NetworkPorts,
    /// This step's numbers both ways, and (with a lag) those of the answers still due.
    ring: ExchangeRing,
    /// Network steps exchanged.
    step: u64,
}

impl Coupler {
    /// The coupler of a built coupled model: takes the structure and the coupling plan out of
    /// `built` and couples them at the network's step, with the structure step the model asks
    /// for ([`Model::structure_time_step_s`]); `output` as in [`Coupler::new`]. `None` for a
    /// model without `[[coupling]]`s. The caller adds it to the simulation as a hook.
    pub fn of_model(
        built: &mut BuiltModel,
        model: &Model,
        output: Option<(&RunSettings, &Path)>,
    ) -> Result<Option<Self>, String> {
        let Some(plan) = built.coupling.take() else {
            return Ok(None);
        };
        let structure = built
            .structure
            .take()
            .ok_or("a coupled model without a structure")?;
        Coupler::new(
            structure,
            plan,
            built.simulation.network.dt,
            model.structure_time_step_s(),
            output,
        )
        .map(Some)
    }

    /// Couples `structure` to a network of step `dt_network_s` by `plan`: chooses the sub-steps,
    /// sets the structure's step to `Δt_n/k`, and (with `output`) opens the structure's files in
    /// `output.1/structure/` with the run settings `output.0` (their end time is the network's
    /// stop time). Errors: a step the structure cannot take, files that cannot be created.
    pub fn new(
        structure: Structure,
        plan: CouplingPlan,
        dt_network_s: f64,
        requested_structure_step_s: Option<f64>,
        output: Option<(&RunSettings, &Path)>,
    ) -> Result<Self, String> {
        let ports = NetworkPorts::new(plan.couplings.clone());
        let lag = plan.lag_steps;
        let side = StructureSide::new(
            structure,
            plan,
            dt_network_s,
            requested_structure_step_s,
            output,
        )?;
        let ring = ExchangeRing::new(&ExchangeLayout::of(ports.couplings()), lag);
        Ok(Coupler {
            side,
            ports,
            ring,
            step: 0,
        })
    }

    /// The start values of the structure signals, by coupling name.
    pub fn initial_signals(&self) -> Vec<(String, f64)> {
        self.side.initial_signals()
    }

    /// The structure.
    pub fn structure(&self) -> &Structure {
        self.side.structure()
    }

    /// Structure sub-steps per network step.
    pub fn substeps(&self) -> u32 {
        self.side.substeps()
    }

    /// Network steps by which the structure's answer arrives late.
    pub fn lag_steps(&self) -> u64 {
        self.ring.lag()
    }

    /// The energy audits so far, settled with the structure's work as it is now.
    pub fn audits(&self) -> Vec<CouplingAudit> {
        self.side.audits()
    }

    /// What the run did (the structure summary after `finalize`).
    pub fn report(&self) -> CouplerReport {
        self.side.report()
    }
}

impl ExchangeHook for Coupler {
    fn name(&self) -> &str {
        "structure coupling"
    }

    fn after_c(&mut self, time: f64, nodes: &mut Nodes<'_>) -> Result<(), String> {
        let n = self.step;
        self.ports.gather(nodes, self.ring.sent_mut(n));
        let (sent, answer) = self.ring.both_mut(n);
        self.side.exchange(time, sent, answer)?;
        self.ring.deliver(&self.ports, n, nodes);
        self.step += 1;
        Ok(())
    }

    /// The structure side's state ([`StructureSide::checkpoint`]) and the answers still due.
    fn checkpoint(&mut self, s: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.side.checkpoint(s)?;
        s.u64(&mut self.step);
        self.ring.checkpoint(s);
        Ok(())
    }

    fn finalize(&mut self, _time: f64, _nodes: &NodesRef<'_>) -> Result<(), String> {
        self.side.finalize()
    }

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }
}
