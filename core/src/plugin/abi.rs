//! The ABI of plugin components and the plugin's root module: `#[repr(C)]` types checked by
//! `abi_stable` (the shared declarations are in [`super::ffi`], the laws' in [`super::law_abi`]).
#![allow(non_local_definitions)] // the impls `#[sabi_trait]` generates inside a const block
//!
//! Everything here crosses the library boundary. A change to any of these types (or to the node
//! records they mirror) is an interface change: bump [`super::PLUGIN_INTERFACE_VERSION`].

use abi_stable::library::RootModule;
use abi_stable::sabi_types::VersionStrings;
use abi_stable::std_types::{RBox, ROption, RResult, RSlice, RSliceMut, RStr, RString, RVec};
use abi_stable::{declare_root_module_statics, package_version_strings, sabi_trait, StableAbi};

use super::ffi::{FfiComponentInfo, FfiDomain, FfiNodes, FfiNodesRef, FfiParamValue, FfiStatus};
use super::law_abi::{
    FfiContactLawBox, FfiGapParametriserBox, FfiLawInfo, FfiLawSetup, FfiWearLawBox,
};

/// What a plugin component sees in `initialize` and `step` ([`crate::network::StepContext`]).
#[repr(C)]
#[derive(StableAbi)]
pub struct FfiStepContext<'a> {
    /// Time at the end of the step [s].
    pub time: f64,
    /// Time step [s].
    pub dt: f64,
    /// Node data.
    pub nodes: FfiNodes,
    /// Set by the plugin when the call failed or panicked.
    pub status: FfiStatus,
    /// The failure message (host-owned slot, written only on failure).
    pub message: &'a mut RString,
}

/// The nodes of one port ([`crate::network::PortNodes`]).
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiPortNodes<'a> {
    /// Domain.
    pub domain: FfiDomain,
    /// False for an unconnected optional signal input.
    pub connected: bool,
    /// Node indices.
    pub nodes: RSlice<'a, u32>,
}

/// What a plugin constructor receives ([`crate::network::ComponentSetup`]).
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiSetup<'a> {
    /// Index of the type in the plugin's `component_types` list.
    pub type_index: usize,
    /// Instance name.
    pub name: RStr<'a>,
    /// Parameter values in declaration order, defaults applied.
    pub params: RSlice<'a, FfiParamValue<'a>>,
    /// Port nodes in declaration order.
    pub ports: RSlice<'a, FfiPortNodes<'a>>,
    /// Time step [s].
    pub dt: f64,
}

/// A component instance living in a plugin: one call per step.
#[sabi_trait]
pub trait FfiComponent: Send {
    /// [`crate::network::Component::initialize`]; an error (or panic) is reported in the context.
    fn initialize(&mut self, ctx: &mut FfiStepContext<'_>);
    /// [`crate::network::Component::step`]; a failure or panic is reported in the context.
    fn step(&mut self, ctx: &mut FfiStepContext<'_>);
    /// [`crate::network::Component::bind_variable`] (`None` after a panic).
    fn bind_variable(&self, name: RStr<'_>) -> ROption<u32>;
    /// [`crate::network::Component::read_variable`] (NaN after a panic).
    fn read_variable(&self, id: u32, nodes: &FfiNodesRef) -> f64;
    /// [`crate::network::Component::notes`].
    fn notes(&self) -> RVec<RString>;
    /// [`crate::network::Component::finalize`]; an error (or panic) is reported in the context.
    #[sabi(last_prefix_field)]
    fn finalize(&mut self, ctx: &mut FfiStepContext<'_>);
}

/// An owned plugin component instance.
pub type FfiComponentBox = FfiComponent_TO<'static, RBox<()>>;

/// The root module a plugin exports (built by [`crate::export_plugin!`]).
///
/// A prefix type: fields after the last prefix field may be added in later interface versions
/// and read as optional by the host. (Interface v2 added the law types as required fields, v3
/// per-instance metadata, text parameters, variables bound by name and `finalize`, v4 the wear
/// laws' history variables, node identity, accumulated depth and contact flags; the plain
/// version symbol refuses older plugins before the layout is looked at.)
#[repr(C)]
#[derive(StableAbi)]
#[sabi(kind(Prefix(prefix_ref = PluginRootRef)))]
pub struct PluginRoot {
    /// The interface version the plugin was built against (also exported as a plain symbol).
    pub interface_version: u32,
    /// Plugin name (from `export_plugin!(name = ...)`).
    pub name: RStr<'static>,
    /// Plugin crate version.
    pub version: RStr<'static>,
    /// Version of percussim-core the plugin was built against.
    pub core_version: RStr<'static>,
    /// The component types of the plugin, sorted by type name; the index is the constructor's
    /// `type_index`.
    pub component_types: extern "C" fn() -> RVec<FfiComponentInfo>,
    /// The metadata of one instance of type `type_index` with these parameter values (in the
    /// type's order, defaults applied): the type's, or what the type builds from them.
    pub instance_info: extern "C" fn(
        type_index: usize,
        params: RSlice<'_, FfiParamValue<'_>>,
    ) -> RResult<FfiComponentInfo, RString>,
    /// Creates an instance of type `setup.type_index`; an error (or a panic) is the message.
    pub create_component: extern "C" fn(setup: &FfiSetup<'_>) -> RResult<FfiComponentBox, RString>,
    /// Steps `objects` (instances this plugin created, of one type) in order, as the scheduler
    /// would one by one, under one `catch_unwind`. Returns the index of the instance that failed
    /// or panicked (status and message in the context), or `objects.len()` when all went well.
    pub step_batch: extern "C" fn(
        objects: RSliceMut<'_, FfiComponentBox>,
        ctx: &mut FfiStepContext<'_>,
    ) -> usize,
    /// The law types of the plugin (contact laws, wear laws, gap parametrisers), sorted by type
    /// name; the index is the constructors' `type_index`.
    pub law_types: extern "C" fn() -> RVec<FfiLawInfo>,
    /// Creates a contact law of type `setup.type_index`.
    pub create_contact_law:
        extern "C" fn(setup: &FfiLawSetup<'_>) -> RResult<FfiContactLawBox, RString>,
    /// Creates a wear law of type `setup.type_index`.
    pub create_wear_law: extern "C" fn(setup: &FfiLawSetup<'_>) -> RResult<FfiWearLawBox, RString>,
    /// Creates a gap parametriser of type `setup.type_index`.
    #[sabi(last_prefix_field)]
    pub create_gap_parametriser:
        extern "C" fn(setup: &FfiLawSetup<'_>) -> RResult<FfiGapParametriserBox, RString>,
}

impl RootModule for PluginRootRef {
    declare_root_module_statics! {PluginRootRef}
    const BASE_NAME: &'static str = "percussim_plugin";
    const NAME: &'static str = "percussim_plugin";
    const VERSION_STRINGS: VersionStrings = package_version_strings!();
}
