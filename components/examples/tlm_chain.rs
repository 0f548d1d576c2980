//! Writes the TLM throughput chain ([`percussim_components::bench_models::tlm_chain`]) as a model
//! file, for timing the whole `percussim run` process:
//!
//!     cargo run --release -p percussim-components --example tlm_chain -- N STOP_S OUT.toml

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: tlm_chain N STOP_S OUT.toml";
    let [n, stop, out] = args.as_slice() else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let (Ok(n), Ok(stop)) = (n.parse::<usize>(), stop.parse::<f64>()) else {
        eprintln!("{usage} (N a whole number, STOP_S a time in seconds)");
        std::process::exit(2);
    };
    if !((1..=1_000_000).contains(&n) && stop > 0.0 && stop.is_finite()) {
        eprintln!("{usage} (1 ≤ N ≤ 1000000, STOP_S > 0)");
        std::process::exit(2);
    }
    let text = percussim_components::bench_models::tlm_chain(n, stop);
    if let Err(e) = std::fs::write(out, text) {
        eprintln!("cannot write {out}: {e}");
        std::process::exit(1);
    }
    let steps = (stop / percussim_components::bench_models::TLM_CHAIN_TIME_STEP_S).round();
    println!("{out}: {} components, {steps} steps", 2 * n + 3);
}
