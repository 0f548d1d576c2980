//! Coupling overhead: the coupler's own work per network step against the structure's steps,
//! for an elastic tube of 4 992 hexes on an oil column (`models/cosim_tube.toml`).
//!
//! Two timings in the same run: `structure k steps` is the structure alone taking the `k` steps
//! of one network step; `coupled network step` is one network step with the coupler (reading the
//! chamber, the k steps with the cavity load, the volume change, the signal). Their difference is
//! the coupling's overhead; the target is at most 5 % of the structure's time.

use criterion::{criterion_group, criterion_main, Criterion};
use percussim_core::cosim::Coupler;
use percussim_core::model::{BuiltModel, Model};

const MODEL: &str = include_str!("models/cosim_tube.toml");

fn coupled() -> BuiltModel {
    let registry = percussim_components::builtin_registry();
    let model = Model::parse(MODEL, "cosim_tube.toml").expect("parses");
    let mut built = model.build(&registry).expect("builds");
    let plan = built.coupling.take().expect("coupled");
    let structure = built.structure.take().expect("structure");
    let coupler =
        Coupler::new(structure, plan, built.simulation.network.dt, None, None).expect("couples");
    built.simulation.add_hook(Box::new(coupler));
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

criterion_group!(benches, bench_cosim);
criterion_main!(benches);
