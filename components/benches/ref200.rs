//! REF-200 reference hammer, network model: wall time of 0.4 s simulated at Δt = 1 µs.
//!
//! The target is "well under a second of wall time on one core"; the printed ratio is
//! simulated time / wall time (criterion's time per iteration is the wall time of one 0.4 s run).
//! A second case skips the per-step node check (the pair's difference is within this machine's
//! noise); the `ref200 node check` group times the check itself on REF-200's nodes, with the
//! divergence limits and with finiteness only.

use criterion::{criterion_group, criterion_main, Criterion};
use percussim_core::model::Model;

const REF200: &str = include_str!("../../models/ref200.toml");

fn bench_ref200(c: &mut Criterion) {
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(REF200, "ref200.toml").expect("REF-200 parses");
    let mut group = c.benchmark_group("ref200");
    group.sample_size(10);
    // The per-step node check (NaN and the divergence limits, book:
    // model-files.md#stability-checks) is part of every step; the second case checks at the
    // end only.
    for (name, check_every) in [
        ("0.4 s at 1 µs (with analysis and recording)", 1),
        ("0.4 s at 1 µs, node check at the end only", u64::MAX),
    ] {
        group.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let mut built = model.build(&registry).expect("REF-200 builds");
                    built.simulation.check_every = check_every;
                    built
                },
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
    }
    group.finish();

    // The check itself on REF-200's nodes after a run: finiteness and the limits against
    // finiteness alone.
    let mut built = model.build(&registry).expect("REF-200 builds");
    built
        .simulation
        .run_until(0.05, &mut |_| {})
        .expect("REF-200 runs");
    let nodes = &built.simulation.network.nodes;
    let limits = percussim_core::network::NodeLimits::default();
    assert!(nodes.within(&limits));
    let mut group = c.benchmark_group("ref200 node check");
    group.bench_function("finite and within the limits", |b| {
        b.iter(|| criterion::black_box(nodes).within(criterion::black_box(&limits)))
    });
    group.bench_function("finite only", |b| {
        b.iter(|| criterion::black_box(nodes).all_finite())
    });
    group.finish();
}

criterion_group!(benches, bench_ref200);
criterion_main!(benches);
