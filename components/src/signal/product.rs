//! `signal.product` (S): `out = in1·in2` (Hopsan SignalMultiply).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.product",
    kind: ComponentKind::S,
    description: "Product: out = in1·in2 (Hopsan SignalMultiply).",
    ports: &[
        PortSpec::signal_in("in1", "first factor"),
        PortSpec::signal_in("in2", "second factor"),
        PortSpec::signal_out("out", "in1·in2"),
    ],
    params: &[],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Product {
        in1: setup.signal_required("in1")?,
        in2: setup.signal_required("in2")?,
        out: setup.signal_required("out")?,
    }))
}

struct Product {
    in1: SignalPort,
    in2: SignalPort,
    out: SignalPort,
}

impl Component for Product {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = ctx.nodes[self.in1] * ctx.nodes[self.in2];
    }
}
