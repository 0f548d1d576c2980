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
    // The stiffness form has no viscous part (LS-DYNA IHQ 4/5): a_h = 0 there, so the stable
    // step needs no reduction for hourglass viscosity.
    if p.qh > 0.0 {
        let a_h = if p.hourglass_stiffness {
            0.0
        } else {
            p.qh * p.rho * p.c * len[1] * 0.25
        };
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
                // Stored energy ½·k_h·g² exactly: the midpoint g − ½·Δt·h of the increment
                // (g_new·h·Δt overstates it by ½·k_h·(Δt·h)² every step).
                let half = 0.5 * dt_prev;
                power += k_h
                    * ((h[0] - half * qx) * qx + (h[1] - half * qy) * qy + (h[2] - half * qz) * qz);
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

// ------------------------------------------------------------------ fused block kernel

/// `W` elements side by side, one per lane: every operation is element-wise, so the same source
/// is the scalar kernel (`W = 1`) and, auto-vectorised, the SIMD one (`W = 2, 4`), with results
/// that do not depend on `W` or the instruction set (no fused multiply-add, same order).
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct Lanes<const W: usize>(pub [f64; W]);

impl<const W: usize> Lanes<W> {
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Lanes([v; W])
    }
    // Plain loops over the lanes, not `array::from_fn`/`map`: in the large kernel function their
    // helpers were left out of line (calls, and `vzeroupper` around them in the AVX build).
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for l in 0..W {
            r[l] = f(self.0[l], o.0[l]);
        }
        Lanes(r)
    }
    /// `self` where `t < 0`, else 0.
    #[inline(always)]
    fn where_negative(self, t: Self) -> Self {
        let mut r = self.0;
        for l in 0..W {
            if !(t.0[l] < 0.0) {
                r[l] = 0.0;
            }
        }
        Lanes(r)
    }
}

/// `[e(0), …, e(7)]` for an expression `e` of `$a`, written out: macros, not closures, because
/// in the large kernel function closures passed to small helpers were left out of line.
macro_rules! arr8 {
    ($a:ident => $e:expr) => {
        [
            {
                let $a = 0;
                $e
            },
            {
                let $a = 1;
                $e
            },
            {
                let $a = 2;
                $e
            },
            {
                let $a = 3;
                $e
            },
            {
                let $a = 4;
                $e
            },
            {
                let $a = 5;
                $e
            },
            {
                let $a = 6;
                $e
            },
            {
                let $a = 7;
                $e
            },
        ]
    };
}

/// `[e(0), e(1), e(2)]`.
macro_rules! arr3 {
    ($a:ident => $e:expr) => {
        [
            {
                let $a = 0;
                $e
            },
            {
                let $a = 1;
                $e
            },
            {
                let $a = 2;
                $e
            },
        ]
    };
}

/// `Lanes<W>` with lane `$l` equal to `$e`.
macro_rules! lanes {
    ($w:ident, $l:ident => $e:expr) => {{
        let mut r = [0.0; $w];
        for $l in 0..$w {
            r[$l] = $e;
        }
        Lanes::<$w>(r)
    }};
}

macro_rules! lanes_op {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl<const W: usize> std::ops::$tr for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const W: usize> std::ops::$atr for Lanes<W> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                *self = self.zip(o, |a, b| a $op b);
            }
        }
    };
}
lanes_op!(Add, add, AddAssign, add_assign, +);
lanes_op!(Sub, sub, SubAssign, sub_assign, -);
lanes_op!(Mul, mul, MulAssign, mul_assign, *);
lanes_op!(Div, div, DivAssign, div_assign, /);

impl<const W: usize> std::ops::Neg for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = -*v;
        }
        Lanes(r)
    }
}

type L8<const W: usize> = [Lanes<W>; 8];

/// The four sums `Γ_α·u` of one nodal component (FB 1981 Table 1), as a butterfly: 18 additions
/// instead of 28. Multiplying by ±1 is exact, so the sums equal the plain ones up to association.
#[inline(always)]
fn gamma_dot<const W: usize>(u: &L8<W>) -> [Lanes<W>; 4] {
    let (s01, s23, s45, s67) = (u[0] + u[1], u[2] + u[3], u[4] + u[5], u[6] + u[7]);
    let (d01, d23, d45, d67) = (u[0] - u[1], u[2] - u[3], u[4] - u[5], u[6] - u[7]);
    let (p, q) = (d01 + d67, d23 + d45);
    [
        (s01 + s67) - (s23 + s45),
        p - q,
        p + q,
        (d67 - d01) + (d45 - d23),
    ]
}

/// `Σ_α Γ_αa F_α` for the eight nodes (the transpose of [`gamma_dot`]).
#[inline(always)]
fn gamma_spread<const W: usize>(f: &[Lanes<W>; 4]) -> L8<W> {
    let (a, b) = (f[0] + f[1], f[0] - f[1]);
    let (c, d) = (f[2] - f[3], f[2] + f[3]);
    [a + c, b - c, c - a, -(b + c), d - a, -(b + d), a + d, b - d]
}

#[inline(always)]
fn vd_lanes<const W: usize>(a: &L8<W>, b: &L8<W>, n: &[usize; 6]) -> Lanes<W> {
    let (a0, a1, a2, a3, a4, a5) = (a[n[0]], a[n[1]], a[n[2]], a[n[3]], a[n[4]], a[n[5]]);
    let (b0, b1, b2, b3, b4, b5) = (b[n[0]], b[n[1]], b[n[2]], b[n[3]], b[n[4]], b[n[5]]);
    (a1 + a2) * (b0 + b1) - (a0 + a1) * (b1 + b2) + (a0 + a4) * (b3 + b4)
        - (a3 + a4) * (b0 + b4)
        - (a2 + a5) * (b3 + b5)
        + (a3 + a5) * (b2 + b5)
}

/// Gathered nodes and state of `W` elements.
pub(crate) struct Block<const W: usize> {
    /// Nodal coordinates and velocities (velocities at n−½).
    pub x: [L8<W>; 3],
    pub v: [L8<W>; 3],
    /// Cauchy stress, Voigt order.
    pub stress: [Lanes<W>; 6],
    pub internal_energy_j: Lanes<W>,
    pub hourglass_energy_j: Lanes<W>,
    /// Stiffness-form hourglass state (only with `STIFF`).
    pub hg: [Lanes<W>; 12],
    /// `[L_e, V0^(2/3)]`.
    pub len: [Lanes<W>; 2],
}

/// [`element_step`] for `W` elements at once, fused and with the hourglass algebra regrouped:
/// the same equations, equal to round-off. `STIFF` selects the FB stiffness form at compile time.
/// Updates the state in `b` and returns the volumes (the caller rejects non-positive ones) and
/// the nodal forces `f[i][a]` (component i, node a).
#[inline(always)]
pub(crate) fn element_block<const W: usize, const STIFF: bool>(
    b: &mut Block<W>,
    p: &ElementParams,
    dt_prev: f64,
) -> (Lanes<W>, [L8<W>; 3]) {
    type V<const W: usize> = Lanes<W>;
    let zero = V::<W>::splat(0.0);
    // Coordinates relative to the centroid: translation-invariant round-off.
    let rel: [L8<W>; 3] = arr3!(i => {
        let u = &b.x[i];
        let mut c = zero;
        for a in 0..8 {
            c += u[a];
        }
        c *= V::splat(0.125);
        arr8!(a => u[a] - c)
    });
    let [x, y, z] = &rel;
    let [vx, vy, vz] = &b.v;

    // FB 1981 Eq. 79: B_a = ∂V/∂x_a; V = ⅓ Σ x_a·B_a.
    const TWELFTH: f64 = 1.0 / 12.0;
    let tw = V::splat(TWELFTH);
    let bx: L8<W> = arr8!(a => vd_lanes(y, z, &NEIGH[a]) * tw);
    let by: L8<W> = arr8!(a => vd_lanes(z, x, &NEIGH[a]) * tw);
    let bz: L8<W> = arr8!(a => vd_lanes(x, y, &NEIGH[a]) * tw);
    let mut vol = zero;
    for a in 0..8 {
        vol += x[a] * bx[a] + y[a] * by[a] + z[a] * bz[a];
    }
    vol *= V::splat(1.0 / 3.0);
    let inv_v = V::splat(1.0) / vol;

    // Velocity gradient L_ij = (1/V) Σ_a v_ai B_aj (FB 1981 Eq. 15, uniform strain).
    let mut l = [zero; 9];
    for a in 0..8 {
        l[0] += vx[a] * bx[a];
        l[1] += vx[a] * by[a];
        l[2] += vx[a] * bz[a];
        l[3] += vy[a] * bx[a];
        l[4] += vy[a] * by[a];
        l[5] += vy[a] * bz[a];
        l[6] += vz[a] * bx[a];
        l[7] += vz[a] * by[a];
        l[8] += vz[a] * bz[a];
    }
    for v in &mut l {
        *v *= inv_v;
    }
    // Rate of deformation D (Voigt, tensor shear components) and spin W.
    let half = V::splat(0.5);
    let d = [
        l[0],
        l[4],
        l[8],
        half * (l[1] + l[3]),
        half * (l[5] + l[7]),
        half * (l[6] + l[2]),
    ];
    let wxy = half * (l[1] - l[3]);
    let wyz = half * (l[5] - l[7]);
    let wzx = half * (l[6] - l[2]);
    let tr = d[0] + d[1] + d[2];

    let dt = V::splat(dt_prev);
    if dt_prev > 0.0 {
        let s = b.stress;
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
        let two = V::splat(2.0);
        let rot = [
            two * m00,
            two * m11,
            two * m22,
            m01 + m10,
            m12 + m21,
            m20 + m02,
        ];
        // Hooke: σ̇ = λ tr(D) I + 2μ D.
        let lt = V::splat(p.lambda) * tr;
        let two_mu = V::splat(2.0 * p.mu);
        let mut new = [zero; 6];
        for k in 0..6 {
            let iso = if k < 3 { lt } else { zero };
            new[k] = s[k] + dt * (iso + two_mu * d[k] + rot[k]);
        }
        // Internal energy, trapezoidal in stress: ΔE = Δt·V·½(σⁿ⁻¹+σⁿ):D.
        let mut w = zero;
        for k in 0..6 {
            let f = V::splat(if k < 3 { 1.0 } else { 2.0 });
            w += f * half * (s[k] + new[k]) * d[k];
        }
        b.internal_energy_j += dt * vol * w;
        b.stress = new;
    }

    // Bulk viscosity (LS-DYNA Theory Manual §18): q = ρ l (Q1 l ε̇² − Q2 c ε̇) for ε̇_kk < 0, with
    // l = L_e = V/A_max, the length of the time-step estimate (see `element_step`).
    let l_e = b.len[0];
    let q = (V::splat(p.rho) * l_e * (V::splat(p.q1) * l_e * tr * tr - V::splat(p.q2 * p.c) * tr))
        .where_negative(tr);
    b.internal_energy_j += -q * tr * vol * dt;

    // Internal force f_a = −(σ − q I)·B_a (FB 1981 Eq. 20), with the hourglass force folded in:
    // f_a = −T·B_a − Σ_α Γ_αa F_α, T = σ − q I − (1/V) Σ_α F_α ⊗ h_α (below).
    let s = b.stress;
    let mut t = [
        [s[0] - q, s[3], s[5]],
        [s[3], s[1] - q, s[4]],
        [s[5], s[4], s[2] - q],
    ];
    let mut g = [[zero; 8]; 3];

    // Flanagan–Belytschko hourglass control (FB 1981 Eqs. 57–60): γ_α = Γ_α − (1/V)(Γ_α·x_i) B_i,
    // hourglass rates h_α = Σ_a v_a γ_αa, forces −a_h Σ_α h_α γ_α (viscous) and −k_h Σ_α g_α γ_α
    // (stiffness, g_α = ∫ h_α dt). Viscous coefficient a_h = QH·ρ·c·V^(2/3)/4 (LS-DYNA §3.6).
    // Regrouped without forming γ: with H_α = Γ_α·x and L the velocity gradient,
    // Σ_a v_a γ_αa = Γ_α·v − L·H_α, and Σ_α F_α γ_αa = Σ_α Γ_αa F_α − (1/V)(Σ_α F_α ⊗ H_α)·B_a.
    // The stiffness form has no viscous part (LS-DYNA IHQ 4/5).
    if p.qh > 0.0 {
        let a_h = if STIFF {
            zero
        } else {
            V::splat(p.qh * p.rho * p.c) * b.len[1] * V::splat(0.25)
        };
        let k_h = if STIFF {
            let mut bb = zero;
            for a in 0..8 {
                bb += bx[a] * bx[a] + by[a] * by[a] + bz[a] * bz[a];
            }
            // FB 1981 Eq. 64 form: k = QH·(λ+2μ)·(B·B)/(3V).
            V::splat(p.qh * (p.lambda + 2.0 * p.mu)) * bb * inv_v / V::splat(3.0)
        } else {
            zero
        };
        let hx = gamma_dot(x);
        let hy = gamma_dot(y);
        let hz = gamma_dot(z);
        let gv = [gamma_dot(vx), gamma_dot(vy), gamma_dot(vz)];
        let mut fa = [[zero; 4]; 3];
        let mut m = [[zero; 3]; 3];
        let mut power = zero;
        for al in 0..4 {
            let h = [hx[al], hy[al], hz[al]];
            let mut qv = [zero; 3];
            for i in 0..3 {
                qv[i] = gv[i][al] - (l[3 * i] * h[0] + l[3 * i + 1] * h[1] + l[3 * i + 2] * h[2]);
            }
            let mut fv = [a_h * qv[0], a_h * qv[1], a_h * qv[2]];
            power += a_h * (qv[0] * qv[0] + qv[1] * qv[1] + qv[2] * qv[2]);
            if STIFF {
                let gs = &mut b.hg[3 * al..3 * al + 3];
                for i in 0..3 {
                    gs[i] += dt * qv[i];
                    fv[i] += k_h * gs[i];
                }
                // Stored energy ½·k_h·g² exactly: the midpoint g − ½·Δt·h of the increment.
                let half = V::splat(0.5) * dt;
                power += k_h
                    * ((gs[0] - half * qv[0]) * qv[0]
                        + (gs[1] - half * qv[1]) * qv[1]
                        + (gs[2] - half * qv[2]) * qv[2]);
            }
            for i in 0..3 {
                fa[i][al] = fv[i];
                for j in 0..3 {
                    m[i][j] += fv[i] * h[j];
                }
            }
        }
        b.hourglass_energy_j += power * dt;
        for i in 0..3 {
            for j in 0..3 {
                t[i][j] -= inv_v * m[i][j];
            }
            g[i] = gamma_spread(&fa[i]);
        }
    }
    let f = arr3!(i => {
        let [ti0, ti1, ti2] = t[i];
        arr8!(a => -(ti0 * bx[a] + ti1 * by[a] + ti2 * bz[a]) - g[i][a])
    });
    (vol, f)
}

/// Node forces of the element phase, shared by the element chunks that run at the same time.
///
/// Chunks of one colour touch disjoint node sets (checked when the schedule is built), so their
/// scatter-adds never alias; within one chunk the adds are sequential.
pub(crate) struct NodeForces<'a> {
    ptr: *mut [f64; 3],
    len: usize,
    _life: std::marker::PhantomData<&'a mut [[f64; 3]]>,
}

// SAFETY: only `add` writes through the pointer, and its contract (no concurrent adds to one
// node) is what the colouring provides.
unsafe impl Sync for NodeForces<'_> {}

impl<'a> NodeForces<'a> {
    pub fn new(f: &'a mut [[f64; 3]]) -> Self {
        NodeForces {
            ptr: f.as_mut_ptr(),
            len: f.len(),
            _life: std::marker::PhantomData,
        }
    }

    /// Adds `f` to node `i`.
    ///
    /// # Safety
    /// No other thread may access node `i` during the call.
    #[inline(always)]
    unsafe fn add(&self, i: usize, f: [f64; 3]) {
        assert!(i < self.len);
        let p = &mut *self.ptr.add(i);
        p[0] += f[0];
        p[1] += f[1];
        p[2] += f[2];
    }
}

/// Inputs of the element phase that all elements share.
pub(crate) struct ElementInputs<'a> {
    pub conn: &'a [[u32; 8]],
    pub len: &'a [[f64; 2]],
    pub pos: &'a [[f64; 3]],
    pub vel: &'a [[f64; 3]],
    pub params: &'a ElementParams,
    pub dt_prev: f64,
}

/// Gather → kernel → scatter for `W` consecutive elements starting at `e`; `st` and `hg` are the
/// states of exactly these elements.
#[inline(always)]
fn run_block<const W: usize, const STIFF: bool>(
    inp: &ElementInputs,
    e: usize,
    st: &mut [ElementState],
    hg: &mut [[f64; 12]],
    force: &NodeForces,
) -> Result<(), (usize, f64)> {
    // Built lane by lane without zero-filling first (that showed up as a memset per block).
    let conn: &[[u32; 8]; W] = inp.conn[e..e + W].try_into().unwrap();
    let st: &mut [ElementState; W] = st.try_into().unwrap();
    let hg: &mut [[f64; 12]; W] = hg.try_into().unwrap();
    let len: &[[f64; 2]; W] = inp.len[e..e + W].try_into().unwrap();
    let (pos, vel) = (inp.pos, inp.vel);
    let zero = Lanes::<W>::splat(0.0);
    let mut b = Block::<W> {
        x: arr3!(i => arr8!(a => lanes!(W, l => pos[conn[l][a] as usize][i]))),
        v: arr3!(i => arr8!(a => lanes!(W, l => vel[conn[l][a] as usize][i]))),
        stress: [zero; 6],
        internal_energy_j: lanes!(W, l => st[l].internal_energy_j),
        hourglass_energy_j: lanes!(W, l => st[l].hourglass_energy_j),
        hg: [zero; 12],
        len: [lanes!(W, l => len[l][0]), lanes!(W, l => len[l][1])],
    };
    for k in 0..6 {
        b.stress[k] = lanes!(W, l => st[l].stress[k]);
    }
    if STIFF {
        for k in 0..12 {
            b.hg[k] = lanes!(W, l => hg[l][k]);
        }
    }
    let (vol, f) = element_block::<W, STIFF>(&mut b, inp.params, inp.dt_prev);
    if let Some(l) = (0..W).find(|&l| !(vol.0[l] > 0.0)) {
        return Err((e + l, vol.0[l]));
    }
    for l in 0..W {
        let s = &mut st[l];
        for k in 0..6 {
            s.stress[k] = b.stress[k].0[l];
        }
        s.internal_energy_j = b.internal_energy_j.0[l];
        s.hourglass_energy_j = b.hourglass_energy_j.0[l];
        if STIFF {
            for k in 0..12 {
                hg[l][k] = b.hg[k].0[l];
            }
        }
        for a in 0..8 {
            // SAFETY: see `NodeForces`; the caller runs this chunk alone on its nodes.
            unsafe {
                force.add(
                    conn[l][a] as usize,
                    [f[0][a].0[l], f[1][a].0[l], f[2][a].0[l]],
                )
            };
        }
    }
    Ok(())
}

#[inline(always)]
fn run_range_impl<const W: usize, const STIFF: bool>(
    inp: &ElementInputs,
    first: usize,
    st: &mut [ElementState],
    hg: &mut [[f64; 12]],
    force: &NodeForces,
) -> Result<(), (usize, f64)> {
    let n = st.len();
    let full = n - n % W;
    let mut k = 0;
    while k < full {
        run_block::<W, STIFF>(inp, first + k, &mut st[k..k + W], &mut hg[k..k + W], force)?;
        k += W;
    }
    while k < n {
        run_block::<1, STIFF>(inp, first + k, &mut st[k..k + 1], &mut hg[k..k + 1], force)?;
        k += 1;
    }
    Ok(())
}

/// Lanes of the block kernel: two f64 lanes are one SSE2 register of the baseline x86-64
/// target. Measured on the 50 653-hex bench block (element-cycles/s, same run): 2 lanes 8.0 M,
/// 4 lanes (AVX2, dispatched at run time) 7.1 M, 1 lane (scalar) about 2/3 of 2 lanes.
const LANES: usize = 2;

/// The element phase for the consecutive elements `first..first + st.len()` of one part:
/// strain rate, stress, bulk viscosity, internal and hourglass forces, scatter-added into
/// `force`. `hg` must have the length of `st`. Returns the first element with a non-positive
/// volume, and its volume.
///
/// # Safety
/// No other thread may access the forces of the nodes of these elements during the call.
pub(crate) unsafe fn calc_element_range(
    inp: &ElementInputs,
    first: usize,
    st: &mut [ElementState],
    hg: &mut [[f64; 12]],
    force: &NodeForces,
) -> Result<(), (usize, f64)> {
    assert_eq!(st.len(), hg.len());
    assert_eq!(inp.pos.len(), inp.vel.len());
    if inp.params.hourglass_stiffness {
        run_range_impl::<LANES, true>(inp, first, st, hg, force)
    } else {
        run_range_impl::<LANES, false>(inp, first, st, hg, force)
    }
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

    /// xorshift64*: deterministic pseudo-random numbers in [-1, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let r = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (r >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    fn params(stiff: bool) -> ElementParams {
        ElementParams {
            lambda: 1.21e11,
            mu: 8.08e10,
            rho: 7850.0,
            c: 6001.0,
            qh: 0.1,
            hourglass_stiffness: stiff,
            q1: 1.5,
            q2: 0.06,
        }
    }

    fn close(a: &[f64], b: &[f64], scale: f64, what: &str) {
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-12 * scale,
                "{what}[{k}]: {x} vs {y} (scale {scale})"
            );
        }
    }

    /// The fused block kernel against the reference `element_step`, element by element, on
    /// randomly distorted elements with random velocities and stresses (compression and
    /// tension, so the bulk viscosity is on and off), both hourglass forms, first and later
    /// steps, and an element count that leaves a remainder after the lanes.
    #[test]
    fn fused_kernel_matches_reference_on_distorted_elements() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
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
        let ne = 37;
        let h = 2e-3;
        let mut pos = Vec::new();
        let mut vel = Vec::new();
        let mut conn = Vec::new();
        let mut len = Vec::new();
        for e in 0..ne {
            let off = [rng.next(), rng.next(), rng.next()];
            let grad: [f64; 9] = std::array::from_fn(|_| 50.0 * rng.next());
            let mut p = [[0.0; 3]; 8];
            for a in 0..8 {
                for i in 0..3 {
                    p[a][i] = off[i] + h * (base[a][i] + 0.15 * rng.next());
                }
                let v: [f64; 3] = std::array::from_fn(|i| {
                    let lin: f64 = (0..3).map(|j| grad[3 * i + j] * p[a][j]).sum();
                    lin + 0.3 * rng.next()
                });
                pos.push(p[a]);
                vel.push(v);
            }
            conn.push(std::array::from_fn(|a| (8 * e + a) as u32));
            let x = p.map(|q| q[0]);
            let y = p.map(|q| q[1]);
            let z = p.map(|q| q[2]);
            let v0 = hex_volume(&x, &y, &z);
            len.push([element_critical_step(&p, 1.0), v0.powf(2.0 / 3.0)]);
        }
        for stiff in [false, true] {
            let prm = params(stiff);
            for dt_prev in [0.0, 3e-8] {
                let mut st: Vec<ElementState> = (0..ne)
                    .map(|_| ElementState {
                        stress: std::array::from_fn(|_| 2e8 * rng.next()),
                        internal_energy_j: rng.next().abs(),
                        hourglass_energy_j: 0.1 * rng.next().abs(),
                    })
                    .collect();
                let mut hg: Vec<[f64; 12]> = (0..ne)
                    .map(|_| std::array::from_fn(|_| 1e-6 * rng.next()))
                    .collect();
                let (mut st_ref, mut hg_ref) = (st.clone(), hg.clone());
                let mut f_ref = vec![[0.0; 24]; ne];
                for e in 0..ne {
                    let n = ElementNodes {
                        x: std::array::from_fn(|a| pos[8 * e + a][0]),
                        y: std::array::from_fn(|a| pos[8 * e + a][1]),
                        z: std::array::from_fn(|a| pos[8 * e + a][2]),
                        vx: std::array::from_fn(|a| vel[8 * e + a][0]),
                        vy: std::array::from_fn(|a| vel[8 * e + a][1]),
                        vz: std::array::from_fn(|a| vel[8 * e + a][2]),
                    };
                    element_step(
                        &n,
                        &mut st_ref[e],
                        &mut hg_ref[e],
                        &len[e],
                        &prm,
                        dt_prev,
                        &mut f_ref[e],
                    )
                    .unwrap();
                }
                let mut force = vec![[0.0; 3]; pos.len()];
                let inp = ElementInputs {
                    conn: &conn,
                    len: &len,
                    pos: &pos,
                    vel: &vel,
                    params: &prm,
                    dt_prev,
                };
                // SAFETY: one thread.
                unsafe {
                    calc_element_range(&inp, 0, &mut st, &mut hg, &NodeForces::new(&mut force))
                }
                .unwrap();
                for e in 0..ne {
                    // Each node belongs to one element: the node forces are the element forces.
                    let f: Vec<f64> = (0..8).flat_map(|a| force[8 * e + a]).collect();
                    let scale = f_ref[e].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    close(&f, &f_ref[e], scale, "force");
                    let sscale = st_ref[e].stress.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    close(&st[e].stress, &st_ref[e].stress, sscale, "stress");
                    let (a, b) = (&st[e], &st_ref[e]);
                    close(
                        &[a.internal_energy_j, a.hourglass_energy_j],
                        &[b.internal_energy_j, b.hourglass_energy_j],
                        b.internal_energy_j.abs().max(b.hourglass_energy_j.abs()),
                        "energy",
                    );
                    let hscale = hg_ref[e].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    close(&hg[e], &hg_ref[e], hscale, "hourglass state");
                }
            }
        }
    }

    /// A distorted two-part block (viscous and stiffness hourglass forms, parts meeting inside
    /// element chunks), random velocities.
    fn distorted_structure(threads: usize) -> crate::structure::Structure {
        use crate::structure::{mesher, IntegrationParameters, Material, PartOptions};
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let mut b = crate::structure::StructureBuilder::new(IntegrationParameters {
            threads,
            ..Default::default()
        });
        b.add_material(Material::new("steel", 2.1e11, 0.3, 7850.0))
            .unwrap();
        let mut shift = 0.0;
        for (name, div, form) in [
            ("a", [13, 11, 9], crate::structure::HourglassForm::Viscous),
            ("b", [7, 6, 5], crate::structure::HourglassForm::Stiffness),
        ] {
            let h = 1e-3;
            let mut m = mesher::block(
                [h * div[0] as f64, h * div[1] as f64, h * div[2] as f64],
                div,
            )
            .unwrap();
            for p in &mut m.nodes {
                for q in p.iter_mut() {
                    *q += 0.2 * h * rng.next();
                }
                p[0] += shift;
            }
            shift += 0.1;
            let opts = PartOptions {
                hourglass: form,
                ..Default::default()
            };
            b.add_part(name, "steel", m, opts).unwrap();
        }
        let mut s = b.build().unwrap();
        for i in 0..s.node_count() {
            let v = [rng.next(), 0.5 * rng.next(), 0.3 * rng.next()];
            s.set_node_velocity(i, v);
        }
        s
    }

    fn max_abs(v: &[[f64; 3]]) -> f64 {
        v.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// The fused node forces against the scattered reference element forces, and the serial
    /// path against two threads (state after several steps).
    #[test]
    fn fused_structure_matches_reference_and_threads() {
        let mut s = distorted_structure(1);
        for _ in 0..3 {
            s.step().unwrap();
        }
        let fe = s.reference_element_forces();
        let mut f_ref = vec![[0.0; 3]; s.node_count()];
        for (e, c) in s.elements().iter().enumerate() {
            for a in 0..8 {
                for i in 0..3 {
                    f_ref[c[a] as usize][i] += fe[e][3 * a + i];
                }
            }
        }
        let f = s.fused_element_node_forces();
        let scale = max_abs(&f_ref);
        close(
            &f.concat(),
            &f_ref.concat(),
            scale,
            "node force (fused vs reference)",
        );

        let mut s1 = distorted_structure(1);
        let mut s2 = distorted_structure(2);
        for _ in 0..10 {
            s1.step().unwrap();
            s2.step().unwrap();
        }
        let x = |s: &crate::structure::Structure| s.positions().concat();
        let v = |s: &crate::structure::Structure| s.velocities().concat();
        close(&x(&s1), &x(&s2), max_abs(s1.positions()), "position");
        close(&v(&s1), &v(&s2), max_abs(s1.velocities()), "velocity");
        let stress = |s: &crate::structure::Structure| -> Vec<f64> {
            s.element_states().iter().flat_map(|e| e.stress).collect()
        };
        let sc = stress(&s1).iter().fold(0.0f64, |m, x| m.max(x.abs()));
        close(&stress(&s1), &stress(&s2), sc, "stress");
    }
}
