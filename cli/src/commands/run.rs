//! `percussim run`: run a model, show progress, write `timeseries.csv` and `summary.json`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use miette::miette;
use percussim_core::analysis::HammerResults;
use percussim_core::model::{BuiltModel, Model};
use percussim_core::network::{RunStats, SimulationError, StageTimes};
use percussim_core::registry::Registry;
use percussim_core::results::write_json;
use serde_json::json;

use crate::diagnostics::model_report;

/// Arguments of `percussim run`.
pub struct RunArgs {
    pub model: Option<PathBuf>,
    pub set: Vec<String>,
    pub out: Option<PathBuf>,
    pub stop_time: Option<f64>,
    pub quiet: bool,
    /// Skip `plots/`.
    pub no_plots: bool,
    /// Continue from this restart file (or the latest in this folder).
    pub restart: Option<PathBuf>,
    /// Couple to the structure server at this address instead of running the structure here.
    pub remote_structure: Option<String>,
    /// The link's timeout and token (with `remote_structure`).
    pub link: super::serve::LinkArgs,
}

/// Where the structure of a coupled run is: here, or at a structure server.
pub struct RemoteArgs {
    /// The server.
    pub address: percussim_core::cosim::remote::Address,
    /// Timeout, token, stop flag.
    pub options: percussim_core::cosim::remote::ClientOptions,
}

fn default_out(model: Option<&Path>) -> PathBuf {
    let stem = model
        .and_then(|p| p.file_stem())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "ref200".into());
    PathBuf::from("results").join(stem)
}

/// Runs a model and writes its results.
pub fn run(args: RunArgs) -> miette::Result<()> {
    let remote = match &args.remote_structure {
        Some(a) => Some(RemoteArgs {
            address: super::serve::address(a)?,
            options: args.link.client()?,
        }),
        None => None,
    };
    if remote.is_some() && args.restart.is_some() {
        return Err(miette!(
            "--restart and --remote-structure together: a remote structure keeps its state on the server, which does not write restart files"
        ));
    }
    let mut model = super::load_model(args.model.as_deref())?;
    for s in &args.set {
        model.set_parameter(s).map_err(model_report)?;
    }
    if let Some(t) = args.stop_time {
        // `set_stop_time` refuses a negative or non-finite time with a clear message.
        model.set_stop_time(t).map_err(model_report)?;
    }
    let out = args
        .out
        .clone()
        .or_else(|| {
            args.restart
                .as_deref()
                .and_then(super::restart::default_out)
        })
        .unwrap_or_else(|| default_out(args.model.as_deref()));
    let model_name = args
        .model
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| super::DEFAULT_MODEL_NAME.into());
    let registry = crate::plugins::registry(Some(&model))?;
    let stop_time = super::restart::stop_time_of(&model);
    let mut restart = super::restart::prepare(
        &model,
        &model_name,
        args.restart.as_deref(),
        &out,
        stop_time,
    )?;
    if model.file.structure.is_some() && model.file.component.is_empty() {
        if remote.is_some() {
            return Err(miette!(
                "{model_name} is a structure without a network: --remote-structure couples a network to a structure server"
            ));
        }
        return super::structure_run::run_structure(
            &model,
            &registry,
            &model_name,
            &out,
            args.quiet,
            args.no_plots,
            &mut restart,
        );
    }
    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let done = execute(
        &model,
        &model_name,
        &registry,
        &out,
        How {
            show_progress,
            remote: remote.as_ref(),
        },
        Some(&mut restart),
        |notes| {
            for note in notes {
                // A warning says so itself, and shows also with --quiet.
                match note.starts_with("warning: ") {
                    true => eprintln!("{note}"),
                    false if !args.quiet => eprintln!("note: {note}"),
                    false => {}
                }
            }
        },
    )?;
    let (built, result, hammer) = (&done.built, &done.result, &done.hammer);
    let sim = &built.simulation;
    for w in &sim.warnings {
        eprintln!("warning: {w}");
    }
    let rec = &sim.recorder.recording;
    if result.is_ok() && interrupted(sim, built.stop_time_s) {
        // No plots: the user asked to stop; `percussim plot DIR` draws them from what was kept.
        eprintln!(
            "interrupted by {} at t = {} s (of {} s): the results so far are in {}",
            crate::interrupt::signal_name().unwrap_or("a signal"),
            sim.time,
            built.stop_time_s,
            out.display()
        );
        return Ok(());
    }
    if !args.no_plots {
        // A plot that cannot be drawn does not make the run fail: its results are written.
        match super::plot::write_plots(&out) {
            Ok(report) => {
                if !args.quiet {
                    for note in &report.notes {
                        eprintln!("note: plots: {note}");
                    }
                }
            }
            Err(e) => eprintln!("warning: plots not written: {e}"),
        }
    }

    match result {
        Ok(stats) => {
            if !args.quiet {
                println!(
                    "{model_name}: {} steps of {:e} s to t = {} s in {:.3} s wall ({:.2}× real time)",
                    stats.steps,
                    sim.network.dt,
                    sim.time,
                    stats.wall_time_s,
                    sim.time / stats.wall_time_s.max(1e-12)
                );
                if crate::plugins::verbose() {
                    print!("{}", stage_table(&stats.stages, stats.wall_time_s));
                }
                if let Some(r) = super::cosim::report(built) {
                    print!("{}", super::cosim::table(&r));
                }
                match hammer {
                    Some(h) => print!(
                        "{}",
                        super::report::hammer_table(&h.summary, &h.energy_audit)
                    ),
                    None => {
                        for (n, v) in rec.names.iter().zip(rec.last_row().unwrap_or(&[])).skip(1) {
                            println!("  {n:<32} {v:>14.6e}");
                        }
                    }
                }
                println!("results: {}", out.display());
            }
            Ok(())
        }
        Err(e) => Err(miette!(
            help = format!(
                "results up to t = {:.6e} s are in {}",
                sim.time,
                out.display()
            ),
            "{e}"
        )),
    }
}

/// The per-stage wall times of a run (`--verbose`), estimated from the sampled steps.
fn stage_table(stages: &StageTimes, wall_time_s: f64) -> String {
    let mut s = format!(
        "  stage wall times (one step in {} timed, scaled to {} steps):\n",
        stages.steps.checked_div(stages.sampled_steps).unwrap_or(0),
        stages.steps
    );
    for (name, d) in stages.estimated() {
        let t = d.as_secs_f64();
        s += &format!(
            "    {name:<7} {t:>10.4} s {:>6.1} %\n",
            100.0 * t / wall_time_s.max(1e-12)
        );
    }
    s
}

/// The per-stage wall times for `summary.json` (estimated from the sampled steps).
fn stage_json(stages: &StageTimes) -> serde_json::Value {
    let mut map = serde_json::Map::new();
    for (name, d) in stages.estimated() {
        map.insert(name.into(), json!(d.as_secs_f64()));
    }
    map.insert("sampled_steps".into(), json!(stages.sampled_steps));
    serde_json::Value::Object(map)
}

/// True when a signal stopped the simulation before `stop_time_s`.
pub fn interrupted(sim: &percussim_core::network::Simulation, stop_time_s: f64) -> bool {
    // The last step ends within Δt·1e-9 of the stop time; one step short is Δt short.
    sim.stop_requested() && sim.time < stop_time_s - 0.5 * sim.network.dt
}

/// How [`execute`] runs a model.
#[derive(Default)]
pub struct How<'a> {
    /// Draw a progress bar on the terminal.
    pub show_progress: bool,
    /// Couple to a structure server instead of running the structure here.
    pub remote: Option<&'a RemoteArgs>,
}

/// A finished (or stopped) run whose `timeseries.csv` and `summary.json` are written.
pub struct Executed {
    /// The simulation as it ended.
    pub built: BuiltModel,
    /// How the run ended.
    pub result: Result<RunStats, SimulationError>,
    /// Hammer results, for a model with an `[analysis]` table.
    pub hammer: Option<HammerResults>,
    /// What was written to `summary.json`.
    pub summary: serde_json::Value,
    /// The results folder's lock, held while the caller adds to the folder (plots).
    pub _lock: crate::outdir::OutputLock,
}

/// Builds and runs a prepared model and writes `out/timeseries.csv` and `out/summary.json`
/// (also when the simulation fails part way). `notes` sees the assembly notes before the run.
/// An error is a model that does not build or a folder that cannot be written.
pub fn execute(
    model: &Model,
    model_name: &str,
    registry: &Registry,
    out: &Path,
    how: How<'_>,
    mut restart: Option<&mut super::restart::Restart>,
    notes: impl FnOnce(&[String]),
) -> miette::Result<Executed> {
    let How {
        show_progress,
        remote,
    } = how;
    let mut built = model.build(registry).map_err(model_report)?;
    // One run at a time in a folder; an earlier run's outputs go before this one writes.
    let lock = crate::outdir::lock(out)?;
    crate::outdir::clean(out, &lock);
    notes(&built.notes);
    match remote {
        Some(r) => {
            super::cosim::attach_remote(&mut built, model, model_name, &r.address, &r.options)?
        }
        None => super::cosim::attach(&mut built, model, out)?,
    }
    if let Some(r) = restart.as_deref() {
        super::restart::restore_network(&mut built.simulation, r)?;
    }
    // Rows go to timeseries.csv as the run goes: a long run keeps a block of them in memory.
    let stream = super::restart::open_timeseries(
        &out.join("timeseries.csv"),
        &built.simulation.recorder.recording,
        restart.as_deref(),
    )?;
    built
        .simulation
        .recorder
        .stream_to(stream, percussim_core::results::STREAM_BLOCK_VALUES);

    let stop = built.stop_time_s;
    // Ctrl-C and SIGTERM end the run before its next step (crate::interrupt).
    built.simulation.set_stop_flag(crate::interrupt::flag());
    let bar = if show_progress {
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {msg} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    // `run` finalizes every component and hook, also when the run stops early.
    let mut progress = |t: f64| {
        bar.set_position(((t / stop.max(1e-300)) * 1000.0) as u64);
        bar.set_message(format!("t = {t:.4} s"));
    };
    let result = match restart.as_deref_mut() {
        Some(r) => {
            super::restart::run_network(&mut built.simulation, stop, &mut r.plan, &mut progress)
        }
        None => built.simulation.run(stop, &mut progress),
    };
    bar.finish_and_clear();

    // Results are written whether or not the run finished: nothing is lost. The error names
    // the file.
    built
        .simulation
        .recorder
        .finish_stream()
        .map_err(|e| miette!("cannot write {e}"))?;
    let sim = &built.simulation;
    let rec = &sim.recorder.recording;
    let final_values: serde_json::Map<String, serde_json::Value> = rec
        .names
        .iter()
        .zip(rec.last_row().unwrap_or(&[]))
        .map(|(n, v)| (n.clone(), json!(v)))
        .collect();
    let (status, error, wall) = match &result {
        Ok(stats) if interrupted(sim, stop) => ("interrupted", None, stats.wall_time_s),
        Ok(stats) => ("completed", None, stats.wall_time_s),
        Err(e) => ("failed", Some(e.to_string()), f64::NAN),
    };
    let hammer = percussim_core::analysis::hammer_results(sim);
    let mut summary = json!({
        "model": model_name,
        "status": status,
        "error": error,
        "steps": sim.steps,
        "time_step_s": sim.network.dt,
        "stop_time_s": stop,
        "end_time_s": sim.time,
        "wall_time_s": wall,
        "stage_wall_times_s": stage_json(&sim.stage_times),
        "components": sim.network.instances.len(),
        "final_values": final_values,
        // The build's warnings (a step check set to "warning") and the run's (a divergence).
        "warnings": built
            .notes
            .iter()
            .filter(|n| n.starts_with("warning: "))
            .map(|n| n.trim_start_matches("warning: ").to_string())
            .chain(sim.warnings.iter().cloned())
            .collect::<Vec<_>>(),
    });
    if let (Some(obj), "interrupted") = (summary.as_object_mut(), status) {
        obj.insert(
            "interrupted_by".into(),
            json!(crate::interrupt::signal_name()),
        );
    }
    if let Some(h) = &hammer {
        // The hammer quantities sit at the top level of summary.json, the audit beside them.
        if let (Some(obj), Ok(serde_json::Value::Object(hs))) =
            (summary.as_object_mut(), serde_json::to_value(&h.summary))
        {
            obj.extend(hs);
            obj.insert(
                "energy_audit".into(),
                serde_json::to_value(&h.energy_audit).unwrap_or_default(),
            );
        }
    }
    if let (Some(obj), Some(r)) = (summary.as_object_mut(), super::cosim::report(&built)) {
        obj.extend(super::cosim::summary_entries(&r));
        if let Some(cosim) = obj.get_mut("cosim").and_then(|c| c.as_object_mut()) {
            let lag = super::cosim::lag_steps(&built);
            cosim.insert("exchange_lag_steps".into(), lag.into());
        }
    }
    if let (Some(obj), Some(r)) = (summary.as_object_mut(), super::cosim::remote_entry(&built)) {
        obj.insert("remote".into(), r);
    }
    if let (Some(obj), Some(r)) = (summary.as_object_mut(), restart.as_deref()) {
        obj.insert("restart".into(), super::restart::summary_entry(r));
    }
    if let (Some(obj), Some(spec)) = (summary.as_object_mut(), &model.file.analysis) {
        // The analysis spec names the plotted variables (`percussim plot` reads it back).
        obj.insert(
            "analysis".into(),
            serde_json::to_value(spec.get_ref()).unwrap_or_default(),
        );
    }
    // The error names the file.
    write_json(&out.join("summary.json"), &summary).map_err(|e| miette!("cannot write {e}"))?;
    Ok(Executed {
        built,
        result,
        hammer,
        summary,
        _lock: lock,
    })
}
