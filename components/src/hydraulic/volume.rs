//! `hydraulic.volume` (C): a fluid volume with any number of ports.
//!
//! A volume is a one-step TLM line, the [`Chamber`] law (book: theory/tlm.md; Hopsan
//! HydraulicVolumeMultiPort): `Zc = N·β·Δt/(2·V·(1−α))`, `p̄ = Σ(cᵢ + 2·Zc·qᵢ)/N`,
//! `cᵢ ← α·cᵢ + (1−α)·(2·p̄ − cᵢ − 2·Zc·qᵢ)`. α is numerical damping only.
//!
//! `V` is drivable (`drive = { V = "comp.out" }`): the volume then changes every step and the
//! chamber gets an internal port carrying the displacement flow `qᵢ = −(V(t) − V(t−Δt))/Δt`
//! (so `N` counts it), which makes `dp/dt = β·(Σqᵢ − dV/dt)/V`.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::chamber::Chamber;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.volume",
    kind: ComponentKind::C,
    description: "Fluid volume, one-step TLM line with N ports: Zc = N·β·Δt/(2V(1−α)), \
                  p̄ = Σ(cᵢ+2Zc·qᵢ)/N, cᵢ ← αcᵢ + (1−α)(2p̄ − cᵢ − 2Zc·qᵢ) (Hopsan; book: theory/tlm.md#volume).",
    ports: &[PortSpec::multi_power(
        "P1",
        Domain::Hydraulic,
        "ports (multiport: connect any number)",
    )],
    params: &[
        ParamSpec::real("V", "m^3", 1e-3, 1e-15, 1e3, "volume").drivable(),
        ParamSpec::real("beta", "Pa", 1.4e9, 1e3, 1e12, "effective bulk modulus"),
        ParamSpec::real("alpha", "-", 0.1, 0.0, 0.99, "numerical damping factor"),
        ParamSpec::real("p0", "Pa", 1e5, 0.0, 1e10, "start pressure"),
    ],
    variables: &[
        VariableSpec::new("p", "Pa", "mean pressure p̄"),
        VariableSpec::new("q_in", "m^3/s", "net flow into the volume"),
    ],
};

inventory::submit! {
    ComponentRegistration::new(&INFO, create).batched(BatchSupport {
        create: create_batch,
        // A driven volume changes every step: it steps on its own.
        admits: |setup| setup.driven("V").is_ok_and(|v| !v.is_driven()),
    })
}

/// A volume of constant size from its setup.
fn constant_volume(setup: &ComponentSetup<'_>) -> Result<Volume, String> {
    let ports = setup.hydraulic_multi("P1")?;
    let v = setup.driven("V")?;
    if v.is_driven() {
        return Err("a driven volume cannot step in a batch".into());
    }
    let mut chamber = Chamber::new(ports, setup.real("alpha")?);
    chamber.set_volume(v.model_value(), setup.real("beta")?, setup.dt);
    Ok(Volume {
        chamber,
        p0: setup.real("p0")?,
    })
}

fn create_batch(setups: &[ComponentSetup<'_>]) -> Result<Box<dyn ComponentBatch>, (usize, String)> {
    MemberBatch::from_setups(setups, constant_volume, step_batch)
}

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let v = setup.driven("V")?;
    if !v.is_driven() {
        return Ok(Box::new(constant_volume(setup)?));
    }
    Ok(Box::new(DrivenVolume {
        chamber: Chamber::with_internal_port(setup.hydraulic_multi("P1")?, setup.real("alpha")?),
        v,
        v_last: 0.0,
        beta: setup.real("beta")?,
        dt: setup.dt,
        p0: setup.real("p0")?,
    }))
}

/// A volume of constant size.
struct Volume {
    chamber: Chamber,
    p0: f64,
}

impl Component for Volume {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.chamber.checkpoint(state);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.chamber.initialize(ctx.nodes, self.p0);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        self.chamber.step(ctx.nodes);
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,
            "q_in" => 1,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.chamber.pressure(),
            _ => self.chamber.ports().iter().map(|&p| nodes[p].q).sum(),
        }
    }
}

/// Steps a run of consecutive constant volumes of the C stage in one call (book:
/// concepts.md#batches): the members' chamber laws in order, with no call per member.
fn step_batch(members: &mut [Volume], nodes: &mut Nodes<'_>) {
    for v in members {
        v.chamber.step(nodes);
    }
}

/// A volume whose size a signal drives.
struct DrivenVolume {
    chamber: Chamber,
    v: DrivenParam,
    /// Volume of the previous step [m³].
    v_last: f64,
    beta: f64,
    dt: f64,
    p0: f64,
}

impl Component for DrivenVolume {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.chamber.checkpoint(state);
        state.f64(&mut self.v_last);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let v = self.v.initial(&ctx.nodes.as_ref())?;
        self.v_last = v;
        self.chamber.set_volume(v, self.beta, self.dt);
        self.chamber.initialize(ctx.nodes, self.p0);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let v = self.v.get(ctx);
        let qi = Chamber::displacement_flow(self.v_last, v, self.dt);
        self.v_last = v;
        self.chamber.set_volume(v, self.beta, self.dt);
        self.chamber.step_with_flow(ctx.nodes, qi);
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,
            "q_in" => 1,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.chamber.pressure(),
            _ => self.chamber.ports().iter().map(|&p| nodes[p].q).sum(),
        }
    }
}
