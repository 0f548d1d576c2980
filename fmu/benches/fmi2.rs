//! FMU call overhead: REF-200 over 0.05 s (50 000 network steps) stepped directly, and through
//! the FMI 2.0 entry points at one communication point per 100 µs (500 `fmi2DoStep` calls, each
//! followed by an `fmi2GetReal` of the seven outputs), side by side in the same run. Both build
//! the model outside the timed part. The target (with FMPy as the importer, which adds
//! its own calls): at most 1.5× `percussim run`.

use std::ffi::CString;
use std::path::Path;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use percussim_fmu::fmi2::*;

const SPAN_S: f64 = 0.05;
const COMMUNICATION_STEP_S: f64 = 1e-4;

fn source() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ref200.toml"))
        .unwrap()
}

fn bench_fmi2(c: &mut Criterion) {
    let source = source();
    let dir = std::env::temp_dir().join(format!("percussim-fmi2-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("model.toml"), &source).unwrap();
    let uri = CString::new(format!("file://{}", dir.display())).unwrap();
    let guid = CString::new(percussim_fmu::guid(&source)).unwrap();
    let registry = percussim_components::builtin_registry();
    let model = percussim_core::model::Model::parse(source, "ref200.toml").unwrap();

    let mut group = c.benchmark_group("ref200_0.05s");
    group.sample_size(10);
    group.bench_function("direct steps", |b| {
        b.iter_batched(
            || model.build(&registry).unwrap(),
            |mut built| {
                let n = (SPAN_S / built.simulation.network.dt).round() as u64;
                for _ in 0..n {
                    built.simulation.step().unwrap();
                }
                built
            },
            BatchSize::PerIteration,
        )
    });
    group.bench_function("fmi2DoStep every 100 us", |b| {
        b.iter_batched(
            || {
                // SAFETY: valid strings; no callbacks.
                let c = unsafe {
                    fmi2Instantiate(
                        c"bench".as_ptr(),
                        1,
                        guid.as_ptr(),
                        uri.as_ptr(),
                        std::ptr::null(),
                        0,
                        0,
                    )
                };
                assert!(!c.is_null());
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
                assert_eq!(fmi2EnterInitializationMode(c), OK);
                assert_eq!(fmi2ExitInitializationMode(c), OK);
                c
            },
            |c| {
                let refs: [u32; 7] = [2, 3, 4, 5, 6, 7, 8];
                let mut values = [0.0; 7];
                let n = (SPAN_S / COMMUNICATION_STEP_S).round() as u64;
                for k in 0..n {
                    assert_eq!(
                        fmi2DoStep(c, k as f64 * COMMUNICATION_STEP_S, COMMUNICATION_STEP_S, 1),
                        OK
                    );
                    // SAFETY: seven references, seven values.
                    unsafe { fmi2GetReal(c, refs.as_ptr(), 7, values.as_mut_ptr()) };
                }
                // SAFETY: freed once.
                unsafe { fmi2FreeInstance(c) };
                values
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_fmi2);
criterion_main!(benches);
