//! The radiated noise indicator: the equivalent radiated power (ERP) of a surface.
//!
//! A surface vibrating with normal velocity `v_n` radiates at most the power a plane wave would
//! carry away, `ρ c v_n²` per unit area: radiation efficiency one, which a surface large against
//! the wavelength approaches. For a harmonic vibration of amplitude `v̂_n` the cycle mean of
//! `v_n²` is `v̂_n²/2`, which gives the equivalent radiated power in its usual form,
//!
//! `ERP = ½ · ρ_air · c_air · Σ_s A_s · v̂_{n,s}²`.
//!
//! In the time domain percussim reports the instantaneous form `ERP(t) = ρ c Σ_s A_s v_{n,s}(t)²`,
//! whose time mean over a harmonic vibration is exactly the ERP above (and over any signal the
//! sum of the ERPs of its harmonics, by Parseval). It is a cheap upper bound, not a sound
//! pressure: no radiation efficiency below one, no cancellation between parts of the surface
//! moving in opposite phase. (Book: structure.md#radiated-noise-indicator.)

use super::mesh::{add, dot, norm, quad_area_vector, scale};
use super::solver::Structure;

/// Air at 20 °C and 1 atm: density [kg/m³].
pub const AIR_DENSITY_KG_M3: f64 = 1.204;
/// Air at 20 °C: speed of sound [m/s].
pub const AIR_SOUND_SPEED_M_S: f64 = 343.2;
/// Reference power of a sound power level [W].
pub const REFERENCE_POWER_W: f64 = 1e-12;

impl Structure {
    /// The instantaneous equivalent radiated power of the quadrilateral segments `segments` [W],
    /// `ρc·Σ A·v_n²`, at the current positions and velocities: per segment the area and unit
    /// normal of the bilinear quadrilateral through its four nodes (`a = ½ (x₃ − x₁) × (x₄ − x₂)`,
    /// exact for a warped quadrilateral too) and the mean of its nodes' velocities.
    pub fn equivalent_radiated_power_w(&self, segments: &[[u32; 4]], rho_c: f64) -> f64 {
        let (pos, vel) = (&self.nodes.pos, &self.nodes.vel);
        let mut sum = 0.0;
        for seg in segments {
            let (area, flux) = area_and_flux(pos, vel, seg);
            if area > 0.0 {
                // A·v_n² = (a·v)²/|a|, with `a` the area vector.
                sum += flux * flux / area;
            }
        }
        rho_c * sum
    }
}

/// A segment's area `|a|` [m²] and volume flux `a·v̄` [m³/s]: `a = ½ (x₃ − x₁) × (x₄ − x₂)` the
/// area vector of the bilinear quadrilateral, `v̄` the mean of its nodes' velocities.
#[inline]
fn area_and_flux(pos: &[[f64; 3]], vel: &[[f64; 3]], seg: &[u32; 4]) -> (f64, f64) {
    let area_vector = quad_area_vector(seg.map(|n| pos[n as usize]));
    let mut v = [0.0; 3];
    for &n in seg {
        v = add(v, scale(vel[n as usize], 0.25));
    }
    (norm(area_vector), dot(area_vector, v))
}

/// The sound power level of `power_w` [dB re 1 pW]; −∞ for no power.
pub fn power_level_db(power_w: f64) -> f64 {
    10.0 * (power_w / REFERENCE_POWER_W).log10()
}

/// The one-third-octave band centre frequencies `1000·10^(n/10)` Hz (IEC 61260-1, base ten)
/// from `f_min` to `f_max` [Hz], at most 60 bands.
pub fn third_octave_centres(f_min: f64, f_max: f64) -> Vec<f64> {
    let first = (10.0 * (f_min / 1000.0).log10()).ceil() as i32;
    let last = (10.0 * (f_max / 1000.0).log10()).floor() as i32;
    (first..=last.min(first + 59))
        .map(|n| 1000.0 * 10f64.powf(f64::from(n) / 10.0))
        .collect()
}

/// The edges of the one-third-octave band around `centre` [Hz]: `centre·10^(∓1/20)`.
pub fn third_octave_edges(centre: f64) -> (f64, f64) {
    let k = 10f64.powf(0.05);
    (centre / k, centre * k)
}

/// A second-order digital filter section, transposed direct form II, `a0 = 1`.
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b0: f64,
    b2: f64,
    a1: f64,
    a2: f64,
}

impl Biquad {
    /// The band-pass section of unit gain at `f0` with quality `q`, sampled at `fs`
    /// (the bilinear transform of `s/(ω₀ q) / (1 + s/(ω₀ q) + s²/ω₀²)`, the frequency pre-warped:
    /// R. Bristow-Johnson's "Audio EQ cookbook", constant 0 dB peak gain band-pass).
    fn band_pass(f0: f64, q: f64, fs: f64) -> Biquad {
        let w0 = 2.0 * std::f64::consts::PI * f0 / fs;
        let alpha = w0.sin() / (2.0 * q);
        let a0 = 1.0 + alpha;
        Biquad {
            b0: alpha / a0,
            b2: -alpha / a0,
            a1: -2.0 * w0.cos() / a0,
            a2: (1.0 - alpha) / a0,
        }
    }

    /// One sample through the section with state `z`.
    #[inline]
    fn filter(&self, x: f64, z: &mut [f64; 2]) -> f64 {
        let y = self.b0 * x + z[0];
        z[0] = -self.a1 * y + z[1];
        z[1] = self.b2 * x - self.a2 * y;
        y
    }
}

/// The quality of each of the two identical sections of a band filter: the cascade is 3 dB down
/// at the band edges `f₀·2^(±1/6)`, where each section gives 1.5 dB:
/// `Q = √(10^0.15 − 1) / (2^(1/6) − 2^(−1/6))`.
fn section_quality() -> f64 {
    let x = 2f64.powf(1.0 / 6.0) - 2f64.powf(-1.0 / 6.0);
    (10f64.powf(0.15) - 1.0).sqrt() / x
}

/// Sample rate over the highest band centre: the band filters are evaluated at about
/// five samples per period of the highest band.
const SAMPLES_PER_PERIOD: f64 = 5.0;

/// The ERP of a surface in one-third-octave bands, accumulated over a run.
///
/// Each step adds every segment's normal velocity `v_n = (a·v)/|a|` to a running sum; every
/// `every` steps the sums' means (a moving average over the sample interval, which also keeps
/// the step's higher frequencies from folding into the bands) pass each band's filter, two
/// band-pass sections whose cascade is 3 dB down at the band edges, and `ρc·A·y²` of each
/// segment's band signal `y` is summed over the surface and over time. The band ERP is that
/// sum's time mean: for a vibration at a band's centre frequency, the harmonic ERP
/// `½ρc·A·v̂²`. (Book: structure.md#radiated-noise-indicator.)
#[derive(Debug)]
pub struct RadiationSpectrum {
    segments: Vec<[u32; 4]>,
    rho_c: f64,
    centres: Vec<f64>,
    sections: Vec<[Biquad; 2]>,
    /// Per segment, per band: the two sections' states.
    state: Vec<[[f64; 2]; 2]>,
    /// Per segment: the sum of `v_n` over the steps of the current sample.
    vn_sum: Vec<f64>,
    /// Per segment: its area at the last step [m²].
    area: Vec<f64>,
    /// Per band: `Σ_samples ρc Σ_s A_s y_s²` [W].
    band_sum: Vec<f64>,
    every: u64,
    steps_in_sample: u64,
    samples: u64,
}

impl RadiationSpectrum {
    /// The band accumulator of `segments` for bands from `f_min` to `f_max` [Hz], for steps of
    /// `dt` [s]. Errors (as text): no band in the range, or a highest band the step cannot
    /// sample at [`SAMPLES_PER_PERIOD`] samples per period.
    pub fn new(
        segments: Vec<[u32; 4]>,
        rho_c: f64,
        f_min: f64,
        f_max: f64,
        dt: f64,
    ) -> Result<Self, String> {
        if !(f_min > 0.0 && f_max >= f_min && f_max.is_finite()) {
            return Err(format!(
                "the band range {f_min}–{f_max} Hz: give 0 < spectrum_min_hz ≤ spectrum_max_hz"
            ));
        }
        let centres = third_octave_centres(f_min, f_max);
        let Some(&top) = centres.last() else {
            return Err(format!(
                "no one-third-octave band centre lies in {f_min}–{f_max} Hz"
            ));
        };
        let every = (1.0 / (SAMPLES_PER_PERIOD * top * dt)).floor();
        if every < 1.0 {
            return Err(format!(
                "the {top} Hz band needs a time step of at most {:.3e} s ({SAMPLES_PER_PERIOD} \
                 samples per period); the structure's is {dt:.3e} s: lower spectrum_max_hz",
                1.0 / (SAMPLES_PER_PERIOD * top)
            ));
        }
        let every = every as u64;
        let fs = 1.0 / (every as f64 * dt);
        let q = section_quality();
        let sections = centres
            .iter()
            .map(|&f| [Biquad::band_pass(f, q, fs); 2])
            .collect();
        let n = segments.len();
        Ok(RadiationSpectrum {
            state: vec![[[0.0; 2]; 2]; n * centres.len()],
            vn_sum: vec![0.0; n],
            area: vec![0.0; n],
            band_sum: vec![0.0; centres.len()],
            segments,
            rho_c,
            centres,
            sections,
            every,
            steps_in_sample: 0,
            samples: 0,
        })
    }

    /// Adds the structure's current normal velocities; every `every` calls, runs a sample
    /// through the band filters.
    pub fn accumulate(&mut self, s: &Structure) {
        let (pos, vel) = (&s.nodes.pos, &s.nodes.vel);
        for (i, seg) in self.segments.iter().enumerate() {
            let (area, flux) = area_and_flux(pos, vel, seg);
            self.area[i] = area;
            if area > 0.0 {
                self.vn_sum[i] += flux / area;
            }
        }
        self.steps_in_sample += 1;
        if self.steps_in_sample < self.every {
            return;
        }
        let bands = self.centres.len();
        let scale = 1.0 / self.steps_in_sample as f64;
        for (i, vn_sum) in self.vn_sum.iter_mut().enumerate() {
            let x = *vn_sum * scale;
            *vn_sum = 0.0;
            let weight = self.rho_c * self.area[i];
            let states = &mut self.state[i * bands..(i + 1) * bands];
            for ((sections, z), sum) in self.sections.iter().zip(states).zip(&mut self.band_sum) {
                let y = sections[1].filter(sections[0].filter(x, &mut z[0]), &mut z[1]);
                *sum += weight * y * y;
            }
        }
        self.steps_in_sample = 0;
        self.samples += 1;
    }

    /// Per band: centre, lower and upper edge [Hz] and the time-mean ERP [W] so far (NaN
    /// before the first sample).
    pub fn bands(&self) -> Vec<(f64, f64, f64, f64)> {
        self.centres
            .iter()
            .zip(&self.band_sum)
            .map(|(&f, &sum)| {
                let (lo, hi) = third_octave_edges(f);
                let mean = if self.samples == 0 {
                    f64::NAN
                } else {
                    sum / self.samples as f64
                };
                (f, lo, hi, mean)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `|H(e^{jωT})|²` of the cascade of two `section`s at `f` [Hz], sampled at `fs`.
    fn gain2(section: Biquad, f: f64, fs: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f / fs;
        let (c1, s1, c2, s2) = (w.cos(), w.sin(), (2.0 * w).cos(), (2.0 * w).sin());
        // H = (b0 + b2 e^{-2jw}) / (1 + a1 e^{-jw} + a2 e^{-2jw})
        let (nr, ni) = (section.b0 + section.b2 * c2, -section.b2 * s2);
        let (dr, di) = (
            1.0 + section.a1 * c1 + section.a2 * c2,
            -section.a1 * s1 - section.a2 * s2,
        );
        let one = (nr * nr + ni * ni) / (dr * dr + di * di);
        one * one
    }

    #[test]
    fn band_filters_pass_their_centre_and_are_3_db_down_at_their_edges() {
        let fs = 200_000.0;
        for centre in third_octave_centres(50.0, 10_000.0) {
            let section = Biquad::band_pass(centre, section_quality(), fs);
            let g = gain2(section, centre, fs);
            // Round-off: the denominator cancels to O(w0²) at low centres.
            assert!((g - 1.0).abs() < 1e-9, "{centre}: {g}");
            // The analog edges f0·2^(±1/6) at −3 dB; the bilinear transform moves them by
            // (πf/fs)²-order amounts, under 0.1 dB up to 10 kHz at 200 kHz.
            for edge in [
                centre * 2f64.powf(-1.0 / 6.0),
                centre * 2f64.powf(1.0 / 6.0),
            ] {
                let db = 10.0 * gain2(section, edge, fs).log10();
                assert!(
                    (db + 3.0103).abs() < 0.1,
                    "{centre} Hz band at {edge} Hz: {db} dB"
                );
            }
        }
        let centres = third_octave_centres(100.0, 20_000.0);
        assert_eq!(centres.len(), 24);
        assert!((centres[10] - 1000.0).abs() < 1e-9);
        let (lo, hi) = third_octave_edges(1000.0);
        assert!((lo - 891.25).abs() < 0.01 && (hi - 1122.02).abs() < 0.01);
    }

    #[test]
    fn a_spectrum_refuses_a_band_the_step_cannot_sample() {
        let e = RadiationSpectrum::new(vec![], 413.0, 50.0, 10_000.0, 1e-4).unwrap_err();
        assert!(e.contains("lower spectrum_max_hz"), "{e}");
        let e = RadiationSpectrum::new(vec![], 413.0, 1100.0, 1110.0, 1e-7).unwrap_err();
        assert!(e.contains("no one-third-octave band centre"), "{e}");
        let e = RadiationSpectrum::new(vec![], 413.0, -1.0, 10.0, 1e-7).unwrap_err();
        assert!(e.contains("0 < spectrum_min_hz"), "{e}");
    }
}
