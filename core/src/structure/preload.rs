//! The static preload: the linear static equilibrium `K·u = f` of the structure under its loads
//! at t = 0, solved with `faer`'s sparse Cholesky factorisation and installed as the initial state
//! of the explicit run (displaced nodes, element stresses, hourglass state, spring forces).
//!
//! This is what LS-DYNA's dynamic relaxation gives the seed's first model (pre-stress by the feed
//! force), found in one solve instead of thousands of damped explicit steps. The stiffness is the
//! tangent of the explicit element itself, so the installed state is an equilibrium of the
//! explicit run (book: structure.md#static-preload):
//!
//! - the uniform-strain hexahedron (FB 1981, Eqs. 15 and 20): with `b_a = ∂V/∂x_a`,
//!   `K_ab,ij = (λ·b_ai·b_bj + μ·b_aj·b_bi + μ·δ_ij·b_a·b_b)/V`;
//! - the FB stiffness hourglass control (FB 1981, Eqs. 57–64): `K_ab = k_h·Σ_α γ_αa·γ_αb·I`,
//!   `k_h = QH·(λ+2μ)·(b·b)/(3V)`, the same coefficient the explicit kernel uses. With the viscous
//!   form the explicit run has no hourglass stiffness; the solve still uses `k_h` (else hourglass
//!   modes are free and `K` is singular), and the explicit run starts with their small
//!   out-of-balance force;
//! - linear springs (`[[structure.discrete]]` type "spring"): `k·P` with `P` the projector on the
//!   direction (or `I`).
//!
//! Held in the solve: fixed and symmetry dofs, prescribed-velocity dofs (zero displacement at
//! t = 0) and every node of a rigid part. Not in the solve: contacts and one-sided stops (both
//! open at t = 0), ties (refused) and the coupling's forces (they arrive with the first exchange).
//! The loads are those the first explicit step applies: pressures `p(0)`, node forces
//! `F·scale(0)`, cavity pressures, gravity.

use faer::prelude::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;

use super::error::StructureError;
use super::solver::Structure;
use super::stable_step::ElementStiffness;
use super::state::GROUND;

/// What the preload solve found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PreloadReport {
    /// Free degrees of freedom solved for.
    pub dofs: usize,
    /// Stored entries of the lower triangle of `K`.
    pub nonzeros: usize,
    /// Total external force applied [N] (the sum of the load vector).
    pub load_n: [f64; 3],
    /// Largest nodal displacement [m].
    pub max_displacement_m: f64,
    /// The node where it occurs (as a user finds it, [`Structure::node_label`]).
    pub max_displacement_node: String,
    /// Strain + hourglass + spring energy of the preloaded state [J] (½·uᵀ·K·u with the stiffness
    /// hourglass form).
    pub stored_energy_j: f64,
    /// `‖f − K·u‖ / ‖f‖` of the solution.
    pub relative_residual: f64,
}

impl std::fmt::Display for PreloadReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [fx, fy, fz] = self.load_n;
        write!(
            f,
            "static preload: {} dofs, load ({fx:.4e}, {fy:.4e}, {fz:.4e}) N, max displacement \
             {:.4e} m at {}, stored energy {:.4e} J, residual {:.1e}",
            self.dofs,
            self.max_displacement_m,
            self.max_displacement_node,
            self.stored_energy_j,
            self.relative_residual
        )
    }
}

/// Lower-triangle triplets of `K` over the free dofs, and the dof number of each node component.
struct Assembly {
    triplets: Vec<Triplet<usize, usize, f64>>,
    /// `dof[3·node + k]`: the equation number, or `usize::MAX` where held.
    dof: Vec<usize>,
}

impl Assembly {
    /// Adds `v` at global (node a, comp i) × (node b, comp j), keeping the lower triangle.
    #[inline]
    fn add(&mut self, a: usize, i: usize, b: usize, j: usize, v: f64) {
        let (r, c) = (self.dof[3 * a + i], self.dof[3 * b + j]);
        if r == usize::MAX || c == usize::MAX || v == 0.0 {
            return;
        }
        if r >= c {
            self.triplets.push(Triplet::new(r, c, v));
        }
    }
}

impl Structure {
    /// Solves the linear static preload and installs it as the initial state (module docs).
    /// Call it once, after the build and before the first step.
    ///
    /// Errors: the structure has stepped, has ties, has no free dof, or is not held against
    /// rigid-body motion (the factorisation meets a zero pivot, or the solution does not satisfy
    /// `K·u = f`).
    pub fn apply_static_preload(&mut self) -> Result<PreloadReport, StructureError> {
        let what = "preload";
        if self.clock.steps != 0 {
            return Err(StructureError::invalid(
                what,
                "the static preload is the initial state: solve it before the first step",
            ));
        }
        if !self.ties.is_empty() {
            return Err(StructureError::invalid(
                what,
                "tied contacts are not supported by the static preload yet; remove the ties \
                 or the [structure.preload] entry",
            ));
        }
        let nn = self.topo.pos0.len();
        let f_ext = self.loads_at_start();
        for (pi, _) in &self.topo.deformable_ranges {
            let part = &self.topo.parts[*pi];
            if part.params.qh > 0.0 && !part.params.hourglass_stiffness {
                self.warnings.push(format!(
                    "static preload: part '{}' has the viscous hourglass form, which has no \
                     stiffness in hourglass modes: the solve holds them with the stiffness \
                     form's coefficient, and the explicit run starts out of balance in them \
                     (hourglass = \"stiffness\" makes the preload an exact equilibrium)",
                    part.name
                ));
            }
        }

        // Equation numbers: the free dofs of deformable parts' nodes.
        let mut held = vec![0u8; nn];
        for (n, h) in held.iter_mut().enumerate() {
            *h = if self.topo.is_rigid_node(n as u32) {
                0b111
            } else {
                self.nodes.fixed_mask[n]
            };
        }
        for p in &self.loads.prescribed {
            held[p.node as usize] |= p.dofs;
        }
        let mut dof = vec![usize::MAX; 3 * nn];
        let mut dofs = 0;
        for n in 0..nn {
            for k in 0..3 {
                if held[n] & (1 << k) == 0 {
                    dof[3 * n + k] = dofs;
                    dofs += 1;
                }
            }
        }
        if dofs == 0 {
            return Err(StructureError::invalid(what, "no free degree of freedom"));
        }
        let free = self.parts_held_by_nothing(&held);
        if !free.is_empty() {
            return Err(StructureError::invalid(
                what,
                format!(
                    "free to move as a rigid body under the preload: {} (no constrained dof and \
                     no spring to ground or to a held part in that direction; contacts and stops \
                     are open in the preload solve) — add a [[structure.constraint]] or a spring \
                     to ground",
                    free.join("; ")
                ),
            ));
        }
        let mut asm = Assembly {
            triplets: Vec::new(),
            dof,
        };

        // Elements (module docs): uniform-strain stiffness and hourglass stiffness.
        for (pi, range) in &self.topo.deformable_ranges {
            let p = self.topo.parts[*pi].params;
            for e in range.clone() {
                let conn = self.topo.conn[e];
                // The hourglass modes are held by k_h whatever the form (module docs).
                let Some(el) = ElementStiffness::new(conn, &self.topo.pos0, &p, true) else {
                    return Err(StructureError::invalid(
                        what,
                        format!(
                            "element {e} of part '{}' has a non-positive volume",
                            self.topo.parts[*pi].name
                        ),
                    ));
                };
                let (b, inv_v) = (&el.b, el.inv_v);
                for a in 0..8 {
                    for bn in 0..8 {
                        let (na, nb) = (conn[a] as usize, conn[bn] as usize);
                        let dot_ab = b[0][a] * b[0][bn] + b[1][a] * b[1][bn] + b[2][a] * b[2][bn];
                        let hg = el.hourglass.as_ref().map_or(0.0, |(k_h, g)| {
                            k_h * (0..4).map(|al| g[al][a] * g[al][bn]).sum::<f64>()
                        });
                        for i in 0..3 {
                            for j in 0..3 {
                                // K_ab,ij = (λ b_ai b_bj + μ b_aj b_bi + μ δ_ij b_a·b_b)/V.
                                let mut v =
                                    p.lambda * b[i][a] * b[j][bn] + p.mu * b[j][a] * b[i][bn];
                                if i == j {
                                    v += p.mu * dot_ab;
                                }
                                v *= inv_v;
                                if i == j {
                                    v += hg;
                                }
                                asm.add(na, i, nb, j, v);
                            }
                        }
                    }
                }
            }
        }

        // Linear springs: F_a = k·P·(u_b − u_a).
        for d in &self.discretes {
            if d.stop_travel.is_some() || d.k == 0.0 {
                continue;
            }
            let proj = |i: usize, j: usize| match d.dir {
                Some(n) => n[i] * n[j],
                None => f64::from(u8::from(i == j)),
            };
            let a = d.a as usize;
            for i in 0..3 {
                for j in 0..3 {
                    let v = d.k * proj(i, j);
                    asm.add(a, i, a, j, v);
                    if d.b != GROUND {
                        let b = d.b as usize;
                        asm.add(b, i, b, j, v);
                        asm.add(a, i, b, j, -v);
                        asm.add(b, i, a, j, -v);
                    }
                }
            }
        }

        // Load vector over the free dofs.
        let mut rhs = faer::Col::<f64>::zeros(dofs);
        let mut load_n = [0.0; 3];
        for n in 0..nn {
            for k in 0..3 {
                let r = asm.dof[3 * n + k];
                if r != usize::MAX {
                    rhs[r] = f_ext[n][k];
                    load_n[k] += f_ext[n][k];
                }
            }
        }
        let nonzeros = asm.triplets.len();
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(dofs, dofs, &asm.triplets)
            .map_err(|e| StructureError::invalid(what, format!("assembling K: {e:?}")))?;
        let not_held = "the stiffness matrix is singular: some part can move as a rigid body \
                        under the preload (hold it with a [[structure.constraint]] or springs to \
                        ground — contacts and stops are open in the preload solve)";
        let llt = k
            .sp_cholesky(Side::Lower)
            .map_err(|e| StructureError::invalid(what, format!("{not_held} ({e:?})")))?;
        let u = llt.solve(&rhs);

        // Residual and stored energy from the lower triangle.
        let mut ku = vec![0.0; dofs];
        for t in &asm.triplets {
            ku[t.row] += t.val * u[t.col];
            if t.row != t.col {
                ku[t.col] += t.val * u[t.row];
            }
        }
        let (mut r2, mut f2) = (0.0, 0.0);
        for i in 0..dofs {
            r2 += (rhs[i] - ku[i]).powi(2);
            f2 += rhs[i] * rhs[i];
        }
        let relative_residual = if f2 > 0.0 { (r2 / f2).sqrt() } else { 0.0 };
        if !(relative_residual < 1e-6) || u.iter().any(|v| !v.is_finite()) {
            return Err(StructureError::invalid(
                what,
                format!("{not_held}; relative residual {relative_residual:.1e}"),
            ));
        }

        // Install: positions, element stresses and hourglass state, spring energy.
        let mut disp = vec![[0.0; 3]; nn];
        let (mut umax, mut nmax) = (0.0f64, 0usize);
        for (n, d) in disp.iter_mut().enumerate() {
            for k in 0..3 {
                let r = asm.dof[3 * n + k];
                if r != usize::MAX {
                    d[k] = u[r];
                }
            }
            let m = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if m > umax {
                (umax, nmax) = (m, n);
            }
            for k in 0..3 {
                self.nodes.pos[n][k] = self.topo.pos0[n][k] + d[k];
            }
        }
        let mut stored = 0.0;
        for (pi, range) in &self.topo.deformable_ranges {
            let p = self.topo.parts[*pi].params;
            for e in range.clone() {
                let conn = self.topo.conn[e];
                let Some(el) =
                    ElementStiffness::new(conn, &self.topo.pos0, &p, p.hourglass_stiffness)
                else {
                    continue; // refused above
                };
                let (b, inv_v) = (&el.b, el.inv_v);
                // ε (engineering shear) = (1/V)·Σ_a sym(u_a ⊗ b_a) (FB 1981, Eq. 15).
                let mut g = [[0.0; 3]; 3];
                for a in 0..8 {
                    let ua = disp[conn[a] as usize];
                    for i in 0..3 {
                        for j in 0..3 {
                            g[i][j] += ua[i] * b[j][a] * inv_v;
                        }
                    }
                }
                let eps = [
                    g[0][0],
                    g[1][1],
                    g[2][2],
                    g[0][1] + g[1][0],
                    g[1][2] + g[2][1],
                    g[2][0] + g[0][2],
                ];
                let tr = eps[0] + eps[1] + eps[2];
                let st = &mut self.elements.state[e];
                for k in 0..3 {
                    st.stress[k] = p.lambda * tr + 2.0 * p.mu * eps[k];
                    st.stress[k + 3] = p.mu * eps[k + 3];
                }
                st.internal_energy_j =
                    0.5 / inv_v * (0..6).map(|k| st.stress[k] * eps[k]).sum::<f64>();
                stored += st.internal_energy_j;
                // The stiffness form's state: the integrated hourglass velocities g_α = γ_α·u.
                if let Some((k_h, gam)) = &el.hourglass {
                    let hg = &mut self.elements.hourglass[e];
                    let mut sq = 0.0;
                    for al in 0..4 {
                        for k in 0..3 {
                            let q: f64 =
                                (0..8).map(|a| gam[al][a] * disp[conn[a] as usize][k]).sum();
                            hg[3 * al + k] = q;
                            sq += q * q;
                        }
                    }
                    st.hourglass_energy_j = 0.5 * k_h * sq;
                    stored += st.hourglass_energy_j;
                }
            }
        }
        let mut springs = 0.0;
        for d in &self.discretes {
            if d.stop_travel.is_some() || d.k == 0.0 {
                continue;
            }
            let ua = disp[d.a as usize];
            let ub = if d.b == GROUND {
                [0.0; 3]
            } else {
                disp[d.b as usize]
            };
            let du = [ub[0] - ua[0], ub[1] - ua[1], ub[2] - ua[2]];
            springs += 0.5
                * d.k
                * match d.dir {
                    Some(n) => (du[0] * n[0] + du[1] * n[1] + du[2] * n[2]).powi(2),
                    None => du[0] * du[0] + du[1] * du[1] + du[2] * du[2],
                };
        }
        self.energy.discrete_energy = springs;
        // The preload's energy was stored before t = 0: it is part of the initial energy.
        self.compute_kinetic_energy_now();
        self.energy.initial_energy = self.energy.ke_part.iter().sum::<f64>() + stored + springs;
        self.begin_exchange(); // cavity volumes count from the preloaded configuration
        let report = PreloadReport {
            dofs,
            nonzeros,
            load_n,
            max_displacement_m: umax,
            max_displacement_node: self.topo.node_label(nmax as u32),
            stored_energy_j: stored + springs,
            relative_residual,
        };
        self.preload = Some(report.clone());
        Ok(report)
    }

    /// What the static preload found, when the initial state is one.
    pub fn preload_report(&self) -> Option<&PreloadReport> {
        self.preload.as_ref()
    }

    /// The deformable parts and directions that nothing holds in the preload solve, as
    /// `"part 'piston' along z"`: no node of the part is held in that direction (`held`, bit k:
    /// dof k) and no linear spring with a component along it joins the part to ground, a rigid
    /// part or a part so held. (Rotations are not checked: a part held along every axis but free
    /// to turn is found by the factorisation.)
    fn parts_held_by_nothing(&self, held: &[u8]) -> Vec<String> {
        let parts = &self.topo.parts;
        // anchored[part] bit k: the part is held along k.
        let mut anchored: Vec<u8> = parts
            .iter()
            .map(|p| if p.rigid.is_some() { 0b111 } else { 0 })
            .collect();
        for (n, &h) in held.iter().enumerate() {
            anchored[self.topo.node_part[n] as usize] |= h;
        }
        let springs: Vec<(usize, Option<usize>, u8)> = self
            .discretes
            .iter()
            .filter(|d| d.stop_travel.is_none() && d.k > 0.0)
            .map(|d| {
                let part = |n: u32| self.topo.node_part[n as usize] as usize;
                let dirs = match d.dir {
                    None => 0b111,
                    Some(n) => (0..3).filter(|&k| n[k] != 0.0).fold(0, |m, k| m | (1 << k)),
                };
                (part(d.a), (d.b != GROUND).then(|| part(d.b)), dirs)
            })
            .collect();
        // Springs pass the hold on from part to part until nothing changes.
        let mut changed = true;
        while changed {
            changed = false;
            for &(a, b, dirs) in &springs {
                let from = b.map_or(0b111, |b| anchored[b]) | anchored[a];
                let gain = from & dirs;
                if anchored[a] | gain != anchored[a] {
                    anchored[a] |= gain;
                    changed = true;
                }
                if let Some(b) = b {
                    if anchored[b] | gain != anchored[b] {
                        anchored[b] |= gain;
                        changed = true;
                    }
                }
            }
        }
        let mut free = Vec::new();
        for (p, &a) in parts.iter().zip(&anchored) {
            if p.rigid.is_some() || p.elements.is_empty() || a == 0b111 {
                continue;
            }
            let axes: Vec<&str> = ["x", "y", "z"]
                .into_iter()
                .enumerate()
                .filter(|(k, _)| a & (1 << k) == 0)
                .map(|(_, axis)| axis)
                .collect();
            free.push(format!("part '{}' along {}", p.name, axes.join(", ")));
        }
        free
    }

    /// The external nodal forces the first explicit step applies (pressures, cavities, node
    /// forces, gravity on the deformable parts' nodes), evaluated without changing the state.
    fn loads_at_start(&mut self) -> Vec<[f64; 3]> {
        let nn = self.nodes.pos.len();
        let saved_force = std::mem::replace(&mut self.nodes.force, vec![[0.0; 3]; nn]);
        let saved_rigid: Vec<_> = self.rigid.iter().map(|b| b.applied_force_n).collect();
        self.calc_pressure_loads();
        self.calc_point_loads();
        let mut f = std::mem::replace(&mut self.nodes.force, saved_force);
        for (b, saved) in self.rigid.iter_mut().zip(saved_rigid) {
            b.applied_force_n = saved;
        }
        let g = self.params.gravity_m_s2;
        for (n, fi) in f.iter_mut().enumerate() {
            if !self.topo.is_rigid_node(n as u32) {
                for k in 0..3 {
                    fi[k] += self.nodes.mass[n] * g[k];
                }
            }
        }
        f
    }
}
