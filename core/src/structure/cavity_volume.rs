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

/// The volume `∫ ½ x⊥·n dA` of a fixed set of segments clipped to an interval that slides
/// along the axis, as a function of the interval's position: for segments that move with a body
/// translating along the axis by `δ`, clipping them to `[s_min, s_max]` is clipping the segments
/// at `δ = 0` to `[s_min − δ, s_max − δ]`.
///
/// With `G(σ)` the volume of the part of the segments with `s ≤ σ`, the volume within an
/// interval is `G(s_max − δ) − G(s_min − δ)` (the flux integral is additive over the split of a
/// triangle by the plane `s = s_min`). Between two consecutive axial coordinates of the
/// triangles' vertices (the breakpoints), each triangle is either wholly below `σ` (its whole
/// volume), wholly above (nothing) or cut by the plane `s = σ`, with the cut points moving
/// linearly along the crossing edges: the clipped polygon's vertices are affine in `σ`, and the
/// fan sum `−¼ x⊥(centroid)·(q₁ − q₀)×(q₂ − q₀)` of [`clipped_quad_volume`] is a cubic in `σ`.
/// The cubics are built exactly (polynomial arithmetic on the affine vertices), so `G` equals the
/// clipped sum to round-off, and one evaluation costs a search among the breakpoints and a
/// Horner step instead of clipping every segment.
#[derive(Clone, Debug, Default)]
pub(crate) struct AxialProfile {
    /// The distinct axial coordinates of the vertices, ascending.
    breaks: Vec<f64>,
    /// `G(σ) = Σ_k c_k (σ − breaks[i])^k` on `[breaks[i], breaks[i + 1])`.
    cubics: Vec<[f64; 4]>,
    /// `G(σ)` for `σ ≥` the last breakpoint: the whole segments' volume.
    total: f64,
}

/// A polynomial `c₀ + c₁u` (a coordinate moving linearly with `u`).
type Lin = [f64; 2];

fn lin_sub(a: Lin, b: Lin) -> Lin {
    [a[0] - b[0], a[1] - b[1]]
}

/// `a·b` of two affine polynomials (degree 2).
fn lin_mul(a: Lin, b: Lin) -> [f64; 3] {
    [a[0] * b[0], a[0] * b[1] + a[1] * b[0], a[1] * b[1]]
}

/// `−¼ x⊥(centroid)·(q₁ − q₀)×(q₂ − q₀)` of a triangle with affine vertices, a cubic in `u`.
fn fan_triangle_cubic(q: [[Lin; 3]; 3], o: [f64; 3], d: [f64; 3]) -> [f64; 4] {
    let e1: [Lin; 3] = std::array::from_fn(|k| lin_sub(q[1][k], q[0][k]));
    let e2: [Lin; 3] = std::array::from_fn(|k| lin_sub(q[2][k], q[0][k]));
    let cross_k = |i: usize, j: usize| {
        let (a, b) = (lin_mul(e1[i], e2[j]), lin_mul(e1[j], e2[i]));
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    };
    let a = [cross_k(1, 2), cross_k(2, 0), cross_k(0, 1)]; // twice the area vector
    let c: [Lin; 3] = std::array::from_fn(|k| {
        [
            (q[0][k][0] + q[1][k][0] + q[2][k][0]) / 3.0 - o[k],
            (q[0][k][1] + q[1][k][1] + q[2][k][1]) / 3.0,
        ]
    });
    let s = [
        c[0][0] * d[0] + c[1][0] * d[1] + c[2][0] * d[2],
        c[0][1] * d[0] + c[1][1] * d[1] + c[2][1] * d[2],
    ];
    let mut v = [0.0; 4];
    for k in 0..3 {
        let perp = [c[k][0] - s[0] * d[k], c[k][1] - s[1] * d[k]];
        let ak = a[k];
        v[0] -= 0.25 * perp[0] * ak[0];
        v[1] -= 0.25 * (perp[0] * ak[1] + perp[1] * ak[0]);
        v[2] -= 0.25 * (perp[0] * ak[2] + perp[1] * ak[1]);
        v[3] -= 0.25 * perp[1] * ak[2];
    }
    v
}

impl AxialProfile {
    /// The profile of the quads `quads` (each split as in [`clipped_quad_volume`]) on the axis
    /// through `origin` with unit direction `dir`.
    pub(crate) fn new(quads: &[[[f64; 3]; 4]], origin: [f64; 3], dir: [f64; 3]) -> Self {
        let axial = |x: [f64; 3]| dot(sub(x, origin), dir);
        let triangles: Vec<([[f64; 3]; 3], [f64; 3])> = quads
            .iter()
            .flat_map(|p| [[p[0], p[1], p[2]], [p[0], p[2], p[3]]])
            .map(|t| (t, t.map(axial)))
            .collect();
        let mut breaks: Vec<f64> = triangles.iter().flat_map(|(_, s)| *s).collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let whole: Vec<f64> = triangles
            .iter()
            .map(|(t, _)| whole_triangle_volume(*t, origin, dir))
            .collect();
        let total = whole.iter().sum();
        let mut cubics = Vec::with_capacity(breaks.len().saturating_sub(1));
        for w in breaks.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let mut g = [0.0; 4];
            for ((t, s), &whole) in triangles.iter().zip(&whole) {
                // Every vertex lies at or below `lo` or at or above `hi`.
                if s.iter().all(|&x| x <= lo) {
                    g[0] += whole;
                    continue;
                }
                if s.iter().all(|&x| x >= hi) {
                    continue;
                }
                // The part with s ≤ σ = lo + u: the vertices below and the points where the
                // crossing edges meet the plane, x = a + (σ − s_a)/(s_b − s_a)·(b − a).
                let mut poly = [[[0.0; 2]; 3]; 4];
                let mut n = 0;
                for i in 0..3 {
                    let j = (i + 1) % 3;
                    let (a, b, sa, sb) = (t[i], t[j], s[i], s[j]);
                    if sa <= lo {
                        poly[n] = a.map(|x| [x, 0.0]);
                        n += 1;
                    }
                    if (sa <= lo) != (sb <= lo) {
                        let (t0, t1) = ((lo - sa) / (sb - sa), 1.0 / (sb - sa));
                        poly[n] = std::array::from_fn(|k| {
                            let e = b[k] - a[k];
                            [a[k] + t0 * e, t1 * e]
                        });
                        n += 1;
                    }
                }
                for k in 1..n - 1 {
                    let c = fan_triangle_cubic([poly[0], poly[k], poly[k + 1]], origin, dir);
                    for (gi, ci) in g.iter_mut().zip(c) {
                        *gi += ci;
                    }
                }
            }
            cubics.push(g);
        }
        AxialProfile {
            breaks,
            cubics,
            total,
        }
    }

    /// `G(σ)`: the volume of the part of the segments with `s ≤ σ` [m³].
    #[inline]
    pub(crate) fn below(&self, sigma: f64) -> f64 {
        let b = &self.breaks;
        match b.last() {
            None => 0.0,
            Some(&last) if sigma >= last => self.total,
            Some(_) if sigma < b[0] => 0.0,
            Some(_) => {
                let i = b.partition_point(|&x| x <= sigma) - 1;
                let u = sigma - b[i];
                let c = self.cubics[i];
                c[0] + u * (c[1] + u * (c[2] + u * c[3]))
            }
        }
    }

    /// The volume of the segments moved by `shift` along the axis and clipped to `interval`
    /// [m³]: `G(s_max − shift) − G(s_min − shift)`.
    #[inline]
    pub(crate) fn within(&self, interval: [f64; 2], shift: f64) -> f64 {
        if interval[1] < interval[0] {
            return 0.0;
        }
        self.below(interval[1] - shift) - self.below(interval[0] - shift)
    }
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

    /// The side walls (area vectors away from the axis) of an `n`-sided prism of radius `r`
    /// from `z0` to `z1` on the z axis, twisted by `twist` [rad] along its length so that the
    /// quads are not planar and their edges cross the axial planes obliquely.
    fn prism(r: f64, n: usize, z: [f64; 2], twist: f64) -> Vec<[[f64; 3]; 4]> {
        let at = |k: usize, j: usize| {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / n as f64 + twist * j as f64;
            [r * phi.cos(), r * phi.sin(), z[j]]
        };
        (0..n)
            .map(|k| [at(k, 0), at(k + 1, 0), at(k + 1, 1), at(k, 1)])
            .collect()
    }

    /// The annular face between radii `r0 < r1` at height `z` (perpendicular to the axis).
    fn annulus(r: [f64; 2], n: usize, z: f64) -> Vec<[[f64; 3]; 4]> {
        let at = |k: usize, j: usize| {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            [r[j] * phi.cos(), r[j] * phi.sin(), z]
        };
        (0..n)
            .map(|k| [at(k, 0), at(k + 1, 0), at(k + 1, 1), at(k, 1)])
            .collect()
    }

    /// A stepped rod with its shoulders, and a twisted conical piece, in a frame tilted and
    /// shifted off the global axes.
    fn stepped_rod() -> (Vec<[[f64; 3]; 4]>, [f64; 3], [f64; 3]) {
        let mut q = prism(0.034, 8, [0.0, 0.13], 0.0);
        q.extend(prism(0.036, 8, [0.13, 0.255], 0.0));
        q.extend(prism(0.0325, 8, [0.255, 0.385], 0.3));
        q.extend(annulus([0.034, 0.036], 8, 0.13));
        q.extend(annulus([0.0325, 0.036], 8, 0.255));
        // A cone whose vertices sit at four different heights.
        q.push([
            [0.05, 0.0, 0.40],
            [0.0, 0.05, 0.41],
            [0.0, 0.03, 0.47],
            [0.03, 0.0, 0.45],
        ]);
        // Rotate about x by 0.2 rad and shift: the axis is then no global axis.
        let (c, s) = (0.2f64.cos(), 0.2f64.sin());
        let map = |x: [f64; 3]| {
            [
                x[0] + 0.2,
                c * x[1] - s * x[2] - 0.1,
                s * x[1] + c * x[2] + 0.05,
            ]
        };
        let q = q.into_iter().map(|p| p.map(map)).collect();
        (q, map([0.0; 3]), [0.0, -s, c])
    }

    /// The clipped volume of `rod`'s segments moved by `shift` along `d` (the slow path).
    fn shifted_volume(
        rod: &[[[f64; 3]; 4]],
        o: [f64; 3],
        d: [f64; 3],
        shift: f64,
        interval: [f64; 2],
    ) -> f64 {
        rod.iter()
            .map(|p| {
                let p = p.map(|x| {
                    [
                        x[0] + shift * d[0],
                        x[1] + shift * d[1],
                        x[2] + shift * d[2],
                    ]
                });
                clipped_quad_volume(p, o, d, interval)
            })
            .sum()
    }

    /// The profile agrees with clipping the translated segments, over a sweep of the shift
    /// through every breakpoint, to round-off (relative to the segments' whole volume, and for
    /// a cavity of a bore around the rod relative to the cavity's volume).
    #[test]
    fn axial_profile_equals_the_clipped_sum_over_a_sweep_of_the_shift() {
        let (rod, o, d) = stepped_rod();
        let profile = AxialProfile::new(&rod, o, d);
        let scale: f64 = rod
            .iter()
            .map(|p| clipped_quad_volume(*p, o, d, [-1.0, 1.0]).abs())
            .sum();
        assert!(scale > 1e-4, "{scale}");
        // The bore (fixed) and its volume within the interval; its area vectors point inwards.
        let bore: Vec<_> = prism(0.0365, 8, [-0.2, 0.8], 0.0)
            .into_iter()
            .map(|p| [p[1], p[0], p[3], p[2]])
            .map(|p| {
                let (c, s) = (0.2f64.cos(), 0.2f64.sin());
                p.map(|x| {
                    [
                        x[0] + 0.2,
                        c * x[1] - s * x[2] - 0.1,
                        s * x[1] + c * x[2] + 0.05,
                    ]
                })
            })
            .collect();
        for interval in [[0.25, 0.37], [0.125, 0.2475], [-0.5, 2.0], [0.3, 0.3]] {
            let bore_v: f64 = bore
                .iter()
                .map(|p| clipped_quad_volume(*p, o, d, interval))
                .sum();
            let n = 4000;
            for i in 0..=n {
                let shift = -0.3 + 0.9 * i as f64 / n as f64;
                let moved = shifted_volume(&rod, o, d, shift, interval);
                let fast = profile.within(interval, shift);
                assert!(
                    (fast - moved).abs() <= 1e-12 * scale,
                    "{interval:?}, shift {shift}: {fast:e} vs {moved:e}"
                );
                let cavity = bore_v + moved;
                if interval[1] > interval[0] {
                    assert!(cavity > 0.0);
                    let e = ((bore_v + fast) - cavity).abs() / cavity;
                    assert!(e < 1e-12, "{interval:?}, shift {shift}: {e:e}");
                }
            }
        }
        // Shifts that put an end of the interval exactly on a breakpoint.
        for &b in &profile.breaks {
            for interval in [[0.25, 0.37], [0.125, 0.2475]] {
                for shift in [interval[0] - b, interval[1] - b] {
                    let moved = shifted_volume(&rod, o, d, shift, interval);
                    let fast = profile.within(interval, shift);
                    assert!(
                        (fast - moved).abs() <= 1e-12 * scale,
                        "{fast:e} vs {moved:e}"
                    );
                }
            }
        }
        assert_eq!(AxialProfile::new(&[], o, d).within([0.0, 1.0], 0.3), 0.0);
    }
}
