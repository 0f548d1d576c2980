//! The time of a step at a fixed time step, as a reader expects to see it.
//!
//! `t = n·Δt` rounds: with `Δt = 1e-6`, `10·Δt` is `9.999999999999999e-6`, and a CSV time column
//! or a summary shows that instead of `1e-5` (and an exact lookup of `t = 1e-5` fails). When
//! `1/Δt` is an integer `R` (a whole number of steps per second, as for every decimal step
//! `1e-k`, `2e-7`, `5e-6`), the time is computed as `n/R` instead: the quotient of two exact
//! integers, rounded once, is the double nearest to the decimal `n·Δt` the user meant. Other steps
//! keep `n·Δt`. Either way the time is counted, never summed.

/// The times of steps `n = 0, 1, 2, …` at the step `dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTime {
    dt: f64,
    /// Steps per second when `1/dt` is an integer (to 1e-9 relative), else 0.
    per_second: f64,
}

impl StepTime {
    /// The clock of step `dt` [s].
    pub fn new(dt: f64) -> Self {
        let r = 1.0 / dt;
        let whole = r.round();
        let per_second = if r.is_finite()
            && (1.0..=9.007_199_254_740_992e15).contains(&whole)
            && (r - whole).abs() <= 1e-9 * whole
        {
            whole
        } else {
            0.0
        };
        StepTime { dt, per_second }
    }

    /// The time of step `n` [s].
    #[inline]
    pub fn at(&self, n: u64) -> f64 {
        if self.per_second > 0.0 {
            n as f64 / self.per_second
        } else {
            n as f64 * self.dt
        }
    }

    /// The step [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_steps_give_decimal_times() {
        let clock = StepTime::new(1e-6);
        assert_eq!(10.0 * 1e-6, 9.999999999999999e-6, "the product rounds");
        assert_eq!(clock.at(10), 1e-5);
        assert_eq!(clock.at(400_000), 0.4);
        assert_eq!(StepTime::new(1e-5).at(3), 3e-5);
        assert_eq!(StepTime::new(2e-7).at(7), 1.4e-6);
        // Every step count of a 1 µs run to 1 s prints as its decimal value.
        for n in (0..1_000_000u64).step_by(7919) {
            let text = format!("{}", clock.at(n));
            let decimal = format!("{}", n as f64 / 1e6);
            assert_eq!(text, decimal);
        }
    }

    #[test]
    fn other_steps_keep_the_product() {
        let dt = 1.5497204010478126e-7;
        let clock = StepTime::new(dt);
        assert_eq!(clock.at(1000), 1000.0 * dt);
        assert_eq!(StepTime::new(3e-7).at(5), 5.0 * 3e-7);
    }
}
