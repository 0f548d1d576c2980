//! TLM throughput on the chain the Hopsan 2.24 figures come from
//! ([`percussim_components::bench_models::tlm_chain`]): every sample builds the chain at rest
//! and steps it through its transient (200 bar arriving at a chain at 1 bar), so the orifices
//! never see a converged state. criterion's throughput is in component-steps per second; its
//! inverse is the ns per component-step of the targets (≤ 5 ns at N = 10, ≤ 6.5 at 100,
//! ≤ 10 at 1000 and 2000; Hopsan: 11, 14, 35–38, 37–38).
//!
//! After criterion's report the chain's network alone (no recorder, no observers) is stepped
//! from rest with its orifices and volumes in batches and with one call per instance
//! (`NetworkSpec::unbatched`), alternately, round after round: the best times and the median
//! of the per-round ratios say what the batches gain on the shared machine.
//!
//!     cargo bench -p percussim-components --bench tlm_chain

use std::time::Instant;

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput};
use percussim_components::bench_models::{tlm_chain, TLM_CHAIN_TIME_STEP_S};
use percussim_core::model::Model;
use percussim_core::network::{assemble, Recorder, Simulation};

fn bench(c: &mut Criterion) {
    let registry = percussim_components::builtin_registry();
    let mut group = c.benchmark_group("tlm_chain_from_rest");
    for &(n, steps) in CASES {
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

/// Chain lengths and steps per sample: at least twice the chain's length (the front crosses
/// it), about 20–80 ms.
const CASES: &[(usize, u64)] = &[(10, 50_000), (100, 5_000), (1000, 2_000), (2000, 4_000)];

/// Rounds of the alternating measurement.
const ROUNDS: usize = 15;

/// Batched against one call per instance, stepped alternately from rest.
fn batches_against_one_by_one() {
    let registry = percussim_components::builtin_registry();
    for &(n, steps) in CASES {
        let stop = steps as f64 * TLM_CHAIN_TIME_STEP_S;
        let model = Model::parse(tlm_chain(n, stop), "chain.toml").expect("parses");
        let build = |unbatched: bool| {
            let mut spec = model.network_spec();
            spec.unbatched = unbatched;
            let network = assemble(&spec, &registry).expect("assembles");
            let mut sim = Simulation::new(network, Recorder::new(vec![], vec![], u64::MAX, 0));
            sim.initialize().expect("initialises");
            sim
        };
        let (mut best, mut ratios) = ([f64::INFINITY; 2], Vec::new());
        for _ in 0..ROUNDS {
            let mut t = [0.0; 2];
            for (k, unbatched) in [false, true].into_iter().enumerate() {
                let mut sim = build(unbatched);
                let start = Instant::now();
                sim.run_until(stop, &mut |_| {}).expect("stable");
                t[k] = start.elapsed().as_secs_f64();
                best[k] = best[k].min(t[k]);
            }
            ratios.push(t[1] / t[0]);
        }
        ratios.sort_by(f64::total_cmp);
        let ns = |k: usize| best[k] / (steps as f64 * (2 * n + 3) as f64) * 1e9;
        println!(
            "tlm_chain {n}: best of {ROUNDS}: batched {:.2} ns, one by one {:.2} ns per \
             component-step; one by one / batched {:.3} (median of rounds {:.3})",
            ns(0),
            ns(1),
            best[1] / best[0],
            ratios[ROUNDS / 2]
        );
    }
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .measurement_time(std::time::Duration::from_secs(4))
        .configure_from_args();
    bench(&mut c);
    c.final_summary();
    batches_against_one_by_one();
}
