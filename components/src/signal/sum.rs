//! `signal.sum` (S): `out = sign1·in1 + sign2·in2` (Hopsan SignalAdd / SignalSubtract; set
//! `sign2 = -1` for `in1 − in2`).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.sum",
    kind: ComponentKind::S,
    description: "Sum: out = sign1·in1 + sign2·in2; sign2 = −1 gives in1 − in2 (Hopsan SignalAdd/SignalSubtract).",
    ports: &[
        PortSpec::signal_in("in1", "first input"),
        PortSpec::signal_in("in2", "second input"),
        PortSpec::signal_out("out", "sign1·in1 + sign2·in2"),
    ],
    params: &[
        ParamSpec::real("sign1", "-", 1.0, -1.0, 1.0, "weight of in1 (±1 for a plain sum)"),
        ParamSpec::real("sign2", "-", 1.0, -1.0, 1.0, "weight of in2 (−1 for in1 − in2)"),
    ],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Sum {
        in1: setup.signal_required("in1")?,
        in2: setup.signal_required("in2")?,
        out: setup.signal_required("out")?,
        s1: setup.real("sign1")?,
        s2: setup.real("sign2")?,
    }))
}

struct Sum {
    in1: SignalPort,
    in2: SignalPort,
    out: SignalPort,
    s1: f64,
    s2: f64,
}

impl Component for Sum {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = self.s1 * ctx.nodes[self.in1] + self.s2 * ctx.nodes[self.in2];
    }
}
