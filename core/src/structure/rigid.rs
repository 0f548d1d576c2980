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
            // It does not move: its resultants are not needed.
            force[nodes.clone()].fill([0.0; 3]);
            vel_old[nodes.clone()].copy_from_slice(&vel[nodes.clone()]);
            vel[nodes].fill([0.0; 3]);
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
            // Every rotation is held: the moment would be cancelled by the guide.
            for fi in &force[nodes.clone()] {
                f += Vector3::from(*fi);
            }
            force[nodes.clone()].fill([0.0; 3]);
            vel_old[nodes.clone()].copy_from_slice(&vel[nodes.clone()]);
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
            for (k, i) in nodes.enumerate() {
                let x = self.com_m + r * self.body_coords[k];
                pos[i] = [x.x, x.y, x.z];
                vel[i] = v;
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

/// Inertia tensor `Σ m (r² I − r rᵀ)` of point masses about `c`.
pub(crate) fn point_inertia(pos: &[[f64; 3]], mass: &[f64], c: Vector3<f64>) -> Matrix3<f64> {
    let mut i = Matrix3::zeros();
    for (p, &m) in pos.iter().zip(mass) {
        let r = Vector3::from(*p) - c;
        i += m * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
    }
    i
}
