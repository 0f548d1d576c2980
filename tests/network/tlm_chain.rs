//! The TLM throughput chain (`percussim_components::bench_models::tlm_chain`, the benchmark the
//! Hopsan comparison is made on) is the model of the reference script that wrote
//! `tlm_chain_3.toml` (N = 3, 1 ms): the same components, connections and steps, and a run of
//! each gives the same flow out of the chain, bit for bit, in its transient.

use percussim_components::bench_models::tlm_chain;
use percussim_core::model::Model;

const SCRIPT_N3: &str = include_str!("tlm_chain_3.toml");

fn run(source: &str) -> (usize, usize, Vec<f64>) {
    let model = Model::parse(source, "chain.toml").unwrap_or_else(|e| panic!("{e}"));
    let (components, connections) = (
        model.file.component.len(),
        model.file.network.connections.len(),
    );
    let mut built = model
        .build(&percussim_components::builtin_registry())
        .unwrap_or_else(|e| panic!("{e}"));
    built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap();
    let q = built
        .simulation
        .recorder
        .recording
        .column_by_name("orf3.q")
        .expect("orf3.q recorded");
    (components, connections, q)
}

#[test]
fn the_benchmark_chain_is_the_reference_scripts_model() {
    let ours = tlm_chain(3, 1e-3);
    let (a, b) = (run(SCRIPT_N3), run(&ours));
    assert_eq!(a.0, 2 * 3 + 3);
    assert_eq!((a.0, a.1), (b.0, b.1), "components, connections");
    assert!(
        a.2.last().unwrap().abs() > 0.0,
        "the flow has reached the tank"
    );
    assert_eq!(a.2.len(), b.2.len());
    for (x, y) in a.2.iter().zip(&b.2) {
        assert_eq!(x.to_bits(), y.to_bits());
    }
}
