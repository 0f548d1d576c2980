//! `cosim.structure_signal` (S): a signal that a signal coupling sets from the structure.
//!
//! Its output `out` carries a quantity of the finite-element structure — a part's or node set's
//! position or velocity along an axis, a sealing gap's `h`, `e`, tilt or overlap, a section's
//! mean normal stress — written by the coupling after the structure's sub-steps of every network
//! step (`[[coupling]] kind = "signal"`, book: theory/coupling.md#signals). Components of the Q stage see
//! the value of the same step, those of the S and C stages the value of the step before (the
//! TLM delay). The block itself computes nothing; `value0` (filled in by the coupling from the
//! structure at the start) is the output before the first step.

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

// The block is a signal its host writes, as `signal.input`: the host is the coupling.
inventory::submit! { ComponentRegistration::new(&INFO, crate::signal::input::create) }
