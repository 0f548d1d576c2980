//! Segment-based node-to-surface contact with a pluggable normal law.
//!
//! Each contact side holds the slave nodes of one surface and the master segments of the other; a
//! two-way contact has two sides. Each slave point keeps a list of the master segments it can
//! reach ([`candidates`]: built from a bucket grid of master-segment centroids, counting sort into
//! preallocated arrays, and kept until a node has moved a skin); every step each slave point is
//! projected onto the nearby bilinear segments of its list, and the [`ContactLaw`] turns gap and gap rate into a pressure, applied
//! over the slave node's tributary area. Coulomb friction acts on the relative tangential velocity.
//!
//! Two integration schemes ([`ContactIntegration`]):
//!
//! - `Node` (default): one law entry per slave node, force `p·A_node` along the master normal at the
//!   node's projection, spread to the master segment's nodes with the bilinear shape functions
//!   `N_b(s, t)` of the projection point.
//! - `Segment`: one law entry per Gauss point, 2×2 points on each slave face. A point at `(ξ, η)`
//!   of slave face `k` sits at `x = Σ N_a(ξ, η) x_a` and moves with `v = Σ N_a v_a`; it is
//!   projected onto the master surface like a node; its force `f = p·J(ξ, η)·n` (J: the face's area
//!   Jacobian, Gauss weight 1) goes to the slave face's nodes with `N_a(ξ, η)` and, reversed, to
//!   the master segment's nodes with `N_b(s, t)`. The pressure is thus integrated over the faces,
//!   not lumped at the nodes, so a smooth surface gets a smooth pressure. The nodal
//!   [`ContactSideState::pressure_pa`] is the area average `Σ N_a p J / A_a`.
//!
//! A law with [`ContactLaw::prescribed_pressure`] (a physical film pressure, not a penalty) in a
//! two-way contact applies half its pressure on each side, so the film is counted once.
//!
//! Wear ([`super::wear`]): per slave node, [`ContactSideState::pressure_pa`] and
//! [`ContactSideState::sliding_speed_m_s`] hold the last step's contact pressure and sliding speed;
//! a contact with a [`WearLaw`] accumulates [`ContactSideState::wear`] after each force evaluation.

mod candidates;

use super::error::StructureError;
use super::mesh::{cross, dot, norm, quad_area_vector, scale, sub};
use super::wear::{WearBatch, WearHistory, WearHistoryVariable, WearLaw, WearState, WearSummary};
use candidates::{CandidateLists, SKIN_FRACTION};

/// Inputs of one batched law evaluation: one entry per slave node (node integration) or per Gauss
/// point (segment integration) of a contact side.
///
/// `gap_m` is the signed normal distance to the master surface (negative: penetration;
/// `f64::INFINITY` where no master segment is near); `gap_rate_m_s` its rate (negative: closing).
pub struct ContactBatch<'a> {
    /// Signed gap [m].
    pub gap_m: &'a [f64],
    /// Gap rate [m/s].
    pub gap_rate_m_s: &'a [f64],
    /// Penalty stiffness per unit area [Pa/m]: `k_segment / A_slave` with `k = f·K·A²/V` (or the
    /// soft-option value).
    pub penalty_pa_per_m: &'a [f64],
    /// Simulation time [s].
    pub time_s: f64,
    /// Area the entry's pressure acts on [m²] (tributary node area or Gauss-point area).
    pub area_m2: &'a [f64],
    /// Reduced mass of the entry and the master surface at its projection [kg] (`INFINITY` where
    /// both sides are kinematically driven): stability caps such as `0.5·m*/Δt` use it.
    pub mass_kg: &'a [f64],
    /// Time step [s].
    pub time_step_s: f64,
}

/// Where a contact evaluates its law (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ContactIntegration {
    /// One entry per slave node.
    #[default]
    Node,
    /// 2×2 Gauss points on each slave face.
    Segment,
}

/// The normal law of a contact: pressure from gap and gap rate.
///
/// Object safe and coarse: one call per contact side per step over all its slave nodes, so it can
/// later be implemented by plugins across a C ABI (an oil film law `p(gap, gap_rate)` is the next).
pub trait ContactLaw: Send + Sync {
    /// Type name, e.g. `"penalty"`.
    fn name(&self) -> &str;
    /// Parameters as `(name, value)` pairs in SI units (metadata for reports).
    fn parameters(&self) -> Vec<(String, f64)>;
    /// Largest positive gap [m] at which the law can give a non-zero pressure (0 for penalty).
    fn search_distance_m(&self) -> f64 {
        0.0
    }
    /// `true` for a physical (film) pressure rather than a penalty: a two-way contact then applies
    /// half of it on each side so the pressure is counted once (default `false`).
    fn prescribed_pressure(&self) -> bool {
        false
    }
    /// Writes the contact pressure [Pa] (positive: pushes the surfaces apart) for each entry.
    ///
    /// An `Err` stops the run with the contact's name, the law and the time (plugin laws report a
    /// panic this way); it must not allocate on the good path.
    fn pressure(&self, batch: &ContactBatch<'_>, pressure_pa: &mut [f64]) -> Result<(), String>;
}

/// Penalty law: `p = k_A · max(0, −gap)` (LS-DYNA Theory Manual §23.8, `k = f·K·A²/V`).
#[derive(Clone, Copy, Debug, Default)]
pub struct PenaltyLaw;

impl ContactLaw for PenaltyLaw {
    fn name(&self) -> &str {
        "penalty"
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
    fn pressure(&self, b: &ContactBatch<'_>, p: &mut [f64]) -> Result<(), String> {
        for i in 0..p.len() {
            let g = b.gap_m[i];
            p[i] = if g < 0.0 {
                -g * b.penalty_pa_per_m[i]
            } else {
                0.0
            };
        }
        Ok(())
    }
}

/// Per-slave-node results of one contact side (read-only view for outputs and wear).
pub struct ContactSideState {
    /// Slave node indices (global).
    pub slave_nodes: Vec<u32>,
    /// Tributary area of each slave node [m²].
    pub slave_area_m2: Vec<f64>,
    /// Signed gap of the last step [m] (`INFINITY`: no segment near).
    pub gap_m: Vec<f64>,
    /// Gap rate [m/s].
    pub gap_rate_m_s: Vec<f64>,
    /// Contact pressure [Pa].
    pub pressure_pa: Vec<f64>,
    /// Sliding speed (tangential relative speed) [m/s].
    pub sliding_speed_m_s: Vec<f64>,
    /// Slave faces (global node indices).
    pub slave_segments: Vec<[u32; 4]>,
    /// Resultant contact force on the slave surface over the last step [N].
    pub resultant_force_n: [f64; 3],
    /// Accumulated wear (contacts with a wear law).
    pub wear: Option<WearState>,
    pub(crate) penalty_pa_per_m: Vec<f64>,
    pub(crate) slave_eff_mass: Vec<f64>,
    pub(crate) entry_mass: Vec<f64>,
    pub(crate) slave_seg_local: Vec<[u32; 4]>,
    pub(crate) master_eff_mass: Vec<f64>,
    pub(crate) master_area: Vec<f64>,
    pub(crate) gauss: Option<GaussPoints>,
    pub(crate) seg_of_slave: Vec<u32>,
    pub(crate) st_of_slave: Vec<[f64; 2]>,
    pub(crate) force: Vec<[f64; 3]>,
    // master segments
    pub(crate) master: Vec<[u32; 4]>,
    pub(crate) master_k: Vec<f64>,
    // bucket grid
    centroid: Vec<[f64; 3]>,
    radius: Vec<f64>,
    /// Per master segment: its box (`[lo, hi]`, widened for the 2 % extension), unit mean
    /// normal and warp (largest node distance from its mean plane), for [`SegmentBounds`].
    bounds: Vec<SegmentBounds>,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cell_fill: Vec<u32>,
    sorted: Vec<u32>,
    /// Per slave point, the master segments it can reach ([`candidates`]).
    lists: CandidateLists,
}

/// Per-Gauss-point arrays of a segment-integrated side (4 per slave face).
pub(crate) struct GaussPoints {
    pub gap_m: Vec<f64>,
    pub gap_rate_m_s: Vec<f64>,
    pub penalty_pa_per_m: Vec<f64>,
    pub area_m2: Vec<f64>,
    pub mass_kg: Vec<f64>,
    pub pressure_pa: Vec<f64>,
    pub seg: Vec<u32>,
    pub st: Vec<[f64; 2]>,
    pub force: Vec<[f64; 3]>,
}

impl GaussPoints {
    fn new(n: usize) -> Self {
        GaussPoints {
            gap_m: vec![f64::INFINITY; n],
            gap_rate_m_s: vec![0.0; n],
            penalty_pa_per_m: vec![0.0; n],
            area_m2: vec![0.0; n],
            mass_kg: vec![0.0; n],
            pressure_pa: vec![0.0; n],
            seg: vec![NONE; n],
            st: vec![[0.0; 2]; n],
            force: vec![[0.0; 3]; n],
        }
    }
}

/// 2×2 Gauss points on [−1, 1]² (weights 1).
const GP: f64 = 0.577_350_269_189_625_8;
const GAUSS_2X2: [[f64; 2]; 4] = [[-GP, -GP], [GP, -GP], [GP, GP], [-GP, GP]];

const NONE: u32 = u32::MAX;

/// Reduced mass `m_a m_b/(m_a + m_b)`; an infinite (kinematic) side leaves the other.
#[inline]
fn reduced(a: f64, b: f64) -> f64 {
    if a.is_infinite() {
        b
    } else if b.is_infinite() {
        a
    } else {
        a * b / (a + b)
    }
}

/// Static data of one contact side, assembled at build.
pub(crate) struct SideData {
    pub slaves: Vec<u32>,
    pub slave_area: Vec<f64>,
    pub slave_eff_mass: Vec<f64>,
    pub slave_segments: Vec<[u32; 4]>,
    pub master: Vec<[u32; 4]>,
    pub master_k: Vec<f64>,
    pub master_eff_mass: Vec<f64>,
    pub master_area: Vec<f64>,
}

impl ContactSideState {
    pub(crate) fn new(d: SideData, integration: ContactIntegration) -> Self {
        let SideData {
            slaves,
            slave_area,
            slave_eff_mass,
            slave_segments,
            master,
            master_k,
            master_eff_mass,
            master_area,
        } = d;
        let ns = slaves.len();
        let nm = master.len();
        let cells = (8 * nm).max(64);
        let slave_seg_local = slave_segments
            .iter()
            .map(|s| s.map(|n| slaves.binary_search(&n).map_or(0, |i| i as u32)))
            .collect();
        let gauss = (integration == ContactIntegration::Segment)
            .then(|| GaussPoints::new(4 * slave_segments.len()));
        let points = match integration {
            ContactIntegration::Node => ns,
            ContactIntegration::Segment => 4 * slave_segments.len(),
        };
        let mut tracked: Vec<u32> = slaves
            .iter()
            .copied()
            .chain(master.iter().flatten().copied())
            .collect();
        tracked.sort_unstable();
        tracked.dedup();
        ContactSideState {
            slave_nodes: slaves,
            slave_area_m2: slave_area,
            gap_m: vec![f64::INFINITY; ns],
            gap_rate_m_s: vec![0.0; ns],
            pressure_pa: vec![0.0; ns],
            sliding_speed_m_s: vec![0.0; ns],
            slave_segments,
            resultant_force_n: [0.0; 3],
            wear: None,
            penalty_pa_per_m: vec![0.0; ns],
            slave_eff_mass,
            entry_mass: vec![f64::INFINITY; ns],
            slave_seg_local,
            master_eff_mass,
            master_area,
            gauss,
            seg_of_slave: vec![NONE; ns],
            st_of_slave: vec![[0.0; 2]; ns],
            force: vec![[0.0; 3]; ns],
            master,
            master_k,
            centroid: vec![[0.0; 3]; nm],
            radius: vec![0.0; nm],
            bounds: vec![SegmentBounds::default(); nm],
            cell_of: vec![0; nm],
            cell_start: vec![0; cells + 1],
            cell_fill: vec![0; cells],
            sorted: vec![0; nm],
            lists: CandidateLists::new(points, tracked),
        }
    }
}

/// The error of a failed law of contact `contact`.
#[cold]
fn law_failed(
    contact: &str,
    kind: &'static str,
    law: &str,
    time_s: f64,
    message: String,
) -> StructureError {
    StructureError::LawFailed {
        kind,
        law: law.to_string(),
        owner: format!("contact '{contact}'"),
        time_s,
        message,
    }
}

/// One contact: law, friction and its one or two sides.
pub struct Contact {
    /// Contact name.
    pub name: String,
    /// Normal law.
    pub law: Box<dyn ContactLaw>,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Penalty scale f.
    pub penalty_scale: f64,
    /// Soft option.
    pub soft: bool,
    /// Sides (slave surface against master surface).
    pub sides: Vec<ContactSideState>,
    /// Accumulated contact energy (work absorbed by the interface) [J].
    pub energy_j: f64,
    /// Node or segment (Gauss-point) integration.
    pub integration: ContactIntegration,
    /// Wear law (post-processing; geometry unchanged).
    pub wear: Option<Box<dyn WearLaw>>,
    /// The wear law's history variables (in the order of [`WearState::history`]).
    pub wear_history: Vec<WearHistoryVariable>,
}

/// `Σ N_a·f_a` over the face's nodes `seg`: a nodal field (positions, velocities) at the point
/// whose shape functions are `n`.
#[inline]
fn interpolate(n: &[f64; 4], seg: [u32; 4], field: &[[f64; 3]]) -> [f64; 3] {
    let mut x = [0.0; 3];
    for a in 0..4 {
        let fa = field[seg[a] as usize];
        for c in 0..3 {
            x[c] += n[a] * fa[c];
        }
    }
    x
}

/// Shape functions of the bilinear quad at (s, t) and their derivatives.
#[inline]
fn shape(s: f64, t: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    (
        [
            0.25 * (1.0 - s) * (1.0 - t),
            0.25 * (1.0 + s) * (1.0 - t),
            0.25 * (1.0 + s) * (1.0 + t),
            0.25 * (1.0 - s) * (1.0 + t),
        ],
        [
            -0.25 * (1.0 - t),
            0.25 * (1.0 - t),
            0.25 * (1.0 + t),
            -0.25 * (1.0 + t),
        ],
        [
            -0.25 * (1.0 - s),
            -0.25 * (1.0 + s),
            0.25 * (1.0 + s),
            0.25 * (1.0 - s),
        ],
    )
}

/// Closest-point projection of `q` onto the bilinear segment `p` (Newton, 6 iterations).
/// Returns `(s, t, signed gap along the outward normal, unit normal)`.
#[inline]
pub(crate) fn project(p: &[[f64; 3]; 4], q: [f64; 3]) -> (f64, f64, f64, [f64; 3]) {
    let mut s = 0.0;
    let mut t = 0.0;
    let mut xs = [0.0; 3];
    let mut xt = [0.0; 3];
    let mut x = [0.0; 3];
    for _ in 0..6 {
        let (n, ns, nt) = shape(s, t);
        x = [0.0; 3];
        xs = [0.0; 3];
        xt = [0.0; 3];
        for a in 0..4 {
            for k in 0..3 {
                x[k] += n[a] * p[a][k];
                xs[k] += ns[a] * p[a][k];
                xt[k] += nt[a] * p[a][k];
            }
        }
        let r = sub(x, q);
        let a11 = dot(xs, xs);
        let a12 = dot(xs, xt);
        let a22 = dot(xt, xt);
        let b1 = -dot(xs, r);
        let b2 = -dot(xt, r);
        let det = a11 * a22 - a12 * a12;
        if !(det.abs() > 0.0) {
            break;
        }
        let ds = (b1 * a22 - b2 * a12) / det;
        let dt = (a11 * b2 - a12 * b1) / det;
        s = (s + ds).clamp(-2.0, 2.0);
        t = (t + dt).clamp(-2.0, 2.0);
        if ds.abs() + dt.abs() < 1e-10 {
            let (n, ns, nt) = shape(s, t);
            x = [0.0; 3];
            xs = [0.0; 3];
            xt = [0.0; 3];
            for a in 0..4 {
                for k in 0..3 {
                    x[k] += n[a] * p[a][k];
                    xs[k] += ns[a] * p[a][k];
                    xt[k] += nt[a] * p[a][k];
                }
            }
            break;
        }
    }
    let mut nrm = cross(xs, xt);
    let l = norm(nrm);
    if l > 0.0 {
        nrm = scale(nrm, 1.0 / l);
    } else {
        nrm = quad_area_vector(*p);
        let l = norm(nrm).max(f64::MIN_POSITIVE);
        nrm = scale(nrm, 1.0 / l);
    }
    (s, t, dot(sub(q, x), nrm), nrm)
}

/// Positions and velocities the contact kernel reads, and the force array it adds to.
pub(crate) struct ContactNodes<'a> {
    pub pos: &'a [[f64; 3]],
    pub vel: &'a [[f64; 3]],
    pub force: &'a mut [[f64; 3]],
}

impl Contact {
    /// Wear of all sides: max depth, worn area (nodal area where depth > 0) and worn volume
    /// (Σ depth·nodal area); `None` without a wear law.
    pub fn wear_summary(&self) -> Option<WearSummary> {
        self.wear.as_ref()?;
        let mut w = WearSummary::default();
        for side in &self.sides {
            let Some(ws) = &side.wear else { continue };
            for (d, a) in ws.depth_m.iter().zip(&side.slave_area_m2) {
                w.max_depth_m = w.max_depth_m.max(*d);
                if *d > 0.0 {
                    w.worn_area_m2 += a;
                    w.worn_volume_m3 += d * a;
                }
            }
        }
        Some(w)
    }

    /// Adds this contact's penalty springs to the stability terms of its slave nodes, for the
    /// stable step of [`super::Structure`] (called once at build; it does not allocate).
    ///
    /// A slave node `i` in contact is a spring `k_i` between its effective mass `m_i` and the
    /// master segment `j` it touches (mass `m_j`, the segment's mean effective nodal mass;
    /// infinite for kinematically driven nodes). The pair's frequency is `ω² = k/m*`, `m*` the
    /// reduced mass; which segment a node will touch is not known at build, so the largest master
    /// term is taken: `ω_c² = k_i/m_i + max_j k_j/m_j`. Node integration gives each slave node the
    /// segment's whole `k_j = f·K·A²/V` (LS-DYNA Theory Manual §23.8), so `k_i = max_j k_j`;
    /// segment integration spreads `k_j/A_j` over the slave faces, so `k_i = A_i·max_j(k_j/A_j)`
    /// with `A_i` the node's tributary area.
    ///
    /// Per slave node this adds `ω_c²` to `omega_c2`, raises `omega_el2` to the largest element
    /// frequency² on the master surface (`node_omega`: `2/Δt_crit` of the elements at each node,
    /// 0 for rigid nodes) and, for the soft option, adds `0.5·f` to `soft` (its stiffness
    /// `0.5·f·m*/Δt²` gives `ω²Δt² = 0.5·f` whatever the step). The laws see this penalty as
    /// [`ContactBatch::penalty_pa_per_m`]; a law that is stiffer than it is outside the estimate.
    pub(crate) fn add_stability_terms(
        &self,
        node_omega: &[f64],
        omega_el2: &mut [f64],
        omega_c2: &mut [f64],
        soft: &mut [f64],
    ) {
        for side in &self.sides {
            if side.master.is_empty() || side.slave_nodes.is_empty() {
                continue;
            }
            let (mut k_max, mut k_per_area, mut master_term, mut master_omega) =
                (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for (j, seg) in side.master.iter().enumerate() {
                let k = side.master_k[j];
                k_max = k_max.max(k);
                k_per_area = k_per_area.max(k / side.master_area[j]);
                master_term = master_term.max(k / side.master_eff_mass[j]);
                for &n in seg {
                    master_omega = master_omega.max(node_omega[n as usize]);
                }
            }
            for (i, &sn) in side.slave_nodes.iter().enumerate() {
                let k = match self.integration {
                    ContactIntegration::Node => k_max,
                    ContactIntegration::Segment => k_per_area * side.slave_area_m2[i],
                };
                let a = sn as usize;
                omega_c2[a] += k / side.slave_eff_mass[i] + master_term;
                let w = node_omega[a].max(master_omega);
                omega_el2[a] = omega_el2[a].max(w * w);
                if self.soft && self.integration == ContactIntegration::Node {
                    soft[a] += 0.5 * self.penalty_scale;
                }
            }
        }
    }

    /// The first half of a step's contact: the search and the law's pressures of every side. It
    /// reads the positions and velocities only and writes only this contact's state, so the
    /// contacts of a structure can evaluate concurrently; [`Self::apply`] then adds the forces
    /// in the contacts' order.
    pub(crate) fn evaluate(
        &mut self,
        pos: &[[f64; 3]],
        vel: &[[f64; 3]],
        dt: f64,
        time_s: f64,
    ) -> Result<(), StructureError> {
        let search = self.law.search_distance_m().max(0.0);
        for side in &mut self.sides {
            side.resultant_force_n = [0.0; 3];
            if side.master.is_empty() {
                continue;
            }
            side.prepare_search(pos, search, self.integration);
            let failed = match self.integration {
                ContactIntegration::Node => {
                    side.search(pos, vel, search, self.penalty_scale, self.soft, dt);
                    let batch = ContactBatch {
                        gap_m: &side.gap_m,
                        gap_rate_m_s: &side.gap_rate_m_s,
                        penalty_pa_per_m: &side.penalty_pa_per_m,
                        time_s,
                        area_m2: &side.slave_area_m2,
                        mass_kg: &side.entry_mass,
                        time_step_s: dt,
                    };
                    self.law.pressure(&batch, &mut side.pressure_pa).err()
                }
                ContactIntegration::Segment => {
                    side.search_gauss(pos, vel, search);
                    match &mut side.gauss {
                        Some(gp) => {
                            let batch = ContactBatch {
                                gap_m: &gp.gap_m,
                                gap_rate_m_s: &gp.gap_rate_m_s,
                                penalty_pa_per_m: &gp.penalty_pa_per_m,
                                time_s,
                                area_m2: &gp.area_m2,
                                mass_kg: &gp.mass_kg,
                                time_step_s: dt,
                            };
                            self.law.pressure(&batch, &mut gp.pressure_pa).err()
                        }
                        None => None,
                    }
                }
            };
            if let Some(m) = failed {
                return Err(law_failed(
                    &self.name,
                    "contact law",
                    self.law.name(),
                    time_s,
                    m,
                ));
            }
        }
        Ok(())
    }

    /// The second half ([`Self::evaluate`] first): the forces of every side added to
    /// `nodes.force`, then the wear. A failing wear law stops it with
    /// [`StructureError::LawFailed`].
    pub(crate) fn apply(
        &mut self,
        nodes: &mut ContactNodes<'_>,
        dt: f64,
        time_s: f64,
    ) -> Result<(), StructureError> {
        let weight = if self.sides.len() == 2 && self.law.prescribed_pressure() {
            0.5
        } else {
            1.0
        };
        for side in &mut self.sides {
            if side.master.is_empty() {
                continue;
            }
            match self.integration {
                ContactIntegration::Node => side.apply_forces(nodes, self.friction, dt, weight),
                ContactIntegration::Segment => {
                    side.apply_gauss_forces(nodes, self.friction, dt, weight)
                }
            }
            if let (Some(law), Some(w)) = (&self.wear, &mut side.wear) {
                for i in 0..w.in_contact.len() {
                    // In contact: pressure, or touching/penetrating.
                    w.in_contact[i] = side.pressure_pa[i] > 0.0 || side.gap_m[i] <= 0.0;
                }
                let batch = WearBatch {
                    pressure_pa: &side.pressure_pa,
                    sliding_speed_m_s: &side.sliding_speed_m_s,
                    hardness_pa: &w.hardness_pa,
                    in_contact: &w.in_contact,
                    depth_m: &w.depth_m,
                    sliding_distance_m: &w.sliding_distance_m,
                    node: &side.slave_nodes,
                    time_step_s: dt,
                    time_s,
                };
                let mut history = WearHistory::new(&mut w.history, w.history_count);
                if let Err(m) = law.wear_rate(&batch, &mut history, &mut w.rate) {
                    return Err(law_failed(&self.name, "wear law", law.name(), time_s, m));
                }
                for i in 0..w.rate.len() {
                    if w.in_contact[i] {
                        w.depth_m[i] += w.rate[i] * dt;
                        w.sliding_distance_m[i] += side.sliding_speed_m_s[i] * dt;
                    }
                }
            }
        }
        Ok(())
    }

    /// Adds the work absorbed by the interface over the step: `−F·v_rel·Δt` with the step-average
    /// velocities `½(v_old + v_new)`.
    pub(crate) fn accumulate_energy(&mut self, vel: &[[f64; 3]], vel_old: &[[f64; 3]], dt: f64) {
        let avg = |i: u32| {
            let (a, b) = (vel[i as usize], vel_old[i as usize]);
            [
                0.5 * (a[0] + b[0]),
                0.5 * (a[1] + b[1]),
                0.5 * (a[2] + b[2]),
            ]
        };
        for side in &self.sides {
            if let Some(gp) = &side.gauss {
                for (g, f) in gp.force.iter().enumerate() {
                    let j = gp.seg[g];
                    if j == NONE || *f == [0.0; 3] {
                        continue;
                    }
                    let seg = side.slave_segments[g / 4];
                    let [xi, eta] = GAUSS_2X2[g % 4];
                    let (ns, _, _) = shape(xi, eta);
                    let [s, t] = gp.st[g];
                    let (nm, _, _) = shape(s, t);
                    let m = side.master[j as usize];
                    let mut vr = [0.0; 3];
                    for a in 0..4 {
                        let (vs, vm) = (avg(seg[a]), avg(m[a]));
                        for k in 0..3 {
                            vr[k] += ns[a] * vs[k] - nm[a] * vm[k];
                        }
                    }
                    self.energy_j -= dot(*f, vr) * dt;
                }
                continue;
            }
            for (i, &sn) in side.slave_nodes.iter().enumerate() {
                let seg = side.seg_of_slave[i];
                if seg == NONE {
                    continue;
                }
                let f = side.force[i];
                if f == [0.0; 3] {
                    continue;
                }
                let m = side.master[seg as usize];
                let [s, t] = side.st_of_slave[i];
                let (n, _, _) = shape(s, t);
                let mut vr = avg(sn);
                for a in 0..4 {
                    let va = avg(m[a]);
                    for k in 0..3 {
                        vr[k] -= n[a] * va[k];
                    }
                }
                self.energy_j -= dot(f, vr) * dt;
            }
        }
    }
}

/// A bilinear face's points with `|s|, |t| ≤ 1.02` (the extent a projection is accepted in) lie
/// within `1.0404·r` of its centroid, `r` the largest centroid-to-node distance: `x − c` is
/// `Σ N_a·(p_a − c)` and the shape functions' absolute values sum to `max(1, |s|)·max(1, |t|)`,
/// at most 1.02² = 1.0404 there. Rounded up.
const EXTENT_BALL: f64 = 1.05;

/// What bounds a master segment's distance from below: its box and its mean plane.
#[derive(Clone, Copy, Debug, Default)]
struct SegmentBounds {
    lo: [f64; 3],
    hi: [f64; 3],
    normal: [f64; 3],
    warp: f64,
}

impl SegmentBounds {
    /// The bounds of the face with nodes `p` and centroid `c`. Its points with `|s|, |t| ≤ 1.02`
    /// are `Σ N_a·p_a` with `Σ N_a = 1` and negative weights of at most 0.0202 in all, so each
    /// coordinate lies within 2.02 % of the nodes' spread outside their range (the box is
    /// widened by 3 %), and their distance from the mean plane is at most `1.0404·warp`.
    fn of(p: &[[f64; 3]; 4], c: [f64; 3]) -> Self {
        let (mut lo, mut hi) = (p[0], p[0]);
        for q in &p[1..] {
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        for k in 0..3 {
            let pad = 0.03 * (hi[k] - lo[k]);
            lo[k] -= pad;
            hi[k] += pad;
        }
        let a = quad_area_vector(*p);
        let l = norm(a);
        if !(l > 0.0) || !l.is_finite() {
            // A degenerate face: only the box bounds it.
            return SegmentBounds {
                lo,
                hi,
                normal: [0.0; 3],
                warp: f64::INFINITY,
            };
        }
        let normal = scale(a, 1.0 / l);
        let warp = p
            .iter()
            .map(|q| dot(sub(*q, c), normal).abs())
            .fold(0.0, f64::max);
        SegmentBounds {
            lo,
            hi,
            normal,
            warp,
        }
    }

    /// `true` when no point of a nearly flat face (warp at most 1 % of `r`) can be accepted:
    /// `q` is more than `search` in front of it or more than `r` behind it. For such a face the
    /// projection's foot `x` is the nearest point, so `q − x` lies along the local normal, which
    /// is within a degree of the mean one: the signed gap `g` has the sign of `(q − x)·n` and
    /// `|g| ≥ |(q − x)·n|`, while `(q − x)·n` differs from `(q − c)·n` by `(x − c)·n`, at most
    /// `1.0404·warp` — the same test as [`ContactSideState::candidate`]'s band, made before the
    /// projection (with `10⁻⁹·r` to spare for round-off, which the band counts as touching).
    #[inline]
    fn rejects(&self, q: [f64; 3], c: [f64; 3], search: f64, r: f64) -> bool {
        if !(self.warp <= 0.01 * r) {
            return false;
        }
        let h = dot(sub(q, c), self.normal);
        // A gap within round-off of zero counts as touching (`candidate`): keep those.
        let w = EXTENT_BALL * self.warp + 1e-9 * r;
        h - w > search || h + w < -r
    }

    /// A lower bound of the distance from `q` to the face (within its 2 % extension): the
    /// larger of the distance to its box and the distance to its mean plane less the warp.
    #[inline]
    fn lower_bound(&self, q: [f64; 3], c: [f64; 3]) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let d = (self.lo[k] - q[k]).max(q[k] - self.hi[k]).max(0.0);
            d2 += d * d;
        }
        let plane = dot(sub(q, c), self.normal).abs() - EXTENT_BALL * self.warp;
        d2.sqrt().max(plane)
    }
}

/// The bucket grid of one side (built with the candidate lists).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid {
    lo: [f64; 3],
    h: f64,
    dims: [usize; 3],
}

impl Grid {
    /// The cell of point `q` (its indices may lie one outside the grid: the neighbours then
    /// still reach into it), or `None` when no cell around it is in the grid.
    #[inline]
    fn cell_of(&self, q: [f64; 3]) -> Option<[i64; 3]> {
        let mut ci = [0i64; 3];
        for k in 0..3 {
            let f = ((q[k] - self.lo[k]) / self.h).floor();
            // `!(≥)` also refuses a non-finite coordinate.
            if !(f >= -1.0 && f <= self.dims[k] as f64) {
                return None;
            }
            ci[k] = f as i64;
        }
        Some(ci)
    }

    /// Calls `f` with every cell of the grid among the 27 around cell `ci`.
    #[inline]
    fn for_each_neighbour(&self, ci: [i64; 3], mut f: impl FnMut(usize)) {
        let dims = self.dims;
        for dz in -1..=1i64 {
            let cz = ci[2] + dz;
            if cz < 0 || cz >= dims[2] as i64 {
                continue;
            }
            for dy in -1..=1i64 {
                let cy = ci[1] + dy;
                if cy < 0 || cy >= dims[1] as i64 {
                    continue;
                }
                for dx in -1..=1i64 {
                    let cx = ci[0] + dx;
                    if cx < 0 || cx >= dims[0] as i64 {
                        continue;
                    }
                    f(((cz as usize * dims[1]) + cy as usize) * dims[0] + cx as usize);
                }
            }
        }
    }
}

impl ContactSideState {
    /// Centroid, radius and bounds of every master segment at `pos`; returns the centroids' box
    /// and the largest radius.
    fn update_segments(&mut self, pos: &[[f64; 3]]) -> ([f64; 3], [f64; 3], f64) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut rmax: f64 = 0.0;
        for (j, seg) in self.master.iter().enumerate() {
            let p = seg.map(|n| pos[n as usize]);
            let c = [
                0.25 * (p[0][0] + p[1][0] + p[2][0] + p[3][0]),
                0.25 * (p[0][1] + p[1][1] + p[2][1] + p[3][1]),
                0.25 * (p[0][2] + p[1][2] + p[2][2] + p[3][2]),
            ];
            let r = p.iter().map(|q| norm(sub(*q, c))).fold(0.0, f64::max);
            self.centroid[j] = c;
            self.radius[j] = r;
            self.bounds[j] = SegmentBounds::of(&p, c);
            rmax = rmax.max(r);
            for k in 0..3 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        (lo, hi, rmax)
    }

    /// Sorts the master segments into a bucket grid of cells at least `rmax + reach` wide over
    /// the centroids' box `lo..hi` (counting sort into preallocated arrays, no allocation).
    fn bucket_sort(&mut self, lo: [f64; 3], hi: [f64; 3], rmax: f64, reach: f64) -> Grid {
        let cap = self.cell_fill.len();
        let mut h = (rmax + reach).max(1e-12);
        let mut dims = [1usize; 3];
        loop {
            let mut total = 1usize;
            for k in 0..3 {
                dims[k] = (((hi[k] - lo[k]) / h).floor() as usize).saturating_add(1);
                total = total.saturating_mul(dims[k]);
            }
            // Non-finite coordinates (a blown-up state) must not loop forever.
            if total <= cap || !h.is_finite() || !(hi[0] - lo[0]).is_finite() {
                break;
            }
            h *= 1.5;
        }
        if dims.iter().fold(1usize, |a, &d| a.saturating_mul(d)) > cap {
            dims = [1; 3];
        }
        let ncell = dims[0] * dims[1] * dims[2];
        for c in &mut self.cell_start[..=ncell] {
            *c = 0;
        }
        for j in 0..self.master.len() {
            let c = self.centroid[j];
            let ix = |k: usize| (((c[k] - lo[k]) / h) as usize).min(dims[k] - 1);
            let cell = (ix(2) * dims[1] + ix(1)) * dims[0] + ix(0);
            self.cell_of[j] = cell as u32;
            self.cell_start[cell + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_fill[..ncell].copy_from_slice(&self.cell_start[..ncell]);
        for j in 0..self.master.len() {
            let c = self.cell_of[j] as usize;
            self.sorted[self.cell_fill[c] as usize] = j as u32;
            self.cell_fill[c] += 1;
        }
        Grid { lo, h, dims }
    }

    /// Slave point `p` at `pos` and the nodes its search skips: slave node `p` (node
    /// integration) or Gauss point `p % 4` of slave face `p / 4` (segment integration).
    #[inline]
    fn slave_point(
        &self,
        pos: &[[f64; 3]],
        p: usize,
        integration: ContactIntegration,
    ) -> ([f64; 3], [u32; 4]) {
        match integration {
            ContactIntegration::Node => {
                let sn = self.slave_nodes[p];
                (pos[sn as usize], [sn; 4])
            }
            ContactIntegration::Segment => {
                let seg = self.slave_segments[p / 4];
                let [xi, eta] = GAUSS_2X2[p % 4];
                let (n, _, _) = shape(xi, eta);
                (interpolate(&n, seg, pos), seg)
            }
        }
    }

    /// Before a step's search: the master segments' centroids, radii and bounds at `pos`, and
    /// the candidate lists built again when some node of the side has moved a skin since they
    /// were built ([`candidates`]).
    fn prepare_search(&mut self, pos: &[[f64; 3]], search: f64, integration: ContactIntegration) {
        let (lo, hi, rmax) = self.update_segments(pos);
        if !self.lists.stale(pos) {
            return;
        }
        let skin = SKIN_FRACTION * rmax;
        let margin = 6.0 * skin;
        // Cells `2·r_max + s + 6·δ` wide: the 27 around a point hold every segment it can list.
        let grid = self.bucket_sort(lo, hi, rmax, rmax + search + margin);
        self.lists.start(pos, skin, grid);
        let points = match integration {
            ContactIntegration::Node => self.slave_nodes.len(),
            ContactIntegration::Segment => 4 * self.slave_segments.len(),
        };
        for p in 0..points {
            let (q, exclude) = self.slave_point(pos, p, integration);
            let Some(ci) = grid.cell_of(q) else { continue };
            grid.for_each_neighbour(ci, |cell| {
                for &j in
                    &self.sorted[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
                {
                    let seg = self.master[j as usize];
                    if seg.iter().any(|n| exclude.contains(n)) {
                        continue;
                    }
                    let reach = 2.0 * self.radius[j as usize] + search + margin;
                    let d = sub(q, self.centroid[j as usize]);
                    if dot(d, d) <= reach * reach {
                        self.lists.push(p, j);
                    }
                }
            });
        }
    }

    /// Projects `q` on master segment `j`: `(s, t, signed gap)` when the foot lies on it (within
    /// 2 % of its parametric extent) and the gap is in the search band, as [`Self::closest`]
    /// accepts a candidate.
    #[inline]
    fn candidate(
        &self,
        pos: &[[f64; 3]],
        j: u32,
        q: [f64; 3],
        search: f64,
    ) -> Option<([f64; 2], f64)> {
        let seg = self.master[j as usize];
        let r = self.radius[j as usize];
        let p = seg.map(|n| pos[n as usize]);
        let (s, t, g, _) = project(&p, q);
        // Touching to round-off counts as touching (gap 0).
        let g = if g.abs() <= 1e-12 * r { 0.0 } else { g };
        if s.abs() > 1.02 || t.abs() > 1.02 || g > search || g < -r {
            return None;
        }
        Some(([s, t], g))
    }

    /// The nearest master segment to slave point `p` (at `q`) within the search band:
    /// `(segment, [s, t], signed gap)`; of equally near ones the first in the list's order.
    ///
    /// The segments looked at are those of the point's candidate list (or, when the list
    /// overflowed, the 27 bucket cells around it, skipping segments that share a node with
    /// `exclude`); of them a segment is taken only with `|q − c| ≤ 2·r + s` (`c` its centroid,
    /// `r` its largest centroid-to-node distance, `s` the search distance), so the answer is the
    /// one a search over all segments gives ([`candidates`]).
    ///
    /// `hint` is the segment the point found in the last step (or `NONE`): its gap `|g|` bounds
    /// the answer's, so a segment whose nearest possible point is farther than `|g|` cannot be
    /// nearer or as near and is not projected. Its distance is bounded from below by
    /// `|q − c| − 1.05·r` (the face and its 2 % extension lie in the ball of radius `1.0404·r`,
    /// [`EXTENT_BALL`]), by the distance to its box and by the distance to its mean plane less
    /// its warp ([`SegmentBounds`]). The hint only saves the projections of the segments around
    /// it (one or two instead of about ten for a point sliding in a bore).
    #[allow(clippy::too_many_arguments)]
    fn closest(
        &self,
        pos: &[[f64; 3]],
        p: usize,
        q: [f64; 3],
        exclude: &[u32; 4],
        search: f64,
        hint: u32,
    ) -> Option<(u32, [f64; 2], f64)> {
        let mut bound = f64::INFINITY;
        if hint != NONE && (hint as usize) < self.master.len() {
            let seg = self.master[hint as usize];
            if !seg.iter().any(|n| exclude.contains(n)) {
                if let Some((_, g)) = self.candidate(pos, hint, q, search) {
                    bound = g.abs();
                }
            }
        }
        let (best, best_abs) = self.scan(pos, p, q, exclude, search, bound);
        if best_abs <= bound {
            return best;
        }
        // Nothing as near as the hint among the candidates (the hint was skipped or is no
        // longer one): the unbounded search, which is what the answer must be.
        if bound.is_finite() {
            return self.scan(pos, p, q, exclude, search, f64::INFINITY).0;
        }
        best
    }

    /// Point `p`'s candidates: the nearest accepted segment and its `|gap|`, projecting only
    /// the segments whose ball reaches within `bound` of `q`.
    #[inline]
    fn scan(
        &self,
        pos: &[[f64; 3]],
        p: usize,
        q: [f64; 3],
        exclude: &[u32; 4],
        search: f64,
        bound: f64,
    ) -> (Option<(u32, [f64; 2], f64)>, f64) {
        let mut best: Option<(u32, [f64; 2], f64)> = None;
        let mut best_abs = f64::INFINITY;
        let mut consider = |j: u32| {
            let r = self.radius[j as usize];
            let c = self.centroid[j as usize];
            let d = sub(q, c);
            let dc2 = dot(d, d);
            let reach = 2.0 * r + search;
            if dc2 > reach * reach {
                return;
            }
            let bounds = &self.bounds[j as usize];
            if bounds.rejects(q, c, search, r) {
                return;
            }
            if bound.is_finite()
                && (dc2.sqrt() - EXTENT_BALL * r > bound || bounds.lower_bound(q, c) > bound)
            {
                return;
            }
            let Some((st, g)) = self.candidate(pos, j, q, search) else {
                return;
            };
            if g.abs() < best_abs {
                best_abs = g.abs();
                best = Some((j, st, g));
            }
        };
        match self.lists.of(p) {
            Some(list) => list.iter().for_each(|&j| consider(j)),
            None => {
                // An overflowed list: the bucket grid of the last build (valid while no node
                // has moved a skin, [`candidates`]).
                let Some(grid) = self.lists.grid() else {
                    return (None, f64::INFINITY);
                };
                let Some(ci) = grid.cell_of(q) else {
                    return (None, f64::INFINITY);
                };
                grid.for_each_neighbour(ci, |cell| {
                    for &j in &self.sorted
                        [self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
                    {
                        if !self.master[j as usize].iter().any(|n| exclude.contains(n)) {
                            consider(j);
                        }
                    }
                });
            }
        }
        (best, best_abs)
    }

    /// Unit normal of master segment `j` at `(s, t)` and the master velocity there.
    #[inline]
    fn master_state(
        &self,
        pos: &[[f64; 3]],
        vel: &[[f64; 3]],
        j: u32,
        st: [f64; 2],
    ) -> ([f64; 3], [f64; 3]) {
        let seg = self.master[j as usize];
        let p = seg.map(|n| pos[n as usize]);
        let (_, _, _, nrm) = project_normal_at(&p, st[0], st[1]);
        let (n, _, _) = shape(st[0], st[1]);
        (nrm, interpolate(&n, seg, vel))
    }

    #[allow(clippy::too_many_arguments)]
    fn search(
        &mut self,
        pos: &[[f64; 3]],
        vel: &[[f64; 3]],
        search: f64,
        f_scale: f64,
        soft: bool,
        dt: f64,
    ) {
        for i in 0..self.slave_nodes.len() {
            let sn = self.slave_nodes[i];
            let hint = self.seg_of_slave[i];
            self.gap_m[i] = f64::INFINITY;
            self.gap_rate_m_s[i] = 0.0;
            self.seg_of_slave[i] = NONE;
            let Some((j, st, g)) = self.closest(pos, i, pos[sn as usize], &[sn; 4], search, hint)
            else {
                continue;
            };
            self.gap_m[i] = g;
            self.seg_of_slave[i] = j;
            self.st_of_slave[i] = st;
            let (nrm, vm) = self.master_state(pos, vel, j, st);
            self.gap_rate_m_s[i] = dot(sub(vel[sn as usize], vm), nrm);
            // Reduced mass of the slave node and the master segment, with kinematically driven
            // sides infinitely heavy (a node on a fixed rigid plate: m* = m_slave).
            let mstar = reduced(self.slave_eff_mass[i], self.master_eff_mass[j as usize]);
            self.entry_mass[i] = mstar;
            // Penalty stiffness (LS-DYNA Theory Manual §23.8): k = f·K·A²/V; soft option
            // k = max(f·K·A²/V, 0.5·f·m*/Δt²) (LS-DYNA SOFT=1: a spring–mass system of m* whose
            // own stable step is matched to Δt, ω·Δt = sqrt(0.5·f)). No soft term where both
            // sides are kinematic (m* infinite: no dynamics to stabilise).
            let mut k = self.master_k[j as usize];
            if soft && dt > 0.0 && mstar.is_finite() {
                k = k.max(0.5 * f_scale * mstar / (dt * dt));
            }
            self.penalty_pa_per_m[i] = k / self.slave_area_m2[i];
        }
    }

    /// Segment integration: gap, rate, penalty, area and reduced mass of every Gauss point.
    fn search_gauss(&mut self, pos: &[[f64; 3]], vel: &[[f64; 3]], search: f64) {
        let Some(mut gp) = self.gauss.take() else {
            return;
        };
        for (k, seg) in self.slave_segments.iter().enumerate() {
            let loc = self.slave_seg_local[k];
            let p = seg.map(|n| pos[n as usize]);
            for (q, &[xi, eta]) in GAUSS_2X2.iter().enumerate() {
                let g = 4 * k + q;
                if self.lists.of(g).is_some_and(|l| l.is_empty()) {
                    // No segment in reach (the search would find none): no geometry needed
                    // (the point's area stays that of its last contact; no force uses it).
                    gp.gap_m[g] = f64::INFINITY;
                    gp.gap_rate_m_s[g] = 0.0;
                    gp.seg[g] = NONE;
                    continue;
                }
                let (n, ns, nt) = shape(xi, eta);
                let (mut x, mut v, mut xs, mut xt) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
                for a in 0..4 {
                    let va = vel[seg[a] as usize];
                    for c in 0..3 {
                        x[c] += n[a] * p[a][c];
                        v[c] += n[a] * va[c];
                        xs[c] += ns[a] * p[a][c];
                        xt[c] += nt[a] * p[a][c];
                    }
                }
                // Gauss weight 1 on [−1, 1]²: the point's area is the Jacobian |x_ξ × x_η|.
                let area = norm(cross(xs, xt));
                gp.area_m2[g] = area;
                let hint = gp.seg[g];
                gp.gap_m[g] = f64::INFINITY;
                gp.gap_rate_m_s[g] = 0.0;
                gp.seg[g] = NONE;
                let Some((j, st, gap)) = self.closest(pos, g, x, seg, search, hint) else {
                    continue;
                };
                let (nrm, vm) = self.master_state(pos, vel, j, st);
                gp.gap_m[g] = gap;
                gp.seg[g] = j;
                gp.st[g] = st;
                gp.gap_rate_m_s[g] = dot(sub(v, vm), nrm);
                let ma = self.master_area[j as usize];
                gp.penalty_pa_per_m[g] = self.master_k[j as usize] / ma;
                // The Gauss point's share of the slave nodes' and the master segment's mass.
                let mut ms = 0.0;
                for a in 0..4 {
                    let l = loc[a] as usize;
                    ms += n[a] * self.slave_eff_mass[l] * area / self.slave_area_m2[l];
                }
                let mm = self.master_eff_mass[j as usize] * area / ma;
                gp.mass_kg[g] = reduced(ms, mm);
            }
        }
        self.gauss = Some(gp);
    }

    fn apply_forces(&mut self, nodes: &mut ContactNodes<'_>, mu: f64, dt: f64, weight: f64) {
        let mut resultant = [0.0; 3];
        for i in 0..self.slave_nodes.len() {
            self.force[i] = [0.0; 3];
            self.sliding_speed_m_s[i] = 0.0;
            let j = self.seg_of_slave[i];
            if j == NONE {
                self.pressure_pa[i] = 0.0;
                continue;
            }
            let sn = self.slave_nodes[i] as usize;
            let seg = self.master[j as usize];
            let [s, t] = self.st_of_slave[i];
            let (nrm, vm) = self.master_state(nodes.pos, nodes.vel, j, [s, t]);
            let vr = sub(nodes.vel[sn], vm);
            let vn = dot(vr, nrm);
            let vt = sub(vr, scale(nrm, vn));
            let vts = norm(vt);
            self.sliding_speed_m_s[i] = vts;
            let p_c = self.pressure_pa[i];
            if p_c == 0.0 {
                continue;
            }
            let (n, _, _) = shape(s, t);
            let fnorm = weight * p_c * self.slave_area_m2[i];
            let mut f = scale(nrm, fnorm);
            // Coulomb friction on the relative tangential velocity, capped by the force that
            // stops the relative slip of the pair within half a step (m*: the effective reduced
            // mass, infinite where both sides are kinematic, so the cap is then inactive).
            if mu > 0.0 && vts > 0.0 && fnorm > 0.0 && dt > 0.0 {
                let ft = (mu * fnorm).min(0.5 * self.entry_mass[i] * vts / dt);
                f = sub(f, scale(vt, ft / vts));
            }
            self.force[i] = f;
            for k in 0..3 {
                nodes.force[sn][k] += f[k];
                resultant[k] += f[k];
            }
            for a in 0..4 {
                let fa = &mut nodes.force[seg[a] as usize];
                for k in 0..3 {
                    fa[k] -= n[a] * f[k];
                }
            }
        }
        self.resultant_force_n = resultant;
    }

    /// Segment integration: Gauss-point forces to the slave face's nodes (`N_a(ξ, η)`) and to the
    /// master segment's nodes (`−N_b(s, t)`); nodal pressure, gap and sliding speed for outputs.
    fn apply_gauss_forces(&mut self, nodes: &mut ContactNodes<'_>, mu: f64, dt: f64, weight: f64) {
        let Some(mut gp) = self.gauss.take() else {
            return;
        };
        for i in 0..self.slave_nodes.len() {
            self.pressure_pa[i] = 0.0;
            self.sliding_speed_m_s[i] = 0.0;
            self.gap_m[i] = f64::INFINITY;
            self.gap_rate_m_s[i] = 0.0;
        }
        let mut resultant = [0.0; 3];
        for (k, seg) in self.slave_segments.iter().enumerate() {
            let loc = self.slave_seg_local[k];
            for (q, &[xi, eta]) in GAUSS_2X2.iter().enumerate() {
                let g = 4 * k + q;
                gp.force[g] = [0.0; 3];
                let j = gp.seg[g];
                if j == NONE {
                    gp.pressure_pa[g] = 0.0;
                    continue;
                }
                let (n, _, _) = shape(xi, eta);
                for a in 0..4 {
                    let l = loc[a] as usize;
                    if gp.gap_m[g] < self.gap_m[l] {
                        self.gap_m[l] = gp.gap_m[g];
                        self.gap_rate_m_s[l] = gp.gap_rate_m_s[g];
                    }
                }
                let area = gp.area_m2[g];
                let st = gp.st[g];
                let (nrm, vm) = self.master_state(nodes.pos, nodes.vel, j, st);
                let vr = sub(interpolate(&n, *seg, nodes.vel), vm);
                let vt = sub(vr, scale(nrm, dot(vr, nrm)));
                let vts = norm(vt);
                let p_c = gp.pressure_pa[g];
                for a in 0..4 {
                    let l = loc[a] as usize;
                    let wa = n[a] * area / self.slave_area_m2[l];
                    self.pressure_pa[l] += wa * p_c;
                    self.sliding_speed_m_s[l] += wa * vts;
                }
                if p_c == 0.0 {
                    continue;
                }
                let fnorm = weight * p_c * area;
                let mut f = scale(nrm, fnorm);
                if mu > 0.0 && vts > 0.0 && fnorm > 0.0 && dt > 0.0 {
                    let ft = (mu * fnorm).min(0.5 * gp.mass_kg[g] * vts / dt);
                    f = sub(f, scale(vt, ft / vts));
                }
                gp.force[g] = f;
                for a in 0..4 {
                    let fa = &mut nodes.force[seg[a] as usize];
                    for c in 0..3 {
                        fa[c] += n[a] * f[c];
                    }
                }
                let (nm, _, _) = shape(st[0], st[1]);
                let m = self.master[j as usize];
                for a in 0..4 {
                    let fa = &mut nodes.force[m[a] as usize];
                    for c in 0..3 {
                        fa[c] -= nm[a] * f[c];
                    }
                }
                for c in 0..3 {
                    resultant[c] += f[c];
                }
            }
        }
        self.resultant_force_n = resultant;
        self.gauss = Some(gp);
    }
}

#[inline]
fn project_normal_at(p: &[[f64; 3]; 4], s: f64, t: f64) -> (f64, f64, f64, [f64; 3]) {
    let (_, ns, nt) = shape(s, t);
    let mut xs = [0.0; 3];
    let mut xt = [0.0; 3];
    for a in 0..4 {
        for k in 0..3 {
            xs[k] += ns[a] * p[a][k];
            xt[k] += nt[a] * p[a][k];
        }
    }
    let c = cross(xs, xt);
    let l = norm(c).max(f64::MIN_POSITIVE);
    (s, t, 0.0, scale(c, 1.0 / l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_onto_flat_segment() {
        let p = [[0., 0., 0.], [2., 0., 0.], [2., 2., 0.], [0., 2., 0.]];
        let (s, t, g, n) = project(&p, [1.5, 0.5, -0.1]);
        assert!((s - 0.5).abs() < 1e-12 && (t + 0.5).abs() < 1e-12);
        assert!((g + 0.1).abs() < 1e-12);
        assert!((n[2] - 1.0).abs() < 1e-12);
    }

    use crate::structure::{
        mesher, ContactSpec, IntegrationParameters, Material, PartOptions, RigidConstraint,
        Structure, StructureBuilder, StructureError,
    };

    /// One steel cube (L = 0.02 m, one hex) on a fixed rigid plate of one 0.04 × 0.04 × 0.01 m
    /// hex (`plate` material), one-way penalty contact.
    fn cube_on_plate(
        plate: Material,
        soft: bool,
        penalty_scale: f64,
        time_step_s: Option<f64>,
    ) -> Result<Structure, StructureError> {
        let mut b = StructureBuilder::new(IntegrationParameters {
            time_step_s,
            ..Default::default()
        });
        b.add_material(Material::new("steel", 2.1e11, 0.3, 7850.0))?;
        b.add_material(plate)?;
        let mut wall = mesher::block([0.04, 0.04, 0.01], [1, 1, 1])?;
        wall.translate([-0.01, -0.01, -0.01]);
        let fixed = PartOptions {
            rigid: true,
            rigid_constraint: RigidConstraint::Fixed,
            ..PartOptions::default()
        };
        b.add_part("plate", "plate", wall, fixed)?;
        let cube = mesher::block([0.02, 0.02, 0.02], [1, 1, 1])?;
        b.add_part("cube", "steel", cube, PartOptions::default())?;
        let mut c = ContactSpec::penalty("floor", "cube.zmin", "plate.zmax");
        c.two_way = false;
        c.soft = soft;
        c.penalty_scale = penalty_scale;
        b.add_contact(c);
        b.build()
    }

    /// The stable step with the penalty springs: `Δt = sqrt(4·TSSFAC² − 0.5·f_soft) /
    /// sqrt(ω_e² + k/m)`, k = f·K·A²/V of the plate's hex, m the cube's nodal mass ρL³/8 (a fixed
    /// master adds nothing), ω_e the cube's own highest frequency: the larger of the element
    /// estimate's 2·TSSFAC/Δt_e and the free cube's volumetric mode ω² = (12λ + 8μ)/(ρL²)
    /// (lumped mass), times the linear bulk-viscosity factor Q2 + sqrt(1 + Q2²) as the global
    /// estimate applies it.
    #[test]
    fn stable_step_includes_the_penalty_springs() {
        let tssfac = 0.9;
        let expected = |s: &Structure, f: f64, soft: bool| {
            let plate = &s.materials()[1];
            let k = f * plate.bulk_modulus_pa() * (0.04f64 * 0.04).powi(2) / (0.04 * 0.04 * 0.01);
            let m = 7850.0 * 0.02f64.powi(3) / 8.0;
            let (e, nu) = (2.1e11, 0.3);
            let (lambda, mu) = (
                e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
                e / (2.0 * (1.0 + nu)),
            );
            let w_cube = ((12.0 * lambda + 8.0 * mu) / (7850.0 * 0.02f64.powi(2))).sqrt();
            let q2 = IntegrationParameters::default().bulk_q2;
            let w_e = (2.0 * tssfac / s.parts()[1].stable_step_s)
                .max(w_cube * (q2 + (1.0 + q2 * q2).sqrt()));
            let room = 4.0 * tssfac * tssfac - if soft { 0.5 * f } else { 0.0 };
            room.sqrt() / (w_e * w_e + k / m).sqrt()
        };
        let steel_plate = Material::new("plate", 2.1e11, 0.3, 7850.0);
        let s = cube_on_plate(steel_plate.clone(), false, 0.1, None).unwrap();
        let dt = expected(&s, 0.1, false);
        assert!(
            dt < 0.8 * s.parts()[1].stable_step_s,
            "the contact must govern here"
        );
        // The global estimate is a Lanczos value (converged to 1e-4 or better).
        assert!(
            (s.time_step_s() - dt).abs() < 1e-6 * dt,
            "{} vs {dt}",
            s.time_step_s()
        );
        assert_eq!(s.stable_time_step_s(), s.time_step_s());
        assert!(s.warnings().iter().any(|w| w.contains("contact 'floor'")));
        // The soft option's mass-based term takes 0.5·f of the room (f = 0.5 here).
        let s = cube_on_plate(steel_plate.clone(), true, 0.5, None).unwrap();
        let dt_soft = expected(&s, 0.5, true);
        assert!(
            (s.time_step_s() - dt_soft).abs() < 1e-6 * dt_soft,
            "{} vs {dt_soft}",
            s.time_step_s()
        );
        // A softer plate leaves the cube's own step: here the global estimate of its volumetric
        // mode, below the element estimate (k/m ≈ 0: `expected` with f → 0).
        let s =
            cube_on_plate(Material::new("plate", 2.1e6, 0.3, 7850.0), false, 0.1, None).unwrap();
        let own = expected(&s, 0.0, false);
        assert!(own < 0.9 * s.parts()[1].stable_step_s);
        assert!(
            (s.time_step_s() - own).abs() < 1e-4 * own,
            "{} vs {own}",
            s.time_step_s()
        );
        assert!(s.warnings().is_empty(), "{:?}", s.warnings());
        // A requested step above the contact limit is refused, naming the contact.
        match cube_on_plate(steel_plate.clone(), false, 0.1, Some(1.2 * dt)) {
            Err(StructureError::UnstableTimeStep { limit, .. }) => {
                assert!(limit.contains("contact 'floor'"), "{limit}")
            }
            Err(e) => panic!("expected an unstable-step error, got {e}"),
            Ok(_) => panic!("a step above the contact limit must be refused"),
        }
        // A soft penalty scale beyond 8·TSSFAC² leaves no stable step.
        assert!(cube_on_plate(steel_plate, true, 7.0, None).is_err());
    }

    /// The nearest accepted segment to `q` over all master segments (`|q − c| ≤ 2·r + s`, no
    /// shared node with `exclude`), as [`ContactSideState::closest`] defines it.
    fn nearest_of_all(
        side: &ContactSideState,
        pos: &[[f64; 3]],
        q: [f64; 3],
        exclude: &[u32; 4],
        search: f64,
    ) -> Option<(u32, f64)> {
        let mut best = None;
        let mut best_abs = f64::INFINITY;
        for j in 0..side.master.len() {
            if side.master[j].iter().any(|n| exclude.contains(n)) {
                continue;
            }
            let r = side.radius[j];
            if norm(sub(q, side.centroid[j])) > 2.0 * r + search {
                continue;
            }
            if let Some((_, g)) = side.candidate(pos, j as u32, q, search) {
                if g.abs() < best_abs {
                    best_abs = g.abs();
                    best = Some((j as u32, g));
                }
            }
        }
        best
    }

    /// A piston (Ø40 mm, 16 angles) in a liner with 20 µm of clearance, sliding 5 µm per step
    /// (REF-200's fastest piston, 10 m/s, at a 5e-7 s step) while it swings sideways through the
    /// clearance and tilts, the liner breathing and every node jittering by up to 1 µm: at
    /// every step, for node and segment integration and two search distances, each slave
    /// point's list holds every segment within its reach, its segment from the list is the
    /// nearest accepted one over all master segments (the same gap; a different segment only at a tie), and the lists are built
    /// again only every few dozen steps.
    #[test]
    fn candidate_lists_find_what_a_search_over_all_segments_finds() {
        let (radius, clearance) = (0.02, 20e-6);
        for integration in [ContactIntegration::Node, ContactIntegration::Segment] {
            for search in [0.0, 60e-6] {
                let mut b = StructureBuilder::new(IntegrationParameters::default());
                b.add_material(Material::new("steel", 2.1e11, 0.3, 7850.0))
                    .unwrap();
                let piston = mesher::shaft(
                    &[mesher::ShaftSection {
                        radius_m: radius,
                        length_m: 0.2,
                        axial_divisions: 20,
                    }],
                    4,
                    2,
                    mesher::CORE_FRACTION,
                )
                .unwrap();
                b.add_part("piston", "steel", piston, PartOptions::default())
                    .unwrap();
                let mut liner =
                    mesher::tube(radius + clearance, radius + 0.01, 0.1, 16, 1, 10).unwrap();
                liner.translate([0.0, 0.0, 0.04]);
                b.add_part("liner", "steel", liner, PartOptions::default())
                    .unwrap();
                let mut c = ContactSpec::penalty("bore", "piston.outer", "liner.inner");
                c.two_way = false;
                c.integration = integration;
                b.add_contact(c);
                let mut s = b.build().unwrap();
                let start = s.nodes.pos.clone();
                let vel = vec![[0.0; 3]; start.len()];
                let piston_nodes = s.parts()[0].nodes.end;
                let side = &mut s.contacts[0].sides[0];
                let steps = 400;
                let (mut found, mut ties) = (0usize, 0usize);
                for n in 0..steps {
                    let t = n as f64;
                    let (dz, dx) = (5e-6 * t, 1.6 * clearance * (t / 23.0).sin());
                    let (tilt, breathe) = (2e-4 * (t / 37.0).sin(), 1.0 + 3e-4 * (t / 17.0).sin());
                    let pos: Vec<[f64; 3]> = start
                        .iter()
                        .enumerate()
                        .map(|(i, p)| {
                            let h = (i as u64 * 2654435761 + n as u64 * 40503) % 1000;
                            let jitter = 1e-6 * (h as f64 / 500.0 - 1.0);
                            if i < piston_nodes {
                                let z = p[2] - 0.1;
                                [
                                    p[0] + dx + tilt * z + jitter,
                                    p[1] - jitter,
                                    p[2] + dz - tilt * p[0],
                                ]
                            } else {
                                [p[0] * breathe + jitter, p[1] * breathe, p[2] + jitter]
                            }
                        })
                        .collect();
                    side.prepare_search(&pos, search, integration);
                    match integration {
                        ContactIntegration::Node => {
                            side.search(&pos, &vel, search, 0.1, false, 1e-7)
                        }
                        ContactIntegration::Segment => side.search_gauss(&pos, &vel, search),
                    }
                    let points = match integration {
                        ContactIntegration::Node => side.slave_nodes.len(),
                        ContactIntegration::Segment => 4 * side.slave_segments.len(),
                    };
                    for p in 0..points {
                        let (q, exclude) = side.slave_point(&pos, p, integration);
                        let (seg, gap) = match (&side.gauss, integration) {
                            (Some(gp), ContactIntegration::Segment) => (gp.seg[p], gp.gap_m[p]),
                            _ => (side.seg_of_slave[p], side.gap_m[p]),
                        };
                        // The lists' invariant: every segment that passes the filter is listed.
                        if let Some(list) = side.lists.of(p) {
                            for j in 0..side.master.len() {
                                let reach = 2.0 * side.radius[j] + search;
                                let excluded = side.master[j].iter().any(|n| exclude.contains(n));
                                if !excluded && norm(sub(q, side.centroid[j])) <= reach {
                                    assert!(
                                        list.contains(&(j as u32)),
                                        "step {n}, point {p}: {j} unlisted"
                                    );
                                }
                            }
                        }
                        let listed = (seg != NONE).then_some((seg, gap));
                        let all = nearest_of_all(side, &pos, q, &exclude, search);
                        match (listed, all) {
                            (None, None) => {}
                            (Some((j, g)), Some((k, h))) => {
                                found += 1;
                                if j != k {
                                    ties += 1;
                                    assert!(
                                        (g.abs() - h.abs()).abs() <= 1e-12 * radius,
                                        "step {n}, point {p}: segment {j} gap {g} vs {k} gap {h}"
                                    );
                                } else {
                                    assert_eq!(g, h, "step {n}, point {p}");
                                }
                            }
                            (l, a) => panic!("step {n}, point {p}: lists {l:?}, all {a:?}"),
                        }
                    }
                }
                let builds = side.lists.builds();
                assert!(
                    (2..=steps as u64 / 20).contains(&builds),
                    "{integration:?}, search {search}: {builds} builds in {steps} steps"
                );
                // The swing presses the piston into the bore: contacts were found (and ties at
                // the corners the piston's nodes face).
                assert!(
                    found > steps,
                    "{integration:?}, search {search}: {found} found"
                );
                eprintln!(
                    "{integration:?}, search {search}: {builds} builds, {found} found, {ties} ties"
                );
            }
        }
    }
}
