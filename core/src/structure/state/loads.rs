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
    /// Segment-set pressures set by a coupler ([`Structure::set_segment_set_pressure`](super::super::Structure::set_segment_set_pressure)).
    pub coupled_pressures: Vec<CoupledPressure>,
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
    /// The segments (positions into `segments`) with a finite centroid, ordered by
    /// `centroid_s`: the segments the cavity rule loads are then a contiguous run of them
    /// ([`AxialBody::loaded_run`]).
    pub by_centroid: Vec<u32>,
    /// `centroid_s` in the order of `by_centroid`.
    pub sorted_s: Vec<f64>,
    /// The segments loaded in the last step, when the load phase took them from the run.
    pub loaded: LoadedRun,
}

/// The segments of an [`AxialBody`] loaded in the last step: the run `by_centroid[i0..i1]`,
/// the same segments in the order of `segments` (the order the forces are summed in) and their
/// area. Valid only while `run` is set: the load phase clears it whenever it loads the body's
/// segments one by one (the body has turned or left its line), and a fresh split starts
/// without it. While it is set, the cavity's `inside` flags and segment forces of every
/// segment outside the run are `false` and zero.
#[derive(Default)]
pub(crate) struct LoadedRun {
    /// `(i0, i1)`: the loaded segments are `by_centroid[i0..i1]`.
    pub run: Option<(usize, usize)>,
    /// The loaded segments (positions into `segments`), ascending.
    pub members: Vec<u32>,
    /// `Σ a` over `members`, summed in their order [m²].
    pub area_m2: [f64; 3],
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

    /// `Σ a` of the segments loaded in the last step (`inside`: the cavity's flags) [m²]; from
    /// the last step's run when it has one (the same sum: the same segments in the same order).
    #[inline]
    pub fn loaded_area(&self, inside: &[bool]) -> [f64; 3] {
        if self.loaded.run.is_some() {
            return self.loaded.area_m2;
        }
        self.loaded_area_by_flags(inside)
    }

    /// [`AxialBody::loaded_area`] summed over the flags, segment by segment.
    fn loaded_area_by_flags(&self, inside: &[bool]) -> [f64; 3] {
        let mut a = [0.0; 3];
        for (k, &j) in self.segments.iter().enumerate() {
            if inside[j as usize] {
                a = add(a, self.area[k]);
            }
        }
        a
    }

    /// Orders the segments by their centroids' axial coordinates (`by_centroid`, `sorted_s`);
    /// setup, once per body and cavity. A segment whose centroid is not finite is never loaded
    /// (the cavity rule's comparisons fail) and is left out.
    pub fn sort_by_centroid(&mut self) {
        let mut order: Vec<u32> = (0..self.segments.len() as u32)
            .filter(|&k| self.centroid_s[k as usize].is_finite())
            .collect();
        order.sort_by(|&a, &b| self.centroid_s[a as usize].total_cmp(&self.centroid_s[b as usize]));
        self.sorted_s = order.iter().map(|&k| self.centroid_s[k as usize]).collect();
        self.by_centroid = order;
        self.loaded = LoadedRun::default();
    }

    /// The run `(i0, i1)` of `by_centroid` whose segments the cavity rule loads at `shift`:
    /// those with `s_min ≤ centroid_s + shift ≤ s_max`. Rounding is monotone, so
    /// `centroid_s + shift` ascends along `sorted_s` as `centroid_s` does, and each bound holds
    /// on a prefix or a suffix: two binary searches find the run (empty when `s_max < s_min` or
    /// `shift` is NaN).
    #[inline]
    pub fn loaded_run(&self, interval: [f64; 2], shift: f64) -> (usize, usize) {
        let (lo, hi) = (interval[0], interval[1]);
        let s = &self.sorted_s;
        let i0 = s.partition_point(|&c| !(c + shift >= lo));
        let i1 = s.partition_point(|&c| c + shift <= hi);
        (i0, i1.max(i0))
    }

    /// True when `run` is still [`AxialBody::loaded_run`] at `shift`: each bound holds up to
    /// its end and fails just past it (four comparisons; the run mostly stays as it was).
    #[inline]
    fn run_holds(&self, (i0, i1): (usize, usize), interval: [f64; 2], shift: f64) -> bool {
        let s = &self.sorted_s;
        let n = s.len();
        let above = |k: usize| s[k] + shift >= interval[0];
        let below = |k: usize| s[k] + shift <= interval[1];
        (i0 == 0 || !above(i0 - 1))
            && (i0 == n || above(i0))
            && (i1 == n || !below(i1))
            && (i1 == i0 || below(i1 - 1))
    }

    /// The cavity rule on the body's segments at `shift` with pressure `p`: sets the cavity's
    /// `inside` flags and segment forces `−p·a` of the body's segments, and returns and keeps
    /// (`load_n`) their sum, summed in the order of `segments` as segment by segment. Between
    /// steps the run's ends move by a few segments at most: only the segments that enter or
    /// leave it change their flags, and only the loaded ones are summed (no allocation: the
    /// members' list keeps its capacity).
    pub fn load(
        &mut self,
        interval: [f64; 2],
        shift: f64,
        p: f64,
        inside: &mut [bool],
        seg_force: &mut [[f64; 3]],
    ) -> [f64; 3] {
        let run = match self.loaded.run {
            Some(r) if self.run_holds(r, interval, shift) => r,
            _ => self.loaded_run(interval, shift),
        };
        if self.loaded.run != Some(run) {
            self.set_run(run, inside, seg_force);
        }
        let mut total = [0.0; 3];
        for &k in &self.loaded.members {
            let k = k as usize;
            // As segment by segment: no force (not −0·a) at zero pressure.
            let f = if p != 0.0 {
                scale(self.area[k], -p)
            } else {
                [0.0; 3]
            };
            seg_force[self.segments[k] as usize] = f;
            total = add(total, f);
        }
        self.load_n = total;
        total
    }

    /// Moves the loaded run to `run`: the flags of the segments that leave it (or, without a
    /// run so far, of every segment) go `false` with their forces zero, those that enter go
    /// `true`; the members and their area are rebuilt.
    fn set_run(&mut self, run: (usize, usize), inside: &mut [bool], seg_force: &mut [[f64; 3]]) {
        let (n0, n1) = run;
        let mut flag = |k: u32, on: bool| {
            let j = self.segments[k as usize] as usize;
            inside[j] = on;
            if !on {
                seg_force[j] = [0.0; 3];
            }
        };
        match self.loaded.run {
            None => {
                for k in 0..self.segments.len() as u32 {
                    flag(k, false);
                }
                for &k in &self.by_centroid[n0..n1] {
                    flag(k, true);
                }
            }
            Some((o0, o1)) => {
                // The old run less the new one, then the new one less the old one: each is a
                // run on either side of the other's (possibly empty) intersection.
                let order = &self.by_centroid;
                for &k in order[o0..o1.min(n0).max(o0)]
                    .iter()
                    .chain(&order[o0.max(n1).min(o1)..o1])
                {
                    flag(k, false);
                }
                for &k in order[n0..n1.min(o0).max(n0)]
                    .iter()
                    .chain(&order[n0.max(o1).min(n1)..n1])
                {
                    flag(k, true);
                }
            }
        }
        let l = &mut self.loaded;
        l.members.clear();
        l.members.extend_from_slice(&self.by_centroid[n0..n1]);
        l.members.sort_unstable();
        l.area_m2 = [0.0; 3];
        for &k in &l.members {
            l.area_m2 = add(l.area_m2, self.area[k as usize]);
        }
        l.run = Some(run);
    }
}

/// `x − (x·d)·d`: the part of `x` across the unit direction `d`.
pub(crate) fn perp_part(x: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    let s = dot(x, d);
    [x[0] - s * d[0], x[1] - s * d[1], x[2] - s * d[2]]
}

/// A force `force_n·scale(t)` spread over a node set by the nodes' shares
/// ([`Topology::shares`](super::Topology::shares): evenly; a half model's plane nodes half).
pub(crate) struct NodeForce {
    pub nodes: Vec<u32>,
    /// Each node's share of the total.
    pub shares: Vec<f64>,
    /// The total force for the whole machine [N].
    pub force_n: [f64; 3],
    pub scale: TimeFunction,
    /// `force_n·scale(t)` of the current step [N].
    pub current: [f64; 3],
    pub work_j: f64,
}

/// A total force on a node set, set by a coupler and applied every step until changed.
pub(crate) struct CoupledForce {
    pub name: String,
    pub nodes: Vec<u32>,
    /// Each node's share of the total ([`Topology::shares`](super::Topology::shares)).
    pub shares: Vec<f64>,
    /// The total force for the whole machine [N].
    pub total_n: [f64; 3],
    pub work_j: f64,
}

/// A pressure on a segment set, set by a coupler and applied every step until changed (a
/// pressure load whose value comes from outside; no volume is taken back).
pub(crate) struct CoupledPressure {
    pub name: String,
    pub load: SegmentLoad,
    /// The pressure [Pa].
    pub pressure_pa: f64,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The cavity rule segment by segment, as the load phase took it before the loaded run:
    /// (flags, forces, total) of the body's segments at `shift`.
    fn slow_load(
        a: &AxialBody,
        interval: [f64; 2],
        shift: f64,
        p: f64,
        n: usize,
    ) -> (Vec<bool>, Vec<[f64; 3]>, [f64; 3]) {
        let (mut inside, mut force) = (vec![false; n], vec![[0.0; 3]; n]);
        let mut total = [0.0; 3];
        for (k, &j) in a.segments.iter().enumerate() {
            let s = a.centroid_s[k] + shift;
            let loaded = s >= interval[0] && s <= interval[1];
            inside[j as usize] = loaded;
            let f = if loaded && p != 0.0 {
                scale(a.area[k], -p)
            } else {
                [0.0; 3]
            };
            force[j as usize] = f;
            total = add(total, f);
        }
        (inside, force, total)
    }

    /// A body of segments in no axial order, some sharing a centroid, one with a NaN centroid,
    /// spread over the cavity's segments (indices `2k + 1`).
    fn body() -> (AxialBody, usize) {
        let mut centroid_s = Vec::new();
        let mut area = Vec::new();
        for k in 0..40u32 {
            // A scrambled order, repeated values every fifth.
            let c = ((k * 17) % 40) as f64 * 0.01 - 0.1;
            centroid_s.push(if k % 5 == 0 { 0.05 } else { c });
            let t = k as f64;
            area.push([
                1e-4 * (t * 0.7).sin(),
                1e-4 * (t * 1.3).cos(),
                3e-5 * t - 5e-4,
            ]);
        }
        centroid_s[7] = f64::NAN;
        let segments: Vec<u32> = (0..40).map(|k| 2 * k + 1).collect();
        let mut a = AxialBody {
            body: 0,
            rotation: Matrix3::identity(),
            com_perp_m: [0.0; 3],
            segments,
            profile: AxialProfile::default(),
            centroid_s,
            area,
            load_n: [0.0; 3],
            by_centroid: Vec::new(),
            sorted_s: Vec::new(),
            loaded: LoadedRun::default(),
        };
        a.sort_by_centroid();
        (a, 81)
    }

    /// The loaded run gives the segment-by-segment flags, forces, total and loaded area bit for
    /// bit, along a path of the shift with small steps (the run's ends moving by a segment or
    /// none), jumps, zero and NaN pressures, NaN shifts, an empty interval, and a restart
    /// without a run.
    #[test]
    fn the_loaded_run_equals_the_cavity_rule_segment_by_segment() {
        let (mut a, n) = body();
        assert_eq!(a.by_centroid.len(), 39, "the NaN centroid is left out");
        // Some state from before (another path): the first load without a run resets it.
        let (mut inside, mut force) = (vec![true; n], vec![[1.0; 3]; n]);
        let mut shifts: Vec<f64> = (0..400).map(|i| -0.3 + 0.0015 * i as f64).collect();
        shifts.extend([0.5, -0.5, 0.0, 0.13, f64::NAN, 0.02, 0.02, 1e9, -0.07]);
        shifts.extend((0..200).map(|i| 0.2 - 0.002 * i as f64));
        for interval in [[0.0, 0.1], [-0.05, 0.2], [0.05, 0.05], [0.1, 0.0]] {
            for (i, &shift) in shifts.iter().enumerate() {
                let p = match i % 13 {
                    0 => 0.0,
                    1 if i % 2 == 1 => f64::NAN,
                    _ => 1e7 * (1.0 + (i as f64).sin()),
                };
                if i % 97 == 0 {
                    // The slow path ran in between (and left other flags).
                    a.loaded.run = None;
                    for &j in &a.segments {
                        inside[j as usize] = !inside[j as usize];
                    }
                }
                let total = a.load(interval, shift, p, &mut inside, &mut force);
                assert_eq!(a.loaded.run, Some(a.loaded_run(interval, shift)));
                let (si, sf, st) = slow_load(&a, interval, shift, p, n);
                for &j in &a.segments {
                    let j = j as usize;
                    assert_eq!(inside[j], si[j], "{interval:?} {shift} seg {j}");
                    let (f, g) = (force[j].map(f64::to_bits), sf[j].map(f64::to_bits));
                    assert_eq!(f, g, "{interval:?} {shift} seg {j}");
                }
                assert_eq!(total.map(f64::to_bits), st.map(f64::to_bits), "{shift}");
                assert_eq!(a.load_n.map(f64::to_bits), st.map(f64::to_bits));
                let by_flags = a.loaded_area_by_flags(&inside);
                let run = a.loaded_area(&inside);
                assert_eq!(run.map(f64::to_bits), by_flags.map(f64::to_bits));
            }
        }
        // The segments of the cavity on no body are left alone.
        assert!((0..n).step_by(2).all(|j| inside[j] && force[j] == [1.0; 3]));
    }
}
