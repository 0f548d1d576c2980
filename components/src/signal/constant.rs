//! `signal.constant` (S): a constant signal, `out = value` (Hopsan SignalConstant).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.constant",
    kind: ComponentKind::S,
    description: "Constant signal: out = value (Hopsan SignalConstant).",
    ports: &[PortSpec::signal_out("out", "the constant")],
    params: &[ParamSpec::real(
        "value",
        "",
        1.0,
        -1e30,
        1e30,
        "output value",
    )],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Constant {
        out: setup.signal_required("out")?,
        value: setup.real("value")?,
    }))
}

struct Constant {
    out: SignalPort,
    value: f64,
}

impl Component for Constant {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = self.value;
    }
}
