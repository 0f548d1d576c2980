//! Parametric hexahedral meshers: blocks, solid cylinders (O-grid), stepped shafts and tubes, so
//! hammer parts need no external mesher. Cylinders and tubes have their axis along +z from z = 0 to z = length.
//!
//! Named sets (segment set and node set of the same name): block `xmin xmax ymin ymax zmin zmax`;
//! cylinder `outer zmin zmax`; shaft `outer zmin zmax steps` (and the node set `axis`); tube `outer inner zmin zmax`; every mesh has the node set `all`.

use super::error::StructureError;
use super::mesh::{Mesh, NodeSet};

/// The most hexahedra one generated mesh may have: larger divisions are refused before anything
/// is allocated (ten million one-point hexahedra already take gigabytes and hours to step).
pub const MAX_MESH_ELEMENTS: u128 = 10_000_000;

/// A rectangular block `[0, size]` with `divisions` hexes per direction.
pub fn block(size_m: [f64; 3], divisions: [usize; 3]) -> Result<Mesh, StructureError> {
    check_positive("block size_m", &size_m)?;
    check_divisions("block divisions", &divisions)?;
    let [nx, ny, nz] = divisions;
    check_size("block divisions", nx as u128 * ny as u128 * nz as u128)?;
    let id = |i: usize, j: usize, k: usize| ((k * (ny + 1) + j) * (nx + 1) + i) as u32;
    let mut m = Mesh::default();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                m.nodes.push([
                    size_m[0] * i as f64 / nx as f64,
                    size_m[1] * j as f64 / ny as f64,
                    size_m[2] * k as f64 / nz as f64,
                ]);
            }
        }
    }
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                m.elements.push([
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ]);
            }
        }
    }
    let names = [
        ("xmin", 0, -1.0),
        ("xmax", 0, 1.0),
        ("ymin", 1, -1.0),
        ("ymax", 1, 1.0),
        ("zmin", 2, -1.0),
        ("zmax", 2, 1.0),
    ];
    for (name, axis, sign) in names {
        m.add_face_sets_where(name, |_, n| n[axis] * sign > 0.99);
    }
    m.add_all_node_set();
    Ok(m)
}

/// The O-grid core's half-width over the radius of a [`cylinder`], and a [`shaft`]'s default.
pub const CORE_FRACTION: f64 = 0.55;

/// A solid cylinder of `radius_m` and `length_m` meshed as an O-grid: a central square of
/// `core_divisions`² hexes (half-width 0.55·R, edges bulged towards the circle) surrounded by
/// `radial_divisions` rings; `4·core_divisions` elements around, `axial_divisions` along z.
pub fn cylinder(
    radius_m: f64,
    length_m: f64,
    core_divisions: usize,
    radial_divisions: usize,
    axial_divisions: usize,
) -> Result<Mesh, StructureError> {
    check_positive("cylinder radius_m/length_m", &[radius_m, length_m])?;
    check_divisions(
        "cylinder divisions",
        &[core_divisions, radial_divisions, axial_divisions],
    )?;
    let (n, r) = (core_divisions as u128, radial_divisions as u128);
    check_size(
        "cylinder divisions",
        (n * n + 4 * n * r) * axial_divisions as u128,
    )?;
    let (pts, quads, _) = o_grid(radius_m, CORE_FRACTION, core_divisions, radial_divisions);
    let mut m = extrude(&pts, &quads, length_m, axial_divisions);
    let tol = 1e-6 * radius_m;
    m.add_face_sets_where("outer", |c, nrm| {
        nrm[2].abs() < 0.5 && (c[0].hypot(c[1])) > 0.9 * radius_m - tol
    });
    add_end_sets(&mut m);
    m.add_all_node_set();
    Ok(m)
}

/// The 2D O-grid of a disc of `radius_m`: points, quads, and the outer ring's points in
/// counter-clockwise order (`4·core_divisions` of them, the first at −135°); the core's
/// half-width is `core_fraction·radius_m`.
fn o_grid(
    radius_m: f64,
    core_fraction: f64,
    core_divisions: usize,
    radial_divisions: usize,
) -> (Vec<[f64; 2]>, Vec<[u32; 4]>, Vec<u32>) {
    let n = core_divisions;
    let a = core_fraction * radius_m;
    // 2D O-grid: the core square with a mild bulge so the ring elements stay well shaped.
    let mut pts: Vec<[f64; 2]> = Vec::new();
    let mut quads: Vec<[u32; 4]> = Vec::new();
    let core_point = |i: usize, j: usize| -> [f64; 2] {
        let u = -1.0 + 2.0 * i as f64 / n as f64;
        let v = -1.0 + 2.0 * j as f64 / n as f64;
        // Blend towards a circle of radius a·√2·0.9 for the outermost square ring.
        let sq = [a * u, a * v];
        let r = (u * u + v * v).sqrt();
        if r == 0.0 {
            return sq;
        }
        let linf = u.abs().max(v.abs());
        let circ = [a * 1.15 * linf * u / r, a * 1.15 * linf * v / r];
        let w = 0.35 * linf;
        [
            sq[0] * (1.0 - w) + circ[0] * w,
            sq[1] * (1.0 - w) + circ[1] * w,
        ]
    };
    for j in 0..=n {
        for i in 0..=n {
            pts.push(core_point(i, j));
        }
    }
    let cid = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            quads.push([cid(i, j), cid(i + 1, j), cid(i + 1, j + 1), cid(i, j + 1)]);
        }
    }
    // Boundary of the core traversed counter-clockwise, 4n points.
    let mut ring0: Vec<u32> = Vec::with_capacity(4 * n);
    for i in 0..n {
        ring0.push(cid(i, 0));
    }
    for j in 0..n {
        ring0.push(cid(n, j));
    }
    for i in (1..=n).rev() {
        ring0.push(cid(i, n));
    }
    for j in (1..=n).rev() {
        ring0.push(cid(0, j));
    }
    let m4 = 4 * n;
    let mut prev = ring0.clone();
    for layer in 1..=radial_divisions {
        let t = layer as f64 / radial_divisions as f64;
        let mut cur = Vec::with_capacity(m4);
        for (k, &p0) in ring0.iter().enumerate() {
            let p = pts[p0 as usize];
            // Circle point at the same angle-parameter (uniform in angle).
            let theta0 =
                (-0.75 * std::f64::consts::PI) + 2.0 * std::f64::consts::PI * k as f64 / m4 as f64;
            let c = [radius_m * theta0.cos(), radius_m * theta0.sin()];
            pts.push([p[0] + (c[0] - p[0]) * t, p[1] + (c[1] - p[1]) * t]);
            cur.push((pts.len() - 1) as u32);
        }
        for k in 0..m4 {
            let k1 = (k + 1) % m4;
            quads.push([prev[k], prev[k1], cur[k1], cur[k]]);
        }
        prev = cur;
    }
    (pts, quads, prev)
}

/// One section of a [`shaft`]: a cylinder of `radius_m`, `length_m` long, `axial_divisions`
/// elements along z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShaftSection {
    /// Radius [m].
    pub radius_m: f64,
    /// Length [m].
    pub length_m: f64,
    /// Elements along z.
    pub axial_divisions: usize,
}

/// A stepped solid shaft along +z — a piston with its stems and collar, a spool with its lands:
/// `sections` stacked from z = 0 upwards, each a solid cylinder of its own radius.
///
/// The cross-section is the O-grid of [`cylinder`] at the smallest radius (`core_divisions`,
/// `radial_divisions`, the core's half-width `core_fraction` of that radius; [`cylinder`]'s is
/// [`CORE_FRACTION`]), with one more ring of elements for every larger radius, present only in
/// the sections that reach it, so the mesh is conforming across every shoulder. Surface nodes
/// lie on the circles at the same angles as [`cylinder`]'s (a regular `4·core_divisions`-gon;
/// with `core_divisions` even they coincide with a [`tube`] of `4·core_divisions` divisions).
///
/// Named sets: `outer` (the radial faces), `zmin`, `zmax` (the end faces), `steps` (the
/// shoulder faces between sections, facing up or down), `all`, and with an even
/// `core_divisions` the node set `axis` (the nodes on the axis, one per axial plane).
pub fn shaft(
    sections: &[ShaftSection],
    core_divisions: usize,
    radial_divisions: usize,
    core_fraction: f64,
) -> Result<Mesh, StructureError> {
    check_shaft(sections, core_divisions, radial_divisions, core_fraction)?;
    // Distinct radii, smallest first: level 0 is the O-grid, level k the ring out to radii[k].
    let mut radii: Vec<f64> = sections.iter().map(|s| s.radius_m).collect();
    radii.sort_by(f64::total_cmp);
    radii.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    let level_of = |r: f64| {
        radii
            .iter()
            .position(|&x| (x - r).abs() <= 1e-9 * x)
            .unwrap_or(0)
    };
    let (mut pts, mut quads, ring) =
        o_grid(radii[0], core_fraction, core_divisions, radial_divisions);
    let mut quad_level = vec![0usize; quads.len()];
    let m4 = ring.len();
    let mut prev = ring;
    for (level, &r) in radii.iter().enumerate().skip(1) {
        let mut cur = Vec::with_capacity(m4);
        for k in 0..m4 {
            let theta =
                (-0.75 * std::f64::consts::PI) + 2.0 * std::f64::consts::PI * k as f64 / m4 as f64;
            pts.push([r * theta.cos(), r * theta.sin()]);
            cur.push((pts.len() - 1) as u32);
        }
        for k in 0..m4 {
            let k1 = (k + 1) % m4;
            quads.push([prev[k], prev[k1], cur[k1], cur[k]]);
            quad_level.push(level);
        }
        prev = cur;
    }
    // Counter-clockwise quads (as `extrude`), so bottom-then-top gives positive hex volumes.
    for q in &mut quads {
        let p = |i: usize| pts[q[i] as usize];
        let area: f64 = (0..4)
            .map(|i| {
                let (a, b) = (p(i), p((i + 1) % 4));
                a[0] * b[1] - b[0] * a[1]
            })
            .sum();
        if area < 0.0 {
            *q = [q[0], q[3], q[2], q[1]];
        }
    }
    // Axial planes and the level of each section; nodes are made on first use, so a plane
    // holds only the points of the elements beside it.
    let mut plane_z = vec![0.0];
    let mut layers: Vec<(usize, usize)> = Vec::new(); // (lower plane, section level)
    for s in sections {
        let z0 = *plane_z.last().unwrap_or(&0.0);
        let level = level_of(s.radius_m);
        for k in 1..=s.axial_divisions {
            layers.push((plane_z.len() - 1, level));
            plane_z.push(z0 + s.length_m * k as f64 / s.axial_divisions as f64);
        }
    }
    let np = pts.len();
    let mut id = vec![u32::MAX; np * plane_z.len()];
    let mut m = Mesh::default();
    let mut node = |m: &mut Mesh, plane: usize, pt: u32| -> u32 {
        let slot = &mut id[plane * np + pt as usize];
        if *slot == u32::MAX {
            let p = pts[pt as usize];
            m.nodes.push([p[0], p[1], plane_z[plane]]);
            *slot = (m.nodes.len() - 1) as u32;
        }
        *slot
    };
    for &(plane, level) in &layers {
        for (q, &ql) in quads.iter().zip(&quad_level) {
            if ql > level {
                continue;
            }
            let mut conn = [0u32; 8];
            for i in 0..4 {
                conn[i] = node(&mut m, plane, q[i]);
                conn[i + 4] = node(&mut m, plane + 1, q[i]);
            }
            m.elements.push(conn);
        }
    }
    add_shaft_sets(&mut m, *plane_z.last().unwrap_or(&0.0), radii[0]);
    Ok(m)
}

/// Refuses a shaft without sections, with a non-positive size or division, or too large.
fn check_shaft(
    sections: &[ShaftSection],
    core_divisions: usize,
    radial_divisions: usize,
    core_fraction: f64,
) -> Result<(), StructureError> {
    if !(0.2..=0.65).contains(&core_fraction) {
        return Err(StructureError::invalid(
            "shaft core_fraction",
            format!("must be between 0.2 and 0.65 (the core's half-width over the smallest radius), got {core_fraction}"),
        ));
    }
    if sections.is_empty() || sections.len() > 1000 {
        return Err(StructureError::invalid(
            "shaft sections",
            format!("need 1 to 1000 sections, got {}", sections.len()),
        ));
    }
    for (i, s) in sections.iter().enumerate() {
        check_positive(
            &format!("shaft section {} radius_m/length_m", i + 1),
            &[s.radius_m, s.length_m],
        )?;
        check_divisions(
            &format!("shaft section {} axial_divisions", i + 1),
            &[s.axial_divisions],
        )?;
    }
    check_divisions("shaft divisions", &[core_divisions, radial_divisions])?;
    // Upper bound: every section at the full cross-section (one ring per further section).
    let (n, r) = (core_divisions as u128, radial_divisions as u128);
    let rings = sections.len() as u128 - 1;
    let axial: u128 = sections.iter().map(|s| s.axial_divisions as u128).sum();
    check_size("shaft divisions", (n * n + 4 * n * (r + rings)) * axial)?;
    Ok(())
}

/// The named sets of a shaft `length` long whose smallest radius is `r_min`.
fn add_shaft_sets(m: &mut Mesh, length: f64, r_min: f64) {
    let tol = 1e-9 * length;
    m.add_face_sets_where("outer", |_, n| n[2].abs() < 0.5);
    m.add_face_sets_where("zmin", |c, n| n[2] < -0.99 && c[2] < tol);
    m.add_face_sets_where("zmax", |c, n| n[2] > 0.99 && c[2] > length - tol);
    m.add_face_sets_where("steps", |c, n| {
        n[2].abs() > 0.99 && c[2] >= tol && c[2] <= length - tol
    });
    m.add_all_node_set();
    // The nodes on the axis (one per plane; with an even `core_divisions` the O-grid has them):
    // where a load or a stop on a guided rigid shaft needs one point, not every node.
    let axis: Vec<u32> = (0..m.nodes.len() as u32)
        .filter(|&i| {
            let p = m.nodes[i as usize];
            p[0].hypot(p[1]) <= 1e-9 * r_min
        })
        .collect();
    if !axis.is_empty() {
        m.node_sets.push(NodeSet {
            name: "axis".into(),
            nodes: axis,
        });
    }
}

/// How a [`shaft`]'s rings of elements are laid out over its sections.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShaftRings {
    /// The O-grid at the smallest radius and one ring per larger radius through every section
    /// that reaches it ([`shaft`]): a shoulder a few millimetres high becomes a ring that thin
    /// along the whole section, and it sets the stable step.
    #[default]
    Through,
    /// Every section spreads its rings evenly from the core to its own radius, with the fewest
    /// rings its shoulders need ([`shaft_graded`]): the thin shoulder rings are only on the
    /// shoulder faces, so the stable step is set by the sections' ring thickness.
    Graded,
}

/// A stepped shaft as [`shaft`] (same surface nodes at the same angles, the same named sets and
/// volume), with its rings laid out per section ([`ShaftRings::Graded`]):
///
/// - consecutive sections of equal radius are one *group*; a group's ring count is
///   `radial_divisions + d`, with `d = 0` if no neighbouring group is thinner and otherwise one
///   more than the largest `d` of its thinner neighbours, so a group has more rings than each
///   thinner neighbour and the mesh stays conforming at every shoulder;
/// - inside a group the rings divide the way from the core (the O-grid core of the smallest
///   radius) to the group's surface evenly, except that a group with a shoulder makes its outer
///   ring thicker by as much as the shoulder is thinner than the others (`2·t − h_s`), so the
///   elements on the shoulder are on average as thick as the rest;
/// - on a shoulder plane between a thinner group (`n_a` rings, radius `R_a`) and a thicker one
///   (`n_b`, `R_b`) the first `n_a` rings divide the way to `R_a` and the other `n_b − n_a` the
///   shoulder from `R_a` to `R_b`: only the elements next to the shoulder have one thin face.
///
/// REF-200's piston (Ø65, Ø68.4, Ø61.6 with two rings) has 1.7 mm rings through its collar and
/// front stem in [`shaft`], 4–7 mm rings here.
pub fn shaft_graded(
    sections: &[ShaftSection],
    core_divisions: usize,
    radial_divisions: usize,
    core_fraction: f64,
) -> Result<Mesh, StructureError> {
    check_shaft(sections, core_divisions, radial_divisions, core_fraction)?;
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    // Groups of consecutive sections of one radius, and the group of each section.
    let mut group_radius: Vec<f64> = Vec::new();
    let mut group_of = Vec::with_capacity(sections.len());
    for s in sections {
        match group_radius.last() {
            Some(&r) if same(r, s.radius_m) => {}
            _ => group_radius.push(s.radius_m),
        }
        group_of.push(group_radius.len() - 1);
    }
    let ng = group_radius.len();
    // d per group, thinnest groups first (each group's thinner neighbours are settled before it).
    let mut order: Vec<usize> = (0..ng).collect();
    order.sort_by(|&a, &b| group_radius[a].total_cmp(&group_radius[b]));
    let mut depth = vec![0usize; ng];
    for &g in &order {
        let r = group_radius[g];
        let thinner = [g.checked_sub(1), (g + 1 < ng).then_some(g + 1)];
        depth[g] = thinner
            .into_iter()
            .flatten()
            .filter(|&nb| group_radius[nb] < r && !same(group_radius[nb], r))
            .map(|nb| depth[nb] + 1)
            .max()
            .unwrap_or(0);
    }
    let rings: Vec<usize> = depth.iter().map(|d| radial_divisions + d).collect();
    let r_min = group_radius.iter().copied().fold(f64::INFINITY, f64::min);
    let (core_pts, core_quads, ring0) = o_grid(r_min, core_fraction, core_divisions, 0);
    let m4 = ring0.len();
    let r_core = ring0
        .iter()
        .map(|&i| core_pts[i as usize][0].hypot(core_pts[i as usize][1]))
        .sum::<f64>()
        / m4 as f64;
    // Share of the way from the core to the surface inside ring c of group g. A group with a
    // shoulder (lowest h_s) gives its outer ring the thickness 2·t − h_s and the others t, so
    // the element on the shoulder, one face h_s thick, is as thick on average as the rest:
    // (n − 1)·t + 2·t − h_s = W gives t = (W + h_s)/(n + 1).
    let inner_share: Vec<f64> = (0..ng)
        .map(|g| {
            let n = rings[g] as f64;
            let r = group_radius[g];
            let shoulder = [g.checked_sub(1), (g + 1 < ng).then_some(g + 1)]
                .into_iter()
                .flatten()
                .map(|nb| r - group_radius[nb])
                .filter(|&h| h > 0.0)
                .fold(f64::INFINITY, f64::min);
            let w = r - r_core;
            if rings[g] < 2 || !(shoulder < w / n) || !(w > 0.0) {
                1.0 / n
            } else {
                (1.0 + shoulder / w) / (n + 1.0)
            }
        })
        .collect();
    let share = |g: usize, c: usize| {
        if c >= rings[g] {
            1.0
        } else {
            c as f64 * inner_share[g]
        }
    };
    let angle = |k: usize| {
        let theta =
            (-0.75 * std::f64::consts::PI) + 2.0 * std::f64::consts::PI * k as f64 / m4 as f64;
        [theta.cos(), theta.sin()]
    };
    // Axial planes; each layer of elements is (lower plane, group).
    let mut plane_z = vec![0.0];
    let mut layers: Vec<(usize, usize)> = Vec::new();
    for (s, &g) in sections.iter().zip(&group_of) {
        let z0 = *plane_z.last().unwrap_or(&0.0);
        for k in 1..=s.axial_divisions {
            layers.push((plane_z.len() - 1, g));
            plane_z.push(z0 + s.length_m * k as f64 / s.axial_divisions as f64);
        }
    }
    let planes = plane_z.len();
    // The groups beside each plane: (thinner or only, thicker or same).
    let plane_groups: Vec<(usize, usize)> = (0..planes)
        .map(|p| {
            let below = p.checked_sub(1).map(|l| layers[l].1);
            let above = layers.get(p).map(|l| l.1);
            let (a, b) = match (below, above) {
                (Some(a), Some(b)) => (a, b),
                (Some(a), None) | (None, Some(a)) => (a, a),
                (None, None) => (0, 0),
            };
            if group_radius[a] <= group_radius[b] {
                (a, b)
            } else {
                (b, a)
            }
        })
        .collect();
    // Position of ring c (1..) at angle k on plane p.
    let ring_point = |p: usize, c: usize, k: usize| -> [f64; 2] {
        let (a, b) = plane_groups[p];
        let (na, ra) = (rings[a], group_radius[a]);
        let d = angle(k);
        let p0 = core_pts[ring0[k] as usize];
        if c <= na {
            let t = share(a, c);
            [
                p0[0] + (ra * d[0] - p0[0]) * t,
                p0[1] + (ra * d[1] - p0[1]) * t,
            ]
        } else {
            let (nb, rb) = (rings[b], group_radius[b]);
            let r = ra + (rb - ra) * (c - na) as f64 / (nb - na) as f64;
            [r * d[0], r * d[1]]
        }
    };
    let max_rings = rings.iter().copied().max().unwrap_or(radial_divisions);
    let nc = core_pts.len();
    // Node ids: the core points, then ring c ≥ 1 at angle k; made on first use.
    let slots = nc + max_rings * m4;
    let mut id = vec![u32::MAX; slots * planes];
    let mut m = Mesh::default();
    let mut node = |m: &mut Mesh, plane: usize, slot: usize| -> u32 {
        let entry = &mut id[plane * slots + slot];
        if *entry == u32::MAX {
            let q = if slot < nc {
                core_pts[slot]
            } else {
                let (c, k) = ((slot - nc) / m4 + 1, (slot - nc) % m4);
                ring_point(plane, c, k)
            };
            m.nodes.push([q[0], q[1], plane_z[plane]]);
            *entry = (m.nodes.len() - 1) as u32;
        }
        *entry
    };
    // Slot of ring c (0: the core's boundary) at angle k.
    let ring_slot = |c: usize, k: usize| {
        if c == 0 {
            ring0[k % m4] as usize
        } else {
            nc + (c - 1) * m4 + k % m4
        }
    };
    // The quads (node slots) of each group's cross-section: the core, then its rings.
    let group_quads: Vec<Vec<[usize; 4]>> = (0..ng)
        .map(|g| {
            let mut quads: Vec<[usize; 4]> =
                core_quads.iter().map(|q| q.map(|i| i as usize)).collect();
            for c in 1..=rings[g] {
                for k in 0..m4 {
                    quads.push([
                        ring_slot(c - 1, k),
                        ring_slot(c - 1, k + 1),
                        ring_slot(c, k + 1),
                        ring_slot(c, k),
                    ]);
                }
            }
            quads
        })
        .collect();
    for &(plane, g) in &layers {
        for &q in &group_quads[g] {
            let mut conn = [0u32; 8];
            for i in 0..4 {
                conn[i] = node(&mut m, plane, q[i]);
                conn[i + 4] = node(&mut m, plane + 1, q[i]);
            }
            // Counter-clockwise seen from +z (shoelace on the lower face), so the hex volume
            // is positive.
            let area: f64 = (0..4)
                .map(|i| {
                    let (a, b) = (
                        m.nodes[conn[i] as usize],
                        m.nodes[conn[(i + 1) % 4] as usize],
                    );
                    a[0] * b[1] - b[0] * a[1]
                })
                .sum();
            if area < 0.0 {
                conn = [
                    conn[0], conn[3], conn[2], conn[1], conn[4], conn[7], conn[6], conn[5],
                ];
            }
            m.elements.push(conn);
        }
    }
    add_shaft_sets(&mut m, *plane_z.last().unwrap_or(&0.0), r_min);
    Ok(m)
}

/// A tube (thick-walled cylinder) between `inner_radius_m` and `outer_radius_m`, `length_m` long:
/// `circumferential_divisions` × `radial_divisions` × `axial_divisions` hexes.
pub fn tube(
    inner_radius_m: f64,
    outer_radius_m: f64,
    length_m: f64,
    circumferential_divisions: usize,
    radial_divisions: usize,
    axial_divisions: usize,
) -> Result<Mesh, StructureError> {
    check_positive(
        "tube radii/length",
        &[inner_radius_m, outer_radius_m, length_m],
    )?;
    if outer_radius_m <= inner_radius_m {
        return Err(StructureError::invalid(
            "tube",
            format!("outer radius {outer_radius_m} m must exceed inner radius {inner_radius_m} m"),
        ));
    }
    check_divisions(
        "tube divisions",
        &[circumferential_divisions, radial_divisions, axial_divisions],
    )?;
    if circumferential_divisions < 3 {
        return Err(StructureError::invalid(
            "tube circumferential_divisions",
            "need at least 3",
        ));
    }
    let (nt, nr) = (circumferential_divisions, radial_divisions);
    check_size(
        "tube divisions",
        nt as u128 * nr as u128 * axial_divisions as u128,
    )?;
    let mut pts = Vec::new();
    for j in 0..=nr {
        let r = inner_radius_m + (outer_radius_m - inner_radius_m) * j as f64 / nr as f64;
        for k in 0..nt {
            let th = 2.0 * std::f64::consts::PI * k as f64 / nt as f64;
            pts.push([r * th.cos(), r * th.sin()]);
        }
    }
    let id = |j: usize, k: usize| (j * nt + k % nt) as u32;
    let mut quads = Vec::new();
    for j in 0..nr {
        for k in 0..nt {
            quads.push([id(j, k), id(j + 1, k), id(j + 1, k + 1), id(j, k + 1)]);
        }
    }
    let mut m = extrude(&pts, &quads, length_m, axial_divisions);
    let rmid = 0.5 * (inner_radius_m + outer_radius_m);
    m.add_face_sets_where("outer", |c, n| n[2].abs() < 0.5 && c[0].hypot(c[1]) > rmid);
    m.add_face_sets_where("inner", |c, n| n[2].abs() < 0.5 && c[0].hypot(c[1]) < rmid);
    add_end_sets(&mut m);
    m.add_all_node_set();
    Ok(m)
}

fn add_end_sets(m: &mut Mesh) {
    m.add_face_sets_where("zmin", |_, n| n[2] < -0.99);
    m.add_face_sets_where("zmax", |_, n| n[2] > 0.99);
}

/// Extrudes a 2D quad mesh along z into hexes; quads are re-oriented counter-clockwise.
fn extrude(pts: &[[f64; 2]], quads: &[[u32; 4]], length: f64, nz: usize) -> Mesh {
    let np = pts.len() as u32;
    let mut m = Mesh::default();
    for k in 0..=nz {
        let z = length * k as f64 / nz as f64;
        for p in pts {
            m.nodes.push([p[0], p[1], z]);
        }
    }
    for q in quads {
        let p = |i: usize| pts[q[i] as usize];
        // Shoelace: signed area of the quad.
        let mut area = 0.0;
        for i in 0..4 {
            let (a, b) = (p(i), p((i + 1) % 4));
            area += a[0] * b[1] - b[0] * a[1];
        }
        let q = if area < 0.0 {
            [q[0], q[3], q[2], q[1]]
        } else {
            *q
        };
        for k in 0..nz as u32 {
            let (b, t) = (k * np, (k + 1) * np);
            m.elements.push([
                q[0] + b,
                q[1] + b,
                q[2] + b,
                q[3] + b,
                q[0] + t,
                q[1] + t,
                q[2] + t,
                q[3] + t,
            ]);
        }
    }
    m
}

fn check_positive(what: &str, v: &[f64]) -> Result<(), StructureError> {
    if v.iter().all(|x| x.is_finite() && *x > 0.0) {
        Ok(())
    } else {
        Err(StructureError::invalid(
            what,
            format!("all values must be positive and finite, got {v:?}"),
        ))
    }
}

fn check_divisions(what: &str, v: &[usize]) -> Result<(), StructureError> {
    if v.iter().all(|&d| (1..=100_000).contains(&d)) {
        Ok(())
    } else {
        Err(StructureError::invalid(
            what,
            format!("divisions must be between 1 and 100000, got {v:?}"),
        ))
    }
}

/// Refuses a mesh of more than [`MAX_MESH_ELEMENTS`] hexahedra (before it is made).
fn check_size(what: &str, elements: u128) -> Result<(), StructureError> {
    if elements <= MAX_MESH_ELEMENTS {
        Ok(())
    } else {
        Err(StructureError::invalid(
            what,
            format!(
                "they make {elements} elements, more than the {MAX_MESH_ELEMENTS} one mesh may have"
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::mesh::{dot, quad_area_vector};

    /// Area of the regular `m`-gon inscribed in a circle of radius `r`.
    fn polygon_area(r: f64, m: usize) -> f64 {
        0.5 * m as f64 * r * r * (2.0 * std::f64::consts::PI / m as f64).sin()
    }

    /// Volume enclosed by a set of outward segments (planar quads): Σ (c·a)/3.
    fn enclosed_volume(m: &Mesh, segments: &[[u32; 4]]) -> f64 {
        segments
            .iter()
            .map(|s| {
                let p = m.segment_points(s);
                let c = [0, 1, 2].map(|k| 0.25 * (p[0][k] + p[1][k] + p[2][k] + p[3][k]));
                dot(c, quad_area_vector(p)) / 3.0
            })
            .sum()
    }

    /// A piston-like shaft (stem, collar, stem): its volume is the sections' polygon prisms,
    /// its shoulders have the polygon-annulus areas, facing down below the collar and up above
    /// it, and every node is used by an element.
    #[test]
    fn stepped_shaft_has_the_sections_volume_and_shoulder_areas() {
        let sections = [
            ShaftSection {
                radius_m: 0.0325,
                length_m: 0.13,
                axial_divisions: 5,
            },
            ShaftSection {
                radius_m: 0.0342,
                length_m: 0.125,
                axial_divisions: 4,
            },
            ShaftSection {
                radius_m: 0.0308,
                length_m: 0.13,
                axial_divisions: 5,
            },
        ];
        let m = shaft(&sections, 4, 2, CORE_FRACTION).unwrap();
        let m4 = 16;
        let expected: f64 = sections
            .iter()
            .map(|s| s.length_m * polygon_area(s.radius_m, m4))
            .sum();
        let all: Vec<[u32; 4]> = m.exterior_faces().into_iter().map(|f| f.0).collect();
        let v = enclosed_volume(&m, &all);
        assert!((v - expected).abs() < 1e-12 * expected, "{v} vs {expected}");
        let steps = &m.segment_set("steps").unwrap().segments;
        let (mut down, mut up) = (0.0, 0.0);
        for s in steps {
            let a = quad_area_vector(m.segment_points(s));
            if a[2] < 0.0 {
                down -= a[2];
            } else {
                up += a[2];
            }
        }
        let a_b = polygon_area(0.0342, m4) - polygon_area(0.0325, m4);
        let a_a = polygon_area(0.0342, m4) - polygon_area(0.0308, m4);
        assert!((down - a_b).abs() < 1e-12 * a_b, "{down} vs {a_b}");
        assert!((up - a_a).abs() < 1e-12 * a_a, "{up} vs {a_a}");
        let zmin: f64 = m
            .segment_set("zmin")
            .unwrap()
            .segments
            .iter()
            .map(|s| -quad_area_vector(m.segment_points(s))[2])
            .sum();
        assert!((zmin - polygon_area(0.0325, m4)).abs() < 1e-12);
        let mut used = vec![false; m.nodes.len()];
        for e in &m.elements {
            for &n in e {
                used[n as usize] = true;
            }
        }
        assert!(used.iter().all(|&u| u), "orphan nodes");
        // One axis node per plane: 5 + 4 + 5 layers → 15 planes.
        assert_eq!(m.node_set("axis").unwrap().nodes.len(), 15);
        // Elements: 5·(16 core + 2·16 rings + 2 shoulder rings·16) + 4·(… + 1 ring) …
        let per_layer = |rings: usize| 16 + 2 * 16 + rings * 16;
        assert_eq!(
            m.elements.len(),
            5 * per_layer(1) + 4 * per_layer(2) + 5 * per_layer(0)
        );
    }

    /// The refactored O-grid keeps the cylinder mesh as it was: a one-section shaft is the
    /// cylinder, node for node.
    #[test]
    fn one_section_shaft_is_the_cylinder() {
        let c = cylinder(0.02, 0.05, 2, 1, 2).unwrap();
        let s = shaft(
            &[ShaftSection {
                radius_m: 0.02,
                length_m: 0.05,
                axial_divisions: 2,
            }],
            2,
            1,
            CORE_FRACTION,
        )
        .unwrap();
        assert_eq!(c.elements.len(), s.elements.len());
        let mut a = c.nodes.clone();
        let mut b = s.nodes.clone();
        let key = |p: &[f64; 3]| (p[2], p[0], p[1]);
        a.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        b.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        for (x, y) in a.iter().zip(&b) {
            for k in 0..3 {
                assert!((x[k] - y[k]).abs() < 1e-15, "{x:?} vs {y:?}");
            }
        }
    }

    /// Bad sections are refused with the section's number.
    #[test]
    fn bad_shaft_sections_are_refused() {
        let e = shaft(
            &[
                ShaftSection {
                    radius_m: 0.02,
                    length_m: 0.05,
                    axial_divisions: 2,
                },
                ShaftSection {
                    radius_m: -0.01,
                    length_m: 0.05,
                    axial_divisions: 2,
                },
            ],
            2,
            1,
            CORE_FRACTION,
        )
        .unwrap_err();
        assert!(e.to_string().contains("section 2"), "{e}");
        assert!(shaft(&[], 2, 1, CORE_FRACTION).is_err());
        assert!(shaft_graded(&[], 2, 1, CORE_FRACTION).is_err());
        let one = [ShaftSection {
            radius_m: 0.02,
            length_m: 0.05,
            axial_divisions: 2,
        }];
        let e = shaft_graded(&one, 2, 1, 0.9).unwrap_err().to_string();
        assert!(e.contains("core_fraction"), "{e}");
    }

    #[test]
    fn divisions_too_many_elements_are_refused_before_meshing() {
        let e = block([0.1; 3], [100_000; 3]).unwrap_err().to_string();
        assert!(
            e.contains(
                "block divisions: they make 1000000000000000 elements, more than the 10000000"
            ),
            "{e}"
        );
        assert!(cylinder(0.1, 1.0, 1000, 1000, 1000).is_err());
        assert!(tube(0.1, 0.2, 1.0, 1000, 1000, 1000).is_err());
        let s = ShaftSection {
            radius_m: 0.01,
            length_m: 0.1,
            axial_divisions: 100_000,
        };
        assert!(shaft(&[s], 100, 100, CORE_FRACTION).is_err());
        assert!(shaft_graded(&[s], 100, 100, CORE_FRACTION).is_err());
        // The limit itself is allowed (counted, not meshed here).
        assert!(check_size("x", MAX_MESH_ELEMENTS).is_ok());
    }
    /// REF-200's piston: front stem Ø65, collar Ø68.4, rear stem Ø61.6.
    fn piston_sections() -> [ShaftSection; 3] {
        [
            ShaftSection {
                radius_m: 0.032923667674396,
                length_m: 0.13,
                axial_divisions: 13,
            },
            ShaftSection {
                radius_m: 0.034644653223954,
                length_m: 0.125,
                axial_divisions: 12,
            },
            ShaftSection {
                radius_m: 0.031222906424080,
                length_m: 0.128381778097453,
                axial_divisions: 13,
            },
        ]
    }

    /// The graded layout meshes the same body as the through layout: the same volume, the same
    /// outer, shoulder and end faces (areas and the outer nodes' positions); it is conforming
    /// (a face inside not shared by two hexes would be exterior and add to the outer or
    /// shoulder area); all hexes have positive volume.
    #[test]
    fn graded_shaft_is_the_same_body_conforming() {
        let sections = piston_sections();
        let through = shaft(&sections, 4, 2, CORE_FRACTION).unwrap();
        let graded = shaft_graded(&sections, 4, 2, CORE_FRACTION).unwrap();
        let vol = |m: &Mesh| {
            let all: Vec<[u32; 4]> = m.exterior_faces().into_iter().map(|f| f.0).collect();
            enclosed_volume(m, &all)
        };
        let expected: f64 = sections
            .iter()
            .map(|s| s.length_m * polygon_area(s.radius_m, 16))
            .sum();
        for m in [&through, &graded] {
            assert!((vol(m) - expected).abs() < 1e-12 * expected);
            for (e, conn) in m.elements.iter().enumerate() {
                let p: Vec<[f64; 3]> = conn.iter().map(|&n| m.nodes[n as usize]).collect();
                let faces = [
                    [0, 3, 2, 1],
                    [4, 5, 6, 7],
                    [0, 1, 5, 4],
                    [1, 2, 6, 5],
                    [2, 3, 7, 6],
                    [3, 0, 4, 7],
                ];
                let c = [0, 1, 2].map(|k| p.iter().map(|q| q[k]).sum::<f64>() / 8.0);
                let v: f64 = faces
                    .iter()
                    .map(|f| {
                        let q = [p[f[0]], p[f[1]], p[f[2]], p[f[3]]];
                        let fc = [0, 1, 2].map(|k| 0.25 * (q[0][k] + q[1][k] + q[2][k] + q[3][k]));
                        dot(
                            [fc[0] - c[0], fc[1] - c[1], fc[2] - c[2]],
                            quad_area_vector(q),
                        ) / 3.0
                    })
                    .sum();
                assert!(v > 0.0, "element {e} has volume {v}");
            }
        }
        // The surfaces: each named set's area and its nodes (sorted) are the same.
        for set in ["outer", "zmin", "zmax", "steps"] {
            let seg = |m: &Mesh| {
                m.segment_sets
                    .iter()
                    .find(|s| s.name == set)
                    .unwrap()
                    .segments
                    .clone()
            };
            let area = |m: &Mesh| -> f64 {
                seg(m)
                    .iter()
                    .map(|s| {
                        let a = quad_area_vector(m.segment_points(s));
                        dot(a, a).sqrt()
                    })
                    .sum()
            };
            let (a, b) = (area(&through), area(&graded));
            assert!((a - b).abs() < 1e-12 * a, "{set}: {a} vs {b}");
            let nodes = |m: &Mesh| {
                let mut v: Vec<[f64; 3]> = seg(m)
                    .iter()
                    .flat_map(|s| s.iter().map(|&n| m.nodes[n as usize]))
                    .collect();
                v.sort_by(|x, y| (x[2], x[0], x[1]).partial_cmp(&(y[2], y[0], y[1])).unwrap());
                v.dedup();
                v
            };
            // The outer nodes are the same; the end and shoulder faces' inner nodes are not
            // (the graded stems have fewer rings).
            if set == "outer" {
                let (p, q) = (nodes(&through), nodes(&graded));
                assert_eq!(p.len(), q.len(), "{set}");
                for (x, y) in p.iter().zip(&q) {
                    assert!(
                        (0..3).all(|k| (x[k] - y[k]).abs() < 1e-15),
                        "{set}: {x:?} vs {y:?}"
                    );
                }
            }
        }
        // Fewer rings where no shoulder needs them: stems 2 + 2, collar 3 (through: 3, 4, 2).
        let per_layer = |rings: usize| 16 + 16 * rings;
        assert_eq!(
            graded.elements.len(),
            13 * per_layer(2) + 12 * per_layer(3) + 13 * per_layer(2)
        );
        assert_eq!(
            through.elements.len(),
            13 * per_layer(3) + 12 * per_layer(4) + 13 * per_layer(2)
        );
    }

    /// A one-section graded shaft is the through shaft (no shoulder: nothing to grade).
    #[test]
    fn one_section_graded_shaft_is_the_through_shaft() {
        let one = [ShaftSection {
            radius_m: 0.02,
            length_m: 0.05,
            axial_divisions: 3,
        }];
        let a = shaft(&one, 4, 2, 0.45).unwrap();
        let b = shaft_graded(&one, 4, 2, 0.45).unwrap();
        assert_eq!(a.elements.len(), b.elements.len());
        let sorted = |m: &Mesh| {
            let mut v = m.nodes.clone();
            v.sort_by(|x, y| (x[2], x[0], x[1]).partial_cmp(&(y[2], y[0], y[1])).unwrap());
            v
        };
        for (x, y) in sorted(&a).iter().zip(&sorted(&b)) {
            assert!(
                (0..3).all(|k| (x[k] - y[k]).abs() < 1e-15),
                "{x:?} vs {y:?}"
            );
        }
    }
}
