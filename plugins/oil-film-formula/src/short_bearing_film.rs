//! `plugin.short_bearing_film`: squeeze-film pressure `p(g, ġ)` in closed form.
//!
//! **Law.** The short-bearing Reynolds equation across a film of length `l` (axial, the piston's
//! sealing length) and local height `g`, `∂/∂z(g³/(12μ)·∂p/∂z) = ġ` with `p = 0` at both ends,
//! gives `p(z) = 6μ·ġ·(z² − l²/4)/g³`; its mean over the length is
//!
//! `p(g, ġ) = −μ·l²·ġ / g³`
//!
//! (positive while the gap closes, `ġ < 0`). Integrated over a cylinder with `g = c − e·cos θ`,
//! `ġ = −ė·cos θ` it gives the full-film squeeze force
//! `F = π·μ·R·l³·ė·(1 + 2ε²)/(c³·(1 − ε²)^(5/2))` (book: theory/oil-film.md#local-short-bearing-law) — the same law the built-in
//! `oil_film` generator tabulates (`SqueezeFormula::ShortBearing`), here without the table.
//!
//! **Around the formula** the SDK's [`FilmRules`] do what every film law does: zero pressure while
//! the surfaces separate (half film) unless `full_film = 1`, the damping cap
//! `|∂p/∂ġ|·A ≤ damping_cap·m*/Δt` (explicit stability), the pressure cap `max_pressure_pa`, and
//! below `min_gap_m` the film frozen at its value there plus penalty contact.

use percussim_core::structure::law::*;

static INFO: LawInfo = LawInfo {
    type_name: "plugin.short_bearing_film",
    kind: LawKind::Contact,
    description: "Squeeze-film pressure p = −μ·l²·ġ/g³ (short-bearing Reynolds solution averaged \
                  over the film length l, book: theory/oil-film.md#local-short-bearing-law) evaluated in closed form; zero while \
                  separating unless full_film = 1; damping cap, pressure cap and penalty below \
                  min_gap_m as the built-in oil film.",
    params: &[
        ParamSpec::required(
            "viscosity_pa_s",
            "Pa·s",
            1e-6,
            10.0,
            "dynamic viscosity μ of the oil",
        ),
        ParamSpec::required(
            "film_length_m",
            "m",
            1e-6,
            10.0,
            "axial film (sealing) length l",
        ),
        ParamSpec::required(
            "max_gap_m",
            "m",
            1e-9,
            1.0,
            "largest gap with film pressure (the contact's search distance)",
        ),
        ParamSpec::required(
            "min_gap_m",
            "m",
            1e-12,
            1.0,
            "gap below which the film is frozen and penalty contact takes over",
        ),
        ParamSpec::real(
            "max_pressure_pa",
            "Pa",
            f64::INFINITY,
            1.0,
            f64::INFINITY,
            "cap on the film pressure",
        ),
        ParamSpec::real(
            "damping_cap",
            "-",
            0.5,
            1e-6,
            f64::INFINITY,
            "damping cap factor",
        ),
        ParamSpec::real(
            "full_film",
            "-",
            0.0,
            0.0,
            1.0,
            "1: pressure also while separating",
        ),
    ],
};

percussim_core::inventory::submit! {
    LawRegistration { info: &INFO, constructor: LawConstructor::Contact(create) }
}

fn create(setup: &LawSetup<'_>) -> Result<Box<dyn ContactLaw>, String> {
    let law = ShortBearingFilm {
        viscosity_pa_s: setup.param("viscosity_pa_s")?,
        film_length_m: setup.param("film_length_m")?,
        max_gap_m: setup.param("max_gap_m")?,
        rules: FilmRules {
            max_pressure_pa: setup.param("max_pressure_pa")?,
            min_gap_m: setup.param("min_gap_m")?,
            separation: if setup.param("full_film")? >= 0.5 {
                Separation::Table
            } else {
                Separation::Zero
            },
            damping_cap: setup.param("damping_cap")?,
        },
    };
    if law.rules.min_gap_m >= law.max_gap_m {
        return Err(format!(
            "min_gap_m = {} must be below max_gap_m = {}",
            law.rules.min_gap_m, law.max_gap_m
        ));
    }
    Ok(Box::new(law))
}

/// The law: see the module docs.
pub struct ShortBearingFilm {
    /// μ [Pa·s].
    pub viscosity_pa_s: f64,
    /// l [m].
    pub film_length_m: f64,
    /// Search distance [m].
    pub max_gap_m: f64,
    /// Separation, caps and penalty blend.
    pub rules: FilmRules,
}

impl ShortBearingFilm {
    /// `p = −μ·l²·ġ/g³` [Pa], zero beyond `max_gap_m`.
    #[inline]
    pub fn film_pressure(&self, g: f64, rate: f64) -> f64 {
        if g > self.max_gap_m {
            return 0.0;
        }
        -self.viscosity_pa_s * self.film_length_m * self.film_length_m * rate / (g * g * g)
    }
}

impl ContactLaw for ShortBearingFilm {
    fn name(&self) -> &str {
        INFO.type_name
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        vec![
            ("viscosity_pa_s".into(), self.viscosity_pa_s),
            ("film_length_m".into(), self.film_length_m),
            ("max_gap_m".into(), self.max_gap_m),
            ("min_gap_m".into(), self.rules.min_gap_m),
            ("max_pressure_pa".into(), self.rules.max_pressure_pa),
            ("damping_cap".into(), self.rules.damping_cap),
        ]
    }
    fn search_distance_m(&self) -> f64 {
        self.max_gap_m
    }
    fn prescribed_pressure(&self) -> bool {
        true
    }
    fn pressure(&self, batch: &ContactBatch<'_>, p: &mut [f64]) -> Result<(), String> {
        for (i, p) in p.iter_mut().enumerate() {
            *p = self
                .rules
                .pressure(batch, i, |g, rate| self.film_pressure(g, rate));
        }
        Ok(())
    }
}
