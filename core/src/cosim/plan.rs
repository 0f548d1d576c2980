//! What a model's couplings resolve to: handles into the network and the structure.

use crate::network::{HydraulicPort, MechanicalPort, SignalPort};
use crate::structure::{
    CavityId, ForceSetId, GapId, PressureSetId, SectionSelection, Structure, VelocitySetId,
};

/// One coupling between the network and the structure, resolved.
#[derive(Clone, Debug)]
pub enum Coupling {
    /// A network chamber's wall port `W` on a structure cavity: the cavity's pressure load is
    /// `p = c + Zc·q` of the wall, the wall flow `q = −dV/dt` of the cavity.
    Cavity {
        /// Name in messages and in the summary.
        name: String,
        /// The chamber's wall node.
        wall: HydraulicPort,
        /// The structure cavity.
        cavity: CavityId,
    },
    /// A network mechanical port (of a C-type component) on a node set: the set moves as the
    /// port's Q side, `F = c + Zc·v` with `v` the set's mean velocity along `axis`, and takes the
    /// force `−F·axis`.
    Mechanical {
        /// Name in messages and in the summary.
        name: String,
        /// The network node.
        port: MechanicalPort,
        /// The node set's coupled force.
        force: ForceSetId,
        /// The node set's nodes.
        nodes: Vec<u32>,
        /// Unit direction of positive port velocity (from the structure into the network
        /// component), in structure coordinates.
        axis: [f64; 3],
        /// Mean position of the set along `axis` at the start [m] (port position `x = 0`).
        x0_m: f64,
    },
    /// A structure quantity written to a network signal node every network step.
    Signal {
        /// Name in messages.
        name: String,
        /// The signal node (a `cosim.structure_signal` output).
        out: SignalPort,
        /// What is measured.
        source: SignalSource,
    },
    /// A force on a node set, `force_n × signal`.
    NodeForce {
        /// Name in messages.
        name: String,
        /// The node set's coupled force.
        force: ForceSetId,
        /// Force per unit signal [N].
        force_n: [f64; 3],
        /// The scaling signal.
        signal: SignalPort,
    },
    /// A velocity prescribed on a node set, `velocity_m_s × signal`.
    NodeVelocity {
        /// Name in messages.
        name: String,
        /// The node set's coupled velocity.
        set: VelocitySetId,
        /// Velocity per unit signal [m/s].
        velocity_m_s: [f64; 3],
        /// The scaling signal.
        signal: SignalPort,
    },
    /// A pressure on a segment set, `scale × signal` [Pa]: a load from the network with no
    /// volume handed back (the oil in a housing channel around a liner).
    SurfacePressure {
        /// Name in messages.
        name: String,
        /// The segment set's coupled pressure.
        set: PressureSetId,
        /// Pressure per unit signal.
        scale: f64,
        /// The signal (a pressure sensor's output).
        signal: SignalPort,
    },
}

impl Coupling {
    /// The coupling's name.
    pub fn name(&self) -> &str {
        match self {
            Coupling::Cavity { name, .. }
            | Coupling::Mechanical { name, .. }
            | Coupling::Signal { name, .. }
            | Coupling::NodeForce { name, .. }
            | Coupling::NodeVelocity { name, .. }
            | Coupling::SurfacePressure { name, .. } => name,
        }
    }
}

/// Which of a sealing gap's fitted values a signal carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GapQuantity {
    /// Mean gap height `h` [m].
    Height,
    /// Eccentricity `e` [m].
    Eccentricity,
    /// Tilt [rad].
    Tilt,
    /// Axial overlap [m].
    Overlap,
}

impl GapQuantity {
    /// Position in [`Structure::gap_signals`].
    pub fn index(self) -> usize {
        match self {
            GapQuantity::Height => 0,
            GapQuantity::Eccentricity => 1,
            GapQuantity::Tilt => 2,
            GapQuantity::Overlap => 3,
        }
    }
}

/// A quantity of the structure a signal coupling measures.
#[derive(Clone, Debug)]
pub enum SignalSource {
    /// Mean position of the nodes along `axis`, relative to `origin_m` [m].
    Position {
        /// The nodes (a node set or a part's nodes).
        nodes: Vec<u32>,
        /// Unit direction.
        axis: [f64; 3],
        /// Point where the value is 0 [m].
        origin_m: [f64; 3],
    },
    /// Mean velocity of the nodes along `axis` [m/s].
    Velocity {
        /// The nodes.
        nodes: Vec<u32>,
        /// Unit direction.
        axis: [f64; 3],
    },
    /// A fitted sealing-gap value.
    Gap {
        /// The gap ([`Structure::gap_id`]).
        gap: GapId,
        /// Which value.
        quantity: GapQuantity,
    },
    /// Mean normal stress of a cross-section [Pa] (tension positive).
    SectionStress(SectionSelection),
}

impl SignalSource {
    /// The value in the structure's current state (gap values as of the last
    /// [`Structure::update_gaps`]). No allocation.
    pub fn value(&self, s: &Structure) -> f64 {
        match self {
            SignalSource::Position {
                nodes,
                axis,
                origin_m,
            } => {
                let pos = s.positions();
                let mut sum = 0.0;
                for &n in nodes {
                    let p = pos[n as usize];
                    sum += (p[0] - origin_m[0]) * axis[0]
                        + (p[1] - origin_m[1]) * axis[1]
                        + (p[2] - origin_m[2]) * axis[2];
                }
                sum / nodes.len() as f64
            }
            SignalSource::Velocity { nodes, axis } => mean_along(s.velocities(), nodes, *axis),
            SignalSource::Gap { gap, quantity } => s.gap_signals(*gap)[quantity.index()],
            SignalSource::SectionStress(sel) => s.section_mean_normal_stress_pa(sel),
        }
    }

    /// True for a gap value (the coupler then fits the gaps every exchange).
    pub fn needs_gaps(&self) -> bool {
        matches!(self, SignalSource::Gap { .. })
    }
}

/// Mean of `v·axis` over `nodes`.
#[inline]
pub(crate) fn mean_along(v: &[[f64; 3]], nodes: &[u32], axis: [f64; 3]) -> f64 {
    let mut sum = 0.0;
    for &n in nodes {
        let x = v[n as usize];
        sum += x[0] * axis[0] + x[1] * axis[1] + x[2] * axis[2];
    }
    sum / nodes.len() as f64
}

/// How many structure steps a network step takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SubstepChoice {
    /// The fewest that keep the structure's step at or below its stable step.
    #[default]
    Auto,
    /// Exactly this many.
    Fixed(u32),
}

/// The structure's sub-steps `k` per network step `dt_network_s`, with the structure's step
/// `Δt_s = Δt_n/k`: for [`SubstepChoice::Auto`] the smallest `k` with `Δt_n/k ≤ stable_s`; a
/// fixed `k` is refused when `Δt_n/k` exceeds `stable_s`. `requested_s` is a structure step the
/// model asks for (`[structure] time_step_s`): `Δt_n` must then be a whole multiple of it.
pub fn choose_substeps(
    dt_network_s: f64,
    stable_s: f64,
    requested_s: Option<f64>,
    choice: SubstepChoice,
) -> Result<u32, String> {
    const MAX_SUBSTEPS: f64 = 1e6;
    if let Some(dt_s) = requested_s {
        let ratio = dt_network_s / dt_s;
        let k = ratio.round();
        if k.is_nan() || k < 1.0 || (ratio - k).abs() > 1e-6 * k {
            return Err(format!(
                "the network step {dt_network_s:e} s is not a whole multiple of the structure step {dt_s:e} s (ratio {ratio})"
            ));
        }
        if let SubstepChoice::Fixed(f) = choice {
            if f as f64 != k {
                return Err(format!(
                    "structure_substeps = {f} contradicts the steps: {dt_network_s:e} s / {dt_s:e} s = {k}"
                ));
            }
        }
        if dt_network_s / k > stable_s * (1.0 + 1e-12) {
            return Err(format!(
                "the structure step {dt_s:e} s is above its stable step {stable_s:e} s"
            ));
        }
        return Ok(k as u32);
    }
    match choice {
        SubstepChoice::Fixed(k) => {
            if k == 0 {
                return Err("structure_substeps must be at least 1".into());
            }
            let dt_s = dt_network_s / k as f64;
            if dt_s > stable_s * (1.0 + 1e-12) {
                return Err(format!(
                    "{k} structure sub-steps give a step of {dt_s:e} s, above the structure's stable step {stable_s:e} s; use at least {}",
                    (dt_network_s / stable_s).ceil()
                ));
            }
            Ok(k)
        }
        SubstepChoice::Auto => {
            let k = (dt_network_s / stable_s * (1.0 - 1e-12)).ceil().max(1.0);
            if k.is_nan() || k > MAX_SUBSTEPS {
                return Err(format!(
                    "the structure's stable step {stable_s:e} s would need {k} sub-steps per network step of {dt_network_s:e} s"
                ));
            }
            Ok(k as u32)
        }
    }
}

/// The resolved couplings of a model and the choice of sub-steps.
#[derive(Clone, Debug, Default)]
pub struct CouplingPlan {
    /// The couplings, in the model's order.
    pub couplings: Vec<Coupling>,
    /// Structure sub-steps per network step.
    pub substeps: SubstepChoice,
    /// Network steps by which the structure's answer reaches the network late (0: the step
    /// it was asked in; book: theory/coupling.md#exchange-lag).
    pub lag_steps: u32,
}

/// Mean position of `nodes` along `axis` [m].
pub fn mean_position(s: &Structure, nodes: &[u32], axis: [f64; 3]) -> f64 {
    mean_along(s.positions(), nodes, axis)
}
