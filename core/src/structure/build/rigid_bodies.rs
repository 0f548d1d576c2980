//! Phase 4: rigid bodies (mass, centre of mass, inertia) and the initial node velocities.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::super::error::StructureError;
use super::super::model::{RigidConstraint, StructureBuilder};
use super::super::rigid::{point_inertia, RigidBody};
use super::super::state::Topology;
use super::mass::Masses;

/// One body per rigid part, from its nodal masses (or `rigid_mass_kg`, `rigid_inertia_kg_m2`);
/// sets `PartInfo::rigid`.
pub(super) fn assemble(
    b: &StructureBuilder,
    topo: &mut Topology,
    masses: &Masses,
) -> Result<Vec<RigidBody>, StructureError> {
    let (defs, mass) = (&b.parts, &masses.nodal);
    let mut rigid = Vec::new();
    for (pi, pd) in defs.iter().enumerate() {
        if !pd.options.rigid {
            continue;
        }
        let r = topo.parts[pi].nodes.clone();
        let m_nodes = &mass[r.clone()];
        let p_nodes = &topo.pos0[r.clone()];
        let mut mtot: f64 = m_nodes.iter().sum();
        let mut com = Vector3::zeros();
        for (p, m) in p_nodes.iter().zip(m_nodes) {
            com += Vector3::from(*p) * *m;
        }
        com /= mtot;
        let mut inertia = point_inertia(p_nodes, m_nodes, com);
        if let Some(m) = pd.options.rigid_mass_kg {
            if !(m > 0.0) {
                return Err(StructureError::invalid(
                    format!("part '{}' rigid_mass_kg", pd.name),
                    "must be positive",
                ));
            }
            inertia *= m / mtot;
            mtot = m;
        }
        if let Some(i) = pd.options.rigid_inertia_kg_m2 {
            inertia = Matrix3::new(i[0], i[3], i[5], i[3], i[1], i[4], i[5], i[4], i[2]);
        }
        let inv = inertia.try_inverse().ok_or_else(|| {
            StructureError::invalid(format!("part '{}'", pd.name), "rigid inertia is singular")
        })?;
        let w0 = Vector3::from(pd.options.initial_angular_velocity_rad_s);
        let body = RigidBody {
            part: pi,
            nodes: r.clone(),
            mass_kg: mtot,
            inertia_body: inertia,
            inertia_body_inv: inv,
            com_m: com,
            velocity_m_s: Vector3::from(pd.options.initial_velocity_m_s),
            rotation: Rotation3::identity(),
            angular_momentum: inertia * w0,
            angular_velocity_rad_s: w0,
            body_coords: p_nodes.iter().map(|p| Vector3::from(*p) - com).collect(),
            fixed: pd.options.rigid_constraint == RigidConstraint::Fixed,
            held_translations: [false; 3],
            held_rotations: [false; 3],
            applied_force_n: Vector3::zeros(),
            held_offsets: Default::default(),
            at_rest: false,
        };
        let mut body = body;
        if let RigidConstraint::Guided {
            translations,
            rotations,
        } = pd.options.rigid_constraint
        {
            body.held_translations = translations;
            body.held_rotations = rotations;
            for k in 0..3 {
                if translations[k] {
                    body.velocity_m_s[k] = 0.0;
                }
                if rotations[k] {
                    body.angular_momentum[k] = 0.0;
                }
            }
            body.angular_velocity_rad_s = body.inertia_body_inv * body.angular_momentum;
        }
        topo.parts[pi].rigid = Some(rigid.len());
        rigid.push(body);
    }
    Ok(rigid)
}

/// Initial velocities `v = v0 + ω × (x − x_c)` per part (zero on fixed rigid parts).
pub(super) fn initial_velocities(
    b: &StructureBuilder,
    topo: &Topology,
    masses: &Masses,
) -> Vec<[f64; 3]> {
    let (defs, mass) = (&b.parts, &masses.nodal);
    let pos0 = &topo.pos0;
    let mut vel = vec![[0.0; 3]; pos0.len()];
    for (pi, pd) in defs.iter().enumerate() {
        let r = topo.parts[pi].nodes.clone();
        let w = Vector3::from(pd.options.initial_angular_velocity_rad_s);
        let mut com = Vector3::zeros();
        let mut mt = 0.0;
        for i in r.clone() {
            com += Vector3::from(pos0[i]) * mass[i];
            mt += mass[i];
        }
        com /= mt;
        let fixed = pd.options.rigid && pd.options.rigid_constraint == RigidConstraint::Fixed;
        let (mut v0, mut w) = (Vector3::from(pd.options.initial_velocity_m_s), w);
        if let (
            true,
            RigidConstraint::Guided {
                translations,
                rotations,
            },
        ) = (pd.options.rigid, pd.options.rigid_constraint)
        {
            for k in 0..3 {
                if translations[k] {
                    v0[k] = 0.0;
                }
                if rotations[k] {
                    w[k] = 0.0;
                }
            }
        }
        for i in r {
            let v = v0 + w.cross(&(Vector3::from(pos0[i]) - com));
            vel[i] = if fixed { [0.0; 3] } else { [v.x, v.y, v.z] };
        }
    }
    vel
}
