//! Phase 0: the half model — each part cut to `y ≥ 0`, the rigid parts' given mass and inertia
//! halved and their motions that would leave the symmetry plane held (book:
//! structure.md#half-models).

use super::super::error::StructureError;
use super::super::model::{RigidConstraint, StructureBuilder};

/// Nodes within this share of the model's size of `y = 0` lie on the symmetry plane.
pub(super) const PLANE_TOLERANCE: f64 = 1e-9;

/// The plane tolerance [m] of the parts' meshes: [`PLANE_TOLERANCE`] × their largest extent.
pub(super) fn plane_tolerance_m(b: &StructureBuilder) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &b.parts {
        for x in &p.mesh.nodes {
            for k in 0..3 {
                lo[k] = lo[k].min(x[k]);
                hi[k] = hi[k].max(x[k]);
            }
        }
    }
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    PLANE_TOLERANCE * size.max(1e-3)
}

/// Cuts every part to its half at `y ≥ 0` (nothing without a half model). Errors: a part with
/// an element across the plane, a part wholly at `y < 0`.
pub(super) fn cut(b: &mut StructureBuilder) -> Result<(), StructureError> {
    if !b.half_model {
        return Ok(());
    }
    let tol = plane_tolerance_m(b);
    for p in &mut b.parts {
        let what = || format!("part '{}' in the half model", p.name);
        p.mesh = match p.mesh.half_at_y_nonnegative(tol) {
            Ok(Some(half)) => half,
            Ok(None) => {
                return Err(StructureError::invalid(
                    what(),
                    "it lies wholly at y < 0: a half model keeps y ≥ 0 (move the part or mesh \
                     the whole machine)",
                ))
            }
            Err(reason) => return Err(StructureError::invalid(what(), reason)),
        };
        let o = &mut p.options;
        if o.rigid {
            // What was given for the whole body; the half's is computed from its half mesh.
            o.rigid_mass_kg = o.rigid_mass_kg.map(|m| 0.5 * m);
            o.rigid_inertia_kg_m2 = o.rigid_inertia_kg_m2.map(|i| i.map(|c| 0.5 * c));
            // A symmetric motion neither moves along y nor turns about x or z.
            o.rigid_constraint = match o.rigid_constraint {
                RigidConstraint::Fixed => RigidConstraint::Fixed,
                RigidConstraint::Free => RigidConstraint::Guided {
                    translations: [false, true, false],
                    rotations: [true, false, true],
                },
                RigidConstraint::Guided {
                    translations,
                    rotations,
                } => RigidConstraint::Guided {
                    translations: [translations[0], true, translations[2]],
                    rotations: [true, rotations[1], true],
                },
            };
        }
    }
    Ok(())
}
