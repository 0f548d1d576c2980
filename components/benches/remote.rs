//! The structure on another process's end of a socket (book: remote.md#cost): the rigid
//! co-simulated REF-200 (`models/ref200-rigid.toml`) over its first 0.02 s (20 000 network
//! steps), side by side in the same run —
//!
//! - `in process`: the [`Coupler`] in the network's process (the baseline);
//! - `in process, lag 16`: the same with `[cosim] exchange_lag_steps = 16`;
//! - `tcp lock-step`, `unix lock-step`: a structure server on loopback TCP or a Unix socket, one
//!   round trip per network step;
//! - `tcp pipelined, lag 16`, `unix pipelined, lag 16`: the same with a lag of 16 steps, 8 steps
//!   per message (bit for bit the `in process, lag 16` numbers).
//!
//! The server runs on a thread of the bench's process, with its own core on a 2-core machine as
//! a `percussim serve` would. The target: pipelined TCP at most 1.5× `in process`.
//! Each sample prints nothing; the link's messages and bytes per step are printed once.

use std::sync::Arc;
use std::thread;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use percussim_core::cosim::remote::{
    serve_connection, Address, ClientOptions, RemoteStructure, Server, ServerOptions,
};
use percussim_core::cosim::{Coupler, StructureSide};
use percussim_core::model::{BuiltModel, Model};
use percussim_core::registry::Registry;

const REF200_RIGID: &str = include_str!("../../models/ref200-rigid.toml");
/// Simulated time of one sample [s].
const SPAN_S: &str = "0.02";

fn model(lag: u32) -> Model {
    let mut m = Model::parse(REF200_RIGID, "ref200-rigid.toml").expect("parses");
    m.set_parameter(&format!("simulation.stop_time_s={SPAN_S}"))
        .expect("stop time");
    m.set_parameter(&format!("cosim.exchange_lag_steps={lag}"))
        .expect("lag");
    m
}

/// The structure side a server builds for a client (no files).
fn side(model: &Model, registry: &Registry) -> Result<StructureSide, String> {
    let mut built = model.build(registry).map_err(|e| e.to_string())?;
    let plan = built.coupling.take().ok_or("no couplings")?;
    let structure = built.structure.take().ok_or("no structure")?;
    StructureSide::new(
        structure,
        plan,
        built.simulation.network.dt,
        model.structure_time_step_s(),
        None,
    )
}

/// A server for one run on its own thread; where to reach it.
fn serve_once(listen: &str, model: Arc<Model>) -> (Address, thread::JoinHandle<()>) {
    let server = Server::bind(
        &Address::parse(listen).expect("address"),
        ServerOptions::default(),
    )
    .expect("binds");
    let address = server.address();
    let handle = thread::spawn(move || {
        let registry = percussim_components::builtin_registry();
        server
            .run(Some(1), |conn| {
                let run = serve_connection(conn, server.options(), "bench", "", |_| {
                    side(&model, &registry)
                });
                assert!(run.error.is_none(), "{:?}", run.error);
            })
            .expect("serves");
    });
    (address, handle)
}

/// A built model coupled to a fresh server at `listen`, and the server's thread.
fn remote(listen: &str, lag: u32) -> (BuiltModel, thread::JoinHandle<()>) {
    let m = Arc::new(model(lag));
    let (address, server) = serve_once(listen, m.clone());
    let registry = percussim_components::builtin_registry();
    let mut built = m.build(&registry).expect("builds");
    let client =
        RemoteStructure::of_model(&mut built, &m, "bench", &address, &ClientOptions::default())
            .expect("connects")
            .expect("a coupled model");
    built.simulation.add_hook(Box::new(client));
    (built, server)
}

fn in_process(lag: u32) -> BuiltModel {
    let m = model(lag);
    let registry = percussim_components::builtin_registry();
    let mut built = m.build(&registry).expect("builds");
    let coupler = Coupler::of_model(&mut built, &m, None)
        .expect("couples")
        .expect("a coupled model");
    built.simulation.add_hook(Box::new(coupler));
    built
}

fn run(mut built: BuiltModel) -> BuiltModel {
    let stop = built.stop_time_s;
    built.simulation.run(stop, &mut |_| {}).expect("runs");
    built
}

fn bench_remote(c: &mut Criterion) {
    let sock = std::env::temp_dir().join(format!("percussim-bench-{}.sock", std::process::id()));
    let unix = format!("unix:{}", sock.display());
    let links = [
        ("tcp lock-step", "tcp://127.0.0.1:0", 0),
        ("unix lock-step", unix.as_str(), 0),
        ("tcp pipelined, lag 16", "tcp://127.0.0.1:0", 16),
        ("unix pipelined, lag 16", unix.as_str(), 16),
    ];
    // The link's counters, once.
    for (name, listen, lag) in links {
        let (built, server) = remote(listen, lag);
        let built = run(built);
        server.join().expect("server");
        let hook = built.simulation.hook::<RemoteStructure>().unwrap();
        let (c, steps) = (hook.counters(), hook.steps());
        eprintln!(
            "{name}: {} steps, {} messages each way, {:.1} bytes per step",
            steps,
            c.messages_sent,
            (c.bytes_sent + c.bytes_received) as f64 / steps as f64
        );
    }
    let mut group = c.benchmark_group("remote_ref200_rigid_0.02s");
    group.sample_size(10);
    for lag in [0, 16] {
        let name = if lag == 0 {
            "in process".to_string()
        } else {
            format!("in process, lag {lag}")
        };
        group.bench_function(name, |b| {
            b.iter_batched(|| in_process(lag), run, BatchSize::LargeInput)
        });
    }
    for (name, listen, lag) in links {
        group.bench_function(name, |b| {
            b.iter_batched(
                || remote(listen, lag),
                |(built, server)| {
                    let built = run(built);
                    server.join().expect("server");
                    built
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench_remote);
criterion_main!(benches);
