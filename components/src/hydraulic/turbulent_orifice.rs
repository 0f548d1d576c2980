//! `hydraulic.turbulent_orifice` (Q): a sharp-edged orifice.
//!
//! `q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4)` (book: theory/orifices-and-valves.md#laminar-region; turbulent for |Δp| ≫ p_cr,
//! laminar near zero), solved against the TLM port equations in closed form in its turbulent and
//! laminar regions and by Newton, warm-started by extrapolation, between them
//! (book: theory/orifices-and-valves.md#solving-the-smooth-law), with the pressure floor.
//!
//! Hopsan parity: Hopsan's `HydraulicTurbulentOrifice` has the plain square root and no laminar
//! region; for `p_cr ≪ Δp` (e.g. `p_cr = 1e-3 Pa` and Δp ≥ 10 Pa) this is its law and its closed
//! form to round-off.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::{
    f64x4, solve_two_port, turbulent_coefficient, turbulent_flow, turbulent_flow_lanes, WarmStart,
    ORIFICE_LANES,
};
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.turbulent_orifice",
    kind: ComponentKind::Q,
    description:
        "Sharp-edged orifice q = Cq·A·sqrt(2/ρ)·Δp/(Δp²+p_cr²)^(1/4), closed-form TLM solution \
                  in the turbulent and laminar regions, Newton between \
                  (book: theory/orifices-and-valves.md#solving-the-smooth-law), pressure floor at 0 Pa.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "inlet (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "outlet"),
    ],
    params: &[
        ParamSpec::real("A", "m^2", 1e-5, 0.0, 1.0, "opening area"),
        ParamSpec::real("Cq", "-", 0.65, 0.0, 1.0, "discharge coefficient"),
        ParamSpec::real("rho", "kg/m^3", 870.0, 1.0, 2e4, "oil density"),
        ParamSpec::real("p_cr", "Pa", 1e4, 1e-3, 1e7, "laminar-transition pressure"),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

inventory::submit! {
    ComponentRegistration::new(&INFO, create).batched(BatchSupport {
        create: create_batch,
        admits: |_| true,
    })
}

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(orifice(setup)?))
}

fn orifice(setup: &ComponentSetup<'_>) -> Result<TurbulentOrifice, String> {
    Ok(TurbulentOrifice {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        ks: turbulent_coefficient(setup.real("Cq")?, setup.real("A")?, setup.real("rho")?),
        p_cr: setup.real("p_cr")?,
        warm_start: WarmStart::default(),
    })
}

fn create_batch(setups: &[ComponentSetup<'_>]) -> Result<Box<dyn ComponentBatch>, (usize, String)> {
    MemberBatch::from_setups(setups, orifice, step_batch)
}

struct TurbulentOrifice {
    p1: HydraulicPort,
    p2: HydraulicPort,
    ks: f64,
    p_cr: f64,
    /// The Newton solve's warm start, from the last two steps' flows.
    warm_start: WarmStart,
}

impl TurbulentOrifice {
    /// One step of this orifice on its own: the law against its ports, the pressure floor.
    #[inline]
    fn step_alone(&mut self, nodes: &mut Nodes<'_>) {
        let (ks, p_cr, guess) = (self.ks, self.p_cr, self.warm_start.guess());
        let q = solve_two_port(nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            turbulent_flow(ks, p_cr, c1, zc1, c2, zc2, guess)
        });
        self.warm_start.push(q);
    }
}

/// Steps a run of consecutive orifices of the Q stage in one call (book:
/// concepts.md#batches): four at a time through [`turbulent_flow_lanes`], whose lanes
/// are [`turbulent_flow`] bit for bit, so the batch gives what stepping the members one by one
/// gives. The Q stage's members share no node (each node joins one Q-type port), so the four
/// read their ports before any writes (the last group of fewer than four fills its lanes with
/// its first member, whose extra results are dropped). A lane whose ports have no impedance, or
/// whose solution falls below the pressure floor, is stepped on its own.
fn step_batch(members: &mut [TurbulentOrifice], nodes: &mut Nodes<'_>) {
    for group in members.chunks_mut(ORIFICE_LANES) {
        step_lanes(group, nodes);
    }
}

/// Steps up to four members through the lanes (the lanes past them repeat the first).
#[inline(always)]
fn step_lanes(group: &mut [TurbulentOrifice], nodes: &mut Nodes<'_>) {
    use wide::CmpLt;
    let m = |l: usize| &group[if l < group.len() { l } else { 0 }];
    let lanes =
        |f: &dyn Fn(&TurbulentOrifice) -> f64| f64x4::new([f(m(0)), f(m(1)), f(m(2)), f(m(3))]);
    let c1 = lanes(&|o| nodes[o.p1].c);
    let zc1 = lanes(&|o| nodes[o.p1].zc);
    let c2 = lanes(&|o| nodes[o.p2].c);
    let zc2 = lanes(&|o| nodes[o.p2].zc);
    let ks = lanes(&|o| o.ks);
    let p_cr = lanes(&|o| o.p_cr);
    let guess = lanes(&|o| o.warm_start.guess());
    let (q, flagged) = turbulent_flow_lanes(ks, p_cr, c1, zc1, c2, zc2, guess);
    // `solve_two_port`'s pressures; below the floor a member solves again on its own.
    let (p1, p2) = (c1 - zc1 * q, c2 + zc2 * q);
    let zero = f64x4::ZERO;
    let alone = flagged | (p1.cmp_lt(zero) | p2.cmp_lt(zero)).move_mask();
    let (q, p1, p2) = (q.to_array(), p1.to_array(), p2.to_array());
    for (l, o) in group.iter_mut().enumerate() {
        if alone & (1 << l) != 0 {
            o.step_alone(nodes);
            continue;
        }
        let a = &mut nodes[o.p1];
        a.q = -q[l];
        a.p = p1[l];
        let b = &mut nodes[o.p2];
        b.q = q[l];
        b.p = p2[l];
        o.warm_start.push(q[l]);
    }
}

impl Component for TurbulentOrifice {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.warm_start.checkpoint(state);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        self.step_alone(ctx.nodes);
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "dp" => 1,
            "power_loss" => 2,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        match id.0 {
            0 => n2.q,
            1 => n1.p - n2.p,
            _ => (n1.p - n2.p) * n2.q,
        }
    }
}
