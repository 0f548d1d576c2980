//! REF-200 reference hammer, network model: wall time of 0.4 s simulated at Δt = 1 µs.
//!
//! The target is "well under a second of wall time on one core"; the printed ratio is
//! simulated time / wall time (criterion's time per iteration is the wall time of one 0.4 s run).

use criterion::{criterion_group, criterion_main, Criterion};
use percussim_core::model::Model;

const REF200: &str = include_str!("../../models/ref200.toml");

fn bench_ref200(c: &mut Criterion) {
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(REF200, "ref200.toml").expect("REF-200 parses");
    let mut group = c.benchmark_group("ref200");
    group.sample_size(10);
    group.bench_function("0.4 s at 1 µs (with analysis and recording)", |b| {
        b.iter_batched(
            || model.build(&registry).expect("REF-200 builds"),
            |mut built| {
                built
                    .simulation
                    .run_until(built.stop_time_s, &mut |_| {})
                    .expect("REF-200 runs");
                built
            },
            criterion::BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_ref200);
criterion_main!(benches);
