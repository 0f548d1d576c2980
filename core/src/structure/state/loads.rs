//! Loads: pressure loads, cavities, node forces, prescribed velocities, and the coupling's
//! node-set forces and velocities.

use super::super::mesh::{add, dot, quad_area_vector, scale};
use nalgebra::Matrix3;

use super::super::cavity_volume::AxialProfile;
use super::super::model::{DofMask, TimeFunction};
use super::super::rigid::RigidBody;

/// Everything applied to the nodes from outside the mesh.
pub(crate) struct Loads {
    pub pressure: Vec<PressureLoad>,
    pub cavities: Vec<Cavity>,
    pub node_forces: Vec<NodeForce>,
    pub prescribed: Vec<Prescribed>,
    /// Scale functions of the prescribed velocities (indexed by [`Prescribed::scale`]).
    pub functions: Vec<TimeFunction>,
    /// Node-set forces set by a coupler ([`Structure::set_node_set_force`](super::super::Structure::set_node_set_force)).
    pub coupled_forces: Vec<CoupledForce>,
    /// Node-set velocities set by a coupler ([`Structure::set_node_set_velocity`](super::super::Structure::set_node_set_velocity)).
    pub coupled_velocities: Vec<CoupledVelocity>,
}

/// A prescribed velocity `velocity·scale(t)` on one node.
pub(crate) struct Prescribed {
    pub node: u32,
    pub dofs: u8,
    pub velocity: [f64; 3],
    pub scale: usize,
}

/// A pressure on a set of segments, with the force of each segment and its work.
pub(crate) struct SegmentLoad {
    pub segments: Vec<[u32; 4]>,
    pub seg_force: Vec<[f64; 3]>,
    pub work_j: f64,
}

/// A pressure load `p(t)` on a segment set.
pub(crate) struct PressureLoad {
    pub load: SegmentLoad,
    pub pressure: TimeFunction,
}

/// A fluid cavity: pressure set from outside, applied by the cavity rule.
pub struct Cavity {
    /// Cavity name.
    pub name: String,
    pub(crate) load: SegmentLoad,
    pub(crate) origin: [f64; 3],
    pub(crate) dir: [f64; 3],
    /// Axial interval `[s_min, s_max]` [m].
    pub interval_m: [f64; 2],
    /// Current pressure [Pa].
    pub pressure_pa: f64,
    /// Per segment: loaded in the last step (centroid inside the interval).
    pub inside: Vec<bool>,
    /// Volume at the last [`Structure::begin_exchange`](super::super::Structure::begin_exchange) [m³].
    pub(crate) exchange_volume_m3: f64,
    /// The segments that can move and the constant volume of those that cannot (all nodes on a
    /// fixed rigid part or fixed in x, y and z), built at the first exchange; reset when the
    /// interval changes.
    pub(crate) split: Option<(Vec<u32>, f64)>,
    /// The moving segments split further by body, built with `split` (and rebuilt from the
    /// restored state by a restart, never saved): see [`AxialSplit`].
    pub(crate) axial: Option<AxialSplit>,
    /// The volume [m³] at the end of the last exchange and the step count it was taken at
    /// ([`Structure::end_exchange_volume_change_m3`](super::super::Structure::end_exchange_volume_change_m3)),
    /// reused by the next `begin_exchange` when nothing has stepped since.
    pub(crate) end_volume: Option<(u64, f64)>,
}

impl Cavity {
    /// Axis origin [m].
    pub fn axis_origin_m(&self) -> [f64; 3] {
        self.origin
    }
    /// Unit axis direction.
    pub fn axis_direction(&self) -> [f64; 3] {
        self.dir
    }
    /// The cavity's segments.
    pub fn segments(&self) -> &[[u32; 4]] {
        &self.load.segments
    }
}

/// A cavity's moving segments for its volume: those on a rigid body that can only translate
/// along the cavity's axis, whose clipped volume is one [`AxialProfile`] per body and cavity, and
/// the rest, clipped segment by segment.
pub(crate) struct AxialSplit {
    /// Moving segments on no such body.
    pub clipped: Vec<u32>,
    /// One entry per such body.
    pub bodies: Vec<AxialBody>,
}

/// The segments of a cavity on one rigid body that translates along the cavity's axis only.
pub(crate) struct AxialBody {
    /// Index of the rigid body.
    pub body: usize,
    /// The body's rotation (body to world) when the profile was built.
    pub rotation: Matrix3<f64>,
    /// The body's centre of mass off the axis direction, `x_c − (x_c·d)·d`, when the profile
    /// was built [m].
    pub com_perp_m: [f64; 3],
    /// The segments (indices into the cavity's segments).
    pub segments: Vec<u32>,
    /// Their volume as a function of the shift `x_c·d` (the segments at zero shift: nodes at
    /// `com_perp + R·X`).
    pub profile: AxialProfile,
    /// Per segment: the axial coordinate of its centroid at zero shift [m] (the cavity rule's
    /// test is then `s_min ≤ centroid + shift ≤ s_max`).
    pub centroid_s: Vec<f64>,
    /// Per segment: its area vector, which the translation does not change [m²].
    pub area: Vec<[f64; 3]>,
    /// The total pressure force on the segments in the current step [N] (set by the load
    /// phase, read by the work phase of the same step).
    pub load_n: [f64; 3],
}

impl AxialBody {
    /// The shift `x_c·d` of body `b` when it is still where the profile holds (orientation and
    /// centre off the axis unchanged); `None` when it has turned or left its line.
    #[inline]
    pub fn shift(&self, b: &RigidBody, dir: [f64; 3]) -> Option<f64> {
        let com = [b.com_m.x, b.com_m.y, b.com_m.z];
        (b.rotation.matrix() == &self.rotation && perp_part(com, dir) == self.com_perp_m)
            .then(|| dot(com, dir))
    }

    /// `Σ a` of the segments loaded in the last step (`inside`: the cavity's flags) [m²].
    #[inline]
    pub fn loaded_area(&self, inside: &[bool]) -> [f64; 3] {
        let mut a = [0.0; 3];
        for (k, &j) in self.segments.iter().enumerate() {
            if inside[j as usize] {
                a = add(a, self.area[k]);
            }
        }
        a
    }
}

/// `x − (x·d)·d`: the part of `x` across the unit direction `d`.
pub(crate) fn perp_part(x: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    let s = dot(x, d);
    [x[0] - s * d[0], x[1] - s * d[1], x[2] - s * d[2]]
}

/// A force `force_n·scale(t)` spread evenly over a node set.
pub(crate) struct NodeForce {
    pub nodes: Vec<u32>,
    pub force_per_node: [f64; 3],
    pub scale: TimeFunction,
    pub current: [f64; 3],
    pub work_j: f64,
}

/// A total force on a node set, set by a coupler and applied every step until changed.
pub(crate) struct CoupledForce {
    pub name: String,
    pub nodes: Vec<u32>,
    /// The total force [N].
    pub total_n: [f64; 3],
    /// `total / nodes` [N].
    pub per_node: [f64; 3],
    pub work_j: f64,
}

/// A velocity on a node set's degrees of freedom, set by a coupler and prescribed every step.
pub(crate) struct CoupledVelocity {
    pub nodes: Vec<u32>,
    pub dofs: DofMask,
    pub velocity_m_s: [f64; 3],
    /// Force that held the prescribed velocity in the last step [N].
    pub reaction_n: [f64; 3],
    /// Impulse of the reaction since the last exchange [N·s].
    pub impulse_n_s: [f64; 3],
    pub work_j: f64,
}

impl SegmentLoad {
    pub fn new(segments: Vec<[u32; 4]>) -> Self {
        let n = segments.len();
        SegmentLoad {
            segments,
            seg_force: vec![[0.0; 3]; n],
            work_j: 0.0,
        }
    }

    /// `F = −p·A` on each segment, a quarter to each node (LS-DYNA one-point pressure load).
    pub fn apply(
        &mut self,
        pos: &[[f64; 3]],
        force: &mut [[f64; 3]],
        p: f64,
        inside: Option<&[bool]>,
    ) {
        for j in 0..self.segments.len() {
            let loaded = match inside {
                Some(m) => m[j],
                None => true,
            };
            self.apply_one(j, pos, force, if loaded { p } else { 0.0 });
        }
    }

    /// [`SegmentLoad::apply`] for segment `j` alone.
    #[inline]
    pub fn apply_one(&mut self, j: usize, pos: &[[f64; 3]], force: &mut [[f64; 3]], p: f64) {
        if p == 0.0 {
            self.seg_force[j] = [0.0; 3];
            return;
        }
        let s = self.segments[j];
        let a = quad_area_vector(s.map(|n| pos[n as usize]));
        let f = scale(a, -p);
        self.seg_force[j] = f;
        for &n in &s {
            let fi = &mut force[n as usize];
            for k in 0..3 {
                fi[k] += 0.25 * f[k];
            }
        }
    }

    /// The work of segment `j`'s force of the last step with its step-average velocity [J].
    #[inline]
    pub fn work_of(&self, j: usize, vel: &[[f64; 3]], vel_old: &[[f64; 3]], dt: f64) -> f64 {
        let f = self.seg_force[j];
        if f == [0.0; 3] {
            return 0.0;
        }
        let mut v = [0.0; 3];
        for &n in &self.segments[j] {
            v = add(v, add(vel[n as usize], vel_old[n as usize]));
        }
        dot(f, scale(v, 0.125)) * dt
    }

    /// Adds the work of the last step's segment forces with the step-average velocities and
    /// returns it.
    pub fn accumulate_work(&mut self, vel: &[[f64; 3]], vel_old: &[[f64; 3]], dt: f64) -> f64 {
        let mut w = 0.0;
        for (j, s) in self.segments.iter().enumerate() {
            let f = self.seg_force[j];
            if f == [0.0; 3] {
                continue;
            }
            let mut v = [0.0; 3];
            for &n in s {
                v = add(v, add(vel[n as usize], vel_old[n as usize]));
            }
            w += dot(f, scale(v, 0.125)) * dt;
        }
        self.work_j += w;
        w
    }
}
