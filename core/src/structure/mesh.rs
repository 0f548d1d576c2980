//! Meshes of one part: nodes, 8-node hexahedra, named node sets and segment sets.
//!
//! Hexahedron node order (the LS-DYNA / VTK / Gmsh convention): nodes 0–3 are the bottom face
//! (ζ = −1), counter-clockwise seen from the top, nodes 4–7 the top face above them. A segment is
//! a quadrilateral element face `[a, b, c, d]` whose normal `(x_c − x_a) × (x_d − x_b)` points out
//! of the solid; a triangle is stored as the degenerate quad `[a, b, c, c]`.

use std::collections::HashMap;

/// Outward-oriented faces of a hexahedron, as local node indices (see the module docs).
pub const HEX_FACES: [[usize; 4]; 6] = [
    [0, 3, 2, 1], // ζ = −1
    [4, 5, 6, 7], // ζ = +1
    [0, 1, 5, 4], // η = −1
    [1, 2, 6, 5], // ξ = +1
    [2, 3, 7, 6], // η = +1
    [3, 0, 4, 7], // ξ = −1
];

/// A named list of nodes (indices into the owning mesh).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeSet {
    /// Set name, unique within its mesh.
    pub name: String,
    /// Node indices, sorted and unique.
    pub nodes: Vec<u32>,
}

/// A named list of element faces (segments), each with an outward normal.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentSet {
    /// Set name, unique within its mesh.
    pub name: String,
    /// Segments `[a, b, c, d]` (node indices into the owning mesh).
    pub segments: Vec<[u32; 4]>,
}

/// The mesh of one part.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates [m].
    pub nodes: Vec<[f64; 3]>,
    /// Hexahedra, 8 node indices each.
    pub elements: Vec<[u32; 8]>,
    /// Named node sets.
    pub node_sets: Vec<NodeSet>,
    /// Named segment sets.
    pub segment_sets: Vec<SegmentSet>,
}

/// Area vector of a (possibly non-planar) quadrilateral: `½ (x_c − x_a) × (x_d − x_b)`.
/// It is the exact area vector of the bilinear surface through the four nodes.
#[inline]
pub fn quad_area_vector(p: [[f64; 3]; 4]) -> [f64; 3] {
    let d1 = sub(p[2], p[0]);
    let d2 = sub(p[3], p[1]);
    scale(cross(d1, d2), 0.5)
}

#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub(crate) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

impl Mesh {
    /// The node set called `name`.
    pub fn node_set(&self, name: &str) -> Option<&NodeSet> {
        self.node_sets.iter().find(|s| s.name == name)
    }

    /// The segment set called `name`.
    pub fn segment_set(&self, name: &str) -> Option<&SegmentSet> {
        self.segment_sets.iter().find(|s| s.name == name)
    }

    /// Coordinates of the four nodes of a segment.
    pub fn segment_points(&self, s: &[u32; 4]) -> [[f64; 3]; 4] {
        [
            self.nodes[s[0] as usize],
            self.nodes[s[1] as usize],
            self.nodes[s[2] as usize],
            self.nodes[s[3] as usize],
        ]
    }

    /// The half of the mesh at `y ≥ 0`, for a half model with the symmetry plane `y = 0`
    /// (book: structure.md#half-models): the elements whose nodes all lie at `y ≥ −tol`, the
    /// nodes they use (renumbered in their order), the node sets' kept nodes and the segments
    /// whose nodes are all kept. `None` when no element is kept. Errors (the message names the
    /// element): an element with nodes on both sides of the plane — the mesh needs a node plane
    /// at `y = 0` (a parametric tube or shaft: an even number of circumferential divisions and
    /// its axis in the plane).
    pub fn half_at_y_nonnegative(&self, tol: f64) -> Result<Option<Mesh>, String> {
        let below = |n: u32| self.nodes[n as usize][1] < -tol;
        let above = |n: u32| self.nodes[n as usize][1] > tol;
        let mut kept_elements = Vec::new();
        for (e, conn) in self.elements.iter().enumerate() {
            let (b, a) = (
                conn.iter().any(|&n| below(n)),
                conn.iter().any(|&n| above(n)),
            );
            if b && a {
                let y = conn.map(|n| self.nodes[n as usize][1]);
                return Err(format!(
                    "element {e} crosses the symmetry plane y = 0 (node y from {:.4e} to {:.4e} m): \
                     a half model needs a node plane at y = 0",
                    y.iter().copied().fold(f64::INFINITY, f64::min),
                    y.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                ));
            }
            if !b {
                kept_elements.push(*conn);
            }
        }
        if kept_elements.is_empty() {
            return Ok(None);
        }
        const GONE: u32 = u32::MAX;
        let mut new_index = vec![GONE; self.nodes.len()];
        let mut nodes = Vec::new();
        for conn in &kept_elements {
            for &n in conn {
                if new_index[n as usize] == GONE {
                    new_index[n as usize] = nodes.len() as u32;
                    nodes.push(self.nodes[n as usize]);
                }
            }
        }
        let elements = kept_elements
            .iter()
            .map(|c| c.map(|n| new_index[n as usize]))
            .collect();
        let node_sets = self
            .node_sets
            .iter()
            .map(|s| {
                let mut nodes: Vec<u32> = s
                    .nodes
                    .iter()
                    .map(|&n| new_index[n as usize])
                    .filter(|&n| n != GONE)
                    .collect();
                nodes.sort_unstable();
                NodeSet {
                    name: s.name.clone(),
                    nodes,
                }
            })
            .collect();
        let segment_sets = self
            .segment_sets
            .iter()
            .map(|s| SegmentSet {
                name: s.name.clone(),
                segments: s
                    .segments
                    .iter()
                    .filter(|g| g.iter().all(|&n| new_index[n as usize] != GONE))
                    .map(|g| g.map(|n| new_index[n as usize]))
                    .collect(),
            })
            .collect();
        Ok(Some(Mesh {
            nodes,
            elements,
            node_sets,
            segment_sets,
        }))
    }

    /// Moves every node by `offset` [m].
    pub fn translate(&mut self, offset: [f64; 3]) {
        for p in &mut self.nodes {
            *p = add(*p, offset);
        }
    }

    /// Rotates every node about `point` by the rotation vector `rotation_rad` (unit axis × angle
    /// [rad]), by Rodrigues' formula `x' = p + r·cos θ + (k × r)·sin θ + k·(k·r)·(1 − cos θ)`,
    /// `r = x − p`.
    pub fn rotate(&mut self, point: [f64; 3], rotation_rad: [f64; 3]) {
        let theta = norm(rotation_rad);
        if theta == 0.0 {
            return;
        }
        let k = rotation_rad.map(|c| c / theta);
        let (sin, cos) = theta.sin_cos();
        for x in &mut self.nodes {
            let r = sub(*x, point);
            let kxr = cross(k, r);
            let kr = dot(k, r);
            *x = std::array::from_fn(|i| {
                point[i] + r[i] * cos + kxr[i] * sin + k[i] * kr * (1.0 - cos)
            });
        }
    }

    /// Exterior faces (faces used by exactly one element), outward oriented, each with the index of
    /// its element. Faces that collapse to fewer than three distinct nodes are dropped.
    pub fn exterior_faces(&self) -> Vec<([u32; 4], usize)> {
        let mut count: HashMap<[u32; 4], (u32, [u32; 4], usize)> = HashMap::new();
        for (e, conn) in self.elements.iter().enumerate() {
            for f in HEX_FACES {
                let seg = [conn[f[0]], conn[f[1]], conn[f[2]], conn[f[3]]];
                let Some(key) = face_key(&seg) else { continue };
                count.entry(key).and_modify(|c| c.0 += 1).or_insert((
                    1,
                    normalize_degenerate(seg),
                    e,
                ));
            }
        }
        let mut out: Vec<([u32; 4], usize)> = count
            .into_values()
            .filter(|c| c.0 == 1)
            .map(|c| (c.1, c.2))
            .collect();
        out.sort_unstable();
        out
    }

    /// Adds a segment set of the exterior faces for which `keep(centroid, unit_normal)` is true,
    /// and a node set of the same name holding their nodes.
    pub fn add_face_sets_where(&mut self, name: &str, keep: impl Fn([f64; 3], [f64; 3]) -> bool) {
        let faces = self.exterior_faces();
        let mut segs = Vec::new();
        for (s, _) in faces {
            let p = self.segment_points(&s);
            let a = quad_area_vector(p);
            let an = norm(a);
            if an <= 0.0 {
                continue;
            }
            let c = scale(add(add(p[0], p[1]), add(p[2], p[3])), 0.25);
            if keep(c, scale(a, 1.0 / an)) {
                segs.push(s);
            }
        }
        self.push_segment_set(name, segs);
    }

    /// Adds (or replaces) a segment set and a node set of the same name with its nodes.
    pub fn push_segment_set(&mut self, name: &str, segments: Vec<[u32; 4]>) {
        let mut nodes: Vec<u32> = segments.iter().flat_map(|s| s.iter().copied()).collect();
        nodes.sort_unstable();
        nodes.dedup();
        self.segment_sets.retain(|s| s.name != name);
        self.node_sets.retain(|s| s.name != name);
        self.segment_sets.push(SegmentSet {
            name: name.to_string(),
            segments,
        });
        self.node_sets.push(NodeSet {
            name: name.to_string(),
            nodes,
        });
    }

    /// Adds (or replaces) the node set `all` holding every node.
    pub fn add_all_node_set(&mut self) {
        self.node_sets.retain(|s| s.name != "all");
        self.node_sets.push(NodeSet {
            name: "all".into(),
            nodes: (0..self.nodes.len() as u32).collect(),
        });
    }

    /// Orients each segment of `segments` outward by matching it to an exterior face of this mesh.
    /// Returns the number of segments that match no exterior face (left as given).
    pub fn orient_segments(&self, segments: &mut [[u32; 4]]) -> usize {
        let map: HashMap<[u32; 4], [u32; 4]> = self
            .exterior_faces()
            .into_iter()
            .filter_map(|(s, _)| face_key(&s).map(|k| (k, s)))
            .collect();
        let mut unmatched = 0;
        for s in segments.iter_mut() {
            match face_key(s).and_then(|k| map.get(&k)) {
                Some(f) => *s = *f,
                None => unmatched += 1,
            }
        }
        unmatched
    }
}

/// A canonical key for a face: its distinct nodes sorted, padded with `u32::MAX`; `None` when it
/// has fewer than three distinct nodes.
pub(crate) fn face_key(s: &[u32; 4]) -> Option<[u32; 4]> {
    let mut k = *s;
    k.sort_unstable();
    let mut out = [u32::MAX; 4];
    let mut n = 0;
    for (i, v) in k.iter().enumerate() {
        if i == 0 || *v != k[i - 1] {
            out[n] = *v;
            n += 1;
        }
    }
    (n >= 3).then_some(out)
}

/// A face with a repeated node is rotated into the `[a, b, c, c]` form (triangle).
fn normalize_degenerate(s: [u32; 4]) -> [u32; 4] {
    for r in 0..4 {
        let t = [s[r], s[(r + 1) % 4], s[(r + 2) % 4], s[(r + 3) % 4]];
        if t[2] == t[3] && t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            return t;
        }
    }
    s
}
