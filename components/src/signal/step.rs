//! `signal.step` (S): a step, `out = y_before` for `t < t_step`, `y_after` from `t_step` on
//! (Hopsan SignalStep).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.step",
    kind: ComponentKind::S,
    description: "Step: out = y_before for t < t_step, y_after for t ≥ t_step (Hopsan SignalStep).",
    ports: &[PortSpec::signal_out("out", "the step signal")],
    params: &[
        ParamSpec::real("y_before", "", 0.0, -1e30, 1e30, "value before the step"),
        ParamSpec::real(
            "y_after",
            "",
            1.0,
            -1e30,
            1e30,
            "value from the step time on",
        ),
        ParamSpec::real("t_step", "s", 0.0, -1e30, 1e30, "step time"),
    ],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Step {
        out: setup.signal_required("out")?,
        before: setup.real("y_before")?,
        after: setup.real("y_after")?,
        t_step: setup.real("t_step")?,
    }))
}

struct Step {
    out: SignalPort,
    before: f64,
    after: f64,
    t_step: f64,
}

impl Component for Step {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = if ctx.time < self.t_step {
            self.before
        } else {
            self.after
        };
    }
}
