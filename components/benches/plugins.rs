//! The cost of the plugin boundary: a chain source – 1000 × (orifice + volume) – tank with the
//! orifices built in (`hydraulic.turbulent_orifice`) or from a plugin (`plugin.turbulent_orifice`
//! of `plugins/tabulated-orifice`, the same law and solver), volumes built in in both. The
//! arithmetic is identical, so the time ratio is the ABI's cost: one `#[sabi_trait]` call per
//! plugin component per step, the node slices rebuilt from raw parts, a `catch_unwind`.
//!
//! Four cases: built-in orifices (batched: four at a time in one vector register, book:
//! concepts.md#batches); built-in orifices one call per instance (batching off,
//! `NetworkSpec::unbatched`: the scalar law, as the plugin computes it); plugin orifices stepped
//! in one batch (the default: the consecutive plugin instances of one type cross the boundary in
//! one call per step, then step one by one); and plugin orifices stepped one call per instance.
//! The ABI's cost is plugin against built-in one by one (the same arithmetic); plugin against
//! built-in batched is what a user pays today for writing the orifice as a plugin.
//!
//! The plugin is built first with `cargo build --release` into `target/plugin-build` (a minute
//! the first time). Target: plugin ≤ 1.3 × built-in one by one. After criterion's report, the ratios are
//! measured once more with the three networks stepped alternately and printed.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use criterion::{BenchmarkId, Criterion, Throughput};
use percussim_core::network::{ComponentKind, Simulation};

mod common;
use common::chain;

const N: usize = 1000;
const STEPS: u64 = 200;
/// Rounds of the alternating ratio measurement.
const ROUNDS: usize = 41;

/// Builds `plugins/tabulated-orifice` in release mode and returns its library.
fn build_plugin() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let target = root.join("target").join("plugin-build");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(&root)
        .args(["build", "--quiet", "--release", "-p"])
        .arg("percussim-plugin-tabulated-orifice")
        .arg("--target-dir")
        .arg(&target)
        .status()
        .expect("cannot run cargo");
    assert!(status.success(), "building the plugin failed");
    target
        .join("release")
        .join("libpercussim_plugin_tabulated_orifice.so")
}

fn step(sim: &mut Simulation, steps: u64) {
    for _ in 0..steps {
        sim.step().expect("stable");
    }
}

fn main() {
    let mut registry = percussim_components::builtin_registry();
    registry
        .load_plugin(&build_plugin())
        .unwrap_or_else(|e| panic!("{e}"));
    // (label, orifice type, plugin batching)
    let cases = [
        ("builtin", "hydraulic.turbulent_orifice", true),
        ("plugin", "plugin.turbulent_orifice", true),
        ("plugin_unbatched", "plugin.turbulent_orifice", false),
        ("builtin_one_by_one", "hydraulic.turbulent_orifice", false),
    ];
    let build = |orifice: &str, batching: bool| chain(N, orifice, &registry, !batching);

    let mut c = Criterion::default()
        .sample_size(20)
        .measurement_time(std::time::Duration::from_secs(4))
        .configure_from_args();
    let mut group = c.benchmark_group("plugin_chain_1000");
    for (label, orifice, batching) in cases {
        let mut sim = build(orifice, batching);
        let components = (sim.stage_len(ComponentKind::C) + sim.stage_len(ComponentKind::Q)) as u64;
        group.throughput(Throughput::Elements(components * STEPS));
        group.bench_with_input(BenchmarkId::new(label, N), &N, |b, _| {
            b.iter(|| step(&mut sim, STEPS))
        });
    }
    group.finish();
    c.final_summary();

    // The ratios in one run: the networks stepped alternately.
    let mut sims: Vec<Simulation> = cases
        .iter()
        .map(|(_, orifice, batching)| build(orifice, *batching))
        .collect();
    // Per round the three are stepped back to back: the median of the per-round ratios is robust
    // to load that drifts between rounds, the best-of times to load that comes and goes.
    let mut best = [f64::INFINITY; 4];
    let mut ratios: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..ROUNDS {
        let mut t_round = [0.0; 4];
        for (k, sim) in sims.iter_mut().enumerate() {
            let t = Instant::now();
            step(sim, STEPS);
            t_round[k] = t.elapsed().as_secs_f64();
            best[k] = best[k].min(t_round[k]);
        }
        ratios[0].push(t_round[1] / t_round[0]);
        ratios[1].push(t_round[2] / t_round[0]);
        ratios[2].push(t_round[1] / t_round[3]);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (m_batched, m_unbatched) = (median(&mut ratios[0]), median(&mut ratios[1]));
    let m_abi = median(&mut ratios[2]);
    let per = |k: usize| best[k] / (STEPS as f64 * (2 * N + 3) as f64) * 1e9;
    println!(
        "plugin_chain_1000: best of {ROUNDS}: built-in {:.2} ns, plugin {:.2} ns, plugin unbatched \
         {:.2} ns, built-in one by one {:.2} ns per component-step; the ABI's cost, plugin/built-in \
         one by one = {:.3} (target ≤ 1.3; median of rounds {m_abi:.3}); plugin/built-in = {:.3}, \
         unbatched/built-in = {:.3}; median of per-round ratios: {m_batched:.3} and {m_unbatched:.3}",
        per(0),
        per(1),
        per(2),
        per(3),
        best[1] / best[3],
        best[1] / best[0],
        best[2] / best[0]
    );
}
