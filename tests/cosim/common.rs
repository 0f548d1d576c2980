//! Building and running a coupled model in memory.

use percussim_core::cosim::{Coupler, CouplerReport};
use percussim_core::model::{BuiltModel, Model, ModelError};
use percussim_core::network::Simulation;

/// `source` with `from` replaced by `to`; `from` must occur exactly once (a model edited by a
/// test fails loudly when the model's line changes).
pub fn replace_once(source: &str, from: &str, to: &str) -> String {
    assert_eq!(
        source.matches(from).count(),
        1,
        "`{from}` once in the model"
    );
    source.replace(from, to)
}

/// A parsed model (`path` names it in messages).
pub fn parse(source: &str) -> Model {
    Model::parse(source, "coupled.toml").expect("model parses")
}

/// Builds a coupled model and attaches its coupler (no structure files).
pub fn build(model: &Model) -> Result<BuiltModel, ModelError> {
    let registry = percussim_components::builtin_registry();
    model.build(&registry)
}

/// Builds and couples; the coupler's error as text.
pub fn couple(model: &Model) -> Result<BuiltModel, String> {
    let mut built = build(model).map_err(|e| e.to_string())?;
    let coupler = Coupler::of_model(&mut built, model, None)?.expect("a coupled model");
    built.simulation.add_hook(Box::new(coupler));
    Ok(built)
}

/// Runs a coupled model to its stop time; returns the simulation and the coupler's report.
pub fn run(source: &str) -> (BuiltModel, CouplerReport) {
    let model = parse(source);
    let mut built = couple(&model).expect("model couples");
    let stop = built.stop_time_s;
    built
        .simulation
        .run(stop, &mut |_| {})
        .expect("coupled run completes");
    let report = built.simulation.hook::<Coupler>().unwrap().report();
    (built, report)
}

/// The recorded column `name` (`time_s` for the time).
pub fn column(sim: &Simulation, name: &str) -> Vec<f64> {
    sim.recorder
        .recording
        .column_by_name(name)
        .unwrap_or_else(|| panic!("{name} is not recorded"))
}

/// Least-squares slope of `y` over `x`.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Times at which `x` crosses its level `level` upwards (linear interpolation).
pub fn upward_crossings(t: &[f64], x: &[f64], level: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..x.len() {
        let (a, b) = (x[i - 1] - level, x[i] - level);
        if a < 0.0 && b >= 0.0 {
            out.push(t[i - 1] + (t[i] - t[i - 1]) * (-a) / (b - a));
        }
    }
    out
}
