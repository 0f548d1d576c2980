//! `fmi.cosim` (S): an FMI 2.0 or 3.0 co-simulation FMU as a signal component (book:
//! fmi.md#importing-fmus).
//!
//! Its ports come from the FMU's description: one signal input per real input of the FMU, one
//! signal output per real output, named as the variables with every character that is not a
//! letter, a digit or `_` turned into `_` (`gain.out` → `gain_out`). Every `every`-th network
//! step it sets the inputs from their nodes (an unconnected input keeps its start value) and
//! steps the FMU over `every` network steps, `fmi2DoStep(t, every·Δt)` with the inputs held; its
//! outputs hold between the calls. `start` sets the FMU's parameters and inputs before
//! initialisation, `"name = value, name = value"`.
//!
//! `fmi.cosim_tlm` (Q) is the same for an FMU with TLM ports, as percussim's `[fmu] tlm` exports
//! them: inputs `X.c`, `X.Zc` and outputs `X.p`, `X.q` (hydraulic) or `X.f`, `X.v` and
//! optionally `X.x` (mechanical) make a power port `X` of that domain. The FMU is the Q-type
//! side of the node: each call it takes the node's wave variable and impedance, which the C-type
//! component on the other side wrote this step, and writes back the effort and the flow out of
//! the FMU (book: fmi.md#importing-fmus). Its other real inputs and outputs are signal ports.
//!
//! An FMU's failure stops the run at that step with the FMU's message; the results so far stay.

use std::sync::Arc;

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::{Origin, Registry};

use super::{FmuInstance, ImportedFmu};

/// The component types' names.
pub const TYPE_NAME: &str = "fmi.cosim";
pub const TLM_TYPE_NAME: &str = "fmi.cosim_tlm";

/// The parameters of both types.
const PARAMS: &[ParamSpec] = &[
    ParamSpec::text(
        "file",
        "",
        "the FMU (.fmu), relative to the model file's directory",
    ),
    ParamSpec::real(
        "every",
        "",
        1.0,
        1.0,
        1e9,
        "network steps per FMU step (a whole number)",
    ),
    ParamSpec::text(
        "start",
        "",
        "FMU parameters and inputs set before initialisation: \"name = value, ...\"",
    ),
];

/// Metadata of the type (its instances add the FMU's ports).
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: TYPE_NAME,
    kind: ComponentKind::S,
    description:
        "An FMI 2.0 or 3.0 co-simulation FMU: a signal input per real input, a signal output \
                  per real output (named as the variables, `.` → `_`), stepped every `every`-th \
                  network step over every·Δt with the inputs held (book: fmi.md#importing-fmus).",
    ports: &[],
    params: PARAMS,
    variables: &[],
};

/// Metadata of the TLM type.
pub static TLM_INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: TLM_TYPE_NAME,
    kind: ComponentKind::Q,
    description: "An FMI 2.0 or 3.0 co-simulation FMU with TLM ports (inputs X.c, X.Zc; outputs \
                  X.p, X.q or X.f, X.v[, X.x]) as a Q-type component: a power port X per TLM \
                  port, signal ports for its other real variables (book: fmi.md#importing-fmus).",
    ports: &[],
    params: PARAMS,
    variables: &[],
};

/// The program's registry: the built-in components, `fmi.cosim` and `fmi.cosim_tlm`.
pub fn builtin_registry_with_import() -> Registry {
    let mut registry = percussim_components::builtin_registry();
    register(&mut registry);
    registry
}

/// Adds `fmi.cosim` and `fmi.cosim_tlm` to `registry` (the CLI's registry has them; an FMU's own
/// does not).
pub fn register(registry: &mut Registry) {
    let types = [
        BuiltinType::new(INFO.to_arc(), create, Some(instance_info)),
        BuiltinType::new(TLM_INFO.to_arc(), create_tlm, Some(instance_info_tlm)),
    ];
    for ty in types {
        // A registry holds a name once; a second call finds it taken and changes nothing.
        let _ = registry.add_type(Arc::new(ty), Origin::Builtin);
    }
}

/// A port name for an FMU variable name.
fn port_name(variable: &str) -> String {
    variable
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A real variable: FMI 2.0's `Real`, FMI 3.0's `Float64`.
fn is_real(v: &crate::info::VariableInfo) -> bool {
    v.type_name == "Real" || v.type_name == "Float64"
}

/// A TLM port of an FMU: its name and domain, and the value references of its variables.
struct TlmVariables {
    name: String,
    domain: Domain,
    c: u32,
    zc: u32,
    effort: u32,
    flow: u32,
    /// Mechanical: the position.
    x: Option<u32>,
}

/// The FMU's TLM ports (when asked for) and its other real inputs and outputs, by name and
/// value reference.
struct Interface {
    tlm: Vec<TlmVariables>,
    inputs: Vec<(String, u32)>,
    outputs: Vec<(String, u32)>,
}

/// Reads the interface from an FMU's description; with `tlm`, groups of `X.c`, `X.Zc` inputs
/// and `X.p`, `X.q` (or `X.f`, `X.v`, `X.x`) outputs become TLM ports.
fn interface(info: &crate::info::FmuInfo, tlm: bool) -> Interface {
    let of = |causality: &str| -> Vec<(String, u32)> {
        info.variables
            .iter()
            .filter(|v| v.causality == causality && is_real(v))
            .map(|v| (v.name.clone(), v.value_reference))
            .collect()
    };
    let (mut inputs, mut outputs) = (of("input"), of("output"));
    let mut ports = Vec::new();
    if tlm {
        let find = |list: &[(String, u32)], name: String| {
            list.iter().find(|(n, _)| *n == name).map(|(_, vr)| *vr)
        };
        let bases: Vec<String> = inputs
            .iter()
            .filter_map(|(n, _)| n.strip_suffix(".c").map(str::to_string))
            .collect();
        for base in bases {
            let (Some(c), Some(zc)) = (
                find(&inputs, format!("{base}.c")),
                find(&inputs, format!("{base}.Zc")),
            ) else {
                continue;
            };
            let out = |field: &str| find(&outputs, format!("{base}.{field}"));
            let (domain, effort, flow, x) = match (out("p"), out("q"), out("f"), out("v")) {
                (Some(p), Some(q), _, _) => (Domain::Hydraulic, p, q, None),
                (_, _, Some(f), Some(v)) => (Domain::Mechanical, f, v, out("x")),
                _ => continue,
            };
            let mine = [c, zc, effort, flow]
                .into_iter()
                .chain(x)
                .collect::<Vec<_>>();
            inputs.retain(|(_, vr)| !mine.contains(vr));
            outputs.retain(|(_, vr)| !mine.contains(vr));
            ports.push(TlmVariables {
                name: base,
                domain,
                c,
                zc,
                effort,
                flow,
                x,
            });
        }
    }
    Interface {
        tlm: ports,
        inputs,
        outputs,
    }
}

fn text_param(params: &[ParamValue], index: usize) -> &str {
    match params.get(index) {
        Some(ParamValue::Text(t)) => t,
        _ => "",
    }
}

/// The FMU's path, checked: `file` must be given.
fn file_of(params: &[ParamValue]) -> Result<std::path::PathBuf, String> {
    let file = text_param(params, 0);
    if file.is_empty() {
        return Err("`file` names no FMU: give the .fmu file".into());
    }
    Ok(std::path::PathBuf::from(file))
}

/// The instance's metadata: the type's, with a port per FMU input and output.
fn instance_info(
    type_info: &ComponentInfo,
    params: &[ParamValue],
) -> Result<ComponentInfo, String> {
    ports_info(type_info, params, false)
}

/// The TLM type's instance metadata: a power port per TLM port, then signal ports.
fn instance_info_tlm(
    type_info: &ComponentInfo,
    params: &[ParamValue],
) -> Result<ComponentInfo, String> {
    ports_info(type_info, params, true)
}

fn ports_info(
    type_info: &ComponentInfo,
    params: &[ParamValue],
    tlm: bool,
) -> Result<ComponentInfo, String> {
    let file = file_of(params)?;
    let info = crate::info::read(&file)?;
    let Interface {
        tlm: tlm_ports,
        inputs,
        outputs,
    } = interface(&info, tlm);
    if tlm && tlm_ports.is_empty() {
        return Err(format!(
            "{} has no TLM port (inputs X.c, X.Zc and outputs X.p, X.q or X.f, X.v); \
             use fmi.cosim for an FMU with signals only",
            file.display()
        ));
    }
    let mut ports = Vec::new();
    let mut seen = std::collections::BTreeMap::new();
    for t in &tlm_ports {
        let port = port_name(&t.name);
        seen.insert(port.clone(), t.name.clone());
        ports.push(PortSpec::owned(
            port,
            t.domain,
            PortRole::Power,
            true,
            format!("the FMU's TLM port `{}`", t.name),
        ));
    }
    for (name, role) in inputs
        .iter()
        .map(|(n, _)| (n, PortRole::SignalIn))
        .chain(outputs.iter().map(|(n, _)| (n, PortRole::SignalOut)))
    {
        let port = port_name(name);
        if let Some(other) = seen.insert(port.clone(), name.clone()) {
            return Err(format!(
                "the FMU's variables `{other}` and `{name}` would both be port `{port}`"
            ));
        }
        let what = if role == PortRole::SignalIn {
            "input"
        } else {
            "output"
        };
        ports.push(PortSpec::owned(
            port,
            Domain::Signal,
            role,
            false,
            format!("the FMU's {what} `{name}`"),
        ));
    }
    let mut info_out = type_info.clone();
    info_out.ports = ports.into();
    Ok(info_out)
}

/// `start = "name = value, ..."` as (name, value) pairs.
fn start_values(text: &str) -> Result<Vec<(String, f64)>, String> {
    let mut values = Vec::new();
    for entry in text.split(',').map(str::trim).filter(|e| !e.is_empty()) {
        let Some((name, value)) = entry.split_once('=') else {
            return Err(format!("`start`: `{entry}` is not `name = value`"));
        };
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("`start`: `{}` in `{entry}` is not a number", value.trim()))?;
        values.push((name.trim().to_string(), value));
    }
    Ok(values)
}

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    create_with(setup, false)
}

fn create_tlm(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    create_with(setup, true)
}

fn create_with(setup: &ComponentSetup<'_>, tlm: bool) -> Result<Box<dyn Component>, String> {
    let every = setup.real("every")?;
    if every.fract() != 0.0 {
        return Err(format!("`every` = {every} is not a whole number of steps"));
    }
    let fmu = ImportedFmu::open(&file_of(setup.params)?)?;
    let Interface {
        tlm: tlm_variables,
        inputs,
        outputs,
    } = interface(fmu.info(), tlm);
    let mut tlm_ports = Vec::new();
    for t in tlm_variables {
        let port = port_name(&t.name);
        let node = match t.domain {
            Domain::Hydraulic => TlmNode::Hydraulic(setup.hydraulic(&port)?),
            _ => TlmNode::Mechanical(setup.mechanical(&port)?),
        };
        let mut outputs = vec![t.effort, t.flow];
        outputs.extend(t.x);
        tlm_ports.push(TlmPort {
            node,
            inputs: [t.c, t.zc],
            outputs,
            values: [0.0; 3],
        });
    }
    let mut start = Vec::new();
    for (name, value) in start_values(setup.text("start")?)? {
        let v = fmu.variable(&name)?;
        if !is_real(v) || !matches!(v.causality.as_str(), "parameter" | "input") {
            return Err(format!(
                "`start`: `{name}` has causality `{}` and type {}; only real parameters and inputs can be set",
                v.causality, v.type_name
            ));
        }
        start.push((v.value_reference, value));
    }
    let ports = |list: &[(String, u32)]| -> Result<(Vec<u32>, Vec<Option<SignalPort>>), String> {
        let mut refs = Vec::new();
        let mut nodes = Vec::new();
        for (name, vr) in list {
            refs.push(*vr);
            nodes.push(setup.signal(&port_name(name))?);
        }
        Ok((refs, nodes))
    };
    let (input_refs, input_nodes) = ports(&inputs)?;
    let (output_refs, output_nodes) = ports(&outputs)?;
    let instance = fmu.instantiate(setup.name, false)?;
    Ok(Box::new(FmiCosim {
        values: vec![0.0; output_refs.len()],
        instance,
        every: every as u64,
        communication_step: every * setup.dt,
        steps: 0,
        calls: 0,
        start,
        input_refs,
        input_nodes,
        output_refs,
        output_nodes,
        tlm_ports,
    }))
}

/// The node of an FMU's TLM port.
enum TlmNode {
    Hydraulic(HydraulicPort),
    Mechanical(MechanicalPort),
}

/// A TLM port of a running FMU.
struct TlmPort {
    node: TlmNode,
    /// `c`, `Zc`.
    inputs: [u32; 2],
    /// Effort, flow, and (mechanical) position.
    outputs: Vec<u32>,
    /// The outputs read.
    values: [f64; 3],
}

/// A running FMU.
struct FmiCosim {
    instance: FmuInstance,
    /// Network steps per FMU step.
    every: u64,
    /// `every·Δt` [s].
    communication_step: f64,
    /// Network steps taken.
    steps: u64,
    /// `fmi2DoStep` calls made (the FMU's time is `calls·communication_step`).
    calls: u64,
    /// Parameters and inputs set before initialisation.
    start: Vec<(u32, f64)>,
    input_refs: Vec<u32>,
    input_nodes: Vec<Option<SignalPort>>,
    output_refs: Vec<u32>,
    output_nodes: Vec<Option<SignalPort>>,
    /// The outputs read (allocated at creation).
    values: Vec<f64>,
    /// TLM ports (`fmi.cosim_tlm`).
    tlm_ports: Vec<TlmPort>,
}

impl FmiCosim {
    /// Sets the connected inputs from their nodes.
    fn set_inputs(&mut self, ctx: &StepContext<'_>) -> Result<(), String> {
        for (vr, node) in self.input_refs.iter().zip(&self.input_nodes) {
            if let Some(node) = node {
                // One reference at a time: the connected inputs need not be contiguous.
                self.instance.set_real(&[*vr], &[ctx.nodes[*node]])?;
            }
        }
        for port in &self.tlm_ports {
            let (c, zc) = match port.node {
                TlmNode::Hydraulic(n) => (ctx.nodes[n].c, ctx.nodes[n].zc),
                TlmNode::Mechanical(n) => (ctx.nodes[n].c, ctx.nodes[n].zc),
            };
            self.instance.set_real(&port.inputs, &[c, zc])?;
        }
        Ok(())
    }

    /// Writes the outputs into their nodes.
    fn get_outputs(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.instance
            .get_real(&self.output_refs, &mut self.values)?;
        for (value, node) in self.values.iter().zip(&self.output_nodes) {
            if let Some(node) = node {
                ctx.nodes[*node] = *value;
            }
        }
        for port in &mut self.tlm_ports {
            let n = port.outputs.len();
            self.instance
                .get_real(&port.outputs, &mut port.values[..n])?;
            let [effort, flow, x] = port.values;
            match port.node {
                // The FMU's flow is out of it, into the node's C-type side: the node's sign.
                TlmNode::Hydraulic(h) => {
                    let node = &mut ctx.nodes[h];
                    (node.p, node.q) = (effort, flow);
                }
                TlmNode::Mechanical(m) => {
                    let node = &mut ctx.nodes[m];
                    (node.f, node.v) = (effort, flow);
                    if n == 3 {
                        node.x = x;
                    }
                }
            }
        }
        Ok(())
    }
}

impl Component for FmiCosim {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.instance.setup_experiment(0.0)?;
        for (vr, value) in std::mem::take(&mut self.start) {
            self.instance.set_real(&[vr], &[value])?;
        }
        self.instance.enter_initialization_mode()?;
        self.set_inputs(ctx)?;
        self.instance.exit_initialization_mode()?;
        self.get_outputs(ctx)
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let due = self.steps.is_multiple_of(self.every);
        self.steps += 1;
        if !due {
            return;
        }
        let time = self.calls as f64 * self.communication_step;
        let stepped = self
            .set_inputs(ctx)
            .and_then(|_| self.instance.do_step(time, self.communication_step))
            .and_then(|_| self.get_outputs(ctx));
        self.calls += 1;
        if let Err(e) = stepped {
            ctx.fail(e);
        }
    }

    fn finalize(&mut self, _ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.instance.terminate()
    }

    /// An FMU's state cannot be saved (FMU state functions are optional and not used).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Err(NotCheckpointable)
    }
}
