//! `hydraulic.pressure_sensor` (S): `out = p` of the hydraulic node it reads (Hopsan
//! HydraulicPressureSensor).
//!
//! The port is read-only (`PortSpec::read`): it takes no part in the node's C/Q pairing and
//! takes no flow. Signal blocks run before the C and Q components in a step (book:
//! theory/tlm.md#the-step-loop), so the sensor sees the pressure the Q side wrote in the previous
//! step (a one-step delay, as in Hopsan, where sensors are signal components too; at
//! initialisation it sees the node's start pressure).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.pressure_sensor",
    kind: ComponentKind::S,
    description: "Pressure sensor: out = p of the node at P1 (previous step's value; Hopsan HydraulicPressureSensor).",
    ports: &[
        PortSpec::read("P1", Domain::Hydraulic, "the node to read"),
        PortSpec::signal_out("out", "pressure p [Pa]"),
    ],
    params: &[],
    variables: &[],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(PressureSensor {
        port: setup.hydraulic("P1")?,
        out: setup.signal_required("out")?,
    }))
}

struct PressureSensor {
    port: HydraulicPort,
    out: SignalPort,
}

impl Component for PressureSensor {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        ctx.nodes[self.out] = ctx.nodes[self.port].p;
    }
}
