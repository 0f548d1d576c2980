//! Gmsh MSH 4.1 ASCII import: physical volumes become parts, physical surfaces segment sets (and
//! node sets), physical points and curves node sets.
//!
//! Supported elements: hex8 (type 5), tet4 (type 4), quad4 (3), tri3 (2), line2 (1), point (15).
//! A tet4 is taken as the degenerate hexahedron `[n0, n1, n2, n2, n3, n3, n3, n3]` (as LS-DYNA
//! does): it works with the one-point hex kernel but is stiff and its hourglass control is
//! meaningless, so a warning is issued; mesh hammer parts with hexahedra. Surface triangles
//! become degenerate segments `[a, b, c, c]`. Segments are oriented outward by matching them to
//! the exterior faces of the part.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

use super::element::hex_volume;
use super::error::StructureError;
use super::mesh::{Mesh, NodeSet};

/// A parsed MSH file.
#[derive(Clone, Debug, Default)]
pub struct GmshFile {
    /// Node coordinates [m] (file units are taken as metres).
    pub nodes: Vec<[f64; 3]>,
    /// Volume elements as hexahedra (tets degenerate), with their volume entity tag.
    pub volumes: Vec<(i64, [u32; 8])>,
    /// Surface elements as segments, with their surface entity tag.
    pub surfaces: Vec<(i64, [u32; 4])>,
    /// Nodes of point and curve elements, with (dim, entity tag).
    pub low_dim: Vec<(i32, i64, Vec<u32>)>,
    /// Physical group names by (dim, tag).
    pub physical_names: BTreeMap<(i32, i64), String>,
    /// Physical tags of each entity (dim, entity tag).
    pub entity_physicals: HashMap<(i32, i64), Vec<i64>>,
    /// Import warnings (tet4 stiffness, ...).
    pub warnings: Vec<String>,
}

struct Reader<'a> {
    path: &'a Path,
    lines: Vec<&'a str>,
    at: usize,
}

impl<'a> Reader<'a> {
    fn err(&self, reason: impl Into<String>) -> StructureError {
        StructureError::Gmsh {
            path: self.path.to_path_buf(),
            line: self.at.min(self.lines.len()).max(1),
            reason: reason.into(),
        }
    }
    fn next(&mut self) -> Result<&'a str, StructureError> {
        while self.at < self.lines.len() {
            let l = self.lines[self.at].trim();
            self.at += 1;
            if !l.is_empty() {
                return Ok(l);
            }
        }
        Err(self.err("unexpected end of file"))
    }
    fn nums<T: std::str::FromStr>(&mut self, what: &str) -> Result<Vec<T>, StructureError> {
        let l = self.next()?;
        l.split_whitespace()
            .map(|t| {
                t.parse::<T>()
                    .map_err(|_| self.err(format!("expected {what}, found '{t}'")))
            })
            .collect()
    }
    /// A count read from the file, checked against what the rest of the file can hold: each
    /// counted item takes at least `lines_each` of the lines left. Never trusted for an
    /// allocation before this check.
    fn count(&self, v: i64, lines_each: usize, what: &str) -> Result<usize, StructureError> {
        let left = self.lines.len() - self.at;
        let n = usize::try_from(v).map_err(|_| self.err(format!("negative {what} count {v}")))?;
        if n.saturating_mul(lines_each) > left {
            return Err(self.err(format!(
                "{what} count {n} is more than the file holds ({left} lines left, {lines_each} per item)"
            )));
        }
        Ok(n)
    }
    fn expect(&mut self, tag: &str) -> Result<(), StructureError> {
        let l = self.next()?;
        if l != tag {
            return Err(self.err(format!("expected {tag}, found '{l}'")));
        }
        Ok(())
    }
}

/// Reads a Gmsh MSH 4.1 ASCII file.
pub fn read_msh(path: &Path) -> Result<GmshFile, StructureError> {
    let text = std::fs::read_to_string(path).map_err(|e| StructureError::io(path, e))?;
    parse_msh(&text, path)
}

fn need(r: &Reader<'_>, v: &[i64], n: usize, what: &str) -> Result<(), StructureError> {
    if v.len() < n {
        return Err(r.err(format!(
            "{what}: expected at least {n} numbers, found {}",
            v.len()
        )));
    }
    Ok(())
}

/// Parses MSH 4.1 ASCII text (`path` only names the file in errors).
pub fn parse_msh(text: &str, path: &Path) -> Result<GmshFile, StructureError> {
    let mut r = Reader {
        path,
        lines: text.lines().collect(),
        at: 0,
    };
    let mut g = GmshFile::default();
    let mut tag_index: HashMap<i64, u32> = HashMap::new();
    let mut seen_format = false;
    let mut tets = 0usize;
    while r.at < r.lines.len() {
        let l = match r.next() {
            Ok(l) => l,
            Err(_) => break,
        };
        match l {
            "$MeshFormat" => {
                let f = r.next()?;
                let t: Vec<&str> = f.split_whitespace().collect();
                if t.len() < 2 || !t[0].starts_with("4.1") {
                    return Err(r.err(format!(
                        "only MSH 4.1 is supported, found version '{}'",
                        t.first().unwrap_or(&"")
                    )));
                }
                if t[1] != "0" {
                    return Err(r.err("only ASCII MSH files are supported (file-type 0); save with Mesh.Binary = 0"));
                }
                r.expect("$EndMeshFormat")?;
                seen_format = true;
            }
            "$PhysicalNames" => {
                let n: Vec<usize> = r.nums("count")?;
                for _ in 0..n.first().copied().unwrap_or(0) {
                    let l = r.next()?;
                    let mut it = l.splitn(3, char::is_whitespace);
                    let dim: i32 = it
                        .next()
                        .and_then(|x| x.parse().ok())
                        .ok_or_else(|| r.err("expected dimension"))?;
                    let tag: i64 = it
                        .next()
                        .and_then(|x| x.trim().parse().ok())
                        .ok_or_else(|| r.err("expected physical tag"))?;
                    let name = it.next().unwrap_or("").trim().trim_matches('"').to_string();
                    g.physical_names.insert((dim, tag), name);
                }
                r.expect("$EndPhysicalNames")?;
            }
            "$Entities" => {
                let n: Vec<usize> = r.nums("entity counts")?;
                if n.len() < 4 {
                    return Err(r.err("expected four entity counts"));
                }
                for (dim, &count) in n.iter().take(4).enumerate() {
                    for _ in 0..count {
                        let l = r.next()?;
                        let t: Vec<&str> = l.split_whitespace().collect();
                        // point: tag x y z nphys phys...; others: tag 6 bbox values nphys phys... nbound ...
                        let first = if dim == 0 { 4 } else { 7 };
                        if t.len() <= first {
                            return Err(r.err("entity line too short"));
                        }
                        let tag: i64 = t[0].parse().map_err(|_| r.err("bad entity tag"))?;
                        let np: usize = t[first]
                            .parse()
                            .map_err(|_| r.err("bad physical tag count"))?;
                        let mut phys = Vec::new();
                        for k in 0..np {
                            let p: i64 = t
                                .get(first + 1 + k)
                                .and_then(|x| x.parse().ok())
                                .ok_or_else(|| r.err("bad physical tag"))?;
                            phys.push(p.abs());
                        }
                        g.entity_physicals.insert((dim as i32, tag), phys);
                    }
                }
                r.expect("$EndEntities")?;
            }
            "$Nodes" => {
                let h: Vec<i64> = r.nums("node header")?;
                need(&r, &h, 4, "$Nodes header")?;
                for _ in 0..r.count(h[0], 1, "node block")? {
                    let b: Vec<i64> = r.nums("node block header")?;
                    need(&r, &b, 4, "node block header")?;
                    if b[2] != 0 {
                        return Err(r.err("parametric node coordinates are not supported"));
                    }
                    // A tag line and a coordinate line per node.
                    let n = r.count(b[3], 2, "node block's node")?;
                    let mut tags = Vec::with_capacity(n);
                    for _ in 0..n {
                        let t: Vec<i64> = r.nums("node tag")?;
                        tags.push(*t.first().ok_or_else(|| r.err("missing node tag"))?);
                    }
                    for tag in tags {
                        let c: Vec<f64> = r.nums("coordinates")?;
                        if c.len() < 3 {
                            return Err(r.err("expected x y z"));
                        }
                        if c[..3].iter().any(|v| !v.is_finite()) {
                            return Err(r.err(format!(
                                "node coordinates must be finite numbers, found {} {} {}",
                                c[0], c[1], c[2]
                            )));
                        }
                        tag_index.insert(tag, g.nodes.len() as u32);
                        g.nodes.push([c[0], c[1], c[2]]);
                    }
                }
                r.expect("$EndNodes")?;
            }
            "$Elements" => {
                let h: Vec<i64> = r.nums("element header")?;
                need(&r, &h, 4, "$Elements header")?;
                for _ in 0..r.count(h[0], 1, "element block")? {
                    let b: Vec<i64> = r.nums("element block header")?;
                    need(&r, &b, 4, "element block header")?;
                    let n = r.count(b[3], 1, "element block's element")?;
                    let (dim, ent, ty) = (b[0] as i32, b[1], b[2]);
                    let nn = match ty {
                        5 => 8,
                        4 => 4,
                        3 => 4,
                        2 => 3,
                        1 => 2,
                        15 => 1,
                        _ => return Err(r.err(format!("unsupported element type {ty}: use first-order hex8 (5), tet4 (4), quad4 (3), tri3 (2), lines (1) or points (15)"))),
                    };
                    let mut low = Vec::new();
                    for _ in 0..n {
                        let v: Vec<i64> = r.nums("element")?;
                        if v.len() < nn + 1 {
                            return Err(r.err(format!("element of type {ty} needs {nn} nodes")));
                        }
                        let mut idx = [0u32; 8];
                        for k in 0..nn {
                            idx[k] = *tag_index
                                .get(&v[1 + k])
                                .ok_or_else(|| r.err(format!("unknown node tag {}", v[1 + k])))?;
                        }
                        match ty {
                            5 => g.volumes.push((ent, orient_hex(idx, &g.nodes))),
                            4 => {
                                tets += 1;
                                let [a, b, c, d] = [idx[0], idx[1], idx[2], idx[3]];
                                g.volumes
                                    .push((ent, orient_hex([a, b, c, c, d, d, d, d], &g.nodes)));
                            }
                            3 => g.surfaces.push((ent, [idx[0], idx[1], idx[2], idx[3]])),
                            2 => g.surfaces.push((ent, [idx[0], idx[1], idx[2], idx[2]])),
                            _ => low.extend_from_slice(&idx[..nn]),
                        }
                    }
                    if !low.is_empty() {
                        g.low_dim.push((dim, ent, low));
                    }
                }
                r.expect("$EndElements")?;
            }
            s if s.starts_with('$') => {
                // Skip unknown sections ($NodeData, $Periodic, ...).
                let end = format!("$End{}", &s[1..]);
                loop {
                    if r.next()? == end {
                        break;
                    }
                }
            }
            other => return Err(r.err(format!("expected a section header, found '{other}'"))),
        }
    }
    if !seen_format {
        return Err(StructureError::Gmsh {
            path: path.to_path_buf(),
            line: 1,
            reason: "missing $MeshFormat".into(),
        });
    }
    if tets > 0 {
        g.warnings.push(format!(
            "{}: {tets} tet4 elements imported as degenerate one-point hexahedra; they are overly stiff and \
             poorly hourglass-controlled, prefer hexahedral meshes",
            path.display()
        ));
    }
    Ok(g)
}

/// Reverses a hexahedron with negative volume (mirror-numbered input).
fn orient_hex(h: [u32; 8], nodes: &[[f64; 3]]) -> [u32; 8] {
    let p = h.map(|n| nodes[n as usize]);
    let v = hex_volume(&p.map(|q| q[0]), &p.map(|q| q[1]), &p.map(|q| q[2]));
    if v < 0.0 {
        if h[2] == h[3] && h[4] == h[7] {
            // degenerate tet [a, b, c, c, d, ...] → [a, c, b, b, d, ...]
            [h[0], h[2], h[1], h[1], h[4], h[5], h[6], h[7]]
        } else {
            [h[0], h[3], h[2], h[1], h[4], h[7], h[6], h[5]]
        }
    } else {
        h
    }
}

impl GmshFile {
    fn group_name(&self, dim: i32, tag: i64) -> String {
        self.physical_names
            .get(&(dim, tag))
            .cloned()
            .unwrap_or_else(|| format!("physical_{dim}_{tag}"))
    }

    /// Names of the physical volumes.
    pub fn volume_names(&self) -> Vec<String> {
        let tags: BTreeSet<i64> = self
            .entity_physicals
            .iter()
            .filter(|((d, _), _)| *d == 3)
            .flat_map(|(_, p)| p.iter().copied())
            .collect();
        tags.into_iter().map(|t| self.group_name(3, t)).collect()
    }

    /// The mesh of one part: the elements of physical volume `volume` (all volume elements when
    /// `None`), renumbered, with the physical groups restricted to its nodes as sets.
    pub fn part_mesh(&self, volume: Option<&str>) -> Result<Mesh, StructureError> {
        let in_group = |dim: i32, ent: i64, want: Option<&str>| -> bool {
            match want {
                None => true,
                Some(name) => self
                    .entity_physicals
                    .get(&(dim, ent))
                    .is_some_and(|ps| ps.iter().any(|&p| self.group_name(dim, p) == name)),
            }
        };
        let elems: Vec<[u32; 8]> = self
            .volumes
            .iter()
            .filter(|(e, _)| in_group(3, *e, volume))
            .map(|(_, h)| *h)
            .collect();
        if elems.is_empty() {
            return Err(StructureError::unknown(
                "physical volume (with elements)",
                volume.unwrap_or("<any>"),
                self.volume_names()
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .into_iter(),
            ));
        }
        let mut map: HashMap<u32, u32> = HashMap::new();
        let mut m = Mesh::default();
        for h in &elems {
            let mut e = [0u32; 8];
            for (k, &n) in h.iter().enumerate() {
                let id = *map.entry(n).or_insert_with(|| {
                    m.nodes.push(self.nodes[n as usize]);
                    (m.nodes.len() - 1) as u32
                });
                e[k] = id;
            }
            m.elements.push(e);
        }
        // Physical surfaces → segment sets (+ node sets of the same name).
        let mut seg_groups: BTreeMap<String, Vec<[u32; 4]>> = BTreeMap::new();
        for (ent, s) in &self.surfaces {
            let Some(ps) = self.entity_physicals.get(&(2, *ent)) else {
                continue;
            };
            let Some(local) = s
                .iter()
                .map(|n| map.get(n).copied())
                .collect::<Option<Vec<u32>>>()
            else {
                continue;
            };
            for &p in ps {
                seg_groups
                    .entry(self.group_name(2, p))
                    .or_default()
                    .push([local[0], local[1], local[2], local[3]]);
            }
        }
        for (name, mut segs) in seg_groups {
            m.orient_segments(&mut segs);
            m.push_segment_set(&name, segs);
        }
        // Physical points, curves and volumes → node sets.
        let mut node_groups: BTreeMap<String, BTreeSet<u32>> = BTreeMap::new();
        for (dim, ent, nodes) in &self.low_dim {
            if let Some(ps) = self.entity_physicals.get(&(*dim, *ent)) {
                for &p in ps {
                    let set = node_groups.entry(self.group_name(*dim, p)).or_default();
                    set.extend(nodes.iter().filter_map(|n| map.get(n).copied()));
                }
            }
        }
        for (ent, h) in &self.volumes {
            if let Some(ps) = self.entity_physicals.get(&(3, *ent)) {
                for &p in ps {
                    let set = node_groups.entry(self.group_name(3, p)).or_default();
                    set.extend(h.iter().filter_map(|n| map.get(n).copied()));
                }
            }
        }
        for (name, nodes) in node_groups {
            if nodes.is_empty() || m.node_set(&name).is_some() {
                continue;
            }
            m.node_sets.push(NodeSet {
                name,
                nodes: nodes.into_iter().collect(),
            });
        }
        m.add_all_node_set();
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";

    fn parse_err(text: &str) -> String {
        parse_msh(text, Path::new("m.msh"))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn counts_the_file_cannot_hold_are_located_errors_not_allocations() {
        // A header that claims 10^12 nodes in a block (once: an allocation of 8 TB, an abort).
        let e = parse_err(&format!(
            "{HEAD}$Nodes\n1 1000000000000 1 1000000000000\n3 1 0 1000000000000\n1\n0 0 0\n$EndNodes\n"
        ));
        assert!(
            e.starts_with(
                "m.msh: line 6: node block's node count 1000000000000 is more than the file holds"
            ),
            "{e}"
        );
        let e = parse_err(&format!("{HEAD}$Nodes\n1 1 1 1\n3 1 0 -1\n$EndNodes\n"));
        assert!(
            e.contains("line 6: negative node block's node count -1"),
            "{e}"
        );
        let e = parse_err(&format!(
            "{HEAD}$Nodes\n1000000000000 1 1 1\n3 1 0 1\n1\n0 0 0\n$EndNodes\n"
        ));
        assert!(e.contains("line 5: node block count 1000000000000"), "{e}");
        let e = parse_err(&format!(
            "{HEAD}$Nodes\n1 1 1 1\n3 1 0 1\n1\n0 0 0\n$EndNodes\n$Elements\n1 1 1 1\n3 1 5 99999999999\n$EndElements\n"
        ));
        assert!(
            e.contains("line 12: element block's element count 99999999999"),
            "{e}"
        );
    }
}
