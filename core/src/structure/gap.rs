//! Sealing-gap parametrisation (Andersson (2022) Section 3.3.1; book: theory/gap-fitting.md): the gap height `h`, the
//! eccentricity `e`, the tilt and the overlap length of a piston in a liner, extracted from the
//! deformed FE surfaces through the object-safe [`GapParametriser`] trait.
//!
//! The built-in [`CylinderFitGap`] fits, in least squares, one cylinder to the liner region and one
//! to the piston region: an algebraic (Kåsa) circle fit in two axial halves gives the start (axis
//! point, axis direction, radius), Levenberg–Marquardt on the residual `|(X − P0) × d| − r` refines
//! it. Then `h = r_c − r_p` (Andersson (2022) Eq. 11), `e` = distance between the two axes in the mid-plane of
//! the axial overlap, `tilt` = angle between the axes, `overlap` = axial overlap of the regions
//! along the liner axis.
//!
//! [`super::Structure::update_gaps`] evaluates every gap of a model (no allocation: the point
//! buffers are preallocated at build); [`super::Structure::gap_signals`] returns
//! `[h, e, tilt, overlap]` of a [`GapId`] for the coupling; [`super::Structure::run_with`] records them to
//! `structure/gaps.csv`.

use nalgebra::{Matrix3, Matrix5, Vector3, Vector5};

use super::error::StructureError;
use super::solver::Structure;

/// Inputs of one gap evaluation: the current coordinates of the two regions' nodes.
pub struct GapBatch<'a> {
    /// Liner (cylinder bore) region points [m].
    pub liner_m: &'a [[f64; 3]],
    /// Piston region points [m].
    pub piston_m: &'a [[f64; 3]],
    /// Simulation time [s].
    pub time_s: f64,
}

/// Number of signals a [`GapParametriser`] writes: `[h_m, e_m, tilt_rad, overlap_m]`.
pub const GAP_SIGNALS: usize = 4;

/// Extracts the geometric variables of a sealing gap from the deformed surfaces.
///
/// Object safe and coarse: one call per gap per evaluation over the arrays of its two regions, so
/// it can later be implemented by plugins across a C ABI. `&mut self` lets an implementation keep a
/// warm start between calls; it must not allocate in [`GapParametriser::parametrise`].
pub trait GapParametriser: Send + Sync {
    /// Type name, e.g. `"cylinder_fit"`.
    fn name(&self) -> &str;
    /// Parameters as `(name, value)` pairs in SI units (metadata for reports).
    fn parameters(&self) -> Vec<(String, f64)>;
    /// Writes `out[0..4] = [h_m, e_m, tilt_rad, overlap_m]`; returns `Ok(false)` (leaving `out`
    /// unchanged) when the regions cannot be parametrised (too few points, no convergence).
    ///
    /// An `Err` stops the run with the gap's name, the parametriser and the time (plugin
    /// parametrisers report a panic this way).
    fn parametrise(&mut self, batch: &GapBatch<'_>, out: &mut [f64]) -> Result<bool, String>;
}

/// A fitted cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Point on the axis, at the foot of the points' centroid [m].
    pub point_m: [f64; 3],
    /// Unit axis direction.
    pub direction: [f64; 3],
    /// Radius [m].
    pub radius_m: f64,
    /// RMS of the residuals `|(X − P0) × d| − r` [m].
    pub rms_m: f64,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn arr(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Two unit vectors completing `d` to a right-handed orthonormal basis.
fn basis(d: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let t = if d.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = d.cross(&t).normalize();
    (u, d.cross(&u))
}

/// Kåsa algebraic circle fit of the points `(x, y)` given as running sums: minimises
/// `Σ (x² + y² + D x + E y + F)²`. Returns `(x_c, y_c, r)`.
#[derive(Default, Clone, Copy)]
struct KasaSums {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    syy: f64,
    sxy: f64,
    sxz: f64,
    syz: f64,
    sz: f64,
    ss: f64,
}

impl KasaSums {
    fn add(&mut self, x: f64, y: f64, s: f64) {
        let z = x * x + y * y;
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.syy += y * y;
        self.sxy += x * y;
        self.sxz += x * z;
        self.syz += y * z;
        self.sz += z;
        self.ss += s;
    }

    fn solve(&self) -> Option<(f64, f64, f64)> {
        if self.n < 3.0 {
            return None;
        }
        let a = Matrix3::new(
            self.sxx, self.sxy, self.sx, self.sxy, self.syy, self.sy, self.sx, self.sy, self.n,
        );
        let b = Vector3::new(-self.sxz, -self.syz, -self.sz);
        let x = a.lu().solve(&b)?;
        let (xc, yc) = (-0.5 * x[0], -0.5 * x[1]);
        let r2 = xc * xc + yc * yc - x[2];
        (r2 > 0.0 && r2.is_finite()).then(|| (xc, yc, r2.sqrt()))
    }
}

/// Least-squares cylinder through `points` (book: theory/gap-fitting.md#levenbergmarquardt-cylinder-fit).
///
/// Start: the axis hint (the meshers' axis is +z) gives a frame; Kåsa circle fits of the points in
/// the lower and upper axial halves give two centres, hence the start axis, and the mean radius.
/// Refinement: Levenberg–Marquardt on 5 parameters (two axis-direction rotations, two axis-point
/// shifts normal to the axis, the radius) with the analytic Jacobian of `ρ_i − r`,
/// `ρ_i = |(X_i − P0) × d|`. No allocation.
pub fn fit_cylinder(points: &[[f64; 3]], axis_hint: [f64; 3]) -> Option<Cylinder> {
    if points.len() < 6 {
        return None;
    }
    let n = points.len() as f64;
    let mut c = Vector3::zeros();
    for p in points {
        c += v3(*p);
    }
    c /= n;
    let d0 = v3(axis_hint).try_normalize(0.0)?;
    let (u0, w0) = basis(d0);
    let (mut lo, mut hi, mut all) = (
        KasaSums::default(),
        KasaSums::default(),
        KasaSums::default(),
    );
    for p in points {
        let q = v3(*p) - c;
        let (x, y, s) = (q.dot(&u0), q.dot(&w0), q.dot(&d0));
        all.add(x, y, s);
        if s < 0.0 {
            lo.add(x, y, s);
        } else {
            hi.add(x, y, s);
        }
    }
    let (xa, ya, r0) = all.solve()?;
    let mut p0 = c + u0 * xa + w0 * ya;
    let mut d = d0;
    if let (Some((xl, yl, _)), Some((xh, yh, _))) = (lo.solve(), hi.solve()) {
        let cl = c + u0 * xl + w0 * yl + d0 * (lo.ss / lo.n);
        let ch = c + u0 * xh + w0 * yh + d0 * (hi.ss / hi.n);
        if let Some(dd) = (ch - cl).try_normalize(0.0) {
            if dd.dot(&d0) > 0.5 {
                d = dd;
                p0 = 0.5 * (cl + ch);
            }
        }
    }
    let mut r = r0;
    // Keep P0 at the foot of the centroid on the axis (the line is unchanged).
    p0 += d * (c - p0).dot(&d);

    let eval = |p0: &Vector3<f64>, d: &Vector3<f64>, r: f64| -> f64 {
        let mut s = 0.0;
        for p in points {
            let w = v3(*p) - p0;
            let res = w.cross(d).norm() - r;
            s += res * res;
        }
        s
    };
    let mut cost = eval(&p0, &d, r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for it in 0..100 {
        iterations = it + 1;
        let (u, w) = basis(d);
        let mut a = Matrix5::zeros();
        let mut g = Vector5::zeros();
        for p in points {
            let q = v3(*p) - p0;
            let qd = q.dot(&d);
            let perp = q - d * qd;
            let rho = perp.norm();
            if !(rho > 0.0) {
                continue;
            }
            let nr = perp / rho;
            let (nu, nw) = (nr.dot(&u), nr.dot(&w));
            // ∂ρ/∂(rotation of d towards u, w), ∂ρ/∂(shift of P0 along u, w), ∂(ρ − r)/∂r.
            let j = Vector5::new(-qd * nu, -qd * nw, -nu, -nw, -1.0);
            let res = rho - r;
            a += j * j.transpose();
            g += j * res;
        }
        let mut accepted = false;
        for _ in 0..12 {
            let mut m = a;
            for k in 0..5 {
                m[(k, k)] += lambda * a[(k, k)].max(1e-300);
            }
            let Some(ch) = m.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = ch.solve(&(-g));
            let dn = (d + u * step[0] + w * step[1]).normalize();
            let mut pn = p0 + u * step[2] + w * step[3];
            pn += dn * (c - pn).dot(&dn);
            let rn = r + step[4];
            let cn = eval(&pn, &dn, rn);
            if cn <= cost {
                let small = step[2].abs().max(step[3].abs()).max(step[4].abs())
                    < 1e-15 * r.abs().max(1e-300)
                    && step[0].abs().max(step[1].abs()) < 1e-15;
                let converged = small || cost - cn <= 1e-15 * cost;
                p0 = pn;
                d = dn;
                r = rn;
                cost = cn;
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
                if converged {
                    return Some(Cylinder {
                        point_m: arr(p0),
                        direction: arr(d),
                        radius_m: r,
                        rms_m: (cost / n).sqrt(),
                        iterations,
                    });
                }
                break;
            }
            lambda *= 4.0;
        }
        if !accepted {
            break; // no decrease possible: at the minimum to round-off
        }
    }
    (r > 0.0 && r.is_finite()).then(|| Cylinder {
        point_m: arr(p0),
        direction: arr(d),
        radius_m: r,
        rms_m: (cost / n).sqrt(),
        iterations,
    })
}

/// Gap signals from two fitted cylinders and the regions' points: `[h, e, tilt, overlap]`.
///
/// The overlap is measured along the liner axis; `e` is the distance between the two axes in the
/// plane normal to the liner axis through the overlap's middle (without overlap: the middle of
/// the gap between the regions, with a negative overlap).
pub fn gap_signals(
    liner: &Cylinder,
    piston: &Cylinder,
    liner_m: &[[f64; 3]],
    piston_m: &[[f64; 3]],
) -> [f64; 4] {
    let (pc, dc) = (v3(liner.point_m), v3(liner.direction));
    let mut dp = v3(piston.direction);
    if dp.dot(&dc) < 0.0 {
        dp = -dp;
    }
    let range = |pts: &[[f64; 3]]| {
        pts.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                let s = (v3(*p) - pc).dot(&dc);
                (a.min(s), b.max(s))
            })
    };
    let (cl, ch) = range(liner_m);
    let (pl, ph) = range(piston_m);
    let (s0, s1) = (cl.max(pl), ch.min(ph));
    let overlap = s1 - s0;
    let mid = pc + dc * (0.5 * (s0 + s1));
    let pp = v3(piston.point_m);
    let cosang = dp.dot(&dc);
    let t = (mid - pp).dot(&dc) / cosang;
    let e = (pp + dp * t - mid).norm();
    let tilt = cosang.clamp(-1.0, 1.0).acos();
    [liner.radius_m - piston.radius_m, e, tilt, overlap]
}

/// The built-in parametriser: least-squares cylinder fits of the liner and piston regions.
#[derive(Clone, Debug)]
pub struct CylinderFitGap {
    /// Axis hint for the start (default +z, the meshers' axis).
    pub axis_hint: [f64; 3],
    /// Last liner fit.
    pub liner: Option<Cylinder>,
    /// Last piston fit.
    pub piston: Option<Cylinder>,
}

impl Default for CylinderFitGap {
    fn default() -> Self {
        CylinderFitGap {
            axis_hint: [0.0, 0.0, 1.0],
            liner: None,
            piston: None,
        }
    }
}

impl CylinderFitGap {
    /// A parametriser with the given axis hint.
    pub fn new(axis_hint: [f64; 3]) -> Self {
        CylinderFitGap {
            axis_hint,
            ..Default::default()
        }
    }
}

impl GapParametriser for CylinderFitGap {
    fn name(&self) -> &str {
        "cylinder_fit"
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        vec![
            ("axis_hint_x".into(), self.axis_hint[0]),
            ("axis_hint_y".into(), self.axis_hint[1]),
            ("axis_hint_z".into(), self.axis_hint[2]),
        ]
    }
    fn parametrise(&mut self, b: &GapBatch<'_>, out: &mut [f64]) -> Result<bool, String> {
        if out.len() < GAP_SIGNALS {
            return Ok(false);
        }
        let (Some(l), Some(p)) = (
            fit_cylinder(b.liner_m, self.axis_hint),
            fit_cylinder(b.piston_m, self.axis_hint),
        ) else {
            return Ok(false);
        };
        out[..GAP_SIGNALS].copy_from_slice(&gap_signals(&l, &p, b.liner_m, b.piston_m));
        self.liner = Some(l);
        self.piston = Some(p);
        Ok(true)
    }
}

/// A sealing gap of a model: two regions (node or segment sets) and a parametriser.
pub struct GapSpec {
    /// Gap name (the coupling and `gaps.csv` address it by name).
    pub name: String,
    /// Liner region: a node set or segment set `"part.set"`.
    pub liner: String,
    /// Piston region: a node set or segment set `"part.set"`.
    pub piston: String,
    /// The parametriser.
    pub parametriser: Box<dyn GapParametriser>,
}

impl GapSpec {
    /// A cylinder-fit gap with axis hint +z.
    pub fn cylinder_fit(name: &str, liner: &str, piston: &str) -> Self {
        GapSpec {
            name: name.into(),
            liner: liner.into(),
            piston: piston.into(),
            parametriser: Box::new(CylinderFitGap::default()),
        }
    }
}

/// Handle of a sealing gap ([`Structure::gap_id`]); it belongs to the structure that issued it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct GapId(usize);

impl GapId {
    /// Position in [`Structure::gaps`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// A built gap: resolved node lists, preallocated point buffers, last signals.
pub struct Gap {
    /// Name.
    pub name: String,
    /// Liner region nodes (global indices).
    pub liner_nodes: Vec<u32>,
    /// Piston region nodes (global indices).
    pub piston_nodes: Vec<u32>,
    /// The parametriser.
    pub parametriser: Box<dyn GapParametriser>,
    /// Last signals `[h_m, e_m, tilt_rad, overlap_m]` (NaN before the first evaluation).
    pub signals: [f64; 4],
    /// Whether the last evaluation succeeded.
    pub valid: bool,
    /// A half model's region nodes off the symmetry plane, whose mirror images `(x, −y, z)`
    /// follow the nodes in the parametriser's points (empty in a whole model).
    liner_mirrored: Vec<u32>,
    piston_mirrored: Vec<u32>,
    liner_buf: Vec<[f64; 3]>,
    piston_buf: Vec<[f64; 3]>,
}

impl Gap {
    /// A gap over the region nodes `[nodes, mirrored]` of liner and piston (`mirrored`: the
    /// half model's nodes whose mirror images are fitted too).
    pub(crate) fn new(spec: GapSpec, liner: [Vec<u32>; 2], piston: [Vec<u32>; 2]) -> Self {
        let [liner_nodes, liner_mirrored] = liner;
        let [piston_nodes, piston_mirrored] = piston;
        Gap {
            name: spec.name,
            liner_buf: vec![[0.0; 3]; liner_nodes.len() + liner_mirrored.len()],
            piston_buf: vec![[0.0; 3]; piston_nodes.len() + piston_mirrored.len()],
            liner_nodes,
            piston_nodes,
            liner_mirrored,
            piston_mirrored,
            parametriser: spec.parametriser,
            signals: [f64::NAN; 4],
            valid: false,
        }
    }
}

/// Nodes of a set: the node set of that name, or the nodes of the segment set.
pub(crate) fn region_nodes(
    node_sets: &std::collections::BTreeMap<String, Vec<u32>>,
    segment_sets: &std::collections::BTreeMap<String, Vec<[u32; 4]>>,
    name: &str,
) -> Result<Vec<u32>, StructureError> {
    if let Some(n) = node_sets.get(name) {
        return Ok(n.clone());
    }
    if let Some(s) = segment_sets.get(name) {
        let mut n: Vec<u32> = s.iter().flatten().copied().collect();
        n.sort_unstable();
        n.dedup();
        return Ok(n);
    }
    Err(StructureError::unknown(
        "node or segment set",
        name,
        node_sets.keys().map(|s| s.as_str()),
    ))
}

impl Structure {
    /// Evaluates every sealing gap on the current geometry (no allocation). Call it whenever the
    /// coupling needs fresh `h, e` ([`Structure::run_with`] calls it at every history row). A failing
    /// parametriser gives [`StructureError::LawFailed`].
    pub fn update_gaps(&mut self) -> Result<(), StructureError> {
        let t = self.clock.time;
        for g in &mut self.gaps {
            let pos = &self.nodes.pos;
            let mirror = |n: &u32| {
                let x = pos[*n as usize];
                [x[0], -x[1], x[2]]
            };
            for (b, x) in g.liner_buf.iter_mut().zip(
                g.liner_nodes
                    .iter()
                    .map(|&n| pos[n as usize])
                    .chain(g.liner_mirrored.iter().map(mirror)),
            ) {
                *b = x;
            }
            for (b, x) in g.piston_buf.iter_mut().zip(
                g.piston_nodes
                    .iter()
                    .map(|&n| pos[n as usize])
                    .chain(g.piston_mirrored.iter().map(mirror)),
            ) {
                *b = x;
            }
            let batch = GapBatch {
                liner_m: &g.liner_buf,
                piston_m: &g.piston_buf,
                time_s: t,
            };
            g.valid = g
                .parametriser
                .parametrise(&batch, &mut g.signals)
                .map_err(|message| StructureError::LawFailed {
                    kind: "gap parametriser",
                    law: g.parametriser.name().to_string(),
                    owner: format!("gap '{}'", g.name),
                    time_s: t,
                    message,
                })?;
        }
        Ok(())
    }

    /// The model's sealing gaps.
    pub fn gaps(&self) -> &[Gap] {
        &self.gaps
    }

    /// The gap called `name`; an unknown name is an error listing the gaps. Resolve it once at
    /// setup; [`Self::gap_signals`] takes the handle.
    pub fn gap_id(&self, name: &str) -> Result<GapId, StructureError> {
        self.gaps
            .iter()
            .position(|g| g.name == name)
            .map(GapId)
            .ok_or_else(|| {
                StructureError::unknown("gap", name, self.gaps.iter().map(|g| g.name.as_str()))
            })
    }

    /// Last signals `[h_m, e_m, tilt_rad, overlap_m]` of a gap (from [`Self::update_gaps`]).
    pub fn gap_signals(&self, gap: GapId) -> [f64; 4] {
        self.gaps[gap.0].signals
    }
}
