//! Read access to a [`Structure`] and its setup-time setters.

use nalgebra::Vector3;

use super::contact::Contact;
use super::element::ElementState;
use super::error::StructureError;
use super::mesh::{add, scale};
use super::model::{Material, TimeFunction};
use super::rigid::RigidBody;
use super::solver::Structure;
use super::state::{Clock, PartInfo, Prescribed};

/// Handle of a prescribed nodal velocity ([`Structure::add_prescribed_velocity`]); it belongs to
/// the structure that issued it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PrescribedVelocityId(usize);

impl PrescribedVelocityId {
    /// Position among the structure's prescribed nodal velocities (those of the model's
    /// `Velocity` constraints first, then those added in call order).
    pub fn index(self) -> usize {
        self.0
    }
}

impl Structure {
    /// Copies of the modelled mesh that make the whole machine: 2 for a half model
    /// ([`super::StructureBuilder::set_half_model`]), else 1. The structure's own outputs
    /// (energies, forces, volumes) are the mesh's; a coupler multiplies the extensive ones it
    /// hands on (a cavity's volume and flow, the work through a coupling) by it.
    pub fn mirror_count(&self) -> f64 {
        self.topo.mirror_count()
    }

    /// `nodes` for a plain mean over the whole machine: in a half model the nodes off the
    /// symmetry plane are listed twice (once for their mirror image), so that the mean along x
    /// or z of the list is the whole machine's (along y the whole's is 0 by symmetry); in a
    /// whole model `nodes` as they are. For the node lists of means taken every step (a
    /// coupling's position or velocity).
    pub fn whole_machine_nodes(&self, nodes: &[u32]) -> Vec<u32> {
        let on_plane = &self.topo.on_plane;
        if on_plane.is_empty() {
            return nodes.to_vec();
        }
        let mut out = nodes.to_vec();
        out.extend(nodes.iter().filter(|&&n| !on_plane[n as usize]));
        out
    }

    /// Whether the model is a half model (symmetry plane `y = 0`).
    pub fn is_half_model(&self) -> bool {
        !self.topo.on_plane.is_empty()
    }

    /// The clock: time, step, step count, stable step.
    pub fn clock(&self) -> &Clock {
        &self.clock
    }
    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.clock.time
    }
    /// The time step in use [s].
    pub fn time_step_s(&self) -> f64 {
        self.clock.dt
    }
    /// The stable step [s]: TSSFAC times the smaller of the element estimate min L_e/c and the
    /// global estimate 2/ω_max of the assembled mesh (after mass scaling), reduced where penalty
    /// contact springs on light nodes need less (a warning says so when it costs more than 1 %).
    pub fn stable_time_step_s(&self) -> f64 {
        self.clock.stable_step_s
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.clock.steps
    }
    /// Sets the time step [s] of the steps to come; refused above the stable step. The clock
    /// counts time from here as `t_now + (steps since)·dt` (see [`Clock`]).
    pub fn set_time_step_s(&mut self, dt: f64) -> Result<(), StructureError> {
        if !(dt > 0.0) || dt > self.clock.stable_step_s * (1.0 + 1e-12) {
            return Err(StructureError::UnstableTimeStep {
                requested_s: dt,
                stable_s: self.clock.stable_step_s,
                limit: self.clock.stable_limit.clone(),
            });
        }
        self.clock.set_dt(dt);
        Ok(())
    }
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.pos.len()
    }
    /// Number of elements.
    pub fn element_count(&self) -> usize {
        self.topo.conn.len()
    }
    /// Parts.
    pub fn parts(&self) -> &[PartInfo] {
        &self.topo.parts
    }
    /// Index of the part called `name`.
    pub fn part_index(&self, name: &str) -> Result<usize, StructureError> {
        self.topo
            .parts
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| {
                StructureError::unknown(
                    "part",
                    name,
                    self.topo.parts.iter().map(|p| p.name.as_str()),
                )
            })
    }
    /// Materials.
    pub fn materials(&self) -> &[Material] {
        &self.topo.materials
    }
    /// The nodes of set `"part.set"`.
    pub fn node_set(&self, name: &str) -> Result<&[u32], StructureError> {
        self.topo.node_set(name).map(|v| v.as_slice())
    }
    /// The segments of set `"part.set"`.
    pub fn segment_set(&self, name: &str) -> Result<&[[u32; 4]], StructureError> {
        self.topo.segment_set(name).map(|v| v.as_slice())
    }
    /// The elements of the user-defined element set `name` (global indices).
    pub fn element_set(&self, name: &str) -> Result<&[u32], StructureError> {
        super::state::lookup(&self.topo.element_sets, name, "element set").map(|v| v.as_slice())
    }
    /// Current node positions [m].
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.nodes.pos
    }
    /// Initial node positions [m].
    pub fn initial_positions(&self) -> &[[f64; 3]] {
        &self.topo.pos0
    }
    /// Node velocities at the last half step [m/s].
    pub fn velocities(&self) -> &[[f64; 3]] {
        &self.nodes.vel
    }
    /// Lumped nodal masses (including added and discrete mass) [kg]. A tied slave node's mass
    /// is its master nodes' (`m_a + N_a m_s`), its own is zero: the sum is the model's mass and
    /// `Σ m v` its momentum.
    pub fn masses(&self) -> &[f64] {
        &self.nodes.mass
    }
    /// Element connectivity.
    pub fn elements(&self) -> &[[u32; 8]] {
        &self.topo.conn
    }
    /// Part index of each element.
    pub fn element_parts(&self) -> &[u32] {
        &self.topo.elem_part
    }
    /// Element states (stress, energies).
    pub fn element_states(&self) -> &[ElementState] {
        &self.elements.state
    }
    /// Sets a node's velocity [m/s] (for initial conditions; nodes of deformable parts; a tied
    /// slave node has no mass of its own and takes its masters' velocity in the step).
    pub fn set_node_velocity(&mut self, node: usize, v: [f64; 3]) {
        self.nodes.vel[node] = v;
        if let Some(r) = self.topo.parts[self.topo.node_part[node] as usize].rigid {
            self.rigid[r].at_rest = false;
        }
        if self.clock.steps == 0 {
            self.compute_kinetic_energy_now();
            self.energy.initial_energy = self.energy.ke_part.iter().sum();
        }
    }
    /// Prescribes the velocity of one node of a deformable part in `dofs` to `velocity·scale(t)`
    /// (setup-time call; it allocates). Mechanical coupling ports use this. Errors: a node out of
    /// range, a node of a rigid part, a tied slave node, an unknown curve name (`scale` may name
    /// a curve of the model, [`TimeFunction::Curve`]) or a bad table.
    pub fn add_prescribed_velocity(
        &mut self,
        node: usize,
        dofs: super::model::DofMask,
        velocity_m_s: [f64; 3],
        scale: TimeFunction,
    ) -> Result<PrescribedVelocityId, StructureError> {
        if node >= self.nodes.pos.len() {
            return Err(StructureError::invalid(
                "prescribed velocity",
                format!("node {node} out of range"),
            ));
        }
        if self.topo.parts[self.topo.node_part[node] as usize]
            .rigid
            .is_some()
        {
            return Err(super::build::rigid_constraint_error(&format!(
                "node {node}"
            )));
        }
        if self.nodes.fixed_mask[node] & super::state::TIED != 0 {
            return Err(StructureError::invalid(
                "prescribed velocity",
                format!(
                    "{} is a tied slave node, which moves with its master segment: prescribe \
                     the master nodes instead",
                    self.topo.node_label(node as u32)
                ),
            ));
        }
        let scale =
            super::build::resolve_time_function(&scale, &self.curves, "prescribed velocity scale")?;
        let s = scale.at(self.clock.time);
        let id = PrescribedVelocityId(self.loads.prescribed.len());
        self.loads.functions.push(scale);
        self.loads.prescribed.push(Prescribed {
            node: node as u32,
            dofs,
            velocity: velocity_m_s,
            scale: self.loads.functions.len() - 1,
        });
        if self.clock.steps == 0 {
            for k in 0..3 {
                if dofs & (1 << k) != 0 {
                    self.nodes.vel[node][k] = velocity_m_s[k] * s;
                }
            }
            // The start velocity is part of the initial state, as for a `Velocity` constraint
            // and `set_node_velocity`: the energy balance starts from it.
            self.compute_kinetic_energy_now();
            self.energy.initial_energy = self.energy.ke_part.iter().sum();
        }
        Ok(id)
    }
    /// Rigid bodies.
    pub fn rigid_bodies(&self) -> &[RigidBody] {
        &self.rigid
    }
    /// Contacts (per-slave-node pressure and sliding speed for wear: `contacts()[c].sides[s]`).
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }
    /// The ties: name, slave nodes bound and their largest distance from the master surface.
    pub fn tie_summaries(&self) -> Vec<super::state::TieSummary> {
        self.ties.iter().map(|t| t.summary()).collect()
    }
    /// Warnings collected so far (mass scaling, hourglass energy, imports).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Total momentum of all nodes [kg·m/s].
    pub fn momentum(&self) -> [f64; 3] {
        let mut p = [0.0; 3];
        for (v, m) in self.nodes.vel.iter().zip(&self.nodes.mass) {
            p = add(p, scale(*v, *m));
        }
        p
    }
    /// Total angular momentum of all nodes about the origin [kg·m²/s].
    pub fn angular_momentum(&self) -> [f64; 3] {
        let mut l = Vector3::zeros();
        for ((x, v), m) in self
            .nodes
            .pos
            .iter()
            .zip(&self.nodes.vel)
            .zip(&self.nodes.mass)
        {
            l += Vector3::from(*x).cross(&(Vector3::from(*v) * *m));
        }
        [l.x, l.y, l.z]
    }

    /// Nodal contact pressure: the largest over all contact sides where the node is a slave [Pa].
    pub fn nodal_contact_pressure(&self) -> Vec<f64> {
        let mut p = vec![0.0; self.nodes.pos.len()];
        for c in &self.contacts {
            for s in &c.sides {
                for (i, &n) in s.slave_nodes.iter().enumerate() {
                    p[n as usize] = f64::max(p[n as usize], s.pressure_pa[i]);
                }
            }
        }
        p
    }
}
