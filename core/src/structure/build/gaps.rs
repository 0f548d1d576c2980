//! Phase 9: sealing gaps — regions resolved to node lists, point buffers preallocated.

use super::super::error::StructureError;
use super::super::gap::{region_nodes, Gap, GapSpec};
use super::super::state::Topology;

/// One [`Gap`] per specification; a name may be used once.
pub(super) fn resolve(specs: Vec<GapSpec>, topo: &Topology) -> Result<Vec<Gap>, StructureError> {
    let mut gaps = Vec::new();
    for g in specs {
        if gaps.iter().any(|x: &Gap| x.name == g.name) {
            return Err(StructureError::invalid(
                format!("gap '{}'", g.name),
                "defined twice",
            ));
        }
        let liner = region_nodes(&topo.node_sets, &topo.segment_sets, &g.liner)?;
        let piston = region_nodes(&topo.node_sets, &topo.segment_sets, &g.piston)?;
        // A half model's surfaces are fitted whole: the nodes off the plane with their mirror
        // images (book: structure.md#half-models).
        let off_plane = |nodes: &[u32]| -> Vec<u32> {
            if topo.on_plane.is_empty() {
                return Vec::new();
            }
            nodes
                .iter()
                .copied()
                .filter(|&n| !topo.on_plane[n as usize])
                .collect()
        };
        let (liner_mirrored, piston_mirrored) = (off_plane(&liner), off_plane(&piston));
        gaps.push(Gap::new(
            g,
            [liner, liner_mirrored],
            [piston, piston_mirrored],
        ));
    }
    Ok(gaps)
}
