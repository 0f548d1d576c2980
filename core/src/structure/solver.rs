//! The assembled structure and its explicit step.
//!
//! Central difference with lumped mass (Andersson (2022) Eqs. 8–10; book: theory/fe.md#central-difference):
//! `M a^n = f_ext^n − f_int^n − C v`, `v^(n+½) = v^(n−½) + a^n Δt`, `u^(n+1) = u^n + v^(n+½) Δt`,
//! with `C = α M` per part (mass-proportional damping, integrated as
//! `v^(n+½) = ((1 − αΔt/2) v^(n−½) + a Δt) / (1 + αΔt/2)`).
//!
//! [`Structure::step`] lists its stages plainly; each is a named phase over flat arrays. Node data
//! are structure-of-arrays ([`NodeState`]: `pos`, `vel`, `vel_old`, `force`, `mass`, one array
//! per field); the step loop allocates nothing and takes no locks. The state is grouped in
//! [`super::state`]; the assembly is in [`super::build`], the accessors in `accessors`, the
//! coupling interface in [`super::coupling`].

use rayon::prelude::*;

use super::contact::{Contact, ContactNodes};
use super::element::{
    calc_element_range, element_step, von_mises, ElementInputs, ElementNodes, ElementState,
    NodeForces,
};
use super::error::StructureError;
use super::gap::Gap;
use super::mesh::{add, dot, scale};
use super::model::CurveSpec;
use super::model::IntegrationParameters;
use super::rigid::RigidBody;
use super::schedule::{Execution, StepThreads};
use super::state::{
    Clock, Discrete, ElementData, EnergyLedger, Loads, NodeState, Tie, Topology, GROUND, TIED,
};

/// The assembled structure: topology, state and solver.
///
/// Built by [`StructureBuilder::build`](super::StructureBuilder::build) (or
/// [`StructureSection::build`](super::StructureSection::build) from a model file), advanced by
/// [`Structure::step`]; [`super::output::StructureWriter`] writes its files whoever steps it.
pub struct Structure {
    /// Integration parameters.
    pub params: IntegrationParameters,
    /// Parts, connectivity, sets, initial configuration.
    pub(crate) topo: Topology,
    /// Node fields.
    pub(crate) nodes: NodeState,
    /// Element state.
    pub(crate) elements: ElementData,
    /// Discrete springs and dampers.
    pub(crate) discretes: Vec<Discrete>,
    /// Rigid parts.
    pub(crate) rigid: Vec<RigidBody>,
    /// Contacts.
    pub(crate) contacts: Vec<Contact>,
    /// Tied contacts (slave nodes moving with master segments).
    pub(crate) ties: Vec<Tie>,
    /// The model's named load curves (for time functions given after the build).
    pub(crate) curves: Vec<CurveSpec>,
    /// Sealing gaps.
    pub(crate) gaps: Vec<Gap>,
    /// Loads, cavities, prescribed velocities, coupling forces and velocities.
    pub(crate) loads: Loads,
    /// Energy bookkeeping.
    pub(crate) energy: EnergyLedger,
    /// Time, step, step count.
    pub(crate) clock: Clock,
    /// Element schedule and thread pool.
    pub(crate) exec: Execution,
    pub(crate) warnings: Vec<String>,
    /// What the static preload found, when the initial state is one
    /// ([`Structure::apply_static_preload`]).
    pub(crate) preload: Option<super::preload::PreloadReport>,
}

/// Work and energy sums of a node chunk.
#[derive(Clone, Copy, Default)]
struct NodeSums {
    kinetic: f64,
    damping: f64,
    gravity: f64,
}

impl std::ops::Add for NodeSums {
    type Output = NodeSums;
    fn add(self, o: NodeSums) -> NodeSums {
        NodeSums {
            kinetic: self.kinetic + o.kinetic,
            damping: self.damping + o.damping,
            gravity: self.gravity + o.gravity,
        }
    }
}

/// Andersson (2022) Eqs. 9–10 (book: theory/fe.md#central-difference) for a chunk of nodes, with mass damping, gravity and fixed degrees of freedom.
/// Clears the forces. Returns kinetic energy at n (mean of the half-step velocities), damping
/// dissipation and gravity work over the step.
#[allow(clippy::too_many_arguments)]
#[inline]
fn integrate_node_chunk(
    pos: &mut [[f64; 3]],
    vel: &mut [[f64; 3]],
    vel_old: &mut [[f64; 3]],
    force: &mut [[f64; 3]],
    reaction: &mut [[f64; 3]],
    mass: &[f64],
    mask: &[u8],
    alpha: f64,
    g: [f64; 3],
    dt: f64,
) -> NodeSums {
    let c1 = 1.0 - 0.5 * alpha * dt;
    let c2 = 1.0 / (1.0 + 0.5 * alpha * dt);
    let mut s = NodeSums::default();
    for i in 0..pos.len() {
        if mask[i] & TIED != 0 {
            // A tied slave: its mass and force are its masters' (`Tie::move_slaves` moves it).
            continue;
        }
        let m = mass[i];
        let inv_m = 1.0 / m;
        let vo = vel[i];
        let f = force[i];
        let mut vn = [0.0; 3];
        for k in 0..3 {
            // Andersson (2022) Eq. 9, central difference, with C = αM.
            vn[k] = (c1 * vo[k] + (f[k] * inv_m + g[k]) * dt) * c2;
        }
        let mk = mask[i];
        if mk != 0 {
            for (k, v) in vn.iter_mut().enumerate() {
                if mk & (1 << k) != 0 {
                    // The support's force: it holds v = 0 against the free update.
                    reaction[i][k] = -m * *v / dt;
                    *v = 0.0;
                }
            }
        }
        let va = [
            0.5 * (vo[0] + vn[0]),
            0.5 * (vo[1] + vn[1]),
            0.5 * (vo[2] + vn[2]),
        ];
        let va2 = va[0] * va[0] + va[1] * va[1] + va[2] * va[2];
        s.kinetic += 0.5 * m * va2;
        s.damping += alpha * m * va2 * dt;
        s.gravity += m * (g[0] * va[0] + g[1] * va[1] + g[2] * va[2]) * dt;
        vel_old[i] = vo;
        vel[i] = vn;
        // Andersson (2022) Eq. 10.
        let p = &mut pos[i];
        p[0] += vn[0] * dt;
        p[1] += vn[1] * dt;
        p[2] += vn[2] * dt;
        force[i] = [0.0; 3];
    }
    s
}

#[inline(always)]
fn gather(conn: &[u32; 8], pos: &[[f64; 3]], vel: &[[f64; 3]]) -> ElementNodes {
    let mut n = ElementNodes {
        x: [0.0; 8],
        y: [0.0; 8],
        z: [0.0; 8],
        vx: [0.0; 8],
        vy: [0.0; 8],
        vz: [0.0; 8],
    };
    for a in 0..8 {
        let i = conn[a] as usize;
        let p = pos[i];
        let v = vel[i];
        n.x[a] = p[0];
        n.y[a] = p[1];
        n.z[a] = p[2];
        n.vx[a] = v[0];
        n.vy[a] = v[1];
        n.vz[a] = v[2];
    }
    n
}

const NODE_CHUNK: usize = 2048;

impl Structure {
    /// The thread pool to run bursts of [`Structure::step`] in ([`StepThreads`]: a driver that
    /// steps many times between its own work should step inside it).
    pub fn step_threads(&self) -> StepThreads {
        self.exec.step_threads()
    }

    /// One explicit step, stage by stage.
    pub fn step(&mut self) -> Result<(), StructureError> {
        self.calc_force_for_elements()?; //       stress (Jaumann), bulk viscosity, f_int, hourglass
        self.calc_pressure_loads(); //             segment pressures and cavity rule
        self.calc_point_loads(); //                 nodal forces
        self.calc_discrete_elements(); //           springs and dampers
        self.calc_contact_forces()?; //             ContactLaw, friction, wear
        self.distribute_tied_forces(); //           tied slaves' forces to their masters
        self.calc_velocity_and_position_for_nodes(); // Eqs. 9–10, mass damping, gravity, fixed dofs
        self.apply_prescribed_velocities(); //      prescribed-velocity nodes
        self.update_rigid_bodies(); //              Newton–Euler
        self.move_tied_nodes(); //                  tied slaves follow their master segments
        self.accumulate_work(); //                  external, contact and discrete work
        self.clock.advance(); //                   t = t_e + (n − n_e)·Δt
        self.check_energy()
    }

    /// Phase 1: per element strain rate, stress, internal and hourglass forces (the fused kernel
    /// [`calc_element_range`]), scatter-added into the node forces chunk by chunk in the order of
    /// the [`ElementSchedule`]: the chunks of one colour share no node and run in parallel.
    fn calc_force_for_elements(&mut self) -> Result<(), StructureError> {
        let dt_prev = self.clock.dt_prev;
        let (conn, len, pos, vel) = (
            &self.topo.conn,
            &self.elements.len,
            &self.nodes.pos,
            &self.nodes.vel,
        );
        let (parts, ranges) = (&self.topo.parts, &self.topo.deformable_ranges);
        let sched = &self.exec.schedule;
        let ch = sched.chunk;
        let force = NodeForces::new(&mut self.nodes.force);
        let (elems, hg) = (&mut self.elements.state, &mut self.elements.hourglass);
        // One chunk: its elements part by part.
        let run =
            |k: usize, st: &mut [ElementState], h: &mut [[f64; 12]]| -> Result<(), (usize, f64)> {
                let base = k * ch;
                let end = base + st.len();
                for (pi, r) in ranges {
                    let (a, b) = (r.start.max(base), r.end.min(end));
                    if a >= b {
                        continue;
                    }
                    let inp = ElementInputs {
                        conn,
                        len,
                        pos,
                        vel,
                        params: &parts[*pi].params,
                        dt_prev,
                    };
                    // SAFETY: chunks run concurrently only within one colour, whose chunks share no
                    // node (`ElementSchedule`), so no other thread touches these nodes' forces.
                    unsafe {
                        calc_element_range(
                            &inp,
                            a,
                            &mut st[a - base..b - base],
                            &mut h[a - base..b - base],
                            &force,
                        )
                    }?;
                }
                Ok(())
            };
        let res = match &self.exec.pool {
            Some(pool) => pool.install(|| {
                for c in 0..sched.colours {
                    elems
                        .par_chunks_mut(ch)
                        .zip(hg.par_chunks_mut(ch))
                        .enumerate()
                        .filter(|(k, _)| sched.colour[*k] == c)
                        .try_for_each(|(k, (st, h))| run(k, st, h))?;
                }
                Ok(())
            }),
            None => (|| {
                for c in 0..sched.colours {
                    for (k, (st, h)) in elems.chunks_mut(ch).zip(hg.chunks_mut(ch)).enumerate() {
                        if sched.colour[k] == c {
                            run(k, st, h)?;
                        }
                    }
                }
                Ok(())
            })(),
        };
        if let Err((e, v)) = res {
            let part = &self.topo.parts[self.topo.elem_part[e] as usize];
            return Err(StructureError::NegativeVolume {
                element: e,
                part_element: e - part.elements.start,
                part: part.name.clone(),
                time_s: self.clock.time,
                volume_m3: v,
            });
        }
        Ok(())
    }

    /// Node forces of the element phase alone (fused kernel; advances the element state as a
    /// step would), for the tests of the fused kernel.
    #[cfg(test)]
    pub(crate) fn fused_element_node_forces(&mut self) -> Vec<[f64; 3]> {
        self.nodes.force.fill([0.0; 3]);
        self.calc_force_for_elements().unwrap();
        let f = self.nodes.force.clone();
        self.nodes.force.fill([0.0; 3]);
        f
    }

    /// Element forces of the reference kernel [`element_step`] at the current state, which is
    /// left unchanged (for the tests of the fused kernel).
    #[cfg(test)]
    pub(crate) fn reference_element_forces(&self) -> Vec<[f64; 24]> {
        let mut out = vec![[0.0; 24]; self.topo.conn.len()];
        for (pi, r) in &self.topo.deformable_ranges {
            let prm = self.topo.parts[*pi].params;
            for e in r.clone() {
                let n = gather(&self.topo.conn[e], &self.nodes.pos, &self.nodes.vel);
                let (mut st, mut hg) = (self.elements.state[e], self.elements.hourglass[e]);
                let _ = element_step(
                    &n,
                    &mut st,
                    &mut hg,
                    &self.elements.len[e],
                    &prm,
                    self.clock.dt_prev,
                    &mut out[e],
                );
            }
        }
        out
    }

    /// The state (stress, energies) of element `e` at the current time [`Structure::time_s`],
    /// consistent with the current positions.
    ///
    /// The explicit step evaluates the elements at the start of a step, before it moves the
    /// nodes, so the state kept in [`Structure::element_states`] belongs to the time one step
    /// before the current one. This evaluates the element kernel on a copy at the current
    /// positions and mid-step velocities, with the step just taken: exactly the update the next
    /// step will make (to round-off; book: structure.md#output-times). Rigid parts' elements
    /// and an element that has inverted return the kept state.
    pub fn current_element_state(&self, e: usize) -> ElementState {
        let kept = self.elements.state[e];
        let part = self.topo.elem_part[e] as usize;
        if self.topo.parts[part].rigid.is_some() || self.clock.steps == 0 {
            return kept;
        }
        let n = gather(&self.topo.conn[e], &self.nodes.pos, &self.nodes.vel);
        let (mut st, mut hg) = (kept, self.elements.hourglass[e]);
        let mut force = [0.0; 24];
        match element_step(
            &n,
            &mut st,
            &mut hg,
            &self.elements.len[e],
            &self.topo.parts[part].params,
            self.clock.dt_prev,
            &mut force,
        ) {
            Ok(_) => st,
            Err(_) => kept,
        }
    }

    /// [`Structure::current_element_state`] of every element (allocates; for output frames).
    pub fn current_element_states(&self) -> Vec<ElementState> {
        (0..self.topo.conn.len())
            .map(|e| self.current_element_state(e))
            .collect()
    }

    /// Phase 2: pressure loads and cavities (cavity rule of Andersson (2022), Section 4.2.1: a segment is
    /// loaded only while its centroid lies inside the cavity's axial interval).
    pub(crate) fn calc_pressure_loads(&mut self) {
        let t = self.clock.time;
        for l in &mut self.loads.pressure {
            let p = l.pressure.at(t);
            l.load
                .apply(&self.nodes.pos, &mut self.nodes.force, p, None);
        }
        for l in &mut self.loads.coupled_pressures {
            l.load
                .apply(&self.nodes.pos, &mut self.nodes.force, l.pressure_pa, None);
        }
        let pos = &self.nodes.pos;
        for c in &mut self.loads.cavities {
            let inside = |s: &[u32; 4]| {
                let mut cen = [0.0; 3];
                for &n in s {
                    cen = add(cen, pos[n as usize]);
                }
                let sax = dot(
                    [
                        0.25 * cen[0] - c.origin[0],
                        0.25 * cen[1] - c.origin[1],
                        0.25 * cen[2] - c.origin[2],
                    ],
                    c.dir,
                );
                sax >= c.interval_m[0] && sax <= c.interval_m[1]
            };
            match (&c.split, &mut c.axial) {
                // As below, and a body translating along the axis (its segments keep their
                // area; its centroids move with it) takes the sum of its segment forces as one
                // force: its guide cancels the moment, so where on it the force acts is moot.
                (Some(_), Some(axial)) => {
                    for &j in &axial.clipped {
                        let j = j as usize;
                        c.inside[j] = inside(&c.load.segments[j]);
                        let p = if c.inside[j] { c.pressure_pa } else { 0.0 };
                        c.load.apply_one(j, pos, &mut self.nodes.force, p);
                    }
                    for a in &mut axial.bodies {
                        let b = &mut self.rigid[a.body];
                        let Some(shift) = a.shift(b, c.dir) else {
                            for &j in &a.segments {
                                let j = j as usize;
                                c.inside[j] = inside(&c.load.segments[j]);
                                let p = if c.inside[j] { c.pressure_pa } else { 0.0 };
                                c.load.apply_one(j, pos, &mut self.nodes.force, p);
                            }
                            a.load_n = [0.0; 3];
                            a.loaded.run = None;
                            continue;
                        };
                        // Its centroids move with it: the loaded segments are a run of them
                        // in axial order, which moves by a few segments a step at most.
                        let total = a.load(
                            c.interval_m,
                            shift,
                            c.pressure_pa,
                            &mut c.inside,
                            &mut c.load.seg_force,
                        );
                        for k in 0..3 {
                            b.applied_force_n[k] += total[k];
                        }
                    }
                }
                // Segments that cannot move neither enter nor leave the cavity, and their
                // forces act on nodes that do not move: only the others are loaded.
                (Some((moving, _)), None) => {
                    for &j in moving {
                        let j = j as usize;
                        c.inside[j] = inside(&c.load.segments[j]);
                        let p = if c.inside[j] { c.pressure_pa } else { 0.0 };
                        c.load.apply_one(j, pos, &mut self.nodes.force, p);
                    }
                }
                (None, _) => {
                    for j in 0..c.load.segments.len() {
                        c.inside[j] = inside(&c.load.segments[j]);
                    }
                    c.load
                        .apply(pos, &mut self.nodes.force, c.pressure_pa, Some(&c.inside));
                }
            }
        }
    }

    /// Node forces: the loads' `force·scale(t)` and the coupling's node-set forces.
    pub(crate) fn calc_point_loads(&mut self) {
        let t = self.clock.time;
        for l in &mut self.loads.node_forces {
            let f = scale(l.force_n, l.scale.at(t));
            l.current = f;
            for (&n, &w) in l.nodes.iter().zip(&l.shares) {
                let fi = &mut self.nodes.force[n as usize];
                for k in 0..3 {
                    fi[k] += w * f[k];
                }
            }
        }
        for l in &self.loads.coupled_forces {
            let f = l.total_n;
            for (&n, &w) in l.nodes.iter().zip(&l.shares) {
                let fi = &mut self.nodes.force[n as usize];
                for k in 0..3 {
                    fi[k] += w * f[k];
                }
            }
        }
    }

    /// Phase 3: linear springs and dampers `F = k·P·Δu + c·P·Δv` (P: projector on the direction);
    /// one-sided stops `F = −(k·δ + c·(v_a − v_b)·n)·n` while engaged (δ > 0).
    fn calc_discrete_elements(&mut self) {
        for d in &mut self.discretes {
            let (a, b) = (d.a as usize, d.b);
            let ua = [
                self.nodes.pos[a][0] - d.ref_a[0],
                self.nodes.pos[a][1] - d.ref_a[1],
                self.nodes.pos[a][2] - d.ref_a[2],
            ];
            let (ub, vb) = if b == GROUND {
                ([0.0; 3], [0.0; 3])
            } else {
                let bi = b as usize;
                (
                    [
                        self.nodes.pos[bi][0] - d.ref_b[0],
                        self.nodes.pos[bi][1] - d.ref_b[1],
                        self.nodes.pos[bi][2] - d.ref_b[2],
                    ],
                    self.nodes.vel[bi],
                )
            };
            let va = self.nodes.vel[a];
            let du = [ub[0] - ua[0], ub[1] - ua[1], ub[2] - ua[2]];
            let dv = [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]];
            let f = match (d.stop_travel, d.dir) {
                // One-sided: δ = (u_a − u_b)·n − travel; engaged, F_a = −(k·δ + c·(v_a − v_b)·n)·n.
                (Some(travel), Some(n)) => {
                    let penetration = -dot(du, n) - travel;
                    if penetration > 0.0 {
                        scale(n, -(d.k * penetration - d.c * dot(dv, n)))
                    } else {
                        [0.0; 3]
                    }
                }
                (_, dir) => {
                    let f = [
                        d.k * du[0] + d.c * dv[0],
                        d.k * du[1] + d.c * dv[1],
                        d.k * du[2] + d.c * dv[2],
                    ];
                    match dir {
                        Some(n) => scale(n, dot(f, n)),
                        None => f,
                    }
                }
            };
            d.force = f;
            for k in 0..3 {
                self.nodes.force[a][k] += f[k];
            }
            if b != GROUND {
                for k in 0..3 {
                    self.nodes.force[b as usize][k] -= f[k];
                }
            }
        }
    }

    fn calc_contact_forces(&mut self) -> Result<(), StructureError> {
        let (dt, t) = (self.clock.dt, self.clock.time);
        let (pos, vel) = (&self.nodes.pos, &self.nodes.vel);
        // Search and law of every contact (each reads the motion and writes its own state: in
        // parallel on the pool), then the forces in the contacts' order, so the result does not
        // depend on the thread count.
        match &self.exec.pool {
            Some(pool) if self.contacts.len() > 1 => pool.install(|| {
                self.contacts
                    .par_iter_mut()
                    .try_for_each(|c| c.evaluate(pos, vel, dt, t))
            })?,
            _ => {
                for c in &mut self.contacts {
                    c.evaluate(pos, vel, dt, t)?;
                }
            }
        }
        let mut nodes = ContactNodes {
            pos,
            vel,
            force: &mut self.nodes.force,
        };
        for c in &mut self.contacts {
            c.apply(&mut nodes, dt, t)?;
        }
        Ok(())
    }

    /// Phase 3b: the tied slaves' forces to their master nodes, `f_a += N_a f_s`
    /// (book: theory/fe.md#tied-contact).
    fn distribute_tied_forces(&mut self) {
        for t in &self.ties {
            t.distribute_forces(&mut self.nodes.force);
        }
    }

    /// Phase 5b: the tied slaves move with their masters, `v_s = Σ N_a v_a`,
    /// `x_s = Σ N_a x_a + d_s` (book: theory/fe.md#tied-contact).
    fn move_tied_nodes(&mut self) {
        for t in &self.ties {
            t.move_slaves(
                &mut self.nodes.pos,
                &mut self.nodes.vel,
                &mut self.nodes.vel_old,
            );
        }
    }

    /// Phase 4: Andersson (2022) Eqs. 9–10 (book: theory/fe.md#central-difference) for the nodes of deformable parts.
    fn calc_velocity_and_position_for_nodes(&mut self) {
        let dt = self.clock.dt;
        let g = self.params.gravity_m_s2;
        for (pi, p) in self.topo.parts.iter().enumerate() {
            if p.rigid.is_some() {
                continue;
            }
            let r = p.nodes.clone();
            let alpha = p.damping_per_s;
            let pos = &mut self.nodes.pos[r.clone()];
            let vel = &mut self.nodes.vel[r.clone()];
            let vo = &mut self.nodes.vel_old[r.clone()];
            let f = &mut self.nodes.force[r.clone()];
            let re = &mut self.nodes.reaction[r.clone()];
            let m = &self.nodes.mass[r.clone()];
            let mk = &self.nodes.fixed_mask[r.clone()];
            let s = match &self.exec.pool {
                Some(pool) if r.len() > NODE_CHUNK => pool.install(|| {
                    pos.par_chunks_mut(NODE_CHUNK)
                        .zip(vel.par_chunks_mut(NODE_CHUNK))
                        .zip(vo.par_chunks_mut(NODE_CHUNK))
                        .zip(f.par_chunks_mut(NODE_CHUNK))
                        .zip(re.par_chunks_mut(NODE_CHUNK))
                        .zip(m.par_chunks(NODE_CHUNK))
                        .zip(mk.par_chunks(NODE_CHUNK))
                        .map(|((((((p, v), o), f), re), m), k)| {
                            integrate_node_chunk(p, v, o, f, re, m, k, alpha, g, dt)
                        })
                        .reduce(NodeSums::default, |a, b| a + b)
                }),
                _ => integrate_node_chunk(pos, vel, vo, f, re, m, mk, alpha, g, dt),
            };
            self.energy.ke_part[pi] = s.kinetic;
            self.energy.damp_part[pi] += s.damping;
            self.energy.gravity_work += s.gravity;
            self.energy.abs_work += s.gravity.abs();
        }
    }

    /// Phase 5: prescribed velocities (constraints, `add_prescribed_velocity`, the coupling's
    /// node-set velocities) replace the integrated ones; the reaction does work `R·v̄·Δt` with
    /// `R = m (v_prescribed − v_free)/Δt`.
    fn apply_prescribed_velocities(&mut self) {
        let dt = self.clock.dt;
        for pr in &self.loads.prescribed {
            let i = pr.node as usize;
            let s = self.loads.functions[pr.scale].at(self.clock.time + 0.5 * dt);
            let m = self.nodes.mass[i];
            let p = self.topo.node_part[i] as usize;
            for k in 0..3 {
                if pr.dofs & (1 << k) == 0 {
                    continue;
                }
                let vf = self.nodes.vel[i][k];
                let vp = pr.velocity[k] * s;
                let vo = self.nodes.vel_old[i][k];
                self.nodes.pos[i][k] += (vp - vf) * dt;
                self.nodes.vel[i][k] = vp;
                self.nodes.reaction[i][k] = m * (vp - vf) / dt;
                let (af, ap) = (0.5 * (vo + vf), 0.5 * (vo + vp));
                self.energy.ke_part[p] += 0.5 * m * (ap * ap - af * af);
                let w = m * (vp - vf) / dt * ap * dt;
                self.energy.reaction_work += w;
                self.energy.abs_work += w.abs();
            }
        }
        // The coupling's node-set velocities, the same way; their reaction is kept per set.
        for cv in &mut self.loads.coupled_velocities {
            let mut r = [0.0; 3];
            for &n in &cv.nodes {
                let i = n as usize;
                let m = self.nodes.mass[i];
                let p = self.topo.node_part[i] as usize;
                for k in 0..3 {
                    if cv.dofs & (1 << k) == 0 {
                        continue;
                    }
                    let vf = self.nodes.vel[i][k];
                    let vp = cv.velocity_m_s[k];
                    let vo = self.nodes.vel_old[i][k];
                    self.nodes.pos[i][k] += (vp - vf) * dt;
                    self.nodes.vel[i][k] = vp;
                    self.nodes.reaction[i][k] = m * (vp - vf) / dt;
                    let (af, ap) = (0.5 * (vo + vf), 0.5 * (vo + vp));
                    self.energy.ke_part[p] += 0.5 * m * (ap * ap - af * af);
                    let rk = m * (vp - vf) / dt;
                    r[k] += rk;
                    let w = rk * ap * dt;
                    cv.work_j += w;
                    self.energy.abs_work += w.abs();
                }
            }
            cv.reaction_n = r;
            for k in 0..3 {
                cv.impulse_n_s[k] += r[k] * dt;
            }
        }
    }

    fn update_rigid_bodies(&mut self) {
        let g = self.params.gravity_m_s2;
        for b in &mut self.rigid {
            let w = b.step(
                &mut self.nodes.pos,
                &mut self.nodes.vel,
                &mut self.nodes.vel_old,
                &mut self.nodes.force,
                g,
                self.clock.dt,
            );
            self.energy.gravity_work += w;
            self.energy.abs_work += w.abs();
            self.energy.ke_part[b.part] = b.kinetic_energy_j();
        }
    }

    /// Phase 6: work of loads, contacts and discrete elements with step-average velocities.
    fn accumulate_work(&mut self) {
        let dt = self.clock.dt;
        let (vel, vo) = (&self.nodes.vel, &self.nodes.vel_old);
        for l in &mut self.loads.pressure {
            let w = l.load.accumulate_work(vel, vo, dt);
            self.energy.abs_work += w.abs();
        }
        for l in &mut self.loads.coupled_pressures {
            let w = l.load.accumulate_work(vel, vo, dt);
            self.energy.abs_work += w.abs();
        }
        for c in &mut self.loads.cavities {
            let w = match (&c.split, &c.axial) {
                // Segments that cannot move do no work; a body translating along the axis
                // moves its segments at its velocity, the same at all its nodes.
                (Some(_), Some(axial)) => {
                    let mut w = 0.0;
                    for &j in &axial.clipped {
                        w += c.load.work_of(j as usize, vel, vo, dt);
                    }
                    for a in &axial.bodies {
                        let b = &self.rigid[a.body];
                        match a.shift(b, c.dir) {
                            Some(_) => {
                                let n = self.rigid[a.body].nodes.start;
                                let v = scale(add(vel[n], vo[n]), 0.5);
                                w += dot(a.load_n, v) * dt;
                            }
                            None => {
                                for &j in &a.segments {
                                    w += c.load.work_of(j as usize, vel, vo, dt);
                                }
                            }
                        }
                    }
                    c.load.work_j += w;
                    w
                }
                _ => c.load.accumulate_work(vel, vo, dt),
            };
            self.energy.abs_work += w.abs();
        }
        for l in &mut self.loads.node_forces {
            let mut w = 0.0;
            for (&n, &share) in l.nodes.iter().zip(&l.shares) {
                let v = add(vel[n as usize], vo[n as usize]);
                w += 0.5 * share * dot(l.current, v) * dt;
            }
            l.work_j += w;
            self.energy.abs_work += w.abs();
        }
        for l in &mut self.loads.coupled_forces {
            let mut w = 0.0;
            for (&n, &share) in l.nodes.iter().zip(&l.shares) {
                let v = add(vel[n as usize], vo[n as usize]);
                w += 0.5 * share * dot(l.total_n, v) * dt;
            }
            l.work_j += w;
            self.energy.abs_work += w.abs();
        }
        for c in &mut self.contacts {
            c.accumulate_energy(vel, vo, dt);
        }
        for d in &self.discretes {
            let va = scale(add(vel[d.a as usize], vo[d.a as usize]), 0.5);
            let vb = if d.b == GROUND {
                [0.0; 3]
            } else {
                scale(add(vel[d.b as usize], vo[d.b as usize]), 0.5)
            };
            self.energy.discrete_energy +=
                dot(d.force, [vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]]) * dt;
        }
    }

    fn check_energy(&self) -> Result<(), StructureError> {
        let ke: f64 = self.energy.ke_part.iter().sum();
        let reference = self.energy.initial_energy + self.energy.abs_work;
        if !ke.is_finite() || ke > self.params.blow_up_factor * reference.max(1e-30) + 1e-9 {
            let part = self
                .energy
                .ke_part
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.partial_cmp(b.1).unwrap_or(std::cmp::Ordering::Equal))
                .map(|(i, _)| self.topo.parts[i].name.clone())
                .unwrap_or_default();
            let element = (0..self.elements.state.len())
                .max_by(|&a, &b| {
                    von_mises(&self.elements.state[a].stress)
                        .partial_cmp(&von_mises(&self.elements.state[b].stress))
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .unwrap_or(0);
            let ep =
                &self.topo.parts[self.topo.elem_part.get(element).copied().unwrap_or(0) as usize];
            return Err(StructureError::EnergyBlowUp {
                part_element: element.saturating_sub(ep.elements.start),
                element_part: ep.name.clone(),
                time_s: self.clock.time,
                kinetic_j: ke,
                reference_j: reference,
                part,
                element,
            });
        }
        Ok(())
    }
}
