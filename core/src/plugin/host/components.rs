//! The host side of plugin components: a component type of a loaded plugin
//! ([`PluginType`], a [`ComponentType`]), its single instances ([`PluginComponent`]) and its
//! batches ([`PluginBatch`]: consecutive instances of one type stepped in one plugin call).

use std::sync::Arc;

use abi_stable::std_types::{ROption, RSlice, RSliceMut, RStr, RString};

use crate::network::{
    Component, ComponentBatch, ComponentInfo, ComponentSetup, ComponentType, NodesRef, ParamValue,
    PortNodes, StepContext, VariableId,
};
use crate::plugin::abi::*;
use crate::plugin::ffi::*;

/// One component type of a loaded plugin: what the registry calls to describe and create its
/// instances.
pub struct PluginType {
    pub(super) root: PluginRootRef,
    pub(super) index: usize,
    /// The plugin file (for messages).
    pub file: Arc<str>,
    /// The type's metadata (converted once, owned).
    pub info: Arc<ComponentInfo>,
}

impl std::fmt::Debug for PluginType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginType")
            .field("file", &self.file)
            .field("type_name", &self.info.type_name)
            .finish()
    }
}

/// Calls `f` with the setup as it crosses the boundary.
fn with_ffi_setup<R>(
    index: usize,
    setup: &ComponentSetup<'_>,
    f: impl FnOnce(&FfiSetup<'_>) -> R,
) -> R {
    let params: Vec<FfiParamValue<'_>> = setup.params.iter().map(FfiParamValue::new).collect();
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
    f(&FfiSetup {
        type_index: index,
        name: RStr::from_str(setup.name),
        params: RSlice::from_slice(&params),
        ports: RSlice::from_slice(&ports),
        dt: setup.dt,
    })
}

impl PluginType {
    /// Creates one object in the plugin.
    fn create_object(&self, setup: &ComponentSetup<'_>) -> Result<FfiComponentBox, String> {
        with_ffi_setup(self.index, setup, |ffi| {
            (self.root.create_component())(ffi)
                .into_result()
                .map_err(RString::into_string)
        })
    }

    fn handle(&self) -> Handle {
        Handle {
            message: RString::new(),
            file: self.file.clone(),
            type_name: self.info.type_name.to_string(),
        }
    }
}

impl ComponentType for PluginType {
    fn info(&self) -> &Arc<ComponentInfo> {
        &self.info
    }

    fn instance_info(&self, params: &[ParamValue]) -> Result<Arc<ComponentInfo>, String> {
        let values: Vec<FfiParamValue<'_>> = params.iter().map(FfiParamValue::new).collect();
        let ffi = (self.root.instance_info())(self.index, RSlice::from_slice(&values))
            .into_result()
            .map_err(RString::into_string)?;
        Ok(Arc::new(ffi.to_info()))
    }

    fn create(&self, setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
        Ok(Box::new(PluginComponent {
            object: self.create_object(setup)?,
            handle: self.handle(),
        }))
    }

    fn batches(&self) -> bool {
        true
    }

    fn create_batch(
        &self,
        setups: &[ComponentSetup<'_>],
    ) -> Result<Box<dyn ComponentBatch>, (usize, String)> {
        let objects = setups
            .iter()
            .enumerate()
            .map(|(k, s)| self.create_object(s).map_err(|e| (k, e)))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Box::new(PluginBatch {
            objects,
            root: self.root,
            handle: self.handle(),
        }))
    }
}

/// What a host-side handle keeps besides the plugin object(s).
struct Handle {
    /// The failure slot the plugin writes into (empty; no allocation on the good path).
    message: RString,
    file: Arc<str>,
    type_name: String,
}

impl Handle {
    /// The message of a failed call (taken from the slot).
    fn report(&mut self, status: FfiStatus) -> String {
        let message = std::mem::take(&mut self.message).into_string();
        match status {
            FfiStatus::Panicked => format!(
                "panic in plugin {}, component type {}: {message}",
                self.file, self.type_name
            ),
            _ => message,
        }
    }

    /// Runs `call` on a context over `ctx`'s nodes; the error of a failed call.
    #[inline(always)]
    fn call(
        &mut self,
        ctx: &mut StepContext<'_>,
        call: impl FnOnce(&mut FfiStepContext<'_>),
    ) -> Result<(), String> {
        let mut ffi = FfiStepContext {
            time: ctx.time,
            dt: ctx.dt,
            nodes: FfiNodes::new(ctx.nodes),
            status: FfiStatus::Ok,
            message: &mut self.message,
        };
        call(&mut ffi);
        match ffi.status {
            FfiStatus::Ok => Ok(()),
            status => Err(self.report(status)),
        }
    }
}

fn notes_of(object: &FfiComponentBox) -> Vec<String> {
    object
        .notes()
        .into_iter()
        .map(RString::into_string)
        .collect()
}

fn bind(object: &FfiComponentBox, name: &str) -> Option<VariableId> {
    match object.bind_variable(RStr::from_str(name)) {
        ROption::RSome(id) => Some(VariableId(id)),
        ROption::RNone => None,
    }
}

/// A host-side handle on one component instance living in a plugin.
pub struct PluginComponent {
    object: FfiComponentBox,
    handle: Handle,
}

impl Component for PluginComponent {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let object = &mut self.object;
        self.handle.call(ctx, |ffi| object.initialize(ffi))
    }

    #[inline]
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let object = &mut self.object;
        if let Err(message) = self.handle.call(ctx, |ffi| object.step(ffi)) {
            ctx.fail(message);
        }
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        bind(&self.object, name)
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        self.object.read_variable(id.0, &FfiNodesRef::new(nodes))
    }

    fn notes(&self) -> Vec<String> {
        notes_of(&self.object)
    }

    fn finalize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let object = &mut self.object;
        self.handle.call(ctx, |ffi| object.finalize(ffi))
    }
}

/// Consecutive instances of one plugin type stepped in one plugin call per step
/// (`PluginRoot::step_batch`: one crossing, one `catch_unwind`), in order; the results are
/// those of stepping them one by one, and a failure is traced to the instance that failed.
pub struct PluginBatch {
    objects: Vec<FfiComponentBox>,
    root: PluginRootRef,
    handle: Handle,
}

impl ComponentBatch for PluginBatch {
    fn len(&self) -> usize {
        self.objects.len()
    }

    fn initialize(&mut self, k: usize, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let object = &mut self.objects[k];
        self.handle.call(ctx, |ffi| object.initialize(ffi))
    }

    #[inline]
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let objects = &mut self.objects;
        let step_batch = self.root.step_batch();
        let mut failed = 0;
        let result = self.handle.call(ctx, |ffi| {
            failed = step_batch(RSliceMut::from_mut_slice(objects), ffi);
        });
        if let Err(message) = result {
            // The batch's members are numbered consecutively in the stage from its first.
            ctx.current.1 += failed.min(objects.len() - 1);
            ctx.fail(message);
        }
    }

    fn bind_variable(&self, k: usize, name: &str) -> Option<VariableId> {
        bind(&self.objects[k], name)
    }

    #[inline]
    fn read_variable(&self, k: usize, id: VariableId, nodes: &NodesRef) -> f64 {
        self.objects[k].read_variable(id.0, &FfiNodesRef::new(nodes))
    }

    fn notes(&self, k: usize) -> Vec<String> {
        notes_of(&self.objects[k])
    }

    fn finalize(&mut self, k: usize, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let object = &mut self.objects[k];
        self.handle.call(ctx, |ffi| object.finalize(ffi))
    }
}
