//! Phase 4b: initial velocities on node sets, `v = v0 + ω × (x − x0)` at the initial positions,
//! over the parts' initial velocities (LS-DYNA's `*INITIAL_VELOCITY_GENERATION` on a node set).

use super::super::error::StructureError;
use super::super::mesh::{add, cross, norm, sub};
use super::super::model::StructureBuilder;
use super::super::state::Topology;

/// Applies the node-set initial velocities in the order given: each replaces the velocity of
/// its set's nodes (a later one wins on nodes two sets share). The constraints and ties, applied
/// after, override fixed, prescribed and tied nodes. Nodes of rigid parts are refused: a rigid
/// body takes one velocity field, its part's.
pub(super) fn apply(
    b: &StructureBuilder,
    topo: &Topology,
    vel: &mut [[f64; 3]],
) -> Result<(), StructureError> {
    for iv in &b.initial_velocities {
        let what = || format!("initial velocity on '{}'", iv.node_set);
        let finite = |v: [f64; 3]| v.iter().all(|x| x.is_finite());
        if !(finite(iv.velocity_m_s) && finite(iv.angular_velocity_rad_s) && finite(iv.point_m)) {
            return Err(StructureError::invalid(
                what(),
                "velocity_m_s, angular_velocity_rad_s and point_m must be finite",
            ));
        }
        let nodes = topo.node_set(&iv.node_set)?;
        if let Some(&n) = nodes.iter().find(|&&n| topo.is_rigid_node(n)) {
            return Err(StructureError::invalid(
                what(),
                format!(
                    "{} lies on a rigid part, which moves as one body: give that part's \
                     initial_velocity_m_s and initial_angular_velocity_rad_s instead",
                    topo.node_label(n)
                ),
            ));
        }
        let w = iv.angular_velocity_rad_s;
        let rotating = norm(w) > 0.0;
        for &n in nodes {
            let x = topo.pos0[n as usize];
            vel[n as usize] = if rotating {
                add(iv.velocity_m_s, cross(w, sub(x, iv.point_m)))
            } else {
                iv.velocity_m_s
            };
        }
    }
    Ok(())
}
