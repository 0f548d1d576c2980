//! `percussim check MODEL`.

use std::path::Path;

use crate::diagnostics::model_report;

/// Parses, validates and assembles a model; prints what it holds.
pub fn check(path: &Path, set: &[String]) -> miette::Result<()> {
    let mut model = super::load_model(Some(path))?;
    for s in set {
        model.set_parameter(s).map_err(model_report)?;
    }
    let registry = crate::plugins::registry(Some(&model))?;
    let mut built = model.build(&registry).map_err(model_report)?;
    model
        .restart_times(super::restart::stop_time_of(&model))
        .map_err(model_report)?;
    let n = built.coupling.as_ref().map_or(0, |p| p.couplings.len());
    if let Some(coupler) = super::cosim::couple(&mut built, &model, None)? {
        let s = coupler.structure();
        println!(
            "{}: ok — coupled: {} network components, Δt = {:e} s, stop time {} s; structure of {} elements, {} sub-steps of {:e} s (stable {:.4e} s); {n} couplings",
            path.display(),
            built.simulation.network.instances.len(),
            built.simulation.network.dt,
            built.stop_time_s,
            s.element_count(),
            coupler.substeps(),
            s.time_step_s(),
            s.stable_time_step_s(),
        );
        return Ok(());
    }
    if let Some(structure) = &built.structure {
        println!(
            "{}: ok — structure, Δt = {:.4e} s, end time {} s",
            path.display(),
            structure.time_step_s(),
            model
                .file
                .structure
                .as_ref()
                .map(|s| s.get_ref().end_time_s)
                .unwrap_or(0.0)
        );
        return Ok(());
    }
    let net = &built.simulation.network;
    println!(
        "{}: ok — {} components ({} S, {} C, {} Q), {} hydraulic / {} mechanical / {} signal nodes, \
         Δt = {:e} s, stop time {} s, {} recorded variables",
        path.display(),
        net.instances.len(),
        net.stages[0].len(),
        net.stages[1].len(),
        net.stages[2].len(),
        net.nodes.hydraulic.len(),
        net.nodes.mechanical.len(),
        net.nodes.signal.len(),
        net.dt,
        built.stop_time_s,
        built.simulation.recorder.probes.len()
    );
    for note in &built.notes {
        match note.starts_with("warning: ") {
            true => println!("{note}"),
            false => println!("note: {note}"),
        }
    }
    Ok(())
}
