//! `signal.sine` (S): `out = offset + amplitude·sin(2π·frequency·t + phase)` (Hopsan SignalSineWave).

use std::f64::consts::TAU;

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.sine",
    kind: ComponentKind::S,
    description:
        "Sine wave: out = offset + amplitude·sin(2π·frequency·t + phase) (Hopsan SignalSineWave).",
    ports: &[PortSpec::signal_out("out", "the sine signal")],
    params: &[
        ParamSpec::real("amplitude", "", 1.0, -1e30, 1e30, "amplitude"),
        ParamSpec::real("frequency", "Hz", 1.0, 0.0, 1e12, "frequency"),
        ParamSpec::real("phase", "rad", 0.0, -1e6, 1e6, "phase at t = 0"),
        ParamSpec::real("offset", "", 0.0, -1e30, 1e30, "offset added to the wave"),
    ],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Sine {
        out: setup.signal_required("out")?,
        amplitude: setup.real("amplitude")?,
        omega: TAU * setup.real("frequency")?,
        phase: setup.real("phase")?,
        offset: setup.real("offset")?,
    }))
}

struct Sine {
    out: SignalPort,
    amplitude: f64,
    omega: f64,
    phase: f64,
    offset: f64,
}

impl Component for Sine {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] =
            self.offset + self.amplitude * (self.omega * ctx.time + self.phase).sin();
    }
}
