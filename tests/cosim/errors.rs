//! Bad `[[coupling]]` input: each a located error (line and column of the offending entry) or
//! a clear coupling error.

use super::common::{build, couple, parse, replace_once};

const MODEL: &str = include_str!("rigid_oscillator.toml");

/// The model with `from` replaced by `to` (which must occur once).
fn edit(from: &str, to: &str) -> String {
    replace_once(MODEL, from, to)
}

/// Builds `source`, expects an error on the line containing `marker`, whose message contains
/// `says` (a marker of several lines: its first line).
fn located_error(source: &str, marker: &str, says: &str) {
    let e = build(&parse(source)).err().expect("the model is refused");
    let at = source
        .find(marker)
        .unwrap_or_else(|| panic!("`{marker}` in the model"));
    let line = source[..at].matches('\n').count() + 1;
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e.column.is_some(), "{e}");
    assert!(
        e.message.contains(says),
        "`{}` should say `{says}`",
        e.message
    );
}

#[test]
fn unknown_names_are_located_errors() {
    located_error(
        &edit("cavity = \"above_piston\"", "cavity = \"below_piston\""),
        "cavity = \"below_piston\"",
        "unknown cavity 'below_piston'",
    );
    located_error(
        &edit("component = \"column\"", "component = \"colum\""),
        "component = \"colum\"",
        "no component named `colum`",
    );
    located_error(
        &edit("part = \"piston\"", "part = \"pistn\""),
        "part = \"pistn\"",
        "pistn.all",
    );
    located_error(
        &edit("kind = \"cavity\"", "kind = \"chamber\""),
        "kind = \"chamber\"",
        "unknown coupling kind `chamber`",
    );
    located_error(
        &edit("quantity = \"position\"", "quantity = \"height\""),
        "quantity = \"height\"",
        "unknown signal quantity `height`",
    );
}

#[test]
fn a_coupling_to_the_wrong_component_type_is_refused() {
    located_error(
        &edit(
            "component = \"x_piston\"\nquantity",
            "component = \"column\"\nquantity",
        ),
        "component = \"column\"\nquantity",
        "binds a cosim.structure_signal",
    );
}

#[test]
fn a_field_of_another_kind_is_refused() {
    located_error(
        &edit(
            "cavity = \"above_piston\"",
            "cavity = \"above_piston\"\naxis = [0.0, 0.0, 1.0]",
        ),
        "axis = [0.0, 0.0, 1.0]\n\n[[coupling]]",
        "`axis` does not apply to a cavity coupling",
    );
}

#[test]
fn a_wall_port_connected_in_the_network_is_refused() {
    located_error(
        &edit(
            "connections = [[\"plug.P1\", \"column.P1\"]]",
            "connections = [[\"plug.P1\", \"column.P1\"], [\"leak.P1\", \"column.W\"]]",
        )
        .replace(
            "[network]",
            "[[component]]\nname = \"leak\"\ntype = \"hydraulic.flow_source\"\n\n[network]",
        ),
        "component = \"column\"",
        "bound by the coupling",
    );
}

#[test]
fn a_cavity_with_no_wetted_segment_at_the_start_is_refused() {
    located_error(
        &edit("interval_m = [0.025, 0.1]", "interval_m = [0.2, 0.3]"),
        "cavity = \"above_piston\"",
        "no segment inside its interval",
    );
}

#[test]
fn a_network_step_not_a_multiple_of_the_structure_step_is_refused() {
    let source = edit(
        "[structure]\nend_time_s = 5e-3",
        "[structure]\nend_time_s = 5e-3\ntime_step_s = 3e-7",
    );
    let e = couple(&parse(&source)).err().expect("refused");
    assert!(e.contains("not a whole multiple"), "{e}");
}

#[test]
fn too_few_fixed_substeps_for_an_elastic_structure_are_refused() {
    let source = edit("rigid = true\nrigid_mass_kg = 5.0", "unscalable = true").replace(
        "[simulation]",
        "[cosim]\nstructure_substeps = 1\n\n[simulation]",
    );
    let e = couple(&parse(&source)).err().expect("refused");
    assert!(e.contains("above the structure's stable step"), "{e}");
}

#[test]
fn couplings_need_both_sides() {
    let no_structure = MODEL[..MODEL.find("[structure]").unwrap()].to_string();
    located_error(&no_structure, "kind = \"cavity\"", "needs both a network");
}

#[test]
fn a_coupling_that_goes_unstable_stops_the_run_and_keeps_the_results() {
    // β = 1e12 Pa makes the chamber's impedance, which the tube's bore nodes feel as a damper
    // Zc·A², far too stiff for the structure's explicit step: the run must stop with the time and
    // the coupling or the structure's part and element, not run on with garbage.
    // (The network's divergence check would stop it first, at 1e10 Pa: its limit is lifted so
    // that the coupling's own check is the one tested.)
    let source = include_str!("two_way_compliance.toml").replace("beta = 2e10", "beta = 1e12")
        + "\n[simulation.limits]\npressure_pa = 1e300\n";
    let mut built = couple(&parse(&source)).expect("couples");
    let stop = built.stop_time_s;
    let e = built
        .simulation
        .run(stop, &mut |_| {})
        .expect_err("the run stops");
    let text = e.to_string();
    assert!(
        text.contains("structure coupling") && text.contains("failed at t ="),
        "{text}"
    );
    assert!(
        text.contains("went unstable") || text.contains("energy blow-up"),
        "{text}"
    );
    assert!(
        built.simulation.time < stop,
        "stopped at {}",
        built.simulation.time
    );
    // What was computed is kept.
    assert!(built.simulation.recorder.recording.rows() > 1);
}
