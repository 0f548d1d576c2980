//! Outputs: ParaView VTU per output step plus a `.pvd` collection, history CSV, energy CSV and an
//! energy report, written by the [`StructureWriter`] (`open / record / finish`) whoever steps the
//! structure, and the [`Structure::run_with`] driver that steps a structure on its own and
//! writes them into `out_dir/structure/`.

mod history;
mod report;
mod vtu;
mod writer;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use super::energy::EnergyReport;
use super::error::StructureError;
use super::solver::Structure;

pub use report::format_energy_report;
pub use vtu::{VtuEncoding, VtuField, VtuOptions};
pub use writer::{Recorded, StructureWriter, WrittenFiles};

/// One history channel: what to record.
#[derive(Clone, Debug, PartialEq)]
pub enum HistorySpec {
    /// Displacement and velocity of the node of `part` nearest to `point_m`.
    Node {
        /// Column prefix.
        name: String,
        /// Part name.
        part: String,
        /// Point [m] (initial configuration).
        point_m: [f64; 3],
    },
    /// Kinetic energy, centre-of-mass position and velocity of a part.
    Part {
        /// Column prefix.
        name: String,
        /// Part name.
        part: String,
    },
    /// Stress tensor and von Mises stress of the element of `part` whose centroid is nearest to
    /// `point_m` (initial configuration), at the row's time.
    Element {
        /// Column prefix.
        name: String,
        /// Part name.
        part: String,
        /// Point [m] (initial configuration).
        point_m: [f64; 3],
    },
    /// Reaction force of the constraints on a node set (fixed and prescribed degrees of freedom)
    /// and its moment about `point_m`, over the last step.
    Reaction {
        /// Column prefix.
        name: String,
        /// Node set.
        node_set: String,
        /// Moment reference point [m].
        point_m: [f64; 3],
    },
    /// Contact force on the contact's `surface_a`, its normal part and its friction part.
    Contact {
        /// Column prefix.
        name: String,
        /// Contact name.
        contact: String,
    },
    /// The clearance a contact sees: the smallest signed gap over its slave points (negative:
    /// penetration), the largest contact pressure and the area in contact (slave points with a
    /// pressure, by their tributary areas).
    Clearance {
        /// Column prefix.
        name: String,
        /// Contact name.
        contact: String,
    },
    /// Mean normal (axial) stress of a cross-section, for Andersson (2022) Eq. 19 (book: theory/hammer-analysis.md#impact-energy).
    Section {
        /// Column prefix.
        name: String,
        /// Part name.
        part: String,
        /// A point on the section plane [m].
        point_m: [f64; 3],
        /// Plane normal.
        normal: [f64; 3],
    },
    /// Equivalent radiated power `ρc·Σ A·v_n²` of a segment set and its sound power level
    /// (book: structure.md#radiated-noise-indicator).
    Radiation {
        /// Column prefix.
        name: String,
        /// Segment set (`"part.set"`).
        surface: String,
        /// Air density [kg/m³].
        air_density_kg_m3: f64,
        /// Speed of sound [m/s].
        sound_speed_m_s: f64,
        /// Lowest one-third-octave band of `structure/erp_<name>_bands.csv` [Hz] (default 50).
        spectrum_min_hz: Option<f64>,
        /// Highest band [Hz] (default 10 000, or the highest the time step samples at five
        /// samples per period).
        spectrum_max_hz: Option<f64>,
    },
}

/// Run settings: how long to run and what to write ([`Structure::run_with`], [`StructureWriter`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    /// End time [s].
    pub end_time_s: f64,
    /// Interval between VTU frames [s] (`None`: first and last only).
    pub output_interval_s: Option<f64>,
    /// Interval between history rows [s] (`None`: every step).
    pub history_interval_s: Option<f64>,
    /// History channels.
    pub history: Vec<HistorySpec>,
    /// VTU frames: on or off, encoding, fields.
    pub vtu: VtuOptions,
}

/// What a run did, serialisable into the results summary.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StructureSummary {
    /// End time reached [s].
    pub end_time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Time step [s].
    pub time_step_s: f64,
    /// Stable step [s].
    pub stable_time_step_s: f64,
    /// Nodes.
    pub nodes: usize,
    /// Elements.
    pub elements: usize,
    /// A half model (symmetry plane `y = 0`): the summary's masses and energies are the
    /// half's. Written only when true.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub half_model: bool,
    /// Per part: name, mass, added mass.
    pub parts: Vec<PartSummary>,
    /// Final energy report.
    pub energy: EnergyReport,
    /// Warnings (mass scaling, hourglass energy, imports).
    pub warnings: Vec<String>,
    /// Files written (relative to out_dir).
    pub files: Vec<PathBuf>,
    /// Wall-clock time [s].
    pub wall_time_s: f64,
    /// Wall-clock time spent writing outputs (frames, rows, reports) [s].
    pub output_wall_time_s: f64,
    /// Deformable-element cycles per wall-clock second of the steps alone (output time not
    /// counted).
    pub element_cycles_per_s: f64,
    /// What the static preload found, when the run started from one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_preload: Option<crate::structure::PreloadReport>,
}

/// Mass facts of one part.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PartSummary {
    /// Part name.
    pub name: String,
    /// Physical mass [kg].
    pub mass_kg: f64,
    /// Mass added by mass scaling [kg].
    pub added_mass_kg: f64,
    /// Added mass in percent of the physical mass.
    pub added_mass_percent: f64,
    /// Rigid part.
    pub rigid: bool,
}

impl RunSettings {
    /// Steps to `end_time_s` at the step `dt`: `⌈end_time_s/dt⌉`, not counting a last step
    /// of less than 1e-9·dt (round-off of `end_time_s/dt`). The last step is shortened so the
    /// run ends at `end_time_s` exactly ([`Structure::run_with`]).
    pub fn total_steps(&self, dt: f64) -> u64 {
        (self.end_time_s / dt - 1e-9).ceil().max(0.0) as u64
    }
}

/// Steps per burst on the structure's pool in [`Structure::run_with_restart`] (between bursts
/// the progress callback is told; a burst of a few milliseconds of wall time).
const STEPS_PER_BURST: usize = 32;

/// `r`, with an I/O error naming `path`.
fn io<T>(path: &Path, r: std::io::Result<T>) -> Result<T, StructureError> {
    r.map_err(|e| StructureError::io(path, e))
}

impl Structure {
    /// Runs to `settings.end_time_s` (exactly: a last step that would pass it is shortened),
    /// writing into `out_dir/structure/` with a
    /// [`StructureWriter`] (see there for the files) and evaluating the sealing gaps at every
    /// history row. On a failure (negative volume, energy blow-up, a failing gap parametriser)
    /// the files written so far are completed (PVD closed, CSV flushed, a final frame written)
    /// and the error is returned; a failing gap parametriser stops the run after the step's
    /// history and wear rows. `progress` receives the fraction done at every energy row.
    pub fn run_with(
        &mut self,
        settings: &RunSettings,
        out_dir: &Path,
        progress: &mut dyn FnMut(f64),
    ) -> Result<StructureSummary, StructureError> {
        self.run_with_stop(settings, out_dir, progress, None)
    }

    /// [`Structure::run_with`] that `stop` can end early: once it is true the run stops before
    /// its next step, its files are completed as at the end of a run, and the summary (`Ok`)
    /// tells the time reached. A Ctrl-C handler sets it.
    pub fn run_with_stop(
        &mut self,
        settings: &RunSettings,
        out_dir: &Path,
        progress: &mut dyn FnMut(f64),
        stop: Option<&AtomicBool>,
    ) -> Result<StructureSummary, StructureError> {
        self.run_with_restart(settings, out_dir, progress, stop, None)
    }

    /// [`Structure::run_with_stop`] writing restart files by `restart` (at its times, and when
    /// `stop` ends the run if it asks for that; book: model-files.md#restart-files). A structure
    /// restored from a restart file ([`Structure::checkpoint`]) continues from its step: the
    /// files start at the restored state and their rows fall on the steps of an unsplit run.
    /// A restart file that cannot be written stops the run with the error, its files completed.
    pub fn run_with_restart(
        &mut self,
        settings: &RunSettings,
        out_dir: &Path,
        progress: &mut dyn FnMut(f64),
        stop: Option<&AtomicBool>,
        mut restart: Option<&mut crate::checkpoint::RestartPlan>,
    ) -> Result<StructureSummary, StructureError> {
        let start = std::time::Instant::now();
        let mut output_s = 0.0;
        let timed = |acc: &mut f64, t: std::time::Instant| *acc += t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let mut writer = StructureWriter::create(self, settings, out_dir)?;
        let total_steps = writer.total_steps();
        let elem0 = self.clock.steps;
        // A restored structure: counted from the run's start, so rows fall where they did.
        let resumed = self.clock.steps > 0;
        if resumed {
            writer.count_from_run_start();
        }
        let mut result = if resumed { Ok(()) } else { self.update_gaps() };
        writer.write_start(self, result.is_ok())?;
        timed(&mut output_s, t);
        let mut k = self.clock.steps;
        if let Some(plan) = restart.as_deref_mut() {
            plan.skip_to(self.clock.time, self.clock.dt);
        }
        // Steps run in bursts on a worker of the structure's pool (`StepThreads`: called from
        // outside it, every parallel stage would wake the pool and leave its serial stages a
        // core short); `progress`, which need not be `Send`, is told between bursts.
        let threads = self.step_threads();
        let (mut done_fraction, mut stopped) = (None, false);
        while result.is_ok() && k < total_steps {
            let burst: Result<(), StructureError> = threads.run(|| {
                for _ in 0..STEPS_PER_BURST {
                    if !(result.is_ok() && k < total_steps) {
                        break;
                    }
                    if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                        if let Some(plan) = restart.as_deref_mut().filter(|p| p.on_interrupt) {
                            result = self.write_restart(plan, "interrupted");
                        }
                        stopped = true;
                        break;
                    }
                    // The last step ends at `end_time_s` exactly (shortened when the step
                    // does not divide the time); the step in use is restored after it.
                    let full_dt = (k + 1 == total_steps)
                        .then(|| self.clock.shorten_to_reach(settings.end_time_s))
                        .flatten();
                    let stepped = self.step();
                    if let Some(dt) = full_dt {
                        self.clock.set_dt(dt);
                    }
                    if let Err(e) = stepped {
                        result = Err(e);
                        break;
                    }
                    k += 1;
                    // A failing gap parametriser stops the run like a failing step.
                    let gaps = if writer.history_due(self) {
                        self.update_gaps()
                    } else {
                        Ok(())
                    };
                    let gaps_ok = gaps.is_ok();
                    let t = std::time::Instant::now();
                    let done = writer.record_step(self, gaps_ok)?;
                    timed(&mut output_s, t);
                    if let Err(e) = gaps {
                        result = Err(e);
                        break;
                    }
                    if done.energy {
                        done_fraction = Some(k as f64 / total_steps as f64);
                    }
                    if let Some(plan) = restart.as_deref_mut() {
                        if plan.due(self.clock.time, self.clock.dt) {
                            result = self.write_restart(plan, "scheduled");
                        }
                    }
                }
                Ok(())
            });
            burst?;
            if let Some(f) = done_fraction.take() {
                progress(f);
            }
            if stopped {
                break;
            }
        }
        let t = std::time::Instant::now();
        let written = writer.finish(self)?;
        timed(&mut output_s, t);
        self.warnings.extend(written.warnings);
        result?;
        let wall = start.elapsed().as_secs_f64();
        let mut summary = self.summary(written.files, wall, elem0);
        summary.output_wall_time_s = output_s;
        summary.element_cycles_per_s =
            summary.element_cycles_per_s * wall / (wall - output_s).max(1e-9);
        Ok(summary)
    }

    /// Writes the structure's state as the plan's next restart file.
    fn write_restart(
        &mut self,
        plan: &mut crate::checkpoint::RestartPlan,
        reason: &str,
    ) -> Result<(), StructureError> {
        let mut payload = Vec::new();
        let mut v = crate::checkpoint::StateVisitor::saving(&mut payload);
        self.checkpoint(&mut v);
        let (time, dt, steps) = (self.clock.time, self.clock.dt, self.clock.steps);
        plan.write(payload, time, dt, steps, reason)
            .map(|_| ())
            .map_err(|e| StructureError::invalid("restart", e.to_string()))
    }

    /// The summary of a run that started at step `steps0` and took `wall_s` seconds, with the
    /// files a [`StructureWriter`] wrote (element cycles per second of all of `wall_s`, output
    /// time unknown here: `output_wall_time_s` 0).
    pub fn summary(&self, files: Vec<PathBuf>, wall_s: f64, steps0: u64) -> StructureSummary {
        let deformable: usize = self
            .topo
            .parts
            .iter()
            .filter(|p| p.rigid.is_none())
            .map(|p| p.elements.len())
            .sum();
        StructureSummary {
            end_time_s: self.clock.time,
            steps: self.clock.steps,
            time_step_s: self.clock.dt,
            stable_time_step_s: self.clock.stable_step_s,
            nodes: self.nodes.pos.len(),
            elements: self.topo.conn.len(),
            half_model: self.is_half_model(),
            parts: self
                .topo
                .parts
                .iter()
                .map(|p| PartSummary {
                    name: p.name.clone(),
                    mass_kg: p.mass_kg,
                    added_mass_kg: p.added_mass_kg,
                    added_mass_percent: 100.0 * p.added_mass_kg / p.mass_kg,
                    rigid: p.rigid.is_some(),
                })
                .collect(),
            energy: self.energy_report(),
            warnings: self.warnings.clone(),
            files,
            wall_time_s: wall_s,
            output_wall_time_s: 0.0,
            element_cycles_per_s: (self.clock.steps - steps0) as f64 * deformable as f64
                / wall_s.max(1e-9),
            static_preload: self.preload.clone(),
        }
    }
}
