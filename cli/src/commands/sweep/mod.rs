//! `percussim sweep`: a parameter study over the cartesian product of `--grid` axes, in parallel.
//!
//! Every case is one `percussim run` into `DIR/case_NNN_<params>/` (timeseries.csv, summary.json,
//! plots/). `DIR/sweep.csv` and `DIR/sweep.md` tabulate the case parameters and the hammer
//! summary per case, with input and output power normalised to the first case as Andersson
//! (2022) Eqs. 23–24, and frequency and impact energy likewise (`core::analysis::study`;
//! book: theory/hammer-analysis.md#normalised-parameter-study); `DIR/sweep_power.png` shows the
//! normalised powers as grouped bars (Andersson 2022, Fig. 24). A case that fails (its model does
//! not build, or its simulation stops) is reported in both tables and the others go on.
//!
//! The tables are filled from the typed results [`super::run::execute`] returns (the hammer
//! summary and energy audit), not by reading `summary.json` back.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use miette::{miette, Context, IntoDiagnostic};
use percussim_core::analysis::{self, HammerResults, Normalised, StudyCase};
use percussim_core::model::Model;
use percussim_core::registry::Registry;
use percussim_core::results::{write_atomically, write_json, AtomicFile};
use rayon::prelude::*;

use serde::{Deserialize, Serialize};

use crate::diagnostics::model_report;

#[cfg(feature = "mpi")]
mod mpi;
mod nan_as_null;
pub mod shard;

use crate::plots::{draw_bars, BarChart};
pub use shard::{merge, MergeArgs, Shard};

/// Arguments of `percussim sweep`.
pub struct SweepArgs {
    pub model: Option<PathBuf>,
    pub grid: Vec<String>,
    pub set: Vec<String>,
    pub out: PathBuf,
    pub jobs: Option<usize>,
    pub stop_time: Option<f64>,
    pub no_plots: bool,
    pub quiet: bool,
    /// Run a grid larger than [`ASK_ABOVE`] cases.
    pub yes: bool,
    /// Run only this shard's cases and write them for [`merge`] (`--shard I/N`).
    pub shard: Option<Shard>,
    /// Hand the cases out to the ranks of an MPI job (`--mpi`; feature `mpi`).
    pub mpi: bool,
}

/// Above this many cases a sweep says how many it is about to run.
pub const WARN_ABOVE: u128 = 10_000;
/// Above this many cases a sweep runs only with `--yes`.
pub const ASK_ABOVE: u128 = 100_000;
/// No sweep runs more cases than this (their tables alone would not fit in memory).
pub const MAX_CASES: u128 = 1_000_000;
/// No sweep runs more cases at once than this.
pub const MAX_JOBS: usize = 256;

/// The number of cases of `axes` (saturating), before any is made.
pub fn case_count(axes: &[Axis]) -> u128 {
    axes.iter()
        .fold(1u128, |n, a| n.saturating_mul(a.values.len() as u128))
}

/// Checks the size of the grid: refused above [`MAX_CASES`], and above [`ASK_ABOVE`] without
/// `yes`; `Ok(Some(warning))` above [`WARN_ABOVE`].
pub fn check_grid_size(axes: &[Axis], yes: bool) -> Result<Option<String>, String> {
    let n = case_count(axes);
    let shape = axes
        .iter()
        .map(|a| a.values.len().to_string())
        .collect::<Vec<_>>()
        .join(" × ");
    if n > MAX_CASES {
        return Err(format!(
            "the grid has {n} cases ({shape}); a sweep runs at most {MAX_CASES}: split it"
        ));
    }
    if n > ASK_ABOVE && !yes {
        return Err(format!(
            "the grid has {n} cases ({shape}), more than {ASK_ABOVE}: give --yes to run them all"
        ));
    }
    Ok((n > WARN_ABOVE).then(|| format!("the grid has {n} cases ({shape}): this takes a while")))
}

/// The cases run at once: `requested` (default: one per core), never more than the cases nor
/// [`MAX_JOBS`]. Returns the count and a note when `requested` was lowered.
pub fn job_count(
    requested: Option<usize>,
    cases: usize,
) -> Result<(usize, Option<String>), String> {
    let wanted = match requested {
        Some(0) => return Err("--jobs must be at least 1".into()),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let jobs = wanted.min(cases.max(1)).min(MAX_JOBS);
    let note = (requested.is_some() && jobs < wanted).then(|| {
        format!("--jobs {wanted} lowered to {jobs} (the sweep has {cases} cases; at most {MAX_JOBS} run at once)")
    });
    Ok((jobs, note))
}

/// One `--grid component.parameter=v1,v2,...` axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// `component.parameter`.
    pub target: String,
    /// The values, as written (for names and tables) and as numbers.
    pub values: Vec<(String, f64)>,
}

impl Axis {
    /// The component name.
    pub fn component(&self) -> &str {
        self.target.split('.').next().unwrap_or_default()
    }
    /// The parameter name.
    pub fn parameter(&self) -> &str {
        self.target
            .split_once('.')
            .map(|(_, p)| p)
            .unwrap_or_default()
    }
}

/// Parses one `--grid` argument.
pub fn parse_axis(arg: &str) -> Result<Axis, String> {
    let bad = |what: String| {
        format!("--grid {arg}: {what}; expected `component.parameter=v1,v2,...`, e.g. `--grid supply.p=150e5,100e5`")
    };
    let Some((target, values)) = arg.split_once('=') else {
        return Err(bad("no `=`".into()));
    };
    let target = target.trim();
    match target.split_once('.') {
        Some((c, p)) if !c.is_empty() && !p.is_empty() && !p.contains('.') => {}
        _ => return Err(bad(format!("`{target}` is not `component.parameter`"))),
    }
    let mut parsed = Vec::new();
    for (i, v) in values.split(',').enumerate() {
        let v = v.trim();
        if v.is_empty() {
            return Err(bad(format!("value {} is empty", i + 1)));
        }
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() => parsed.push((v.to_string(), x)),
            _ => return Err(bad(format!("`{v}` is not a finite number"))),
        }
    }
    Ok(Axis {
        target: target.to_string(),
        values: parsed,
    })
}

/// Parses every `--grid` argument: at least one, each `component.parameter` at most once.
pub fn parse_grid(args: &[String]) -> Result<Vec<Axis>, String> {
    if args.is_empty() {
        return Err(
            "a sweep needs at least one `--grid component.parameter=v1,v2,...`".to_string(),
        );
    }
    let axes = args
        .iter()
        .map(|a| parse_axis(a))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, a) in axes.iter().enumerate() {
        if axes[..i].iter().any(|b| b.target == a.target) {
            return Err(format!(
                "--grid {}: `{}` has two --grid axes; give all its values in one",
                args[i], a.target
            ));
        }
    }
    Ok(axes)
}

/// The cartesian product of the axes as value indices, the first axis varying slowest (the
/// Case 11, 12, 21, 22 order of Andersson 2022, Table 2, for two axes of two values).
pub fn cartesian(axes: &[Axis]) -> Vec<Vec<usize>> {
    let mut cases: Vec<Vec<usize>> = vec![Vec::new()];
    for axis in axes {
        cases = cases
            .into_iter()
            .flat_map(|prefix| {
                (0..axis.values.len()).map(move |j| {
                    let mut c = prefix.clone();
                    c.push(j);
                    c
                })
            })
            .collect();
    }
    cases
}

/// The folder name of a case: `case_NNN_<param>=<value>_...` (the component is named too when
/// two axes share a parameter name).
pub fn case_dir_name(index: usize, axes: &[Axis], combo: &[usize]) -> String {
    let mut name = format!("case_{index:03}");
    for (a, &j) in axes.iter().zip(combo) {
        let shared = axes
            .iter()
            .filter(|b| b.parameter() == a.parameter())
            .count()
            > 1;
        let key = if shared {
            a.target.as_str()
        } else {
            a.parameter()
        };
        let text: String = format!("{key}={}", a.values[j].0)
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "+-.=".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        name.push('_');
        name.push_str(&text);
    }
    name
}

/// The summary values a sweep tabulates. In `sweep.json` (and between MPI ranks) a NaN is
/// `null`, and every number reads back bit for bit.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct CaseValues {
    #[serde(with = "nan_as_null")]
    pub n_impacts: f64,
    #[serde(with = "nan_as_null")]
    pub frequency_hz: f64,
    #[serde(with = "nan_as_null")]
    pub impact_energy_j: f64,
    #[serde(with = "nan_as_null")]
    pub impact_velocity_m_s: f64,
    #[serde(with = "nan_as_null")]
    pub stroke_m: f64,
    #[serde(with = "nan_as_null")]
    pub supply_flow_lpm: f64,
    #[serde(with = "nan_as_null")]
    pub hp_min_pa: f64,
    #[serde(with = "nan_as_null")]
    pub hp_max_pa: f64,
    #[serde(with = "nan_as_null")]
    pub power_in_w: f64,
    #[serde(with = "nan_as_null")]
    pub power_out_w: f64,
    #[serde(with = "nan_as_null")]
    pub efficiency: f64,
    #[serde(with = "nan_as_null")]
    pub audit_residual_relative: f64,
    #[serde(with = "nan_as_null")]
    pub wall_time_s: f64,
}

/// A value as the tables show it: non-finite values are NaN (empty in sweep.csv, `–` in
/// sweep.md), as they are `null` in summary.json.
fn finite_or_nan(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::NAN
    }
}

impl CaseValues {
    /// Every value NaN: a case that did not run.
    fn missing() -> CaseValues {
        CaseValues {
            n_impacts: f64::NAN,
            frequency_hz: f64::NAN,
            impact_energy_j: f64::NAN,
            impact_velocity_m_s: f64::NAN,
            stroke_m: f64::NAN,
            supply_flow_lpm: f64::NAN,
            hp_min_pa: f64::NAN,
            hp_max_pa: f64::NAN,
            power_in_w: f64::NAN,
            power_out_w: f64::NAN,
            efficiency: f64::NAN,
            audit_residual_relative: f64::NAN,
            wall_time_s: f64::NAN,
        }
    }

    /// The values of a run from the typed results `execute` returns: the hammer results (NaN
    /// without a hammer analysis) and the wall time (NaN when the simulation stopped early).
    fn from_run(hammer: Option<&HammerResults>, wall_time_s: f64) -> CaseValues {
        let mut v = CaseValues {
            wall_time_s: finite_or_nan(wall_time_s),
            ..CaseValues::missing()
        };
        if let Some(h) = hammer {
            let (s, f) = (&h.summary, finite_or_nan);
            v.n_impacts = s.n_impacts as f64;
            v.frequency_hz = f(s.impact_frequency_Hz);
            v.impact_energy_j = f(s.impact_energy_J);
            v.impact_velocity_m_s = f(s.impact_velocity_m_s);
            v.stroke_m = f(s.stroke_m);
            v.supply_flow_lpm = f(s.supply_flow_lpm);
            v.hp_min_pa = f(s.hp_pressure_min_Pa);
            v.hp_max_pa = f(s.hp_pressure_max_Pa);
            v.power_in_w = f(s.power_in_W);
            v.power_out_w = f(s.power_out_W);
            v.efficiency = f(s.efficiency);
            v.audit_residual_relative = f(h.energy_audit.residual_relative);
        }
        v
    }

    /// The quantities Eq. 23–24 normalise.
    fn study(&self) -> StudyCase {
        StudyCase {
            power_in_w: self.power_in_w,
            power_out_w: self.power_out_w,
            frequency_hz: self.frequency_hz,
            impact_energy_j: self.impact_energy_j,
        }
    }
}

/// How a case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaseStatus {
    /// Ran to its stop time.
    Completed,
    /// Did not build, or its simulation stopped with an error.
    Failed,
    /// Stopped part way by Ctrl-C or SIGTERM (its results so far are in its folder).
    Interrupted,
    /// Not started: the sweep was interrupted first.
    NotRun,
}

impl CaseStatus {
    /// The name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            CaseStatus::Completed => "completed",
            CaseStatus::Failed => "failed",
            CaseStatus::Interrupted => "interrupted",
            CaseStatus::NotRun => "not run",
        }
    }
}

/// How one case ended.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaseResult {
    /// The case's number in the whole grid (its row in `sweep.csv`).
    pub index: usize,
    /// Folder name under the sweep folder.
    pub dir: String,
    /// Value index per axis.
    pub combo: Vec<usize>,
    /// Completed, failed, interrupted or not run.
    pub status: CaseStatus,
    /// `None` when completed; why not otherwise.
    pub error: Option<String>,
    /// Summary values (NaN where absent).
    pub values: CaseValues,
    /// True when the run had a hammer analysis.
    pub hammer: bool,
}

/// The Eq. 23–24 quantities of each case: `None` for a case that failed or has no hammer
/// analysis.
fn study_cases(cases: &[CaseResult]) -> Vec<Option<StudyCase>> {
    cases
        .iter()
        .map(|c| (c.status == CaseStatus::Completed && c.hammer).then(|| c.values.study()))
        .collect()
}

/// Eq. 23–24 ([`analysis::normalise`]): each completed hammer case's powers (and frequency,
/// impact energy) over the reference case's (the first completed hammer case,
/// [`analysis::reference_case`]).
pub fn normalise(cases: &[CaseResult], reference: Option<usize>) -> Vec<Option<Normalised>> {
    analysis::normalise(&study_cases(cases), reference)
}

/// A report as one line: the message, then its help.
fn one_line(report: &miette::Report) -> String {
    let mut s = report.to_string();
    if let Some(h) = report.help() {
        s.push_str(&format!(" ({h})"));
    }
    s.replace('\n', " ")
}

/// Checks up front what would make every case fail the same way: an unknown component or
/// parameter in a `--grid` axis.
fn check_axes(model: &Model, axes: &[Axis], registry: &Registry) -> miette::Result<()> {
    for axis in axes {
        let mut probe = model.clone();
        if let Err(e) = probe.set_parameter(&format!("{}={}", axis.target, axis.values[0].0)) {
            let help = e.help.clone().unwrap_or_default();
            return Err(miette!(
                help = help,
                "--grid {}: {}",
                axis.target,
                e.message
            ));
        }
        let entry = model
            .file
            .component
            .iter()
            .find(|c| c.name.get_ref() == axis.component());
        let info = entry.and_then(|e| registry.get(e.type_name.get_ref()));
        if let (Some(entry), Some(reg)) = (entry, info) {
            if reg.info.param(axis.parameter()).is_none() {
                return Err(miette!(
                    help = format!("its parameters are: {}", reg.info.param_names()),
                    "--grid {}: `{}` ({}) has no parameter `{}`",
                    axis.target,
                    axis.component(),
                    entry.type_name.get_ref(),
                    axis.parameter()
                ));
            }
        }
    }
    Ok(())
}

/// Runs one case into `dir`.
#[allow(clippy::too_many_arguments)]
fn run_case(
    base: &Model,
    model_name: &str,
    registry: &Registry,
    axes: &[Axis],
    combo: &[usize],
    index: usize,
    sweep_dir: &Path,
    plots: bool,
) -> CaseResult {
    let dir = case_dir_name(index, axes, combo);
    let out = sweep_dir.join(&dir);
    let parameters: serde_json::Map<String, serde_json::Value> = axes
        .iter()
        .zip(combo)
        .map(|(a, &j)| (a.target.clone(), serde_json::json!(a.values[j].1)))
        .collect();
    let sweep_info = serde_json::json!({ "case": index, "parameters": parameters });
    let mut model = base.clone();
    let fail = |error: String| {
        // A case that does not run still leaves a summary saying why.
        let _ = std::fs::create_dir_all(&out);
        let summary = serde_json::json!({
            "model": model_name, "status": "failed", "error": error, "sweep": sweep_info,
        });
        let _ = write_json(&out.join("summary.json"), &summary);
        CaseResult {
            index,
            dir: dir.clone(),
            combo: combo.to_vec(),
            status: CaseStatus::Failed,
            error: Some(error),
            values: CaseValues::missing(),
            hammer: false,
        }
    };
    if crate::interrupt::requested() {
        // Interrupted before this case started: nothing of it is written.
        return CaseResult {
            index,
            dir: dir.clone(),
            combo: combo.to_vec(),
            status: CaseStatus::NotRun,
            error: Some("not run: the sweep was interrupted".into()),
            values: CaseValues::missing(),
            hammer: false,
        };
    }
    for (a, &j) in axes.iter().zip(combo) {
        if let Err(e) = model.set_parameter(&format!("{}={}", a.target, a.values[j].0)) {
            return fail(one_line(&model_report(e)));
        }
    }
    let executed = match super::run::execute(
        &model,
        model_name,
        registry,
        &out,
        Default::default(),
        None,
        |_notes| {},
    ) {
        Ok(x) => x,
        Err(e) => return fail(one_line(&e)),
    };
    let mut summary = executed.summary;
    if let Some(obj) = summary.as_object_mut() {
        obj.insert("sweep".into(), sweep_info);
    }
    let _ = write_json(&out.join("summary.json"), &summary);
    let sim = &executed.built.simulation;
    let stopped =
        executed.result.is_ok() && super::run::interrupted(sim, executed.built.stop_time_s);
    if plots && !stopped {
        // Plots are a convenience: a case whose plots fail is still a completed case.
        let _ = super::plot::write_plots(&out);
    }
    let wall_time_s = executed
        .result
        .as_ref()
        .map_or(f64::NAN, |stats| stats.wall_time_s);
    let (status, error) = match &executed.result {
        Ok(_) if stopped => (
            CaseStatus::Interrupted,
            Some(format!("interrupted at t = {} s", sim.time)),
        ),
        Ok(_) => (CaseStatus::Completed, None),
        Err(e) => (CaseStatus::Failed, Some(e.to_string())),
    };
    CaseResult {
        index,
        dir,
        combo: combo.to_vec(),
        values: CaseValues::from_run(executed.hammer.as_ref(), wall_time_s),
        hammer: executed.hammer.is_some(),
        status,
        error,
    }
}

/// A sweep ready to run: the model with every `--set`, its plugins and the grid.
pub(crate) struct Study {
    /// The model every case starts from.
    pub model: Model,
    /// The model's name in the tables (its path, or the embedded model's name).
    pub model_name: String,
    /// Component types, with the model's plugins.
    pub registry: Registry,
    /// The `--grid` axes.
    pub axes: Vec<Axis>,
    /// Every case's value index per axis, in case order.
    pub combos: Vec<Vec<usize>>,
    /// A warning for a big grid, shown once.
    pub size_warning: Option<String>,
    /// What a shard's `sweep.json` records to tell its sweep from another.
    pub identity: shard::StudyIdentity,
}

/// Parses the grid, loads the model and its plugins and checks the axes: everything a rank or a
/// shard does before its first case, and nothing that writes.
pub(crate) fn prepare(args: &SweepArgs) -> miette::Result<Study> {
    let axes = parse_grid(&args.grid).map_err(|e| miette!("{e}"))?;
    // Counted before a case is made: a huge grid is refused or announced.
    let size_warning = check_grid_size(&axes, args.yes).map_err(|e| miette!("{e}"))?;
    let mut model = super::load_model(args.model.as_deref())?;
    for s in &args.set {
        model.set_parameter(s).map_err(model_report)?;
    }
    if let Some(t) = args.stop_time {
        // `set_stop_time` refuses a negative or non-finite time with a clear message.
        model.set_stop_time(t).map_err(model_report)?;
    }
    let registry = crate::plugins::registry(Some(&model))?;
    check_axes(&model, &axes, &registry)?;
    let model_name = args
        .model
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| super::DEFAULT_MODEL_NAME.into());
    let identity = shard::StudyIdentity::new(&model, &axes, &args.set, args.stop_time);
    let combos = cartesian(&axes);
    Ok(Study {
        model,
        model_name,
        registry,
        axes,
        combos,
        size_warning,
        identity,
    })
}

impl Study {
    /// Runs case `index` into its folder under `out`. A panic in the case is a failed case, so
    /// that one bad case never takes a study (or an MPI rank) down.
    pub(crate) fn run(&self, index: usize, out: &Path, plots: bool) -> CaseResult {
        let combo = &self.combos[index];
        let run = std::panic::AssertUnwindSafe(|| {
            run_case(
                &self.model,
                &self.model_name,
                &self.registry,
                &self.axes,
                combo,
                index,
                out,
                plots,
            )
        });
        std::panic::catch_unwind(run).unwrap_or_else(|payload| {
            let what = payload
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| payload.downcast_ref::<&str>().copied())
                .unwrap_or("a panic");
            CaseResult {
                index,
                dir: case_dir_name(index, &self.axes, combo),
                combo: combo.clone(),
                status: CaseStatus::Failed,
                error: Some(format!("the case panicked: {what}")),
                values: CaseValues::missing(),
                hammer: false,
            }
        })
    }

    /// The result of a case that was never started.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub(crate) fn not_run(&self, index: usize) -> CaseResult {
        CaseResult {
            index,
            dir: case_dir_name(index, &self.axes, &self.combos[index]),
            combo: self.combos[index].clone(),
            status: CaseStatus::NotRun,
            error: Some("not run: the sweep was interrupted".into()),
            values: CaseValues::missing(),
            hammer: false,
        }
    }
}

/// A progress bar of `total` cases on a terminal, hidden otherwise (and with `quiet`).
pub(crate) fn progress_bar(total: usize, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} cases (eta {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// `percussim sweep`: every case, or one shard's (`--shard I/N`), on this machine's cores or on
/// the ranks of an MPI job (`--mpi`).
pub fn sweep(args: SweepArgs) -> miette::Result<()> {
    if args.mpi {
        #[cfg(feature = "mpi")]
        return mpi::sweep(args);
        #[cfg(not(feature = "mpi"))]
        return Err(miette!(
            help = "build it with `cargo build --release -p percussim --features mpi` (needs Open \
                    MPI and libclang), or run the study as a job array with --shard I/N",
            "--mpi: this percussim was built without MPI"
        ));
    }
    let study = prepare(&args)?;
    let cases = shard::selected(args.shard, study.combos.len());
    // A coupled model's cases run one at a time unless --jobs says otherwise: each runs its
    // structure on the threads its `[structure] threads` asks for.
    let requested = match (args.jobs, study.model.file.structure.is_some()) {
        (None, true) => Some(1),
        (jobs, _) => jobs,
    };
    let (jobs, jobs_note) = job_count(requested, cases.len().max(1)).map_err(|e| miette!("{e}"))?;
    if !args.quiet {
        if let Some(w) = &study.size_warning {
            eprintln!("warning: {w}");
        }
        if let Some(n) = &jobs_note {
            eprintln!("note: {n}");
        }
    }
    // One sweep at a time in a folder; an earlier sweep's tables and cases go first.
    let lock = crate::outdir::lock(&args.out)?;
    crate::outdir::clean(&args.out, &lock);

    let bar = progress_bar(cases.len(), args.quiet);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .into_diagnostic()
        .wrap_err("cannot start the worker threads")?;
    let start = Instant::now();
    let results: Vec<CaseResult> = pool.install(|| {
        cases
            .par_iter()
            .map(|&i| {
                let r = study.run(i, &args.out, !args.no_plots);
                if let (CaseStatus::Failed, Some(e)) = (r.status, &r.error) {
                    bar.println(format!("{}: failed: {e}", r.dir));
                }
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let ran = RanAs {
        how: format!("{jobs} parallel jobs"),
        wall_s: start.elapsed().as_secs_f64(),
    };
    finish(&study, &args, results, ran, !bar.is_hidden())
}

/// How a sweep ran, for its table's header and its `sweep.json`.
pub(crate) struct RanAs {
    /// `2 parallel jobs`, `MPI: 3 ranks`, `merged from 4 shards`.
    pub how: String,
    /// Wall time [s].
    pub wall_s: f64,
}

/// Writes what a sweep (or one shard of it) ran: `sweep.json` always; for a whole sweep also
/// `sweep.csv`, `sweep.md` and `sweep_power.png`, printing the table. Reports an interruption,
/// and fails when every case failed.
pub(crate) fn finish(
    study: &Study,
    args: &SweepArgs,
    results: Vec<CaseResult>,
    ran: RanAs,
    bar_shown: bool,
) -> miette::Result<()> {
    let manifest = shard::Manifest::new(study, args.shard, &ran, results);
    manifest.write(&args.out)?;
    let results = &manifest.cases;
    let total = results.len();
    let failed = results
        .iter()
        .filter(|c| c.status == CaseStatus::Failed)
        .count();
    if let Some(shard) = args.shard {
        if !args.quiet {
            println!(
                "shard {shard}: {total} of the sweep's {} cases, {failed} failed; join the shards' \
                 folders with `percussim sweep merge DIR... --out DIR`\nresults: {}",
                study.combos.len(),
                args.out.display()
            );
        }
    } else {
        let md = write_tables(&args.out, &study.model_name, &study.axes, results, &ran)?;
        if !args.quiet {
            print!("{md}");
            println!("\nresults: {}", args.out.display());
        }
    }
    if failed > 0 && !args.quiet && !bar_shown {
        for c in results.iter().filter(|c| c.status == CaseStatus::Failed) {
            eprintln!("{}: failed: {}", c.dir, c.error.as_deref().unwrap_or(""));
        }
    }
    if crate::interrupt::requested() {
        let count = |s: CaseStatus| results.iter().filter(|c| c.status == s).count();
        eprintln!(
            "sweep interrupted by {}: {} of {total} cases completed, {} interrupted, {} not run; \
             the results so far are in {}",
            crate::interrupt::signal_name().unwrap_or("a signal"),
            count(CaseStatus::Completed),
            count(CaseStatus::Interrupted),
            count(CaseStatus::NotRun),
            args.out.display()
        );
        return Ok(());
    }
    if failed == total && total > 0 {
        return Err(miette!(
            help = format!(
                "see {} for each case's error",
                args.out
                    .join(if args.shard.is_some() {
                        "sweep.json"
                    } else {
                        "sweep.md"
                    })
                    .display()
            ),
            "all {total} cases of {} failed",
            match args.shard {
                Some(shard) => format!("shard {shard}"),
                None => "the sweep".into(),
            }
        ));
    }
    Ok(())
}

/// Writes `sweep.csv`, `sweep.md` and `sweep_power.png` of a whole sweep's `cases` (in case
/// order) into `out`; returns the Markdown table.
pub(crate) fn write_tables(
    out: &Path,
    model_name: &str,
    axes: &[Axis],
    cases: &[CaseResult],
    ran: &RanAs,
) -> miette::Result<String> {
    let reference = analysis::reference_case(&study_cases(cases));
    let norm = normalise(cases, reference);
    let csv_path = out.join("sweep.csv");
    write_csv(&csv_path, axes, cases, &norm)
        .map_err(|e| miette!("cannot write {}: {e}", csv_path.display()))?;
    let md = markdown(model_name, axes, cases, &norm, reference, ran);
    let md_path = out.join("sweep.md");
    write_atomically(&md_path, |f| f.write_all(md.as_bytes()))
        .map_err(|e| miette!("cannot write {e}"))?;
    let png = out.join("sweep_power.png");
    if let Some(r) = reference {
        if let Err(e) = draw_power_bars(&png, axes, cases, &norm, r) {
            eprintln!("warning: {e}");
        }
    }
    Ok(md)
}

/// A CSV number: shortest round-trip form, empty for NaN.
fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

fn write_csv(
    path: &Path,
    axes: &[Axis],
    cases: &[CaseResult],
    norm: &[Option<Normalised>],
) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = csv::Writer::from_writer(AtomicFile::create(path)?);
    let mut header: Vec<String> = vec!["case".into(), "dir".into(), "status".into()];
    header.extend(axes.iter().map(|a| a.target.clone()));
    header.extend(
        [
            "n_impacts",
            "impact_frequency_Hz",
            "impact_energy_J",
            "impact_velocity_m_s",
            "stroke_m",
            "supply_flow_lpm",
            "hp_pressure_min_Pa",
            "hp_pressure_max_Pa",
            "power_in_W",
            "power_out_W",
            "efficiency",
            "audit_residual_relative",
            "norm_power_in",
            "norm_power_out",
            "norm_frequency",
            "norm_impact_energy",
            "wall_time_s",
            "message",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    for (c, n) in cases.iter().zip(norm) {
        let v = &c.values;
        let mut row: Vec<String> = vec![c.index.to_string(), c.dir.clone(), c.status.name().into()];
        row.extend(axes.iter().zip(&c.combo).map(|(a, &j)| num(a.values[j].1)));
        let nz = |f: fn(&Normalised) -> f64| n.as_ref().map_or(String::new(), |n| num(f(n)));
        row.extend([
            num(v.n_impacts),
            num(v.frequency_hz),
            num(v.impact_energy_j),
            num(v.impact_velocity_m_s),
            num(v.stroke_m),
            num(v.supply_flow_lpm),
            num(v.hp_min_pa),
            num(v.hp_max_pa),
            num(v.power_in_w),
            num(v.power_out_w),
            num(v.efficiency),
            num(v.audit_residual_relative),
            nz(|n| n.power_in),
            nz(|n| n.power_out),
            nz(|n| n.frequency),
            nz(|n| n.impact_energy),
            num(v.wall_time_s),
            c.error.clone().unwrap_or_default(),
        ]);
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error())?.commit()?;
    Ok(())
}

/// A table cell: fixed decimals, `–` for NaN.
fn cell(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "–".into()
    }
}

fn markdown(
    model_name: &str,
    axes: &[Axis],
    cases: &[CaseResult],
    norm: &[Option<Normalised>],
    reference: Option<usize>,
    ran: &RanAs,
) -> String {
    let count = |s: CaseStatus| cases.iter().filter(|c| c.status == s).count();
    let mut s = format!("# Parameter study: {model_name}\n\n");
    s += &format!(
        "{} cases ({}), {} failed.\nRan as {}, {:.1} s wall.\n",
        cases.len(),
        axes.iter()
            .map(|a| format!("{} × {}", a.values.len(), a.target))
            .collect::<Vec<_>>()
            .join(", "),
        count(CaseStatus::Failed),
        ran.how,
        ran.wall_s
    );
    let (stopped, not_run) = (count(CaseStatus::Interrupted), count(CaseStatus::NotRun));
    if stopped + not_run > 0 {
        s += &format!(
            "The sweep was interrupted: {stopped} cases stopped part way, {not_run} not run.\n"
        );
    }
    match reference {
        Some(0) => {
            s += "Norm columns: the value over case 0's (Andersson (2022) Eq. 23–24: Norm P = P_n / P_ref).\n"
        }
        Some(r) => {
            s += &format!(
                "Norm columns: the value over case {r}'s, the first completed case (case 0 failed; Eq. 23–24).\n"
            )
        }
        None => s += "No case completed with a hammer analysis: no normalisation.\n",
    }
    s += "\n| case |";
    for a in axes {
        s += &format!(" {} |", a.target);
    }
    s += " f [Hz] | W [J] | v [m/s] | stroke [mm] | Q [l/min] | p_HP min [bar] | p_HP max [bar] \
          | P_in [kW] | P_out [kW] | η [%] | audit residual [%] | Norm P_in | Norm P_out | Norm f \
          | Norm W | status |\n|---:|";
    s += &"---:|".repeat(axes.len());
    s += &"---:|".repeat(15);
    s += "---|\n";
    for (c, n) in cases.iter().zip(norm) {
        let v = &c.values;
        s += &format!("| {} |", c.index);
        for (a, &j) in axes.iter().zip(&c.combo) {
            s += &format!(" {} |", a.values[j].0);
        }
        let nz =
            |f: fn(&Normalised) -> f64| n.as_ref().map_or("–".to_string(), |n| cell(f(n), 3));
        let status = match &c.error {
            None => c.status.name().to_string(),
            Some(e) if c.status == CaseStatus::NotRun => e.replace('|', "\\|"),
            Some(e) => format!("{}: {}", c.status.name(), e.replace('|', "\\|")),
        };
        s += &format!(
            " {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {status} |\n",
            cell(v.frequency_hz, 2),
            cell(v.impact_energy_j, 1),
            cell(v.impact_velocity_m_s, 3),
            cell(v.stroke_m * 1e3, 1),
            cell(v.supply_flow_lpm, 2),
            cell(v.hp_min_pa / 1e5, 1),
            cell(v.hp_max_pa / 1e5, 1),
            cell(v.power_in_w / 1e3, 2),
            cell(v.power_out_w / 1e3, 2),
            cell(v.efficiency * 100.0, 1),
            cell(v.audit_residual_relative * 100.0, 3),
            nz(|n| n.power_in),
            nz(|n| n.power_out),
            nz(|n| n.frequency),
            nz(|n| n.impact_energy),
        );
    }
    s += "\nEach case's results (timeseries.csv, summary.json, plots/) are in its folder:\n\n";
    for c in cases {
        s += &format!("- case {}: `{}/`\n", c.index, c.dir);
    }
    s
}

fn draw_power_bars(
    path: &Path,
    axes: &[Axis],
    cases: &[CaseResult],
    norm: &[Option<Normalised>],
    reference: usize,
) -> Result<(), String> {
    let categories = cases
        .iter()
        .map(|c| {
            let mut label = format!("case {}", c.index);
            if c.status != CaseStatus::Completed {
                label.push_str(&format!(" ({})", c.status.name()));
            }
            for (a, &j) in axes.iter().zip(&c.combo) {
                label.push_str(&format!("\n{} = {}", a.target, a.values[j].0));
            }
            label
        })
        .collect();
    draw_bars(
        path,
        &BarChart {
            title: format!("Normalised power (Eq. 23–24), reference: case {reference}"),
            y_label: "power / power of the reference case [-]".into(),
            categories,
            series: vec![
                (
                    "Norm P_input".into(),
                    norm.iter().map(|n| n.map(|n| n.power_in)).collect(),
                ),
                (
                    "Norm P_output".into(),
                    norm.iter().map(|n| n.map(|n| n.power_out)).collect(),
                ),
            ],
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_an_axis_keeping_the_written_values() {
        let a = parse_axis("supply.p=150e5, 100e5").unwrap();
        assert_eq!(a.target, "supply.p");
        assert_eq!(
            a.values,
            vec![("150e5".to_string(), 150e5), ("100e5".to_string(), 100e5)]
        );
        assert_eq!((a.component(), a.parameter()), ("supply", "p"));
        assert_eq!(
            parse_axis("x.y=-1").unwrap().values,
            vec![("-1".into(), -1.0)]
        );
    }

    #[test]
    fn rejects_malformed_axes_with_a_clear_message() {
        for (arg, needle) in [
            ("supply.p", "no `=`"),
            ("supply=1,2", "is not `component.parameter`"),
            (".p=1", "is not `component.parameter`"),
            ("a.b.c=1", "is not `component.parameter`"),
            ("supply.p=", "value 1 is empty"),
            ("supply.p=1,,2", "value 2 is empty"),
            ("supply.p=1,abc", "`abc` is not a finite number"),
            ("supply.p=inf", "`inf` is not a finite number"),
        ] {
            let e = parse_axis(arg).unwrap_err();
            assert!(e.contains(needle), "{arg}: {e}");
            assert!(e.contains("component.parameter=v1,v2,..."), "{e}");
        }
        assert!(parse_grid(&[]).unwrap_err().contains("at least one"));
        let dup = parse_grid(&["a.p=1".into(), "a.p=2".into()]).unwrap_err();
        assert!(dup.contains("two --grid axes"), "{dup}");
    }

    #[test]
    fn jobs_are_clamped_and_big_grids_announced_or_refused() {
        assert_eq!(job_count(Some(100_000), 2).unwrap().0, 2);
        assert!(job_count(Some(100_000), 2).unwrap().1.is_some());
        assert_eq!(job_count(Some(100_000), 100_000).unwrap().0, MAX_JOBS);
        assert_eq!(job_count(Some(2), 10).unwrap(), (2, None));
        assert!(job_count(Some(0), 2).is_err());
        let axis = |n: usize| Axis {
            target: "s.p".into(),
            values: (0..n).map(|i| (i.to_string(), i as f64)).collect(),
        };
        assert_eq!(check_grid_size(&[axis(100), axis(100)], false), Ok(None));
        assert!(check_grid_size(&[axis(101), axis(100)], false)
            .unwrap()
            .is_some());
        let e = check_grid_size(&[axis(1000), axis(1000)], false).unwrap_err();
        assert!(
            e.contains("1000000 cases (1000 × 1000)") && e.contains("--yes"),
            "{e}"
        );
        assert!(check_grid_size(&[axis(1000), axis(1000)], true).is_ok());
        assert!(check_grid_size(&[axis(1001), axis(1000)], true).is_err());
        let huge = vec![axis(1000); 20];
        assert_eq!(case_count(&huge), u128::MAX, "1000^20 saturates");
        assert!(check_grid_size(&huge, true).is_err());
    }

    #[test]
    fn cartesian_product_first_axis_slowest() {
        let axes = parse_grid(&["s.p=1,2".into(), "r.A=10,20,30".into()]).unwrap();
        let c = cartesian(&axes);
        assert_eq!(
            c,
            vec![
                vec![0, 0],
                vec![0, 1],
                vec![0, 2],
                vec![1, 0],
                vec![1, 1],
                vec![1, 2]
            ]
        );
        let one = parse_grid(&["s.p=1".into()]).unwrap();
        assert_eq!(cartesian(&one), vec![vec![0]]);
    }

    #[test]
    fn case_folders_are_short_and_unique() {
        let axes =
            parse_grid(&["supply.p=150e5,100e5".into(), "restrictor.A=2.8e-5".into()]).unwrap();
        assert_eq!(
            case_dir_name(1, &axes, &[1, 0]),
            "case_001_p=100e5_A=2.8e-5"
        );
        let shared = parse_grid(&["a.p=1".into(), "b.p=2/3".into()]);
        assert!(shared.is_err(), "2/3 is not a number");
        let shared = parse_grid(&["a.p=1".into(), "b.p=2".into()]).unwrap();
        assert_eq!(case_dir_name(7, &shared, &[0, 0]), "case_007_a.p=1_b.p=2");
    }

    #[test]
    fn normalisation_of_the_reference_is_exactly_one() {
        let case = |p_in: f64, p_out: f64, error: Option<&str>| CaseResult {
            index: 0,
            dir: String::new(),
            combo: vec![],
            status: if error.is_some() {
                CaseStatus::Failed
            } else {
                CaseStatus::Completed
            },
            error: error.map(String::from),
            values: CaseValues {
                power_in_w: p_in,
                power_out_w: p_out,
                frequency_hz: 21.3,
                impact_energy_j: 380.1,
                ..CaseValues::default()
            },
            hammer: true,
        };
        let cases = [
            case(14680.3, 8123.7, None),
            case(9000.0, 4000.0, None),
            case(f64::NAN, f64::NAN, Some("x")),
        ];
        let n = normalise(&cases, Some(0));
        let n0 = n[0].unwrap();
        assert_eq!(
            (n0.power_in, n0.power_out, n0.frequency, n0.impact_energy),
            (1.0, 1.0, 1.0, 1.0)
        );
        assert_eq!(n[1].unwrap().power_in, 9000.0 / 14680.3);
        assert!(n[2].is_none());
        assert!(normalise(&cases, None).iter().all(Option::is_none));
    }
}
