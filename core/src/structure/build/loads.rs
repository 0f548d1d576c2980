//! Phase 6: loads — pressure loads and node forces on their sets (their time functions
//! resolved: curve names to tables), and the cavities.

use super::super::error::StructureError;
use super::super::mesh::{norm, scale};
use super::super::model::{LoadSpec, StructureBuilder};
use super::super::state::{Cavity, NodeForce, PressureLoad, SegmentLoad, Topology};
use super::curves::resolve_time_function;

/// Loads resolved to segments and nodes.
pub(super) struct ResolvedLoads {
    pub pressure: Vec<PressureLoad>,
    pub node_forces: Vec<NodeForce>,
    pub cavities: Vec<Cavity>,
}

/// Resolves the load and cavity specifications to their sets; a node force is spread over its
/// set's nodes by their shares (evenly; a half model's plane nodes count half).
pub(super) fn resolve(
    b: &StructureBuilder,
    topo: &Topology,
) -> Result<ResolvedLoads, StructureError> {
    let (loads, cavities) = (&b.loads, &b.cavities);
    let mut pressure = Vec::new();
    let mut node_forces = Vec::new();
    for l in loads {
        match l {
            LoadSpec::Pressure {
                segment_set,
                pressure_pa,
            } => {
                let segs = topo.segment_set(segment_set)?.clone();
                let what = format!("pressure load on '{segment_set}' pressure_pa");
                pressure.push(PressureLoad {
                    load: SegmentLoad::new(segs),
                    pressure: resolve_time_function(pressure_pa, &b.curves, &what)?,
                });
            }
            LoadSpec::NodeForce {
                node_set,
                force_n,
                scale: s,
            } => {
                let nodes = topo.node_set(node_set)?.clone();
                let what = format!("node force on '{node_set}' scale");
                node_forces.push(NodeForce {
                    shares: topo.shares(&nodes),
                    nodes,
                    force_n: *force_n,
                    scale: resolve_time_function(s, &b.curves, &what)?,
                    current: [0.0; 3],
                    work_j: 0.0,
                });
            }
        }
    }
    let mut out = Vec::new();
    for c in cavities {
        let mut segs = Vec::new();
        for s in &c.segment_sets {
            segs.extend_from_slice(topo.segment_set(s)?);
        }
        let dl = norm(c.axis_direction);
        if !(dl > 0.0) || !(c.interval_m[1] >= c.interval_m[0]) {
            return Err(StructureError::invalid(
                format!("cavity '{}'", c.name),
                "axis_direction must be non-zero and interval_m = [min, max]",
            ));
        }
        if out.iter().any(|x: &Cavity| x.name == c.name) {
            return Err(StructureError::invalid(
                format!("cavity '{}'", c.name),
                "defined twice",
            ));
        }
        let n = segs.len();
        out.push(Cavity {
            name: c.name.clone(),
            load: SegmentLoad::new(segs),
            origin: c.axis_origin_m,
            dir: scale(c.axis_direction, 1.0 / dl),
            interval_m: c.interval_m,
            pressure_pa: c.initial_pressure_pa,
            inside: vec![false; n],
            exchange_volume_m3: 0.0,
            split: None,
            axial: None,
            end_volume: None,
        });
    }
    Ok(ResolvedLoads {
        pressure,
        node_forces,
        cavities: out,
    })
}
