//! Zero-phase low-pass filtering for plotted and compared signals (Andersson 2022, Section 4.3,
//! filtered measured and simulated signals at 500 Hz).

use std::f64::consts::PI;

/// Coefficients of a second-order Butterworth low-pass biquad (bilinear transform with
/// pre-warping; Bristow-Johnson's cookbook form with Q = 1/√2).
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
}

impl Biquad {
    fn butterworth_low_pass(sample_rate_hz: f64, cutoff_hz: f64) -> Biquad {
        let w0 = 2.0 * PI * cutoff_hz / sample_rate_hz;
        let alpha = w0.sin() / (2.0 * std::f64::consts::FRAC_1_SQRT_2);
        let cos = w0.cos();
        let a0 = 1.0 + alpha;
        Biquad {
            b0: (1.0 - cos) / 2.0 / a0,
            b1: (1.0 - cos) / a0,
            b2: (1.0 - cos) / 2.0 / a0,
            a1: -2.0 * cos / a0,
            a2: (1.0 - alpha) / a0,
        }
    }

    /// Filters in place, starting from the steady state of the first sample.
    fn run(&self, x: &mut [f64], reverse: bool) {
        let n = x.len();
        if n == 0 {
            return;
        }
        let first = if reverse { x[n - 1] } else { x[0] };
        let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
        for k in 0..n {
            let i = if reverse { n - 1 - k } else { k };
            let xi = x[i];
            let y = self.b0 * xi + self.b1 * x1 + self.b2 * x2 - self.a1 * y1 - self.a2 * y2;
            x2 = x1;
            x1 = xi;
            y2 = y1;
            y1 = y;
            x[i] = y;
        }
    }
}

/// Zero-phase low-pass: a second-order Butterworth run forwards and backwards (as MATLAB's
/// `filtfilt`), so the result has no delay and an amplitude response `|H(f)|²`
/// (−6 dB at `cutoff_hz`). Samples must be equally spaced at `sample_rate_hz`.
pub fn zero_phase_low_pass(signal: &[f64], sample_rate_hz: f64, cutoff_hz: f64) -> Vec<f64> {
    let mut y = signal.to_vec();
    if cutoff_hz <= 0.0 || cutoff_hz >= 0.5 * sample_rate_hz {
        return y;
    }
    let f = Biquad::butterworth_low_pass(sample_rate_hz, cutoff_hz);
    f.run(&mut y, false);
    f.run(&mut y, true);
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(f: f64, fs: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| (2.0 * PI * f * i as f64 / fs).sin())
            .collect()
    }

    #[test]
    fn passes_low_frequencies_without_phase_shift() {
        let (fs, n) = (100_000.0, 100_000);
        let x = sine(20.0, fs, n);
        let y = zero_phase_low_pass(&x, fs, 500.0);
        // Butterworth |H|² at f/fc = 0.04: 1/(1 + 0.04⁴) ≈ 1 − 2.6e-6.
        let mid = &y[n / 4..3 * n / 4];
        let err = mid
            .iter()
            .zip(&x[n / 4..3 * n / 4])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-4, "max deviation {err}");
    }

    #[test]
    fn halves_amplitude_at_the_cutoff_and_kills_high_frequencies() {
        let (fs, n) = (100_000.0, 200_000);
        let at_cut = zero_phase_low_pass(&sine(500.0, fs, n), fs, 500.0);
        let amp = at_cut[n / 4..3 * n / 4]
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(
            (amp - 0.5).abs() < 0.01,
            "amplitude at cutoff {amp} (expected |H|² = 0.5)"
        );
        let high = zero_phase_low_pass(&sine(10_000.0, fs, n), fs, 500.0);
        let amp = high[n / 4..3 * n / 4]
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(
            amp < 1e-4,
            "amplitude at 20·fc {amp} (expected (1/20)⁴ = 6e-6)"
        );
    }
}
