//! Phase 7: discrete springs and dampers, each checked against the time step.

use super::super::error::StructureError;
use super::super::mesh::{norm, scale};
use super::super::model::StructureBuilder;
use super::super::state::{Discrete, Topology, GROUND};
use super::mass::Masses;
use super::time_step::TimeStep;

/// One element per node of set a (to the matching node of set b, its single node, or the
/// ground), with the set's stiffness and damping shared evenly. Refused when its stable step
/// `TSSFAC·2/(a + sqrt(a² + ω²))` is below `dt`, with `ω² = k (1/m_a + 1/m_b)` and
/// `a = c (1/m_a + 1/m_b)/2`.
pub(super) fn assemble(
    b: &StructureBuilder,
    topo: &Topology,
    masses: &Masses,
    step: &TimeStep,
) -> Result<Vec<Discrete>, StructureError> {
    let (specs, mass, tssfac, dt) = (&b.discretes, &masses.nodal, b.params.tssfac, step.dt);
    let pos0 = &topo.pos0;
    let mut discretes = Vec::new();
    for d in specs {
        let a = topo.node_set(&d.node_set_a)?;
        let b: Option<&Vec<u32>> = match &d.node_set_b {
            Some(s) => Some(topo.node_set(s)?),
            None => None,
        };
        if let Some(b) = b {
            if b.len() != a.len() && b.len() != 1 {
                return Err(StructureError::invalid(
                    format!(
                        "discrete element '{}'–'{}'",
                        d.node_set_a,
                        d.node_set_b.as_deref().unwrap_or("")
                    ),
                    format!(
                        "node sets must have equal sizes or b one node ({} vs {})",
                        a.len(),
                        b.len()
                    ),
                ));
            }
        }
        let dir = match d.direction {
            Some(v) => {
                let l = norm(v);
                if !(l > 0.0) {
                    return Err(StructureError::invalid(
                        "discrete direction",
                        "must be non-zero",
                    ));
                }
                Some(scale(v, 1.0 / l))
            }
            None => None,
        };
        let k = d.stiffness_n_m / a.len() as f64;
        let c = d.damping_n_s_m / a.len() as f64;
        if !(k >= 0.0 && c >= 0.0) {
            return Err(StructureError::invalid(
                "discrete element",
                "stiffness and damping must be ≥ 0",
            ));
        }
        for (i, &na) in a.iter().enumerate() {
            let nb = b
                .map(|b| if b.len() == 1 { b[0] } else { b[i] })
                .unwrap_or(GROUND);
            let inv_m = 1.0 / mass[na as usize]
                + if nb == GROUND {
                    0.0
                } else {
                    1.0 / mass[nb as usize]
                };
            if k > 0.0 || c > 0.0 {
                // Central difference with linear damping: Δt ≤ (2/ω)(sqrt(1+ξ²) − ξ)
                // (Belytschko, Liu & Moran, Nonlinear Finite Elements, Box 6.1) with
                // ω² = k/m, ξω = c/(2m): Δt ≤ 2/(a + sqrt(a² + ω²)), a = c/(2m), which is
                // 2/ω for a spring and 2m/c for a damper alone.
                let (w, a) = ((k * inv_m).sqrt(), 0.5 * c * inv_m);
                let ds = tssfac * 2.0 / (a + (a * a + w * w).sqrt());
                if ds < dt {
                    let what = match (k > 0.0, c > 0.0) {
                        (true, true) => "spring–damper",
                        (true, false) => "spring",
                        _ => "damper",
                    };
                    return Err(StructureError::UnstableTimeStep {
                        requested_s: dt,
                        stable_s: ds,
                        limit: format!("{what} on '{}' (node {na})", d.node_set_a),
                    });
                }
            }
            discretes.push(Discrete {
                a: na,
                b: nb,
                k,
                c,
                dir,
                ref_a: pos0[na as usize],
                ref_b: if nb == GROUND {
                    [0.0; 3]
                } else {
                    pos0[nb as usize]
                },
                force: [0.0; 3],
            });
        }
    }
    Ok(discretes)
}
