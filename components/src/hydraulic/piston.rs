//! `hydraulic.piston` (C): a double-acting piston — two oil chambers and a mechanical port.
//!
//! Geometry (REF-200's piston, book: theory/ref200.md#piston): the mechanical node position `x` is the position of the
//! mass connected to `mech` (through the mass's port P2), and
//!
//! ```text
//! V1 = V01 + A1·(stroke − x)      chamber 1 (P1), compressed by positive v
//! V2 = V02 + A2·x                 chamber 2 (P2), expanded by positive v
//! ```
//!
//! Each chamber is a [`Chamber`] (book: theory/tlm.md; as Hopsan HydraulicCylinderC) with
//! one internal port for the displacement flow: `qi1 = A1·v`, `qi2 = −A2·v` (flow into the
//! chamber), `Zc_k = (N_k + 1)·β·Δt/(2·V_k·(1 − α))` for `N_k` external ports, mean
//! `p̄ = Σ(cᵢ + 2Zc·qᵢ)/(N + 1)` over all its ports, `cᵢ ← α·cᵢ + (1−α)·(2p̄ − cᵢ − 2Zc·qᵢ)`.
//! The mechanical port sees the internal waves through the areas:
//! `c3 = A1·ci1 − A2·ci2`, `Zc3 = A1²·Zc1 + A2²·Zc2` (book: theory/tlm.md#piston), so the force on the mass
//! `F = A1·p1 − A2·p2` is compressive positive (chamber 1 pushes against positive v).
//!
//! Volume floor (Hopsan, [`Chamber::mechanical_volume_floor`]):
//! `V_k ≥ Vmin_k = β·Δt²·A_k²/(0.1·me)`, `me` the equivalent mass the
//! mass writes into the mechanical node (parameter `m_e` when it writes none), so the oil
//! stiffness `A²β/V` keeps `Zc3·Δt/me ≤ 0.1`, inside the explicit limit. Cavitation (Hopsan):
//! when an external port of a chamber is at 0 Pa, that chamber acts on the mechanics with
//! `max(ci, 0)` and `Zc = 0` ([`Chamber::internal_port`]). Unconnected P1/P2 leave a closed
//! chamber.
//!
//! The dead volumes `V01`, `V02` are drivable (`drive = { V01 = "comp.out" }`); a driven dead
//! volume enters `V_k` every step and its change adds to the chamber's displacement flow,
//! `qi_k += −(V0_k(t) − V0_k(t−Δt))/Δt` ([`Chamber::displacement_flow`]).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::chamber::Chamber;
use percussim_core::registry::ComponentRegistration;

const fn chamber_port(name: &'static str, description: &'static str) -> PortSpec {
    PortSpec::new(
        name,
        Domain::Hydraulic,
        PortRole::Power,
        false,
        true,
        description,
    )
}

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.piston",
    kind: ComponentKind::C,
    description:
        "Double-acting piston: chambers V1 = V01 + A1(stroke − x), V2 = V02 + A2·x as multiport \
                  TLM volumes with displacement flows A1·v, −A2·v; mech port c3 = A1·ci1 − A2·ci2, \
                  Zc3 = A1²Zc1 + A2²Zc2; volume floor β·Δt²·A²/(0.1·me) (Hopsan \
                  HydraulicCylinderC; book: theory/tlm.md#piston).",
    ports: &[
        chamber_port(
            "P1",
            "chamber 1 (compressed by positive v), multiport; closed when unconnected",
        ),
        chamber_port(
            "P2",
            "chamber 2 (expanded by positive v), multiport; closed when unconnected",
        ),
        PortSpec::power(
            "mech",
            Domain::Mechanical,
            "piston rod: connect the mass's P2 (x, v of the mass)",
        ),
    ],
    params: &[
        ParamSpec::real("A1", "m^2", 6.9e-4, 0.0, 10.0, "area of chamber 1"),
        ParamSpec::real("A2", "m^2", 3.56e-4, 0.0, 10.0, "area of chamber 2"),
        ParamSpec::real(
            "V01",
            "m^3",
            40e-6,
            0.0,
            1e3,
            "dead volume of chamber 1 (at x = stroke)",
        )
        .drivable(),
        ParamSpec::real(
            "V02",
            "m^3",
            40e-6,
            0.0,
            1e3,
            "dead volume of chamber 2 (at x = 0)",
        )
        .drivable(),
        ParamSpec::real(
            "stroke",
            "m",
            0.11,
            0.0,
            1e3,
            "stroke: x at which chamber 1 is at its dead volume",
        ),
        ParamSpec::real("beta", "Pa", 1.4e9, 1e3, 1e12, "effective bulk modulus"),
        ParamSpec::real("alpha", "-", 0.1, 0.0, 0.99, "numerical damping factor"),
        ParamSpec::real("p1_0", "Pa", 1e5, 0.0, 1e10, "start pressure of chamber 1"),
        ParamSpec::real("p2_0", "Pa", 1e5, 0.0, 1e10, "start pressure of chamber 2"),
        ParamSpec::real(
            "m_e",
            "kg",
            1.0,
            1e-12,
            1e12,
            "equivalent mass for the volume floor if the node gives none",
        ),
    ],
    variables: &[
        VariableSpec::new("p1", "Pa", "chamber 1 pressure"),
        VariableSpec::new("p2", "Pa", "chamber 2 pressure"),
        VariableSpec::new("V1", "m^3", "chamber 1 volume (after the floor)"),
        VariableSpec::new("V2", "m^3", "chamber 2 volume (after the floor)"),
        VariableSpec::new("x", "m", "piston position"),
        VariableSpec::new(
            "force",
            "N",
            "hydraulic force A1·p1 − A2·p2 (compressive on the mech port)",
        ),
        VariableSpec::new("energy", "J", "oil compression energy Σ p²·V/(2β)"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let alpha = setup.real("alpha")?;
    let chamber = |port: &str, a: &str, v0: &str, p0: &str| -> Result<Side, String> {
        Ok(Side {
            chamber: Chamber::with_internal_port(setup.hydraulic_multi(port)?, alpha),
            area: setup.real(a)?,
            v_dead: setup.driven(v0)?,
            v_dead_last: 0.0,
            p_start: setup.real(p0)?,
        })
    };
    Ok(Box::new(Piston {
        ch: [
            chamber("P1", "A1", "V01", "p1_0")?,
            chamber("P2", "A2", "V02", "p2_0")?,
        ],
        mech: setup.mechanical("mech")?,
        stroke: setup.real("stroke")?,
        beta: setup.real("beta")?,
        me_default: setup.real("m_e")?,
        dt: setup.dt,
        x: 0.0,
    }))
}

/// One chamber of the piston: the chamber law and its geometry.
struct Side {
    chamber: Chamber,
    area: f64,
    v_dead: DrivenParam,
    /// Dead volume of the previous step (driven dead volumes only) [m³].
    v_dead_last: f64,
    p_start: f64,
}

impl Side {
    /// Sets the volume of the step after the floor (and with it the impedance).
    #[inline]
    fn set_volume(&mut self, raw: f64, beta: f64, dt: f64, me: f64) {
        let v_min = Chamber::mechanical_volume_floor(beta, dt, self.area, me);
        self.chamber.set_volume(raw.max(v_min), beta, dt);
    }
}

struct Piston {
    ch: [Side; 2],
    mech: MechanicalPort,
    stroke: f64,
    beta: f64,
    me_default: f64,
    dt: f64,
    x: f64,
}

impl Piston {
    fn raw_volumes(&self, x: f64, v_dead: [f64; 2]) -> [f64; 2] {
        [
            v_dead[0] + self.ch[0].area * (self.stroke - x),
            v_dead[1] + self.ch[1].area * x,
        ]
    }
    fn equivalent_mass(&self, nodes: &NodesRef) -> f64 {
        let me = nodes[self.mech].me;
        if me > 0.0 {
            me
        } else {
            self.me_default
        }
    }
}

impl Component for Piston {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.ch[0].chamber.checkpoint(state);
        state.f64(&mut self.ch[0].v_dead_last);
        self.ch[1].chamber.checkpoint(state);
        state.f64(&mut self.ch[1].v_dead_last);
        state.f64(&mut self.x);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let nodes = &mut *ctx.nodes;
        self.x = nodes[self.mech].x;
        let me = self.equivalent_mass(&nodes.as_ref());
        let v_dead = [
            self.ch[0].v_dead.initial(&nodes.as_ref())?,
            self.ch[1].v_dead.initial(&nodes.as_ref())?,
        ];
        let raw = self.raw_volumes(self.x, v_dead);
        let (beta, dt) = (self.beta, self.dt);
        for (k, side) in self.ch.iter_mut().enumerate() {
            side.v_dead_last = v_dead[k];
            side.set_volume(raw[k], beta, dt, me);
            side.chamber.initialize(nodes, side.p_start);
        }
        let [c1, c2] = &self.ch;
        let m = &mut nodes[self.mech];
        m.c = c1.area * c1.chamber.internal_wave() - c2.area * c2.chamber.internal_wave();
        m.zc = c1.area * c1.area * c1.chamber.zc() + c2.area * c2.area * c2.chamber.zc();
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let v_dead = [self.ch[0].v_dead.get(ctx), self.ch[1].v_dead.get(ctx)];
        let nodes = &mut *ctx.nodes;
        let (x, v) = (nodes[self.mech].x, nodes[self.mech].v);
        self.x = x;
        let me = self.equivalent_mass(&nodes.as_ref());
        let raw = self.raw_volumes(x, v_dead);
        let (beta, dt) = (self.beta, self.dt);
        // Displacement flows into the chambers: positive v compresses chamber 1.
        let mut qi = [self.ch[0].area * v, -self.ch[1].area * v];
        let mut waves = [(0.0, 0.0); 2];
        for (k, side) in self.ch.iter_mut().enumerate() {
            if side.v_dead.is_driven() {
                qi[k] += Chamber::displacement_flow(side.v_dead_last, v_dead[k], dt);
                side.v_dead_last = v_dead[k];
            }
            side.set_volume(raw[k], beta, dt, me);
            side.chamber.step_with_flow(nodes, qi[k]);
            waves[k] = side.chamber.internal_port(nodes);
        }
        let (a1, a2) = (self.ch[0].area, self.ch[1].area);
        let m = &mut nodes[self.mech];
        m.c = a1 * waves[0].0 - a2 * waves[1].0;
        m.zc = a1 * a1 * waves[0].1 + a2 * a2 * waves[1].1;
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p1" => 0,
            "p2" => 1,
            "V1" => 2,
            "V2" => 3,
            "x" => 4,
            "force" => 5,
            "energy" => 6,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, _nodes: &NodesRef) -> f64 {
        let [c1, c2] = &self.ch;
        let (p1, p2) = (c1.chamber.pressure(), c2.chamber.pressure());
        let (v1, v2) = (c1.chamber.volume(), c2.chamber.volume());
        match id.0 {
            0 => p1,
            1 => p2,
            2 => v1,
            3 => v2,
            4 => self.x,
            5 => c1.area * p1 - c2.area * p2,
            _ => (p1 * p1 * v1 + p2 * p2 * v2) / (2.0 * self.beta),
        }
    }
}
