//! The host side: opening a plugin library, checking it, and adding its types to a registry.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use abi_stable::library::{lib_header_from_path, LibHeader};
use abi_stable::std_types::{RSlice, RSliceMut, RStr, RString};

use super::abi::*;
use super::load_laws::PluginLawType;
use super::{INTERFACE_SYMBOL, PLUGIN_INTERFACE_VERSION};
use crate::network::{
    Component, ComponentInfo, ComponentKind, ComponentSetup, Domain, NodesRef, ParamDefault,
    ParamSpec, ParamValue, PortNodes, PortRole, PortSpec, StepContext, VariableSpec,
};
use crate::registry::{Factory, LawFactory, NameClash, Origin, Registry};

/// Why a plugin could not be loaded. `Display` gives the short message for a user.
#[derive(Debug, thiserror::Error)]
pub enum PluginError {
    /// The file is not a loadable library (missing, not ELF, wrong architecture, ...).
    #[error("cannot load `{file}`: {message}")]
    NotLoadable {
        /// The file.
        file: String,
        /// What the dynamic loader said.
        message: String,
    },
    /// A library without the `PERCUSSIM_PLUGIN_INTERFACE` symbol.
    #[error("`{file}` is not a percussim plugin (no PERCUSSIM_PLUGIN_INTERFACE symbol)")]
    NotAPlugin {
        /// The file.
        file: String,
    },
    /// A plugin built against another interface version.
    #[error(
        "`{file}` was built against percussim plugin interface v{found}; this program expects \
         v{expected}. Rebuild the plugin against percussim-core {core_version}."
    )]
    InterfaceMismatch {
        /// The file.
        file: String,
        /// The plugin's interface version.
        found: u32,
        /// This program's interface version.
        expected: u32,
        /// This program's percussim-core version.
        core_version: &'static str,
    },
    /// The interface numbers agree but `abi_stable`'s layout or version check failed.
    #[error(
        "`{file}` does not match this program's plugin ABI although both say interface v{expected} \
         (layout check failed). Rebuild the plugin against percussim-core {core_version}; run with \
         --verbose for the layout report."
    )]
    Incompatible {
        /// The file.
        file: String,
        /// The interface version both claim.
        expected: u32,
        /// This program's percussim-core version.
        core_version: &'static str,
        /// `abi_stable`'s full report (long; show it on request only).
        details: String,
    },
    /// A type name of the plugin is taken.
    #[error(transparent)]
    NameClash(#[from] NameClash),
    /// `PERCUSSIM_PLUGIN_PATH` names something that is not a readable directory.
    #[error("PERCUSSIM_PLUGIN_PATH names `{dir}`, which cannot be read: {message}")]
    BadSearchPath {
        /// The entry.
        dir: String,
        /// What went wrong.
        message: String,
    },
}

impl PluginError {
    /// The long report behind the short message, if any (`--verbose`).
    pub fn details(&self) -> Option<&str> {
        match self {
            PluginError::Incompatible { details, .. } => Some(details),
            _ => None,
        }
    }
}

/// What was loaded from one plugin library.
#[derive(Clone, Debug)]
pub struct LoadedPlugin {
    /// The file (canonical path).
    pub path: PathBuf,
    /// The plugin's name.
    pub name: String,
    /// The plugin's version.
    pub version: String,
    /// The component types it added.
    pub component_types: Vec<&'static str>,
    /// The law types (contact laws, wear laws, gap parametrisers) it added.
    pub law_types: Vec<&'static str>,
}

/// One component type of a loaded plugin: what the registry's [`Factory::Plugin`] calls.
pub struct PluginType {
    root: PluginRootRef,
    index: usize,
    /// The plugin file (for messages).
    pub file: &'static str,
    /// The type's metadata (converted once, leaked).
    pub info: &'static ComponentInfo,
}

impl std::fmt::Debug for PluginType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginType")
            .field("file", &self.file)
            .field("type_name", &self.info.type_name)
            .finish()
    }
}

impl PluginType {
    /// Creates an instance in the plugin.
    pub fn create(&self, setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
        let params: Vec<FfiParamValue<'_>> = setup
            .params
            .iter()
            .map(|p| match p {
                ParamValue::Real(v) => FfiParamValue {
                    is_array: false,
                    real: *v,
                    array: RSlice::from_slice(&[]),
                },
                ParamValue::Array(v) => FfiParamValue {
                    is_array: true,
                    real: 0.0,
                    array: RSlice::from_slice(v),
                },
            })
            .collect();
        // Node indices as plain u32 (the handles are `repr(transparent)` over u32).
        let indices: Vec<(FfiDomain, bool, Vec<u32>)> = setup
            .ports
            .iter()
            .map(|p| match p {
                PortNodes::Hydraulic(v) => {
                    (FfiDomain::Hydraulic, true, v.iter().map(|h| h.0).collect())
                }
                PortNodes::Mechanical(v) => {
                    (FfiDomain::Mechanical, true, v.iter().map(|m| m.0).collect())
                }
                PortNodes::Signal(s) => (
                    FfiDomain::Signal,
                    s.is_some(),
                    s.iter().map(|s| s.0).collect(),
                ),
            })
            .collect();
        let ports: Vec<FfiPortNodes<'_>> = indices
            .iter()
            .map(|(domain, connected, nodes)| FfiPortNodes {
                domain: *domain,
                connected: *connected,
                nodes: RSlice::from_slice(nodes),
            })
            .collect();
        let ffi = FfiSetup {
            type_index: self.index,
            name: RStr::from_str(setup.name),
            params: RSlice::from_slice(&params),
            ports: RSlice::from_slice(&ports),
            dt: setup.dt,
        };
        match (self.root.create_component())(&ffi).into_result() {
            Ok(object) => Ok(Box::new(PluginComponent {
                slot: Slot::Own(object),
                message: RString::new(),
                root: self.root,
                file: self.file,
                info: self.info,
            })),
            Err(message) => Err(message.into_string()),
        }
    }
}

/// A host-side handle on a component instance living in a plugin.
struct PluginComponent {
    slot: Slot,
    /// The failure slot the plugin writes into (empty; no allocation on the good path).
    message: RString,
    root: PluginRootRef,
    file: &'static str,
    /// The type's metadata (one leaked record per plugin type: its address identifies the type).
    info: &'static ComponentInfo,
}

/// Where the plugin object of a [`PluginComponent`] lives.
enum Slot {
    /// In the handle; stepped on its own.
    Own(FfiComponentBox),
    /// First of a run of same-type instances: it owns the run's objects (its own first) and steps
    /// them all in one plugin call ([`PluginRoot::step_batch`]).
    Leader(Batch),
    /// In a run: its object lives in the leader's array; its own `step` does nothing.
    Member(*mut FfiComponentBox),
    /// Transiently, while a run is formed.
    Moving,
}

/// The objects of a run, allocated once (`Box<[_]>` turned into a raw pointer so that the
/// members' pointers into it stay valid whatever happens to the leader's handle).
struct Batch {
    objects: *mut FfiComponentBox,
    len: usize,
}

impl Drop for Batch {
    fn drop(&mut self) {
        // SAFETY: `objects`/`len` come from `Box::into_raw` of a boxed slice in `batch_run`.
        unsafe {
            drop(Box::from_raw(std::ptr::slice_from_raw_parts_mut(
                self.objects,
                self.len,
            )))
        };
    }
}

// SAFETY: the raw pointers point into the leader's allocation, which lives in the same network
// as the members and moves between threads with it; the objects themselves are `Send`.
unsafe impl Send for Slot {}

impl PluginComponent {
    fn object(&self) -> &FfiComponentBox {
        match &self.slot {
            Slot::Own(o) => o,
            // SAFETY: the first object of the leader's array is its own.
            Slot::Leader(b) => unsafe { &*b.objects },
            // SAFETY: the leader's array outlives the members (same network, dropped together,
            // members never touch it on drop); no step runs while `&self` is held.
            Slot::Member(p) => unsafe { &**p },
            Slot::Moving => unreachable!("a plugin object is moving into a batch"),
        }
    }

    fn object_mut(&mut self) -> &mut FfiComponentBox {
        match &mut self.slot {
            Slot::Own(o) => o,
            // SAFETY: as in `object`, exclusively borrowed through `&mut self`.
            Slot::Leader(b) => unsafe { &mut *b.objects },
            // SAFETY: as in `object`.
            Slot::Member(p) => unsafe { &mut **p },
            Slot::Moving => unreachable!("a plugin object is moving into a batch"),
        }
    }

    fn report(&mut self, status: FfiStatus) -> String {
        let message = std::mem::take(&mut self.message).into_string();
        match status {
            FfiStatus::Panicked => format!(
                "panic in plugin {}, component type {}: {message}",
                self.file, self.info.type_name
            ),
            _ => message,
        }
    }
}

impl Component for PluginComponent {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let nodes = FfiNodes::new(ctx.nodes);
        let mut message = std::mem::take(&mut self.message);
        let mut ffi = FfiStepContext {
            time: ctx.time,
            dt: ctx.dt,
            nodes,
            status: FfiStatus::Ok,
            message: &mut message,
        };
        self.object_mut().initialize(&mut ffi);
        let status = ffi.status;
        self.message = message;
        match status {
            FfiStatus::Ok => Ok(()),
            status => Err(self.report(status)),
        }
    }

    #[inline]
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let mut ffi = FfiStepContext {
            time: ctx.time,
            dt: ctx.dt,
            nodes: FfiNodes::new(ctx.nodes),
            status: FfiStatus::Ok,
            message: &mut self.message,
        };
        match &mut self.slot {
            Slot::Own(object) => {
                object.step(&mut ffi);
            }
            Slot::Leader(batch) => {
                // SAFETY: the run's array, exclusively ours during the step.
                let objects = unsafe { std::slice::from_raw_parts_mut(batch.objects, batch.len) };
                let failed = (self.root.step_batch())(RSliceMut::from_mut_slice(objects), &mut ffi);
                if ffi.status != FfiStatus::Ok {
                    // The scheduler numbers the run's instances consecutively from the leader.
                    ctx.current.1 += failed.min(batch.len - 1);
                }
            }
            Slot::Member(_) | Slot::Moving => return,
        }
        let status = ffi.status;
        if status != FfiStatus::Ok {
            let message = self.report(status);
            ctx.fail(message);
        }
    }

    fn variable(&self, index: usize, nodes: &NodesRef) -> f64 {
        self.object().variable(index, &FfiNodesRef::new(nodes))
    }

    fn notes(&self) -> Vec<String> {
        self.object()
            .notes()
            .into_iter()
            .map(RString::into_string)
            .collect()
    }

    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(self)
    }
}

/// Whether [`batch_plugin_runs`] forms runs (the default); benchmarks switch it off to measure
/// the one-call-per-instance path.
static BATCHING: AtomicBool = AtomicBool::new(true);

/// Switches the batching of plugin runs at assembly on or off (for benchmarks and tests; it is
/// read when a network is assembled, never in the step loop).
pub fn set_plugin_batching(enabled: bool) {
    BATCHING.store(enabled, Ordering::Relaxed);
}

/// Turns every run of two or more consecutive instances of one plugin type in `list` into a
/// batch: the first instance steps them all, in the same order, in one plugin call (one
/// `catch_unwind`, one crossing), the others' `step` does nothing. Results are those of stepping
/// them one by one; a failure is still traced to the instance that failed.
///
/// Returns the indices the scheduler must call, in order: every index except the batches'
/// members ([`crate::network::Network::stepped`]).
pub fn batch_plugin_runs(list: &mut [Box<dyn Component>]) -> Vec<u32> {
    let mut stepped: Vec<u32> = (0..list.len() as u32).collect();
    if !BATCHING.load(Ordering::Relaxed) {
        return stepped;
    }
    let key = |c: &mut Box<dyn Component>| {
        c.as_any_mut()
            .and_then(|a| a.downcast_mut::<PluginComponent>())
            .filter(|p| matches!(p.slot, Slot::Own(_)))
            .map(|p| p.info as *const ComponentInfo)
    };
    let mut start = 0;
    while start < list.len() {
        let Some(k) = key(&mut list[start]) else {
            start += 1;
            continue;
        };
        let mut end = start + 1;
        while end < list.len() && key(&mut list[end]) == Some(k) {
            end += 1;
        }
        if end - start >= 2 {
            batch_run(&mut list[start..end]);
            let members = (start as u32 + 1)..(end as u32);
            stepped.retain(|i| !members.contains(i));
        }
        start = end;
    }
    stepped
}

/// Moves the objects of `run` (plugin instances of one type) into one array owned by the first.
fn batch_run(run: &mut [Box<dyn Component>]) {
    let handle = |c: &mut Box<dyn Component>| -> *mut PluginComponent {
        c.as_any_mut()
            .and_then(|a| a.downcast_mut::<PluginComponent>())
            .expect("a run holds plugin components only")
    };
    let mut objects = Vec::with_capacity(run.len());
    for c in run.iter_mut() {
        // SAFETY: a fresh exclusive reference from `handle`, used at once.
        let p = unsafe { &mut *handle(c) };
        match std::mem::replace(&mut p.slot, Slot::Moving) {
            Slot::Own(o) => objects.push(o),
            _ => unreachable!("runs are formed from unbatched instances"),
        }
    }
    let len = objects.len();
    let objects = Box::into_raw(objects.into_boxed_slice()) as *mut FfiComponentBox;
    for (k, c) in run.iter_mut().enumerate() {
        // SAFETY: as above.
        let p = unsafe { &mut *handle(c) };
        p.slot = if k == 0 {
            Slot::Leader(Batch { objects, len })
        } else {
            // SAFETY: `k < len`, inside the array.
            Slot::Member(unsafe { objects.add(k) })
        };
    }
}

pub(super) fn leak_str(s: RStr<'static>) -> &'static str {
    // The plugin's static strings live as long as the (never unloaded) library.
    s.as_str()
}

/// A parameter declaration from a plugin.
pub(super) fn convert_param(p: &FfiParamSpec) -> ParamSpec {
    ParamSpec {
        name: leak_str(p.name),
        unit: leak_str(p.unit),
        default: match p.default_kind {
            FfiDefaultKind::Real => ParamDefault::Real(p.default_value),
            FfiDefaultKind::RequiredReal => ParamDefault::RequiredReal,
            FfiDefaultKind::RequiredArray => ParamDefault::RequiredArray,
        },
        min: p.min,
        max: p.max,
        description: leak_str(p.description),
        // The plugin ABI does not carry the flag yet: a plugin's parameters cannot be driven.
        drivable: false,
    }
}

/// Converts a plugin's metadata to the host's `&'static` form (leaked: plugins stay loaded).
fn convert_info(ffi: &FfiComponentInfo) -> &'static ComponentInfo {
    let domain = |d: FfiDomain| match d {
        FfiDomain::Hydraulic => Domain::Hydraulic,
        FfiDomain::Mechanical => Domain::Mechanical,
        FfiDomain::Signal => Domain::Signal,
    };
    let ports: Vec<PortSpec> = ffi
        .ports
        .iter()
        .map(|p| PortSpec {
            name: leak_str(p.name),
            domain: domain(p.domain),
            role: match p.role {
                FfiRole::Power => PortRole::Power,
                FfiRole::Read => PortRole::Read,
                FfiRole::SignalIn => PortRole::SignalIn,
                FfiRole::SignalOut => PortRole::SignalOut,
            },
            required: p.required,
            multi: p.multi,
            description: leak_str(p.description),
        })
        .collect();
    let params: Vec<ParamSpec> = ffi.params.iter().map(convert_param).collect();
    let variables: Vec<VariableSpec> = ffi
        .variables
        .iter()
        .map(|v| VariableSpec {
            name: leak_str(v.name),
            unit: leak_str(v.unit),
            description: leak_str(v.description),
        })
        .collect();
    Box::leak(Box::new(ComponentInfo {
        type_name: leak_str(ffi.type_name),
        kind: match ffi.kind {
            FfiKind::C => ComponentKind::C,
            FfiKind::Q => ComponentKind::Q,
            FfiKind::S => ComponentKind::S,
        },
        description: leak_str(ffi.description),
        ports: ports.leak(),
        params: params.leak(),
        variables: variables.leak(),
    }))
}

/// Opens `path`, checks its interface version (a plain symbol) and then its layout
/// (`abi_stable`), and returns its root module. The library is never unloaded.
fn open(path: &Path) -> Result<(PluginRootRef, String), PluginError> {
    let file = path.display().to_string();
    let canonical = std::fs::canonicalize(path).map_err(|e| PluginError::NotLoadable {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let file = canonical.display().to_string();
    // SAFETY: loading a library runs its initialisers; plugins are trusted code by design.
    let library =
        unsafe { libloading::Library::new(&canonical) }.map_err(|e| PluginError::NotLoadable {
            file: file.clone(),
            message: dl_message(&e, &canonical),
        })?;
    // SAFETY: the symbol, when present, is the `u32` static `export_plugin!` emits.
    let found = unsafe {
        match library.get::<*const u32>(INTERFACE_SYMBOL) {
            Ok(symbol) => **symbol,
            Err(_) => return Err(PluginError::NotAPlugin { file }),
        }
    };
    // Plugins are never unloaded: their code and static data back the registry's entries.
    std::mem::forget(library);
    if found != PLUGIN_INTERFACE_VERSION {
        return Err(PluginError::InterfaceMismatch {
            file,
            found,
            expected: PLUGIN_INTERFACE_VERSION,
            core_version: env!("CARGO_PKG_VERSION"),
        });
    }
    let incompatible = |details: String| PluginError::Incompatible {
        file: file.clone(),
        expected: PLUGIN_INTERFACE_VERSION,
        core_version: env!("CARGO_PKG_VERSION"),
        details,
    };
    let header: &'static LibHeader =
        lib_header_from_path(&canonical).map_err(|e| incompatible(e.to_string()))?;
    let root = header
        .init_root_module::<PluginRootRef>()
        .map_err(|e| incompatible(e.to_string()))?;
    Ok((root, file))
}

/// The loader's message, without the path `dlerror` puts in front of it.
fn dl_message(e: &libloading::Error, path: &Path) -> String {
    use std::error::Error;
    let message = e
        .source()
        .map(|s| s.to_string())
        .unwrap_or_else(|| e.to_string());
    let prefix = format!("{}: ", path.display());
    message
        .strip_prefix(&prefix)
        .map(str::to_string)
        .unwrap_or(message)
}

/// Loads the plugin at `path` and adds its component and law types to `registry`.
///
/// Nothing is added when any of its type names is taken (the error names both origins).
pub fn load_plugin(registry: &mut Registry, path: &Path) -> Result<LoadedPlugin, PluginError> {
    let (root, file) = open(path)?;
    let file: &'static str = Box::leak(file.into_boxed_str());
    let origin = Origin::Plugin(file.to_string());
    let types = (root.component_types())();
    let laws = (root.law_types())();
    let names = types
        .iter()
        .map(|t| t.type_name.as_str())
        .chain(laws.iter().map(|l| l.type_name.as_str()));
    for name in names {
        registry.check_free(name, &origin)?;
    }
    let mut names = Vec::new();
    for (index, t) in types.iter().enumerate() {
        let info = convert_info(t);
        let plugin_type = Arc::new(PluginType {
            root,
            index,
            file,
            info,
        });
        registry.add_factory(info, Factory::Plugin(plugin_type), origin.clone())?;
        names.push(info.type_name);
    }
    let mut law_names = Vec::new();
    for (index, l) in laws.iter().enumerate() {
        let law = PluginLawType::new(root, index, file, l);
        let info = law.info;
        registry.add_law(info, LawFactory::Plugin(Arc::new(law)), origin.clone())?;
        law_names.push(info.type_name);
    }
    Ok(LoadedPlugin {
        path: PathBuf::from(file),
        name: root.name().to_string(),
        version: root.version().to_string(),
        component_types: names,
        law_types: law_names,
    })
}

/// The plugin files named by `PERCUSSIM_PLUGIN_PATH` (a `:`-separated list of directories):
/// every `*.so` in each, sorted by name within a directory. Unset or empty: none.
pub fn plugins_from_env() -> Result<Vec<PathBuf>, PluginError> {
    match std::env::var_os(super::PLUGIN_PATH_VAR) {
        Some(value) => plugins_in_search_path(&value.to_string_lossy()),
        None => Ok(Vec::new()),
    }
}

/// The `*.so` files in a `:`-separated list of directories (empty entries are skipped).
pub fn plugins_in_search_path(search_path: &str) -> Result<Vec<PathBuf>, PluginError> {
    let mut files = Vec::new();
    for dir in search_path.split(':').filter(|d| !d.is_empty()) {
        let bad = |e: std::io::Error| PluginError::BadSearchPath {
            dir: dir.to_string(),
            message: e.to_string(),
        };
        let mut here: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(bad)?
            .filter_map(|entry| entry.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "so"))
            .collect();
        here.sort();
        files.extend(here);
    }
    Ok(files)
}
