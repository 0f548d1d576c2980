//! `signal.ramp` (S): a ramp from `y_start` at `t_start` to `y_end` at `t_end`, constant outside
//! (Hopsan SignalRamp): `out = y_start + (y_end − y_start)·clamp((t − t_start)/(t_end − t_start), 0, 1)`.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.ramp",
    kind: ComponentKind::S,
    description:
        "Ramp: out = y_start + (y_end − y_start)·clamp((t − t_start)/(t_end − t_start), 0, 1) \
                  (Hopsan SignalRamp).",
    ports: &[PortSpec::signal_out("out", "the ramp signal")],
    params: &[
        ParamSpec::real("y_start", "", 0.0, -1e30, 1e30, "value up to t_start"),
        ParamSpec::real("y_end", "", 1.0, -1e30, 1e30, "value from t_end on"),
        ParamSpec::real("t_start", "s", 0.0, -1e30, 1e30, "start of the ramp"),
        ParamSpec::real(
            "t_end",
            "s",
            1.0,
            -1e30,
            1e30,
            "end of the ramp (after t_start)",
        ),
    ],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let (t_start, t_end) = (setup.real("t_start")?, setup.real("t_end")?);
    if t_end <= t_start {
        return Err(format!("t_end = {t_end} must be after t_start = {t_start}"));
    }
    Ok(Box::new(Ramp {
        out: setup.signal_required("out")?,
        y_start: setup.real("y_start")?,
        y_end: setup.real("y_end")?,
        t_start,
        t_end,
    }))
}

struct Ramp {
    out: SignalPort,
    y_start: f64,
    y_end: f64,
    t_start: f64,
    t_end: f64,
}

impl Component for Ramp {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let s = ((ctx.time - self.t_start) / (self.t_end - self.t_start)).clamp(0.0, 1.0);
        ctx.nodes[self.out] = self.y_start + (self.y_end - self.y_start) * s;
    }
}
