//! `mechanical.velocity_sensor` (S): `out = v` of the mechanical node it reads (Hopsan
//! MechanicSpeedSensor).
//!
//! The port is read-only (`PortSpec::read`): it takes no part in the node's C/Q pairing. The value
//! is the node's velocity in the node's own direction (a mass writes `v` at P2 and `−v` at P1).
//! Signal blocks run before the C and Q components in a step (book: theory/tlm.md#the-step-loop), so the sensor sees the
//! velocity the Q side wrote in the previous step (one-step delay; at initialisation it sees the
//! node before the power components have written it). Read `mechanical.mass.v_out` for no delay.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "mechanical.velocity_sensor",
    kind: ComponentKind::S,
    description: "Velocity sensor: out = v of the node at P1 (previous step's value; Hopsan MechanicSpeedSensor).",
    ports: &[
        PortSpec::read("P1", Domain::Mechanical, "the node to read"),
        PortSpec::signal_out("out", "velocity v [m/s]"),
    ],
    params: &[],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(VelocitySensor {
        port: setup.mechanical("P1")?,
        out: setup.signal_required("out")?,
    }))
}

struct VelocitySensor {
    port: MechanicalPort,
    out: SignalPort,
}

impl Component for VelocitySensor {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = ctx.nodes[self.port].v;
    }
}
