//! Parametric hexahedral meshers: blocks, solid cylinders (O-grid) and tubes, so hammer parts need
//! no external mesher. Cylinders and tubes have their axis along +z from z = 0 to z = length.
//!
//! Named sets (segment set and node set of the same name): block `xmin xmax ymin ymax zmin zmax`;
//! cylinder `outer zmin zmax`; tube `outer inner zmin zmax`; every mesh has the node set `all`.

use super::error::StructureError;
use super::mesh::Mesh;

/// A rectangular block `[0, size]` with `divisions` hexes per direction.
pub fn block(size_m: [f64; 3], divisions: [usize; 3]) -> Result<Mesh, StructureError> {
    check_positive("block size_m", &size_m)?;
    check_divisions("block divisions", &divisions)?;
    let [nx, ny, nz] = divisions;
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
    let n = core_divisions;
    let a = 0.55 * radius_m;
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
    let mut m = extrude(&pts, &quads, length_m, axial_divisions);
    let tol = 1e-6 * radius_m;
    m.add_face_sets_where("outer", |c, nrm| {
        nrm[2].abs() < 0.5 && (c[0].hypot(c[1])) > 0.9 * radius_m - tol
    });
    add_end_sets(&mut m);
    m.add_all_node_set();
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
