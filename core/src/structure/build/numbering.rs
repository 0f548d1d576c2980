//! Phase 1: global numbering of nodes, elements and sets; the parts' element constants.

use std::collections::BTreeMap;

use super::super::element::ElementParams;
use super::super::model::{HourglassForm, StructureBuilder};
use super::super::state::{PartInfo, Topology};

/// Concatenates the part meshes: part `i`'s nodes and elements follow part `i−1`'s; its sets are
/// named `"part.set"`, plus `"part.all"` for all its nodes.
/// Takes the builder's materials.
pub(super) fn number(b: &mut StructureBuilder) -> Topology {
    let materials = std::mem::take(&mut b.materials);
    let (params, defs) = (&b.params, &b.parts);
    let mut parts = Vec::new();
    let mut conn = Vec::new();
    let mut elem_part = Vec::new();
    let mut node_part = Vec::new();
    let mut pos0: Vec<[f64; 3]> = Vec::new();
    let mut node_sets = BTreeMap::new();
    let mut segment_sets = BTreeMap::new();
    for (pi, pd) in defs.iter().enumerate() {
        let n0 = pos0.len();
        let e0 = conn.len();
        pos0.extend_from_slice(&pd.mesh.nodes);
        node_part.resize(node_part.len() + pd.mesh.nodes.len(), pi as u32);
        for e in &pd.mesh.elements {
            conn.push(e.map(|n| n + n0 as u32));
            elem_part.push(pi as u32);
        }
        for s in &pd.mesh.node_sets {
            node_sets.insert(
                format!("{}.{}", pd.name, s.name),
                s.nodes.iter().map(|n| n + n0 as u32).collect::<Vec<_>>(),
            );
        }
        node_sets.insert(
            format!("{}.all", pd.name),
            (n0 as u32..pos0.len() as u32).collect(),
        );
        for s in &pd.mesh.segment_sets {
            segment_sets.insert(
                format!("{}.{}", pd.name, s.name),
                s.segments
                    .iter()
                    .map(|g| g.map(|n| n + n0 as u32))
                    .collect::<Vec<_>>(),
            );
        }
        let mat = &materials[pd.material];
        let (lambda, mu) = mat.lame();
        let stiff = pd.options.hourglass == HourglassForm::Stiffness;
        parts.push(PartInfo {
            name: pd.name.clone(),
            material: pd.material,
            nodes: n0..pos0.len(),
            elements: e0..conn.len(),
            rigid: None,
            unscalable: pd.options.unscalable,
            damping_per_s: pd.options.damping_per_s,
            mass_kg: 0.0,
            added_mass_kg: 0.0,
            stable_step_s: f64::INFINITY,
            params: ElementParams {
                lambda,
                mu,
                rho: mat.density_kg_m3,
                c: mat.wave_speed_m_s(),
                qh: pd.options.hourglass_qh,
                hourglass_stiffness: stiff,
                q1: params.bulk_q1,
                q2: params.bulk_q2,
            },
        });
    }
    Topology {
        materials,
        parts,
        conn,
        elem_part,
        node_part,
        node_sets,
        segment_sets,
        element_sets: BTreeMap::new(),
        pos0,
        deformable_ranges: Vec::new(),
        on_plane: Vec::new(),
    }
}
