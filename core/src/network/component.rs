//! The component traits: how a component talks to the core.
//!
//! A component sees only its ports (node handles given at creation), its parameters (given at
//! creation) and a [`StepContext`] each step. A [`ComponentType`] makes instances; assembly
//! asks it for each instance's metadata first, so ports and variables may depend on parameters. That narrow surface is what lets the same trait be
//! implemented by built-ins and by dynamically loaded plugins.

use std::sync::Arc;

use super::metadata::{ComponentInfo, ComponentKind, StaticComponentInfo};
use super::nodes::{HydraulicPort, MechanicalPort, Nodes, NodesRef, SignalPort};
use crate::checkpoint::{NotCheckpointable, StateVisitor};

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
    /// The handle of the recordable variable called `name` (one of
    /// [`ComponentInfo::variables`]), or `None` when the component has no such variable.
    ///
    /// Called once per recorded variable when a recorder is built, never in the step loop; the
    /// handle is the component's own choice (typically a small number it matches on in
    /// [`Component::read_variable`]). Every declared variable must bind: the test suite checks
    /// it for every built-in type.
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        let _ = name;
        None
    }
    /// The current value of the variable bound as `id` by [`Component::bind_variable`].
    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let _ = (id, nodes);
        f64::NAN
    }
    /// Notes to tell the user after assembly (e.g. a line delay rounded to whole steps).
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
    /// Called once when the run ends, normally or early (a failure, an instability); the place
    /// to flush what a component gathered. `ctx.time` is the time reached. An error is reported
    /// after the run's own outcome.
    fn finalize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let _ = ctx;
        Ok(())
    }
    /// Saves or restores every value of the component that changes while stepping, for a
    /// restart file (book: model-files.md#restart-files): the same fields in the same order in both
    /// directions ([`StateVisitor`] knows which one it is). Values fixed at creation need not
    /// be visited. The default has no restart support: a run holding the component cannot
    /// write a restart file, and says so naming it.
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        let _ = state;
        Err(NotCheckpointable)
    }
    /// The mass a Q-type component integrates, for the network's step-size check (book:
    /// model-files.md#stability-checks); `None` (the default) for a component without one.
    /// Called once after initialisation, never in the step loop.
    fn inertia(&self) -> Option<Inertia> {
        None
    }
}

/// A mass integrated by a Q-type component, and what pushes on it: the mechanical nodes whose
/// C-type impedance `Zc` acts on it and the stiffness it adds itself. In TLM a C-type element
/// of stiffness `k` has `Zc = k·Δt` (a volume driving a piston of area `A`:
/// `Zc = A²·β·Δt/V`), so the mass oscillates at `ω² = (ΣZc/Δt + k_own)/m`, and the step
/// resolves it only when `ω·Δt ≤ 1`: beyond, the TLM element's parasitic inertia `Zc·Δt`
/// exceeds the mass and the motion is numbers, not physics.
#[derive(Clone, Debug, PartialEq)]
pub struct Inertia {
    /// The mass [kg].
    pub mass_kg: f64,
    /// A stiffness the component integrates itself (a spring to ground) [N/m].
    pub own_stiffness_n_m: f64,
    /// The mechanical nodes the mass moves.
    pub ports: Vec<crate::network::MechanicalPort>,
}

/// A component's handle on one of its recordable variables, chosen by the component in
/// [`Component::bind_variable`] and given back to [`Component::read_variable`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VariableId(pub u32);

/// A parameter value as given in a model (after defaults are applied).
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A real number.
    Real(f64),
    /// A list of reals.
    Array(Vec<f64>),
    /// A text (a file name, a part name).
    Text(String),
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
    /// The instance's metadata (the type's, or what the type built for this instance).
    pub info: &'a ComponentInfo,
    /// Parameter values in the order of `info.params`, defaults applied.
    pub params: &'a [ParamValue],
    /// Port nodes in the order of `info.ports`.
    pub ports: &'a [PortNodes],
    /// The component's own time step [s]: the network's, divided by its number of substeps.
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
            _ => Err(format!(
                "parameter `{name}` of `{}` must be a number",
                self.name
            )),
        }
    }
    /// An array parameter.
    pub fn array(&self, name: &str) -> Result<&[f64], String> {
        match &self.params[self.param_index(name)?] {
            ParamValue::Array(v) => Ok(v),
            _ => Err(format!(
                "parameter `{name}` of `{}` must be a list of numbers",
                self.name
            )),
        }
    }
    /// A text parameter.
    pub fn text(&self, name: &str) -> Result<&str, String> {
        match &self.params[self.param_index(name)?] {
            ParamValue::Text(v) => Ok(v),
            _ => Err(format!(
                "parameter `{name}` of `{}` must be a text",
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

/// Builds the metadata of one instance from its parameter values (in the order of the type's
/// parameters, defaults applied): its own ports and variables. It must keep the type's name,
/// kind and parameters.
pub type InstanceInfoFn =
    fn(type_info: &ComponentInfo, params: &[ParamValue]) -> Result<ComponentInfo, String>;

/// A component type as assembly sees it: metadata, per-instance metadata, constructors.
///
/// Built-in types are [`BuiltinType`]s; the plugin host implements it for the types of a loaded
/// library (and steps runs of them in one call, [`ComponentType::create_batch`]).
pub trait ComponentType: Send + Sync {
    /// The type's metadata.
    fn info(&self) -> &Arc<ComponentInfo>;
    /// The metadata of one instance with these parameter values (checked against the type's
    /// parameters). Default: the type's.
    fn instance_info(&self, params: &[ParamValue]) -> Result<Arc<ComponentInfo>, String> {
        let _ = params;
        Ok(self.info().clone())
    }
    /// Creates one instance.
    fn create(&self, setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String>;
    /// True when consecutive instances of this type in one stage can be stepped as one
    /// [`ComponentBatch`] ([`ComponentType::create_batch`]).
    fn batches(&self) -> bool {
        false
    }
    /// True when this instance may be a member of a batch (its type [batches](Self::batches)
    /// and nothing in its setup keeps it out, such as a driven parameter the batch does not
    /// handle). Default: [`ComponentType::batches`].
    fn batches_instance(&self, setup: &ComponentSetup<'_>) -> bool {
        let _ = setup;
        self.batches()
    }
    /// Creates the instances of `setups` as one batch, stepped in order in one call. Only called
    /// when [`ComponentType::batches`] is true; an error names the index of the failing setup.
    fn create_batch(
        &self,
        setups: &[ComponentSetup<'_>],
    ) -> Result<Box<dyn ComponentBatch>, (usize, String)> {
        let _ = setups;
        Err((0, "this component type does not step in batches".into()))
    }
}

/// Several instances of one type stepped together in one call (the instances of a plugin type
/// that are consecutive in a stage: one crossing of the library boundary per step).
///
/// Stepping the batch gives the results of stepping its members one by one in order. Member
/// `k` is addressed by its index in the batch.
pub trait ComponentBatch: Send {
    /// Number of members.
    fn len(&self) -> usize;
    /// True when the batch has no member.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// [`Component::initialize`] of member `k`.
    fn initialize(&mut self, k: usize, ctx: &mut StepContext<'_>) -> Result<(), String>;
    /// Steps every member in order. A failure is reported with `ctx.fail` after setting
    /// `ctx.current.1` to the failing member's position in the stage (the batch's first member
    /// is at the position the scheduler set before the call).
    fn step(&mut self, ctx: &mut StepContext<'_>);
    /// [`Component::bind_variable`] of member `k`.
    fn bind_variable(&self, k: usize, name: &str) -> Option<VariableId>;
    /// [`Component::read_variable`] of member `k`.
    fn read_variable(&self, k: usize, id: VariableId, nodes: &NodesRef) -> f64;
    /// [`Component::notes`] of member `k`.
    fn notes(&self, k: usize) -> Vec<String>;
    /// [`Component::finalize`] of member `k`.
    fn finalize(&mut self, k: usize, ctx: &mut StepContext<'_>) -> Result<(), String>;
    /// [`Component::checkpoint`] of member `k`. Default: no restart support.
    fn checkpoint(
        &mut self,
        k: usize,
        state: &mut StateVisitor<'_>,
    ) -> Result<(), NotCheckpointable> {
        let _ = (k, state);
        Err(NotCheckpointable)
    }
}

/// Creates the members of a run of consecutive batchable instances as one batch; an error names
/// the index of the failing setup.
pub type BatchFactory =
    fn(&[ComponentSetup<'_>]) -> Result<Box<dyn ComponentBatch>, (usize, String)>;

/// How a built-in type steps in batches: the batch's constructor and which instances may join.
#[derive(Clone, Copy)]
pub struct BatchSupport {
    /// Creates a batch.
    pub create: BatchFactory,
    /// True when an instance may be a member (e.g. not with a driven parameter).
    pub admits: fn(&ComponentSetup<'_>) -> bool,
}

/// A batch of built-in members of one type ([`BatchSupport`]): `step` steps them all in one call
/// (giving what stepping them one by one in order gives); the per-member methods are the
/// members' own.
pub struct MemberBatch<T> {
    members: Vec<T>,
    step: fn(&mut [T], &mut Nodes<'_>),
}

impl<T: Component> MemberBatch<T> {
    /// The batch of `members`, stepped by `step`.
    pub fn new(members: Vec<T>, step: fn(&mut [T], &mut Nodes<'_>)) -> Self {
        MemberBatch { members, step }
    }
    /// The batch of the members `make` creates from `setups` (a [`BatchFactory`]'s body); an
    /// error names the index of the failing setup.
    pub fn from_setups(
        setups: &[ComponentSetup<'_>],
        make: impl Fn(&ComponentSetup<'_>) -> Result<T, String>,
        step: fn(&mut [T], &mut Nodes<'_>),
    ) -> Result<Box<dyn ComponentBatch>, (usize, String)>
    where
        T: 'static,
    {
        let members = setups
            .iter()
            .enumerate()
            .map(|(k, s)| make(s).map_err(|e| (k, e)))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Box::new(MemberBatch::new(members, step)))
    }
}

impl<T: Component> ComponentBatch for MemberBatch<T> {
    fn len(&self) -> usize {
        self.members.len()
    }
    fn initialize(&mut self, k: usize, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.members[k].initialize(ctx)
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        (self.step)(&mut self.members, ctx.nodes);
    }
    fn bind_variable(&self, k: usize, name: &str) -> Option<VariableId> {
        self.members[k].bind_variable(name)
    }
    fn read_variable(&self, k: usize, id: VariableId, nodes: &NodesRef) -> f64 {
        self.members[k].read_variable(id, nodes)
    }
    fn notes(&self, k: usize) -> Vec<String> {
        self.members[k].notes()
    }
    fn finalize(&mut self, k: usize, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.members[k].finalize(ctx)
    }
    fn checkpoint(
        &mut self,
        k: usize,
        state: &mut StateVisitor<'_>,
    ) -> Result<(), NotCheckpointable> {
        self.members[k].checkpoint(state)
    }
}

/// A built-in component type: a static metadata table, a constructor and, for types whose
/// ports or variables depend on their parameters, a per-instance metadata builder; a type that
/// steps many instances in one call also has a [`BatchSupport`].
pub struct BuiltinType {
    info: Arc<ComponentInfo>,
    factory: ComponentFactory,
    instance_info: Option<InstanceInfoFn>,
    batch: Option<BatchSupport>,
}

impl BuiltinType {
    /// A type from its metadata and constructor.
    pub fn new(
        info: Arc<ComponentInfo>,
        factory: ComponentFactory,
        instance_info: Option<InstanceInfoFn>,
    ) -> Self {
        BuiltinType {
            info,
            factory,
            instance_info,
            batch: None,
        }
    }
    /// The same type, stepping runs of consecutive admitted instances as one batch.
    pub fn with_batches(mut self, batch: BatchSupport) -> Self {
        self.batch = Some(batch);
        self
    }
    /// A type from a static table and constructor.
    pub fn from_static(info: &'static StaticComponentInfo, factory: ComponentFactory) -> Self {
        BuiltinType::new(info.to_arc(), factory, None)
    }
}

impl ComponentType for BuiltinType {
    fn info(&self) -> &Arc<ComponentInfo> {
        &self.info
    }
    fn instance_info(&self, params: &[ParamValue]) -> Result<Arc<ComponentInfo>, String> {
        match self.instance_info {
            None => Ok(self.info.clone()),
            Some(f) => f(&self.info, params).map(Arc::new),
        }
    }
    fn create(&self, setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
        (self.factory)(setup)
    }
    fn batches(&self) -> bool {
        self.batch.is_some()
    }
    fn batches_instance(&self, setup: &ComponentSetup<'_>) -> bool {
        self.batch.is_some_and(|b| (b.admits)(setup))
    }
    fn create_batch(
        &self,
        setups: &[ComponentSetup<'_>],
    ) -> Result<Box<dyn ComponentBatch>, (usize, String)> {
        match self.batch {
            Some(b) => (b.create)(setups),
            None => Err((0, "this component type does not step in batches".into())),
        }
    }
}
