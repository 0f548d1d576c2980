//! What the CLI's integration tests share.

/// A small network model that runs in a moment: a pressure source filling a chamber through an
/// orifice, 2 ms at 1 µs, a row every 0.1 ms.
pub const SMALL_MODEL: &str = r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 2e-3
record_interval_s = 1e-4

[[component]]
name = "supply"
type = "hydraulic.pressure_source"
parameters = { p = 100e5 }

[[component]]
name = "orifice"
type = "hydraulic.turbulent_orifice"
parameters = { A = 1e-6 }

[[component]]
name = "chamber"
type = "hydraulic.volume"
parameters = { V = 1e-4, p0 = 1e5 }

[network]
connections = [["supply.P1", "orifice.P1"], ["orifice.P2", "chamber.P1"]]

[record]
variables = ["chamber.p", "orifice.q"]
"#;

/// [`SMALL_MODEL`] made long (1000 s, a row every ms): a run to interrupt.
#[allow(dead_code)] // each test crate that includes this module uses only some of it
pub fn long_model() -> String {
    SMALL_MODEL.replace(
        "stop_time_s = 2e-3\nrecord_interval_s = 1e-4",
        "stop_time_s = 1000.0\nrecord_interval_s = 1e-3",
    )
}
