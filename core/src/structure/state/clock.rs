//! The structure's clock.

use crate::physics::step_time::StepTime;

/// Time, time step and step count of a structure.
///
/// The time is counted in steps, not summed: `t = t_e + (n − n_e)·Δt`, with `n` the steps taken
/// and the epoch `(t_e, n_e)` the time and step count at which the step `Δt` was last set (at
/// assembly `(0, 0)`, so `t = n·Δt` while the step is unchanged, without the round-off a running
/// sum `Σ Δt` accumulates; computed as `n/R` when `1/Δt` is an integer `R`, so that decimal steps
/// give decimal times, [`StepTime`]). Changing the step
/// ([`Structure::set_time_step_s`](super::super::Structure::set_time_step_s)) starts a new epoch
/// at the current time. The time is advanced once at the end of every
/// [`Structure::step`](super::super::Structure::step).
#[derive(Clone, Debug)]
pub struct Clock {
    /// `epoch_time + (steps − epoch_steps)·dt`, kept up to date by [`Clock::advance`].
    pub(crate) time: f64,
    pub(crate) dt: f64,
    /// The step of the previous step (0 before the first): the element kernel's strain increment
    /// uses it.
    pub(crate) dt_prev: f64,
    pub(crate) steps: u64,
    /// Time [s] and step count at which `dt` was last set.
    epoch_time: f64,
    epoch_steps: u64,
    /// The times of the steps at `dt` since the epoch.
    step_time: StepTime,
    /// The stable step [s] and what limits it.
    pub(crate) stable_step_s: f64,
    pub(crate) stable_limit: String,
    /// The end time of a step shortened by [`Clock::shorten_to_reach`], until it is taken.
    end_s: Option<f64>,
}

impl Clock {
    pub(crate) fn new(dt: f64, stable_step_s: f64, stable_limit: String) -> Self {
        Clock {
            time: 0.0,
            dt,
            dt_prev: 0.0,
            steps: 0,
            epoch_time: 0.0,
            epoch_steps: 0,
            step_time: StepTime::new(dt),
            stable_step_s,
            stable_limit,
            end_s: None,
        }
    }

    /// Sets the step `Δt` of the steps to come and starts a new epoch at the current time and
    /// step count. `dt_prev` is untouched: the next step still sees the step of the last one.
    pub(crate) fn set_dt(&mut self, dt: f64) {
        self.epoch_time = self.time;
        self.epoch_steps = self.steps;
        self.dt = dt;
        self.step_time = StepTime::new(dt);
    }

    /// Sets the step so that the next step ends at `end_s` exactly, when `end_s` lies less than
    /// a step ahead (by more than round-off): the last step of a run to a given end time. Returns
    /// the step to restore with [`Clock::set_dt`] after that step, `None` when the step
    /// already ends there (to a relative 1e-9 of the step) or `end_s` is not ahead.
    pub(crate) fn shorten_to_reach(&mut self, end_s: f64) -> Option<f64> {
        let remaining = end_s - self.time;
        if !(remaining > 0.0) || remaining >= self.dt * (1.0 - 1e-9) {
            return None;
        }
        let full = self.dt;
        self.set_dt(remaining);
        self.end_s = Some(end_s);
        Some(full)
    }

    /// Ends a step: one more step, `t = t_e + (n − n_e)·Δt`.
    /// Saves or restores the clock (book: model-files.md#restart-files); the decimal step counter
    /// is rebuilt from the restored step.
    pub(crate) fn checkpoint(&mut self, s: &mut crate::checkpoint::StateVisitor<'_>) {
        s.f64(&mut self.time);
        s.f64(&mut self.dt);
        s.f64(&mut self.dt_prev);
        s.u64(&mut self.steps);
        s.f64(&mut self.epoch_time);
        s.u64(&mut self.epoch_steps);
        s.f64(&mut self.stable_step_s);
        s.option_with(&mut self.end_s, || 0.0, |s, t| s.f64(t));
        if s.is_restoring() {
            self.step_time = StepTime::new(self.dt);
        }
    }

    #[inline]
    pub(crate) fn advance(&mut self) {
        self.dt_prev = self.dt;
        self.steps += 1;
        let since_epoch = self.step_time.at(self.steps - self.epoch_steps);
        self.time = self.epoch_time + since_epoch;
        if let Some(end) = self.end_s.take() {
            // A step shortened to end at `end`: its time is `end`, not `t + (end − t)` ± 1 ulp.
            self.time = end;
        }
    }

    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.time
    }
    /// The time step in use [s].
    pub fn time_step_s(&self) -> f64 {
        self.dt
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// The stable step [s].
    pub fn stable_time_step_s(&self) -> f64 {
        self.stable_step_s
    }
    /// What limits the stable step (an element, a mode, a contact, mass scaling).
    pub fn stable_limit(&self) -> &str {
        &self.stable_limit
    }
}

#[cfg(test)]
mod tests {
    use super::Clock;

    #[test]
    fn time_is_steps_times_dt_and_restarts_at_a_step_change() {
        let dt = 1e-7;
        let mut c = Clock::new(dt, 2e-7, String::new());
        let mut sum = 0.0;
        for _ in 0..1000 {
            c.advance();
            sum += dt;
        }
        // Counted in decimal steps (1/Δt = 1e7 steps per second): exactly 1e-4 s.
        assert_eq!(c.time_s(), 1e-4);
        assert_ne!(
            sum, 1e-4,
            "the running sum drifts (else the test proves nothing)"
        );
        assert_eq!(c.dt_prev, dt);
        let t0 = c.time_s();
        c.set_dt(0.5 * dt);
        assert_eq!(c.time_s(), t0);
        assert_eq!(c.dt_prev, dt, "dt_prev is the step of the last step taken");
        for _ in 0..10 {
            c.advance();
        }
        assert_eq!(c.time_s(), t0 + 10.0 / 2e7);
        assert_eq!(c.dt_prev, 0.5 * dt);
        assert_eq!(c.steps(), 1010);
    }
}
