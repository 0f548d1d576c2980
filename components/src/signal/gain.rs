//! `signal.gain` (S): `out = k·in` (Hopsan SignalGain).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.gain",
    kind: ComponentKind::S,
    description: "Gain: out = k·in (Hopsan SignalGain).",
    ports: &[
        PortSpec::signal_in("in", "input"),
        PortSpec::signal_out("out", "k·in"),
    ],
    params: &[ParamSpec::real("k", "", 1.0, -1e30, 1e30, "gain")],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Gain {
        input: setup.signal_required("in")?,
        out: setup.signal_required("out")?,
        k: setup.real("k")?,
    }))
}

struct Gain {
    input: SignalPort,
    out: SignalPort,
    k: f64,
}

impl Component for Gain {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = self.k * ctx.nodes[self.input];
    }
}
