//! The whole state of a [`Simulation`] for a restart file: clock, node values, every
//! component, observer and exchange hook, and the recording so far (book:
//! model-files.md#restart-files).

use super::assembly::Stepper;
use super::scheduler::Simulation;
use crate::checkpoint::{CheckpointError, StateVisitor};

impl Simulation {
    /// Saves (or, with a restoring visitor, restores) the simulation's state. A restored
    /// simulation continues as the saved one would have: the next [`Simulation::step`] gives
    /// the same values bit for bit. The model must be the one the state was saved from (built
    /// the same way); a restore checks the names and sizes of every part and stops at the
    /// first that does not fit. A component, observer or hook without restart support stops a
    /// save naming it.
    pub fn checkpoint(&mut self, s: &mut StateVisitor<'_>) -> Result<(), CheckpointError> {
        s.section("network clock");
        s.u64(&mut self.steps);
        s.f64(&mut self.time);
        s.option_with(&mut self.last_recorded_step, || 0, |s, v| s.u64(v));
        if s.is_restoring() {
            self.finalized = false;
            self.failed_step = None;
        }

        s.section("network nodes");
        let nodes = &mut self.network.nodes;
        let mut n_h = nodes.hydraulic.len();
        let mut n_m = nodes.mechanical.len();
        let mut n_s = nodes.signal.len();
        for n in [&mut n_h, &mut n_m, &mut n_s] {
            let expected = *n;
            s.usize(n);
            if *n != expected {
                s.fail(format!(
                    "{n} nodes of a domain in the file, {expected} in the model"
                ));
            }
        }
        for h in &mut nodes.hydraulic {
            for v in [&mut h.p, &mut h.q, &mut h.c, &mut h.zc] {
                s.f64(v);
            }
        }
        for m in &mut nodes.mechanical {
            for v in [&mut m.f, &mut m.v, &mut m.x, &mut m.c, &mut m.zc, &mut m.me] {
                s.f64(v);
            }
        }
        s.f64s(&mut nodes.signal);

        // Components in stage order, each under its instance name.
        let names: Vec<(crate::network::ComponentKind, usize, String, String)> = self
            .network
            .instances
            .iter()
            .map(|m| {
                (
                    m.slot.0,
                    m.slot.1,
                    m.name.clone(),
                    m.info.type_name.to_string(),
                )
            })
            .collect();
        let name_of = |kind, i| {
            names
                .iter()
                .find(|n| (n.0, n.1) == (kind, i))
                .map(|n| (n.2.as_str(), n.3.as_str()))
                .unwrap_or(("?", "?"))
        };
        for stage in &mut self.network.stages {
            let kind = stage.kind;
            for (stepper, &first) in stage.steppers.iter_mut().zip(&stage.first) {
                let members = match stepper {
                    Stepper::Batch(b) => b.len(),
                    _ => 1,
                };
                for k in 0..members {
                    let (name, type_name) = name_of(kind, first + k);
                    s.section(&format!("component '{name}'"));
                    let r = match stepper {
                        Stepper::Native(c) => c.checkpoint(s),
                        Stepper::Substepped(sub) => sub.component.checkpoint(s),
                        Stepper::Batch(b) => b.checkpoint(k, s),
                    };
                    if r.is_err() {
                        return Err(CheckpointError::Unsupported(format!(
                            "component '{name}' ({type_name})"
                        )));
                    }
                }
            }
        }
        for (i, o) in self.observers.iter_mut().enumerate() {
            s.section(&format!("observer {i}"));
            if o.checkpoint(s).is_err() {
                return Err(CheckpointError::Unsupported(format!("observer {i}")));
            }
        }
        for h in &mut self.hooks {
            let name = h.name().to_string();
            s.section(&format!("hook '{name}'"));
            if h.checkpoint(s).is_err() {
                return Err(CheckpointError::Unsupported(format!(
                    "exchange hook '{name}'"
                )));
            }
        }
        // The rows so far (those in memory; the count of those streamed to timeseries.csv), so
        // that the continued run's results cover the whole run.
        self.recorder.checkpoint(s);
        Ok(())
    }
}
