//! `percussim study ...`: the seed's studies on a co-simulated model, each a set of runs of one
//! model file that differ in a few settings, with the tables and plots that compare them
//! (book: studies.md).

pub mod gaps;
pub mod wear;

pub use gaps::{gap_study, GapStudyArgs};
pub use wear::{wear_study, WearStudyArgs};

use std::path::{Path, PathBuf};
use std::time::Instant;

use miette::miette;

use percussim_core::model::Model;
use percussim_core::registry::Registry;

/// Runs one case of a study into `dir` as `percussim run` does, then draws its own plots (a
/// plot that cannot be drawn is a warning: the case's plots are a convenience). Returns why the
/// case did not complete (its error, or the interruption) and its wall time [s].
pub(crate) fn run_case(
    model: &Model,
    model_name: &str,
    registry: &Registry,
    dir: &Path,
    label: &str,
    quiet: bool,
    plots: bool,
) -> (Option<String>, f64) {
    let started = Instant::now();
    let how = super::run::How {
        show_progress: !quiet,
        remote: None,
    };
    let executed = super::run::execute(model, model_name, registry, dir, how, None, |_| {});
    let wall_time_s = started.elapsed().as_secs_f64();
    let mut error = match &executed {
        Ok(x) => x.result.as_ref().err().map(|e| e.to_string()),
        Err(e) => Some(format!("{e}")),
    };
    if let Ok(x) = &executed {
        if error.is_none() && super::run::interrupted(&x.built.simulation, x.built.stop_time_s) {
            error = Some(format!("interrupted at t = {} s", x.built.simulation.time));
        }
    }
    drop(executed);
    if plots && error.is_none() {
        if let Err(e) = super::plot::write_plots(dir) {
            eprintln!("warning: case {label} plots: {e}");
        }
    }
    (error, wall_time_s)
}

/// The study folder: `out`, or `results/<model stem>-<kind>-study`; created.
pub(crate) fn study_folder(
    model: &Path,
    out: Option<&Path>,
    kind: &str,
) -> miette::Result<PathBuf> {
    let stem = model
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into());
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{stem}-{kind}-study")));
    std::fs::create_dir_all(&out)
        .map_err(|e| miette!("cannot create the study folder {}: {e}", out.display()))?;
    Ok(out)
}

/// The study's end: an error naming the cases that failed (`(label, error)`) or the
/// interruption, and where what ran is; `Ok` when every case completed.
pub(crate) fn study_result(
    kind: &str,
    failures: impl Iterator<Item = (String, String)>,
    out: &Path,
) -> miette::Result<()> {
    let failed: Vec<String> = failures.map(|(c, e)| format!("case {c}: {e}")).collect();
    if crate::interrupt::requested() || !failed.is_empty() {
        return Err(miette!(
            "the {kind} study did not complete{}; what ran is in {}",
            if failed.is_empty() {
                String::new()
            } else {
                format!(" ({})", failed.join("; "))
            },
            out.display()
        ));
    }
    Ok(())
}
