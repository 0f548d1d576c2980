//! Coupling overhead: the coupler's own work per network step against the structure's steps,
//! for an elastic tube of 4 992 hexes on an oil column (`models/cosim_tube.toml`).
//!
//! Two timings in the same run: `structure k steps` is the structure alone taking the `k` steps
//! of one network step; `coupled network step` is one network step with the coupler (reading the
//! chamber, the k steps with the cavity load, the volume change, the signal). Their difference is
//! the coupling's overhead; the target is at most 5 % of the structure's time.
//!
//! `ref200_cosim`: the rigid co-simulated REF-200 (`models/ref200-rigid.toml`) against the
//! network-only REF-200 (`models/ref200.toml`), side by side in the same run, each over the first
//! 0.05 s (the target: at most 2× the network-only wall time).

use criterion::{criterion_group, criterion_main, Criterion};
use percussim_core::cosim::Coupler;
use percussim_core::model::{BuiltModel, Model};

const MODEL: &str = include_str!("models/cosim_tube.toml");

fn coupled() -> BuiltModel {
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(MODEL, "cosim_tube.toml").expect("parses");
    let mut built = model.build(&registry).expect("builds");
    with_coupler(&mut built, &model);
    built
}

/// Adds the model's coupler to a built coupled model.
fn with_coupler(built: &mut BuiltModel, model: &Model) {
    let coupler = Coupler::of_model(built, model, None)
        .expect("couples")
        .expect("a coupled model");
    built.simulation.add_hook(Box::new(coupler));
}

/// Runs a built model over the first `REF200_SPAN_S`.
fn run_span(mut built: BuiltModel) -> BuiltModel {
    built
        .simulation
        .run_until(REF200_SPAN_S, &mut |_| {})
        .expect("runs");
    built
}

fn bench_cosim(c: &mut Criterion) {
    let mut group = c.benchmark_group("cosim");
    group.sample_size(20);

    let mut built = coupled();
    let k = built.simulation.hook::<Coupler>().unwrap().substeps();
    eprintln!("cosim: {k} structure steps per network step");
    group.bench_function("coupled network step", |b| {
        b.iter(|| built.simulation.step().expect("step"))
    });

    // The same structure, alone.
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(MODEL, "cosim_tube.toml").expect("parses");
    let mut structure = model.build(&registry).expect("builds").structure.unwrap();
    let dt = built.simulation.network.dt / k as f64;
    structure.set_time_step_s(dt).expect("stable");
    group.bench_function("structure k steps", |b| {
        b.iter(|| {
            for _ in 0..k {
                structure.step().expect("step");
            }
        })
    });
    group.finish();
}

const REF200: &str = include_str!("../../models/ref200.toml");
const REF200_RIGID: &str = include_str!("../../models/ref200-rigid.toml");
/// Simulated time of one `ref200_cosim` sample [s].
const REF200_SPAN_S: f64 = 0.05;

fn bench_ref200_cosim(c: &mut Criterion) {
    let registry = percussim_components::builtin_registry();
    let network = Model::parse(REF200, "ref200.toml").expect("parses");
    let rigid = Model::parse(REF200_RIGID, "ref200-rigid.toml").expect("parses");
    let mut group = c.benchmark_group("ref200_cosim");
    group.sample_size(10);
    group.bench_function("network only, 0.05 s", |b| {
        b.iter_batched(
            || network.build(&registry).expect("builds"),
            run_span,
            criterion::BatchSize::LargeInput,
        )
    });
    group.bench_function("rigid FE piston and spool, 0.05 s", |b| {
        b.iter_batched(
            || {
                let mut built = rigid.build(&registry).expect("builds");
                with_coupler(&mut built, &rigid);
                built
            },
            run_span,
            criterion::BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_cosim, bench_ref200_cosim);
criterion_main!(benches);
