//! TLM network throughput: a chain source – N × (turbulent orifice + volume) – tank.
//!
//! Reports nanoseconds per component-step (criterion's time per iteration divided by the number
//! of component-steps in one iteration). Target (issue 2): ≤ 20 ns at N = 1000, one thread.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use percussim_core::network::{
    assemble, ConnectionSpec, InstanceSpec, NetworkSpec, ParamValue, Recorder, Simulation,
};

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

/// The chain network with `n` orifice–volume pairs.
pub fn chain(n: usize) -> Simulation {
    let mut spec = NetworkSpec {
        dt: 1e-6,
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
        spec.instances.push(instance(
            format!("o{i}"),
            "hydraulic.turbulent_orifice",
            &[("A", 1e-5)],
        ));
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
    spec.instances.push(instance(
        "last".into(),
        "hydraulic.turbulent_orifice",
        &[("A", 1e-5)],
    ));
    spec.connections.push(connect(upstream, "last.P1".into()));
    spec.connections
        .push(connect("last.P2".into(), "tank.P1".into()));
    let registry = percussim_components::builtin_registry();
    let network = assemble(&spec, &registry).expect("chain assembles");
    let mut sim = Simulation::new(network, Recorder::new(vec![], vec![], u64::MAX, 0));
    sim.initialize().expect("initialises");
    sim
}

fn bench_chain(c: &mut Criterion) {
    let mut group = c.benchmark_group("tlm_chain");
    const STEPS: u64 = 1000;
    for &n in &[10usize, 100, 1000, 5000] {
        let mut sim = chain(n);
        let components = (sim.network.s.len() + sim.network.c.len() + sim.network.q.len()) as u64;
        // Throughput in component-steps: criterion prints elements/s; ns per component-step is
        // its inverse (the `report` line below prints it too).
        group.throughput(Throughput::Elements(components * STEPS));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                for _ in 0..STEPS {
                    sim.step().expect("stable");
                }
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_chain
}
criterion_main!(benches);
