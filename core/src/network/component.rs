//! The component traits: how a component talks to the core.
//!
//! A component sees only its ports (node handles given at creation), its parameters (given at
//! creation) and a [`StepContext`] each step. That narrow surface is what lets the same trait be
//! implemented by built-ins and by dynamically loaded plugins.

use super::metadata::{ComponentInfo, ComponentKind};
use super::nodes::{HydraulicPort, MechanicalPort, Nodes, NodesRef, SignalPort};

/// What a component sees during `initialize` and `step`.
pub struct StepContext<'a> {
    /// Simulation time at the end of the step being computed [s].
    pub time: f64,
    /// Fixed time step [s].
    pub dt: f64,
    /// All node data (slices over the network's node storage).
    pub nodes: &'a mut Nodes<'a>,
    /// The component being stepped (set by the scheduler), for error messages.
    pub current: (ComponentKind, usize),
    failure: Option<(ComponentKind, usize, String)>,
}

impl<'a> StepContext<'a> {
    /// A context at `time` over `nodes`.
    pub fn new(time: f64, dt: f64, nodes: &'a mut Nodes<'a>) -> Self {
        StepContext {
            time,
            dt,
            nodes,
            current: (ComponentKind::S, 0),
            failure: None,
        }
    }
    /// Reports a failure; the scheduler stops after the current step with this message.
    pub fn fail(&mut self, message: impl Into<String>) {
        if self.failure.is_none() {
            self.failure = Some((self.current.0, self.current.1, message.into()));
        }
    }
    /// Takes the failure reported so far, if any: which component, and what it said.
    pub fn take_failure(&mut self) -> Option<(ComponentKind, usize, String)> {
        self.failure.take()
    }
    /// True when a failure was reported this step.
    pub fn has_failed(&self) -> bool {
        self.failure.is_some()
    }
}

/// A running component instance.
///
/// `step` is called once per time step, in the order S (topologically sorted), C, Q.
/// It must not allocate, lock or do I/O.
pub trait Component: Send {
    /// Writes start values to the component's nodes before the first step.
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let _ = ctx;
        Ok(())
    }
    /// Advances the component by one time step.
    fn step(&mut self, ctx: &mut StepContext<'_>);
    /// Value of the recordable variable number `index` of [`ComponentInfo::variables`].
    fn variable(&self, index: usize, nodes: &NodesRef) -> f64 {
        let _ = (index, nodes);
        f64::NAN
    }
    /// Notes to tell the user after assembly (e.g. a line delay rounded to whole steps).
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
    /// The component as `Any`, for hosts that treat some implementations specially (the
    /// assembler finds plugin instances this way to step runs of them in one plugin call).
    /// Default `None`; components need not implement it.
    #[doc(hidden)]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        None
    }
}

/// A parameter value as given in a model (after defaults are applied).
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A real number.
    Real(f64),
    /// A list of reals.
    Array(Vec<f64>),
}

/// The node handles of one port of an instance.
#[derive(Clone, Debug, PartialEq)]
pub enum PortNodes {
    /// Hydraulic nodes (one, or several for a multiport).
    Hydraulic(Vec<HydraulicPort>),
    /// Mechanical nodes.
    Mechanical(Vec<MechanicalPort>),
    /// Signal node; `None` for an unconnected optional input.
    Signal(Option<SignalPort>),
}

/// What a component constructor receives.
pub struct ComponentSetup<'a> {
    /// Instance name from the model.
    pub name: &'a str,
    /// The type's metadata.
    pub info: &'static ComponentInfo,
    /// Parameter values in the order of `info.params`, defaults applied.
    pub params: &'a [ParamValue],
    /// Port nodes in the order of `info.ports`.
    pub ports: &'a [PortNodes],
    /// Fixed time step [s].
    pub dt: f64,
    /// The signal node driving each parameter, in the order of `info.params` (`None`: not
    /// driven); may be empty when no parameter is driven. Read through
    /// [`ComponentSetup::driven`].
    pub drives: &'a [Option<SignalPort>],
}

impl ComponentSetup<'_> {
    fn param_index(&self, name: &str) -> Result<usize, String> {
        self.info.param(name).map(|(i, _)| i).ok_or_else(|| {
            format!(
                "component type `{}` has no parameter `{name}`",
                self.info.type_name
            )
        })
    }
    fn port_index(&self, name: &str) -> Result<usize, String> {
        self.info.port(name).map(|(i, _)| i).ok_or_else(|| {
            format!(
                "component type `{}` has no port `{name}`",
                self.info.type_name
            )
        })
    }
    /// A real parameter.
    pub fn real(&self, name: &str) -> Result<f64, String> {
        match &self.params[self.param_index(name)?] {
            ParamValue::Real(v) => Ok(*v),
            ParamValue::Array(_) => Err(format!(
                "parameter `{name}` of `{}` must be a number",
                self.name
            )),
        }
    }
    /// An array parameter.
    pub fn array(&self, name: &str) -> Result<&[f64], String> {
        match &self.params[self.param_index(name)?] {
            ParamValue::Array(v) => Ok(v),
            ParamValue::Real(_) => Err(format!(
                "parameter `{name}` of `{}` must be a list of numbers",
                self.name
            )),
        }
    }
    /// The node of a single hydraulic port.
    pub fn hydraulic(&self, name: &str) -> Result<HydraulicPort, String> {
        match &self.ports[self.port_index(name)?] {
            PortNodes::Hydraulic(v) if v.len() == 1 => Ok(v[0]),
            _ => Err(format!(
                "port `{name}` of `{}` is not a single hydraulic port",
                self.name
            )),
        }
    }
    /// The nodes of a hydraulic multiport.
    pub fn hydraulic_multi(&self, name: &str) -> Result<Vec<HydraulicPort>, String> {
        match &self.ports[self.port_index(name)?] {
            PortNodes::Hydraulic(v) => Ok(v.clone()),
            _ => Err(format!("port `{name}` of `{}` is not hydraulic", self.name)),
        }
    }
    /// The node of a single mechanical port.
    pub fn mechanical(&self, name: &str) -> Result<MechanicalPort, String> {
        match &self.ports[self.port_index(name)?] {
            PortNodes::Mechanical(v) if v.len() == 1 => Ok(v[0]),
            _ => Err(format!(
                "port `{name}` of `{}` is not a single mechanical port",
                self.name
            )),
        }
    }
    /// The node of a signal port (`None` when an optional input is unconnected).
    pub fn signal(&self, name: &str) -> Result<Option<SignalPort>, String> {
        match &self.ports[self.port_index(name)?] {
            PortNodes::Signal(s) => Ok(*s),
            _ => Err(format!(
                "port `{name}` of `{}` is not a signal port",
                self.name
            )),
        }
    }
    /// The node of a signal output or required input.
    pub fn signal_required(&self, name: &str) -> Result<SignalPort, String> {
        self.signal(name)?
            .ok_or_else(|| format!("signal port `{name}` of `{}` is not connected", self.name))
    }
}

/// Creates an instance from its setup.
pub type ComponentFactory = fn(&ComponentSetup<'_>) -> Result<Box<dyn Component>, String>;
