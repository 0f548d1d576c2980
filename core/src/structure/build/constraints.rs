//! Phase 5: constraints — fixed and symmetry degrees of freedom, prescribed velocities (which
//! also set the initial velocity).

use super::super::error::StructureError;
use super::super::model::{ConstraintSpec, StructureBuilder, TimeFunction};
use super::super::state::{Prescribed, Topology};
use super::curves::resolve_time_function;

/// The constraints resolved to nodes.
pub(super) struct Constraints {
    /// Fixed degrees of freedom per node.
    pub fixed_mask: Vec<u8>,
    pub prescribed: Vec<Prescribed>,
    /// Scale functions of `prescribed`.
    pub functions: Vec<TimeFunction>,
}

/// Resolves the constraints and zeroes (or prescribes) the constrained initial velocities.
/// Nodes of rigid parts cannot be constrained individually.
pub(super) fn apply(
    b: &StructureBuilder,
    topo: &Topology,
    vel: &mut [[f64; 3]],
) -> Result<Constraints, StructureError> {
    let specs = &b.constraints;
    let mut fixed_mask = vec![0u8; topo.pos0.len()];
    // Half model: the symmetry plane y = 0 holds the y velocity of its deformable nodes (the
    // rigid parts are guided instead, phase 0).
    for (n, _) in topo.on_plane.iter().enumerate().filter(|(_, &on)| on) {
        if !topo.is_rigid_node(n as u32) {
            fixed_mask[n] |= 1 << 1;
            vel[n][1] = 0.0;
        }
    }
    let mut prescribed = Vec::new();
    let mut functions = Vec::new();
    for c in specs {
        match c {
            ConstraintSpec::Fixed { node_set, dofs } => {
                for &n in topo.node_set(node_set)? {
                    if topo.is_rigid_node(n) {
                        return Err(rigid_constraint_error(node_set));
                    }
                    fixed_mask[n as usize] |= dofs;
                    for k in 0..3 {
                        if dofs & (1 << k) != 0 {
                            vel[n as usize][k] = 0.0;
                        }
                    }
                }
            }
            ConstraintSpec::Symmetry { node_set, axis } => {
                if *axis > 2 {
                    return Err(StructureError::invalid(
                        format!("symmetry on '{node_set}'"),
                        "axis must be x, y or z",
                    ));
                }
                for &n in topo.node_set(node_set)? {
                    if topo.is_rigid_node(n) {
                        return Err(rigid_constraint_error(node_set));
                    }
                    fixed_mask[n as usize] |= 1 << axis;
                    vel[n as usize][*axis] = 0.0;
                }
            }
            ConstraintSpec::Velocity {
                node_set,
                dofs,
                velocity_m_s,
                scale,
            } => {
                let what = format!("velocity constraint on '{node_set}' scale");
                let scale = resolve_time_function(scale, &b.curves, &what)?;
                functions.push(scale.clone());
                for &n in topo.node_set(node_set)? {
                    if topo.is_rigid_node(n) {
                        return Err(rigid_constraint_error(node_set));
                    }
                    prescribed.push(Prescribed {
                        node: n,
                        dofs: *dofs,
                        velocity: *velocity_m_s,
                        scale: functions.len() - 1,
                    });
                    let s = scale.at(0.0);
                    for k in 0..3 {
                        if dofs & (1 << k) != 0 {
                            vel[n as usize][k] = velocity_m_s[k] * s;
                        }
                    }
                }
            }
        }
    }
    Ok(Constraints {
        fixed_mask,
        prescribed,
        functions,
    })
}

/// The error for a constraint on nodes of a rigid part.
pub(crate) fn rigid_constraint_error(set: &str) -> StructureError {
    StructureError::invalid(
        format!("constraint on '{set}'"),
        "nodes of a rigid part cannot be constrained individually; use the part's rigid constraint",
    )
}
