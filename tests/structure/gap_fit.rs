//! Sealing-gap parametrisation (book: theory/gap-fitting.md): least-squares cylinder fits on synthetic surfaces
//! with known radii, axis offset and tilt, 2 µm ovality and noise.

use percussim_core::structure::{CylinderFitGap, GapBatch, GapParametriser};

/// xorshift64* with Box–Muller normals (deterministic, no dependency).
/// Gaussian noise on the radius [m] (σ; the centre error scales as σ·√(2/N)).
const NOISE: f64 = 0.1e-6;
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}
fn axpy(p: [f64; 3], s: f64, d: [f64; 3]) -> [f64; 3] {
    [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]]
}

/// Points of a cylinder through `centre` (at axial coordinate `s_c`) with axis `d`, radius
/// `r + ovality·cos 2θ + noise`, for axial coordinates `s0..s1` (measured from `centre` − s_c·d).
#[allow(clippy::too_many_arguments)]
fn surface(
    centre: [f64; 3],
    d: [f64; 3],
    r: f64,
    ovality: f64,
    noise: f64,
    s: [f64; 2],
    n: [usize; 2],
    rng: &mut Rng,
) -> Vec<[f64; 3]> {
    let u = unit(cross(d, [1.0, 0.0, 0.0]));
    let v = cross(d, u);
    let mut pts = Vec::new();
    for k in 0..n[1] {
        let z = s[0] + (s[1] - s[0]) * k as f64 / (n[1] - 1) as f64;
        let c = axpy(centre, z, d);
        for j in 0..n[0] {
            let th = std::f64::consts::TAU * (j as f64 + 0.5) / n[0] as f64;
            let rr = r + ovality * (2.0 * th).cos() + noise * rng.normal();
            pts.push(axpy(axpy(c, rr * th.cos(), u), rr * th.sin(), v));
        }
    }
    pts
}

#[test]
fn cylinder_fit_recovers_gap_height_eccentricity_and_tilt() {
    let (rp, h, e, tilt): (f64, f64, f64, f64) = (0.02, 20e-6, 7.2e-6, 1e-4);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    // Liner axis slightly off z (2 mrad), origin off the global origin.
    let dc = unit([0.0, 2e-3, 1.0]);
    let o = [1e-3, -2e-3, 0.0];
    let mid = axpy(o, 0.04, dc); // the overlap [0.02, 0.06] has its middle at s = 0.04
                                 // Piston axis: through mid + e·(unit normal to dc), tilted by `tilt` about another normal.
    let ex = unit(cross(dc, [0.3, 1.0, 0.0]));
    let ey = cross(dc, ex);
    let dp = unit(axpy(dc, tilt.tan(), ey));
    let mp = axpy(mid, e, ex);
    let liner = surface(o, dc, rp + h, 2e-6, NOISE, [0.0, 0.06], [144, 41], &mut rng);
    let piston = surface(mp, dp, rp, 2e-6, NOISE, [-0.02, 0.06], [144, 41], &mut rng);
    let mut p = CylinderFitGap::default();
    let mut out = [0.0; 4];
    assert!(p
        .parametrise(
            &GapBatch {
                liner_m: &liner,
                piston_m: &piston,
                time_s: 0.0
            },
            &mut out
        )
        .unwrap());
    let [hf, ef, tf, of] = out;
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    eprintln!(
        "cylinder fit: h = {:.6e} ({:.4} %), e = {:.6e} ({:.4} %), tilt = {:.6e} ({:.3} %), overlap = {:.6e}; LM iterations {} / {}",
        hf,
        100.0 * rel(hf, h),
        ef,
        100.0 * rel(ef, e),
        tf,
        100.0 * rel(tf, tilt),
        of,
        p.liner.unwrap().iterations,
        p.piston.unwrap().iterations
    );
    assert!(rel(hf, h) < 1e-3, "h error {}", rel(hf, h));
    assert!(rel(ef, e) < 1e-3, "e error {}", rel(ef, e));
    assert!(rel(tf, tilt) < 0.01, "tilt error {}", rel(tf, tilt));
    // Overlap along the liner axis: 40 mm, plus the tilted piston end's reach R·tan(tilt) = 2 µm.
    assert!((of - 0.04 - rp * tilt).abs() < 1e-6, "overlap {of}");
}

#[test]
fn cylinder_fit_rejects_degenerate_regions() {
    let mut p = CylinderFitGap::default();
    let mut out = [7.0; 4];
    let few = [[0.0, 0.0, 0.0]; 3];
    assert!(!p
        .parametrise(
            &GapBatch {
                liner_m: &few,
                piston_m: &few,
                time_s: 0.0
            },
            &mut out
        )
        .unwrap());
    assert_eq!(out, [7.0; 4]);
}
