//! Rigid parts: six degrees of freedom, Newton–Euler on the resultant force and moment of the
//! forces on their nodes.
//!
//! Integration (leapfrog, matching the central difference of the deformable nodes): momentum
//! `P += F·Δt`, angular momentum about the centre of mass `L += M·Δt`; `ω = I_w⁻¹ L` with the
//! world inertia `I_w = R I_b Rᵀ`; `R ← exp(ω Δt)·R`. Node positions follow exactly from
//! `x_a = x_c + R X_a` and velocities from `v_a = v_c + ω' × (x_a − x_c)` with `ω'` re-evaluated for
//! the new orientation, so the nodal momentum and angular momentum equal the body's to round-off.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// One rigid body.
#[derive(Clone, Debug)]
pub struct RigidBody {
    /// Part index.
    pub part: usize,
    /// Global node range of the part.
    pub nodes: std::ops::Range<usize>,
    /// Mass [kg].
    pub mass_kg: f64,
    /// Inertia about the centre of mass in body axes [kg·m²].
    pub inertia_body: Matrix3<f64>,
    /// Inverse body inertia.
    pub inertia_body_inv: Matrix3<f64>,
    /// Centre of mass [m].
    pub com_m: Vector3<f64>,
    /// Centre-of-mass velocity [m/s].
    pub velocity_m_s: Vector3<f64>,
    /// Orientation (body to world).
    pub rotation: Rotation3<f64>,
    /// Angular momentum about the centre of mass, world axes [kg·m²/s].
    pub angular_momentum: Vector3<f64>,
    /// Angular velocity, world axes [rad/s].
    pub angular_velocity_rad_s: Vector3<f64>,
    /// Node positions relative to the centre of mass in body axes [m].
    pub body_coords: Vec<Vector3<f64>>,
    /// Held fixed in space.
    pub fixed: bool,
    /// Translations held at zero velocity (global x, y, z).
    pub held_translations: [bool; 3],
    /// Rotations held at zero angular velocity (global x, y, z).
    pub held_rotations: [bool; 3],
    /// Force on the body as a whole, beyond its nodes' forces [N]: loads on a body whose every
    /// rotation is held (the guide cancels their moment) add it here in a step, and the step's
    /// update takes and clears it.
    pub(crate) applied_force_n: Vector3<f64>,
    /// For a body whose every rotation is held: the node offsets `R·X_a` from the centre of
    /// mass and the rotation `R` they were taken with (rebuilt when the rotation differs).
    pub(crate) held_offsets: HeldOffsets,
    /// A fixed body whose nodes' velocities and old velocities are all +0, as its step leaves
    /// them once they are: its step then has nothing to move. Whatever sets a velocity of its
    /// nodes clears it ([`Structure::set_node_velocity`](super::Structure::set_node_velocity),
    /// a restore).
    pub(crate) at_rest: bool,
}

/// The node offsets `R·X_a` of a body that does not turn, and the `R` they belong to.
#[derive(Clone, Debug, Default)]
pub(crate) struct HeldOffsets {
    rotation: Option<Matrix3<f64>>,
    offsets: Vec<[f64; 3]>,
}

impl HeldOffsets {
    /// The offsets `R·X_a` of `body_coords` for `r`, computed as the step would compute them
    /// (so `x_c + offset` is bit for bit `x_c + R·X_a`), again only when `r` has changed.
    fn for_rotation(&mut self, r: &Matrix3<f64>, body_coords: &[Vector3<f64>]) -> &[[f64; 3]] {
        if self.rotation.as_ref() != Some(r) || self.offsets.len() != body_coords.len() {
            self.offsets.clear();
            self.offsets.extend(body_coords.iter().map(|x| {
                let d = r * x;
                [d.x, d.y, d.z]
            }));
            self.rotation = Some(*r);
        }
        &self.offsets
    }
}

impl RigidBody {
    /// Kinetic energy `½ m v² + ½ ω·L` [J].
    pub fn kinetic_energy_j(&self) -> f64 {
        0.5 * self.mass_kg * self.velocity_m_s.norm_squared()
            + 0.5 * self.angular_velocity_rad_s.dot(&self.angular_momentum)
    }

    /// World inertia for the current orientation.
    pub fn inertia_world(&self) -> Matrix3<f64> {
        let r = self.rotation.matrix();
        r * self.inertia_body * r.transpose()
    }

    /// True when the body can only translate along the unit direction `dir`: not fixed (a fixed
    /// body does not move at all), every rotation held, and every translation held but along
    /// a global axis that `dir` lies on.
    pub(crate) fn translates_along_only(&self, dir: [f64; 3]) -> bool {
        !self.fixed
            && self.held_rotations.iter().all(|&h| h)
            && (0..3).all(|k| self.held_translations[k] || (0..3).all(|j| j == k || dir[j] == 0.0))
    }

    fn omega_for(&self, rot: &Rotation3<f64>) -> Vector3<f64> {
        let r = rot.matrix();
        r * (self.inertia_body_inv * (r.transpose() * self.angular_momentum))
    }

    /// One step: resultants from `force`, update of the body, then positions and velocities of its
    /// nodes. Clears the nodes' forces. Returns the work of gravity over the step [J].
    pub(crate) fn step(
        &mut self,
        pos: &mut [[f64; 3]],
        vel: &mut [[f64; 3]],
        vel_old: &mut [[f64; 3]],
        force: &mut [[f64; 3]],
        gravity: [f64; 3],
        dt: f64,
    ) -> f64 {
        let g = Vector3::from(gravity);
        let nodes = self.nodes.clone();
        if self.fixed {
            // It does not move: its resultants are not needed. Its nodes' forces are cleared,
            // their velocities moved to `vel_old` and zeroed: mostly there is nothing to do (no
            // load on it, at rest since the first step), which a read finds out.
            clear_forces(&mut force[nodes.clone()]);
            if !self.at_rest {
                let (vo, v) = (&mut vel_old[nodes.clone()], &mut vel[nodes]);
                vo.copy_from_slice(v);
                v.fill([0.0; 3]);
                self.at_rest = all_zero(vo);
            }
            self.applied_force_n = Vector3::zeros();
            return 0.0;
        }
        let spins = !self.held_rotations.iter().all(|&h| h);
        let mut f = self.mass_kg * g;
        let mut m = Vector3::zeros();
        if spins {
            for i in self.nodes.clone() {
                let fi = Vector3::from(force[i]);
                let r = Vector3::from(pos[i]) - self.com_m;
                f += fi;
                m += r.cross(&fi);
                force[i] = [0.0; 3];
                vel_old[i] = vel[i];
            }
        } else {
            // Every rotation is held: the moment would be cancelled by the guide. Most nodes
            // carry no force: adding a +0 is exact but for a sum at −0, which only a −0 in
            // `m·g` can start (a sum that is not −0 never becomes −0 in round-to-nearest),
            // so the nodes at +0 are skipped unless `m·g` has one (the force sums bit for bit
            // as node by node).
            let f_nodes = &mut force[nodes.clone()];
            if f.iter().any(|x| *x == 0.0 && x.is_sign_negative()) {
                for fi in f_nodes.iter() {
                    f += Vector3::from(*fi);
                }
                f_nodes.fill([0.0; 3]);
            } else {
                for fi in f_nodes.iter_mut() {
                    if !is_zero(fi) {
                        f += Vector3::from(*fi);
                        *fi = [0.0; 3];
                    }
                }
            }
        }
        f += self.applied_force_n;
        self.applied_force_n = Vector3::zeros();
        let v_old = self.velocity_m_s;
        self.velocity_m_s += f * (dt / self.mass_kg);
        self.angular_momentum += m * dt;
        for k in 0..3 {
            // A guided body's reactions cancel the resultants along its held directions.
            if self.held_translations[k] {
                self.velocity_m_s[k] = 0.0;
            }
            if self.held_rotations[k] {
                self.angular_momentum[k] = 0.0;
            }
        }
        if spins {
            let w = self.omega_for(&self.rotation);
            self.rotation = Rotation3::new(w * dt) * self.rotation;
            self.rotation.renormalize();
        }
        // (With every rotation held, L = 0 and ω = 0: the orientation stays as it is.)
        self.com_m += self.velocity_m_s * dt;
        self.angular_velocity_rad_s = self.omega_for(&self.rotation);
        let r = *self.rotation.matrix();
        if !spins {
            // ω = 0: every node moves with the centre of mass.
            let v = [
                self.velocity_m_s.x,
                self.velocity_m_s.y,
                self.velocity_m_s.z,
            ];
            // R stays as it is: the offsets R·X_a are those of the last step.
            let c = [self.com_m.x, self.com_m.y, self.com_m.z];
            let offsets = self.held_offsets.for_rotation(&r, &self.body_coords);
            // One pass over the nodes: old velocity, new velocity, new position.
            let (p, vn, vo) = (
                &mut pos[nodes.clone()],
                &mut vel[nodes.clone()],
                &mut vel_old[nodes],
            );
            for (((p, vn), vo), d) in p.iter_mut().zip(vn).zip(vo).zip(offsets) {
                *vo = *vn;
                *vn = v;
                *p = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
            }
            return self.mass_kg * g.dot(&(0.5 * (v_old + self.velocity_m_s))) * dt;
        }
        for (k, i) in self.nodes.clone().enumerate() {
            let d = r * self.body_coords[k];
            let x = self.com_m + d;
            let v = self.velocity_m_s + self.angular_velocity_rad_s.cross(&d);
            pos[i] = [x.x, x.y, x.z];
            vel[i] = [v.x, v.y, v.z];
        }
        self.mass_kg * g.dot(&(0.5 * (v_old + self.velocity_m_s))) * dt
    }
}

/// True when every component is +0 (bit pattern zero; a −0 is not).
#[inline(always)]
fn is_zero(x: &[f64; 3]) -> bool {
    (x[0].to_bits() | x[1].to_bits() | x[2].to_bits()) == 0
}

/// True when every component of every node is +0 (one branch-free pass over the numbers).
#[inline]
fn all_zero(v: &[[f64; 3]]) -> bool {
    v.as_flattened()
        .iter()
        .fold(0u64, |acc, x| acc | x.to_bits())
        == 0
}

/// Sets every node's force to +0, writing only where it is not.
#[inline]
fn clear_forces(f: &mut [[f64; 3]]) {
    if all_zero(f) {
        return;
    }
    for fi in f {
        if !is_zero(fi) {
            *fi = [0.0; 3];
        }
    }
}

/// Inertia tensor `Σ m (r² I − r rᵀ)` of point masses about `c`.
pub(crate) fn point_inertia(pos: &[[f64; 3]], mass: &[f64], c: Vector3<f64>) -> Matrix3<f64> {
    let mut i = Matrix3::zeros();
    for (p, &m) in pos.iter().zip(mass) {
        let r = Vector3::from(*p) - c;
        i += m * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body of `n` nodes turned off the global axes, every rotation held.
    fn guided_body(n: usize) -> RigidBody {
        let body_coords: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let t = k as f64;
                Vector3::new(
                    0.03 * (1.7 * t).sin(),
                    0.02 * (0.9 * t).cos(),
                    0.01 * t - 0.05,
                )
            })
            .collect();
        RigidBody {
            part: 0,
            nodes: 3..3 + n,
            mass_kg: 2.5,
            inertia_body: Matrix3::identity(),
            inertia_body_inv: Matrix3::identity(),
            com_m: Vector3::new(0.1, -0.2, 0.3),
            velocity_m_s: Vector3::new(0.0, 0.0, 1.5),
            rotation: Rotation3::from_euler_angles(0.3, -0.2, 1.1),
            angular_momentum: Vector3::zeros(),
            angular_velocity_rad_s: Vector3::zeros(),
            body_coords,
            fixed: false,
            held_translations: [true, true, false],
            held_rotations: [true; 3],
            applied_force_n: Vector3::zeros(),
            held_offsets: HeldOffsets::default(),
            at_rest: false,
        }
    }

    /// Node state of a test: positions, velocities, old velocities, forces.
    type Nodes = [Vec<[f64; 3]>; 4];

    /// The step of a body that does not spin (fixed, or every rotation held) as it was written
    /// before its shortcuts: every node summed, cleared, copied and placed at `x_c + R·X_a`.
    fn reference_step(b: &mut RigidBody, n: &mut Nodes, gravity: [f64; 3], dt: f64) -> f64 {
        let [pos, vel, vel_old, force] = n;
        let g = Vector3::from(gravity);
        let nodes = b.nodes.clone();
        if b.fixed {
            force[nodes.clone()].fill([0.0; 3]);
            vel_old[nodes.clone()].copy_from_slice(&vel[nodes.clone()]);
            vel[nodes].fill([0.0; 3]);
            b.applied_force_n = Vector3::zeros();
            return 0.0;
        }
        let mut f = b.mass_kg * g;
        for fi in &force[nodes.clone()] {
            f += Vector3::from(*fi);
        }
        force[nodes.clone()].fill([0.0; 3]);
        vel_old[nodes.clone()].copy_from_slice(&vel[nodes.clone()]);
        f += b.applied_force_n;
        b.applied_force_n = Vector3::zeros();
        let v_old = b.velocity_m_s;
        b.velocity_m_s += f * (dt / b.mass_kg);
        for k in 0..3 {
            if b.held_translations[k] {
                b.velocity_m_s[k] = 0.0;
            }
            b.angular_momentum[k] = 0.0;
        }
        b.com_m += b.velocity_m_s * dt;
        b.angular_velocity_rad_s = b.omega_for(&b.rotation);
        let r = *b.rotation.matrix();
        let v = [b.velocity_m_s.x, b.velocity_m_s.y, b.velocity_m_s.z];
        for (k, i) in nodes.enumerate() {
            let x = b.com_m + r * b.body_coords[k];
            pos[i] = [x.x, x.y, x.z];
            vel[i] = v;
        }
        b.mass_kg * g.dot(&(0.5 * (v_old + b.velocity_m_s))) * dt
    }

    fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
        v.iter().map(|x| x.map(f64::to_bits)).collect()
    }

    /// With every rotation held (and for a fixed body), the step gives the node-by-node step's
    /// node state, body state and gravity work bit for bit: forces on a few nodes, at +0 and −0
    /// on others, gravity with a −0 component or none, a velocity set on one node between
    /// steps (clearing a fixed body's rest), and the orientation set anew (the offsets `R·X_a`
    /// are then taken again).
    #[test]
    fn a_body_that_does_not_spin_steps_as_node_by_node() {
        let n = 13;
        let len = n + 5;
        // The last case has only −0 forces along the free axis, from −0: a sum that skipped
        // the +0 nodes would keep the −0 velocity the node-by-node sum makes +0.
        let cases = [
            [0.0, 0.0, -9.81],
            [0.0, -0.0, 0.0],
            [0.0; 3],
            [0.0, 0.0, -0.0],
        ];
        for (case, gravity) in cases.iter().enumerate() {
            let quiet = case == 3;
            for fixed in [false, true] {
                let mut fast = guided_body(n);
                fast.fixed = fixed;
                if quiet {
                    fast.velocity_m_s.z = -0.0;
                }
                let mut slow = fast.clone();
                let start: Nodes = std::array::from_fn(|a| {
                    (0..len)
                        .map(|i| [0.1 * (a * len + i) as f64, -0.0, 0.5])
                        .collect()
                });
                let mut start = start;
                if quiet {
                    start[3].fill([0.0; 3]);
                }
                let (mut nf, mut ns) = (start.clone(), start);
                for step in 0..60 {
                    if step == 25 {
                        let r = Rotation3::from_euler_angles(-0.4, 0.1, 0.25);
                        fast.rotation = r;
                        slow.rotation = r;
                    }
                    for nodes in [&mut nf, &mut ns] {
                        nodes[3][3 + (step + 4) % n] = [-0.0, 0.0, -0.0];
                        if quiet {
                            continue;
                        }
                        nodes[3][3 + step % n] = [1.0, -2.0, 3.0 + step as f64];
                        nodes[3][3 + (step + 7) % n] = [0.0, 0.0, 2.5];
                        if step % 17 == 3 {
                            nodes[1][3 + (step + 2) % n] = [0.3, -0.0, 0.1];
                        }
                    }
                    if step % 17 == 3 {
                        // As `Structure::set_node_velocity` does.
                        fast.at_rest = false;
                    }
                    for b in [&mut fast, &mut slow] {
                        let fz = if quiet { -0.0 } else { -0.5 * step as f64 };
                        b.applied_force_n = Vector3::new(0.0, -0.0, fz);
                    }
                    let [p, v, vo, f] = &mut nf;
                    let w = fast.step(p, v, vo, f, *gravity, 1e-4);
                    let w_ref = reference_step(&mut slow, &mut ns, *gravity, 1e-4);
                    let at = format!("case {case}, fixed {fixed}, step {step}");
                    assert_eq!(w.to_bits(), w_ref.to_bits(), "{at}");
                    for a in 0..4 {
                        assert_eq!(bits(&nf[a]), bits(&ns[a]), "{at}, array {a}");
                    }
                    let state = |b: &RigidBody| {
                        [
                            b.com_m,
                            b.velocity_m_s,
                            b.angular_velocity_rad_s,
                            b.applied_force_n,
                        ]
                        .map(|x| [x.x, x.y, x.z].map(f64::to_bits))
                    };
                    assert_eq!(state(&fast), state(&slow), "{at}");
                }
                if !fixed && !quiet {
                    assert!(fast.com_m.z > 0.3, "it moved: {}", fast.com_m.z);
                }
            }
        }
    }
}
