//! What crosses the plugin boundary besides the step (interface v3): metadata built per
//! instance, text parameters, variables bound by name, notes and `finalize`.

use percussim_core::network::SimulationError;

use super::build::plugin;
use super::{build_with, column, registry_with};

fn fan_out_model(n: usize, extra: &str) -> String {
    format!(
        r#"
[simulation]
time_step_s = 1e-4
stop_time_s = 1e-3
[[component]]
name = "fan"
type = "plugin.fan_out"
parameters = {{ n = {n}, label = "left"{extra} }}
[[component]]
name = "g"
type = "signal.gain"
parameters = {{ k = 2.0 }}
[network]
connections = [["fan.out{n}", "g.in"]]
[record]
variables = ["fan.v1", "fan.v{n}", "fan.out{n}", "g.out"]
"#
    )
}

/// `n = 4` gives the plugin instance four outputs and four variables (its own metadata, built
/// in the plugin from the parameter), the text `label` crosses, and `out4 = 4·t`.
#[test]
fn plugin_instances_have_their_own_ports_variables_and_texts() {
    let registry = registry_with(&[&plugin("test-panicking")]);
    let mut built = build_with(&fan_out_model(4, ""), &registry);
    assert_eq!(built.notes, ["fan: label left"]);
    let meta = built.simulation.network.instance("fan").unwrap();
    assert_eq!(meta.info.port_names(), "out1, out2, out3, out4");
    assert_eq!(meta.info.variables.len(), 4);
    built.simulation.run(1e-3, &mut |_| {}).unwrap();
    let rec = &built.simulation.recorder.recording;
    let t = column(rec, "time_s");
    let (v1, v4) = (column(rec, "fan.v1"), column(rec, "fan.v4"));
    let (out4, g) = (column(rec, "fan.out4"), column(rec, "g.out"));
    for i in 1..t.len() {
        assert_eq!(v1[i], t[i]);
        assert_eq!(v4[i], 4.0 * t[i]);
        assert_eq!(out4[i], 4.0 * t[i]);
        assert_eq!(g[i], 8.0 * t[i]);
    }
    // Another instance count, another metadata: `out4` of a two-output instance is refused.
    let model = percussim_core::model::Model::parse(
        fan_out_model(4, "").replace("n = 4", "n = 2"),
        "bad.toml",
    )
    .unwrap();
    let e = model.build(&registry).err().expect("refused");
    assert!(e.message.contains("has no port `out4`"), "{e}");
}

/// A text given where the plugin expects a number is refused at assembly with its place.
#[test]
fn plugin_text_parameters_are_checked() {
    let registry = registry_with(&[&plugin("test-panicking")]);
    let src = fan_out_model(2, "").replace("label = \"left\"", "label = 3.0");
    let e = percussim_core::model::Model::parse(src.as_str(), "bad.toml")
        .unwrap()
        .build(&registry)
        .err()
        .expect("refused");
    assert!(e.message.contains("must be a text"), "{e}");
    assert!(e.line.is_some(), "{e}");
}

/// A plugin component's `finalize` runs at the end of the run; its error names the instance.
#[test]
fn plugin_finalize_runs_and_reports() {
    let registry = registry_with(&[&plugin("test-panicking")]);
    let mut built = build_with(&fan_out_model(2, ", fail_finalize = 1"), &registry);
    let err = built.simulation.run(1e-3, &mut |_| {}).unwrap_err();
    let SimulationError::Finalize {
        component, message, ..
    } = &err
    else {
        panic!("{err:?}")
    };
    assert_eq!(component, "fan");
    assert!(message.contains("left could not finish"), "{err}");
    // The run itself completed: every row is there.
    assert_eq!(built.simulation.recorder.recording.rows(), 11);
}

/// Two consecutive instances of a plugin type form one batch; their variables are bound and
/// read per member.
#[test]
fn plugin_batch_members_bind_their_own_variables() {
    let registry = registry_with(&[&plugin("test-panicking")]);
    let src = r#"
[simulation]
time_step_s = 1e-4
stop_time_s = 1e-3
[[component]]
name = "a"
type = "plugin.fan_out"
parameters = { n = 1 }
[[component]]
name = "b"
type = "plugin.fan_out"
parameters = { n = 3 }
[record]
variables = ["a.v1", "b.v3"]
"#;
    let mut built = build_with(src, &registry);
    let stage = built
        .simulation
        .network
        .stage(percussim_core::network::ComponentKind::S);
    assert_eq!(stage.steppers.len(), 1);
    assert!(stage.steppers[0].is_batch());
    built.simulation.run(1e-3, &mut |_| {}).unwrap();
    let row = built
        .simulation
        .recorder
        .recording
        .last_row()
        .unwrap()
        .to_vec();
    assert_eq!(row[1], row[0]);
    assert_eq!(row[2], 3.0 * row[0]);
}
