//! Global estimate of the highest natural frequency of the assembled deformable mesh, for the
//! critical time step.
//!
//! The element estimate `Δt_e = L_e/c` (`L_e = V/A_max`, LS-DYNA Theory Manual §20.2) is the
//! plane-wave limit `ω = 2c/L_e` of a mesh interior. Where the nodes of an element carry little
//! mass from neighbours (free corners, parts one element thick) the one-point hexahedron has a
//! faster, volumetric mode: a free cube of side h with lumped mass has
//! `ω² = (12λ + 8μ)/(ρh²)`, i.e. `ω = 2.73 c/h` for ν = 0.3 against the plane wave's `2 c/h`, so
//! `0.9·L_e/c` is not stable there (a single free hex, a 1 × 1 × n bar of cubes and a 2 × 2 × 1
//! plate blow up with ν = 0.3). The element-by-element eigenvalue bound would be safe but is 27 %
//! below the interior limit everywhere; instead, as Abaqus/Explicit's global estimator does, the
//! largest eigenvalue of `M⁻¹K` of the whole mesh is estimated by the Lanczos method
//! (Golub & Van Loan, *Matrix Computations*, 4th ed., §10.1) on `A = M^(−½) K M^(−½)`.
//!
//! `K` is the one-point stiffness of the deformable elements at the initial geometry
//! (`K_e = Bᵀ D B / V`, FB 1981 Eq. 79 for `B`) plus the FB stiffness-form hourglass stiffness
//! `k_h Σ_α γ_α γ_αᵀ` where a part uses it; `M` the lumped nodal masses (with added and discrete
//! mass). Degrees of freedom held by constraints (fixed, symmetry planes, prescribed velocities)
//! are removed: they take no part in the free vibration, and with them a half model with a
//! symmetry plane gets the step of its full model (its modes are the full model's symmetric ones;
//! by Cauchy interlacing removing degrees of freedom never raises the largest eigenvalue). The largest
//! Ritz value converges to `λ_max` from below, quickly for the extreme eigenvalue (Kaniel–Paige),
//! and without reorthogonalisation only repeats converged values, so the three-term recurrence
//! needs no stored basis.

use std::ops::Range;

use super::element::{volume_derivatives, ElementParams, GAMMA};

/// Per-element constants of the one-point stiffness (shared with the static preload's
/// assembly, [`super::preload`]).
pub(crate) struct ElementStiffness {
    pub conn: [u32; 8],
    /// `b_a = ∂V/∂x_a` per direction (FB 1981 Eq. 79).
    pub b: [[f64; 8]; 3],
    pub inv_v: f64,
    pub lambda: f64,
    pub mu: f64,
    /// FB stiffness-form hourglass: `k_h` and the four γ vectors (`None` without it).
    pub hourglass: Option<(f64, [[f64; 8]; 4])>,
}

impl ElementStiffness {
    /// The constants of element `conn` at positions `pos`, with the hourglass stiffness when
    /// `hourglass` (and `QH > 0`); `None` for an element of non-positive volume.
    pub fn new(
        conn: [u32; 8],
        pos: &[[f64; 3]],
        p: &ElementParams,
        hourglass: bool,
    ) -> Option<Self> {
        let x: [f64; 8] = std::array::from_fn(|a| pos[conn[a] as usize][0]);
        let y: [f64; 8] = std::array::from_fn(|a| pos[conn[a] as usize][1]);
        let z: [f64; 8] = std::array::from_fn(|a| pos[conn[a] as usize][2]);
        let (bx, by, bz) = volume_derivatives(&x, &y, &z);
        let mut v = 0.0;
        for a in 0..8 {
            v += x[a] * bx[a] + y[a] * by[a] + z[a] * bz[a];
        }
        v /= 3.0;
        if !(v > 0.0) {
            return None;
        }
        let inv_v = 1.0 / v;
        let hourglass = (hourglass && p.qh > 0.0).then(|| {
            let mut bb = 0.0;
            for a in 0..8 {
                bb += bx[a] * bx[a] + by[a] * by[a] + bz[a] * bz[a];
            }
            // As in the element kernel: k = QH·(λ+2μ)·(B·B)/(3V), γ_α = Γ_α − (1/V)(Γ_α·x) B.
            let k_h = p.qh * (p.lambda + 2.0 * p.mu) * bb * inv_v / 3.0;
            let mut g = [[0.0; 8]; 4];
            for (al, gam) in GAMMA.iter().enumerate() {
                let (mut hx, mut hy, mut hz) = (0.0, 0.0, 0.0);
                for a in 0..8 {
                    hx += gam[a] * x[a];
                    hy += gam[a] * y[a];
                    hz += gam[a] * z[a];
                }
                for a in 0..8 {
                    g[al][a] = gam[a] - inv_v * (bx[a] * hx + by[a] * hy + bz[a] * hz);
                }
            }
            (k_h, g)
        });
        Some(ElementStiffness {
            conn,
            b: [bx, by, bz],
            inv_v,
            lambda: p.lambda,
            mu: p.mu,
            hourglass,
        })
    }
}

/// Lanczos steps at most, and the relative change of the largest Ritz value between checks
/// (every `CHECK` steps) below which it is taken as converged.
const MAX_STEPS: usize = 120;
const CHECK: usize = 10;
const TOL: f64 = 1e-4;

/// Estimate of the largest eigenvalue `ω_max²` [1/s²] of `M⁻¹K` over the elements in `ranges`
/// (each with the constants of its part), with nodal masses `mass` and the degrees of freedom in
/// `held` (bit k: direction k of the node) removed; 0 when there is no element.
pub(crate) fn max_eigenvalue(
    conn: &[[u32; 8]],
    pos: &[[f64; 3]],
    mass: &[f64],
    held: &[u8],
    ranges: &[(Range<usize>, ElementParams)],
) -> f64 {
    let mut elems = Vec::new();
    let mut active = vec![false; pos.len()];
    for (r, p) in ranges {
        for e in r.clone() {
            let c = conn[e];
            let Some(el) = ElementStiffness::new(c, pos, p, p.hourglass_stiffness) else {
                continue;
            };
            for &n in &c {
                active[n as usize] = true;
            }
            elems.push(el);
        }
    }
    if elems.is_empty() {
        return 0.0;
    }
    let nn = pos.len();
    // M^(−½) per degree of freedom, 0 where it is held or belongs to no deformable element.
    let inv_sqrt_m: Vec<[f64; 3]> = (0..nn)
        .map(|i| {
            let s = if active[i] && mass[i] > 0.0 {
                1.0 / mass[i].sqrt()
            } else {
                0.0
            };
            std::array::from_fn(|k| if held[i] & (1 << k) != 0 { 0.0 } else { s })
        })
        .collect();
    // y = M^(−½) K M^(−½) x.
    let apply = |x: &[[f64; 3]], y: &mut [[f64; 3]]| {
        y.fill([0.0; 3]);
        for el in &elems {
            let u: [[f64; 3]; 8] = std::array::from_fn(|a| {
                let n = el.conn[a] as usize;
                let s = inv_sqrt_m[n];
                [x[n][0] * s[0], x[n][1] * s[1], x[n][2] * s[2]]
            });
            // Displacement gradient L_ij = (1/V) Σ_a u_ai B_ja, strain ε = sym L, σ = λ tr ε + 2μ ε.
            let mut l = [[0.0; 3]; 3];
            for a in 0..8 {
                for i in 0..3 {
                    for j in 0..3 {
                        l[i][j] += u[a][i] * el.b[j][a];
                    }
                }
            }
            let tr = (l[0][0] + l[1][1] + l[2][2]) * el.inv_v;
            let mut s = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    s[i][j] = el.mu * (l[i][j] + l[j][i]) * el.inv_v;
                }
                s[i][i] += el.lambda * tr;
            }
            // f_a = σ·B_a (FB 1981 Eq. 20 with V·(1/V)).
            let mut f = [[0.0; 3]; 8];
            for a in 0..8 {
                for i in 0..3 {
                    f[a][i] = s[i][0] * el.b[0][a] + s[i][1] * el.b[1][a] + s[i][2] * el.b[2][a];
                }
            }
            if let Some((k_h, g)) = &el.hourglass {
                for ga in g {
                    let mut q = [0.0; 3];
                    for a in 0..8 {
                        for i in 0..3 {
                            q[i] += ga[a] * u[a][i];
                        }
                    }
                    for a in 0..8 {
                        for i in 0..3 {
                            f[a][i] += k_h * q[i] * ga[a];
                        }
                    }
                }
            }
            for a in 0..8 {
                let n = el.conn[a] as usize;
                let s = inv_sqrt_m[n];
                for i in 0..3 {
                    y[n][i] += f[a][i] * s[i];
                }
            }
        }
    };
    let dotp = |a: &[[f64; 3]], b: &[[f64; 3]]| -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| p[0] * q[0] + p[1] * q[1] + p[2] * q[2])
            .sum()
    };
    // Deterministic pseudo-random start vector on the active nodes (Knuth's MMIX LCG).
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut q: Vec<[f64; 3]> = (0..nn)
        .map(|i| {
            let v = [rnd(), rnd(), rnd()];
            std::array::from_fn(|k| if inv_sqrt_m[i][k] > 0.0 { v[k] } else { 0.0 })
        })
        .collect();
    let n0 = dotp(&q, &q).sqrt();
    if !(n0 > 0.0) {
        return 0.0;
    }
    for v in &mut q {
        for c in v.iter_mut() {
            *c /= n0;
        }
    }
    let mut q_prev = vec![[0.0; 3]; nn];
    let mut w = vec![[0.0; 3]; nn];
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut b_prev = 0.0;
    let mut theta = 0.0;
    for step in 1..=MAX_STEPS {
        // Three-term recurrence: β_j q_(j+1) = A q_j − α_j q_j − β_(j−1) q_(j−1).
        apply(&q, &mut w);
        for (wi, pi) in w.iter_mut().zip(&q_prev) {
            for k in 0..3 {
                wi[k] -= b_prev * pi[k];
            }
        }
        let a = dotp(&q, &w);
        for (wi, qi) in w.iter_mut().zip(&q) {
            for k in 0..3 {
                wi[k] -= a * qi[k];
            }
        }
        let b = dotp(&w, &w).sqrt();
        alpha.push(a);
        let done = !(b > 1e-12 * a.abs());
        if step % CHECK == 0 || done || step == MAX_STEPS {
            let t = largest_tridiagonal_eigenvalue(&alpha, &beta);
            let converged = (t - theta).abs() <= TOL * t;
            theta = t;
            if converged || done {
                break;
            }
        }
        beta.push(b);
        std::mem::swap(&mut q_prev, &mut q);
        for (qi, wi) in q.iter_mut().zip(&w) {
            for k in 0..3 {
                qi[k] = wi[k] / b;
            }
        }
        b_prev = b;
    }
    theta
}

/// Largest eigenvalue of the symmetric tridiagonal matrix with diagonal `a` and off-diagonal `b`
/// (`b.len() ≥ a.len() − 1`), by bisection on the Sturm count (Golub & Van Loan §8.4.1).
fn largest_tridiagonal_eigenvalue(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    let off = |i: usize| if i < n - 1 { b[i].abs() } else { 0.0 };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let r = off(i) + if i > 0 { off(i - 1) } else { 0.0 };
        lo = lo.min(a[i] - r);
        hi = hi.max(a[i] + r);
    }
    // Number of eigenvalues below x.
    let below = |x: f64| {
        let mut count = 0;
        let mut d = 1.0;
        for i in 0..n {
            let bb = if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
            d = a[i] - x - if i > 0 { bb / d } else { 0.0 };
            if d == 0.0 {
                d = f64::MIN_POSITIVE;
            }
            if d < 0.0 {
                count += 1;
            }
        }
        count
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(mid) < n {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi.abs() {
            break;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tridiagonal_eigenvalue_matches_closed_form() {
        // Diagonal 2, off-diagonal −1 (n = 6): λ_max = 2 − 2 cos(nπ/(n+1)).
        let n = 6;
        let l = largest_tridiagonal_eigenvalue(&vec![2.0; n], &vec![-1.0; n - 1]);
        let exact = 2.0 - 2.0 * (n as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos();
        assert!((l - exact).abs() < 1e-10, "{l} vs {exact}");
    }
}
