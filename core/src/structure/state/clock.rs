//! The structure's clock.

/// Time, time step and step count of a structure.
///
/// The time is the sum of the steps taken, `t = Σ Δt` (`steps · Δt` while the step is unchanged,
/// up to round-off), advanced once at the end of every [`Structure::step`](super::super::Structure::step).
#[derive(Clone, Debug)]
pub struct Clock {
    pub(crate) time: f64,
    pub(crate) dt: f64,
    /// The step of the previous step (0 before the first): the element kernel's strain increment
    /// uses it.
    pub(crate) dt_prev: f64,
    pub(crate) steps: u64,
    /// The stable step [s] and what limits it.
    pub(crate) stable_step_s: f64,
    pub(crate) stable_limit: String,
}

impl Clock {
    pub(crate) fn new(dt: f64, stable_step_s: f64, stable_limit: String) -> Self {
        Clock {
            time: 0.0,
            dt,
            dt_prev: 0.0,
            steps: 0,
            stable_step_s,
            stable_limit,
        }
    }

    /// Ends a step: `t += Δt`, one more step.
    #[inline]
    pub(crate) fn advance(&mut self) {
        self.time += self.dt;
        self.dt_prev = self.dt;
        self.steps += 1;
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
