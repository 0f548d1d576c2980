//! The 1D TLM network: nodes, component traits and metadata, assembly, scheduler and recorder.

pub mod assembly;
mod checkpoint;
pub mod component;
pub mod driven;
pub mod limits;
pub mod metadata;
pub mod nodes;
pub mod recorder;
pub mod scheduler;

pub use assembly::{
    assemble, AssemblyError, BoundVariable, ConnectionSpec, DriveSpec, InstanceMeta, InstanceSpec,
    Network, NetworkSpec, Span, Stage, Stepper, Substepped,
};
pub use component::{
    BatchFactory, BatchSupport, BuiltinType, Component, ComponentBatch, ComponentFactory,
    ComponentSetup, ComponentType, Inertia, InstanceInfoFn, MemberBatch, ParamValue, PortNodes,
    StepContext, VariableId,
};
pub use driven::DrivenParam;
pub use limits::{CheckLevel, NodeLimits};
pub use metadata::{
    ComponentInfo, ComponentKind, Domain, ParamDefault, ParamSpec, PortRole, PortSpec,
    StaticComponentInfo, VariableSpec,
};
pub use nodes::{
    HydraulicNode, HydraulicPort, MechanicalNode, MechanicalPort, NodeStore, Nodes, NodesRef,
    SignalPort,
};
pub use recorder::{Probe, Recorder, Recording};
pub use scheduler::{
    ExchangeHook, Observer, RunStats, Simulation, SimulationError, StageTimes, UnresolvedMass,
};
