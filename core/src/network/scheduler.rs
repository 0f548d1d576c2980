//! The fixed-step scheduler: owns time, the step loop, recording, progress and instability checks.
//!
//! One step ([`Simulation::step`], book: theory/tlm.md) is a list of stages:
//!
//! 1. `t = n·Δt` (counted, book: theory/tlm.md#time);
//! 2. **S**: the signal blocks in topological order;
//! 3. **C**: every C-type component (new `c`, `Zc` at its nodes);
//! 4. exchange hooks, [`ExchangeHook::after_c`] (a coupling partner reads `c`, `Zc`);
//! 5. **Q**: every Q-type component (new `p`, `q` / `F`, `v`);
//! 6. exchange hooks, [`ExchangeHook::after_q`];
//! 7. checks: failures reported by components, observers, the finiteness and divergence check of
//!    every node ([`NodeLimits`]);
//! 8. **record**: every k-th step (and the last one, at [`Simulation::finalize`]).
//!
//! Each stage runs its [`Stepper`]s in order: a single component, a component with internal
//! steps (`substeps`), or a batch of plugin instances stepped in one call. At the end of a run
//! [`Simulation::finalize`] calls every component's and hook's `finalize` once.
//! [`StageTimes`] counts the wall time of each stage (sampled).

use crate::checkpoint::{NotCheckpointable, StateVisitor};
use crate::physics::step_time::StepTime;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::assembly::{stage_index, Network, Stage, Stepper};
use super::component::StepContext;
use super::limits::{CheckLevel, NodeLimits};
use super::metadata::{ComponentKind, Domain};
use super::nodes::{Nodes, NodesRef};
use super::recorder::Recorder;

/// Why a run stopped early.
#[derive(Clone, Debug, thiserror::Error)]
pub enum SimulationError {
    /// A component reported a failure.
    #[error("simulation failed at t = {time:.6e} s in `{component}`: {message}")]
    ComponentFailed {
        /// Simulation time [s].
        time: f64,
        /// Instance name.
        component: String,
        /// What the component said.
        message: String,
    },
    /// A node value became NaN or infinite.
    #[error("simulation went unstable at t = {time:.6e} s: non-finite values in {domain} nodes joining {components}")]
    Unstable {
        /// Simulation time [s] of the check that found it.
        time: f64,
        /// Domains of the non-finite nodes.
        domain: String,
        /// Ports attached to each non-finite node (up to eight nodes), `[a.P1, b.P2] [...]`.
        components: String,
    },
    /// Initialisation failed.
    #[error("initialisation of `{component}` failed: {message}")]
    Initialization {
        /// Instance name.
        component: String,
        /// What the component said.
        message: String,
    },
    /// An exchange hook failed (a coupling partner went away, a protocol error).
    #[error("exchange hook `{hook}` failed at t = {time:.6e} s ({stage}): {message}")]
    Hook {
        /// Simulation time [s].
        time: f64,
        /// The hook's name.
        hook: String,
        /// `after C`, `after Q` or `finalize`.
        stage: &'static str,
        /// What the hook said.
        message: String,
    },
    /// A node value passed its plausibility limit ([`NodeLimits`]): the run diverged without
    /// (yet) reaching NaN.
    #[error(
        "simulation diverged at t = {time:.6e} s: {domain} `{quantity}` = {value:.3e} {unit} \
         (beyond {limit:.1e} {unit}) at the node joining {components}"
    )]
    Diverged {
        /// Simulation time [s] of the first step beyond the limit.
        time: f64,
        /// The node's domain.
        domain: &'static str,
        /// The quantity: `p`, `q`, `f`, `v`, `x` or `value`.
        quantity: &'static str,
        /// Its unit.
        unit: &'static str,
        /// Its value.
        value: f64,
        /// The limit.
        limit: f64,
        /// The ports at the node, `[a.P1, b.P2]`.
        components: String,
    },
    /// A component's `finalize` failed.
    #[error("finalizing `{component}` failed at t = {time:.6e} s: {message}")]
    Finalize {
        /// Simulation time [s].
        time: f64,
        /// Instance name.
        component: String,
        /// What the component said.
        message: String,
    },
}

/// Wall time spent in each stage of the step ([`Simulation::step`]), estimated from the
/// sampled steps (one step in [`Simulation::timing_every`] is timed stage by stage).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// Signal blocks.
    pub s: Duration,
    /// C-type components.
    pub c: Duration,
    /// Q-type components.
    pub q: Duration,
    /// Exchange hooks (after C and after Q).
    pub hooks: Duration,
    /// Failure check, observers and the finiteness check.
    pub checks: Duration,
    /// Recording.
    pub record: Duration,
    /// Steps that were timed.
    pub sampled_steps: u64,
    /// Steps the estimate stands for.
    pub steps: u64,
}

impl StageTimes {
    /// The stages with their names, scaled from the sampled steps to all steps.
    pub fn estimated(&self) -> [(&'static str, Duration); 6] {
        let scale = if self.sampled_steps == 0 {
            0.0
        } else {
            self.steps as f64 / self.sampled_steps as f64
        };
        let e = |d: Duration| d.mul_f64(scale);
        [
            ("S", e(self.s)),
            ("C", e(self.c)),
            ("Q", e(self.q)),
            ("hooks", e(self.hooks)),
            ("checks", e(self.checks)),
            ("record", e(self.record)),
        ]
    }
}

/// A participant that trades node data with something outside the network once per step: a
/// socket, an MPI rank, an FMU. The only place of a step where I/O is allowed.
///
/// `after_c` runs after the C stage (the `c`, `Zc` of this step are known: send them, receive
/// what the partner computes for the Q side); `after_q` after the Q stage (`p`, `q` known). An
/// error stops the run cleanly with [`SimulationError::Hook`] naming the hook.
pub trait ExchangeHook: Send {
    /// Name for messages.
    fn name(&self) -> &str;
    /// After the C stage of the step that ends at `time`.
    fn after_c(&mut self, time: f64, nodes: &mut Nodes<'_>) -> Result<(), String> {
        let _ = (time, nodes);
        Ok(())
    }
    /// After the Q stage of the step that ends at `time`.
    fn after_q(&mut self, time: f64, nodes: &mut Nodes<'_>) -> Result<(), String> {
        let _ = (time, nodes);
        Ok(())
    }
    /// Once at the end of the run (also after a failure), at the time reached.
    fn finalize(&mut self, time: f64, nodes: &NodesRef<'_>) -> Result<(), String> {
        let _ = (time, nodes);
        Ok(())
    }
    /// Saves or restores the hook's state for a restart file ([`Component::checkpoint`](super::Component::checkpoint)).
    /// Default: no restart support.
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        let _ = state;
        Err(NotCheckpointable)
    }
    /// The hook as `Any`, so that its owner can find it after a run ([`Simulation::hook`]);
    /// `None` (the default) keeps it private.
    fn as_any(&self) -> Option<&dyn std::any::Any> {
        None
    }
}

/// Counters of a finished (or stopped) run.
#[derive(Clone, Debug, Default)]
pub struct RunStats {
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the step loop [s].
    pub wall_time_s: f64,
    /// Wall time per stage over the whole simulation so far.
    pub stages: StageTimes,
}

/// Something that watches every step at full resolution (analysis, energy audits).
///
/// `observe` runs after the Q components of each step (and once after initialisation); it must
/// not allocate, lock or do I/O.
pub trait Observer: Send {
    /// Reads what it needs from the network at `time`.
    fn observe(&mut self, time: f64, network: &Network);
    /// Lets the observer be downcast to its concrete type after the run.
    fn as_any(&self) -> &dyn std::any::Any;
    /// Saves or restores what the observer has gathered, for a restart file
    /// ([`Component::checkpoint`](super::Component::checkpoint)). Default: no restart support.
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        let _ = state;
        Err(NotCheckpointable)
    }
}

/// A network with its clock and recorder.
pub struct Simulation {
    /// The network.
    pub network: Network,
    /// Current time [s].
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The recorder.
    pub recorder: Recorder,
    /// Check node values for NaN and for [`Simulation::limits`] every this many steps (1, the
    /// default: the reported time is the first step with a non-finite or diverged value).
    pub check_every: u64,
    /// Plausibility limits of node values: the divergence check (book:
    /// model-files.md#stability-checks).
    pub limits: NodeLimits,
    /// What a value beyond [`Simulation::limits`] does: stop the run (the default) or warn
    /// once and go on (NaN still stops it).
    pub divergence_check: CheckLevel,
    /// Warnings of the run so far (a divergence warned about).
    pub warnings: Vec<String>,
    /// A divergence was warned about: from then on only finiteness is checked.
    divergence_warned: bool,
    /// Observers called every step.
    pub observers: Vec<Box<dyn Observer>>,
    /// Exchange hooks, called in order after the C and after the Q stage of every step.
    pub hooks: Vec<Box<dyn ExchangeHook>>,
    /// Time the stages of one step in this many (0: never).
    pub timing_every: u64,
    /// Wall time per stage so far.
    pub stage_times: StageTimes,
    pub(super) finalized: bool,
    /// The step whose state the recorder holds last.
    pub(super) last_recorded_step: Option<u64>,
    /// The step that failed, if one did: its state is not whole, so it is not recorded.
    pub(super) failed_step: Option<u64>,
    /// The times of the steps.
    clock: StepTime,
    /// Set from outside (a signal handler) to stop [`Simulation::run_until`] at the next step.
    stop: Option<Arc<AtomicBool>>,
    /// When the stage timing, the node check and the recorder are next due.
    due: [Every; 3],
}

/// `n.is_multiple_of(k)` for a step counter, without an integer division per step: the next
/// multiple of `k` is kept, and computed again when `k` changes or `n` is not where the counter
/// was going (a restart).
#[derive(Clone, Copy, Debug, Default)]
struct Every {
    k: u64,
    next: u64,
}

impl Every {
    #[inline(always)]
    fn due(&mut self, n: u64, k: u64) -> bool {
        if k == 0 {
            return n == 0;
        }
        if k != self.k || n > self.next || self.next - n >= k {
            // The smallest multiple of k at or after n (below 2n + k: no overflow for the
            // step counts of a run).
            self.k = k;
            self.next = n.div_ceil(k) * k;
        }
        if n == self.next {
            self.next = self.next.saturating_add(k);
            return true;
        }
        false
    }
}

/// A mass the step does not resolve ([`Simulation::unresolved_masses`]).
#[derive(Clone, Debug, PartialEq)]
pub struct UnresolvedMass {
    /// The component's name.
    pub component: String,
    /// Its mass [kg].
    pub mass_kg: f64,
    /// The stiffness acting on it, `ΣZc/Δt + k_own` [N/m].
    pub stiffness_n_m: f64,
    /// `ω·Δt`, above 1.
    pub omega_dt: f64,
    /// The step it is integrated with [s].
    pub dt: f64,
}

impl std::fmt::Display for UnresolvedMass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let period_steps = 2.0 * std::f64::consts::PI / self.omega_dt;
        let period_steps = if period_steps >= 0.1 {
            format!("{period_steps:.2}")
        } else {
            format!("{period_steps:.2e}")
        };
        write!(
            f,
            "the step does not resolve `{}`: its mass {:.3e} kg against a stiffness of {:.3e} N/m \
             oscillates with ω·Δt = {:.3e} (Δt = {:.3e} s, {} steps per period; it must be at \
             most 1, about 6 steps per period)",
            self.component, self.mass_kg, self.stiffness_n_m, self.omega_dt, self.dt, period_steps
        )
    }
}

impl UnresolvedMass {
    /// The longest step that resolves the mass, `1/ω` (the stiffness of a TLM spring or
    /// volume does not depend on the step).
    pub fn longest_step_s(&self) -> f64 {
        self.dt / self.omega_dt
    }
}

/// Steps every stepper of a stage in order; `ctx.current` names the running instance (its
/// position in the stage) so that a reported failure can be traced to it.
#[inline(always)]
fn run_stage(stage: &mut Stage, ctx: &mut StepContext<'_>) {
    let kind = stage.kind;
    for (stepper, &first) in stage.steppers.iter_mut().zip(&stage.first) {
        ctx.current = (kind, first);
        match stepper {
            Stepper::Native(c) => c.step(ctx),
            Stepper::Batch(b) => b.step(ctx),
            Stepper::Substepped(sub) => {
                // k internal steps at Δt/k over the held node values; the last one ends at the
                // network step's time exactly.
                let (time, dt) = (ctx.time, ctx.dt);
                let start = time - dt;
                ctx.dt = sub.dt;
                for j in 1..sub.substeps {
                    ctx.time = start + j as f64 * sub.dt;
                    sub.component.step(ctx);
                }
                ctx.time = time;
                sub.component.step(ctx);
                ctx.dt = dt;
            }
        }
    }
}

impl Simulation {
    /// A simulation of `network` recording with `recorder`.
    pub fn new(network: Network, recorder: Recorder) -> Self {
        let clock = StepTime::new(network.dt);
        Simulation {
            network,
            time: 0.0,
            steps: 0,
            recorder,
            check_every: 1,
            limits: NodeLimits::default(),
            divergence_check: CheckLevel::Error,
            warnings: Vec::new(),
            divergence_warned: false,
            observers: Vec::new(),
            hooks: Vec::new(),
            timing_every: 256,
            stage_times: StageTimes::default(),
            finalized: false,
            last_recorded_step: None,
            failed_step: None,
            clock,
            stop: None,
            due: [Every::default(); 3],
        }
    }

    fn component_name(&self, kind: ComponentKind, index: usize) -> String {
        self.network
            .instances
            .iter()
            .find(|m| m.slot == (kind, index))
            .map(|m| m.name.clone())
            .unwrap_or_default()
    }

    /// Initialises every component (S, C, Q order) and records the start row.
    pub fn initialize(&mut self) -> Result<(), SimulationError> {
        let net = &mut self.network;
        let mut view = net.nodes.view();
        let mut ctx = StepContext::new(self.time, net.dt, &mut view);
        let mut fail = None;
        'outer: for stage in &mut net.stages {
            let kind = stage.kind;
            for (stepper, &first) in stage.steppers.iter_mut().zip(&stage.first) {
                let result = match stepper {
                    Stepper::Native(c) => c.initialize(&mut ctx).map_err(|m| (0, m)),
                    Stepper::Substepped(sub) => {
                        ctx.dt = sub.dt;
                        let r = sub.component.initialize(&mut ctx).map_err(|m| (0, m));
                        ctx.dt = net.dt;
                        r
                    }
                    Stepper::Batch(b) => {
                        (0..b.len()).try_for_each(|k| b.initialize(k, &mut ctx).map_err(|m| (k, m)))
                    }
                };
                if let Err((k, message)) = result {
                    fail = Some((kind, first + k, message));
                    break 'outer;
                }
            }
        }
        if let Some((kind, i, message)) = fail {
            return Err(SimulationError::Initialization {
                component: self.component_name(kind, i),
                message,
            });
        }
        self.recorder.record(self.time, &self.network);
        self.last_recorded_step = Some(self.steps);
        for o in &mut self.observers {
            o.observe(self.time, &self.network);
        }
        Ok(())
    }

    /// Adds an observer and shows it the current state.
    pub fn add_observer(&mut self, mut observer: Box<dyn Observer>) {
        observer.observe(self.time, &self.network);
        self.observers.push(observer);
    }

    /// Adds an exchange hook (called after the hooks added before it).
    pub fn add_hook(&mut self, hook: Box<dyn ExchangeHook>) {
        self.hooks.push(hook);
    }

    /// The first hook of type `T` (one whose [`ExchangeHook::as_any`] shows it).
    pub fn hook<T: 'static>(&self) -> Option<&T> {
        self.hooks
            .iter()
            .find_map(|h| h.as_any().and_then(|a| a.downcast_ref::<T>()))
    }

    /// The first observer of type `T`.
    pub fn observer<T: 'static>(&self) -> Option<&T> {
        self.observers
            .iter()
            .find_map(|o| o.as_any().downcast_ref::<T>())
    }

    /// Takes one step: the stages S, C, hooks after C, Q, hooks after Q, checks, record.
    #[inline]
    pub fn step(&mut self) -> Result<(), SimulationError> {
        let result = self.step_stages();
        if result.is_err() {
            self.failed_step = Some(self.steps);
        }
        result
    }

    /// [`Simulation::step`] without the note of a failure.
    #[inline(always)]
    fn step_stages(&mut self) -> Result<(), SimulationError> {
        self.steps += 1;
        // Counted, not summed, and decimal where the step is (book: theory/tlm.md#time).
        if self.clock.dt() != self.network.dt {
            self.clock = StepTime::new(self.network.dt);
        }
        self.time = self.clock.at(self.steps);
        let timed = self.timing_every != 0 && self.due[0].due(self.steps, self.timing_every);
        let mut clock = StageClock::start(timed);
        let net = &mut self.network;
        let time = self.time;
        let mut view = net.nodes.view();
        let mut ctx = StepContext::new(time, net.dt, &mut view);
        let [s, c, q] = &mut net.stages;
        run_stage(s, &mut ctx);
        clock.lap(&mut self.stage_times.s);
        run_stage(c, &mut ctx);
        clock.lap(&mut self.stage_times.c);
        let mut hook_error = None;
        if !self.hooks.is_empty() {
            hook_error = exchange(&mut self.hooks, time, ctx.nodes, "after C");
            clock.lap(&mut self.stage_times.hooks);
        }
        if hook_error.is_none() {
            run_stage(q, &mut ctx);
            clock.lap(&mut self.stage_times.q);
            if !self.hooks.is_empty() {
                hook_error = exchange(&mut self.hooks, time, ctx.nodes, "after Q");
                clock.lap(&mut self.stage_times.hooks);
            }
        }
        if let Some((kind, i, message)) = ctx.take_failure() {
            return Err(SimulationError::ComponentFailed {
                time,
                component: self.component_name(kind, i),
                message,
            });
        }
        if let Some(e) = hook_error {
            return Err(e);
        }
        for o in &mut self.observers {
            o.observe(time, &self.network);
        }
        if self.due[1].due(self.steps, self.check_every) {
            self.check_nodes()?;
        }
        clock.lap(&mut self.stage_times.checks);
        if self.due[2].due(self.steps, self.recorder.every) {
            self.recorder.record(time, &self.network);
            self.last_recorded_step = Some(self.steps);
        }
        clock.lap(&mut self.stage_times.record);
        if timed {
            self.stage_times.sampled_steps += 1;
        }
        self.stage_times.steps = self.steps;
        Ok(())
    }
    /// The masses whose oscillation against the C-type elements at their nodes the step does
    /// not resolve, `ω·Δt > 1` (book: model-files.md#stability-checks; [`super::Inertia`]),
    /// from the impedances the nodes hold now: call it after [`Simulation::initialize`].
    /// Components stepped with internal steps are judged at their own step; batched (plugin)
    /// components report no mass.
    pub fn unresolved_masses(&self) -> Vec<UnresolvedMass> {
        let net = &self.network;
        let mut found = Vec::new();
        for stage in &net.stages {
            for (stepper, &first) in stage.steppers.iter().zip(&stage.first) {
                let (inertia, dt) = match stepper {
                    Stepper::Native(c) => (c.inertia(), net.dt),
                    Stepper::Substepped(sub) => (sub.component.inertia(), sub.dt),
                    Stepper::Batch(_) => (None, net.dt),
                };
                let Some(inertia) = inertia else { continue };
                let zc: f64 = inertia.ports.iter().map(|&p| net.nodes[p].zc).sum();
                let m = inertia.mass_kg;
                // (ω·Δt)² = ΣZc·Δt/m + k_own·Δt²/m: the TLM elements' parasitic inertia
                // ΣZc·Δt against the mass (at the network's step, which made their Zc), and the
                // component's own spring at the step it integrates with.
                let kappa = zc * net.dt / m + inertia.own_stiffness_n_m * dt * dt / m;
                if kappa > 1.0 {
                    found.push(UnresolvedMass {
                        component: self.component_name(stage.kind, first),
                        mass_kg: m,
                        stiffness_n_m: zc / net.dt + inertia.own_stiffness_n_m,
                        omega_dt: kappa.sqrt(),
                        dt: net.dt,
                    });
                }
            }
        }
        found
    }

    /// Fails when a node value is beyond [`Simulation::limits`] (diverged; a warning instead
    /// with [`CheckLevel::Warning`], after which only finiteness is checked) or not finite
    /// (unstable), naming the node's components.
    pub fn check_nodes(&mut self) -> Result<(), SimulationError> {
        let nodes = &self.network.nodes;
        let fine = if self.divergence_warned {
            nodes.all_finite()
        } else {
            nodes.within(&self.limits)
        };
        if fine {
            return Ok(());
        }
        if let Some(b) = nodes.first_beyond(&self.limits) {
            if nodes.all_finite() {
                let error = SimulationError::Diverged {
                    time: self.time,
                    domain: b.domain.name(),
                    quantity: b.quantity,
                    unit: b.unit,
                    value: b.value,
                    limit: b.limit,
                    components: format!(
                        "[{}]",
                        self.network.instances_at(b.domain, b.node).join(", ")
                    ),
                };
                match self.divergence_check {
                    CheckLevel::Error => return Err(error),
                    CheckLevel::Warning => {
                        self.divergence_warned = true;
                        self.warnings.push(format!(
                            "{error}; the run goes on ([simulation] divergence_check = \"warning\")"
                        ));
                        return Ok(());
                    }
                }
            }
        }
        self.check_finite()
    }

    /// Fails with the nodes and their components when any node value is not finite.
    pub fn check_finite(&self) -> Result<(), SimulationError> {
        if self.network.nodes.all_finite() {
            return Ok(());
        }
        let nodes = &self.network.nodes;
        let mut bad: Vec<String> = Vec::new();
        let mut domains: Vec<&'static str> = Vec::new();
        let mut add = |domain: Domain, i: usize| {
            if bad.len() < 8 {
                bad.push(format!(
                    "[{}]",
                    self.network.instances_at(domain, i).join(", ")
                ));
                if !domains.contains(&domain.name()) {
                    domains.push(domain.name());
                }
            }
        };
        for (i, n) in nodes.hydraulic.iter().enumerate() {
            if !(n.p.is_finite() && n.q.is_finite() && n.c.is_finite() && n.zc.is_finite()) {
                add(Domain::Hydraulic, i);
            }
        }
        for (i, n) in nodes.mechanical.iter().enumerate() {
            if !(n.f.is_finite()
                && n.v.is_finite()
                && n.x.is_finite()
                && n.c.is_finite()
                && n.zc.is_finite())
            {
                add(Domain::Mechanical, i);
            }
        }
        for (i, v) in nodes.signal.iter().enumerate() {
            if !v.is_finite() {
                add(Domain::Signal, i);
            }
        }
        Err(SimulationError::Unstable {
            time: self.time,
            domain: domains.join("/"),
            components: bad.join(" "),
        })
    }

    /// Lets `flag` stop the run: once it is true, [`Simulation::run_until`] returns before its
    /// next step, `Ok` with the steps taken so far (everything recorded up to then is kept).
    /// A Ctrl-C handler sets it; [`Simulation::stop_requested`] tells such a run from a
    /// finished one.
    pub fn set_stop_flag(&mut self, flag: Arc<AtomicBool>) {
        self.stop = Some(flag);
    }

    /// True once the flag of [`Simulation::set_stop_flag`] is set.
    #[inline]
    pub fn stop_requested(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Runs until `stop_time`, calling `progress(time)` about every 1 % of the run; a stop flag
    /// ([`Simulation::set_stop_flag`]) ends it early, before the next step.
    ///
    /// On error the recording holds every row up to the failing step. It does not finalize:
    /// a run may be continued with another call; [`Simulation::run`] finalizes.
    pub fn run_until(
        &mut self,
        stop_time: f64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunStats, SimulationError> {
        let start = Instant::now();
        let first = self.steps;
        let total = ((stop_time / self.network.dt) - 1e-9).ceil().max(0.0) as u64;
        let chunk = (total.saturating_sub(first) / 100).max(1);
        // Progress at steps first + m·chunk (counted, not divided for).
        let mut next_progress = first.saturating_add(chunk);
        let mut result = Ok(());
        while self.steps < total {
            if self.stop_requested() {
                break;
            }
            if let Err(e) = self.step() {
                result = Err(e);
                break;
            }
            if self.steps == next_progress {
                progress(self.time);
                next_progress = next_progress.saturating_add(chunk);
            }
        }
        if result.is_ok() {
            result = self.check_nodes();
        }
        let stats = RunStats {
            steps: self.steps - first,
            wall_time_s: start.elapsed().as_secs_f64(),
            stages: self.stage_times,
        };
        result.map(|_| stats)
    }

    /// [`Simulation::run_until`], then [`Simulation::finalize`] — also when the run stopped
    /// early, whose error is then the one returned.
    pub fn run(
        &mut self,
        stop_time: f64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunStats, SimulationError> {
        let result = self.run_until(stop_time, progress);
        let finalized = self.finalize();
        let stats = result?;
        finalized.map(|_| stats)
    }

    /// Ends the run: calls `finalize` of every component (stage order) and then of every hook,
    /// once — later calls do nothing. All are called even when one fails; the first error is
    /// returned. Records the last step first when the record interval skipped it.
    pub fn finalize(&mut self) -> Result<(), SimulationError> {
        if self.finalized {
            return Ok(());
        }
        self.finalized = true;
        // The last step is always recorded, so that the final values are the end state's —
        // unless it failed midway.
        if self.last_recorded_step.is_some_and(|s| s != self.steps)
            && self.failed_step != Some(self.steps)
        {
            self.recorder.record(self.time, &self.network);
            self.last_recorded_step = Some(self.steps);
        }
        let time = self.time;
        let net = &mut self.network;
        let mut first_error: Option<(ComponentKind, usize, String)> = None;
        {
            let mut view = net.nodes.view();
            let mut ctx = StepContext::new(time, net.dt, &mut view);
            for stage in &mut net.stages {
                let kind = stage.kind;
                for (stepper, &first) in stage.steppers.iter_mut().zip(&stage.first) {
                    let mut note = |k: usize, r: Result<(), String>| {
                        if let (Err(m), None) = (r, &first_error) {
                            first_error = Some((kind, first + k, m));
                        }
                    };
                    match stepper {
                        Stepper::Native(c) => note(0, c.finalize(&mut ctx)),
                        Stepper::Substepped(sub) => note(0, sub.component.finalize(&mut ctx)),
                        Stepper::Batch(b) => {
                            for k in 0..b.len() {
                                note(k, b.finalize(k, &mut ctx));
                            }
                        }
                    }
                }
            }
        }
        let mut hook_error = None;
        let nodes = net.nodes.view_ref();
        for h in &mut self.hooks {
            if let Err(message) = h.finalize(time, &nodes) {
                hook_error.get_or_insert(SimulationError::Hook {
                    time,
                    hook: h.name().to_string(),
                    stage: "finalize",
                    message,
                });
            }
        }
        if let Some((kind, i, message)) = first_error {
            return Err(SimulationError::Finalize {
                time,
                component: self.component_name(kind, i),
                message,
            });
        }
        hook_error.map_or(Ok(()), Err)
    }

    /// Number of instances in the stage of `kind` (members of batches counted one by one).
    pub fn stage_len(&self, kind: ComponentKind) -> usize {
        self.network.stages[stage_index(kind)].len()
    }
}

/// Calls every hook's `after_c` or `after_q`; the first error stops the others.
#[inline]
fn exchange(
    hooks: &mut [Box<dyn ExchangeHook>],
    time: f64,
    nodes: &mut Nodes<'_>,
    stage: &'static str,
) -> Option<SimulationError> {
    for h in hooks.iter_mut() {
        let r = if stage == "after C" {
            h.after_c(time, nodes)
        } else {
            h.after_q(time, nodes)
        };
        if let Err(message) = r {
            return Some(SimulationError::Hook {
                time,
                hook: h.name().to_string(),
                stage,
                message,
            });
        }
    }
    None
}

/// Lap timer of a sampled step: does nothing on the steps that are not timed.
struct StageClock {
    last: Option<Instant>,
}

impl StageClock {
    #[inline(always)]
    fn start(timed: bool) -> Self {
        StageClock {
            last: timed.then(Instant::now),
        }
    }
    /// Adds the time since the last lap to `into`.
    #[inline(always)]
    fn lap(&mut self, into: &mut Duration) {
        if let Some(last) = &mut self.last {
            let now = Instant::now();
            *into += now - *last;
            *last = now;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Every;

    /// `Every` says what `is_multiple_of` says, counting up, when `k` changes and when the
    /// counter jumps (a restart) either way.
    #[test]
    fn every_is_is_multiple_of() {
        let mut e = Every::default();
        let mut n = 0u64;
        let check = |e: &mut Every, n: u64, k: u64| {
            assert_eq!(e.due(n, k), n.is_multiple_of(k), "n = {n}, k = {k}");
        };
        for k in [1u64, 2, 3, 7, 256, 1000, u64::MAX, 0, 5] {
            for _ in 0..3000 {
                n += 1;
                check(&mut e, n, k);
            }
        }
        for (jump, k) in [
            (10_000u64, 7u64),
            (3, 7),
            (1 << 40, 1000),
            (999, 1000),
            (0, 3),
        ] {
            for m in 0..50 {
                check(&mut e, jump + m, k);
            }
        }
    }
}
