//! The per-step coupling interface: what a coupler (the network scheduler, an FMU, another
//! process) sets before it advances the structure and reads back after.
//!
//! A network step of `Δt_n` with the structure as a Q-type participant, in `k` structure steps:
//!
//! ```no_run
//! # use percussim_core::structure::{Structure, CavityId, ForceSetId, VelocitySetId};
//! # fn exchange(s: &mut Structure, cav: CavityId, rod: ForceSetId, tool: VelocitySetId,
//! #             p: f64, f: [f64; 3], v: [f64; 3], k: usize, dt_n: f64)
//! #             -> Result<(), percussim_core::structure::StructureError> {
//! s.begin_exchange(); //                              volumes and impulses start here
//! s.set_cavity_pressure(cav, p); //                    p = c + Zc·q from the network
//! s.set_node_set_force(rod, f); //                     applied every step until changed
//! s.set_node_set_velocity(tool, v); //                 prescribed every step until changed
//! for _ in 0..k {
//!     s.step()?;
//! }
//! let q = -s.volume_change_since_exchange_m3(cav) / dt_n; // flow into the network's volume
//! let r = s.reaction_impulse_since_exchange_n_s(tool); //     r / dt_n: step-mean reaction
//! # let _ = (q, r); Ok(()) }
//! ```
//!
//! Handles ([`CavityId`], [`ForceSetId`], [`VelocitySetId`]) are resolved once, by name, at setup
//! (with an error naming the known entries); the per-step calls take handles and do no lookup
//! and no allocation. A handle belongs to the structure that issued it.

use super::cavity_volume::{clipped_quad_volume, AxialProfile};
use super::error::StructureError;
use super::mesh::{add, dot, norm, quad_area_vector, scale};
use super::model::DofMask;
use super::solver::Structure;
use super::state::{
    perp_part, AxialBody, AxialSplit, Cavity, CoupledForce, CoupledPressure, CoupledVelocity,
    SegmentLoad,
};

/// Handle of a cavity ([`Structure::cavity_id`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CavityId(usize);

/// Handle of a node set whose total force a coupler sets ([`Structure::add_node_set_force`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ForceSetId(usize);

/// Handle of a segment set whose pressure a coupler sets ([`Structure::add_segment_set_pressure`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PressureSetId(usize);

/// Handle of a node set whose velocity a coupler prescribes
/// ([`Structure::add_node_set_velocity`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VelocitySetId(usize);

impl CavityId {
    /// Position in [`Structure::cavities`].
    pub fn index(self) -> usize {
        self.0
    }
}

impl Structure {
    // ------------------------------------------------------------------ cavities

    /// The cavity called `name`; an unknown name is an error listing the cavities.
    pub fn cavity_id(&self, name: &str) -> Result<CavityId, StructureError> {
        self.loads
            .cavities
            .iter()
            .position(|c| c.name == name)
            .map(CavityId)
            .ok_or_else(|| {
                StructureError::unknown(
                    "cavity",
                    name,
                    self.loads.cavities.iter().map(|c| c.name.as_str()),
                )
            })
    }
    /// Cavities.
    pub fn cavities(&self) -> &[Cavity] {
        &self.loads.cavities
    }
    /// Sets the pressure of a cavity [Pa] for the next steps (the fluid side calls this).
    pub fn set_cavity_pressure(&mut self, cavity: CavityId, pressure_pa: f64) {
        self.loads.cavities[cavity.0].pressure_pa = pressure_pa;
    }
    /// Moves the axial interval of a cavity [m] (e.g. to follow a moving liner).
    pub fn set_cavity_interval(&mut self, cavity: CavityId, interval_m: [f64; 2]) {
        let c = &mut self.loads.cavities[cavity.0];
        c.interval_m = interval_m;
        c.split = None;
        c.axial = None;
        c.end_volume = None;
    }
    /// Volume change rate of a cavity caused by its loaded segments [m³/s]:
    /// `Σ v·n·A` over the segments inside the interval, with `n` the cavity's outward normal (into
    /// the solid) and `v` the segment's mean node velocity at the last half step. Positive when the
    /// cavity grows; the fluid side takes `q = −dV/dt` as the flow the structure pushes into it.
    pub fn cavity_volume_rate_m3_s(&self, cavity: CavityId) -> f64 {
        let c = &self.loads.cavities[cavity.0];
        let rate_of = |j: usize| {
            if !c.inside[j] {
                return 0.0;
            }
            let s = &c.load.segments[j];
            let a = quad_area_vector(s.map(|n| self.nodes.pos[n as usize]));
            let mut v = [0.0; 3];
            for &n in s {
                v = add(v, self.nodes.vel[n as usize]);
            }
            // Segment normal a points out of the solid, i.e. into the cavity: n_cavity = −a/|a|.
            -0.25 * dot(v, a)
        };
        match (&c.split, &c.axial) {
            // Segments that cannot move add nothing; a body translating along the axis moves
            // its loaded segments at its own velocity.
            (Some(_), Some(axial)) => {
                let mut rate: f64 = axial.clipped.iter().map(|&j| rate_of(j as usize)).sum();
                for a in &axial.bodies {
                    let b = &self.rigid[a.body];
                    match a.shift(b, c.dir) {
                        Some(_) => {
                            let v = [b.velocity_m_s.x, b.velocity_m_s.y, b.velocity_m_s.z];
                            rate -= dot(v, a.loaded_area(&c.inside));
                        }
                        None => {
                            rate += a.segments.iter().map(|&j| rate_of(j as usize)).sum::<f64>()
                        }
                    }
                }
                rate
            }
            (Some((moving, _)), None) => moving.iter().map(|&j| rate_of(j as usize)).sum(),
            (None, _) => (0..c.load.segments.len()).map(rate_of).sum(),
        }
    }
    /// Work done on the structure by a cavity's pressure since assembly [J]: `Σ F·v̄·Δt` of its
    /// segment forces, the work the coupling's energy audit compares with the network's.
    pub fn cavity_load_work_j(&self, cavity: CavityId) -> f64 {
        self.loads.cavities[cavity.0].load.work_j
    }
    /// Area of the cavity's segments whose centroid lies inside its interval in the current
    /// configuration [m²] (the area the cavity rule loads in the next step). A coupling refuses
    /// a cavity with none at the start.
    pub fn cavity_area_inside_m2(&self, cavity: CavityId) -> f64 {
        let c = &self.loads.cavities[cavity.0];
        let mut area = 0.0;
        for s in &c.load.segments {
            let p = s.map(|n| self.nodes.pos[n as usize]);
            let cen = scale(add(add(p[0], p[1]), add(p[2], p[3])), 0.25);
            let sax = dot(
                [
                    cen[0] - c.origin[0],
                    cen[1] - c.origin[1],
                    cen[2] - c.origin[2],
                ],
                c.dir,
            );
            if sax >= c.interval_m[0] && sax <= c.interval_m[1] {
                area += norm(quad_area_vector(p));
            }
        }
        area
    }
    /// Loaded (inside) area of a cavity [m²].
    pub fn cavity_loaded_area_m2(&self, cavity: CavityId) -> f64 {
        let c = &self.loads.cavities[cavity.0];
        c.load
            .segments
            .iter()
            .zip(&c.inside)
            .filter(|(_, i)| **i)
            .map(|(s, _)| norm(quad_area_vector(s.map(|n| self.nodes.pos[n as usize]))))
            .sum()
    }

    /// Enclosed volume of a cavity in the current configuration [m³].
    ///
    /// `V = ∫ ½ x⊥·n dA` over the cavity's segments clipped exactly to its axial interval, with
    /// `x⊥` the position relative to the cavity axis and `n` the cavity's outward normal (into the
    /// solid). The field `x⊥/2` has divergence 1 and no flux through planes perpendicular to the
    /// axis, so when the segments and the two interval planes bound a region, `V` is its volume
    /// (exact for the polyhedron of the segments split into triangles): a bore of radius `r`
    /// spanning the interval of length `L` gives `π r² L` (its inscribed polygon's area times
    /// `L` on a mesh), and a piston face moving by `dx` into the interval changes `V` by `−A·dx`.
    /// A segment set that does not close the region gives the signed volume between its walls and
    /// the axis: walls facing away from the axis (a bore) add, walls facing it (a rod) subtract,
    /// faces perpendicular to the axis add nothing.
    ///
    /// Unlike the pressure load (the cavity rule: whole segments whose centroid lies inside the
    /// interval), the volume clips segments at the interval's ends, so it changes continuously as
    /// walls slide through them.
    pub fn cavity_volume_m3(&self, cavity: CavityId) -> f64 {
        self.cavity_volume_of(&self.loads.cavities[cavity.0])
    }

    fn cavity_volume_of(&self, c: &Cavity) -> f64 {
        let volume = |j: u32| {
            let p = c.load.segments[j as usize].map(|n| self.nodes.pos[n as usize]);
            clipped_quad_volume(p, c.origin, c.dir, c.interval_m)
        };
        match (&c.split, &c.axial) {
            // The segments that cannot move keep their share; those on a body translating
            // along the axis take theirs from the body's profile.
            (Some((_, fixed_volume)), Some(axial)) => {
                let mut v = *fixed_volume;
                for &j in &axial.clipped {
                    v += volume(j);
                }
                for a in &axial.bodies {
                    match a.shift(&self.rigid[a.body], c.dir) {
                        Some(shift) => v += a.profile.within(c.interval_m, shift),
                        // The body has turned or left its line: clip its segments.
                        None => {
                            for &j in &a.segments {
                                v += volume(j);
                            }
                        }
                    }
                }
                v
            }
            (Some((moving, fixed_volume)), None) => {
                let mut v = *fixed_volume;
                for &j in moving {
                    v += volume(j);
                }
                v
            }
            (None, _) => (0..c.load.segments.len() as u32).map(volume).sum(),
        }
    }

    /// The rigid body that carries every node of segment `s` if it can only translate along
    /// `dir` (no rotation, no translation across the axis).
    fn axial_body_of(&self, s: &[u32; 4], dir: [f64; 3]) -> Option<usize> {
        let part = self.topo.node_part[s[0] as usize];
        if s.iter().any(|&n| self.topo.node_part[n as usize] != part) {
            return None;
        }
        let r = self.topo.parts[part as usize].rigid?;
        self.rigid[r].translates_along_only(dir).then_some(r)
    }

    /// The axial split of a cavity's moving segments (see [`AxialSplit`]).
    fn axial_split(&self, c: &Cavity, moving: &[u32]) -> AxialSplit {
        let mut clipped = Vec::new();
        let mut groups: Vec<(usize, Vec<u32>)> = Vec::new();
        for &j in moving {
            match self.axial_body_of(&c.load.segments[j as usize], c.dir) {
                Some(r) => match groups.iter_mut().find(|(b, _)| *b == r) {
                    Some((_, segs)) => segs.push(j),
                    None => groups.push((r, vec![j])),
                },
                None => clipped.push(j),
            }
        }
        let bodies = groups
            .into_iter()
            .map(|(r, segments)| {
                let b = &self.rigid[r];
                let rot = *b.rotation.matrix();
                let com_perp_m = perp_part([b.com_m.x, b.com_m.y, b.com_m.z], c.dir);
                // The segments at zero shift: nodes at com_perp + R·X.
                let quads: Vec<[[f64; 3]; 4]> = segments
                    .iter()
                    .map(|&j| {
                        c.load.segments[j as usize].map(|n| {
                            let d = rot * b.body_coords[n as usize - b.nodes.start];
                            [
                                com_perp_m[0] + d.x,
                                com_perp_m[1] + d.y,
                                com_perp_m[2] + d.z,
                            ]
                        })
                    })
                    .collect();
                // The cavity rule's centroid, as the load phase takes it from the nodes.
                let centroid_s = quads
                    .iter()
                    .map(|p| {
                        let cen = add(add(add(p[0], p[1]), p[2]), p[3]);
                        dot(
                            [
                                0.25 * cen[0] - c.origin[0],
                                0.25 * cen[1] - c.origin[1],
                                0.25 * cen[2] - c.origin[2],
                            ],
                            c.dir,
                        )
                    })
                    .collect();
                let mut a = AxialBody {
                    body: r,
                    rotation: rot,
                    com_perp_m,
                    profile: AxialProfile::new(&quads, c.origin, c.dir),
                    centroid_s,
                    area: quads.iter().map(|p| quad_area_vector(*p)).collect(),
                    load_n: [0.0; 3],
                    segments,
                    by_centroid: Vec::new(),
                    sorted_s: Vec::new(),
                    loaded: Default::default(),
                };
                a.sort_by_centroid();
                a
            })
            .collect();
        AxialSplit { clipped, bodies }
    }

    /// Builds the axial split of every cavity that has its static split but not that.
    pub(crate) fn build_axial_splits(&mut self) {
        for i in 0..self.loads.cavities.len() {
            let c = &self.loads.cavities[i];
            if c.axial.is_some() {
                continue;
            }
            let Some((moving, _)) = &c.split else {
                continue;
            };
            let axial = self.axial_split(c, moving);
            self.loads.cavities[i].axial = Some(axial);
        }
    }

    /// True when node `n` cannot move: on a fixed rigid part, or fixed in x, y and z.
    fn node_is_static(&self, n: u32) -> bool {
        let i = n as usize;
        if self.nodes.fixed_mask[i] & 0b111 == 0b111 {
            return true;
        }
        let part = &self.topo.parts[self.topo.node_part[i] as usize];
        part.rigid.is_some_and(|r| self.rigid[r].fixed)
    }

    /// Builds every cavity's split into moving segments and the constant volume of the rest.
    fn split_cavities(&mut self) {
        for i in 0..self.loads.cavities.len() {
            if self.loads.cavities[i].split.is_some() {
                continue;
            }
            let c = &self.loads.cavities[i];
            let mut moving = Vec::new();
            let mut fixed_volume = 0.0;
            for (j, s) in c.load.segments.iter().enumerate() {
                if s.iter().all(|&n| self.node_is_static(n)) {
                    let p = s.map(|n| self.nodes.pos[n as usize]);
                    fixed_volume += clipped_quad_volume(p, c.origin, c.dir, c.interval_m);
                } else {
                    moving.push(j as u32);
                }
            }
            self.loads.cavities[i].split = Some((moving, fixed_volume));
        }
        self.build_axial_splits();
    }

    /// Starts a coupling exchange: remembers every cavity's volume and zeroes the reaction
    /// impulses of the prescribed node sets. [`Structure::volume_change_since_exchange_m3`] and
    /// [`Structure::reaction_impulse_since_exchange_n_s`] then accumulate over the steps that
    /// follow. No allocation after the first call (which sorts out the segments that cannot
    /// move, so that later volumes sum only the others).
    pub fn begin_exchange(&mut self) {
        self.split_cavities();
        let steps = self.clock.steps;
        for i in 0..self.loads.cavities.len() {
            let c = &self.loads.cavities[i];
            let v = match c.end_volume {
                Some((at, v)) if at == steps => v,
                _ => self.cavity_volume_of(c),
            };
            self.loads.cavities[i].exchange_volume_m3 = v;
        }
        for cv in &mut self.loads.coupled_velocities {
            cv.impulse_n_s = [0.0; 3];
        }
    }

    /// The cavity's volume remembered by the last [`Structure::begin_exchange`] [m³].
    pub fn cavity_exchange_volume_m3(&self, cavity: CavityId) -> f64 {
        self.loads.cavities[cavity.0].exchange_volume_m3
    }

    /// Change of [`Structure::cavity_volume_m3`] since the last [`Structure::begin_exchange`]
    /// (or since assembly) [m³]: positive when the cavity grew. Over a network step `Δt_n` the
    /// step-averaged flow the structure pushes into the fluid volume is `q = −ΔV/Δt_n`.
    pub fn volume_change_since_exchange_m3(&self, cavity: CavityId) -> f64 {
        let c = &self.loads.cavities[cavity.0];
        self.cavity_volume_of(c) - c.exchange_volume_m3
    }

    /// [`Structure::volume_change_since_exchange_m3`] at the end of an exchange, remembering the
    /// volume so that the next [`Structure::begin_exchange`] need not compute it again (when no
    /// step is taken in between).
    pub fn end_exchange_volume_change_m3(&mut self, cavity: CavityId) -> f64 {
        let c = &self.loads.cavities[cavity.0];
        let v = self.cavity_volume_of(c);
        let dv = v - c.exchange_volume_m3;
        self.loads.cavities[cavity.0].end_volume = Some((self.clock.steps, v));
        dv
    }

    // ------------------------------------------------------------------ node-set forces

    /// Makes the total force on node set `set` settable by [`Structure::set_node_set_force`]
    /// (zero until set). Setup-time call (it allocates). Errors: an unknown set (naming the
    /// known ones), a set already coupled for force.
    pub fn add_node_set_force(&mut self, set: &str) -> Result<ForceSetId, StructureError> {
        let nodes = self.topo.node_set(set)?.clone();
        if self.loads.coupled_forces.iter().any(|f| f.name == set) {
            return Err(StructureError::invalid(
                format!("coupled force on '{set}'"),
                "the set already has a coupled force",
            ));
        }
        self.loads.coupled_forces.push(CoupledForce {
            name: set.to_string(),
            shares: self.topo.shares(&nodes),
            nodes,
            total_n: [0.0; 3],
            work_j: 0.0,
        });
        Ok(ForceSetId(self.loads.coupled_forces.len() - 1))
    }

    /// Sets the total force on a coupled node set [N], spread evenly over its nodes and applied
    /// in every step from the next one on until changed. Its work enters the energy balance as
    /// external work. In a half model it is the whole machine's force: the half takes half
    /// ([`Structure::mirror_count`]; plane nodes count half).
    pub fn set_node_set_force(&mut self, set: ForceSetId, force_n: [f64; 3]) {
        self.loads.coupled_forces[set.0].total_n = force_n;
    }

    /// Work done on the structure by a coupled node-set force since it was added [J].
    pub fn node_set_force_work_j(&self, set: ForceSetId) -> f64 {
        self.loads.coupled_forces[set.0].work_j
    }

    /// The total force last set on a coupled node set [N].
    pub fn node_set_force(&self, set: ForceSetId) -> [f64; 3] {
        self.loads.coupled_forces[set.0].total_n
    }

    // ------------------------------------------------------------------ segment-set pressures

    /// Makes the pressure on segment set `set` settable by [`Structure::set_segment_set_pressure`]
    /// (zero until set): a pressure load whose value comes from outside, as the oil in a housing
    /// channel around a liner. Unlike a cavity it loads every segment of the set and hands no
    /// volume back. Setup-time call (it allocates). Errors: an unknown set (naming the known
    /// ones), a set already coupled for pressure.
    pub fn add_segment_set_pressure(&mut self, set: &str) -> Result<PressureSetId, StructureError> {
        let segments = self.topo.segment_set(set)?.clone();
        if self.loads.coupled_pressures.iter().any(|p| p.name == set) {
            return Err(StructureError::invalid(
                format!("coupled pressure on '{set}'"),
                "the set already has a coupled pressure",
            ));
        }
        self.loads.coupled_pressures.push(CoupledPressure {
            name: set.to_string(),
            load: SegmentLoad::new(segments),
            pressure_pa: 0.0,
        });
        Ok(PressureSetId(self.loads.coupled_pressures.len() - 1))
    }

    /// Sets the pressure on a coupled segment set [Pa], applied as `F = −p·A` on each segment
    /// (a quarter to each node) in every step from the next one on until changed. Its work
    /// enters the energy balance as external work.
    pub fn set_segment_set_pressure(&mut self, set: PressureSetId, pressure_pa: f64) {
        self.loads.coupled_pressures[set.0].pressure_pa = pressure_pa;
    }

    /// The pressure last set on a coupled segment set [Pa].
    pub fn segment_set_pressure(&self, set: PressureSetId) -> f64 {
        self.loads.coupled_pressures[set.0].pressure_pa
    }

    /// Work done on the structure by a coupled segment-set pressure since it was added [J].
    pub fn segment_set_pressure_work_j(&self, set: PressureSetId) -> f64 {
        self.loads.coupled_pressures[set.0].load.work_j
    }

    // ------------------------------------------------------------------ node-set velocities

    /// Makes the velocity of node set `set` in `dofs` prescribable by
    /// [`Structure::set_node_set_velocity`]; the prescribed velocity is zero until set.
    /// Setup-time call (it allocates). Errors: an unknown set, no degree of freedom, nodes of a
    /// rigid part, or a degree of freedom already fixed or prescribed on one of its nodes.
    ///
    /// Contacts assembled before this call keep their stability caps: as for
    /// [`Structure::add_prescribed_velocity`], a driven node is not treated as infinitely heavy.
    pub fn add_node_set_velocity(
        &mut self,
        set: &str,
        dofs: DofMask,
    ) -> Result<VelocitySetId, StructureError> {
        let what = || format!("coupled velocity on '{set}'");
        let nodes = self.topo.node_set(set)?.clone();
        if dofs & 0b111 == 0 || dofs & !0b111 != 0 {
            return Err(StructureError::invalid(
                what(),
                "dofs must name x, y and/or z",
            ));
        }
        let mut held = vec![0u8; self.nodes.pos.len()];
        for p in &self.loads.prescribed {
            held[p.node as usize] |= p.dofs;
        }
        for cv in &self.loads.coupled_velocities {
            for &n in &cv.nodes {
                held[n as usize] |= cv.dofs;
            }
        }
        for &n in &nodes {
            if self.topo.is_rigid_node(n) {
                return Err(super::build::rigid_constraint_error(set));
            }
            if self.nodes.fixed_mask[n as usize] & super::state::TIED != 0 {
                return Err(StructureError::invalid(
                    what(),
                    format!(
                        "{} is a tied slave node, which moves with its master segment",
                        self.topo.node_label(n)
                    ),
                ));
            }
            let taken = (held[n as usize] | self.nodes.fixed_mask[n as usize]) & dofs;
            if taken != 0 {
                return Err(StructureError::invalid(
                    what(),
                    format!(
                        "{} already has a fixed or prescribed degree of freedom there",
                        self.topo.node_label(n)
                    ),
                ));
            }
        }
        self.loads.coupled_velocities.push(CoupledVelocity {
            nodes,
            dofs,
            velocity_m_s: [0.0; 3],
            reaction_n: [0.0; 3],
            impulse_n_s: [0.0; 3],
            work_j: 0.0,
        });
        Ok(VelocitySetId(self.loads.coupled_velocities.len() - 1))
    }

    /// Sets the velocity prescribed on a coupled node set [m/s] (components outside its degrees
    /// of freedom are ignored), imposed at the end of every step from the next one on until
    /// changed: the step's integrated velocity is replaced by it and the position corrected.
    pub fn set_node_set_velocity(&mut self, set: VelocitySetId, velocity_m_s: [f64; 3]) {
        self.loads.coupled_velocities[set.0].velocity_m_s = velocity_m_s;
    }

    /// The force that held the prescribed velocity of a coupled node set in the last step [N]:
    /// `R = Σ m (v_prescribed − v_free)/Δt` over its nodes, per prescribed degree of freedom
    /// (zero in the others), with `v_free` the velocity the step would have given. It is the
    /// external force the set needs beyond every other force on it (internal, contact, load):
    /// `R = M·a − F_other`, so a set held still reads minus the force the structure exerts on
    /// it. For parts with mass damping `α`, the damping's share `(1 + αΔt/2)` is not included.
    pub fn node_set_reaction_force(&self, set: VelocitySetId) -> [f64; 3] {
        self.loads.coupled_velocities[set.0].reaction_n
    }

    /// Impulse `Σ R·Δt` of the reaction of a coupled node set since the last
    /// [`Structure::begin_exchange`] [N·s]; divided by the exchange's duration it is the
    /// step-averaged reaction force.
    pub fn reaction_impulse_since_exchange_n_s(&self, set: VelocitySetId) -> [f64; 3] {
        self.loads.coupled_velocities[set.0].impulse_n_s
    }
}
