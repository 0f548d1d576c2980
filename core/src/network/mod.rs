//! The 1D TLM network: nodes, component traits and metadata, assembly, scheduler and recorder.

pub mod assembly;
pub mod component;
pub mod driven;
pub mod metadata;
pub mod nodes;
pub mod recorder;
pub mod scheduler;

pub use assembly::{
    assemble, AssemblyError, ConnectionSpec, DriveSpec, InstanceSpec, Network, NetworkSpec, Span,
};
pub use component::{
    Component, ComponentFactory, ComponentSetup, ParamValue, PortNodes, StepContext,
};
pub use driven::DrivenParam;
pub use metadata::{
    ComponentInfo, ComponentKind, Domain, ParamDefault, ParamSpec, PortRole, PortSpec, VariableSpec,
};
pub use nodes::{
    HydraulicNode, HydraulicPort, MechanicalNode, MechanicalPort, NodeStore, Nodes, NodesRef,
    SignalPort,
};
pub use recorder::{Probe, Recorder, Recording};
pub use scheduler::{Observer, RunStats, Simulation, SimulationError};
