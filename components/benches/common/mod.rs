//! The benchmark network shared by the benches: a chain source – N × (orifice + volume) – tank.

use percussim_core::network::{
    assemble, ConnectionSpec, InstanceSpec, NetworkSpec, ParamValue, Recorder, Simulation,
};
use percussim_core::registry::Registry;

fn instance(name: String, type_name: &str, params: &[(&str, f64)]) -> InstanceSpec {
    InstanceSpec {
        name,
        name_span: None,
        type_name: type_name.into(),
        type_span: None,
        params: params
            .iter()
            .map(|(k, v)| (k.to_string(), ParamValue::Real(*v), None))
            .collect(),
        substeps: 1,
    }
}

fn connect(a: String, b: String) -> ConnectionSpec {
    ConnectionSpec {
        a,
        a_span: None,
        b,
        b_span: None,
    }
}

/// The chain with `n` orifice–volume pairs, orifices of type `orifice`; plugin orifices are
/// stepped one call per instance when `unbatched`, else in one batch.
pub fn chain(n: usize, orifice: &str, registry: &Registry, unbatched: bool) -> Simulation {
    let mut spec = NetworkSpec {
        dt: 1e-6,
        unbatched,
        ..Default::default()
    };
    spec.instances.push(instance(
        "source".into(),
        "hydraulic.pressure_source",
        &[("p", 150e5)],
    ));
    spec.instances.push(instance(
        "tank".into(),
        "hydraulic.pressure_source",
        &[("p", 3e5)],
    ));
    let mut upstream = "source.P1".to_string();
    for i in 0..n {
        spec.instances
            .push(instance(format!("o{i}"), orifice, &[("A", 1e-5)]));
        spec.instances.push(instance(
            format!("v{i}"),
            "hydraulic.volume",
            &[("V", 1e-5), ("p0", 3e5)],
        ));
        spec.connections.push(connect(upstream, format!("o{i}.P1")));
        spec.connections
            .push(connect(format!("o{i}.P2"), format!("v{i}.P1")));
        upstream = format!("v{i}.P1");
    }
    spec.instances
        .push(instance("last".into(), orifice, &[("A", 1e-5)]));
    spec.connections.push(connect(upstream, "last.P1".into()));
    spec.connections
        .push(connect("last.P2".into(), "tank.P1".into()));
    let network = assemble(&spec, registry).expect("chain assembles");
    let mut sim = Simulation::new(network, Recorder::new(vec![], vec![], u64::MAX, 0));
    sim.initialize().expect("initialises");
    sim
}
