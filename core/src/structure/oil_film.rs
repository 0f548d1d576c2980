//! The oil film between piston and liner as a prescribed contact pressure `p(g, ġ)` (Andersson (2022)
//! Section 3.4; book: theory/oil-film.md), through the [`ContactLaw`] trait.
//!
//! [`OilFilmLaw`] interpolates a [`Table2`] bilinearly in (gap g, gap rate ġ), clamped to the
//! table; it is zero while the surfaces separate (ġ > 0, [`Separation::Zero`], the half-film or
//! Gümbel condition) unless the table is to be used for ġ > 0 too ([`Separation::Table`], the full
//! film); the film pressure is capped at `max_pressure_pa` (Eq. 16 diverges as ε → 1); below
//! `min_gap_m` the film pressure is frozen at its value at `min_gap_m` and a penalty pressure
//! `k_A·(g_min − g)` is added (the blend into mechanical contact); the rate-dependent part is capped
//! so the film's effective damping per entry stays below `damping_cap · m*/Δt` (explicit stability of
//! a damper on the reduced mass m*; the batch carries m*, area and Δt).
//!
//! Use it with [`super::ContactIntegration::Segment`] (2×2 Gauss points per slave face): a smooth
//! cylindrical surface then gets a smooth pressure and the resultant converges with the facet count.
//!
//! Tables: [`SqueezeFilm::table`] fills one from the squeeze-film formulas:
//!
//! - [`SqueezeFormula::ShortBearing`] (default): the local short-bearing Reynolds solution averaged
//!   over the film length, `p = −μ·l²·ġ/g³`. Integrated over a cylinder with the local gap
//!   `g = c − e·cos θ` and rate `ġ = −ė·cos θ` it gives exactly the full-film force
//!   `F = π·μ·R·L³·ė·(1+2ε²)/(c³(1−ε²)^(5/2))` that Eq. 16 spreads over `4πRL`.
//! - [`SqueezeFormula::SeedEq16`]: Andersson (2022) Eq. 16–17 as written,
//!   `p = μ·l²·(2ε²+1)/(4·h³·(1−ε²)^(5/2))·ė` with `ε = e/h = (h − g)/h` and `ė = −ġ`. It is a
//!   mean film pressure: applied pointwise on a cylinder it gives only 25 % of `F` at ε → 0 (15 % at
//!   ε = 0.7), so use it only to reproduce Andersson's tables.

use super::contact::{ContactBatch, ContactLaw};
use super::error::StructureError;
use super::table::Table2;

/// The most gap points a generated squeeze-film table may have (`gap_points`).
pub const MAX_GAP_POINTS: usize = 100_000;

/// What the film does while the surfaces separate (ġ > 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Separation {
    /// Zero pressure (cavitated half film).
    #[default]
    Zero,
    /// The table's value (full film; negative pressures if the table has them).
    Table,
}

/// Prescribed-pressure oil film: see the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct OilFilmLaw {
    /// `p(g, ġ)` [Pa] over gap [m] × gap rate [m/s].
    pub table: Table2,
    /// Cap on the film pressure magnitude [Pa].
    pub max_pressure_pa: f64,
    /// Below this gap the film is frozen and penalty contact takes over [m].
    pub min_gap_m: f64,
    /// Behaviour while separating.
    pub separation: Separation,
    /// Damping cap factor: `|∂p/∂ġ|·A ≤ damping_cap·m*/Δt` (0.5 default; `INFINITY`: off).
    pub damping_cap: f64,
}

impl OilFilmLaw {
    /// A law from a table with defaults: no pressure cap, `min_gap_m` = the table's smallest gap,
    /// zero when separating, damping cap 0.5.
    pub fn new(table: Table2) -> Self {
        let min_gap_m = table.x[0];
        OilFilmLaw {
            table,
            max_pressure_pa: f64::INFINITY,
            min_gap_m,
            separation: Separation::Zero,
            damping_cap: 0.5,
        }
    }

    /// The rules around the table.
    pub fn rules(&self) -> FilmRules {
        FilmRules {
            max_pressure_pa: self.max_pressure_pa,
            min_gap_m: self.min_gap_m,
            separation: self.separation,
            damping_cap: self.damping_cap,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), StructureError> {
        self.table.validate("oil film table")?;
        if !(self.max_pressure_pa > 0.0) || !(self.min_gap_m >= 0.0) || !(self.damping_cap > 0.0) {
            return Err(StructureError::invalid(
                "oil film",
                "need max_pressure_pa > 0, min_gap_m ≥ 0, damping_cap > 0",
            ));
        }
        Ok(())
    }
}

impl ContactLaw for OilFilmLaw {
    fn name(&self) -> &str {
        "oil_film"
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        vec![
            ("max_pressure_pa".into(), self.max_pressure_pa),
            ("min_gap_m".into(), self.min_gap_m),
            ("damping_cap".into(), self.damping_cap),
            (
                "table_max_gap_m".into(),
                self.table.x[self.table.x.len() - 1],
            ),
        ]
    }
    fn search_distance_m(&self) -> f64 {
        self.table.x[self.table.x.len() - 1]
    }
    fn prescribed_pressure(&self) -> bool {
        true
    }
    fn pressure(&self, b: &ContactBatch<'_>, p: &mut [f64]) -> Result<(), String> {
        let rules = self.rules();
        for (i, p) in p.iter_mut().enumerate() {
            *p = rules.pressure(b, i, |g, rate| self.table.eval(g, rate));
        }
        Ok(())
    }
}

/// What every film law does around its `p(g, ġ)`: separation, damping cap, pressure cap and the
/// penalty blend below the minimum gap (see the module docs). [`OilFilmLaw`] applies them to its
/// table; a plugin film law (e.g. a closed-form `p(g, ġ)`) applies them to its formula.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmRules {
    /// Cap on the film pressure magnitude [Pa].
    pub max_pressure_pa: f64,
    /// Below this gap the film is frozen and penalty contact takes over [m].
    pub min_gap_m: f64,
    /// Behaviour while separating.
    pub separation: Separation,
    /// Damping cap factor: `|∂p/∂ġ|·A ≤ damping_cap·m*/Δt` (`INFINITY`: off).
    pub damping_cap: f64,
}

impl FilmRules {
    /// The contact pressure of entry `i` of the batch [Pa], with `film(g, ġ)` the film pressure
    /// law [Pa] (evaluated at gaps ≥ `min_gap_m` only).
    #[inline]
    pub fn pressure(&self, b: &ContactBatch<'_>, i: usize, film: impl Fn(f64, f64) -> f64) -> f64 {
        let g = b.gap_m[i];
        if !g.is_finite() {
            return 0.0;
        }
        let rate = b.gap_rate_m_s[i];
        let ge = g.max(self.min_gap_m);
        let mut p_film = if rate > 0.0 && self.separation == Separation::Zero {
            0.0
        } else {
            let p0 = film(ge, 0.0);
            let mut dynamic = film(ge, rate) - p0;
            // Explicit stability of the film damper: c_eff = |Δp/ġ|·A ≤ cap·m*/Δt.
            let (m, a, dt) = (b.mass_kg[i], b.area_m2[i], b.time_step_s);
            if dt > 0.0 && a > 0.0 && m.is_finite() {
                let lim = self.damping_cap * m / (dt * a) * rate.abs();
                dynamic = dynamic.clamp(-lim, lim);
            }
            p0 + dynamic
        };
        p_film = p_film.clamp(-self.max_pressure_pa, self.max_pressure_pa);
        if self.separation == Separation::Zero {
            p_film = p_film.max(0.0);
        }
        let penalty = if g < self.min_gap_m {
            (self.min_gap_m - g) * b.penalty_pa_per_m[i]
        } else {
            0.0
        };
        p_film + penalty
    }
}

/// Which squeeze-film formula fills the table (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SqueezeFormula {
    /// Local short-bearing Reynolds solution `p = −μ·l²·ġ/g³` (integrates to the full-film force).
    #[default]
    ShortBearing,
    /// Andersson (2022) Eq. 16–17 as written, with `ε = (h − g)/h`, `ė = −ġ`.
    SeedEq16,
}

/// Generator of squeeze-film tables.
#[derive(Clone, Debug, PartialEq)]
pub struct SqueezeFilm {
    /// Dynamic viscosity μ [Pa·s].
    pub viscosity_pa_s: f64,
    /// Film (bearing) length l [m].
    pub film_length_m: f64,
    /// Radial clearance h [m] (concentric gap).
    pub clearance_m: f64,
    /// Formula.
    pub formula: SqueezeFormula,
    /// Smallest tabulated gap [m] (default 1 % of the clearance).
    pub min_gap_m: f64,
    /// Largest tabulated gap [m] (default 3·h; Eq. 16: just below 2·h); it is the search distance.
    pub max_gap_m: f64,
    /// Largest tabulated |ġ| [m/s] (beyond it the table clamps).
    pub max_rate_m_s: f64,
    /// Gap points, geometrically spaced (bilinear error ≈ 1.5·(q−1)² for p ∝ g⁻³ with ratio q).
    pub gap_points: usize,
    /// Tabulate ġ > 0 too (for [`Separation::Table`]).
    pub full_film: bool,
}

impl SqueezeFilm {
    /// Defaults for the given μ, l and h.
    pub fn new(viscosity_pa_s: f64, film_length_m: f64, clearance_m: f64) -> Self {
        SqueezeFilm {
            viscosity_pa_s,
            film_length_m,
            clearance_m,
            formula: SqueezeFormula::ShortBearing,
            min_gap_m: 0.01 * clearance_m,
            max_gap_m: 3.0 * clearance_m,
            max_rate_m_s: 10.0,
            gap_points: 256,
            full_film: false,
        }
    }

    /// The pressure at gap `g` and rate `ġ` from the formula [Pa].
    pub fn pressure(&self, g: f64, rate: f64) -> f64 {
        let (mu, l, h) = (self.viscosity_pa_s, self.film_length_m, self.clearance_m);
        match self.formula {
            // Short bearing (Reynolds, ∂/∂z(g³/12μ ∂p/∂z) = ġ), mean over the length l.
            SqueezeFormula::ShortBearing => -mu * l * l * rate / (g * g * g),
            // Andersson (2022) Eq. 16–17 (Barrett & Gunter; book: theory/oil-film.md#squeeze-film-pressure): ε = e/h with g = h − e.
            SqueezeFormula::SeedEq16 => {
                let eps = (h - g) / h;
                let e2 = eps * eps;
                mu * l * l * (2.0 * e2 + 1.0) / (4.0 * h * h * h * (1.0 - e2).powf(2.5)) * (-rate)
            }
        }
    }

    /// Fills the `p(g, ġ)` table.
    pub fn table(&self) -> Result<Table2, StructureError> {
        let ok = self.viscosity_pa_s > 0.0
            && self.film_length_m > 0.0
            && self.clearance_m > 0.0
            && self.min_gap_m > 0.0
            && self.max_gap_m > self.min_gap_m
            && self.max_rate_m_s > 0.0
            && (2..=MAX_GAP_POINTS).contains(&self.gap_points);
        if !ok {
            return Err(StructureError::invalid(
                "squeeze film",
                format!(
                    "need μ, l, h, min_gap, max_rate > 0, max_gap > min_gap, \
                     gap_points from 2 to {MAX_GAP_POINTS} (got {})",
                    self.gap_points
                ),
            ));
        }
        let mut hi = self.max_gap_m;
        if self.formula == SqueezeFormula::SeedEq16 {
            hi = hi.min(2.0 * self.clearance_m * (1.0 - 1e-6)); // ε > −1
        }
        let n = self.gap_points;
        let q = (hi / self.min_gap_m).powf(1.0 / (n - 1) as f64);
        let x: Vec<f64> = (0..n).map(|i| self.min_gap_m * q.powi(i as i32)).collect();
        // p is linear in ġ: three (or two) rate points interpolate it exactly.
        let v = self.max_rate_m_s;
        let y = if self.full_film {
            vec![-v, 0.0, v]
        } else {
            vec![-v, 0.0]
        };
        let mut values = Vec::with_capacity(x.len() * y.len());
        for &g in &x {
            for &r in &y {
                values.push(self.pressure(g, r));
            }
        }
        Table2::new(x, y, values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch<'a>(
        gap: &'a [f64],
        rate: &'a [f64],
        k: &'a [f64],
        area: &'a [f64],
        mass: &'a [f64],
        dt: f64,
    ) -> ContactBatch<'a> {
        ContactBatch {
            gap_m: gap,
            gap_rate_m_s: rate,
            penalty_pa_per_m: k,
            time_s: 0.0,
            area_m2: area,
            mass_kg: mass,
            time_step_s: dt,
        }
    }

    /// The film law's limits: damping cap, pressure cap, zero while separating, penalty blend.
    #[test]
    fn damping_cap_pressure_cap_separation_and_penalty_blend() {
        let c = 20e-6;
        let law = OilFilmLaw::new(SqueezeFilm::new(0.04, 0.05, c).table().unwrap());
        let (g, rate, a, dt) = (0.5 * c, -0.05, 1e-6, 1e-7);
        let p0 = law.table.eval(g, 0.0);
        let dynamic = law.table.eval(g, rate) - p0;
        assert!(dynamic > 0.0, "a closing gap builds film pressure");
        // Uncapped (no mass limit): the table value.
        let mut p = [0.0];
        law.pressure(
            &batch(&[g], &[rate], &[0.0], &[a], &[f64::INFINITY], dt),
            &mut p,
        )
        .unwrap();
        assert!(
            (p[0] - (p0 + dynamic)).abs() <= 1e-12 * dynamic,
            "{} vs {}",
            p[0],
            p0 + dynamic
        );
        // A node light enough that c_eff = Δp·A/|ġ| would exceed 0.5·m/Δt: the dynamic part is
        // capped at 0.5·m·|ġ|/(Δt·A), here a quarter of the table's.
        let m = 0.25 * dynamic * dt * a / (0.5 * rate.abs());
        law.pressure(&batch(&[g], &[rate], &[0.0], &[a], &[m], dt), &mut p)
            .unwrap();
        let capped = p0 + 0.25 * dynamic;
        assert!(
            (p[0] - capped).abs() <= 1e-9 * capped,
            "{} vs {capped}",
            p[0]
        );
        let c_eff = (p[0] - p0) * a / rate.abs();
        assert!(
            c_eff <= 0.5 * m / dt * (1.0 + 1e-9),
            "effective damping {c_eff} above the cap"
        );
        // Separating: zero pressure.
        law.pressure(&batch(&[g], &[-rate], &[0.0], &[a], &[m], dt), &mut p)
            .unwrap();
        assert_eq!(p[0], 0.0);
        // Pressure cap.
        let low = OilFilmLaw {
            max_pressure_pa: 0.1 * (p0 + dynamic),
            ..law.clone()
        };
        low.pressure(
            &batch(&[g], &[rate], &[0.0], &[a], &[f64::INFINITY], dt),
            &mut p,
        )
        .unwrap();
        assert_eq!(p[0], 0.1 * (p0 + dynamic));
        // Below the minimum gap the film is frozen and penalty contact adds to it.
        let blend = OilFilmLaw {
            min_gap_m: 0.2 * c,
            ..law.clone()
        };
        let (g_in, k) = (0.1 * c, 1e15);
        blend
            .pressure(
                &batch(&[g_in], &[rate], &[k], &[a], &[f64::INFINITY], dt),
                &mut p,
            )
            .unwrap();
        let frozen = blend.table.eval(0.2 * c, rate);
        let expected = frozen + (0.2 * c - g_in) * k;
        assert!(
            (p[0] - expected).abs() <= 1e-12 * expected,
            "{} vs {expected}",
            p[0]
        );
    }
}
