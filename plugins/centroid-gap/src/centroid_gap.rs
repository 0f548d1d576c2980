//! `plugin.centroid_gap`: gap height and eccentricity from centroids and mean radii.
//!
//! With the axis direction `d` (unit, a parameter) and, per region, the centroid `c` of its
//! points `Xᵢ` and the radial parts `rᵢ = (Xᵢ − c) − ((Xᵢ − c)·d)·d`:
//!
//! - mean radius `R = Σ|rᵢ|/n` of each region; gap height `h = R_liner − R_piston` (Andersson (2022)
//!   Eq. 11 with the radii of the two surfaces);
//! - eccentricity `e = |(c_l − c_p) − ((c_l − c_p)·d)·d|`, the distance of the two centroids
//!   across the axis;
//! - tilt: not estimated (0; use `cylinder_fit` when the piston tilts);
//! - overlap: the overlap of the two regions' extents along `d`.
//!
//! For nodes evenly spaced around circles (O-grid meshes) the centroid is the circle's centre and
//! `R` its radius, so `h` and `e` are exact; uneven spacing biases both, which the least-squares
//! fit does not suffer from.

use percussim_core::structure::law::*;

static INFO: LawInfo = LawInfo {
    type_name: "plugin.centroid_gap",
    kind: LawKind::Gap,
    description: "Sealing gap from the regions' centroids and mean radii about the axis d: \
                  h = R_liner − R_piston (Andersson (2022) Eq. 11), e = centroid distance across d, tilt 0, \
                  overlap along d; exact for evenly spaced nodes on circles.",
    params: &[
        ParamSpec::real(
            "axis_x",
            "-",
            0.0,
            -1.0,
            1.0,
            "x component of the axis direction",
        ),
        ParamSpec::real(
            "axis_y",
            "-",
            0.0,
            -1.0,
            1.0,
            "y component of the axis direction",
        ),
        ParamSpec::real(
            "axis_z",
            "-",
            1.0,
            -1.0,
            1.0,
            "z component of the axis direction",
        ),
    ],
};

percussim_core::inventory::submit! {
    LawRegistration { info: &INFO, constructor: LawConstructor::Gap(create) }
}

fn create(setup: &LawSetup<'_>) -> Result<Box<dyn GapParametriser>, String> {
    let d = [
        setup.param("axis_x")?,
        setup.param("axis_y")?,
        setup.param("axis_z")?,
    ];
    let n = dot(d, d).sqrt();
    if n < 1e-9 {
        return Err("the axis direction must not be zero".into());
    }
    Ok(Box::new(CentroidGap {
        axis: [d[0] / n, d[1] / n, d[2] / n],
    }))
}

/// The parametriser: see the module docs.
pub struct CentroidGap {
    /// Unit axis direction.
    pub axis: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The part of `v` across the unit axis `d`.
fn radial(v: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    let a = dot(v, d);
    [v[0] - a * d[0], v[1] - a * d[1], v[2] - a * d[2]]
}

/// Centroid, mean radius about the centroid across `d`, and the extent along `d`.
fn region(points: &[[f64; 3]], d: [f64; 3]) -> ([f64; 3], f64, (f64, f64)) {
    let n = points.len() as f64;
    let mut c = [0.0; 3];
    for p in points {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    let (mut r, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        r += dot(radial(sub(*p, c), d), radial(sub(*p, c), d)).sqrt() / n;
        let s = dot(*p, d);
        lo = lo.min(s);
        hi = hi.max(s);
    }
    (c, r, (lo, hi))
}

impl GapParametriser for CentroidGap {
    fn name(&self) -> &str {
        INFO.type_name
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        vec![
            ("axis_x".into(), self.axis[0]),
            ("axis_y".into(), self.axis[1]),
            ("axis_z".into(), self.axis[2]),
        ]
    }
    fn parametrise(&mut self, batch: &GapBatch<'_>, out: &mut [f64]) -> Result<bool, String> {
        if batch.liner_m.len() < 3 || batch.piston_m.len() < 3 || out.len() < GAP_SIGNALS {
            return Ok(false);
        }
        let d = self.axis;
        let (cl, rl, (l0, l1)) = region(batch.liner_m, d);
        let (cp, rp, (p0, p1)) = region(batch.piston_m, d);
        let across = radial(sub(cl, cp), d);
        out[0] = rl - rp;
        out[1] = dot(across, across).sqrt();
        out[2] = 0.0;
        out[3] = (l1.min(p1) - l0.max(p0)).max(0.0);
        Ok(true)
    }
}
