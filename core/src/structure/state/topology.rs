//! What does not change while stepping: materials, parts, connectivity, sets, the initial
//! configuration.

use std::collections::BTreeMap;
use std::ops::Range;

use super::super::element::ElementParams;
use super::super::error::StructureError;
use super::super::model::Material;

/// Read-only facts about one part after assembly.
#[derive(Clone, Debug)]
pub struct PartInfo {
    /// Part name.
    pub name: String,
    /// Material index.
    pub material: usize,
    /// Global node range.
    pub nodes: Range<usize>,
    /// Global element range.
    pub elements: Range<usize>,
    /// Index into the rigid bodies, for rigid parts.
    pub rigid: Option<usize>,
    /// Mass scaling refused.
    pub unscalable: bool,
    /// Mass-proportional damping α [1/s].
    pub damping_per_s: f64,
    /// Physical mass ρV [kg].
    pub mass_kg: f64,
    /// Mass added by mass scaling [kg].
    pub added_mass_kg: f64,
    /// The part's own stable step TSSFAC·min L_e/c before scaling [s] (∞ for rigid parts).
    pub stable_step_s: f64,
    /// Element constants.
    pub params: ElementParams,
}

/// Global numbering: parts, elements, nodes and named sets (`"part.set"`).
pub(crate) struct Topology {
    pub materials: Vec<Material>,
    pub parts: Vec<PartInfo>,
    /// Element connectivity (global node indices).
    pub conn: Vec<[u32; 8]>,
    /// Part of each element.
    pub elem_part: Vec<u32>,
    /// Part of each node.
    pub node_part: Vec<u32>,
    pub node_sets: BTreeMap<String, Vec<u32>>,
    pub segment_sets: BTreeMap<String, Vec<[u32; 4]>>,
    /// The user's element sets (global element indices).
    pub element_sets: BTreeMap<String, Vec<u32>>,
    /// Initial node positions [m].
    pub pos0: Vec<[f64; 3]>,
    /// Element ranges of the deformable parts, with their part (the fused kernel runs part by
    /// part).
    pub deformable_ranges: Vec<(usize, Range<usize>)>,
    /// Half model: per node, whether it lies on the symmetry plane `y = 0` (empty for a whole
    /// model; book: structure.md#half-models).
    pub on_plane: Vec<bool>,
}

impl Topology {
    /// Copies of the model the mesh stands for: 2 for a half model, else 1.
    pub fn mirror_count(&self) -> f64 {
        if self.on_plane.is_empty() {
            1.0
        } else {
            2.0
        }
    }

    /// Each node's share of a total given for the whole machine and spread over `nodes`: `1/n`
    /// in a whole model; in a half model `w_i/(2·Σw)` with `w = ½` for a node on the symmetry
    /// plane (its mirror image is itself) and 1 otherwise, so that the half carries half the
    /// total and every node what it carries in the whole model. Empty for an empty set.
    pub fn shares(&self, nodes: &[u32]) -> Vec<f64> {
        if nodes.is_empty() {
            return Vec::new();
        }
        if self.on_plane.is_empty() {
            return vec![1.0 / nodes.len() as f64; nodes.len()];
        }
        let w: Vec<f64> = nodes
            .iter()
            .map(|&n| if self.on_plane[n as usize] { 0.5 } else { 1.0 })
            .collect();
        let sum: f64 = w.iter().sum();
        w.iter().map(|w| w / (2.0 * sum)).collect()
    }

    /// The nodes of set `name`.
    pub fn node_set(&self, name: &str) -> Result<&Vec<u32>, StructureError> {
        lookup(&self.node_sets, name, "node set")
    }
    /// The segments of set `name`.
    pub fn segment_set(&self, name: &str) -> Result<&Vec<[u32; 4]>, StructureError> {
        lookup(&self.segment_sets, name, "segment set")
    }
    /// A node as a user finds it: `node 17 of part 'tool' (global index 1041)`, the part-local
    /// id counted from 0 in the part's mesh (a Gmsh mesh: in the order of its nodes).
    pub fn node_label(&self, n: u32) -> String {
        let n = n as usize;
        match self.node_part.get(n) {
            Some(&p) => {
                let part = &self.parts[p as usize];
                format!(
                    "node {} of part '{}' (global index {n})",
                    n - part.nodes.start,
                    part.name
                )
            }
            None => format!("node {n} (out of range)"),
        }
    }
    /// Centroid of element `e` in the initial configuration [m].
    pub fn initial_centroid(&self, e: usize) -> [f64; 3] {
        let mut c = [0.0; 3];
        for &n in &self.conn[e] {
            for k in 0..3 {
                c[k] += 0.125 * self.pos0[n as usize][k];
            }
        }
        c
    }
    /// Whether node `n` belongs to a rigid part.
    pub fn is_rigid_node(&self, n: u32) -> bool {
        self.parts[self.node_part[n as usize] as usize]
            .rigid
            .is_some()
    }
}

/// `map[name]`, or an error naming the known keys.
pub(crate) fn lookup<'a, T>(
    map: &'a BTreeMap<String, T>,
    name: &str,
    kind: &'static str,
) -> Result<&'a T, StructureError> {
    map.get(name)
        .ok_or_else(|| StructureError::unknown(kind, name, map.keys().map(|k| k.as_str())))
}
