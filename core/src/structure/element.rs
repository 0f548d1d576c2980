//! The one-point hexahedron with Flanagan–Belytschko hourglass control: the element kernel of the
//! explicit loop, written over fixed-size arrays so it inlines and vectorises.
//!
//! Sources: D. P. Flanagan and T. Belytschko, "A uniform strain hexahedron and quadrilateral with
//! orthogonal hourglass control", IJNME 17 (1981) 679–706 (FB 1981); J. O. Hallquist, LS-DYNA
//! Theory Manual (2006), §3 (solid elements), §18 (bulk viscosity), §20 (time step).

/// Per-element state that changes every step (one cache line).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)]
pub struct ElementState {
    /// Cauchy stress, Voigt order `[xx, yy, zz, xy, yz, zx]` [Pa].
    pub stress: [f64; 6],
    /// Internal (strain + bulk-viscous) energy [J].
    pub internal_energy_j: f64,
    /// Hourglass energy [J].
    pub hourglass_energy_j: f64,
}

/// Constants of one part that the element kernel reads.
#[derive(Clone, Copy, Debug)]
pub struct ElementParams {
    /// Lamé λ [Pa].
    pub lambda: f64,
    /// Shear modulus μ [Pa].
    pub mu: f64,
    /// Density ρ (unscaled) [kg/m³].
    pub rho: f64,
    /// Dilatational wave speed c [m/s].
    pub c: f64,
    /// Hourglass coefficient QH.
    pub qh: f64,
    /// `true` for the FB stiffness form, `false` for the viscous form.
    pub hourglass_stiffness: bool,
    /// Quadratic bulk viscosity coefficient Q1 (0 disables).
    pub q1: f64,
    /// Linear bulk viscosity coefficient Q2 (0 disables).
    pub q2: f64,
}

/// The four hourglass base vectors Γ (FB 1981, Table 1, in the node order of this module).
pub const GAMMA: [[f64; 8]; 4] = [
    [1., 1., -1., -1., -1., -1., 1., 1.],
    [1., -1., -1., 1., -1., 1., 1., -1.],
    [1., -1., 1., -1., 1., -1., 1., -1.],
    [-1., 1., -1., 1., 1., -1., 1., -1.],
];

/// For node a, the six nodes its volume derivative depends on (FB 1981, Eq. 79 written with the
/// node ordering of this module).
const NEIGH: [[usize; 6]; 8] = [
    [1, 2, 3, 4, 5, 7],
    [2, 3, 0, 5, 6, 4],
    [3, 0, 1, 6, 7, 5],
    [0, 1, 2, 7, 4, 6],
    [7, 6, 5, 0, 3, 1],
    [4, 7, 6, 1, 0, 2],
    [5, 4, 7, 2, 1, 3],
    [6, 5, 4, 3, 2, 0],
];

#[inline(always)]
fn vd(a: &[f64; 8], b: &[f64; 8], n: &[usize; 6]) -> f64 {
    let (a0, a1, a2, a3, a4, a5) = (a[n[0]], a[n[1]], a[n[2]], a[n[3]], a[n[4]], a[n[5]]);
    let (b0, b1, b2, b3, b4, b5) = (b[n[0]], b[n[1]], b[n[2]], b[n[3]], b[n[4]], b[n[5]]);
    (a1 + a2) * (b0 + b1) - (a0 + a1) * (b1 + b2) + (a0 + a4) * (b3 + b4)
        - (a3 + a4) * (b0 + b4)
        - (a2 + a5) * (b3 + b5)
        + (a3 + a5) * (b2 + b5)
}

/// The uniform-strain gradient operator `B_a = ∂V/∂x_a` of the trilinear hexahedron (FB 1981,
/// Eq. 79): exact derivative of the element volume, so `Σ_a x_a ⊗ B_a = V·I` (patch test) and
/// `Σ_elements B_a = 0` at interior nodes (equilibrium under uniform stress).
#[inline(always)]
pub fn volume_derivatives(
    x: &[f64; 8],
    y: &[f64; 8],
    z: &[f64; 8],
) -> ([f64; 8], [f64; 8], [f64; 8]) {
    let mut bx = [0.0; 8];
    let mut by = [0.0; 8];
    let mut bz = [0.0; 8];
    const TWELFTH: f64 = 1.0 / 12.0;
    for a in 0..8 {
        let n = &NEIGH[a];
        bx[a] = vd(y, z, n) * TWELFTH;
        by[a] = vd(z, x, n) * TWELFTH;
        bz[a] = vd(x, y, n) * TWELFTH;
    }
    (bx, by, bz)
}

/// Volume of the trilinear hexahedron [m³]: `V = ⅓ Σ_a x_a·∂V/∂x_a` (V is homogeneous of degree 3).
pub fn hex_volume(x: &[f64; 8], y: &[f64; 8], z: &[f64; 8]) -> f64 {
    let (bx, by, bz) = volume_derivatives(x, y, z);
    let mut v = 0.0;
    for a in 0..8 {
        v += x[a] * bx[a] + y[a] * by[a] + z[a] * bz[a];
    }
    v / 3.0
}

/// Largest face area of a hexahedron [m²].
pub fn max_face_area(p: &[[f64; 3]; 8]) -> f64 {
    super::mesh::HEX_FACES
        .iter()
        .map(|f| {
            super::mesh::norm(super::mesh::quad_area_vector([
                p[f[0]], p[f[1]], p[f[2]], p[f[3]],
            ]))
        })
        .fold(0.0, f64::max)
}

/// Critical time step of one element: `L_e / c` with `L_e = V / A_max` (LS-DYNA Theory Manual
/// §20.2 for solids). The TSSFAC safety factor is applied by the caller.
pub fn element_critical_step(p: &[[f64; 3]; 8], c: f64) -> f64 {
    let x: [f64; 8] = std::array::from_fn(|a| p[a][0]);
    let y: [f64; 8] = std::array::from_fn(|a| p[a][1]);
    let z: [f64; 8] = std::array::from_fn(|a| p[a][2]);
    let v = hex_volume(&x, &y, &z);
    let amax = max_face_area(p);
    if v <= 0.0 || amax <= 0.0 {
        return 0.0;
    }
    v / amax / c
}

/// Result of one element evaluation.
pub struct ElementOutput {
    /// Nodal forces, `[fx0, fy0, fz0, fx1, ...]` [N].
    pub force: [f64; 24],
}

/// Nodal coordinates and velocities of one element, gathered.
pub struct ElementNodes {
    /// x coordinates [m].
    pub x: [f64; 8],
    /// y coordinates [m].
    pub y: [f64; 8],
    /// z coordinates [m].
    pub z: [f64; 8],
    /// x velocities [m/s].
    pub vx: [f64; 8],
    /// y velocities [m/s].
    pub vy: [f64; 8],
    /// z velocities [m/s].
    pub vz: [f64; 8],
}

/// One explicit step of one element: strain rate from the velocities at n−½, stress update with
/// the Jaumann rate, bulk viscosity, internal force and FB hourglass force at step n.
///
/// `dt_prev` is the step that moved the nodes from x^(n−1) to x^n (0 at the first step, so the
/// initial stress is not incremented). Returns the element volume, or `Err(volume)` when it is not
/// positive. `hg` is the stiffness-form state (integrated hourglass velocities, 12 values).
/// `len = [L_e, V0^(2/3)]` are the element's characteristic length (`V/A_max`, the time-step
/// length, used by the bulk viscosity) and area scale (hourglass coefficient), both from the
/// initial geometry (small strain).
#[inline(always)]
pub fn element_step(
    n: &ElementNodes,
    st: &mut ElementState,
    hg: &mut [f64; 12],
    len: &[f64; 2],
    p: &ElementParams,
    dt_prev: f64,
    force: &mut [f64; 24],
) -> Result<f64, f64> {
    // Coordinates relative to the centroid: translation-invariant round-off.
    let mut cx = 0.0;
    let mut cy = 0.0;
    let mut cz = 0.0;
    for a in 0..8 {
        cx += n.x[a];
        cy += n.y[a];
        cz += n.z[a];
    }
    cx *= 0.125;
    cy *= 0.125;
    cz *= 0.125;
    let x: [f64; 8] = std::array::from_fn(|a| n.x[a] - cx);
    let y: [f64; 8] = std::array::from_fn(|a| n.y[a] - cy);
    let z: [f64; 8] = std::array::from_fn(|a| n.z[a] - cz);

    // FB 1981 Eq. 79: B_a = ∂V/∂x_a; V = ⅓ Σ x_a·B_a.
    let (bx, by, bz) = volume_derivatives(&x, &y, &z);
    let mut vol = 0.0;
    for a in 0..8 {
        vol += x[a] * bx[a] + y[a] * by[a] + z[a] * bz[a];
    }
    vol *= 1.0 / 3.0;
    if !(vol > 0.0) {
        return Err(vol);
    }
    let inv_v = 1.0 / vol;

    // Velocity gradient L_ij = (1/V) Σ_a v_ai B_aj (FB 1981 Eq. 15, uniform strain).
    let mut l = [0.0f64; 9];
    for a in 0..8 {
        l[0] += n.vx[a] * bx[a];
        l[1] += n.vx[a] * by[a];
        l[2] += n.vx[a] * bz[a];
        l[3] += n.vy[a] * bx[a];
        l[4] += n.vy[a] * by[a];
        l[5] += n.vy[a] * bz[a];
        l[6] += n.vz[a] * bx[a];
        l[7] += n.vz[a] * by[a];
        l[8] += n.vz[a] * bz[a];
    }
    for v in &mut l {
        *v *= inv_v;
    }
    // Rate of deformation D (Voigt, tensor shear components) and spin W.
    let d = [
        l[0],
        l[4],
        l[8],
        0.5 * (l[1] + l[3]),
        0.5 * (l[5] + l[7]),
        0.5 * (l[6] + l[2]),
    ];
    let wxy = 0.5 * (l[1] - l[3]);
    let wyz = 0.5 * (l[5] - l[7]);
    let wzx = 0.5 * (l[6] - l[2]);
    let tr = d[0] + d[1] + d[2];

    if dt_prev > 0.0 {
        let s = st.stress;
        // Jaumann objective term: σ̇ = C:D + W·σ − σ·W (LS-DYNA Theory Manual §3, Eq. 3.4).
        // W = [[0, wxy, −wzx], [−wxy, 0, wyz], [wzx, −wyz, 0]]; M = W·σ, rotation = M + Mᵀ.
        let (sxx, syy, szz, sxy, syz, szx) = (s[0], s[1], s[2], s[3], s[4], s[5]);
        let m00 = wxy * sxy - wzx * szx;
        let m11 = -wxy * sxy + wyz * syz;
        let m22 = wzx * szx - wyz * syz;
        let m01 = wxy * syy - wzx * syz;
        let m10 = -wxy * sxx + wyz * szx;
        let m12 = -wxy * szx + wyz * szz;
        let m21 = wzx * sxy - wyz * syy;
        let m20 = wzx * sxx - wyz * sxy;
        let m02 = wxy * syz - wzx * szz;
        let rot = [
            2.0 * m00,
            2.0 * m11,
            2.0 * m22,
            m01 + m10,
            m12 + m21,
            m20 + m02,
        ];
        // Hooke: σ̇ = λ tr(D) I + 2μ D.
        let lt = p.lambda * tr;
        let two_mu = 2.0 * p.mu;
        let mut new = [0.0; 6];
        for k in 0..6 {
            let iso = if k < 3 { lt } else { 0.0 };
            new[k] = s[k] + dt_prev * (iso + two_mu * d[k] + rot[k]);
        }
        // Internal energy, trapezoidal in stress: ΔE = Δt·V·½(σⁿ⁻¹+σⁿ):D.
        let mut w = 0.0;
        for k in 0..6 {
            let f = if k < 3 { 1.0 } else { 2.0 };
            w += f * 0.5 * (s[k] + new[k]) * d[k];
        }
        st.internal_energy_j += dt_prev * vol * w;
        st.stress = new;
    }

    // Bulk viscosity (LS-DYNA Theory Manual §18): q = ρ l (Q1 l ε̇² − Q2 c ε̇) for ε̇_kk < 0, with
    // l = L_e = V/A_max, the length of the time-step estimate: with l = V^(1/3) a flat element's
    // viscosity would exceed what TSSFAC 0.9 leaves room for and the step goes unstable.
    let l_e = len[0];
    let q = if tr < 0.0 {
        p.rho * l_e * (p.q1 * l_e * tr * tr - p.q2 * p.c * tr)
    } else {
        0.0
    };
    st.internal_energy_j += -q * tr * vol * dt_prev;

    // Internal force f_a = −(σ − q I)·B_a (FB 1981 Eq. 20).
    let s = st.stress;
    let sxx = s[0] - q;
    let syy = s[1] - q;
    let szz = s[2] - q;
    for a in 0..8 {
        force[3 * a] = -(sxx * bx[a] + s[3] * by[a] + s[5] * bz[a]);
        force[3 * a + 1] = -(s[3] * bx[a] + syy * by[a] + s[4] * bz[a]);
        force[3 * a + 2] = -(s[5] * bx[a] + s[4] * by[a] + szz * bz[a]);
    }

    // Flanagan–Belytschko hourglass control (FB 1981 Eqs. 57–60): γ_α = Γ_α − (1/V)(Γ_α·x_i) B_i,
    // hourglass rates h_α = Σ_a v_a γ_αa, forces −a_h Σ_α h_α γ_α (viscous) and −k_h Σ_α g_α γ_α
    // (stiffness, g_α = ∫ h_α dt). Viscous coefficient a_h = QH·ρ·c·V^(2/3)/4 (LS-DYNA §3.6).
    if p.qh > 0.0 {
        let a_h = p.qh * p.rho * p.c * len[1] * 0.25;
        let k_h = if p.hourglass_stiffness {
            let mut bb = 0.0;
            for a in 0..8 {
                bb += bx[a] * bx[a] + by[a] * by[a] + bz[a] * bz[a];
            }
            // FB 1981 Eq. 64 form: k = QH·(λ+2μ)·(B·B)/(3V).
            p.qh * (p.lambda + 2.0 * p.mu) * bb * inv_v / 3.0
        } else {
            0.0
        };
        let mut power = 0.0;
        for (al, gam) in GAMMA.iter().enumerate() {
            let mut hx = 0.0;
            let mut hy = 0.0;
            let mut hz = 0.0;
            for a in 0..8 {
                hx += gam[a] * x[a];
                hy += gam[a] * y[a];
                hz += gam[a] * z[a];
            }
            let mut g = [0.0; 8];
            for a in 0..8 {
                g[a] = gam[a] - inv_v * (bx[a] * hx + by[a] * hy + bz[a] * hz);
            }
            let mut qx = 0.0;
            let mut qy = 0.0;
            let mut qz = 0.0;
            for a in 0..8 {
                qx += g[a] * n.vx[a];
                qy += g[a] * n.vy[a];
                qz += g[a] * n.vz[a];
            }
            let mut fx = a_h * qx;
            let mut fy = a_h * qy;
            let mut fz = a_h * qz;
            power += a_h * (qx * qx + qy * qy + qz * qz);
            if p.hourglass_stiffness {
                let h = &mut hg[3 * al..3 * al + 3];
                h[0] += dt_prev * qx;
                h[1] += dt_prev * qy;
                h[2] += dt_prev * qz;
                fx += k_h * h[0];
                fy += k_h * h[1];
                fz += k_h * h[2];
                power += k_h * (h[0] * qx + h[1] * qy + h[2] * qz);
            }
            for a in 0..8 {
                force[3 * a] -= fx * g[a];
                force[3 * a + 1] -= fy * g[a];
                force[3 * a + 2] -= fz * g[a];
            }
        }
        st.hourglass_energy_j += power * dt_prev;
    }
    Ok(vol)
}

/// Von Mises equivalent stress of a Voigt stress `[xx, yy, zz, xy, yz, zx]` [Pa].
pub fn von_mises(s: &[f64; 6]) -> f64 {
    let a = (s[0] - s[1]).powi(2) + (s[1] - s[2]).powi(2) + (s[2] - s[0]).powi(2);
    (0.5 * a + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distorted() -> ([f64; 8], [f64; 8], [f64; 8]) {
        let base = [
            [0., 0., 0.],
            [1., 0., 0.],
            [1., 1., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [1., 0., 1.],
            [1., 1., 1.],
            [0., 1., 1.],
        ];
        let pert = [
            [0.05, -0.02, 0.03],
            [0.1, 0.04, -0.05],
            [-0.07, 0.12, 0.02],
            [0.03, -0.06, 0.08],
            [-0.04, 0.05, -0.1],
            [0.09, -0.03, 0.06],
            [0.02, 0.11, -0.04],
            [-0.08, 0.01, 0.05],
        ];
        let x = std::array::from_fn(|a| 2.0 * (base[a][0] + pert[a][0]) + 3.0);
        let y = std::array::from_fn(|a| 1.5 * (base[a][1] + pert[a][1]) - 1.0);
        let z = std::array::from_fn(|a| base[a][2] + pert[a][2]);
        (x, y, z)
    }

    /// Trilinear volume by 2×2×2 Gauss quadrature of det J (exact for the trilinear map).
    fn gauss_volume(x: &[f64; 8], y: &[f64; 8], z: &[f64; 8]) -> f64 {
        const XI: [f64; 8] = [-1., 1., 1., -1., -1., 1., 1., -1.];
        const ETA: [f64; 8] = [-1., -1., 1., 1., -1., -1., 1., 1.];
        const ZETA: [f64; 8] = [-1., -1., -1., -1., 1., 1., 1., 1.];
        let g = 1.0 / 3f64.sqrt();
        let mut v = 0.0;
        for &s in &[-g, g] {
            for &t in &[-g, g] {
                for &u in &[-g, g] {
                    let mut j = [[0.0; 3]; 3];
                    for a in 0..8 {
                        let dn = [
                            XI[a] * (1.0 + ETA[a] * t) * (1.0 + ZETA[a] * u) / 8.0,
                            ETA[a] * (1.0 + XI[a] * s) * (1.0 + ZETA[a] * u) / 8.0,
                            ZETA[a] * (1.0 + XI[a] * s) * (1.0 + ETA[a] * t) / 8.0,
                        ];
                        for k in 0..3 {
                            j[0][k] += x[a] * dn[k];
                            j[1][k] += y[a] * dn[k];
                            j[2][k] += z[a] * dn[k];
                        }
                    }
                    let det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
                        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
                        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
                    v += det;
                }
            }
        }
        v
    }

    #[test]
    fn volume_matches_gauss_and_derivative_is_exact() {
        let (x, y, z) = distorted();
        let v = hex_volume(&x, &y, &z);
        let vg = gauss_volume(&x, &y, &z);
        assert!((v - vg).abs() < 1e-12 * vg, "{v} vs {vg}");
        let (bx, by, bz) = volume_derivatives(&x, &y, &z);
        let h = 1e-6;
        for a in 0..8 {
            for (dir, b) in [(0, bx[a]), (1, by[a]), (2, bz[a])] {
                let (mut xp, mut yp, mut zp) = (x, y, z);
                let (mut xm, mut ym, mut zm) = (x, y, z);
                match dir {
                    0 => {
                        xp[a] += h;
                        xm[a] -= h
                    }
                    1 => {
                        yp[a] += h;
                        ym[a] -= h
                    }
                    _ => {
                        zp[a] += h;
                        zm[a] -= h
                    }
                }
                let fd = (gauss_volume(&xp, &yp, &zp) - gauss_volume(&xm, &ym, &zm)) / (2.0 * h);
                assert!((fd - b).abs() < 1e-7, "node {a} dir {dir}: {fd} vs {b}");
            }
        }
        // Σ x_a ⊗ B_a = V I.
        let mut m = [[0.0; 3]; 3];
        for a in 0..8 {
            let xa = [x[a], y[a], z[a]];
            let ba = [bx[a], by[a], bz[a]];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += xa[i] * ba[j];
                }
            }
        }
        for (i, row) in m.iter().enumerate() {
            for (j, mij) in row.iter().enumerate() {
                let e = if i == j { v } else { 0.0 };
                assert!((mij - e).abs() < 1e-12 * v.abs().max(1.0));
            }
        }
    }

    #[test]
    fn hourglass_vectors_are_orthogonal_to_linear_fields() {
        let (x, y, z) = distorted();
        let (bx, by, bz) = volume_derivatives(&x, &y, &z);
        let v = hex_volume(&x, &y, &z);
        for gam in GAMMA {
            let hx: f64 = (0..8).map(|a| gam[a] * x[a]).sum();
            let hy: f64 = (0..8).map(|a| gam[a] * y[a]).sum();
            let hz: f64 = (0..8).map(|a| gam[a] * z[a]).sum();
            let g: Vec<f64> = (0..8)
                .map(|a| gam[a] - (bx[a] * hx + by[a] * hy + bz[a] * hz) / v)
                .collect();
            // γ·x = 0 and γ·1 = 0: a linear velocity field excites no hourglass force.
            for f in [&x, &y, &z] {
                let s: f64 = (0..8).map(|a| g[a] * f[a]).sum();
                assert!(s.abs() < 1e-12, "{s}");
            }
            let s: f64 = g.iter().sum();
            assert!(s.abs() < 1e-12);
        }
    }

    #[test]
    fn degenerate_tet_volume() {
        let p = [
            [0., 0., 0.],
            [1., 0., 0.],
            [0., 1., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [0., 0., 1.],
            [0., 0., 1.],
            [0., 0., 1.],
        ];
        let x = std::array::from_fn(|a| p[a][0]);
        let y = std::array::from_fn(|a| p[a][1]);
        let z = std::array::from_fn(|a| p[a][2]);
        assert!((hex_volume(&x, &y, &z) - 1.0 / 6.0).abs() < 1e-14);
    }
}
