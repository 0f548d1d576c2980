//! `percussim study ...`: the seed's studies on a co-simulated model, each a set of runs of one
//! model file that differ in a few settings, with the tables and plots that compare them
//! (book: studies.md).

pub mod gaps;
pub mod wear;

pub use gaps::{gap_study, GapStudyArgs};
pub use wear::{wear_study, WearStudyArgs};

use std::path::Path;
use std::time::Instant;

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
