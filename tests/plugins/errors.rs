//! Loading errors, name clashes and panics in plugins (library level; the CLI's exit codes and
//! files are checked in `cli/tests/plugins.rs`).

use std::path::Path;

use percussim_core::network::{
    Component, ComponentKind, ComponentSetup, SimulationError, StepContext,
};
use percussim_core::plugin::PluginError;
use percussim_core::registry::{Origin, Registry};

use super::build::{plugin, wrong_interface_plugin};
use super::{build_with, column, registry_with};

fn load_error(path: &Path) -> PluginError {
    let mut registry = percussim_components::builtin_registry();
    let before = registry.len();
    let err = registry
        .load_plugin(path)
        .expect_err("the library was accepted but should be refused");
    assert_eq!(registry.len(), before, "nothing is added on failure");
    eprintln!("{}: {err}", path.display());
    err
}

/// A plugin built against another interface version: the short message names the file and both
/// versions, and carries no layout report.
#[test]
fn wrong_interface_version_is_refused() {
    let path = wrong_interface_plugin();
    let err = load_error(&path);
    let msg = err.to_string();
    assert!(
        matches!(err, PluginError::InterfaceMismatch { .. }),
        "{err:?}"
    );
    let v = percussim_core::plugin::PLUGIN_INTERFACE_VERSION;
    assert!(
        msg.contains("libpercussim_plugin_test_wrong_interface.so"),
        "{msg}"
    );
    assert!(msg.contains(&format!("interface v{}", v + 1)), "{msg}");
    assert!(msg.contains(&format!("expects v{v}")), "{msg}");
    assert!(
        msg.contains("Rebuild the plugin against this program's percussim-core"),
        "{msg}"
    );
    assert!(msg.lines().count() <= 2 && msg.len() < 400, "short: {msg}");
    assert!(err.details().is_none());
}

/// A plugin whose interface number is this program's but whose layout is not (built against a
/// percussim-core with one more field in `FfiWearBatch`): one line that names the difference
/// and the type, and both layout hashes; the long report only in the details.
#[test]
fn wrong_layout_is_told_in_one_line_naming_the_type() {
    let path = super::build::wrong_layout_plugin();
    let err = load_error(&path);
    let PluginError::Incompatible {
        cause,
        plugin_hash,
        host_hash,
        ..
    } = &err
    else {
        panic!("{err:?}")
    };
    let msg = err.to_string();
    assert!(!msg.contains('\n'), "one line: {msg}");
    assert!(msg.len() < 700, "short: {msg}");
    assert!(
        msg.contains("libpercussim_plugin_test_wrong_layout"),
        "{msg}"
    );
    assert!(cause.contains("FfiWearBatch"), "the type is named: {cause}");
    assert!(
        cause.contains("differs: size 136 bytes here, 144 in the plugin"),
        "what differs, with both values: {cause}"
    );
    assert!(msg.starts_with(&format!(
        "`{}` does not match",
        path.canonicalize().unwrap().display()
    )));
    // Both sides say interface v4 and percussim-core 0.1.0: what differs is the layout hash.
    assert!(
        msg.contains(&format!(
            "Both say interface v{} and percussim-core {}",
            percussim_core::plugin::PLUGIN_INTERFACE_VERSION,
            env!("CARGO_PKG_VERSION")
        )),
        "{msg}"
    );
    assert_ne!(plugin_hash, host_hash);
    assert_eq!(*host_hash, percussim_core::plugin::layout_hash());
    let (p, h) = (
        percussim_core::plugin::hash_text(*plugin_hash),
        percussim_core::plugin::hash_text(*host_hash),
    );
    assert!(msg.contains(&p) && msg.contains(&h), "{msg}");
    let details = err.details().expect("the layout report");
    eprintln!("cause: {cause}\nreport: {} lines", details.lines().count());
    assert!(details.lines().count() > 20);
}

/// A library with the export line and no registrations loads, adding nothing (the CLI warns).
#[test]
fn a_plugin_without_types_loads_and_adds_nothing() {
    let mut registry = percussim_components::builtin_registry();
    let before = registry.len();
    let loaded = registry
        .load_plugin(&plugin("test-empty"))
        .expect("an empty plugin loads");
    assert!(loaded.component_types.is_empty() && loaded.law_types.is_empty());
    assert_eq!(loaded.name, "test-empty");
    assert_eq!(registry.len(), before);
}

/// A shared library that is not a plugin.
#[test]
fn non_plugin_library_is_refused() {
    let libm = [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/usr/lib/x86_64-linux-gnu/libm.so.6",
    ]
    .into_iter()
    .map(Path::new)
    .find(|p| p.is_file());
    let Some(libm) = libm else {
        eprintln!("no libm.so.6 here; skipped");
        return;
    };
    let err = load_error(libm);
    assert!(matches!(err, PluginError::NotAPlugin { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("libm.so.6") && msg.contains("is not a percussim plugin"),
        "{msg}"
    );
    assert!(
        msg.contains("no PERCUSSIM_PLUGIN_INTERFACE symbol"),
        "{msg}"
    );
}

/// A file named `x.so` that is not a library at all, and a missing file.
#[test]
fn garbage_and_missing_files_are_refused() {
    let dir = std::env::temp_dir().join(format!("percussim-plugin-garbage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let garbage = dir.join("x.so");
    std::fs::write(&garbage, b"this is not an ELF file\n").unwrap();
    let err = load_error(&garbage);
    assert!(matches!(err, PluginError::NotLoadable { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.starts_with("cannot load `") && msg.contains("x.so"),
        "{msg}"
    );
    assert!(msg.lines().count() == 1, "{msg}");

    let err = load_error(&dir.join("missing.so"));
    assert!(err.to_string().contains("missing.so"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The same plugin loaded twice: the clash names the type and both origins.
#[test]
fn same_plugin_twice_clashes() {
    let path = plugin("tabulated-orifice");
    let mut registry = registry_with(&[&path]);
    let before = registry.len();
    let err = registry.load_plugin(&path).expect_err("loaded twice");
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(matches!(err, PluginError::NameClash(_)), "{err:?}");
    assert!(msg.contains("plugin.tabulated_orifice") || msg.contains("plugin.turbulent_orifice"));
    assert_eq!(
        msg.matches("libpercussim_plugin_tabulated_orifice.so")
            .count(),
        2,
        "{msg}"
    );
    assert_eq!(registry.len(), before);
}

struct Nothing;
impl Component for Nothing {
    fn step(&mut self, _ctx: &mut StepContext<'_>) {}
}
fn nothing(_: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Nothing))
}

/// A plugin type named like a type already there (here a built-in of that name): the clash
/// names the built-in and the plugin file, and nothing of the plugin is added.
#[test]
fn plugin_type_named_like_builtin_clashes() {
    static TAKEN: percussim_core::network::StaticComponentInfo =
        percussim_core::network::StaticComponentInfo {
            type_name: "plugin.aerated_volume",
            kind: percussim_core::network::ComponentKind::C,
            description: "a built-in that took the plugin's name",
            ports: &[],
            params: &[],
            variables: &[],
        };
    let mut registry = Registry::new();
    registry.add(&TAKEN, nothing, Origin::Builtin).unwrap();
    let err = registry
        .load_plugin(&plugin("aerated-cavity"))
        .expect_err("clash");
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(msg.contains("`plugin.aerated_volume`"), "{msg}");
    assert!(msg.contains("built-in"), "{msg}");
    assert!(
        msg.contains("libpercussim_plugin_aerated_cavity.so"),
        "{msg}"
    );
    assert_eq!(registry.len(), 1);
}

/// The registry lists plugin types with their origin.
#[test]
fn plugin_types_are_listed_with_origin() {
    let path = plugin("tabulated-orifice");
    let registry = registry_with(&[&path]);
    let reg = registry
        .get("plugin.tabulated_orifice")
        .expect("registered");
    match &reg.origin {
        Origin::Plugin(file) => assert!(file.ends_with("libpercussim_plugin_tabulated_orifice.so")),
        o => panic!("origin {o}"),
    }
    assert_eq!(reg.info.params.len(), 2);
    assert_eq!(reg.info.ports[1].name, "P2");
    assert_eq!(
        registry.get("hydraulic.volume").unwrap().origin,
        Origin::Builtin
    );
}

/// A model whose plugin component panics at t = 1 ms: the run stops with
/// `ComponentFailed` naming the instance, the plugin file, the type and the panic message, at
/// 1 ms (± one step), and the recording keeps every row up to then.
#[test]
fn panic_in_plugin_step_stops_the_run() {
    let registry = registry_with(&[&plugin("test-panicking")]);
    let model = r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 5e-3
        [[component]]
        name = "bomb"
        type = "plugin.panic_at"
        parameters = { t_panic = 1e-3 }
        [[component]]
        name = "gain"
        type = "signal.gain"
        [network]
        connections = [["bomb.out", "gain.in"]]
        [record]
        variables = ["bomb.t", "gain.out"]
        "#;
    let built = build_with(model, &registry);
    let mut sim = built.simulation;
    let err = sim
        .run_until(built.stop_time_s, &mut |_| {})
        .expect_err("the panic stops the run");
    eprintln!("{err}");
    let SimulationError::ComponentFailed {
        time,
        component,
        message,
    } = &err
    else {
        panic!("{err:?}")
    };
    assert!((time - 1e-3).abs() <= 1e-5 + 1e-12, "time {time}");
    assert_eq!(component, "bomb");
    assert!(message.contains("panic in plugin"), "{message}");
    assert!(
        message.contains("libpercussim_plugin_test_panicking.so"),
        "{message}"
    );
    assert!(
        message.contains("component type plugin.panic_at"),
        "{message}"
    );
    assert!(message.contains("deliberate test panic"), "{message}");
    let t = column(&sim.recorder.recording, "time_s");
    let last = t[t.len() - 1];
    assert!(
        (1e-3 - 1.5e-5..1e-3).contains(&last),
        "rows up to the failing step: {last}"
    );
}

/// Three consecutive `plugin.panic_at` instances are stepped as one batch (one plugin call per
/// step, led by `a`); the second panics first: the error names it, not the batch's leader.
#[test]
fn panic_inside_a_batch_names_the_instance() {
    let registry = registry_with(&[&plugin("test-panicking")]);
    let model = r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 5e-3
        [[component]]
        name = "a"
        type = "plugin.panic_at"
        parameters = { t_panic = 3e-3 }
        [[component]]
        name = "b"
        type = "plugin.panic_at"
        parameters = { t_panic = 2e-3 }
        [[component]]
        name = "c"
        type = "plugin.panic_at"
        parameters = { t_panic = 4e-3 }
        [record]
        variables = ["a.t", "b.t", "c.t"]
        "#;
    let built = build_with(model, &registry);
    let mut sim = built.simulation;
    // One batch: the scheduler makes one call for the three instances.
    let stage = sim.network.stage(ComponentKind::S);
    assert_eq!(stage.len(), 3);
    assert_eq!(
        stage.steppers.len(),
        1,
        "the three instances form one batch"
    );
    assert!(
        stage.steppers[0].is_batch(),
        "the three instances form one batch"
    );
    let err = sim
        .run_until(built.stop_time_s, &mut |_| {})
        .expect_err("the panic stops the run");
    eprintln!("{err}");
    let SimulationError::ComponentFailed {
        time, component, ..
    } = &err
    else {
        panic!("{err:?}")
    };
    assert_eq!(component, "b");
    assert!((time - 2e-3).abs() <= 1e-5 + 1e-12, "time {time}");
}
