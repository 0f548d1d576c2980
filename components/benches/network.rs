//! TLM network throughput: a chain source – N × (turbulent orifice + volume) – tank.
//!
//! Reports nanoseconds per component-step (criterion's time per iteration divided by the number
//! of component-steps in one iteration). Target (issue 2): ≤ 20 ns at N = 1000, one thread.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use percussim_core::network::Simulation;

mod common;

/// The chain network with `n` turbulent-orifice–volume pairs.
pub fn chain(n: usize) -> Simulation {
    common::chain(
        n,
        "hydraulic.turbulent_orifice",
        &percussim_components::builtin_registry(),
        false,
    )
}

fn bench_chain(c: &mut Criterion) {
    let mut group = c.benchmark_group("tlm_chain");
    const STEPS: u64 = 1000;
    for &n in &[10usize, 100, 1000, 5000] {
        let mut sim = chain(n);
        let components = sim.network.stages.iter().map(|s| s.len()).sum::<usize>() as u64;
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
