//! Phase 8b: tied contacts — each slave node projected on the nearest master segment (bilinear
//! quad, isoparametric coordinates by Newton), its mass moved to the segment's nodes with the
//! shape-function weights (LS-DYNA's `*CONTACT_TIED_NODES_TO_SURFACE`; book:
//! theory/fe.md#tied-contact).
//!
//! The stable step is chosen before this phase, from the untied masses, and stays stable: the
//! tied system's highest frequency is at most the untied mesh's (the tie restricts the motion to
//! a subspace, and the masters' lumped `m_a + N_a m_s` is at least the consistent mass of that
//! subspace; book: theory/fe.md#tied-contact).

use super::super::error::StructureError;
use super::super::mesh::{dot, norm, quad_area_vector, sub};
use super::super::model::StructureBuilder;
use super::super::state::{Tie, Topology, TIED};
use super::constraints::Constraints;
use super::mass::Masses;

/// Default tolerance: this fraction of a segment's size `sqrt(A)`.
const DEFAULT_TOLERANCE: f64 = 0.05;
/// Isoparametric coordinates this close to ±1 are snapped to it, so a slave node on a master
/// node (a conforming mesh) is bound to that node alone, exactly.
const SNAP: f64 = 1e-9;

/// Bilinear shape functions of the quad at (ξ, η) and their derivatives (nodes at
/// (−1,−1), (1,−1), (1,1), (−1,1)).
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

/// The point of the bilinear quad `p` nearest to `q`: Gauss–Newton on `|x(ξ, η) − q|²` with
/// (ξ, η) kept in [−1, 1]² (projected iteration; at most 50 iterations, to 1e-14 in ξ and η),
/// snapped to ±1 within [`SNAP`]. Returns (ξ, η) and the weights `N_a(ξ, η)`.
pub(crate) fn project_on_quad(p: &[[f64; 3]; 4], q: [f64; 3]) -> ([f64; 2], [f64; 4]) {
    let (mut s, mut t) = (0.0f64, 0.0f64);
    for _ in 0..50 {
        let (n, ns, nt) = shape(s, t);
        let (mut x, mut xs, mut xt) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for a in 0..4 {
            for k in 0..3 {
                x[k] += n[a] * p[a][k];
                xs[k] += ns[a] * p[a][k];
                xt[k] += nt[a] * p[a][k];
            }
        }
        let r = sub(x, q);
        let (a11, a12, a22) = (dot(xs, xs), dot(xs, xt), dot(xt, xt));
        let (b1, b2) = (-dot(xs, r), -dot(xt, r));
        let det = a11 * a22 - a12 * a12;
        if !(det.abs() > 0.0) {
            break;
        }
        let ds = (b1 * a22 - b2 * a12) / det;
        let dt = (a11 * b2 - a12 * b1) / det;
        let (s1, t1) = ((s + ds).clamp(-1.0, 1.0), (t + dt).clamp(-1.0, 1.0));
        let moved = (s1 - s).abs() + (t1 - t).abs();
        (s, t) = (s1, t1);
        if moved < 1e-14 {
            break;
        }
    }
    let snap = |c: f64| {
        if (c - 1.0).abs() < SNAP {
            1.0
        } else if (c + 1.0).abs() < SNAP {
            -1.0
        } else {
            c
        }
    };
    let (s, t) = (snap(s), snap(t));
    ([s, t], shape(s, t).0)
}

/// `Σ N_a p_a`.
fn interpolate(p: &[[f64; 3]; 4], w: &[f64; 4]) -> [f64; 3] {
    let mut x = [0.0; 3];
    for a in 0..4 {
        for k in 0..3 {
            x[k] += w[a] * p[a][k];
        }
    }
    x
}

/// Builds the ties: projects every slave node, moves its mass to its masters
/// (`m_a += N_a m_s`, `m_s = 0`), marks it [`TIED`] and starts it with its masters' interpolated
/// velocity. Refused: an unknown set, a side on a rigid part, a slave node farther than the
/// tolerance from every master segment (the error names the part and the part-local node id), a
/// slave node that is fixed, prescribed, a slave twice or a node of a master segment (no chains).
pub(super) fn assemble(
    b: &StructureBuilder,
    topo: &Topology,
    masses: &mut Masses,
    cons: &mut Constraints,
    vel: &mut [[f64; 3]],
) -> Result<Vec<Tie>, StructureError> {
    let nn = topo.pos0.len();
    let mut is_master = vec![false; nn];
    for t in &b.ties {
        for seg in topo.segment_set(&t.master)? {
            for &n in seg {
                is_master[n as usize] = true;
            }
        }
    }
    let mut prescribed = vec![false; nn];
    for p in &cons.prescribed {
        prescribed[p.node as usize] = true;
    }
    let pos0 = &topo.pos0;
    let mut ties: Vec<Tie> = Vec::new();
    for t in &b.ties {
        let what = format!("tie '{}'", t.name);
        if t.name.is_empty() || ties.iter().any(|x| x.name == t.name) {
            return Err(StructureError::invalid(
                what,
                "needs a name not used by another tie",
            ));
        }
        if let Some(tol) = t.tolerance_m {
            if !(tol >= 0.0 && tol.is_finite()) {
                return Err(StructureError::invalid(
                    what,
                    format!("tolerance_m must be finite and ≥ 0, got {tol}"),
                ));
            }
        }
        let slaves = topo.node_set(&t.slave)?;
        let segments = topo.segment_set(&t.master)?;
        let rigid_side = |n: u32, side: &str, set: &str| {
            StructureError::invalid(
                what.clone(),
                format!(
                    "the {side} '{set}' has {}, a node of a rigid part; ties join deformable \
                     parts (a rigid part takes the body's motion: join it with a contact, or make \
                     it deformable)",
                    topo.node_label(n)
                ),
            )
        };
        for seg in segments {
            if let Some(&n) = seg.iter().find(|&&n| topo.is_rigid_node(n)) {
                return Err(rigid_side(n, "master", &t.master));
            }
        }
        // The segments as points, their bounding boxes and tolerances.
        let quads: Vec<[[f64; 3]; 4]> = segments
            .iter()
            .map(|s| s.map(|n| pos0[n as usize]))
            .collect();
        let tolerance: Vec<f64> = quads
            .iter()
            .map(|q| {
                t.tolerance_m
                    .unwrap_or_else(|| DEFAULT_TOLERANCE * norm(quad_area_vector(*q)).sqrt())
            })
            .collect();
        let boxes: Vec<([f64; 3], [f64; 3])> = quads
            .iter()
            .zip(&tolerance)
            .map(|(q, &tol)| {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for p in q {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k] - tol);
                        hi[k] = hi[k].max(p[k] + tol);
                    }
                }
                (lo, hi)
            })
            .collect();
        let mut tie = Tie {
            name: t.name.clone(),
            slaves: Vec::with_capacity(slaves.len()),
            masters: Vec::with_capacity(slaves.len()),
            weights: Vec::with_capacity(slaves.len()),
            offsets: Vec::with_capacity(slaves.len()),
        };
        for &s in slaves {
            let si = s as usize;
            let label = || topo.node_label(s);
            if topo.is_rigid_node(s) {
                return Err(rigid_side(s, "slave", &t.slave));
            }
            if is_master[si] {
                return Err(StructureError::invalid(
                    what,
                    format!(
                        "{} is a node of a master segment set; a slave node cannot also be a \
                         master (no chains of ties, no tie of a surface to itself)",
                        label()
                    ),
                ));
            }
            if cons.fixed_mask[si] & TIED != 0 {
                return Err(StructureError::invalid(
                    what,
                    format!("{} is the slave of another tie already", label()),
                ));
            }
            if cons.fixed_mask[si] & 0b111 != 0 || prescribed[si] {
                return Err(StructureError::invalid(
                    what,
                    format!(
                        "{} is fixed or has a prescribed velocity; a tied node moves with its \
                         master segment: constrain the master nodes instead",
                        label()
                    ),
                ));
            }
            let x = pos0[si];
            let inside =
                |lo: [f64; 3], hi: [f64; 3]| (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]);
            // The nearest segment among those within their tolerance.
            let mut best: Option<(f64, usize, [f64; 4])> = None;
            for (j, q) in quads.iter().enumerate() {
                if !inside(boxes[j].0, boxes[j].1) {
                    continue;
                }
                let (_, w) = project_on_quad(q, x);
                let d = norm(sub(x, interpolate(q, &w)));
                if d <= tolerance[j] && best.is_none_or(|(bd, _, _)| d < bd) {
                    best = Some((d, j, w));
                }
            }
            let Some((_, j, w)) = best else {
                let nearest = quads
                    .iter()
                    .zip(&tolerance)
                    .map(|(q, &tol)| {
                        let (_, w) = project_on_quad(q, x);
                        (norm(sub(x, interpolate(q, &w))), tol)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                return Err(StructureError::invalid(
                    what,
                    match nearest {
                        Some((d, tol)) => format!(
                            "{} at [{:.6e}, {:.6e}, {:.6e}] m is {d:.4e} m from the nearest \
                             segment of '{}', beyond the tolerance {tol:.4e} m (tolerance_m, \
                             default 5 % of the segment's size sqrt(A))",
                            label(),
                            x[0],
                            x[1],
                            x[2],
                            t.master
                        ),
                        None => format!("the master segment set '{}' is empty", t.master),
                    },
                ));
            };
            let xp = interpolate(&quads[j], &w);
            tie.slaves.push(s);
            tie.masters.push(segments[j]);
            tie.weights.push(w);
            tie.offsets.push(sub(x, xp));
            cons.fixed_mask[si] |= TIED;
        }
        ties.push(tie);
    }
    // The slaves' mass to their masters, and their start velocity from them.
    let m = &mut masses.nodal;
    for tie in &ties {
        for ((&s, seg), w) in tie.slaves.iter().zip(&tie.masters).zip(&tie.weights) {
            let ms = m[s as usize];
            for a in 0..4 {
                m[seg[a] as usize] += w[a] * ms;
            }
            m[s as usize] = 0.0;
            let v: [[f64; 3]; 4] = seg.map(|n| vel[n as usize]);
            vel[s as usize] = interpolate(&v, w);
        }
    }
    Ok(ties)
}

#[cfg(test)]
mod tests {
    use super::project_on_quad;

    #[test]
    fn projection_on_a_warped_quad_is_the_nearest_point() {
        // A warped quad (node 2 lifted): the projection's residual is normal to the surface.
        let p = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 2.0, 0.4],
            [0.0, 2.0, 0.0],
        ];
        let q = [1.3, 0.7, 0.5];
        let ([s, t], w) = project_on_quad(&p, q);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let (_, ns, nt) = super::shape(s, t);
        let x = super::interpolate(&p, &w);
        let r = super::sub(q, x);
        let xs = super::interpolate(&p, &ns);
        let xt = super::interpolate(&p, &nt);
        assert!(super::dot(r, xs).abs() < 1e-13 && super::dot(r, xt).abs() < 1e-13);
        // A node of the quad: snapped, weight exactly 1 on it.
        let (st, w) = project_on_quad(&p, [2.0, 2.0, 0.4]);
        assert_eq!(st, [1.0, 1.0]);
        assert_eq!(w, [0.0, 0.0, 1.0, 0.0]);
        // Beyond an edge: clamped onto it.
        let ([s, _], _) = project_on_quad(&p, [3.0, 1.0, 0.0]);
        assert_eq!(s, 1.0);
    }
}
