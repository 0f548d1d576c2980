//! `cosim.structure_signal` (S): a signal that a signal coupling sets from the structure.
//!
//! Its output `out` carries a quantity of the finite-element structure — a part's or node set's
//! position or velocity along an axis, a sealing gap's `h`, `e`, tilt or overlap, a section's
//! mean normal stress — written by the coupling after the structure's sub-steps of every network
//! step (`[[coupling]] kind = "signal"`, book: theory/coupling.md#signals). Components of the Q stage see
//! the value of the same step, those of the S and C stages the value of the step before (the
//! TLM delay). The block itself computes nothing; `value0` (filled in by the coupling from the
//! structure at the start) is the output before the first step.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "cosim.structure_signal",
    kind: ComponentKind::S,
    description: "A signal set by a signal coupling from the structure (position, velocity, gap \
                  h/e/tilt/overlap, section stress); out = the structure's value \
                  (book: theory/coupling.md#signals).",
    ports: &[PortSpec::signal_out("out", "the structure's value")],
    params: &[ParamSpec::real(
        "value0",
        "",
        0.0,
        -1e30,
        1e30,
        "start value (filled in by the coupling)",
    )],
    variables: &[VariableSpec::new("value", "", "the structure's value")],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(StructureSignal {
        out: setup.signal_required("out")?,
        value0: setup.real("value0")?,
    }))
}

struct StructureSignal {
    out: SignalPort,
    value0: f64,
}

impl Component for StructureSignal {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        ctx.nodes[self.out] = self.value0;
        Ok(())
    }
    fn step(&mut self, _ctx: &mut StepContext<'_>) {}

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        (name == "value").then_some(VariableId(0))
    }
    fn read_variable(&self, _id: VariableId, nodes: &NodesRef) -> f64 {
        nodes[self.out]
    }
}
