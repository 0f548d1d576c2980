//! Phase 1b: the user's named sets ([`SetSpec`]), after the meshes' own `"part.set"` sets.
//!
//! A set is picked by ids (part-local, as in the part's mesh), by a box, by a plane with a
//! tolerance, by a part's whole surface, or as the intersection of other sets of its kind. All
//! geometric tests use the initial configuration. Segments are exterior element faces (outward
//! oriented, as the meshers' sets); a face is in a box or plane set when all its nodes are.

use std::collections::BTreeSet;

use super::super::error::StructureError;
use super::super::mesh::{dot, sub};
use super::super::model::{SetKind, SetSelector, SetSpec, StructureBuilder};
use super::super::state::Topology;

/// Adds the builder's sets to the topology, in order (a set may intersect the sets before it).
pub(super) fn define(b: &StructureBuilder, topo: &mut Topology) -> Result<(), StructureError> {
    for spec in &b.sets {
        if topo.node_sets.contains_key(&spec.name)
            || topo.segment_sets.contains_key(&spec.name)
            || topo.element_sets.contains_key(&spec.name)
        {
            return Err(StructureError::invalid(
                format!("set '{}'", spec.name),
                "a set of that name exists already",
            ));
        }
        let what = || format!("set '{}'", spec.name);
        match spec.kind {
            SetKind::Nodes => {
                let nodes = select_nodes(b, topo, spec)?;
                if nodes.is_empty() {
                    return Err(StructureError::invalid(what(), "selects no node"));
                }
                topo.node_sets.insert(spec.name.clone(), nodes);
            }
            SetKind::Elements => {
                let elements = select_elements(topo, spec)?;
                if elements.is_empty() {
                    return Err(StructureError::invalid(what(), "selects no element"));
                }
                topo.element_sets.insert(spec.name.clone(), elements);
            }
            SetKind::Segments => {
                let segments = select_segments(b, topo, spec)?;
                if segments.is_empty() {
                    return Err(StructureError::invalid(what(), "selects no segment"));
                }
                // The nodes of the faces, as the meshers' face sets have (loads and contacts on a
                // surface also address its nodes).
                let nodes: BTreeSet<u32> = segments.iter().flatten().copied().collect();
                topo.segment_sets.insert(spec.name.clone(), segments);
                topo.node_sets
                    .entry(spec.name.clone())
                    .or_insert_with(|| nodes.into_iter().collect());
            }
        }
    }
    Ok(())
}

/// The global node range of `part` (all parts for `None`).
fn node_ranges(
    topo: &Topology,
    part: Option<&str>,
) -> Result<Vec<std::ops::Range<usize>>, StructureError> {
    Ok(match part {
        None => topo.parts.iter().map(|p| p.nodes.clone()).collect(),
        Some(name) => vec![topo.parts[part_index(topo, name)?].nodes.clone()],
    })
}

fn part_index(topo: &Topology, name: &str) -> Result<usize, StructureError> {
    topo.parts
        .iter()
        .position(|p| p.name == name)
        .ok_or_else(|| {
            StructureError::unknown("part", name, topo.parts.iter().map(|p| p.name.as_str()))
        })
}

/// Whether `x` lies in the box or on the plane of `sel` (`None`: the selector is not geometric).
fn inside(sel: &SetSelector, x: [f64; 3]) -> Option<bool> {
    match sel {
        SetSelector::Box { min_m, max_m, .. } => {
            Some((0..3).all(|k| x[k] >= min_m[k] && x[k] <= max_m[k]))
        }
        SetSelector::Plane {
            point_m,
            normal,
            tolerance_m,
            ..
        } => {
            let l = dot(*normal, *normal).sqrt();
            Some((dot(sub(x, *point_m), *normal) / l).abs() <= *tolerance_m)
        }
        _ => None,
    }
}

fn check_geometry(spec: &SetSpec) -> Result<(), StructureError> {
    let bad = |reason: &str| {
        Err(StructureError::invalid(
            format!("set '{}'", spec.name),
            reason,
        ))
    };
    match &spec.select {
        SetSelector::Box { min_m, max_m, .. } if (0..3).any(|k| !(min_m[k] <= max_m[k])) => {
            bad("the box's min_m must not exceed its max_m")
        }
        SetSelector::Plane {
            normal,
            tolerance_m,
            ..
        } if !(dot(*normal, *normal) > 0.0) || !(*tolerance_m >= 0.0) => {
            bad("the plane needs a non-zero normal and a tolerance_m ≥ 0")
        }
        _ => Ok(()),
    }
}

fn select_nodes(
    b: &StructureBuilder,
    topo: &Topology,
    spec: &SetSpec,
) -> Result<Vec<u32>, StructureError> {
    check_geometry(spec)?;
    let sel = &spec.select;
    Ok(match sel {
        SetSelector::Ids { part, ids } => {
            let r = topo.parts[part_index(topo, part)?].nodes.clone();
            global_ids(spec, part, "node", r, ids)?
        }
        SetSelector::Box { part, .. } | SetSelector::Plane { part, .. } => {
            let mut out = Vec::new();
            for r in node_ranges(topo, part.as_deref())? {
                for n in r {
                    if inside(sel, topo.pos0[n]) == Some(true) {
                        out.push(n as u32);
                    }
                }
            }
            out
        }
        SetSelector::Surface { part } => {
            let mut s: BTreeSet<u32> = BTreeSet::new();
            for seg in part_surface(b, topo, part)? {
                s.extend(seg);
            }
            s.into_iter().collect()
        }
        SetSelector::Intersection { sets } => {
            intersect(spec, sets, |name| topo.node_set(name).map(|v| v.to_vec()))?
        }
    })
}

fn select_elements(topo: &Topology, spec: &SetSpec) -> Result<Vec<u32>, StructureError> {
    check_geometry(spec)?;
    let sel = &spec.select;
    let centroid = |e: usize| topo.initial_centroid(e);
    let ranges = |part: &Option<String>| -> Result<Vec<std::ops::Range<usize>>, StructureError> {
        Ok(match part {
            None => topo.parts.iter().map(|p| p.elements.clone()).collect(),
            Some(name) => vec![topo.parts[part_index(topo, name)?].elements.clone()],
        })
    };
    Ok(match sel {
        SetSelector::Ids { part, ids } => {
            let r = topo.parts[part_index(topo, part)?].elements.clone();
            global_ids(spec, part, "element", r, ids)?
        }
        // An element is in a box by its centroid; a plane takes the elements it cuts.
        SetSelector::Box { part, .. } => {
            let mut out = Vec::new();
            for r in ranges(part)? {
                out.extend(
                    r.filter(|&e| inside(sel, centroid(e)) == Some(true))
                        .map(|e| e as u32),
                );
            }
            out
        }
        SetSelector::Plane {
            part,
            point_m,
            normal,
            tolerance_m,
        } => {
            let l = dot(*normal, *normal).sqrt();
            let mut out = Vec::new();
            for r in ranges(part)? {
                for e in r {
                    let d = topo.conn[e]
                        .map(|n| dot(sub(topo.pos0[n as usize], *point_m), *normal) / l);
                    let (lo, hi) = d
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                            (a.min(x), b.max(x))
                        });
                    if lo <= *tolerance_m && hi >= -*tolerance_m {
                        out.push(e as u32);
                    }
                }
            }
            out
        }
        SetSelector::Surface { .. } => {
            return Err(StructureError::invalid(
                format!("set '{}'", spec.name),
                "an element set is picked by ids, box, plane or intersection",
            ))
        }
        SetSelector::Intersection { sets } => intersect(spec, sets, |name| {
            topo.element_sets.get(name).cloned().ok_or_else(|| {
                StructureError::unknown(
                    "element set",
                    name,
                    topo.element_sets.keys().map(String::as_str),
                )
            })
        })?,
    })
}

fn select_segments(
    b: &StructureBuilder,
    topo: &Topology,
    spec: &SetSpec,
) -> Result<Vec<[u32; 4]>, StructureError> {
    check_geometry(spec)?;
    let sel = &spec.select;
    Ok(match sel {
        SetSelector::Surface { part } => part_surface(b, topo, part)?,
        SetSelector::Box { part, .. } | SetSelector::Plane { part, .. } => {
            let parts: Vec<String> = match part {
                Some(p) => vec![p.clone()],
                None => topo.parts.iter().map(|p| p.name.clone()).collect(),
            };
            let mut out = Vec::new();
            for p in &parts {
                out.extend(part_surface(b, topo, p)?.into_iter().filter(|seg| {
                    seg.iter()
                        .all(|&n| inside(sel, topo.pos0[n as usize]) == Some(true))
                }));
            }
            out
        }
        SetSelector::Ids { .. } => {
            return Err(StructureError::invalid(
                format!("set '{}'", spec.name),
                "a segment set is picked by box, plane, surface or intersection, not by ids",
            ))
        }
        SetSelector::Intersection { sets } => {
            // Faces compared by their nodes, whatever their order.
            let key = |s: &[u32; 4]| {
                let mut k = *s;
                k.sort_unstable();
                k
            };
            if sets.len() < 2 {
                return Err(StructureError::invalid(
                    format!("set '{}'", spec.name),
                    "an intersection needs two sets or more",
                ));
            }
            let first = topo.segment_set(&sets[0])?;
            let mut keep: Vec<[u32; 4]> = first.clone();
            for name in &sets[1..] {
                let other: BTreeSet<[u32; 4]> = topo.segment_set(name)?.iter().map(key).collect();
                keep.retain(|s| other.contains(&key(s)));
            }
            keep
        }
    })
}

/// The exterior faces of `part` (global node ids, outward).
fn part_surface(
    b: &StructureBuilder,
    topo: &Topology,
    part: &str,
) -> Result<Vec<[u32; 4]>, StructureError> {
    let pi = part_index(topo, part)?;
    let n0 = topo.parts[pi].nodes.start as u32;
    Ok(b.parts[pi]
        .mesh
        .exterior_faces()
        .into_iter()
        .map(|(f, _)| f.map(|n| n + n0))
        .collect())
}

/// The global indices of the part-local `ids` in the part's global range `r` (sorted, unique);
/// an id beyond the part is an error naming it.
fn global_ids(
    spec: &SetSpec,
    part: &str,
    what: &str,
    r: std::ops::Range<usize>,
    ids: &[u32],
) -> Result<Vec<u32>, StructureError> {
    let mut out = BTreeSet::new();
    for &id in ids {
        let g = r.start + id as usize;
        if g >= r.end {
            return Err(StructureError::invalid(
                format!("set '{}'", spec.name),
                format!(
                    "{what} id {id} is not in part '{part}' (it has {what}s 0 to {})",
                    r.len().saturating_sub(1)
                ),
            ));
        }
        out.insert(g as u32);
    }
    Ok(out.into_iter().collect())
}

/// The members common to every set of `sets` (at least two), sorted.
fn intersect(
    spec: &SetSpec,
    sets: &[String],
    get: impl Fn(&str) -> Result<Vec<u32>, StructureError>,
) -> Result<Vec<u32>, StructureError> {
    if sets.len() < 2 {
        return Err(StructureError::invalid(
            format!("set '{}'", spec.name),
            "an intersection needs two sets or more",
        ));
    }
    let mut keep: BTreeSet<u32> = get(&sets[0])?.into_iter().collect();
    for name in &sets[1..] {
        let other: BTreeSet<u32> = get(name)?.into_iter().collect();
        keep.retain(|n| other.contains(n));
    }
    Ok(keep.into_iter().collect())
}
