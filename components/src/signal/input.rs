//! `signal.input` (S): a signal set from outside the model — an FMU input, which the importer
//! sets between communication steps (book: fmi.md#inputs). `out` starts at `value0` and keeps
//! whatever value was last written into its node; the component itself never changes it. In a
//! plain `percussim run` it is a constant `value0`. Hopsan's counterpart is the `SignalInput`
//! interface port of an exported model.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// The component type's name.
pub const TYPE_NAME: &str = "signal.input";

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: TYPE_NAME,
    kind: ComponentKind::S,
    description: "Signal set from outside the model (an FMU input): out = value0 at the start, \
                  then the value the host last wrote (book: fmi.md#inputs).",
    ports: &[PortSpec::signal_out("out", "the value set from outside")],
    params: &[ParamSpec::real(
        "value0",
        "",
        0.0,
        -1e30,
        1e30,
        "start value (and the value of a run without a host)",
    )],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

/// A signal whose node a host writes: `value0` at the start, then left alone. Also the body of
/// `cosim.structure_signal`, whose host is the signal coupling.
pub(crate) fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(HeldSignal {
        out: setup.signal_required("out")?,
        value0: setup.real("value0")?,
    }))
}

struct HeldSignal {
    out: SignalPort,
    value0: f64,
}

impl Component for HeldSignal {
    /// The value lives in the node, which the network's checkpoint keeps (book:
    /// model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        ctx.nodes[self.out] = self.value0;
        Ok(())
    }

    /// Leaves the node as the host wrote it.
    fn step(&mut self, _ctx: &mut StepContext<'_>) {}

    /// `value` (declared by `cosim.structure_signal`): the node's value.
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        (name == "value").then_some(VariableId(0))
    }
    fn read_variable(&self, _id: VariableId, nodes: &NodesRef) -> f64 {
        nodes[self.out]
    }
}
