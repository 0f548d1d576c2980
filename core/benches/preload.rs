//! The static preload's cost against the explicit step it saves: a steel block of 20 × 20 × 20
//! hexes (9 261 nodes, 26 460 free dofs) clamped at one end under an end pressure, its linear
//! static solve (assembly, sparse Cholesky, installing the state) against one explicit step of
//! the same model — the ratio is how many steps of dynamic relaxation the solve costs. (The
//! default viscous hourglass form: the step costs the same with either form.)
//!
//! `cargo bench -p percussim-core --bench preload`

use criterion::{criterion_group, criterion_main, Criterion};
use percussim_core::structure::{
    mesher, ConstraintSpec, IntegrationParameters, LoadSpec, Material, PartOptions, Structure,
    StructureBuilder, TimeFunction, DOF_XYZ,
};

const N: usize = 20;

fn clamped_block() -> Structure {
    let mesh = mesher::block([0.02, 0.02, 0.02], [N, N, N]).unwrap();
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(Material::new("steel", 2.1e11, 0.3, 7850.0))
        .unwrap();
    b.add_part("block", "steel", mesh, PartOptions::default())
        .unwrap();
    b.add_constraint(ConstraintSpec::Fixed {
        node_set: "block.zmin".into(),
        dofs: DOF_XYZ,
    });
    b.add_load(LoadSpec::Pressure {
        segment_set: "block.zmax".into(),
        pressure_pa: TimeFunction::Constant(1e8),
    });
    b.build().unwrap()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("preload");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(10));
    let mut stepping = clamped_block();
    g.bench_function("explicit_step", |b| b.iter(|| stepping.step().unwrap()));
    g.bench_function("static_solve", |b| {
        b.iter_batched(
            clamped_block,
            |mut s| s.apply_static_preload().unwrap(),
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
