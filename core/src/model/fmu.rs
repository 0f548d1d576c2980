//! `[fmu]`: the interface a model shows as a Functional Mock-up Unit (book: fmi.md).
//!
//! ```toml
//! [fmu]
//! outputs = ["piston_mass.x", "piston_mass.v", "hp.p", "supply.q"]   # recordable variables
//! parameters = ["hp.V0"]                 # component parameters, fixed once the run starts
//! tunable = ["supply.p"]                 # drivable parameters, settable between steps
//! inputs = ["valve_command"]             # signal.input components
//! tlm = ["hp_line"]                      # interface_c components: c, Zc in; p, q out
//! effort_flow = ["tool_face"]            # interface_c components: p in; q out
//! ```
//!
//! Outputs are named as the recorded variables are (`comp.variable`, `comp.port.variable`, a
//! signal port `comp.port`); parameters as `--set` names them (`comp.parameter`, a real number);
//! inputs are `signal.input` components, whose output the importer sets; TLM and effort–flow
//! ports are `hydraulic.interface_c` or `mechanical.interface_c` components, whose node the
//! importer writes. [`Model::build_fmu`] builds a model with its tunable parameters driven by
//! hidden inputs and resolves the interface, numbered from value reference 1: parameters,
//! tunable parameters, inputs, the ports' inputs, outputs, then the ports' outputs.

use serde::Deserialize;
use serde_spanned::Spanned;

use super::{BuiltModel, ComponentEntry, Model, ModelError, ParamToml};
use crate::network::metadata::port_variables;
use crate::network::recorder::{resolve_probe, Probe};
use crate::network::{Domain, ParamValue};
use crate::registry::Registry;

/// `[fmu]` of a model file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSection {
    /// Recordable variables shown as FMU outputs.
    #[serde(default)]
    pub outputs: Vec<Spanned<String>>,
    /// Real component parameters (`comp.parameter`) shown as FMU parameters.
    #[serde(default)]
    pub parameters: Vec<Spanned<String>>,
    /// Drivable real parameters (`comp.parameter`) shown as tunable FMU parameters.
    #[serde(default)]
    pub tunable: Vec<Spanned<String>>,
    /// `signal.input` components shown as FMU inputs.
    #[serde(default)]
    pub inputs: Vec<Spanned<String>>,
    /// Interface components shown as TLM ports: wave variable and impedance in, effort and flow
    /// (and, mechanical, position) out.
    #[serde(default)]
    pub tlm: Vec<Spanned<String>>,
    /// Interface components shown as effort-in, flow-out ports (their impedance stays 0).
    #[serde(default)]
    pub effort_flow: Vec<Spanned<String>>,
}

/// The component type an FMU input must be.
pub const FMU_INPUT_TYPE: &str = "signal.input";

/// The component types a TLM or effort–flow port must be (hydraulic, mechanical).
pub const FMU_INTERFACE_TYPES: [&str; 2] = ["hydraulic.interface_c", "mechanical.interface_c"];

/// The name of the hidden `signal.input` that drives tunable parameter `comp.param`.
fn tunable_input_name(comp: &str, param: &str) -> String {
    format!("fmu_tunable__{comp}__{param}")
}

/// What an FMU variable is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FmuVariableKind {
    /// A component's real parameter, set before the model is built.
    Parameter {
        /// The component, by its index in the network.
        instance: usize,
        /// The parameter, by its index in the component's parameters.
        index: usize,
    },
    /// A drivable parameter the importer may set between steps: the signal node of the hidden
    /// `signal.input` driving it.
    Tunable {
        /// The signal node.
        node: u32,
    },
    /// A node value the importer sets: a `signal.input`'s output (a [`Probe::Signal`]), or the
    /// wave variable or impedance of an interface component's node (a hydraulic or mechanical
    /// [`Probe`] of field `c` or `zc`).
    Input(Probe),
    /// A value read from the network after every communication step.
    Output(Probe),
}

/// One variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuVariable {
    /// Its name (`comp.variable`, `comp.parameter`).
    pub name: String,
    /// Its value reference.
    pub value_reference: u32,
    /// Its SI unit, as the component declares it (`""` for a pure number).
    pub unit: String,
    /// What it says.
    pub description: String,
    /// Its value in the built model at the start.
    pub start: f64,
    /// The values it may be set to (a parameter's range; unbounded otherwise).
    pub range: (f64, f64),
    /// The model parameter (`comp.parameter`) that holds its value at t = 0, for a variable
    /// the importer may set: an importer's value set before the model is built goes there, so
    /// the model initialises with it (`None` for an output).
    pub start_parameter: Option<String>,
    /// Parameter or output.
    pub kind: FmuVariableKind,
}

/// A model's FMU interface, resolved against its built network.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FmuInterface {
    /// Parameters, then inputs, then outputs.
    pub variables: Vec<FmuVariable>,
}

impl FmuInterface {
    /// The variable with value reference `vr`.
    pub fn by_reference(&self, vr: u32) -> Option<&FmuVariable> {
        // Numbered from 1 without gaps.
        self.variables
            .get((vr as usize).wrapping_sub(1))
            .filter(|v| v.value_reference == vr)
    }
}

/// A parameter an `[fmu]` entry names, resolved against the built network.
struct NamedParameter {
    component: String,
    parameter: String,
    instance: usize,
    index: usize,
    value: f64,
    range: (f64, f64),
    unit: String,
    description: String,
}

impl Model {
    /// Builds the model as its FMU runs it and resolves its `[fmu]` interface: every output
    /// must be a recordable variable, every parameter a real parameter of a component (a
    /// tunable one a drivable parameter, which a hidden `signal.input` then drives), every
    /// input a `signal.input` and every port an interface component. Errors name the entry's
    /// file, line and column and list what there is. A model without `[fmu]` has an empty
    /// interface.
    pub fn build_fmu(&self, registry: &Registry) -> Result<(BuiltModel, FmuInterface), ModelError> {
        let built = self.build(registry)?;
        let Some(section) = &self.file.fmu else {
            return Ok((built, FmuInterface::default()));
        };
        let mut tunables = Vec::new();
        for t in &section.tunable {
            let p = self.named_parameter(t, &built, "tunable FMU parameter")?;
            let meta = &built.simulation.network.instances[p.instance];
            if !meta.info.params[p.index].drivable {
                let drivable: Vec<&str> = meta
                    .info
                    .params
                    .iter()
                    .filter(|s| s.drivable)
                    .map(|s| s.name)
                    .collect();
                return Err(self.at(
                    t,
                    format!(
                        "tunable FMU parameter `{}`: `{}` of a {} cannot change during a run",
                        t.get_ref(),
                        p.parameter,
                        meta.info.type_name
                    ),
                    Some(if drivable.is_empty() {
                        format!(
                            "a {} has no drivable parameter: list it under `parameters` (fixed once the run starts)",
                            meta.info.type_name
                        )
                    } else {
                        format!("its drivable parameters: {}", drivable.join(", "))
                    }),
                ));
            }
            let entry = self
                .file
                .component
                .iter()
                .find(|c| c.name.get_ref() == &p.component);
            if entry.is_some_and(|e| e.drive.keys().any(|k| k.get_ref() == &p.parameter)) {
                return Err(self.at(
                    t,
                    format!(
                        "tunable FMU parameter `{}` is driven by a signal in the model",
                        t.get_ref()
                    ),
                    Some("a parameter is either driven or tunable: remove one".into()),
                ));
            }
            tunables.push((t.span(), p));
        }
        if tunables.is_empty() {
            let interface = self.fmu_interface(&built, &[])?;
            return Ok((built, interface));
        }
        // Each tunable parameter is driven by a hidden signal.input holding its value.
        let mut driven = self.clone();
        for (span, p) in &tunables {
            let input = tunable_input_name(&p.component, &p.parameter);
            let spanned = |s: &str| Spanned::new(span.clone(), s.to_string());
            let Some(entry) = driven
                .file
                .component
                .iter_mut()
                .find(|c| c.name.get_ref() == &p.component)
            else {
                continue;
            };
            entry.parameters.remove(&spanned(&p.parameter));
            entry
                .drive
                .insert(spanned(&p.parameter), spanned(&format!("{input}.out")));
            driven.file.component.push(ComponentEntry {
                name: spanned(&input),
                type_name: spanned(FMU_INPUT_TYPE),
                parameters: [(
                    spanned("value0"),
                    Spanned::new(span.clone(), ParamToml::Real(p.value)),
                )]
                .into(),
                substeps: None,
                drive: Default::default(),
            });
        }
        let built = driven.build(registry)?;
        let tunables: Vec<NamedParameter> = tunables.into_iter().map(|(_, p)| p).collect();
        let interface = driven.fmu_interface(&built, &tunables)?;
        Ok((built, interface))
    }

    /// A located error at an `[fmu]` entry.
    fn at(&self, entry: &Spanned<String>, message: String, help: Option<String>) -> ModelError {
        ModelError::at(&self.path, &self.source, Some(entry.span()), message, help)
    }

    /// The component parameter `comp.parameter` an `[fmu]` entry names: a real parameter of a
    /// component of `built`.
    fn named_parameter(
        &self,
        entry: &Spanned<String>,
        built: &BuiltModel,
        what: &str,
    ) -> Result<NamedParameter, ModelError> {
        let network = &built.simulation.network;
        let name = entry.get_ref();
        let Some((comp, param)) = name.split_once('.') else {
            return Err(self.at(
                entry,
                format!("{what} `{name}` is not `component.parameter`"),
                None,
            ));
        };
        let Some(instance) = network.instances.iter().position(|m| m.name == comp) else {
            return Err(self.at(
                entry,
                format!("{what} `{name}`: no component named `{comp}`"),
                Some(format!("components: {}", component_names(built))),
            ));
        };
        let meta = &network.instances[instance];
        let Some(index) = meta.info.params.iter().position(|s| s.name == param) else {
            return Err(self.at(
                entry,
                format!("{what} `{name}`: `{comp}` has no parameter `{param}`"),
                Some(format!(
                    "its parameters: {}",
                    meta.info
                        .params
                        .iter()
                        .map(|s| s.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            ));
        };
        let ParamValue::Real(value) = meta.params[index] else {
            return Err(self.at(
                entry,
                format!("{what} `{name}` is not a real number (a curve, a list or a text)"),
                None,
            ));
        };
        let spec = &meta.info.params[index];
        Ok(NamedParameter {
            component: comp.to_string(),
            parameter: param.to_string(),
            instance,
            index,
            value,
            range: (spec.min, spec.max),
            unit: si_unit(spec.unit),
            description: spec.description.to_string(),
        })
    }

    /// The interface of `built` (this model, built, its tunable parameters `tunables` already
    /// driven by their hidden inputs).
    fn fmu_interface(
        &self,
        built: &BuiltModel,
        tunables: &[NamedParameter],
    ) -> Result<FmuInterface, ModelError> {
        let Some(section) = &self.file.fmu else {
            return Ok(FmuInterface::default());
        };
        let network = &built.simulation.network;
        let mut variables: Vec<FmuVariable> = Vec::new();
        let mut seen = std::collections::BTreeSet::new();
        let lists = [
            &section.parameters,
            &section.tunable,
            &section.inputs,
            &section.tlm,
            &section.effort_flow,
        ];
        for entry in lists.into_iter().flatten() {
            if !seen.insert(entry.get_ref().clone()) {
                return Err(self.at(
                    entry,
                    format!("`{}` is listed twice in [fmu]", entry.get_ref()),
                    None,
                ));
            }
        }
        let push = |variables: &mut Vec<FmuVariable>, v: FmuVariable| {
            let value_reference = variables.len() as u32 + 1;
            variables.push(FmuVariable {
                value_reference,
                ..v
            });
        };
        for p in &section.parameters {
            let NamedParameter {
                instance,
                index,
                value,
                range,
                unit,
                description,
                ..
            } = self.named_parameter(p, built, "FMU parameter")?;
            push(
                &mut variables,
                FmuVariable {
                    name: p.get_ref().clone(),
                    value_reference: 0,
                    unit,
                    description,
                    start: value,
                    range,
                    start_parameter: Some(p.get_ref().clone()),
                    kind: FmuVariableKind::Parameter { instance, index },
                },
            );
        }
        for t in tunables {
            let input = tunable_input_name(&t.component, &t.parameter);
            let Ok(Probe::Signal { node }) = resolve_probe(network, &format!("{input}.out")) else {
                return Err(ModelError::plain(
                    self.path.clone(),
                    format!(
                        "tunable FMU parameter `{}.{}` has no input",
                        t.component, t.parameter
                    ),
                ));
            };
            push(
                &mut variables,
                FmuVariable {
                    name: format!("{}.{}", t.component, t.parameter),
                    value_reference: 0,
                    unit: t.unit.clone(),
                    description: t.description.clone(),
                    start: t.value,
                    range: t.range,
                    start_parameter: Some(format!("{}.{}", t.component, t.parameter)),
                    kind: FmuVariableKind::Tunable { node },
                },
            );
        }
        for input in &section.inputs {
            let name = input.get_ref();
            let meta = self.typed_component(input, built, &[FMU_INPUT_TYPE], "FMU input")?;
            let Ok(probe @ Probe::Signal { .. }) = resolve_probe(network, &format!("{name}.out"))
            else {
                return Err(self.at(
                    input,
                    format!("FMU input `{name}` has no output node"),
                    None,
                ));
            };
            let start = match meta.params.first() {
                Some(ParamValue::Real(v)) => *v,
                _ => 0.0,
            };
            push(
                &mut variables,
                FmuVariable {
                    name: name.clone(),
                    value_reference: 0,
                    unit: String::new(),
                    description: format!("input `{name}` ({FMU_INPUT_TYPE})"),
                    start,
                    range: (f64::NEG_INFINITY, f64::INFINITY),
                    start_parameter: Some(format!("{name}.value0")),
                    kind: FmuVariableKind::Input(probe),
                },
            );
        }
        // The ports: their inputs here, their outputs after the listed outputs.
        let mut port_outputs = Vec::new();
        for (entry, tlm) in section
            .tlm
            .iter()
            .map(|e| (e, true))
            .chain(section.effort_flow.iter().map(|e| (e, false)))
        {
            let what = if tlm {
                "TLM port"
            } else {
                "effort–flow port"
            };
            let name = entry.get_ref();
            let meta = self.typed_component(entry, built, &FMU_INTERFACE_TYPES, what)?;
            let mechanical = meta.info.type_name == FMU_INTERFACE_TYPES[1];
            let start = |i: usize| match meta.params.get(i) {
                Some(ParamValue::Real(v)) => *v,
                _ => 0.0,
            };
            if !tlm && start(1) != 0.0 {
                return Err(self.at(
                    entry,
                    format!(
                        "effort–flow port `{name}` has Zc0 = {}: an effort-in port has no impedance",
                        start(1)
                    ),
                    Some(
                        "remove its Zc0, or list it under `tlm` to give it the outside line's impedance"
                    .to_string(),
                    ),
                ));
            }
            let probe = |field: &str| {
                resolve_probe(network, &format!("{name}.P1.{field}"))
                    .map_err(|e| self.at(entry, e.message, Some(e.help)))
            };
            let (effort, flow, effort_unit, zc_unit, flow_unit) = if mechanical {
                ("f", "v", "N", "N s/m", "m/s")
            } else {
                ("p", "q", "Pa", "Pa s/m^3", "m^3/s")
            };
            let inputs: Vec<(String, Probe, &str, f64, String, &str)> = if tlm {
                vec![
                    (
                        "c".into(),
                        probe("c")?,
                        effort_unit,
                        start(0),
                        format!("wave variable of the line outside `{name}`"),
                        "c0",
                    ),
                    (
                        "Zc".into(),
                        probe("zc")?,
                        zc_unit,
                        start(1),
                        format!("characteristic impedance of the line outside `{name}`"),
                        "Zc0",
                    ),
                ]
            } else {
                vec![(
                    effort.into(),
                    probe("c")?,
                    effort_unit,
                    start(0),
                    format!("effort imposed at `{name}`"),
                    "c0",
                )]
            };
            for (var, probe, unit, start, description, parameter) in inputs {
                push(
                    &mut variables,
                    FmuVariable {
                        name: format!("{name}.{var}"),
                        value_reference: 0,
                        unit: unit.into(),
                        description,
                        start,
                        range: if var == "Zc" {
                            (0.0, f64::INFINITY)
                        } else {
                            (f64::NEG_INFINITY, f64::INFINITY)
                        },
                        start_parameter: Some(format!("{name}.{parameter}")),
                        kind: FmuVariableKind::Input(probe),
                    },
                );
            }
            let mut outputs = Vec::new();
            if tlm {
                outputs.push((effort, effort_unit, "effort"));
            }
            outputs.push((flow, flow_unit, "flow out of the model"));
            if mechanical {
                outputs.push(("x", "m", "position"));
            }
            for (var, unit, what) in outputs {
                port_outputs.push(FmuVariable {
                    name: format!("{name}.{var}"),
                    value_reference: 0,
                    unit: unit.into(),
                    description: format!("{what} at `{name}`"),
                    start: 0.0,
                    range: (f64::NEG_INFINITY, f64::INFINITY),
                    start_parameter: None,
                    kind: FmuVariableKind::Output(probe(var)?),
                });
            }
        }
        for o in &section.outputs {
            if !seen.insert(o.get_ref().clone()) {
                return Err(self.at(
                    o,
                    format!("`{}` is listed twice in [fmu]", o.get_ref()),
                    None,
                ));
            }
            let name = o.get_ref();
            let probe = resolve_probe(network, name).map_err(|e| {
                self.at(
                    o,
                    e.message.replacen("cannot record", "FMU output", 1),
                    Some(e.help),
                )
            })?;
            let (unit, description) = probe_unit(built, name);
            push(
                &mut variables,
                FmuVariable {
                    name: name.clone(),
                    value_reference: 0,
                    unit,
                    description,
                    start: 0.0,
                    range: (f64::NEG_INFINITY, f64::INFINITY),
                    start_parameter: None,
                    kind: FmuVariableKind::Output(probe),
                },
            );
        }
        for v in port_outputs {
            if variables.iter().any(|o| o.name == v.name) {
                continue; // also listed as an output
            }
            push(&mut variables, v);
        }
        for v in &mut variables {
            if let FmuVariableKind::Output(probe) = &v.kind {
                v.start = crate::network::recorder::read_probe(network, probe);
            }
        }
        Ok(FmuInterface { variables })
    }

    /// The component an `[fmu]` entry names, which must be of one of `types`.
    fn typed_component<'b>(
        &self,
        entry: &Spanned<String>,
        built: &'b BuiltModel,
        types: &[&str],
        what: &str,
    ) -> Result<&'b crate::network::InstanceMeta, ModelError> {
        let network = &built.simulation.network;
        let name = entry.get_ref();
        let there = || {
            let names: Vec<&str> = network
                .instances
                .iter()
                .filter(|m| types.contains(&m.info.type_name.as_ref()))
                .map(|m| m.name.as_str())
                .collect();
            Some(if names.is_empty() {
                format!("the model has no {} component", types.join(" or "))
            } else {
                format!("{} components: {}", types.join(" or "), names.join(", "))
            })
        };
        let Some(meta) = network.instance(name) else {
            return Err(self.at(
                entry,
                format!("{what} `{name}`: no component named `{name}`"),
                there(),
            ));
        };
        if !types.contains(&meta.info.type_name.as_ref()) {
            return Err(self.at(
                entry,
                format!(
                    "{what} `{name}` is a {}, not a {}",
                    meta.info.type_name,
                    types.join(" or ")
                ),
                there(),
            ));
        }
        Ok(meta)
    }
}

/// The names of a built model's components, for hints.
fn component_names(built: &BuiltModel) -> String {
    built
        .simulation
        .network
        .instances
        .iter()
        .map(|m| m.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The unit and description of a resolved probe's name.
fn probe_unit(built: &BuiltModel, name: &str) -> (String, String) {
    let network = &built.simulation.network;
    let parts: Vec<&str> = name.split('.').collect();
    let Some(meta) = network.instance(parts[0]) else {
        return (String::new(), String::new());
    };
    let info = &meta.info;
    if parts.len() == 2 {
        if let Some(v) = info.variables.iter().find(|v| v.name == parts[1]) {
            return (si_unit(&v.unit), v.description.to_string());
        }
        if let Some(p) = info.ports.iter().find(|p| p.name == parts[1]) {
            return (String::new(), p.description.to_string());
        }
    }
    if parts.len() == 3 {
        if let Some(p) = info.ports.iter().find(|p| p.name == parts[1]) {
            if p.domain != Domain::Signal {
                if let Some(v) = port_variables(p.domain).iter().find(|v| v.name == parts[2]) {
                    return (
                        si_unit(&v.unit),
                        format!("{} at port {}", v.description, p.name),
                    );
                }
            }
        }
    }
    (String::new(), String::new())
}

/// A component's unit as FMI writes units: `-` (a pure number) becomes `""`; `m^3` stays.
fn si_unit(unit: &str) -> String {
    match unit.trim() {
        "-" | "1" => String::new(),
        u => u.to_string(),
    }
}
