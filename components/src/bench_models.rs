//! Benchmark models written as model files.
//!
//! [`tlm_chain`] is the orifice–volume chain the TLM throughput is measured on, side by side with
//! Hopsan (`components/benches/tlm_chain.rs`, README "Benchmarks"):
//!
//! ```text
//! src (pressure source) – orf0 – vol0 – orf1 – … – vol{N−1} – orf{N} – tank
//! ```
//!
//! N volumes and N + 1 turbulent orifices, 2N + 3 components. It starts at rest (1 bar) with
//! 200 bar at the source, so the orifices work through a real transient, not a converged steady
//! state: p_src = 2e7 Pa; orifices A = 1e-5 m², Cq = 0.67, ρ = 870 kg/m³, p_cr = 1e-3 Pa (the
//! laminar region made negligible: the plain square-root law); volumes V = 1e-4 m³,
//! β = 1e9 Pa, α = 0.1, p0 = 1e5 Pa; tank 1e5 Pa; Δt = 1e-5 s. One variable, `orf{N}.q`, is
//! recorded once, at the end.

use std::fmt::Write;

/// Time step of the chain [s].
pub const TLM_CHAIN_TIME_STEP_S: f64 = 1e-5;

/// The chain with `n` volumes, run to `stop_s`, as a model file.
pub fn tlm_chain(n: usize, stop_s: f64) -> String {
    let mut s = String::new();
    let dt = TLM_CHAIN_TIME_STEP_S;
    let _ = writeln!(s, "[model]\nname = \"chain{n}\"\n");
    let _ = writeln!(
        s,
        "[simulation]\ntime_step_s = {dt:e}\nstop_time_s = {stop_s:e}\nrecord_interval_s = {stop_s:e}\n"
    );
    let component = |s: &mut String, name: &str, ty: &str, params: &str| {
        let _ = writeln!(
            s,
            "[[component]]\nname = \"{name}\"\ntype = \"{ty}\"\nparameters = {{ {params} }}\n"
        );
    };
    component(&mut s, "src", "hydraulic.pressure_source", "p = 2e7");
    for i in 0..=n {
        component(
            &mut s,
            &format!("orf{i}"),
            "hydraulic.turbulent_orifice",
            "A = 1e-5, Cq = 0.67, rho = 870.0, p_cr = 1e-3",
        );
        if i < n {
            component(
                &mut s,
                &format!("vol{i}"),
                "hydraulic.volume",
                "V = 1e-4, beta = 1e9, alpha = 0.1, p0 = 1e5",
            );
        }
    }
    component(&mut s, "tank", "hydraulic.tank", "p = 1e5");
    s.push_str("[network]\nconnections = [\n  [\"src.P1\", \"orf0.P1\"],\n");
    for i in 0..n {
        let _ = writeln!(s, "  [\"orf{i}.P2\", \"vol{i}.P1\"],");
        let _ = writeln!(s, "  [\"vol{i}.P1\", \"orf{}.P1\"],", i + 1);
    }
    let _ = writeln!(s, "  [\"orf{n}.P2\", \"tank.P1\"],\n]\n");
    let _ = writeln!(s, "[record]\nvariables = [\"orf{n}.q\"]");
    s
}
