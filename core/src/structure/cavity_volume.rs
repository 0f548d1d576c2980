//! The enclosed volume of a cavity's segments inside its axial interval.
//!
//! With `s = (x − o)·d` the axial coordinate and `x⊥ = (x − o) − s·d` the position relative to
//! the axis, the field `F = x⊥/2` has `∇·F = 1` and `F·n = 0` on any plane perpendicular to the
//! axis. By the divergence theorem the volume of a region bounded by wall surfaces and by the two
//! planes `s = s_min`, `s = s_max` is therefore the flux of `F` through the walls alone:
//!
//! `V = ∫_walls ½ x⊥·n dA` (n the region's outward normal).
//!
//! The walls are the cavity's segments clipped exactly to the slab `s_min ≤ s ≤ s_max`. Each
//! segment is split into the triangles (0, 1, 2) and (0, 2, 3) (their area vectors sum to the
//! segment's [`quad_area_vector`](super::mesh::quad_area_vector)), each triangle is clipped to the
//! slab, and the clipped polygon is summed as a fan of triangles: `F` is linear and each triangle
//! plane, so `∫_T F·n dA = F(centroid)·a_T` holds exactly. A closed, watertight wall gives the
//! exact volume of the polyhedron; an open one gives the signed volume between the walls and the
//! axis (a wall facing away from the axis — a bore — adds `½ r·A`, one facing it — a piston rod —
//! subtracts). A segment's area vector points out of its solid, into the cavity, so `n = −a/|a|`.

use super::mesh::{cross, dot, sub};

/// Most vertices of a triangle clipped by two parallel planes (3 + 1 + 1).
const MAX_VERTICES: usize = 5;

/// `∫ ½ x⊥·n dA` over the part of the quad `p` inside `interval` along the axis through `origin`
/// with unit direction `dir` [m³] (see the module documentation).
pub(crate) fn clipped_quad_volume(
    p: [[f64; 3]; 4],
    origin: [f64; 3],
    dir: [f64; 3],
    interval: [f64; 2],
) -> f64 {
    // The axial coordinates decide first: most of a cavity's segments lie wholly outside its
    // interval (nothing to add) or wholly inside (the two triangles unclipped); only those
    // crossing an end of the interval are clipped.
    let s = p.map(|x| dot(sub(x, origin), dir));
    if s.iter().all(|&x| x < interval[0]) || s.iter().all(|&x| x > interval[1]) {
        return 0.0;
    }
    if s.iter().all(|&x| x >= interval[0] && x <= interval[1]) {
        return whole_triangle_volume([p[0], p[1], p[2]], origin, dir)
            + whole_triangle_volume([p[0], p[2], p[3]], origin, dir);
    }
    triangle_volume([p[0], p[1], p[2]], origin, dir, interval)
        + triangle_volume([p[0], p[2], p[3]], origin, dir, interval)
}

/// `−½ x⊥(centroid)·(area vector)` of a triangle wholly inside the interval.
#[inline]
fn whole_triangle_volume(t: [[f64; 3]; 3], o: [f64; 3], d: [f64; 3]) -> f64 {
    let a = cross(sub(t[1], t[0]), sub(t[2], t[0])); // twice the area vector
    let c = [
        (t[0][0] + t[1][0] + t[2][0]) / 3.0 - o[0],
        (t[0][1] + t[1][1] + t[2][1]) / 3.0 - o[1],
        (t[0][2] + t[1][2] + t[2][2]) / 3.0 - o[2],
    ];
    let s = dot(c, d);
    let perp = [c[0] - s * d[0], c[1] - s * d[1], c[2] - s * d[2]];
    -0.25 * dot(perp, a)
}

fn triangle_volume(t: [[f64; 3]; 3], o: [f64; 3], d: [f64; 3], interval: [f64; 2]) -> f64 {
    let axial = |x: [f64; 3]| dot(sub(x, o), d);
    let mut poly = [[0.0; 3]; MAX_VERTICES];
    poly[..3].copy_from_slice(&t);
    let mut n = 3;
    let s = t.map(axial);
    let inside = |x: f64| x >= interval[0] && x <= interval[1];
    if s.iter().all(|&x| x < interval[0]) || s.iter().all(|&x| x > interval[1]) {
        // Wholly outside the slab.
        return 0.0;
    }
    if !s.iter().all(|&x| inside(x)) {
        // Straddles a plane: keep s ≥ s_min, then s ≤ s_max (Sutherland–Hodgman; keeps the
        // vertex order). A triangle wholly inside skips it (clipping would keep it as it is).
        n = clip(&mut poly, n, |x| axial(x) - interval[0]);
        if n < 3 {
            return 0.0;
        }
        n = clip(&mut poly, n, |x| interval[1] - axial(x));
    }
    let mut v = 0.0;
    for k in 1..n.saturating_sub(1) {
        let (q0, q1, q2) = (poly[0], poly[k], poly[k + 1]);
        let a = cross(sub(q1, q0), sub(q2, q0)); // twice the area vector
        let c = [
            (q0[0] + q1[0] + q2[0]) / 3.0 - o[0],
            (q0[1] + q1[1] + q2[1]) / 3.0 - o[1],
            (q0[2] + q1[2] + q2[2]) / 3.0 - o[2],
        ];
        let s = dot(c, d);
        let perp = [c[0] - s * d[0], c[1] - s * d[1], c[2] - s * d[2]];
        // −½ x⊥·(a/2): the outward normal of the cavity is −a/|a|.
        v -= 0.25 * dot(perp, a);
    }
    v
}

/// Clips the convex polygon `poly[..n]` to `f(x) ≥ 0` in place; returns the new vertex count.
fn clip(poly: &mut [[f64; 3]; MAX_VERTICES], n: usize, f: impl Fn([f64; 3]) -> f64) -> usize {
    let mut out = [[0.0; 3]; MAX_VERTICES];
    let mut m = 0;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (fa, fb) = (f(a), f(b));
        if fa >= 0.0 {
            out[m] = a;
            m += 1;
        }
        if (fa >= 0.0) != (fb >= 0.0) {
            let t = fa / (fa - fb);
            out[m] = [
                a[0] + t * (b[0] - a[0]),
                a[1] + t * (b[1] - a[1]),
                a[2] + t * (b[2] - a[2]),
            ];
            m += 1;
        }
    }
    *poly = out;
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    const Z: [f64; 3] = [0.0, 0.0, 1.0];

    /// A square bore `[−1, 1]²` facing the axis' outside, 3 long: its four walls enclose 4·3 with
    /// the normals into the cavity (towards the axis); clipped to [0.5, 2] it is 4·1.5.
    #[test]
    fn square_bore_is_exact_and_clipped_exactly() {
        let c = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
        let mut v = 0.0;
        let mut v_clip = 0.0;
        for i in 0..4 {
            let (a, b) = (c[i], c[(i + 1) % 4]);
            // Nodes ordered so the area vector points inwards (into the cavity).
            let q = [
                [a[0], a[1], 0.0],
                [a[0], a[1], 3.0],
                [b[0], b[1], 3.0],
                [b[0], b[1], 0.0],
            ];
            let av = super::super::mesh::quad_area_vector(q);
            assert!(dot(av, [a[0] + b[0], a[1] + b[1], 0.0]) < 0.0);
            v += clipped_quad_volume(q, [0.3, -0.2, 7.0], Z, [-10.0, 10.0]);
            v_clip += clipped_quad_volume(q, [0.0; 3], Z, [0.5, 2.0]);
        }
        assert!((v - 12.0).abs() < 1e-12, "{v}");
        assert!((v_clip - 6.0).abs() < 1e-12, "{v_clip}");
    }

    /// A segment perpendicular to the axis adds nothing; one outside the interval adds nothing.
    #[test]
    fn end_faces_and_outside_segments_add_nothing() {
        let cap = [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ];
        assert_eq!(clipped_quad_volume(cap, [0.0; 3], Z, [0.0, 2.0]), 0.0);
        let wall = [
            [1.0, 0.0, 5.0],
            [1.0, 1.0, 5.0],
            [1.0, 1.0, 6.0],
            [1.0, 0.0, 6.0],
        ];
        assert_eq!(clipped_quad_volume(wall, [0.0; 3], Z, [0.0, 2.0]), 0.0);
    }
}
