//! What coupling needs from the core: metadata built per instance, variables bound by name, text
//! parameters, exchange hooks after the C and Q stages, `finalize`, internal substeps.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use percussim_core::model::Model;
use percussim_core::network::*;
use percussim_core::registry::{Origin, Registry};
use percussim_tests::build_error;

fn build_with(source: &str, registry: &Registry) -> percussim_core::model::BuiltModel {
    let model = Model::parse(source, "test.toml").unwrap_or_else(|e| panic!("{e}"));
    model.build(registry).unwrap_or_else(|e| panic!("{e}"))
}

/// A parameter value the type accepts when the model gives none (defaults, else something in
/// range).
pub(super) fn sample_value(p: &ParamSpec) -> ParamValue {
    let mid = |lo: f64, hi: f64| {
        if lo <= 1.0 && 1.0 <= hi {
            1.0
        } else if lo.is_finite() && hi.is_finite() {
            0.5 * (lo + hi)
        } else {
            lo.max(0.0)
        }
    };
    match p.default {
        ParamDefault::Real(v) => ParamValue::Real(v),
        ParamDefault::RequiredReal => ParamValue::Real(mid(p.min, p.max)),
        ParamDefault::RequiredArray => {
            let (a, b) = if p.min <= 0.0 && 1.0 <= p.max {
                (0.0, 1.0)
            } else {
                (p.min, mid(p.min, p.max))
            };
            ParamValue::Array(vec![a, b])
        }
        ParamDefault::Text(t) => ParamValue::Text(t.to_string()),
        ParamDefault::RequiredText => ParamValue::Text("x".into()),
    }
}

/// One fresh node per port of `info` (a one-node port each), in `nodes`.
pub(super) fn one_node_per_port(info: &ComponentInfo, nodes: &mut NodeStore) -> Vec<PortNodes> {
    info.ports
        .iter()
        .map(|p| match p.domain {
            Domain::Hydraulic => PortNodes::Hydraulic(vec![nodes.add_hydraulic()]),
            Domain::Mechanical => PortNodes::Mechanical(vec![nodes.add_mechanical()]),
            Domain::Signal => PortNodes::Signal(Some(nodes.add_signal())),
        })
        .collect()
}

/// Every built-in type that can be created with default (or sample) parameters binds every
/// variable it declares, to distinct handles, and binds nothing it does not declare; reading
/// each is possible. A variable declared but not provided (or a list edited without the
/// component) fails here.
#[test]
fn every_declared_variable_of_every_builtin_binds() {
    let registry = percussim_components::builtin_registry();
    let mut checked = 0;
    let mut skipped = Vec::new();
    for reg in registry.iter() {
        let info = &reg.info;
        let params: Vec<ParamValue> = info.params.iter().map(sample_value).collect();
        let mut nodes = NodeStore::default();
        let ports = one_node_per_port(info, &mut nodes);
        let setup = ComponentSetup {
            name: "probe",
            info,
            params: &params,
            ports: &ports,
            dt: 1e-6,
            drives: &[],
        };
        let component = match reg.factory.create(&setup) {
            Ok(c) => c,
            Err(e) => {
                skipped.push(format!("{} ({e})", info.type_name));
                continue;
            }
        };
        let mut ids = Vec::new();
        for v in info.variables.iter() {
            let id = component.bind_variable(&v.name).unwrap_or_else(|| {
                panic!(
                    "{} declares variable `{}` but does not bind it",
                    info.type_name, v.name
                )
            });
            assert!(
                !ids.contains(&id),
                "{}: `{}` binds to a handle another variable has",
                info.type_name,
                v.name
            );
            ids.push(id);
            let _ = component.read_variable(id, &nodes.view_ref());
        }
        assert!(
            component.bind_variable("no_such_variable").is_none(),
            "{} binds an undeclared name",
            info.type_name
        );
        checked += 1;
    }
    eprintln!("checked {checked} types; skipped: {skipped:?}");
    assert!(
        checked + 2 >= registry.len(),
        "too many types could not be created with sample parameters: {skipped:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// A type whose ports depend on a parameter.

static MANIFOLD: StaticComponentInfo = StaticComponentInfo {
    type_name: "test.manifold",
    kind: ComponentKind::C,
    description: "test: a volume with n single ports P1 … Pn and pressures p1 … pn",
    ports: &[],
    params: &[
        ParamSpec::real("n", "-", 2.0, 1.0, 64.0, "number of ports"),
        ParamSpec::real("p0", "Pa", 1e5, 0.0, 1e9, "pressure"),
    ],
    variables: &[],
};

fn manifold_ports(info: &ComponentInfo, params: &[ParamValue]) -> usize {
    match params[info.param("n").unwrap().0] {
        ParamValue::Real(n) => n as usize,
        _ => 0,
    }
}

fn manifold_info(ty: &ComponentInfo, params: &[ParamValue]) -> Result<ComponentInfo, String> {
    let n = manifold_ports(ty, params);
    let mut info = ty.clone();
    info.ports = (1..=n)
        .map(|k| {
            PortSpec::owned(
                format!("P{k}"),
                Domain::Hydraulic,
                PortRole::Power,
                true,
                "port",
            )
        })
        .collect::<Vec<_>>()
        .into();
    info.variables = (1..=n)
        .map(|k| VariableSpec::owned(format!("p{k}"), "Pa", "pressure at the port"))
        .collect::<Vec<_>>()
        .into();
    Ok(info)
}

struct Manifold {
    ports: Vec<HydraulicPort>,
    p0: f64,
}

impl Component for Manifold {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        for &p in &self.ports {
            ctx.nodes[p].c = self.p0;
            ctx.nodes[p].zc = 1e9;
        }
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        for &p in &self.ports {
            ctx.nodes[p].c = self.p0;
            ctx.nodes[p].zc = 1e9;
        }
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        let k: usize = name.strip_prefix('p')?.parse().ok()?;
        (1..=self.ports.len())
            .contains(&k)
            .then_some(VariableId(k as u32 - 1))
    }
    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        nodes[self.ports[id.0 as usize]].p
    }
}

fn create_manifold(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let n = manifold_ports(setup.info, setup.params);
    Ok(Box::new(Manifold {
        ports: (1..=n)
            .map(|k| setup.hydraulic(&format!("P{k}")))
            .collect::<Result<_, _>>()?,
        p0: setup.real("p0")?,
    }))
}

fn registry_with_manifold() -> Registry {
    let mut registry = percussim_components::builtin_registry();
    let ty = BuiltinType::new(MANIFOLD.to_arc(), create_manifold, Some(manifold_info));
    registry.add_type(Arc::new(ty), Origin::Builtin).unwrap();
    registry
}

const MANIFOLD_MODEL: &str = r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 1e-4
[[component]]
name = "m"
type = "test.manifold"
parameters = { n = 3, p0 = 2e5 }
[[component]]
name = "o1"
type = "hydraulic.turbulent_orifice"
[[component]]
name = "o2"
type = "hydraulic.turbulent_orifice"
[[component]]
name = "o3"
type = "hydraulic.turbulent_orifice"
[[component]]
name = "tank"
type = "hydraulic.tank"
[network]
connections = [["m.P1", "o1.P1"], ["m.P2", "o2.P1"], ["m.P3", "o3.P1"],
               ["o1.P2", "tank.P1"], ["o2.P2", "tank.P1"], ["o3.P2", "tank.P1"]]
[record]
variables = ["m.p1", "m.p3", "o3.q"]
"#;

/// `n = 3` gives three ports P1 … P3, each connected to an orifice, and three variables; the
/// instance's metadata is its own.
#[test]
fn ports_built_per_instance_are_assembled_and_connected() {
    let registry = registry_with_manifold();
    let mut built = build_with(MANIFOLD_MODEL, &registry);
    let meta = built.simulation.network.instance("m").unwrap();
    assert_eq!(meta.info.ports.len(), 3);
    assert_eq!(meta.info.port_names(), "P1, P2, P3");
    assert!(registry.get("test.manifold").unwrap().info.ports.is_empty());
    built.simulation.run(1e-4, &mut |_| {}).unwrap();
    let row = built.simulation.recorder.recording.last_row().unwrap();
    // p = c + Zc·q with the outflow q < 0: between the tank and p0, at every port.
    assert!(row[1] > 1e5 && row[1] < 2e5, "{row:?}");
    assert_eq!(row[1], row[2], "same ports, same pressures");
    assert!(row[3] > 0.0, "flow through o3: {row:?}");
}

/// With `n = 2` the model's connection to `m.P3` names a port that instance does not have.
#[test]
fn ports_built_per_instance_refuse_a_port_beyond_n() {
    let registry = registry_with_manifold();
    let src = MANIFOLD_MODEL.replace("n = 3", "n = 2");
    let model = Model::parse(src.as_str(), "bad.toml").unwrap();
    let e = model.build(&registry).err().expect("refused");
    assert!(e.message.contains("has no port `P3`"), "{e}");
    assert!(e.help.as_deref().unwrap_or("").contains("P1, P2"), "{e}");
    assert!(e.line.is_some(), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Text parameters.

static LABELLED: StaticComponentInfo = StaticComponentInfo {
    type_name: "test.labelled",
    kind: ComponentKind::S,
    description: "test: a text parameter with and one without default",
    ports: &[PortSpec::signal_out("out", "1")],
    params: &[
        ParamSpec::required_text("part", "a part name"),
        ParamSpec::text("file", "none.csv", "a file name"),
        ParamSpec::real("gain", "-", 1.0, 0.0, 10.0, "a number"),
    ],
    variables: &[],
};

struct Labelled(String);

impl Component for Labelled {
    fn step(&mut self, _ctx: &mut StepContext<'_>) {}
    fn notes(&self) -> Vec<String> {
        vec![self.0.clone()]
    }
}

fn create_labelled(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Labelled(format!(
        "part {}, file {}",
        setup.text("part")?,
        setup.text("file")?
    ))))
}

fn labelled_model(parameters: &str) -> String {
    format!(
        "[simulation]\ntime_step_s = 1e-6\nstop_time_s = 1e-5\n\
         [[component]]\nname = \"x\"\ntype = \"test.labelled\"\nparameters = {{ {parameters} }}\n"
    )
}

fn labelled_registry() -> Registry {
    let mut registry = percussim_components::builtin_registry();
    registry
        .add(&LABELLED, create_labelled, Origin::Builtin)
        .unwrap();
    registry
}

/// A text parameter reaches the constructor; a text default applies when it is not given.
#[test]
fn text_parameters_reach_the_component() {
    let registry = labelled_registry();
    let built = build_with(&labelled_model("part = \"piston\""), &registry);
    assert_eq!(built.notes, ["x: part piston, file none.csv"]);
    let built = build_with(
        &labelled_model("part = \"liner\", file = \"gap.csv\""),
        &registry,
    );
    assert_eq!(built.notes, ["x: part liner, file gap.csv"]);
    // `--set` takes a quoted text.
    let mut model = Model::parse(labelled_model("part = \"piston\""), "t.toml").unwrap();
    model.set_parameter("x.file=\"other.csv\"").unwrap();
    let built = model.build(&registry).unwrap();
    assert_eq!(built.notes, ["x: part piston, file other.csv"]);
}

/// A number where a text is expected, a text where a number is expected, and a missing
/// required text: each error points at the place in the file.
#[test]
fn text_parameters_of_the_wrong_kind_are_located() {
    let registry = labelled_registry();
    let error = |src: &str| {
        Model::parse(src, "bad.toml")
            .and_then(|m| m.build(&registry).map(|_| ()))
            .expect_err("refused")
    };
    let src = labelled_model("part = 3.0");
    let e = error(&src);
    assert!(e.message.contains("must be a text"), "{e}");
    let line = src.lines().position(|l| l.contains("part = 3.0")).unwrap() + 1;
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e.to_string().contains(&format!("bad.toml:{line}:")), "{e}");

    let src = labelled_model("part = \"p\", gain = \"high\"");
    let e = error(&src);
    assert!(e.message.contains("must be a number, not a text"), "{e}");
    assert_eq!(e.line, Some(line), "{e}");

    let e = error(&labelled_model(""));
    assert!(e.message.contains("needs parameter `part`"), "{e}");
    assert!(e.line.is_some(), "{e}");

    // A built-in real parameter given a text.
    let e = build_error(
        "[simulation]\ntime_step_s = 1e-6\nstop_time_s = 1e-5\n[[component]]\nname = \"o\"\n\
         type = \"hydraulic.turbulent_orifice\"\nparameters = { A = \"big\" }\n",
    );
    assert!(e.message.contains("must be a number, not a text"), "{e}");
    assert_eq!(e.line, Some(7), "{e}");
}

/// The component reference shows a text parameter's default and kind.
#[test]
fn text_parameters_are_in_the_reference() {
    let md = percussim_core::reference::component_reference_markdown(&labelled_registry());
    assert!(
        md.contains("| `part` |  | required (text) | text | a part name |"),
        "{md}"
    );
    assert!(
        md.contains("| `file` |  | \"none.csv\" | text | a file name |"),
        "{md}"
    );
}

// ---------------------------------------------------------------------------------------------
// Exchange hooks and finalize.

const ORIFICE_MODEL: &str = r#"
[simulation]
time_step_s = 1e-6
stop_time_s = 5e-6
[[component]]
name = "supply"
type = "hydraulic.pressure_source"
parameters = { p = 1e7 }
[[component]]
name = "orifice"
type = "hydraulic.turbulent_orifice"
[[component]]
name = "volume"
type = "hydraulic.volume"
[network]
connections = [["supply.P1", "orifice.P1"], ["orifice.P2", "volume.P1"]]
"#;

/// What a hook saw: stage, time, and the orifice's downstream node (c, q) at that moment.
type Log = Arc<Mutex<Vec<(&'static str, f64, f64, f64)>>>;

struct Recording {
    log: Log,
    node: usize,
    fail_at_q_step: Option<usize>,
    q_calls: usize,
}

impl ExchangeHook for Recording {
    fn name(&self) -> &str {
        "recording"
    }
    fn after_c(&mut self, time: f64, nodes: &mut Nodes<'_>) -> Result<(), String> {
        let n = nodes.hydraulic[self.node];
        self.log.lock().unwrap().push(("C", time, n.c, n.q));
        Ok(())
    }
    fn after_q(&mut self, time: f64, nodes: &mut Nodes<'_>) -> Result<(), String> {
        let n = nodes.hydraulic[self.node];
        self.log.lock().unwrap().push(("Q", time, n.c, n.q));
        self.q_calls += 1;
        if Some(self.q_calls) == self.fail_at_q_step {
            return Err("partner closed the socket".into());
        }
        Ok(())
    }
    fn finalize(&mut self, time: f64, _nodes: &NodesRef<'_>) -> Result<(), String> {
        self.log.lock().unwrap().push(("finalize", time, 0.0, 0.0));
        Ok(())
    }
}

fn volume_node(sim: &Simulation) -> usize {
    match &sim.network.instance("volume").unwrap().ports[0] {
        PortNodes::Hydraulic(v) => v[0].0 as usize,
        _ => unreachable!(),
    }
}

/// The hooks run after C and after Q of every step, in that order, with the step's end time:
/// after C the node holds the new c and the old q, after Q the new q. `finalize` runs once.
#[test]
fn hooks_run_after_c_and_after_q_with_the_step_time() {
    let registry = percussim_components::builtin_registry();
    let mut built = build_with(ORIFICE_MODEL, &registry);
    let log: Log = Arc::default();
    let node = volume_node(&built.simulation);
    built.simulation.add_hook(Box::new(Recording {
        log: log.clone(),
        node,
        fail_at_q_step: None,
        q_calls: 0,
    }));
    let stats = built.simulation.run(5e-6, &mut |_| {}).unwrap();
    assert_eq!(stats.steps, 5);
    let log = log.lock().unwrap();
    assert_eq!(log.len(), 11, "{log:?}");
    for step in 0..5 {
        // Step times are counted in decimal steps: n/1e6 s.
        let t = (step + 1) as f64 / 1e6;
        let (c_entry, q_entry) = (log[2 * step], log[2 * step + 1]);
        assert_eq!((c_entry.0, c_entry.1), ("C", t), "{log:?}");
        assert_eq!((q_entry.0, q_entry.1), ("Q", t), "{log:?}");
        // The Q stage does not touch c; it writes the new q.
        assert_eq!(c_entry.2, q_entry.2);
        if step > 0 {
            assert_eq!(
                c_entry.3,
                log[2 * step - 1].3,
                "q unchanged until the Q stage"
            );
        }
    }
    assert_eq!(log[10].0, "finalize");
    assert_eq!(log[10].1, 5e-6);
    // A second finalize does nothing.
    drop(log);
    built.simulation.finalize().unwrap();
}

/// A hook error stops the run cleanly, naming the hook, the stage and the time; the Q stage is
/// not recorded for that step, and finalize still runs.
#[test]
fn a_failing_hook_stops_the_run_and_is_named() {
    let registry = percussim_components::builtin_registry();
    let mut built = build_with(ORIFICE_MODEL, &registry);
    let log: Log = Arc::default();
    let node = volume_node(&built.simulation);
    built.simulation.add_hook(Box::new(Recording {
        log: log.clone(),
        node,
        fail_at_q_step: Some(3),
        q_calls: 0,
    }));
    let err = built.simulation.run(5e-6, &mut |_| {}).unwrap_err();
    let SimulationError::Hook {
        time, hook, stage, ..
    } = &err
    else {
        panic!("{err:?}")
    };
    assert_eq!((hook.as_str(), *stage), ("recording", "after Q"));
    assert_eq!(*time, 3.0 * 1e-6);
    assert!(
        err.to_string().contains("partner closed the socket"),
        "{err}"
    );
    let log = log.lock().unwrap();
    assert_eq!(log.last().unwrap().0, "finalize");
    assert_eq!(log.iter().filter(|e| e.0 == "finalize").count(), 1);
    // Rows: the start and two full steps.
    assert_eq!(built.simulation.recorder.recording.rows(), 3);
}

static FINALIZED: AtomicUsize = AtomicUsize::new(0);

static FAILING: StaticComponentInfo = StaticComponentInfo {
    type_name: "test.failing",
    kind: ComponentKind::S,
    description: "test: reports a failure at the third step, counts finalize calls",
    ports: &[],
    params: &[],
    variables: &[],
};

struct Failing(u32);

impl Component for Failing {
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        self.0 += 1;
        if self.0 == 3 {
            ctx.fail("table exhausted");
        }
    }
    fn finalize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        assert_eq!(ctx.time, 3.0 * 1e-6);
        FINALIZED.fetch_add(1, Ordering::SeqCst);
        Ok(())
    }
}

fn create_failing(_: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Failing(0)))
}

/// A component failure stops the run; `finalize` of every component is still called, once.
#[test]
fn finalize_runs_once_after_a_failure() {
    let mut registry = percussim_components::builtin_registry();
    registry
        .add(&FAILING, create_failing, Origin::Builtin)
        .unwrap();
    let src = format!("{ORIFICE_MODEL}[[component]]\nname = \"f\"\ntype = \"test.failing\"\n");
    let mut built = build_with(&src, &registry);
    let err = built.simulation.run(5e-6, &mut |_| {}).unwrap_err();
    assert!(
        matches!(&err, SimulationError::ComponentFailed { component, .. } if component == "f"),
        "{err:?}"
    );
    assert_eq!(FINALIZED.load(Ordering::SeqCst), 1);
    built.simulation.finalize().unwrap();
    assert_eq!(FINALIZED.load(Ordering::SeqCst), 1, "finalize runs once");
}

// ---------------------------------------------------------------------------------------------
// Substeps.

fn low_pass_model(dt: f64, substeps: u32) -> String {
    format!(
        r#"
[simulation]
time_step_s = {dt:e}
stop_time_s = 5e-3
[[component]]
name = "u"
type = "signal.constant"
parameters = {{ value = 1.0 }}
[[component]]
name = "lp"
type = "signal.low_pass"
parameters = {{ f_c = 200.0 }}
substeps = {substeps}
[network]
connections = [["u.out", "lp.in"]]
[record]
variables = ["lp.out"]
"#
    )
}

fn run_low_pass(dt: f64, substeps: u32) -> Vec<f64> {
    let registry = percussim_components::builtin_registry();
    let mut built = build_with(&low_pass_model(dt, substeps), &registry);
    built
        .simulation
        .run(built.stop_time_s, &mut |_| {})
        .unwrap();
    built.simulation.recorder.recording.column(1)
}

/// A low-pass stepped 10 times per network step at Δt/10 (its input held) gives what the same
/// model gives at Δt/10 (at the common times), and is closer to the exact step response
/// 1 − exp(−t/τ) than at Δt.
#[test]
fn substeps_step_a_component_at_its_own_step() {
    let dt = 2e-4;
    let coarse = run_low_pass(dt, 1);
    let substepped = run_low_pass(dt, 10);
    let fine = run_low_pass(dt / 10.0, 1);
    assert_eq!(coarse.len(), substepped.len());
    let tau = 1.0 / (std::f64::consts::TAU * 200.0);
    let (mut err_coarse, mut err_sub) = (0.0_f64, 0.0_f64);
    for (i, (&yc, &ys)) in coarse.iter().zip(&substepped).enumerate() {
        let t = i as f64 * dt;
        let yf = fine[10 * i];
        assert!((ys - yf).abs() <= 1e-12, "t = {t}: {ys} vs {yf}");
        let exact = 1.0 - (-t / tau).exp();
        err_coarse = err_coarse.max((yc - exact).abs());
        err_sub = err_sub.max((ys - exact).abs());
    }
    eprintln!("max error: Δt {err_coarse:.3e}, Δt/10 substeps {err_sub:.3e}");
    assert!(err_sub < err_coarse / 50.0, "{err_sub} vs {err_coarse}");
}

/// `substeps = 0` is refused at its instance.
#[test]
fn zero_substeps_are_refused() {
    let e = build_error(&low_pass_model(1e-4, 0));
    assert!(e.message.contains("substeps = 0"), "{e}");
    assert!(e.line.is_some(), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Stage counters.

/// The stage counters sample steps and add up to no more than the run's wall time.
#[test]
fn stage_times_are_counted() {
    let registry = percussim_components::builtin_registry();
    let mut built = build_with(ORIFICE_MODEL, &registry);
    built.simulation.timing_every = 1;
    let stats = built.simulation.run(5e-6, &mut |_| {}).unwrap();
    assert_eq!(stats.stages.sampled_steps, 5);
    assert_eq!(stats.stages.steps, 5);
    let total: f64 = stats
        .stages
        .estimated()
        .iter()
        .map(|(_, d)| d.as_secs_f64())
        .sum();
    assert!(
        total > 0.0 && total <= stats.wall_time_s,
        "{total} vs {stats:?}"
    );
}
