//! `[fmu]`: the interface a model shows as a Functional Mock-up Unit (book: fmi.md).
//!
//! ```toml
//! [fmu]
//! outputs = ["piston_mass.x", "piston_mass.v", "hp.p", "supply.q"]   # recordable variables
//! parameters = ["supply.p"]                                          # component parameters
//! inputs = ["valve_command"]                                         # signal.input components
//! ```
//!
//! Outputs are named as the recorded variables are (`comp.variable`, `comp.port.variable`, a
//! signal port `comp.port`); parameters as `--set` names them (`comp.parameter`, a real number);
//! inputs are `signal.input` components, whose output the importer sets. [`Model::fmu_interface`]
//! resolves them against a built model and numbers them from value reference 1: parameters, then
//! inputs, then outputs.

use std::ops::Range;

use serde::Deserialize;
use serde_spanned::Spanned;

use super::{BuiltModel, Model, ModelError};
use crate::network::metadata::port_variables;
use crate::network::recorder::{resolve_probe, Probe};
use crate::network::{Domain, ParamValue};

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
    /// `signal.input` components shown as FMU inputs.
    #[serde(default)]
    pub inputs: Vec<Spanned<String>>,
}

/// The component type an FMU input must be.
pub const FMU_INPUT_TYPE: &str = "signal.input";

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
    /// A signal node the importer sets (a `signal.input`'s output).
    Input {
        /// The signal node.
        node: u32,
    },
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

impl Model {
    /// Resolves `[fmu]` against `built` (this model, built): every output must be a recordable
    /// variable, every parameter a real parameter of a component; errors name the entry's file,
    /// line and column and list what there is. A model without `[fmu]` has an empty interface.
    pub fn fmu_interface(&self, built: &BuiltModel) -> Result<FmuInterface, ModelError> {
        let Some(section) = &self.file.fmu else {
            return Ok(FmuInterface::default());
        };
        let network = &built.simulation.network;
        let span = |s: &Spanned<String>| -> Option<Range<usize>> { Some(s.span()) };
        let mut variables = Vec::new();
        let mut seen = std::collections::BTreeSet::new();
        let mut check_new = |s: &Spanned<String>| {
            if seen.insert(s.get_ref().clone()) {
                Ok(())
            } else {
                Err(ModelError::at(
                    &self.path,
                    &self.source,
                    span(s),
                    format!("`{}` is listed twice in [fmu]", s.get_ref()),
                    None,
                ))
            }
        };
        for p in &section.parameters {
            check_new(p)?;
            let name = p.get_ref();
            let err = |m: String, h: Option<String>| {
                ModelError::at(&self.path, &self.source, span(p), m, h)
            };
            let Some((comp, param)) = name.split_once('.') else {
                return Err(err(
                    format!("FMU parameter `{name}` is not `component.parameter`"),
                    None,
                ));
            };
            let Some(instance) = network.instances.iter().position(|m| m.name == comp) else {
                return Err(err(
                    format!("FMU parameter `{name}`: no component named `{comp}`"),
                    Some(format!(
                        "components: {}",
                        network
                            .instances
                            .iter()
                            .map(|m| m.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                ));
            };
            let meta = &network.instances[instance];
            let Some(index) = meta.info.params.iter().position(|s| s.name == param) else {
                return Err(err(
                    format!("FMU parameter `{name}`: `{comp}` has no parameter `{param}`"),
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
            let ParamValue::Real(start) = meta.params[index] else {
                return Err(err(
                    format!(
                        "FMU parameter `{name}` is not a real number (a curve, a list or a text)"
                    ),
                    None,
                ));
            };
            let spec = &meta.info.params[index];
            variables.push(FmuVariable {
                name: name.clone(),
                value_reference: variables.len() as u32 + 1,
                unit: si_unit(spec.unit),
                description: spec.description.to_string(),
                start,
                kind: FmuVariableKind::Parameter { instance, index },
            });
        }
        for input in &section.inputs {
            check_new(input)?;
            let name = input.get_ref();
            let err = |m: String, h: Option<String>| {
                ModelError::at(&self.path, &self.source, span(input), m, h)
            };
            let inputs_there = || {
                let names: Vec<&str> = network
                    .instances
                    .iter()
                    .filter(|m| m.info.type_name == FMU_INPUT_TYPE)
                    .map(|m| m.name.as_str())
                    .collect();
                Some(if names.is_empty() {
                    format!("the model has no {FMU_INPUT_TYPE} component: add one and drive the input's users from its `out`")
                } else {
                    format!("{FMU_INPUT_TYPE} components: {}", names.join(", "))
                })
            };
            let Some(meta) = network.instance(name) else {
                return Err(err(
                    format!("FMU input `{name}`: no component named `{name}`"),
                    inputs_there(),
                ));
            };
            if meta.info.type_name != FMU_INPUT_TYPE {
                return Err(err(
                    format!(
                        "FMU input `{name}` is a {}, not a {FMU_INPUT_TYPE}",
                        meta.info.type_name
                    ),
                    inputs_there(),
                ));
            }
            let Ok(Probe::Signal { node }) = resolve_probe(network, &format!("{name}.out")) else {
                return Err(err(format!("FMU input `{name}` has no output node"), None));
            };
            let start = match meta.params.first() {
                Some(ParamValue::Real(v)) => *v,
                _ => 0.0,
            };
            variables.push(FmuVariable {
                name: name.clone(),
                value_reference: variables.len() as u32 + 1,
                unit: String::new(),
                description: format!("input `{name}` ({FMU_INPUT_TYPE})"),
                start,
                kind: FmuVariableKind::Input { node },
            });
        }
        for o in &section.outputs {
            check_new(o)?;
            let name = o.get_ref();
            let probe = resolve_probe(network, name).map_err(|e| {
                ModelError::at(
                    &self.path,
                    &self.source,
                    span(o),
                    e.message.replacen("cannot record", "FMU output", 1),
                    Some(e.help),
                )
            })?;
            let (unit, description) = probe_unit(built, name);
            variables.push(FmuVariable {
                name: name.clone(),
                value_reference: variables.len() as u32 + 1,
                unit,
                description,
                start: crate::network::recorder::read_probe(network, &probe),
                kind: FmuVariableKind::Output(probe),
            });
        }
        Ok(FmuInterface { variables })
    }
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
