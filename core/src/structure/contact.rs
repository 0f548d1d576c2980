//! Segment-based node-to-surface contact with a pluggable normal law.
//!
//! Each contact side holds the slave nodes of one surface and the master segments of the other; a
//! two-way contact has two sides. Every step a bucket grid of master-segment centroids is rebuilt
//! (counting sort into preallocated arrays, no allocation), each slave node is projected onto the
//! nearby bilinear segments, and the [`ContactLaw`] turns gap and gap rate into a pressure, applied
//! over the slave node's tributary area. Coulomb friction acts on the relative tangential velocity.
//!
//! Hooks for wear (a later `WearLaw`): per slave node, [`ContactSideState::pressure_pa`] and
//! [`ContactSideState::sliding_speed_m_s`] hold the last step's contact pressure and sliding speed.

use super::mesh::{cross, dot, norm, quad_area_vector, scale, sub};

/// Inputs of one batched law evaluation: one entry per slave node of a contact side.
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
    /// Writes the contact pressure [Pa] (positive: pushes the surfaces apart) for each entry.
    fn pressure(&self, batch: &ContactBatch<'_>, pressure_pa: &mut [f64]);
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
    fn pressure(&self, b: &ContactBatch<'_>, p: &mut [f64]) {
        for i in 0..p.len() {
            let g = b.gap_m[i];
            p[i] = if g < 0.0 {
                -g * b.penalty_pa_per_m[i]
            } else {
                0.0
            };
        }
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
    pub(crate) penalty_pa_per_m: Vec<f64>,
    pub(crate) slave_mass: Vec<f64>,
    pub(crate) seg_of_slave: Vec<u32>,
    pub(crate) st_of_slave: Vec<[f64; 2]>,
    pub(crate) force: Vec<[f64; 3]>,
    // master segments
    pub(crate) master: Vec<[u32; 4]>,
    pub(crate) master_k: Vec<f64>,
    pub(crate) master_mass: Vec<f64>,
    // bucket grid
    centroid: Vec<[f64; 3]>,
    radius: Vec<f64>,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cell_fill: Vec<u32>,
    sorted: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl ContactSideState {
    pub(crate) fn new(
        slaves: Vec<u32>,
        slave_area: Vec<f64>,
        slave_mass: Vec<f64>,
        master: Vec<[u32; 4]>,
        master_k: Vec<f64>,
        master_mass: Vec<f64>,
    ) -> Self {
        let ns = slaves.len();
        let nm = master.len();
        let cells = (8 * nm).max(64);
        ContactSideState {
            slave_nodes: slaves,
            slave_area_m2: slave_area,
            gap_m: vec![f64::INFINITY; ns],
            gap_rate_m_s: vec![0.0; ns],
            pressure_pa: vec![0.0; ns],
            sliding_speed_m_s: vec![0.0; ns],
            penalty_pa_per_m: vec![0.0; ns],
            slave_mass,
            seg_of_slave: vec![NONE; ns],
            st_of_slave: vec![[0.0; 2]; ns],
            force: vec![[0.0; 3]; ns],
            master,
            master_k,
            master_mass,
            centroid: vec![[0.0; 3]; nm],
            radius: vec![0.0; nm],
            cell_of: vec![0; nm],
            cell_start: vec![0; cells + 1],
            cell_fill: vec![0; cells],
            sorted: vec![0; nm],
        }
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
    /// Evaluates all sides: search, law, forces (added to `nodes.force`).
    pub(crate) fn calc_forces(&mut self, nodes: &mut ContactNodes<'_>, dt: f64, time_s: f64) {
        let search = self.law.search_distance_m().max(0.0);
        for side in &mut self.sides {
            side.search(
                nodes.pos,
                nodes.vel,
                search,
                self.penalty_scale,
                self.soft,
                dt,
            );
            let batch = ContactBatch {
                gap_m: &side.gap_m,
                gap_rate_m_s: &side.gap_rate_m_s,
                penalty_pa_per_m: &side.penalty_pa_per_m,
                time_s,
            };
            self.law.pressure(&batch, &mut side.pressure_pa);
            side.apply_forces(nodes, self.friction, dt);
        }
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

impl ContactSideState {
    fn rebuild_buckets(&mut self, pos: &[[f64; 3]], reach: f64) -> ([f64; 3], f64, [usize; 3]) {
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
            rmax = rmax.max(r);
            for k in 0..3 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let cap = self.cell_fill.len();
        let mut h = (rmax + reach).max(1e-12);
        let mut dims = [1usize; 3];
        loop {
            let mut total = 1usize;
            for k in 0..3 {
                dims[k] = (((hi[k] - lo[k]) / h).floor() as usize + 1).max(1);
                total = total.saturating_mul(dims[k]);
            }
            if total <= cap {
                break;
            }
            h *= 1.5;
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
        (lo, h, dims)
    }

    fn search(
        &mut self,
        pos: &[[f64; 3]],
        vel: &[[f64; 3]],
        search: f64,
        f_scale: f64,
        soft: bool,
        dt: f64,
    ) {
        if self.master.is_empty() {
            return;
        }
        let (lo, h, dims) = self.rebuild_buckets(pos, search);
        for i in 0..self.slave_nodes.len() {
            let sn = self.slave_nodes[i];
            let q = pos[sn as usize];
            self.gap_m[i] = f64::INFINITY;
            self.gap_rate_m_s[i] = 0.0;
            self.seg_of_slave[i] = NONE;
            let mut ci = [0i64; 3];
            let mut outside = false;
            for k in 0..3 {
                let f = ((q[k] - lo[k]) / h).floor() as i64;
                if f < -1 || f > dims[k] as i64 {
                    outside = true;
                }
                ci[k] = f;
            }
            if outside {
                continue;
            }
            let mut best_abs = f64::INFINITY;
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
                        let cell = ((cz as usize * dims[1]) + cy as usize) * dims[0] + cx as usize;
                        for &j in &self.sorted
                            [self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
                        {
                            let seg = self.master[j as usize];
                            if seg.contains(&sn) {
                                continue;
                            }
                            let r = self.radius[j as usize];
                            let dc = norm(sub(q, self.centroid[j as usize]));
                            if dc > 2.0 * r + search {
                                continue;
                            }
                            let p = seg.map(|n| pos[n as usize]);
                            let (s, t, g, _) = project(&p, q);
                            if s.abs() > 1.02 || t.abs() > 1.02 || g > search || g < -r {
                                continue;
                            }
                            if g.abs() < best_abs {
                                best_abs = g.abs();
                                self.gap_m[i] = g;
                                self.seg_of_slave[i] = j;
                                self.st_of_slave[i] = [s, t];
                            }
                        }
                    }
                }
            }
            let j = self.seg_of_slave[i];
            if j != NONE {
                let seg = self.master[j as usize];
                let p = seg.map(|n| pos[n as usize]);
                let [s, t] = self.st_of_slave[i];
                let (_, _, _, nrm) = project_normal_at(&p, s, t);
                let (n, _, _) = shape(s, t);
                let mut vr = vel[sn as usize];
                for a in 0..4 {
                    let va = vel[seg[a] as usize];
                    for k in 0..3 {
                        vr[k] -= n[a] * va[k];
                    }
                }
                self.gap_rate_m_s[i] = dot(vr, nrm);
                // Penalty stiffness (LS-DYNA Theory Manual §23.8): k = f·K·A²/V; soft option
                // k = 0.5·f·m*/Δt² with m* the reduced mass of slave node and master segment.
                let mut k = self.master_k[j as usize];
                if soft && dt > 0.0 {
                    let (ms, mm) = (self.slave_mass[i], self.master_mass[j as usize]);
                    let mstar = ms * mm / (ms + mm);
                    k = k.max(0.5 * f_scale * mstar / (dt * dt));
                }
                self.penalty_pa_per_m[i] = k / self.slave_area_m2[i];
            }
        }
    }

    fn apply_forces(&mut self, nodes: &mut ContactNodes<'_>, mu: f64, dt: f64) {
        for i in 0..self.slave_nodes.len() {
            self.force[i] = [0.0; 3];
            self.sliding_speed_m_s[i] = 0.0;
            let j = self.seg_of_slave[i];
            let p_c = self.pressure_pa[i];
            if j == NONE || p_c == 0.0 {
                if j == NONE {
                    self.pressure_pa[i] = 0.0;
                }
                continue;
            }
            let sn = self.slave_nodes[i] as usize;
            let seg = self.master[j as usize];
            let p = seg.map(|n| nodes.pos[n as usize]);
            let [s, t] = self.st_of_slave[i];
            let (_, _, _, nrm) = project_normal_at(&p, s, t);
            let (n, _, _) = shape(s, t);
            let fnorm = p_c * self.slave_area_m2[i];
            let mut f = scale(nrm, fnorm);
            // Coulomb friction on the relative tangential velocity, capped by the force that
            // stops the relative slip of the pair within half a step.
            let mut vr = nodes.vel[sn];
            for a in 0..4 {
                let va = nodes.vel[seg[a] as usize];
                for k in 0..3 {
                    vr[k] -= n[a] * va[k];
                }
            }
            let vn = dot(vr, nrm);
            let vt = sub(vr, scale(nrm, vn));
            let vts = norm(vt);
            self.sliding_speed_m_s[i] = vts;
            if mu > 0.0 && vts > 0.0 && fnorm > 0.0 && dt > 0.0 {
                let (ms, mm) = (self.slave_mass[i], self.master_mass[j as usize]);
                let mstar = ms * mm / (ms + mm);
                let ft = (mu * fnorm).min(0.5 * mstar * vts / dt);
                f = sub(f, scale(vt, ft / vts));
            }
            self.force[i] = f;
            for k in 0..3 {
                nodes.force[sn][k] += f[k];
            }
            for a in 0..4 {
                let fa = &mut nodes.force[seg[a] as usize];
                for k in 0..3 {
                    fa[k] -= n[a] * f[k];
                }
            }
        }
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
}
