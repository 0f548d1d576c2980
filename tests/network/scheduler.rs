//! The scheduler: step order, instability and failure reports that keep the results so far.

use percussim_core::model::Model;
use percussim_core::network::SimulationError;
use percussim_core::network::*;
use percussim_core::registry::{Origin, Registry};

/// A C-type test component whose wave variable turns to NaN (or which reports a failure) after
/// `t_fail`.
static BREAKER: StaticComponentInfo = StaticComponentInfo {
    type_name: "test.breaker",
    kind: ComponentKind::C,
    description: "test component",
    ports: &[PortSpec::power("P1", Domain::Hydraulic, "port")],
    params: &[
        ParamSpec::real("t_fail", "s", 1e-3, 0.0, 1.0, "failure time"),
        ParamSpec::real(
            "report",
            "-",
            0.0,
            0.0,
            1.0,
            "1: report a failure instead of a NaN",
        ),
    ],
    variables: &[],
};

struct Breaker {
    port: HydraulicPort,
    t_fail: f64,
    report: bool,
}

impl Component for Breaker {
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let n = &mut ctx.nodes[self.port];
        n.zc = 1e9;
        n.c = 1e6;
        if ctx.time > self.t_fail {
            if self.report {
                ctx.fail("pressure table exhausted");
            } else {
                ctx.nodes[self.port].c = f64::NAN;
            }
        }
    }
}

fn create(s: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Breaker {
        port: s.hydraulic("P1")?,
        t_fail: s.real("t_fail")?,
        report: s.real("report")? > 0.5,
    }))
}

fn run_breaker(report: bool) -> (SimulationError, Simulation) {
    let mut registry: Registry = percussim_components::builtin_registry();
    registry.add(&BREAKER, create, Origin::Builtin).unwrap();
    let src = format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 0.01
        [[component]]
        name = "source"
        type = "hydraulic.pressure_source"
        [[component]]
        name = "orifice"
        type = "hydraulic.turbulent_orifice"
        [[component]]
        name = "bad"
        type = "test.breaker"
        parameters = {{ t_fail = 2e-3, report = {} }}
        [network]
        connections = [["source.P1", "orifice.P1"], ["orifice.P2", "bad.P1"]]
        [record]
        variables = ["orifice.q"]
    "#,
        if report { 1 } else { 0 }
    );
    let mut built = Model::parse(src, "t.toml")
        .unwrap()
        .build(&registry)
        .unwrap();
    let err = built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .unwrap_err();
    (err, built.simulation)
}

#[test]
fn instability_names_time_and_components_and_keeps_results() {
    let (err, sim) = run_breaker(false);
    match &err {
        SimulationError::Unstable {
            time, components, ..
        } => {
            // The breaker's wave turns NaN in the first step past 2 ms (step 201), and that
            // is the step reported (it was up to 64 steps late when the check ran every 64).
            assert!((time - 2.01e-3).abs() < 1e-12, "found at {time}");
            assert!(components.contains("[orifice.P2, bad.P1]"), "{components}");
        }
        other => panic!("expected instability, got {other}"),
    }
    // Rows t = 0 … 2.00 ms: every step before the failing one.
    let rows = sim.recorder.recording.rows();
    assert_eq!(rows, 201, "rows kept");
    let q = sim.recorder.recording.column(1);
    assert!(
        q.iter().all(|v| v.is_finite()),
        "rows before the failure are finite"
    );
}

#[test]
fn component_failure_names_component_and_time() {
    let (err, sim) = run_breaker(true);
    match &err {
        SimulationError::ComponentFailed {
            time,
            component,
            message,
        } => {
            assert!((time - 2.01e-3).abs() < 1e-9, "{time}");
            assert_eq!(component, "bad");
            assert_eq!(message, "pressure table exhausted");
        }
        other => panic!("expected a component failure, got {other}"),
    }
    assert_eq!(
        sim.recorder.recording.rows(),
        201,
        "t = 0 .. 2.00 ms recorded"
    );
}

#[test]
fn step_order_is_s_then_c_then_q() {
    // The orifice (Q) sees in step n the c written by the source and volume (C) in the same step:
    // after one step the orifice flow already follows a changed source pressure.
    let registry = percussim_components::builtin_registry();
    let src = r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-5
        [[component]]
        name = "source"
        type = "hydraulic.pressure_source"
        parameters = { p = 2e5 }
        [[component]]
        name = "tank"
        type = "hydraulic.pressure_source"
        parameters = { p = 1e5 }
        [[component]]
        name = "orifice"
        type = "hydraulic.turbulent_orifice"
        [network]
        connections = [["source.P1", "orifice.P1"], ["orifice.P2", "tank.P1"]]
    "#;
    let mut model = Model::parse(src, "t.toml").unwrap();
    model.set_parameter("source.p=3e5").unwrap();
    let mut built = model.build(&registry).unwrap();
    built.simulation.step().unwrap();
    let net = &built.simulation.network;
    let q = net.read_variable(
        &net.bind_variable(net.instance("orifice").unwrap(), "q")
            .expect("orifice.q binds"),
    );
    let ks = 0.65 * 1e-5 * (2.0_f64 / 870.0).sqrt();
    let expected = ks * 2e5 / (4e10_f64 + 1e8).sqrt().sqrt();
    assert!((q / expected - 1.0).abs() < 1e-12, "{q} vs {expected}");
}

/// The end state is always recorded: with a record interval longer than the run, the recording
/// holds t = 0 and the last step (the final values were the t = 0 ones).
#[test]
fn the_last_step_is_recorded_whatever_the_record_interval() {
    let registry = percussim_components::builtin_registry();
    let src = r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 3.3e-3
        record_interval_s = 1.0
        [[component]]
        name = "source"
        type = "hydraulic.pressure_source"
        parameters = { p = 1e7 }
        [[component]]
        name = "orifice"
        type = "hydraulic.turbulent_orifice"
        [[component]]
        name = "volume"
        type = "hydraulic.volume"
        [network]
        connections = [["source.P1", "orifice.P1"], ["orifice.P2", "volume.P1"]]
        [record]
        variables = ["volume.p"]
    "#;
    let mut built = Model::parse(src.to_string(), "t.toml")
        .unwrap()
        .build(&registry)
        .unwrap();
    built
        .simulation
        .run(built.stop_time_s, &mut |_| {})
        .unwrap();
    let rec = &built.simulation.recorder.recording;
    assert_eq!(rec.rows(), 2, "t = 0 and the end");
    let time = rec.column(0);
    assert_eq!(time[0], 0.0);
    // The time is counted in decimal steps: 330 steps of 1e-5 s are 3.3e-3 s exactly (the
    // product 330·1e-5 rounds to 0.0033000000000000004).
    assert_eq!(time[1], 3.3e-3, "last row at {}", time[1]);
    let p_end = rec.column(1)[1];
    assert!(p_end > 1e6, "the volume has filled: p = {p_end} Pa");
}
