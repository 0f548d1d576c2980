//! The coupled run of a network and a `[structure]`: the [`Coupler`] hook, its results in
//! `summary.json` and in the printed summary.

use std::path::Path;

use miette::miette;
use percussim_core::cosim::remote::{LinkCounters, RemoteReport, RemoteStructure};
use percussim_core::cosim::{Coupler, CouplerReport};
use percussim_core::model::{BuiltModel, Model};
use serde_json::json;

/// Couples the built structure to the built network of a coupled model (its `[[coupling]]`s):
/// the structure's files go to `out/structure/`. Does nothing for other models.
pub fn attach(built: &mut BuiltModel, model: &Model, out: &Path) -> miette::Result<()> {
    let settings = model.file.structure.as_ref().map(|section| {
        let mut settings = section.get_ref().run_settings();
        settings.end_time_s = built.stop_time_s;
        settings
    });
    let output = settings.as_ref().map(|s| (s, out));
    if let Some(coupler) = couple(built, model, output)? {
        built.simulation.add_hook(Box::new(coupler));
    }
    Ok(())
}

/// The coupler of a built coupled model (with `output`, its files); `None` for other models.
pub fn couple(
    built: &mut BuiltModel,
    model: &Model,
    output: Option<(&percussim_core::structure::RunSettings, &Path)>,
) -> miette::Result<Option<Coupler>> {
    Coupler::of_model(built, model, output).map_err(|e| {
        miette!(
            help = "see [cosim] structure_substeps and [structure] time_step_s",
            "cannot couple the structure: {e}"
        )
    })
}

/// Connects the couplings of a built coupled model to the structure server at `address`
/// (`--remote-structure`); refuses a model without couplings.
pub fn attach_remote(
    built: &mut BuiltModel,
    model: &Model,
    model_name: &str,
    address: &percussim_core::cosim::remote::Address,
    options: &percussim_core::cosim::remote::ClientOptions,
) -> miette::Result<()> {
    match RemoteStructure::of_model(built, model, model_name, address, options) {
        Ok(Some(remote)) => {
            built.simulation.add_hook(Box::new(remote));
            Ok(())
        }
        Ok(None) => Err(miette!(
            help = "--remote-structure couples a model's [[coupling]] tables to a structure server",
            "{model_name} has no [[coupling]] tables"
        )),
        Err(e) => Err(miette!(
            help = format!(
                "start the server with `percussim serve MODEL --listen {address}`; both ends load the same model file"
            ),
            "{e}"
        )),
    }
}

/// The coupler's report after a run, if the model was coupled (in process, or by a structure
/// server that answered at the end).
pub fn report(built: &BuiltModel) -> Option<CouplerReport> {
    built
        .simulation
        .hook::<Coupler>()
        .map(Coupler::report)
        .or_else(|| remote_report(built).map(|r| r.coupler.clone()))
}

/// Network steps by which the structure's answers reach the network late, if coupled.
pub fn lag_steps(built: &BuiltModel) -> Option<u64> {
    let sim = &built.simulation;
    sim.hook::<Coupler>().map(Coupler::lag_steps).or_else(|| {
        sim.hook::<RemoteStructure>()
            .map(RemoteStructure::lag_steps)
    })
}

/// The structure server's report after a remote run.
pub fn remote_report(built: &BuiltModel) -> Option<&RemoteReport> {
    built
        .simulation
        .hook::<RemoteStructure>()
        .and_then(RemoteStructure::report)
}

/// What went over the wire, for `summary.json`.
pub fn counters_json(c: &LinkCounters, steps: u64) -> serde_json::Value {
    let per_step = |b: u64| (steps > 0).then(|| b as f64 / steps as f64);
    json!({
        "messages_sent": c.messages_sent,
        "messages_received": c.messages_received,
        "bytes_sent": c.bytes_sent,
        "bytes_received": c.bytes_received,
        "bytes_per_step": per_step(c.bytes_sent + c.bytes_received),
    })
}

/// `summary.json`'s `"remote"` of a run coupled to a structure server.
pub fn remote_entry(built: &BuiltModel) -> Option<serde_json::Value> {
    let hook = built.simulation.hook::<RemoteStructure>()?;
    let steps = hook.steps();
    Some(json!({
        "address": hook.address(),
        "mode": if hook.lag_steps() == 0 { "lock-step" } else { "pipelined" },
        "exchange_lag_steps": hook.lag_steps(),
        "steps_per_message": hook.batch_steps(),
        "network_steps": steps,
        "server_results": hook.report().map(|r| r.server_results.clone()),
        "link": counters_json(&hook.counters(), steps),
    }))
}

/// `summary.json`'s `"coupling"` (one object per audited coupling, by name), `"cosim"` and
/// `"structure"`.
pub fn summary_entries(r: &CouplerReport) -> Vec<(String, serde_json::Value)> {
    let mut couplings = serde_json::Map::new();
    for a in &r.audits {
        couplings.insert(a.name.clone(), serde_json::to_value(a).unwrap_or_default());
    }
    vec![
        ("coupling".into(), serde_json::Value::Object(couplings)),
        (
            "cosim".into(),
            json!({
                "structure_substeps": r.substeps,
                "structure_time_step_s": r.structure_time_step_s,
                "structure_stable_step_s": r.structure_stable_step_s,
                "structure_wall_time_s": r.structure_wall_s,
                "coupling_wall_time_s": r.coupling_wall_s,
                "structure_output_wall_time_s": r.output_wall_s,
            }),
        ),
        (
            "structure".into(),
            serde_json::to_value(&r.structure).unwrap_or_default(),
        ),
    ]
}

/// The coupling lines of the printed run summary.
pub fn table(r: &CouplerReport) -> String {
    let mut t = format!(
        "  structure: {} sub-steps of {:.3e} s per network step (stable {:.3e} s)\n",
        r.substeps, r.structure_time_step_s, r.structure_stable_step_s
    );
    if r.structure.as_ref().is_some_and(|s| s.half_model) {
        t += "  structure: half model (y ≥ 0, symmetry plane y = 0): the network and the couplings see the whole machine, the structure's files are the half's\n";
    }
    t += &format!(
        "  wall time: structure {:.3} s, coupling {:.3} s, structure files {:.3} s\n",
        r.structure_wall_s, r.coupling_wall_s, r.output_wall_s
    );
    for a in &r.audits {
        t += &format!(
            "  coupling {:<20} network out {:>11.4e} J  structure in {:>11.4e} J  residual {:>9.2e} ({:.3} % of {:.3e} J)\n",
            a.name,
            a.network_out_j,
            a.structure_in_j,
            a.residual_j,
            100.0 * a.residual_relative,
            a.throughput_j
        );
    }
    t
}
