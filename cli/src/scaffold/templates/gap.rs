//! `@TYPE@` (gap parametriser): a sealing gap along z from centroids and mean radii.
//!
//! Per region (the liner's and the piston's points), the centroid `c` of its points and the mean
//! distance `R` of the points from the z-axis through it. The gap height is
//! `h = R_liner − R_piston` (Andersson (2022) Eq. 11 with the radii of the two surfaces), the
//! eccentricity `e` the distance of the two centroids across z, the tilt 0 (not estimated) and
//! the overlap that of the regions' z extents. Exact for nodes evenly spaced on circles.

use percussim_core::structure::law::*;

/// Metadata: type name, kind, description and parameters (unit, default, range).
pub static INFO: LawInfo = LawInfo {
    type_name: "@TYPE@",
    kind: LawKind::Gap,
    description: "Sealing gap along z from the regions' centroids and mean radii: \
                  h = R_liner − R_piston (Andersson (2022) Eq. 11), e = centroid distance, tilt 0.",
    params: &[ParamSpec::real(
        "min_points",
        "-",
        3.0,
        3.0,
        1e9,
        "fewest points per region to parametrise",
    )],
};

percussim_core::inventory::submit! {
    LawRegistration { info: &INFO, constructor: LawConstructor::Gap(create) }
}

fn create(setup: &LawSetup<'_>) -> Result<Box<dyn GapParametriser>, String> {
    Ok(Box::new(MeanRadiusGap {
        min_points: setup.param("min_points")? as usize,
    }))
}

/// The parametriser: see the module docs.
pub struct MeanRadiusGap {
    /// Fewest points per region.
    pub min_points: usize,
}

/// Centroid, mean distance from the z-axis through it, and z extent of a set of points.
fn region(points: &[[f64; 3]]) -> ([f64; 2], f64, [f64; 2]) {
    let n = points.len() as f64;
    let (mut cx, mut cy) = (0.0, 0.0);
    let mut z = [f64::INFINITY, f64::NEG_INFINITY];
    for p in points {
        cx += p[0] / n;
        cy += p[1] / n;
        z = [z[0].min(p[2]), z[1].max(p[2])];
    }
    let r = points
        .iter()
        .map(|p| ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt())
        .sum::<f64>()
        / n;
    ([cx, cy], r, z)
}

impl GapParametriser for MeanRadiusGap {
    fn name(&self) -> &str {
        INFO.type_name
    }

    fn parameters(&self) -> Vec<(String, f64)> {
        vec![("min_points".into(), self.min_points as f64)]
    }

    /// Writes `[h_m, e_m, tilt_rad, overlap_m]`; `Ok(false)`: too few points.
    fn parametrise(&mut self, batch: &GapBatch<'_>, out: &mut [f64]) -> Result<bool, String> {
        if batch.liner_m.len() < self.min_points || batch.piston_m.len() < self.min_points {
            return Ok(false);
        }
        let (cl, rl, zl) = region(batch.liner_m);
        let (cp, rp, zp) = region(batch.piston_m);
        out[0] = rl - rp;
        out[1] = ((cl[0] - cp[0]).powi(2) + (cl[1] - cp[1]).powi(2)).sqrt();
        out[2] = 0.0;
        out[3] = (zl[1].min(zp[1]) - zl[0].max(zp[0])).max(0.0);
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two rings of 24 points: the liner radius 20.2 mm about the origin, the piston 20 mm about
    /// (50 µm, 0): h = 0.2 mm, e = 50 µm, exactly.
    #[test]
    fn rings_give_their_radii_and_offset() {
        let ring = |r: f64, x0: f64, z: f64| -> Vec<[f64; 3]> {
            (0..24)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 24.0;
                    [x0 + r * a.cos(), r * a.sin(), z]
                })
                .collect()
        };
        let liner = [ring(0.0202, 0.0, 0.0), ring(0.0202, 0.0, 0.01)].concat();
        let piston = [ring(0.02, 5e-5, 0.002), ring(0.02, 5e-5, 0.03)].concat();
        let mut gap = MeanRadiusGap { min_points: 3 };
        let mut out = [0.0; 4];
        let batch = GapBatch {
            liner_m: &liner,
            piston_m: &piston,
            time_s: 0.0,
        };
        assert!(gap.parametrise(&batch, &mut out).unwrap());
        assert!((out[0] - 2e-4).abs() < 1e-12, "h = {}", out[0]);
        assert!((out[1] - 5e-5).abs() < 1e-12, "e = {}", out[1]);
        assert!((out[3] - 0.008).abs() < 1e-12, "overlap = {}", out[3]);
    }
}
