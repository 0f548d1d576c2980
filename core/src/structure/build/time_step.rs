//! Phase 3: the stable step (element and global estimates), the time step, and mass scaling
//! `ρ' = ρ·(Δt_target/Δt_e)²` where the target needs it.

use std::ops::Range;

use super::super::element::ElementParams;
use super::super::error::StructureError;
use super::super::model::{ConstraintSpec, StructureBuilder};
use super::super::stable_step::max_eigenvalue;
use super::super::state::{lookup, Topology};
use super::mass::Masses;

/// Rounds of raising the mass-scaling target until the global estimate of the scaled mesh
/// reaches the target step (a uniformly scaled region needs one).
const MASS_SCALING_ROUNDS: usize = 4;

/// The step chosen, the stable step and what limits it.
pub(super) struct TimeStep {
    /// The time step [s].
    pub dt: f64,
    /// The stable step [s].
    pub stable: f64,
    /// What limits the stable step.
    pub stable_limit: String,
    /// The global estimate of the mesh as it will run (after mass scaling) [s].
    pub global_est: f64,
    /// Mass scaling's floor on the element steps (0: none) [s].
    pub scaled_to: f64,
}

/// The smaller of the element estimate and the global (Lanczos) estimate of the assembled mesh's
/// highest mode; then the requested step (refused above the stable one), the stable step, or the
/// mass-scaling target (with the added mass recorded per part).
pub(super) fn choose(
    b: &StructureBuilder,
    topo: &mut Topology,
    masses: &mut Masses,
) -> Result<TimeStep, StructureError> {
    let (params, defs, constraints) = (&b.params, &b.parts, &b.constraints);
    let (conn, pos0) = (&topo.conn, &topo.pos0);
    let (elem_part, parts) = (&topo.elem_part, &mut topo.parts);
    let (dt_e, vol) = (&masses.dt_e, &masses.vol);
    let nn = pos0.len();
    let ne = conn.len();
    let (mut stable, mut limit_e) = (f64::INFINITY, usize::MAX);
    for (e, &d) in dt_e.iter().enumerate() {
        if d < stable {
            stable = d;
            limit_e = e;
        }
    }
    let mut stable_limit = if limit_e == usize::MAX {
        "no deformable elements".to_string()
    } else {
        format!(
            "element {} of part '{}'",
            limit_e, parts[elem_part[limit_e] as usize].name
        )
    };

    // Global estimate of the highest mode of the assembled mesh (see `stable_step`): below
    // the element estimate where nodes are light (free corners, parts one element thick).
    let deformable_params: Vec<(Range<usize>, ElementParams)> = parts
        .iter()
        .enumerate()
        .filter(|(pi, _)| !defs[*pi].options.rigid)
        .map(|(_, p)| (p.elements.clone(), p.params))
        .collect();
    // Degrees of freedom held by constraints (checked again, with their errors, by the
    // constraints phase).
    let mut held = vec![0u8; nn];
    for c in constraints {
        let (set, dofs) = match c {
            ConstraintSpec::Fixed { node_set, dofs } => (node_set, *dofs),
            ConstraintSpec::Symmetry { node_set, axis } if *axis < 3 => (node_set, 1 << axis),
            ConstraintSpec::Velocity { node_set, dofs, .. } => (node_set, *dofs),
            ConstraintSpec::Symmetry { .. } => continue,
        };
        for &n in lookup(&topo.node_sets, set, "node set")? {
            held[n as usize] |= dofs;
        }
    }
    let global_step = |mass: &[f64]| -> f64 {
        let lambda = max_eigenvalue(conn, pos0, mass, &held, &deformable_params);
        if !(lambda > 0.0) {
            return f64::INFINITY;
        }
        // Δt = TSSFAC·2/ω_max, reduced for the linear bulk viscosity as the element estimate
        // is: 2/(ω (Q2 + sqrt(1 + Q2²))) (LS-DYNA Theory Manual §20.2 with ω = 2c/L_e).
        let q2 = params.bulk_q2;
        params.tssfac * 2.0 / (lambda.sqrt() * (q2 + (1.0 + q2 * q2).sqrt()))
    };
    let global = global_step(&masses.nodal);
    // The global estimate of the mesh as it will run (after mass scaling, below).
    let mut global_est = global;
    if global < stable {
        stable_limit = format!(
            "highest mode of the assembled mesh (global estimate, {:.1} % below the element \
             estimate of {stable_limit})",
            100.0 * (1.0 - global / stable)
        );
        stable = global;
    }

    // Time step and mass scaling: ρ' = ρ·(Δt_target/Δt_e)².
    // With mass scaling every element's step is at least the target.
    let scaled_to = match (params.time_step_s, params.mass_scaling) {
        (Some(target), true) => target,
        _ => 0.0,
    };
    let dt = match (params.time_step_s, params.mass_scaling) {
        (Some(target), true) => {
            if !(target > 0.0) {
                return Err(StructureError::invalid("time_step_s", "must be positive"));
            }
            // Elements whose estimate is below `target·f` get ρ' = ρ·(target·f/Δt_e)²; f > 1
            // where the global estimate of the scaled mesh is still below the target (light
            // nodes: the element estimate is optimistic there), raised until it is not.
            let base_mass = masses.nodal.clone();
            let scaled = |f: f64| -> (Vec<f64>, Vec<f64>) {
                let t = target * f;
                let mut m = base_mass.clone();
                let mut added = vec![0.0; parts.len()];
                for e in 0..ne {
                    if dt_e[e] < t {
                        let p = elem_part[e] as usize;
                        let dm = parts[p].params.rho * vol[e] * ((t / dt_e[e]).powi(2) - 1.0);
                        added[p] += dm;
                        for &n in &conn[e] {
                            m[n as usize] += dm / 8.0;
                        }
                    }
                }
                (m, added)
            };
            let mut f = 1.0;
            let (mut m, mut added) = scaled(f);
            let mut global = global_step(&m);
            for _ in 0..MASS_SCALING_ROUNDS {
                if global >= target * (1.0 - 1e-9) {
                    break;
                }
                f *= target / global;
                (m, added) = scaled(f);
                global = global_step(&m);
            }
            for (p, &a) in added.iter().enumerate() {
                if a > 0.0 && parts[p].unscalable {
                    return Err(StructureError::MassScalingRefused {
                        part: parts[p].name.clone(),
                        target_s: target,
                        added_kg: a,
                        percent: 100.0 * a / parts[p].mass_kg,
                        part_step_s: parts[p].stable_step_s,
                    });
                }
            }
            if global < target * (1.0 - 1e-9) {
                return Err(StructureError::UnstableTimeStep {
                    requested_s: target,
                    stable_s: global,
                    limit: "highest mode of the assembled mesh after mass scaling".into(),
                });
            }
            masses.nodal = m;
            global_est = global;
            for (p, a) in added.into_iter().enumerate() {
                parts[p].added_mass_kg = a;
            }
            stable = stable.max(target);
            stable_limit = format!("mass scaling to {target:.4e} s");
            target
        }
        (Some(req), false) => {
            if !(req > 0.0) {
                return Err(StructureError::invalid("time_step_s", "must be positive"));
            }
            if req > stable * (1.0 + 1e-12) {
                return Err(StructureError::UnstableTimeStep {
                    requested_s: req,
                    stable_s: stable,
                    limit: stable_limit,
                });
            }
            req
        }
        (None, _) if !stable.is_finite() => {
            return Err(StructureError::invalid(
                "time_step_s",
                "the model has no deformable part, so no stable step: give time_step_s",
            ))
        }
        (None, _) => stable,
    };
    Ok(TimeStep {
        dt,
        stable,
        stable_limit,
        global_est,
        scaled_to,
    })
}

/// The smallest element estimate, with mass scaling's floor `scaled_to` (0: none).
pub(super) fn dt_e_min(dt_e: &[f64], scaled_to: f64) -> f64 {
    dt_e.iter()
        .fold(f64::INFINITY, |m, &d| m.min(d.max(scaled_to)))
}
