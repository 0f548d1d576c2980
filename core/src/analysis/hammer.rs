//! Hammer analysis: impacts, frequency (Andersson 2022 Eq. 1), impact energy (½mv², or Eqs. 19–20
//! from a tool stress), stroke, supply flow and pressure, input and output power (Eqs. 21–22),
//! efficiency; book: theory/hammer-analysis.md.
//!
//! [`HammerObserver`] watches every step at full resolution (so an impact is timed to one step and
//! its velocity is the last one before contact); [`HammerObserver::summary`] turns what it saw into
//! a [`HammerSummary`].

use serde::{Deserialize, Serialize};

use crate::network::recorder::{read_probe, Probe};
use crate::network::{Network, Observer};

/// `[analysis]` of a hammer model: which variables are the piston, the supply and the HP node.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HammerAnalysisSpec {
    /// Piston position, x above the impact point, positive up (`piston_mass.x`).
    pub piston_position: String,
    /// Piston velocity, positive up (`piston_mass.v`).
    pub piston_velocity: String,
    /// Piston mass [kg] for ½mv².
    pub piston_mass_kg: f64,
    /// Flow delivered by the supply [m³/s] (`supply.q`).
    pub supply_flow: String,
    /// Supply pressure [Pa] (`supply.p`).
    pub supply_pressure: String,
    /// Tank pressure [Pa] for the input power `(p_src − p_tank)·Q` (Eq. 21).
    #[serde(default)]
    pub tank_pressure_pa: f64,
    /// High-pressure node pressure [Pa], for its mean, min and max.
    #[serde(default)]
    pub hp_pressure: Option<String>,
    /// Spool (control valve) position [m], for plots only (`spool_mass.x`).
    #[serde(default)]
    pub spool_position: Option<String>,
    /// Pressure of the piston's rear chamber A [Pa], for plots only (`piston.p1`).
    #[serde(default)]
    pub pressure_a: Option<String>,
    /// Pressure of the piston's front chamber B [Pa], for plots only (`piston.p2`).
    #[serde(default)]
    pub pressure_b: Option<String>,
    /// Pressure of the valve's control chamber C [Pa], for plots only (`spool_pilot.p2`).
    #[serde(default)]
    pub pressure_c: Option<String>,
    /// Averages and impacts count from this time on [s] (start-up skipped).
    #[serde(default = "default_startup")]
    pub startup_time_s: f64,
    /// Position of impact [m].
    #[serde(default)]
    pub impact_position_m: f64,
    /// A downward crossing of `impact_position_m + impact_tolerance_m` is an impact [m].
    #[serde(default = "default_tolerance")]
    pub impact_tolerance_m: f64,
    /// After an impact, the next one counts only once the piston has risen this high [m].
    #[serde(default = "default_rearm")]
    pub rearm_height_m: f64,
    /// Optional tool stress at a gauge section [Pa, compression negative or positive], for Eq. 19.
    #[serde(default)]
    pub tool_stress: Option<String>,
    /// Tool cross-section [m²] (Eq. 19).
    #[serde(default)]
    pub tool_area_m2: Option<f64>,
    /// Tool Young's modulus [Pa] (Eq. 19–20).
    #[serde(default)]
    pub tool_youngs_modulus_pa: Option<f64>,
    /// Tool density [kg/m³] (Eq. 20).
    #[serde(default)]
    pub tool_density_kg_m3: Option<f64>,
    /// Cut-off of the zero-phase low-pass used for plots [Hz] (Andersson 2022 used 500 Hz).
    #[serde(default = "default_cutoff")]
    pub filter_cutoff_hz: f64,
    /// The component whose cumulative `energy_loss` is the energy delivered in impacts (energy
    /// audit). Default: the component of `piston_position`.
    #[serde(default)]
    pub impact_component: Option<String>,
    /// The supply component (energy audit). Default: the component of `supply_flow`.
    #[serde(default)]
    pub supply_component: Option<String>,
}

fn default_startup() -> f64 {
    0.1
}
fn default_tolerance() -> f64 {
    1e-6
}
fn default_rearm() -> f64 {
    5e-3
}
fn default_cutoff() -> f64 {
    500.0
}

impl HammerAnalysisSpec {
    /// Checks the numbers of the table: every one finite, masses, areas, moduli, densities,
    /// tolerances and the filter's cut-off positive, times and heights not negative. The error
    /// names the key and says what it must be.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let require = |key: &'static str, v: f64, ok: bool, rule: &str, what: &str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err((key, format!("`{key}` must be {rule} ({what}); got {v}")))
            }
        };
        let positive = |key, v: f64, what| require(key, v, v > 0.0, "a positive number", what);
        let not_negative = |key, v: f64, what| require(key, v, v >= 0.0, "a number ≥ 0", what);
        let finite = |key, v, what| require(key, v, true, "a finite number", what);
        positive(
            "piston_mass_kg",
            self.piston_mass_kg,
            "the piston's mass for ½mv² [kg]",
        )?;
        finite(
            "tank_pressure_pa",
            self.tank_pressure_pa,
            "the tank pressure [Pa]",
        )?;
        not_negative(
            "startup_time_s",
            self.startup_time_s,
            "the start-up skipped [s]",
        )?;
        finite(
            "impact_position_m",
            self.impact_position_m,
            "where the piston meets the tool [m]",
        )?;
        positive(
            "impact_tolerance_m",
            self.impact_tolerance_m,
            "how close to the impact position counts as contact [m]",
        )?;
        not_negative(
            "rearm_height_m",
            self.rearm_height_m,
            "the rise before the next impact counts [m]",
        )?;
        if let Some(a) = self.tool_area_m2 {
            positive("tool_area_m2", a, "the tool's cross-section [m²]")?;
        }
        if let Some(e) = self.tool_youngs_modulus_pa {
            positive(
                "tool_youngs_modulus_pa",
                e,
                "the tool's Young's modulus [Pa]",
            )?;
        }
        if let Some(rho) = self.tool_density_kg_m3 {
            positive("tool_density_kg_m3", rho, "the tool's density [kg/m³]")?;
        }
        positive(
            "filter_cutoff_hz",
            self.filter_cutoff_hz,
            "the plots' low-pass cut-off [Hz]",
        )
    }
}

/// One detected impact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Impact {
    /// Time [s].
    pub time_s: f64,
    /// Piston speed just before contact [m/s] (positive).
    pub velocity_m_s: f64,
    /// Highest position since the previous impact [m] (NaN for the first).
    pub upper_turning_point_m: f64,
}

/// What the hammer analysis reports (the keys of `summary.json`).
// Field names are the `summary.json` keys, with their units as written there (`_Hz`, `_J`, `_Pa`).
#[allow(non_snake_case)]
#[derive(Clone, Debug, Default, Serialize)]
pub struct HammerSummary {
    /// Impacts after start-up.
    pub n_impacts: usize,
    /// Eq. 1: 1 / mean interval between impacts after start-up [Hz].
    pub impact_frequency_Hz: f64,
    /// Relative spread (max − min)/mean of the impact intervals after start-up.
    pub impact_interval_spread: f64,
    /// Mean impact energy [J]: ½·m·v² (1D) or Eq. 19 when a tool stress is given.
    pub impact_energy_J: f64,
    /// Mean ½·m·v² [J] (always).
    pub impact_energy_kinetic_J: f64,
    /// Mean Eq. 19 energy from the tool stress [J], when given.
    pub impact_energy_stress_J: Option<f64>,
    /// Mean impact velocity [m/s].
    pub impact_velocity_m_s: f64,
    /// Mean stroke: upper turning point minus impact position [m].
    pub stroke_m: f64,
    /// Mean upper turning point [m].
    pub upper_turning_point_m: f64,
    /// Mean supply flow after start-up [l/min].
    pub supply_flow_lpm: f64,
    /// Mean supply pressure after start-up [Pa].
    pub supply_pressure_mean_Pa: f64,
    /// Mean HP pressure after start-up [Pa].
    pub hp_pressure_mean_Pa: f64,
    /// Minimum HP pressure after start-up [Pa].
    pub hp_pressure_min_Pa: f64,
    /// Maximum HP pressure after start-up [Pa].
    pub hp_pressure_max_Pa: f64,
    /// Eq. 21: `(p_src − p_tank)·Q_mean` [W].
    pub power_in_W: f64,
    /// Eq. 22: mean impact energy × frequency [W].
    pub power_out_W: f64,
    /// `power_out / power_in`.
    pub efficiency: f64,
    /// Every impact after start-up.
    pub impacts: Vec<Impact>,
}

/// Resolved probes of a hammer analysis.
#[derive(Clone, Debug)]
pub struct HammerProbes {
    /// Piston position.
    pub x: Probe,
    /// Piston velocity.
    pub v: Probe,
    /// Supply flow.
    pub supply_flow: Probe,
    /// Supply pressure.
    pub supply_pressure: Probe,
    /// HP pressure.
    pub hp_pressure: Option<Probe>,
}

/// Watches a hammer simulation step by step.
#[derive(Clone, Debug)]
pub struct HammerObserver {
    spec: HammerAnalysisSpec,
    probes: HammerProbes,
    prev: Option<(f64, f64, f64)>, // (t, x, v)
    armed: bool,
    max_x_since_impact: f64,
    impacts: Vec<Impact>,
    window_time: f64,
    q_integral: f64,
    ps_integral: f64,
    hp_integral: f64,
    hp_min: f64,
    hp_max: f64,
}

impl HammerObserver {
    /// An observer for `spec` with resolved probes.
    pub fn new(spec: HammerAnalysisSpec, probes: HammerProbes) -> Self {
        HammerObserver {
            spec,
            probes,
            prev: None,
            armed: true,
            max_x_since_impact: f64::NAN,
            impacts: Vec::with_capacity(4096),
            window_time: 0.0,
            q_integral: 0.0,
            ps_integral: 0.0,
            hp_integral: 0.0,
            hp_min: f64::INFINITY,
            hp_max: f64::NEG_INFINITY,
        }
    }

    /// The spec.
    pub fn spec(&self) -> &HammerAnalysisSpec {
        &self.spec
    }

    /// Feeds one sample (the observer calls this every step; tests may call it directly).
    pub fn sample(
        &mut self,
        t: f64,
        x: f64,
        v: f64,
        q_supply: f64,
        p_supply: f64,
        p_hp: Option<f64>,
    ) {
        let s = &self.spec;
        let threshold = s.impact_position_m + s.impact_tolerance_m;
        if let Some((t0, x0, v0)) = self.prev {
            let dt = t - t0;
            // Impact: a downward crossing of the impact threshold; the speed is the last one
            // before contact.
            if self.armed && x0 > threshold && x <= threshold && v0 < 0.0 {
                self.impacts.push(Impact {
                    time_s: t,
                    velocity_m_s: -v0,
                    upper_turning_point_m: self.max_x_since_impact,
                });
                self.armed = false;
                self.max_x_since_impact = x;
            }
            if !self.armed && x > s.impact_position_m + s.rearm_height_m {
                self.armed = true;
            }
            if t > s.startup_time_s && dt > 0.0 {
                self.window_time += dt;
                self.q_integral += q_supply * dt;
                self.ps_integral += p_supply * dt;
                if let Some(p) = p_hp {
                    self.hp_integral += p * dt;
                    self.hp_min = self.hp_min.min(p);
                    self.hp_max = self.hp_max.max(p);
                }
            }
        }
        if self.max_x_since_impact.is_nan() || x > self.max_x_since_impact {
            self.max_x_since_impact = x;
        }
        self.prev = Some((t, x, v));
    }

    /// All impacts seen so far, start-up included.
    pub fn all_impacts(&self) -> &[Impact] {
        &self.impacts
    }

    /// The summary; `stress_energies` are Eq. 19 energies per impact (all impacts, in order)
    /// when a tool stress was analysed.
    pub fn summary(&self, stress_energies: Option<&[f64]>) -> HammerSummary {
        let s = &self.spec;
        let after: Vec<(usize, &Impact)> = self
            .impacts
            .iter()
            .enumerate()
            .filter(|(_, i)| i.time_s > s.startup_time_s)
            .collect();
        let n = after.len();
        let mean = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let intervals: Vec<f64> = after
            .windows(2)
            .map(|w| w[1].1.time_s - w[0].1.time_s)
            .collect();
        let mean_interval = mean(&intervals);
        let spread = if intervals.is_empty() {
            f64::NAN
        } else {
            let (lo, hi) = intervals
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            (hi - lo) / mean_interval
        };
        let velocities: Vec<f64> = after.iter().map(|(_, i)| i.velocity_m_s).collect();
        let kinetic: Vec<f64> = velocities
            .iter()
            .map(|v| 0.5 * s.piston_mass_kg * v * v)
            .collect();
        let turning: Vec<f64> = after
            .iter()
            .map(|(_, i)| i.upper_turning_point_m)
            .filter(|v| v.is_finite())
            .collect();
        let stress = stress_energies.map(|e| {
            mean(
                &after
                    .iter()
                    .filter_map(|(k, _)| e.get(*k).copied())
                    .collect::<Vec<_>>(),
            )
        });
        let energy = stress.unwrap_or(mean(&kinetic));
        let frequency = 1.0 / mean_interval;
        let q_mean = self.q_integral / self.window_time;
        let ps_mean = self.ps_integral / self.window_time;
        let power_in = (ps_mean - s.tank_pressure_pa) * q_mean;
        let power_out = if n >= 2 { energy * frequency } else { 0.0 };
        let has_hp = self.probes.hp_pressure.is_some() && self.window_time > 0.0;
        HammerSummary {
            n_impacts: n,
            impact_frequency_Hz: if n >= 2 { frequency } else { 0.0 },
            impact_interval_spread: spread,
            impact_energy_J: energy,
            impact_energy_kinetic_J: mean(&kinetic),
            impact_energy_stress_J: stress,
            impact_velocity_m_s: mean(&velocities),
            stroke_m: mean(&turning) - s.impact_position_m,
            upper_turning_point_m: mean(&turning),
            supply_flow_lpm: q_mean * 60_000.0,
            supply_pressure_mean_Pa: ps_mean,
            hp_pressure_mean_Pa: if has_hp {
                self.hp_integral / self.window_time
            } else {
                f64::NAN
            },
            hp_pressure_min_Pa: if has_hp { self.hp_min } else { f64::NAN },
            hp_pressure_max_Pa: if has_hp { self.hp_max } else { f64::NAN },
            power_in_W: power_in,
            power_out_W: power_out,
            efficiency: power_out / power_in,
            impacts: after.into_iter().map(|(_, i)| *i).collect(),
        }
    }
}

impl Observer for HammerObserver {
    /// The detector's state, the impacts so far and the running integrals (book:
    /// model-files.md#restart-files).
    fn checkpoint(
        &mut self,
        state: &mut crate::checkpoint::StateVisitor<'_>,
    ) -> Result<(), crate::checkpoint::NotCheckpointable> {
        state.option_with(
            &mut self.prev,
            || (0.0, 0.0, 0.0),
            |s, p| {
                s.f64(&mut p.0);
                s.f64(&mut p.1);
                s.f64(&mut p.2);
            },
        );
        state.bool(&mut self.armed);
        state.f64(&mut self.max_x_since_impact);
        state.vec_with(&mut self.impacts, 24, |s, imp| {
            s.f64(&mut imp.time_s);
            s.f64(&mut imp.velocity_m_s);
            s.f64(&mut imp.upper_turning_point_m);
        });
        for v in [
            &mut self.window_time,
            &mut self.q_integral,
            &mut self.ps_integral,
            &mut self.hp_integral,
            &mut self.hp_min,
            &mut self.hp_max,
        ] {
            state.f64(v);
        }
        Ok(())
    }

    fn observe(&mut self, time: f64, network: &Network) {
        let p = &self.probes;
        let (x, v) = (read_probe(network, &p.x), read_probe(network, &p.v));
        let (q, ps) = (
            read_probe(network, &p.supply_flow),
            read_probe(network, &p.supply_pressure),
        );
        let hp = p.hp_pressure.as_ref().map(|h| read_probe(network, h));
        self.sample(time, x, v, q, ps, hp);
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// Andersson (2022) Eqs. 19–20 (book: theory/hammer-analysis.md#impact-energy): impact energy
/// from the stress wave at a tool gauge section,
/// `W = (A·c0/E)·∫σ² dt`, `c0 = sqrt(E/ρ)`, integrated over the primary pulse of each impact.
///
/// For each impact, the primary pulse is the first one after the impact time whose |σ| exceeds
/// 10 % of the largest |σ| of the record; its limits t1, t2 (Andersson 2022, Fig. 18d) are where σ
/// last and next has the pulse's sign, so the reflected wave of opposite sign is not counted.
/// The integral is trapezoidal over the samples; `t` must be increasing.
pub fn impact_energy_from_stress(
    t: &[f64],
    sigma: &[f64],
    impact_times: &[f64],
    area_m2: f64,
    youngs_modulus_pa: f64,
    density_kg_m3: f64,
) -> Vec<f64> {
    let c0 = (youngs_modulus_pa / density_kg_m3).sqrt();
    let factor = area_m2 * c0 / youngs_modulus_pa;
    let global_peak = sigma.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let n = t.len().min(sigma.len());
    let mut out = Vec::with_capacity(impact_times.len());
    for (k, &ti) in impact_times.iter().enumerate() {
        let next = impact_times.get(k + 1).copied().unwrap_or(f64::INFINITY);
        let start = t[..n].partition_point(|&x| x < ti);
        let end = t[..n].partition_point(|&x| x < next);
        let Some(first) = (start..end).find(|&i| sigma[i].abs() > 0.1 * global_peak) else {
            out.push(0.0);
            continue;
        };
        let sign = sigma[first].signum();
        let mut i2 = first;
        while i2 + 1 < n && sigma[i2 + 1] * sign > 0.0 {
            i2 += 1;
        }
        let mut i1 = first;
        while i1 > 0 && sigma[i1 - 1] * sign > 0.0 {
            i1 -= 1;
        }
        // Include the samples where σ left zero and returned to it.
        let (lo, hi) = (i1.saturating_sub(1), (i2 + 1).min(n - 1));
        let integral: f64 = (lo..hi)
            .map(|i| 0.5 * (sigma[i] * sigma[i] + sigma[i + 1] * sigma[i + 1]) * (t[i + 1] - t[i]))
            .sum();
        out.push(factor * integral);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn spec() -> HammerAnalysisSpec {
        toml::from_str(
            r#"
            piston_position = "p.x"
            piston_velocity = "p.v"
            piston_mass_kg = 10.0
            supply_flow = "s.q"
            supply_pressure = "s.p"
            tank_pressure_pa = 3e5
            startup_time_s = 0.1
        "#,
        )
        .unwrap()
    }

    fn probes() -> HammerProbes {
        let p = Probe::Signal { node: 0 };
        HammerProbes {
            x: p,
            v: p,
            supply_flow: p,
            supply_pressure: p,
            hp_pressure: Some(p),
        }
    }

    /// A piston trajectory x = H·sin(πτ/T) per cycle (impact at τ = 0, T), sampled every dt.
    #[test]
    fn synthetic_trajectory_gives_exact_frequency_energy_and_stroke() {
        let (h, period, dt): (f64, f64, f64) = (0.09, 0.05, 1e-5);
        let steps_per_cycle = (period / dt).round() as usize;
        let mut obs = HammerObserver::new(spec(), probes());
        let n = 8 * steps_per_cycle;
        for i in 0..=n {
            let t = i as f64 * dt;
            let tau = (i % steps_per_cycle) as f64 * dt;
            let x = h * (PI * tau / period).sin();
            let v = h * PI / period * (PI * tau / period).cos();
            let q = 1e-3 * (1.0 + (2.0 * PI * t / period).sin());
            let p_hp = 140e5 + 5e5 * (2.0 * PI * t / period).cos();
            obs.sample(t, x, v, q, 150e5, Some(p_hp));
        }
        let s = obs.summary(None);
        // Impacts at t = kT, k = 1..8; after start-up (0.1 s) those at 0.15 … 0.40 s.
        assert_eq!(obs.all_impacts().len(), 8);
        assert_eq!(s.n_impacts, 6);
        assert!(
            (s.impact_frequency_Hz * period - 1.0).abs() < 1e-9,
            "{}",
            s.impact_frequency_Hz
        );
        // The impact speed is the last sampled speed before contact: v(T − dt).
        let v_before = h * PI / period * (PI * (period - dt) / period).cos().abs();
        assert!((s.impact_velocity_m_s / v_before - 1.0).abs() < 1e-12);
        assert!((s.impact_energy_J / (0.5 * 10.0 * v_before * v_before) - 1.0).abs() < 1e-12);
        // The sampled maximum is exactly H (T/2 is a sample time).
        assert!((s.stroke_m - h).abs() < 1e-15, "{}", s.stroke_m);
        // Means over whole cycles: q̄ = 1e-3 (the sine averages out), p̄_HP = 140e5.
        assert!(
            (s.supply_flow_lpm / 60.0 - 1.0).abs() < 1e-6,
            "{}",
            s.supply_flow_lpm
        );
        assert!((s.hp_pressure_mean_Pa / 140e5 - 1.0).abs() < 1e-6);
        assert!(
            (s.hp_pressure_max_Pa - 145e5).abs() < 1e-3
                && (s.hp_pressure_min_Pa - 135e5).abs() < 1e-3
        );
        let p_in = (150e5 - 3e5) * s.supply_flow_lpm / 60_000.0;
        assert!((s.power_in_W / p_in - 1.0).abs() < 1e-12);
        assert!((s.power_out_W / (s.impact_energy_J / period) - 1.0).abs() < 1e-9);
        assert!((s.efficiency - s.power_out_W / s.power_in_W).abs() < 1e-15);
        assert!(s.impact_interval_spread < 1e-9);
    }

    #[test]
    fn stress_pulse_energy_matches_eq19() {
        // σ = σ0·sin²(π(t − t1)/τ) on [t1, t1 + τ], followed by a reflected tensile pulse.
        let (e, rho, area) = (210e9, 7800.0, 3.3e-3);
        let (s0, tau, dt) = (-150e6, 80e-6, 1e-7);
        let n = 4000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let pulse = |t: f64, t1: f64, amp: f64| {
            if t >= t1 && t <= t1 + tau {
                amp * (PI * (t - t1) / tau).sin().powi(2)
            } else {
                0.0
            }
        };
        let sigma: Vec<f64> = t
            .iter()
            .map(|&ti| pulse(ti, 50e-6, s0) + pulse(ti, 130e-6, 0.3 * -s0))
            .collect();
        let w = impact_energy_from_stress(&t, &sigma, &[10e-6], area, e, rho);
        let c0 = (e / rho).sqrt();
        // ∫ sin⁴ over one half period = 3τ/8
        let expected = area * c0 / e * s0 * s0 * 3.0 * tau / 8.0;
        assert!(
            (w[0] / expected - 1.0).abs() < 1e-9,
            "{} vs {expected}",
            w[0]
        );
    }
}
