//! `percussim run` of a structure-only model: the explicit FE solver on its own.

use std::io::IsTerminal;
use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use miette::miette;
use percussim_core::model::Model;
use percussim_core::registry::Registry;
use percussim_core::results::write_json;
use serde_json::json;

use crate::diagnostics::model_report;

/// Builds and runs the `[structure]` of `model`, writing `out/structure/…` and `out/summary.json`.
/// `registry` holds the built-in and plugin types (plugin laws included).
pub fn run_structure(
    model: &Model,
    registry: &Registry,
    model_name: &str,
    out: &Path,
    quiet: bool,
    no_plots: bool,
    restart: &mut super::restart::Restart,
) -> miette::Result<()> {
    let built = model.build(registry).map_err(model_report)?;
    let Some(mut structure) = built.structure else {
        return Err(miette!("{model_name} has no [structure] table"));
    };
    if let Some((path, file)) = &restart.from {
        let mut v = percussim_core::checkpoint::StateVisitor::restoring(&file.payload);
        structure.checkpoint(&mut v);
        v.finish()
            .map_err(|e| miette!("--restart {}: {e}", path.display()))?;
    }
    // One run at a time in a folder; an earlier run's outputs go before this one writes.
    let lock = crate::outdir::lock(out)?;
    crate::outdir::clean(out, &lock);
    let Some(section) = model.file.structure.as_ref() else {
        return Err(miette!("{model_name} has no [structure] table"));
    };
    let settings = section.get_ref().run_settings();
    let end = settings.end_time_s;
    let bar = if !quiet && std::io::stderr().is_terminal() {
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
    let start = std::time::Instant::now();
    // `run_with_stop` reports the fraction of the run done; Ctrl-C and SIGTERM end it before
    // its next step (crate::interrupt).
    let stop = crate::interrupt::flag();
    let result = structure.run_with_restart(
        &settings,
        out,
        &mut |fraction| {
            bar.set_position((fraction * 1000.0) as u64);
            bar.set_message(format!("t = {:.3e} s", fraction * end));
        },
        Some(&stop),
        Some(&mut restart.plan),
    );
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let stopped = |s: &percussim_core::structure::StructureSummary| {
        crate::interrupt::requested() && s.end_time_s < end - 0.5 * s.time_step_s
    };
    let (status, error, structure_summary) = match &result {
        Ok(s) if stopped(s) => (
            "interrupted",
            None,
            serde_json::to_value(s).unwrap_or_default(),
        ),
        Ok(s) => (
            "completed",
            None,
            serde_json::to_value(s).unwrap_or_default(),
        ),
        Err(e) => ("failed", Some(e.to_string()), serde_json::Value::Null),
    };
    let mut summary = json!({
        "model": model_name,
        "status": status,
        "error": error,
        "wall_time_s": wall,
        "structure": structure_summary,
        "restart": super::restart::summary_entry(restart),
    });
    // The time reached is the structure's `end_time_s`.
    if let (Some(obj), "interrupted") = (summary.as_object_mut(), status) {
        obj.insert(
            "interrupted_by".into(),
            json!(crate::interrupt::signal_name()),
        );
    }
    // Written whether or not the run finished: nothing is lost.
    // The error names the file.
    write_json(&out.join("summary.json"), &summary).map_err(|e| miette!("cannot write {e}"))?;
    match result {
        Ok(s) if stopped(&s) => {
            eprintln!(
                "interrupted by {} at t = {:.6e} s (of {end:.6e} s): the results so far are in {}",
                crate::interrupt::signal_name().unwrap_or("a signal"),
                s.end_time_s,
                out.display()
            );
            Ok(())
        }
        Ok(s) => {
            if !quiet {
                println!(
                    "{model_name}: structure, {} nodes, {} elements, {} steps of {:.3e} s (stable {:.3e} s) to t = {:.3e} s in {wall:.3} s wall",
                    s.nodes, s.elements, s.steps, s.time_step_s, s.stable_time_step_s, s.end_time_s
                );
                if let Some(p) = &s.static_preload {
                    println!("{p}");
                }
                for w in &s.warnings {
                    eprintln!("warning: {w}");
                }
            }
            if !no_plots {
                // The ERP band spectra and the wear maps, the plots of a structure run; a plot
                // that cannot be drawn is a note, not a failed run.
                let (_, mut notes) = super::plot::radiation_plots(out);
                notes.extend(super::plot::wear_map_plots(out).1);
                for note in notes {
                    eprintln!("warning: plots: {note}");
                }
            }
            if !quiet {
                println!("results: {}", out.display());
            }
            Ok(())
        }
        Err(e) => Err(miette!(
            help = format!("results written so far are in {}", out.display()),
            "{e}"
        )),
    }
}
