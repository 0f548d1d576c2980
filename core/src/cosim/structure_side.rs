//! The structure's end of the couplings: the structure, advanced `k` sub-steps per network step
//! against the network's characteristics, as a Q-type participant (module documentation of
//! [`crate::cosim`]). It takes and gives the flat exchange vectors of
//! [`ExchangeLayout`](super::ExchangeLayout), so that the in-process [`Coupler`](super::Coupler)
//! and a structure server ([`super::remote`]) run the same code.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::audit::{CouplingAudit, CouplingKind};
use super::exchange::ExchangeLayout;
use super::plan::{mean_along, Coupling, CouplingPlan};
use crate::checkpoint::{NotCheckpointable, StateVisitor};
use crate::structure::{RunSettings, Structure, StructureError, StructureSummary, StructureWriter};

/// Per coupling: what the network side gave this exchange.
#[derive(Clone, Copy, Debug, Default)]
struct Exchange {
    c: f64,
    zc: f64,
}

/// What a coupled run did, for the results summary.
#[derive(Clone, Debug)]
pub struct CouplerReport {
    /// Structure sub-steps per network step.
    pub substeps: u32,
    /// The structure's step [s].
    pub structure_time_step_s: f64,
    /// The structure's stable step [s].
    pub structure_stable_step_s: f64,
    /// The energy audit of every power coupling (cavities, mechanical ports).
    pub audits: Vec<CouplingAudit>,
    /// The structure's summary (files written, energy report); `None` before `finalize`.
    pub structure: Option<StructureSummary>,
    /// Wall time in the structure's steps [s].
    pub structure_wall_s: f64,
    /// Wall time of the coupler's own work (reading and writing nodes, loads, signals) [s].
    pub coupling_wall_s: f64,
    /// Wall time writing the structure's files [s].
    pub output_wall_s: f64,
}

/// The structure coupled to a network, seen from the structure: every exchange takes the
/// network's numbers (`c`, `Zc` of each power coupling, the scaling signals), advances the
/// structure `k` sub-steps and gives back the step-averaged flows, pressures, velocities,
/// forces, positions and structure signals.
pub struct StructureSide {
    structure: Structure,
    couplings: Vec<Coupling>,
    /// Network-side values of this exchange, one per coupling.
    exchange: Vec<Exchange>,
    /// Per coupling: the mechanical port's position at the last exchange [m].
    x_last: Vec<f64>,
    /// Per power coupling: the cavity's volume [m³] or the port's position [m] one structure
    /// step before the end of this exchange (taken before its last sub-step).
    before_last: Vec<f64>,
    /// The same one exchange earlier (at the start: the start value less one structure step of
    /// the start rate).
    before_last_prev: Vec<f64>,
    /// Audit index of each coupling (power couplings only).
    audit_of: Vec<Option<usize>>,
    audits: Vec<CouplingAudit>,
    /// Structure-side work of each audited coupling at the start [J].
    work0: Vec<f64>,
    substeps: u32,
    dt_network: f64,
    /// The structure's [`Structure::mirror_count`]: what a half model's mesh bounds or does,
    /// times this, is the whole machine's.
    mirror: f64,
    needs_gaps: bool,
    writer: Option<StructureWriter>,
    /// The settings and folder the writer was opened with (a restore reopens it).
    output: Option<(RunSettings, PathBuf)>,
    summary: Option<StructureSummary>,
    steps0: u64,
    started: Instant,
    structure_wall: Duration,
    coupling_wall: Duration,
    output_wall: Duration,
    /// Lap timing every this many exchanges (the rest are not timed).
    timing_every: u64,
    exchanges: u64,
}

impl StructureSide {
    /// Couples `structure` to a network of step `dt_network_s` by `plan`: chooses the sub-steps,
    /// sets the structure's step to `Δt_n/k`, and (with `output`) opens the structure's files in
    /// `output.1/structure/` with the run settings `output.0` (their end time is the network's
    /// stop time). Errors: a step the structure cannot take, files that cannot be created.
    pub fn new(
        mut structure: Structure,
        plan: CouplingPlan,
        dt_network_s: f64,
        requested_structure_step_s: Option<f64>,
        output: Option<(&RunSettings, &Path)>,
    ) -> Result<Self, String> {
        let k = super::plan::choose_substeps(
            dt_network_s,
            structure.stable_time_step_s(),
            requested_structure_step_s,
            plan.substeps,
        )?;
        structure
            .set_time_step_s(dt_network_s / k as f64)
            .map_err(|e| e.to_string())?;
        let mut audits = Vec::new();
        let mut audit_of = Vec::new();
        let mut work0 = Vec::new();
        for c in &plan.couplings {
            let kind = match c {
                Coupling::Cavity { cavity, .. } => {
                    work0.push(structure.mirror_count() * structure.cavity_load_work_j(*cavity));
                    Some(CouplingKind::Cavity)
                }
                Coupling::Mechanical { force, .. } => {
                    work0.push(structure.mirror_count() * structure.node_set_force_work_j(*force));
                    Some(CouplingKind::Mechanical)
                }
                _ => None,
            };
            audit_of.push(kind.map(|kind| {
                audits.push(CouplingAudit::new(c.name(), kind));
                audits.len() - 1
            }));
        }
        let needs_gaps = plan.couplings.iter().any(|c| match c {
            Coupling::Signal { source, .. } => source.needs_gaps(),
            _ => false,
        });
        if needs_gaps || !structure.gaps().is_empty() {
            structure.update_gaps().map_err(|e| e.to_string())?;
        }
        let writer = match output {
            Some((settings, dir)) => {
                Some(StructureWriter::open(&structure, settings, dir).map_err(|e| e.to_string())?)
            }
            None => None,
        };
        let dt_s = structure.time_step_s();
        let before_last_prev: Vec<f64> = plan
            .couplings
            .iter()
            .map(|c| match c {
                Coupling::Cavity { cavity, .. } => {
                    structure.cavity_volume_m3(*cavity)
                        - structure.cavity_volume_rate_m3_s(*cavity) * dt_s
                }
                Coupling::Mechanical {
                    nodes, axis, x0_m, ..
                } => {
                    mean_along(structure.positions(), nodes, *axis)
                        - x0_m
                        - mean_along(structure.velocities(), nodes, *axis) * dt_s
                }
                _ => 0.0,
            })
            .collect();
        let steps0 = structure.steps();
        Ok(StructureSide {
            before_last: before_last_prev.clone(),
            before_last_prev,
            exchange: vec![Exchange::default(); plan.couplings.len()],
            x_last: vec![0.0; plan.couplings.len()],
            couplings: plan.couplings,
            audit_of,
            audits,
            work0,
            substeps: k,
            dt_network: dt_network_s,
            mirror: structure.mirror_count(),
            needs_gaps,
            writer,
            output: output.map(|(settings, dir)| (settings.clone(), dir.to_path_buf())),
            summary: None,
            steps0,
            started: Instant::now(),
            structure,
            structure_wall: Duration::ZERO,
            coupling_wall: Duration::ZERO,
            output_wall: Duration::ZERO,
            timing_every: 64,
            exchanges: 0,
        })
    }

    /// The start values of the structure signals, by coupling name: what the network's
    /// `cosim.structure_signal` blocks output before the first step.
    pub fn initial_signals(&self) -> Vec<(String, f64)> {
        self.couplings
            .iter()
            .filter_map(|c| match c {
                Coupling::Signal { name, source, .. } => {
                    Some((name.clone(), source.value(&self.structure)))
                }
                _ => None,
            })
            .collect()
    }

    /// The structure.
    pub fn structure(&self) -> &Structure {
        &self.structure
    }

    /// Structure sub-steps per network step.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The energy audits so far, settled with the structure's work as it is now.
    pub fn audits(&self) -> Vec<CouplingAudit> {
        let mut out = self.audits.clone();
        for (i, c) in self.couplings.iter().enumerate() {
            if let Some(a) = self.audit_of[i] {
                out[a].settle(self.structure_work(c) - self.work0[a]);
            }
        }
        out
    }

    /// What the run did (the structure summary after `finalize`).
    pub fn report(&self) -> CouplerReport {
        CouplerReport {
            substeps: self.substeps,
            structure_time_step_s: self.structure.time_step_s(),
            structure_stable_step_s: self.structure.stable_time_step_s(),
            audits: self.audits(),
            structure: self.summary.clone(),
            structure_wall_s: self.scaled(self.structure_wall),
            coupling_wall_s: self.scaled(self.coupling_wall),
            output_wall_s: self.scaled(self.output_wall),
        }
    }

    fn scaled(&self, d: Duration) -> f64 {
        let timed = self.exchanges / self.timing_every;
        if timed == 0 {
            0.0
        } else {
            d.as_secs_f64() * self.exchanges as f64 / timed as f64
        }
    }

    fn structure_work(&self, c: &Coupling) -> f64 {
        match c {
            // The whole machine's work (a half model's mesh does half of it).
            Coupling::Cavity { cavity, .. } => {
                self.structure.mirror_count() * self.structure.cavity_load_work_j(*cavity)
            }
            Coupling::Mechanical { force, .. } => {
                self.structure.mirror_count() * self.structure.node_set_force_work_j(*force)
            }
            _ => 0.0,
        }
    }

    /// Takes the network's numbers of this exchange and sets the signal-scaled loads.
    fn read_network(&mut self, to_structure: &[f64]) {
        let mut i = 0;
        for (c, x) in self.couplings.iter().zip(&mut self.exchange) {
            match c {
                Coupling::Cavity { .. } | Coupling::Mechanical { .. } => {
                    *x = Exchange {
                        c: to_structure[i],
                        zc: to_structure[i + 1],
                    };
                    i += 2;
                }
                Coupling::NodeForce { force, force_n, .. } => {
                    let s = to_structure[i];
                    i += 1;
                    self.structure
                        .set_node_set_force(*force, force_n.map(|f| f * s));
                }
                Coupling::NodeVelocity {
                    set, velocity_m_s, ..
                } => {
                    let s = to_structure[i];
                    i += 1;
                    self.structure
                        .set_node_set_velocity(*set, velocity_m_s.map(|v| v * s));
                }
                Coupling::SurfacePressure { set, scale, .. } => {
                    let s = to_structure[i];
                    i += 1;
                    self.structure.set_segment_set_pressure(*set, scale * s);
                }
                Coupling::Signal { .. } => {}
            }
        }
    }

    /// Sets the cavity pressures and mechanical forces of one sub-step from the characteristic
    /// of each network port and the structure's current motion.
    #[inline]
    fn load_substep(&mut self) {
        for (c, x) in self.couplings.iter().zip(&self.exchange) {
            match c {
                Coupling::Cavity { cavity, .. } => {
                    // Q side of the wall: p = c + Zc·q, q = −dV/dt into the chamber; a chamber
                    // cannot pull (p ≥ 0). The whole machine's flow (a half model's mesh
                    // bounds half the chamber).
                    let q = -self.mirror * self.structure.cavity_volume_rate_m3_s(*cavity);
                    let p = (x.c + x.zc * q).max(0.0);
                    self.structure.set_cavity_pressure(*cavity, p);
                }
                Coupling::Mechanical {
                    force, nodes, axis, ..
                } => {
                    // Q side of the port: F = c + Zc·v (compressive), acting against `axis`.
                    let v = mean_along(self.structure.velocities(), nodes, *axis);
                    let f = x.c + x.zc * v;
                    self.structure
                        .set_node_set_force(*force, axis.map(|a| -f * a));
                }
                _ => {}
            }
        }
    }

    /// Remembers, before the last sub-step of an exchange, each cavity's volume and each
    /// mechanical port's position.
    fn record_before_last(&mut self, first_substep: bool) {
        for (c, b) in self.couplings.iter().zip(&mut self.before_last) {
            match c {
                // With one sub-step the volume before it is the exchange's start volume.
                Coupling::Cavity { cavity, .. } if first_substep => {
                    *b = self.structure.cavity_exchange_volume_m3(*cavity)
                }
                Coupling::Cavity { cavity, .. } => *b = self.structure.cavity_volume_m3(*cavity),
                Coupling::Mechanical {
                    nodes, axis, x0_m, ..
                } => *b = mean_along(self.structure.positions(), nodes, *axis) - x0_m,
                _ => {}
            }
        }
    }

    /// Gives the step-averaged results of the exchange, in layout order.
    ///
    /// The rate handed to the network is centred on the structure's force: a sub-step's load
    /// acts at the integer time between the half-step velocities before and after it, so its
    /// work is `F·½(v₋ + v₊)·Δt_s`. Summed over the exchange, `½(v₋ + v₊)·Δt_s` telescopes to
    /// `½·(ΔX + ΔX')` with `ΔX` the change over the exchange and `ΔX'` the change over the
    /// window one structure step earlier. The network then receives the work the structure
    /// did, to second order; the forward change `ΔX/Δt_n` alone loses `F²·Δt²/(2m)` every step
    /// (a first-order damping of every coupled oscillation, `π·ω·Δt` of its energy a period).
    fn write_network(&mut self, to_network: &mut [f64]) {
        let dt = self.dt_network;
        let mut o = 0;
        for (i, (c, x)) in self.couplings.iter().zip(&self.exchange).enumerate() {
            match c {
                Coupling::Cavity { cavity, .. } => {
                    let dv_forward = self.structure.end_exchange_volume_change_m3(*cavity);
                    let dv = self.mirror
                        * 0.5
                        * (dv_forward + self.before_last[i] - self.before_last_prev[i]);
                    self.before_last_prev[i] = self.before_last[i];
                    let q = -dv / dt;
                    let p = (x.c + x.zc * q).max(0.0);
                    to_network[o] = q;
                    to_network[o + 1] = p;
                    o += 2;
                    if let Some(a) = self.audit_of[i] {
                        // Work leaving the network through the wall: −p·q·Δt = p·ΔV.
                        self.audits[a].add_network_work(p * dv);
                    }
                }
                Coupling::Mechanical {
                    nodes: set,
                    axis,
                    x0_m,
                    ..
                } => {
                    let xs = mean_along(self.structure.positions(), set, *axis) - x0_m;
                    let dx = 0.5
                        * (xs - self.x_last[i] + self.before_last[i] - self.before_last_prev[i]);
                    self.before_last_prev[i] = self.before_last[i];
                    let v = dx / dt;
                    self.x_last[i] = xs;
                    let f = x.c + x.zc * v;
                    to_network[o] = v;
                    to_network[o + 1] = f;
                    to_network[o + 2] = xs;
                    o += 3;
                    if let Some(a) = self.audit_of[i] {
                        // Power into the network's C side is F·v; the work leaving it −F·v·Δt.
                        self.audits[a].add_network_work(-f * v * dt);
                    }
                }
                Coupling::Signal { source, .. } => {
                    to_network[o] = source.value(&self.structure);
                    o += 1;
                }
                _ => {}
            }
        }
    }

    /// One exchange: `k` structure steps against the network's characteristics.
    fn advance(
        &mut self,
        to_structure: &[f64],
        to_network: &mut [f64],
    ) -> Result<(), StructureError> {
        self.exchanges += 1;
        let timed = self.exchanges.is_multiple_of(self.timing_every);
        // The burst of steps runs on the structure's thread pool (book: structure.md#threads).
        let threads = self.structure.step_threads();
        threads.run(|| self.advance_on_pool(to_structure, to_network, timed))
    }

    /// [`Self::advance`] on the structure's thread pool.
    fn advance_on_pool(
        &mut self,
        to_structure: &[f64],
        to_network: &mut [f64],
        timed: bool,
    ) -> Result<(), StructureError> {
        let lap = |t: &mut Instant, into: &mut Duration| {
            if timed {
                let now = Instant::now();
                *into += now - *t;
                *t = now;
            }
        };
        let mut t = Instant::now();
        self.structure.begin_exchange();
        self.read_network(to_structure);
        lap(&mut t, &mut self.coupling_wall);
        for j in 0..self.substeps {
            if j + 1 == self.substeps {
                self.record_before_last(j == 0);
            }
            self.load_substep();
            lap(&mut t, &mut self.coupling_wall);
            self.structure.step()?;
            lap(&mut t, &mut self.structure_wall);
            if let Some(w) = &mut self.writer {
                if w.history_due(&self.structure) {
                    self.structure.update_gaps()?;
                }
                w.record(&self.structure)?;
                lap(&mut t, &mut self.output_wall);
            }
        }
        if self.needs_gaps {
            self.structure.update_gaps()?;
        }
        self.write_network(to_network);
        lap(&mut t, &mut self.coupling_wall);
        Ok(())
    }
}

/// Exchanges between two stability checks of the couplings.
const STABILITY_CHECK_EVERY: u64 = 64;

/// A coupling whose residual exceeds this share of the work through it has gone unstable (a
/// sound coupling stays below 1e-3).
const UNSTABLE_RESIDUAL: f64 = 0.5;

impl StructureSide {
    /// Fails when a coupling creates energy out of proportion to the work through it: the
    /// structure's step is too long for the chamber's or port's impedance `Zc`, which the
    /// structure feels as a damper `Zc·A²` integrated explicitly (book: theory/coupling.md#multi-rate).
    fn check_stability(&self, time: f64) -> Result<(), String> {
        for (i, c) in self.couplings.iter().enumerate() {
            let Some(a) = self.audit_of[i] else { continue };
            let audit = &self.audits[a];
            let residual = audit.network_out_j - (self.structure_work(c) - self.work0[a]);
            let unstable = !residual.is_finite()
                || (residual.abs() > 1e-9
                    && residual.abs() > UNSTABLE_RESIDUAL * audit.throughput_j);
            if unstable {
                return Err(format!(
                    "coupling `{}` went unstable by t = {time:.6e} s: it created {residual:.3e} J against {:.3e} J of work through it; the structure's step {:.3e} s is too long for the network side's impedance — use more structure sub-steps ([cosim] structure_substeps) or a shorter network step",
                    c.name(),
                    audit.throughput_j,
                    self.structure.time_step_s()
                ));
            }
        }
        Ok(())
    }
}

impl StructureSide {
    /// The layout of the exchange vectors.
    pub fn layout(&self) -> ExchangeLayout {
        ExchangeLayout::of(&self.couplings)
    }

    /// The couplings.
    pub fn couplings(&self) -> &[Coupling] {
        &self.couplings
    }

    /// The network's step this side was set up for [s].
    pub fn dt_network_s(&self) -> f64 {
        self.dt_network
    }

    /// One exchange of the network step that ends at `time`: takes the network's numbers
    /// `to_structure`, advances the structure and gives its answer in `to_network` (both in
    /// [`StructureSide::layout`] order); every 64 exchanges checks the couplings' stability.
    /// No allocation (unless the structure writes a file).
    pub fn exchange(
        &mut self,
        time: f64,
        to_structure: &[f64],
        to_network: &mut [f64],
    ) -> Result<(), String> {
        self.advance(to_structure, to_network).map_err(|e| {
            format!(
                "the structure failed at t = {:.6e} s (network step ending at {time:.6e} s): {e}",
                self.structure.time_s()
            )
        })?;
        if self.exchanges.is_multiple_of(STABILITY_CHECK_EVERY) {
            self.check_stability(time)?;
        }
        Ok(())
    }

    /// The structure, the exchange values of every coupling and the energy audits; a restore
    /// reopens the structure's files at the restored state (book: model-files.md#restart-files).
    pub fn checkpoint(&mut self, s: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.structure.checkpoint(s);
        s.section("coupling exchange");
        let mut n = self.exchange.len();
        s.usize(&mut n);
        if n != self.exchange.len() {
            s.fail(format!(
                "{n} couplings in the file, {} in the model",
                self.exchange.len()
            ));
            return Ok(());
        }
        for e in &mut self.exchange {
            s.f64(&mut e.c);
            s.f64(&mut e.zc);
        }
        s.f64s(&mut self.x_last);
        s.f64s(&mut self.before_last);
        s.f64s(&mut self.before_last_prev);
        s.f64s(&mut self.work0);
        for a in &mut self.audits {
            s.f64(&mut a.network_out_j);
            s.f64(&mut a.structure_in_j);
            s.f64(&mut a.residual_j);
            s.f64(&mut a.throughput_j);
            s.f64(&mut a.residual_relative);
        }
        s.u64(&mut self.exchanges);
        if s.is_restoring() && !s.failed() {
            // The files of this run start at the restored state (rows on the same steps as
            // an unsplit run); the writer opened at the start is dropped unwritten.
            if let Some((settings, dir)) = &self.output {
                match StructureWriter::resume(&self.structure, settings, dir) {
                    Ok(w) => self.writer = Some(w),
                    Err(e) => s.fail(format!("cannot reopen the structure's files: {e}")),
                }
            }
        }
        Ok(())
    }

    /// Closes the structure's files and keeps its summary ([`StructureSide::report`]). Once;
    /// later calls do nothing.
    pub fn finalize(&mut self) -> Result<(), String> {
        let Some(writer) = self.writer.take() else {
            return Ok(());
        };
        let written = writer.finish(&self.structure).map_err(|e| e.to_string())?;
        let wall = self.started.elapsed().as_secs_f64();
        let mut summary = self.structure.summary(written.files, wall, self.steps0);
        summary.warnings.extend(written.warnings);
        self.summary = Some(summary);
        Ok(())
    }
}
