//! TLM throughput on the chain the Hopsan 2.24 figures come from
//! ([`percussim_components::bench_models::tlm_chain`]): every sample builds the chain at rest
//! and steps it through its transient (200 bar arriving at a chain at 1 bar), so the orifices
//! never see a converged state. criterion's throughput is in component-steps per second; its
//! inverse is the ns per component-step of the targets (≤ 5 ns at N = 10, ≤ 6.5 at 100,
//! ≤ 10 at 1000 and 2000; Hopsan: 11, 14, 35–38, 37–38).
//!
//!     cargo bench -p percussim-components --bench tlm_chain

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use percussim_components::bench_models::{tlm_chain, TLM_CHAIN_TIME_STEP_S};
use percussim_core::model::Model;

fn bench(c: &mut Criterion) {
    let registry = percussim_components::builtin_registry();
    let mut group = c.benchmark_group("tlm_chain_from_rest");
    // Steps per sample: at least twice the chain's length (the front crosses it), about 20–80 ms.
    for &(n, steps) in &[
        (10usize, 50_000u64),
        (100, 5_000),
        (1000, 2_000),
        (2000, 4_000),
    ] {
        let stop = steps as f64 * TLM_CHAIN_TIME_STEP_S;
        let model = Model::parse(tlm_chain(n, stop), "chain.toml").expect("parses");
        let components = (2 * n + 3) as u64;
        group.throughput(Throughput::Elements(components * steps));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || model.build(&registry).expect("builds"),
                |mut built| {
                    built
                        .simulation
                        .run_until(stop, &mut |_| {})
                        .expect("stable");
                    built
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
