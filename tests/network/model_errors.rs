//! Bad model files give clear errors with line and column, never a panic.

use percussim_tests::build_error;

const HEAD: &str = "[simulation]\ntime_step_s = 1e-6\nstop_time_s = 1e-3\n";

fn model(body: &str) -> String {
    format!("{HEAD}{body}")
}

/// Line and column of the first occurrence of `needle` in `source` (1-based).
fn position_of(source: &str, needle: &str) -> (usize, usize) {
    let at = source.find(needle).expect("needle in source");
    let before = &source[..at];
    (
        before.matches('\n').count() + 1,
        before.rsplit('\n').next().unwrap().chars().count() + 1,
    )
}

#[test]
fn unknown_type_lists_the_known_types() {
    let src = model("[[component]]\nname = \"v\"\ntype = \"hydraulic.volumee\"\n");
    let e = build_error(&src);
    assert!(
        e.message
            .contains("unknown component type `hydraulic.volumee`"),
        "{e}"
    );
    let help = e.help.as_deref().unwrap_or("");
    assert!(
        help.contains("hydraulic.volume") && help.contains("hydraulic.turbulent_orifice"),
        "{e}"
    );
    assert_eq!((e.line, e.column), (Some(6), Some(8)), "{e}");
}

#[test]
fn unknown_port_lists_the_ports() {
    let src = model(
        "[[component]]\nname = \"s\"\ntype = \"hydraulic.pressure_source\"\n\
         [[component]]\nname = \"o\"\ntype = \"hydraulic.turbulent_orifice\"\n\
         [network]\nconnections = [[\"s.P1\", \"o.P3\"]]\n",
    );
    let e = build_error(&src);
    assert!(e.message.contains("has no port `P3`"), "{e}");
    assert!(e.help.as_deref().unwrap_or("").contains("P1, P2"), "{e}");
    let (l, c) = position_of(&src, "\"o.P3\"");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
}

#[test]
fn c_to_c_connection_is_refused() {
    let src = model(
        "[[component]]\nname = \"s\"\ntype = \"hydraulic.pressure_source\"\n\
         [[component]]\nname = \"v\"\ntype = \"hydraulic.volume\"\n\
         [network]\nconnections = [[\"s.P1\", \"v.P1\"]]\n",
    );
    let e = build_error(&src);
    assert!(e.message.contains("C–C connection"), "{e}");
    assert!(
        e.message.contains("s.P1") && e.message.contains("v.P1"),
        "{e}"
    );
    let (l, _) = position_of(&src, "\"s.P1\"");
    assert_eq!(e.line, Some(l), "{e}");
}

#[test]
fn q_to_q_connection_is_refused() {
    let src = model(
        "[[component]]\nname = \"a\"\ntype = \"hydraulic.turbulent_orifice\"\n\
         [[component]]\nname = \"b\"\ntype = \"hydraulic.turbulent_orifice\"\n\
         [network]\nconnections = [[\"a.P2\", \"b.P1\"]]\n",
    );
    let e = build_error(&src);
    assert!(e.message.contains("Q–Q connection"), "{e}");
}

#[test]
fn unconnected_required_port_is_refused() {
    let src = model(
        "[[component]]\nname = \"s\"\ntype = \"hydraulic.pressure_source\"\n\
         [[component]]\nname = \"o\"\ntype = \"hydraulic.turbulent_orifice\"\n\
         [network]\nconnections = [[\"s.P1\", \"o.P1\"]]\n",
    );
    let e = build_error(&src);
    assert!(
        e.message.contains("`o.P2`") && e.message.contains("must be connected"),
        "{e}"
    );
    let (l, c) = position_of(&src, "\"o\"");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
}

#[test]
fn domain_mismatch_is_refused() {
    let src = model(
        "[[component]]\nname = \"s\"\ntype = \"hydraulic.pressure_source\"\n\
         [[component]]\nname = \"k\"\ntype = \"signal.constant\"\n\
         [network]\nconnections = [[\"s.P1\", \"k.out\"]]\n",
    );
    let e = build_error(&src);
    assert!(
        e.message
            .contains("cannot connect hydraulic port `s.P1` to signal port `k.out`"),
        "{e}"
    );
}

#[test]
fn missing_parameter_names_it() {
    let src = model(
        "[[component]]\nname = \"t\"\ntype = \"signal.table\"\nparameters = { x = [0.0, 1.0] }\n",
    );
    let e = build_error(&src);
    assert!(e.message.contains("needs parameter `y`"), "{e}");
    let (l, c) = position_of(&src, "\"t\"");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
}

#[test]
fn unknown_parameter_lists_the_parameters() {
    let src = model("[[component]]\nname = \"o\"\ntype = \"hydraulic.turbulent_orifice\"\nparameters = { Cd = 0.6 }\n");
    let e = build_error(&src);
    assert!(e.message.contains("has no parameter `Cd`"), "{e}");
    assert!(
        e.help.as_deref().unwrap_or("").contains("A, Cq, rho, p_cr"),
        "{e}"
    );
    assert_eq!(e.line, Some(7), "{e}");
}

#[test]
fn out_of_range_value_gives_the_range() {
    let src = model("[[component]]\nname = \"o\"\ntype = \"hydraulic.turbulent_orifice\"\nparameters = { Cq = 1.5 }\n");
    let e = build_error(&src);
    assert!(
        e.message.contains("`Cq`") && e.message.contains("outside its range"),
        "{e}"
    );
    assert!(e.help.as_deref().unwrap_or("").contains("[0, 1]"), "{e}");
    let (l, c) = position_of(&src, "1.5");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
}

#[test]
fn toml_syntax_error_has_line_and_column() {
    let src = model("[[component]\nname = \"o\"\n");
    let e = build_error(&src);
    assert_eq!(e.line, Some(4), "{e}");
    assert!(e.column.is_some(), "{e}");
}

#[test]
fn unknown_field_is_refused_with_the_expected_ones() {
    let src = "[simulation]\ntime_step_s = 1e-6\nstop_time = 1e-3\n";
    let e = build_error(src);
    assert!(e.message.contains("unknown field `stop_time`"), "{e}");
    assert!(e.message.contains("stop_time_s"), "{e}");
    assert_eq!((e.line, e.column), (Some(3), Some(1)), "{e}");
}

#[test]
fn missing_simulation_section_is_named() {
    let e = build_error("[[component]]\nname = \"o\"\ntype = \"hydraulic.tank\"\n");
    assert!(e.message.contains("simulation"), "{e}");
}

#[test]
fn unknown_record_variable_lists_the_recordable_ones() {
    let src = model(
        "[[component]]\nname = \"s\"\ntype = \"hydraulic.pressure_source\"\n\
         [[component]]\nname = \"v\"\ntype = \"hydraulic.volume\"\n\
         [[component]]\nname = \"o\"\ntype = \"hydraulic.turbulent_orifice\"\n\
         [network]\nconnections = [[\"s.P1\", \"o.P1\"], [\"o.P2\", \"v.P1\"]]\n\
         [record]\nvariables = [\"o.flow\"]\n",
    );
    let e = build_error(&src);
    assert!(e.message.contains("cannot record `o.flow`"), "{e}");
    assert!(e.help.as_deref().unwrap_or("").contains("o.q"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Signal-driven parameters (`drive = { param = "comp.out" }`)
// ---------------------------------------------------------------------------------------------

/// A ramp `r`, a flow source `plug` and a volume `v` with the `[[component]]` lines `volume`.
fn driven_model(volume: &str) -> String {
    model(&format!(
        "[[component]]\nname = \"r\"\ntype = \"signal.ramp\"\n\
         parameters = {{ y_start = 1e-4, y_end = 2e-4 }}\n\
         [[component]]\nname = \"g\"\ntype = \"signal.gain\"\n\
         [[component]]\nname = \"plug\"\ntype = \"hydraulic.flow_source\"\n\
         parameters = {{ q = 0.0 }}\n\
         [[component]]\nname = \"v\"\ntype = \"hydraulic.volume\"\n{volume}\n\
         [network]\nconnections = [[\"plug.P1\", \"v.P1\"], [\"r.out\", \"g.in\"]]\n"
    ))
}

#[test]
fn driving_a_parameter_that_is_not_drivable_is_refused() {
    let src = driven_model("drive = { beta = \"r.out\" }");
    let e = build_error(&src);
    assert!(e.message.contains("`beta` of `v`"), "{e}");
    assert!(e.message.contains("cannot be driven"), "{e}");
    assert!(e.help.as_deref().unwrap_or("").contains("V"), "{e}");
    let (l, c) = position_of(&src, "beta = \"r.out\"");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
}

#[test]
fn driving_an_unknown_parameter_is_refused() {
    let src = driven_model("drive = { W = \"r.out\" }");
    let e = build_error(&src);
    assert!(e.message.contains("has no parameter `W`"), "{e}");
    let (l, c) = position_of(&src, "W = \"r.out\"");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
}

#[test]
fn driving_by_an_unknown_signal_is_refused() {
    for (signal, message) in [
        ("nope.out", "no component named `nope`"),
        ("r.output", "has no port `output`"),
        ("g.in", "is not a signal output"),
        ("plug.P1", "is not a signal output"),
        ("rout", "is not a signal output reference"),
    ] {
        let src = driven_model(&format!("drive = {{ V = \"{signal}\" }}"));
        let e = build_error(&src);
        assert!(e.message.contains(message), "{signal}: {e}");
        let (l, c) = position_of(&src, &format!("\"{signal}\" }}"));
        assert_eq!((e.line, e.column), (Some(l), Some(c)), "{signal}: {e}");
    }
}

#[test]
fn a_parameter_both_given_and_driven_is_refused() {
    let src = driven_model("parameters = { V = 1e-4 }\ndrive = { V = \"r.out\" }");
    let e = build_error(&src);
    assert!(
        e.message
            .contains("both given a value and driven by `r.out`"),
        "{e}"
    );
    let (l, c) = position_of(&src, "1e-4 }\ndrive");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
}

/// A driving signal outside the parameter's range stops the run with the component's name.
#[test]
fn a_driving_signal_outside_the_range_stops_the_run() {
    let src = model(
        "[[component]]\nname = \"r\"\ntype = \"signal.ramp\"\n\
         parameters = { y_start = 1e-4, y_end = -1e-4, t_start = 0.0, t_end = 1e-3 }\n\
         [[component]]\nname = \"plug\"\ntype = \"hydraulic.flow_source\"\n\
         parameters = { q = 0.0 }\n\
         [[component]]\nname = \"v\"\ntype = \"hydraulic.volume\"\ndrive = { V = \"r.out\" }\n\
         [network]\nconnections = [[\"plug.P1\", \"v.P1\"]]\n\
         [simulation.limits]\npressure_pa = 1e300\n",
    );
    // (The shrinking volume compresses its oil past 1e10 Pa one step before: the divergence
    // check's limit is lifted so that the range check is the one tested.)
    let mut built = percussim_tests::build(&src);
    let e = built
        .simulation
        .run_until(built.stop_time_s, &mut |_| {})
        .expect_err("V < 0 must stop the run");
    let text = e.to_string();
    assert!(
        text.contains("`v`") && text.contains("driven parameter `V`") && text.contains("range"),
        "{text}"
    );
    // It stops at the first step the ramp crosses the lower bound 1e-15 m³ (t = 0.5 ms).
    let t = built.simulation.time;
    assert!((t - 0.5e-3).abs() < 2e-6, "stopped at t = {t}");
}

#[test]
fn a_connection_of_three_ports_is_refused_where_it_stands() {
    // The third port used to be dropped without a word.
    let src = model(
        "[[component]]\nname = \"s\"\ntype = \"hydraulic.pressure_source\"\n\
         [[component]]\nname = \"o\"\ntype = \"hydraulic.turbulent_orifice\"\n\
         [[component]]\nname = \"v\"\ntype = \"hydraulic.volume\"\n\
         [network]\nconnections = [[\"s.P1\", \"o.P1\", \"v.P1\"], [\"o.P2\", \"v.P1\"]]\n",
    );
    let e = build_error(&src);
    assert!(
        e.message.contains("a connection joins two ports") && e.message.contains("has 3"),
        "{e}"
    );
    let (line, _) = position_of(&src, "connections = ");
    assert_eq!(e.line, Some(line), "{e}");
}

#[test]
fn a_time_step_longer_than_the_run_is_refused() {
    // It used to run one step past the stop time without a word.
    let src = "[simulation]\ntime_step_s = 1e-3\nstop_time_s = 1e-4\n\
               [[component]]\nname = \"v\"\ntype = \"hydraulic.volume\"\n";
    let e = build_error(src);
    assert!(e.message.contains("longer than stop_time_s"), "{e}");
    assert_eq!(e.line, Some(2), "{e}");
}

/// A sensor's read-only port on a multiport (a volume's P1) would be one more sub-port of the
/// volume, of no flow, which changes its dynamics: refused at the sensor's end, with where to
/// connect it instead. On the orifice's port that shares the volume's node it is accepted.
#[test]
fn a_read_only_port_on_a_multiport_is_refused() {
    let body = |to: &str| {
        model(&format!(
            "[[component]]\nname = \"s\"\ntype = \"hydraulic.pressure_source\"\n\
             [[component]]\nname = \"o\"\ntype = \"hydraulic.turbulent_orifice\"\n\
             [[component]]\nname = \"v\"\ntype = \"hydraulic.volume\"\n\
             [[component]]\nname = \"sensor\"\ntype = \"hydraulic.pressure_sensor\"\n\
             [network]\nconnections = [[\"s.P1\", \"o.P1\"], [\"o.P2\", \"v.P1\"], [\"sensor.P1\", \"{to}\"]]\n"
        ))
    };
    let src = body("v.P1");
    let e = build_error(&src);
    assert!(
        e.message
            .contains("read-only port `sensor.P1` cannot be connected to multiport `v.P1`"),
        "{e}"
    );
    assert!(
        e.help
            .as_deref()
            .unwrap_or("")
            .contains("`v`'s own variables"),
        "{e}"
    );
    let (l, c) = position_of(&src, "\"sensor.P1\"");
    assert_eq!((e.line, e.column), (Some(l), Some(c)), "{e}");
    let registry = percussim_components::builtin_registry();
    let m = percussim_core::model::Model::parse(body("o.P2"), "m.toml").unwrap();
    assert!(m.build(&registry).is_ok());
}
