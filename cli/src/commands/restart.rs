//! Restart files in `percussim run`: the `[restart]` schedule, `--restart PATH`, and the
//! network's run loop that stops at the scheduled times to write them (book:
//! model-files.md#restart-files).

use std::path::{Path, PathBuf};

use miette::miette;
use percussim_core::checkpoint::{
    resolve_restart_path, RestartFile, RestartHeader, RestartPlan, StateVisitor,
};
use percussim_core::model::Model;
use percussim_core::network::{RunStats, Simulation, SimulationError};
use percussim_core::results::{TimeseriesStream, STREAM_BLOCK_VALUES};
use serde_json::json;

/// What a run does with restart files.
pub struct Restart {
    /// The file it continues from, with its path.
    pub from: Option<(PathBuf, RestartFile)>,
    /// Where and when it writes them.
    pub plan: RestartPlan,
}

/// What the model runs: the `kind` of its restart files.
pub fn run_kind(model: &Model) -> &'static str {
    match (&model.file.structure, model.file.component.is_empty()) {
        (None, _) => "network",
        (Some(_), false) => "coupled",
        (Some(_), true) => "structure",
    }
}

/// The stop time a run of `model` goes to: the network's, or a structure-only model's end time.
pub fn stop_time_of(model: &Model) -> f64 {
    match (&model.file.simulation, &model.file.structure) {
        (Some(sim), _) => *sim.stop_time_s.get_ref(),
        (None, Some(st)) => st.get_ref().end_time_s,
        (None, None) => 0.0,
    }
}

/// The default results folder of a continued run: beside the one the restart file is in, so
/// that the first part's files stay (`results/ref200` → `results/ref200-continued`).
pub fn default_out(restart_path: &Path) -> Option<PathBuf> {
    let file = resolve_restart_path(restart_path).ok()?;
    let run_dir = file.parent()?.parent()?;
    let name = run_dir.file_name()?.to_string_lossy().into_owned();
    Some(run_dir.with_file_name(format!("{name}-continued")))
}

/// The restart schedule of `model` writing into `out/restart/`, and the file `restart_path`
/// names, read and checked against the model (its fingerprint, its kind, a time before the
/// stop time). `out` must not be the folder the file is in (it would be cleaned).
pub fn prepare(
    model: &Model,
    model_name: &str,
    restart_path: Option<&Path>,
    out: &Path,
    stop_time_s: f64,
) -> miette::Result<Restart> {
    let kind = run_kind(model);
    let times = model
        .restart_times(stop_time_s)
        .map_err(crate::diagnostics::model_report)?;
    let header = RestartHeader {
        percussim_version: env!("CARGO_PKG_VERSION").into(),
        model: model_name.into(),
        model_hash: model.restart_fingerprint(),
        kind: kind.into(),
        time_s: 0.0,
        steps: 0,
        reason: String::new(),
    };
    let from = match restart_path {
        None => None,
        Some(p) => {
            let path = resolve_restart_path(p).map_err(|e| miette!("--restart: {e}"))?;
            let run_dir = path.parent().and_then(Path::parent);
            if let (Some(d), Ok(o)) = (run_dir, out.canonicalize()) {
                if d.canonicalize().is_ok_and(|d| d == o) {
                    return Err(miette!(
                        help = "give another --out (the default is <folder>-continued)",
                        "--restart: {} is in the results folder {}, which this run would clean",
                        path.display(),
                        o.display()
                    ));
                }
            }
            let file = RestartFile::read(&path).map_err(|e| miette!("--restart: {e}"))?;
            let h = &file.header;
            if h.kind != kind {
                return Err(miette!(
                    "--restart: {} holds a {} run; {model_name} is a {kind} model",
                    path.display(),
                    h.kind
                ));
            }
            if h.model_hash != header.model_hash {
                return Err(miette!(
                    help = "a restart continues the same model: only the stop time (--stop-time, [simulation] stop_time_s, [structure] end_time_s) and [restart] may change",
                    "--restart: {} was written by another model ({}, fingerprint {}; this one is {})",
                    path.display(),
                    h.model,
                    h.model_hash,
                    header.model_hash
                ));
            }
            if h.time_s >= stop_time_s {
                return Err(miette!(
                    help = "give a later --stop-time",
                    "--restart: {} is at t = {} s, not before the stop time {stop_time_s} s",
                    path.display(),
                    h.time_s
                ));
            }
            Some((path, file))
        }
    };
    Ok(Restart {
        from,
        plan: RestartPlan::new(
            out.join("restart"),
            times,
            model.file.restart.on_interrupt,
            header,
        ),
    })
}

/// Restores `sim` from the restart file, if there is one.
pub fn restore_network(sim: &mut Simulation, restart: &Restart) -> miette::Result<()> {
    let Some((path, file)) = &restart.from else {
        return Ok(());
    };
    let mut v = StateVisitor::restoring(&file.payload);
    sim.checkpoint(&mut v)
        .and_then(|_| v.finish())
        .map_err(|e| miette!("--restart {}: {e}", path.display()))
}

/// Starts `path`, the run's `timeseries.csv`, as a stream for `recording`'s recorder. A run
/// continued from a restart file first copies the rows before the restart from the earlier
/// run's `timeseries.csv` (beside its `restart/` folder), so that its file covers the whole
/// run; when that file is gone or short, a warning says so and the file starts at the restart.
pub fn open_timeseries(
    path: &Path,
    recording: &percussim_core::network::Recording,
    restart: Option<&Restart>,
) -> miette::Result<TimeseriesStream> {
    let open = |earlier| {
        TimeseriesStream::open(path, &recording.names, earlier, STREAM_BLOCK_VALUES)
            .map_err(|e| miette!("cannot write {e}"))
    };
    let rows = recording.streamed_rows;
    let earlier = restart
        .and_then(|r| r.from.as_ref())
        .and_then(|(p, _)| Some(p.parent()?.parent()?.join("timeseries.csv")))
        .filter(|_| rows > 0);
    match earlier {
        None => open(None),
        Some(from) => open(Some((&from, rows))).or_else(|e| {
            eprintln!(
                "warning: the {rows} rows before the restart are not in this run's timeseries.csv: {e}"
            );
            open(None)
        }),
    }
}

/// Writes the restart file of `sim` now; a file that cannot be written is a warning (the run
/// goes on: its results matter more than the restart file).
fn write_network(sim: &mut Simulation, plan: &mut RestartPlan, reason: &str) {
    let mut payload = Vec::new();
    let mut v = StateVisitor::saving(&mut payload);
    let saved = sim.checkpoint(&mut v).and_then(|_| v.finish());
    let (time, dt, steps) = (sim.time, sim.network.dt, sim.steps);
    let written = saved.and_then(|_| plan.write(payload, time, dt, steps, reason));
    if let Err(e) = written {
        plan.skip_to(time, dt);
        eprintln!("warning: no restart file at t = {time} s: {e}");
    }
}

/// [`Simulation::run`] to `stop`, pausing at the plan's times to write restart files and
/// writing one when a signal stops the run (if the plan asks for it). Finalizes.
pub fn run_network(
    sim: &mut Simulation,
    stop: f64,
    plan: &mut RestartPlan,
    progress: &mut dyn FnMut(f64),
) -> Result<RunStats, SimulationError> {
    plan.skip_to(sim.time, sim.network.dt);
    let mut total = RunStats::default();
    let result = loop {
        let target = plan.next_time().filter(|&t| t < stop).unwrap_or(stop);
        match sim.run_until(target, progress) {
            Ok(stats) => {
                total.steps += stats.steps;
                total.wall_time_s += stats.wall_time_s;
                total.stages = stats.stages;
            }
            Err(e) => break Err(e),
        }
        let dt = sim.network.dt;
        if sim.stop_requested() {
            if plan.on_interrupt && sim.time < stop - 0.5 * dt {
                write_network(sim, plan, "interrupted");
            }
            break Ok(total);
        }
        if target >= stop {
            break Ok(total);
        }
        if plan.due(sim.time, dt) {
            write_network(sim, plan, "scheduled");
        }
    };
    let finalized = sim.finalize();
    let stats = result?;
    finalized.map(|_| stats)
}

/// `summary.json`'s `"restart"`: the file the run continued from and the files it wrote.
pub fn summary_entry(restart: &Restart) -> serde_json::Value {
    json!({
        "continued_from": restart.from.as_ref().map(|(p, _)| p.display().to_string()),
        "continued_from_time_s": restart.from.as_ref().map(|(_, f)| f.header.time_s),
        "files_written": restart
            .plan
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>(),
    })
}
