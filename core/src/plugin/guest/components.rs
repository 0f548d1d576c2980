//! The guest side of plugin components: the plugin's own `inventory` component registrations
//! behind the ABI ([`crate::plugin::abi`]).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use abi_stable::sabi_trait::TD_Opaque;
use abi_stable::std_types::{ROption, RResult, RSlice, RSliceMut, RStr, RString, RVec};

use crate::network::{
    BuiltinType, Component, ComponentInfo, ComponentSetup, ComponentType, HydraulicPort,
    MechanicalPort, NodesRef, ParamValue, PortNodes, SignalPort, StepContext, VariableId,
};
use crate::plugin::abi::*;
use crate::plugin::ffi::*;
use crate::registry::ComponentRegistration;

/// The types linked into this plugin, sorted by type name (the `type_index` order).
fn registrations() -> &'static [BuiltinType] {
    static LIST: OnceLock<Vec<BuiltinType>> = OnceLock::new();
    LIST.get_or_init(|| {
        let mut list: Vec<&ComponentRegistration> = inventory::iter::<ComponentRegistration>
            .into_iter()
            .collect();
        list.sort_by_key(|r| r.info.type_name);
        list.into_iter().map(|r| r.component_type()).collect()
    })
}

pub(super) extern "C" fn component_types() -> RVec<FfiComponentInfo> {
    catch_unwind(|| {
        registrations()
            .iter()
            .map(|t| FfiComponentInfo::new(t.info()))
            .collect()
    })
    .unwrap_or_default()
}

/// The metadata of one instance of type `type_index` (see `PluginRoot::instance_info`).
pub(super) extern "C" fn instance_info(
    type_index: usize,
    params: RSlice<'_, FfiParamValue<'_>>,
) -> RResult<FfiComponentInfo, RString> {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let params: Vec<ParamValue> = params.iter().map(FfiParamValue::to_value).collect();
        described(type_index, &params).map(|(_, info)| FfiComponentInfo::new(&info))
    }));
    match result {
        Ok(Ok(info)) => RResult::ROk(info),
        Ok(Err(message)) => RResult::RErr(RString::from(message)),
        Err(payload) => RResult::RErr(RString::from(format!(
            "panic while describing the component: {}",
            panic_message(&*payload)
        ))),
    }
}

/// Type `type_index` and its metadata for an instance with `params`.
fn described(
    type_index: usize,
    params: &[ParamValue],
) -> Result<(&'static BuiltinType, std::sync::Arc<ComponentInfo>), String> {
    let Some(ty) = registrations().get(type_index) else {
        return Err(format!("no component type number {type_index}"));
    };
    if params.len() != ty.info().params.len() {
        return Err(format!(
            "the host passed {} parameters, the type declares {}",
            params.len(),
            ty.info().params.len()
        ));
    }
    Ok((ty, ty.instance_info(params)?))
}

pub(super) extern "C" fn create_component(
    setup: &FfiSetup<'_>,
) -> RResult<FfiComponentBox, RString> {
    let result = catch_unwind(AssertUnwindSafe(|| create_inner(setup)));
    match result {
        Ok(Ok(component)) => RResult::ROk(component),
        Ok(Err(message)) => RResult::RErr(RString::from(message)),
        Err(payload) => RResult::RErr(RString::from(format!(
            "panic while creating the component: {}",
            panic_message(&*payload)
        ))),
    }
}

fn create_inner(setup: &FfiSetup<'_>) -> Result<FfiComponentBox, String> {
    let params: Vec<ParamValue> = setup.params.iter().map(FfiParamValue::to_value).collect();
    let (ty, info) = described(setup.type_index, &params)?;
    let ports: Vec<PortNodes> = setup
        .ports
        .iter()
        .map(|p| match p.domain {
            FfiDomain::Hydraulic => {
                PortNodes::Hydraulic(p.nodes.iter().map(|&i| HydraulicPort(i)).collect())
            }
            FfiDomain::Mechanical => {
                PortNodes::Mechanical(p.nodes.iter().map(|&i| MechanicalPort(i)).collect())
            }
            FfiDomain::Signal => PortNodes::Signal(
                p.connected
                    .then(|| p.nodes.first().map(|&i| SignalPort(i)))
                    .flatten(),
            ),
        })
        .collect();
    if ports.len() != info.ports.len() {
        return Err(format!(
            "the host passed {} ports, the instance declares {}",
            ports.len(),
            info.ports.len()
        ));
    }
    let inner = ty.create(&ComponentSetup {
        name: setup.name.as_str(),
        info: &info,
        params: &params,
        ports: &ports,
        dt: setup.dt,
        // The plugin ABI does not carry driven parameters yet (see `ParamSpec::drivable`).
        drives: &[],
    })?;
    Ok(FfiComponent_TO::from_value(
        Wrapped {
            inner,
            poisoned: false,
        },
        TD_Opaque,
    ))
}

/// Steps a batch of this plugin's instances of one type: see [`PluginRoot::step_batch`].
pub(super) extern "C" fn step_batch(
    mut objects: RSliceMut<'_, FfiComponentBox>,
    ctx: &mut FfiStepContext<'_>,
) -> usize {
    let (raw, time, dt) = (ctx.nodes, ctx.time, ctx.dt);
    let objects = objects.as_mut_slice();
    let mut current = 0;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the host passes the raw parts of its live, exclusively borrowed node view.
        let mut nodes = unsafe { raw.as_nodes() };
        // One context for the whole run, as the host scheduler uses one for all components.
        let mut sc = StepContext::new(time, dt, &mut nodes);
        for (k, object) in objects.iter_mut().enumerate() {
            current = k;
            // SAFETY: the host batches only instances of one type of this plugin, all created by
            // `create_inner` as `Wrapped`.
            let w = unsafe { object.obj.unchecked_downcast_as_mut::<Wrapped>() };
            w.inner.step(&mut sc);
            if sc.has_failed() {
                return sc.take_failure().map(|(_, _, message)| message);
            }
        }
        None
    }));
    match result {
        Ok(None) => objects.len(),
        Ok(Some(message)) => {
            ctx.status = FfiStatus::Failed;
            *ctx.message = RString::from(message);
            current
        }
        Err(payload) => {
            // SAFETY: as above.
            unsafe { objects[current].obj.unchecked_downcast_as_mut::<Wrapped>() }.poisoned = true;
            ctx.status = FfiStatus::Panicked;
            *ctx.message = RString::from(panic_message(&*payload));
            current
        }
    }
}

/// A plugin component behind the ABI: rebuilds the node views and calls the ordinary
/// [`Component`] methods, catching panics.
struct Wrapped {
    inner: Box<dyn Component>,
    /// Set after a panic: the state may be broken, `variable` answers NaN from then on.
    poisoned: bool,
}

impl Wrapped {
    /// Runs `f` with a [`StepContext`] over the context's nodes; reports a failure or panic.
    #[inline(always)]
    fn with_context(
        &mut self,
        ctx: &mut FfiStepContext<'_>,
        f: impl FnOnce(&mut dyn Component, &mut StepContext<'_>) -> Option<String>,
    ) {
        // SAFETY: the host passes the raw parts of its live, exclusively borrowed node view.
        let mut nodes = unsafe { ctx.nodes.as_nodes() };
        let (time, dt) = (ctx.time, ctx.dt);
        let inner = &mut *self.inner;
        let result = catch_unwind(AssertUnwindSafe(|| {
            let mut sc = StepContext::new(time, dt, &mut nodes);
            let early = f(inner, &mut sc);
            early.or_else(|| sc.take_failure().map(|(_, _, message)| message))
        }));
        match result {
            Ok(None) => {}
            Ok(Some(message)) => {
                ctx.status = FfiStatus::Failed;
                *ctx.message = RString::from(message);
            }
            Err(payload) => {
                self.poisoned = true;
                ctx.status = FfiStatus::Panicked;
                *ctx.message = RString::from(panic_message(&*payload));
            }
        }
    }
}

impl FfiComponent for Wrapped {
    fn initialize(&mut self, ctx: &mut FfiStepContext<'_>) {
        self.with_context(ctx, |c, sc| c.initialize(sc).err());
    }

    #[inline]
    fn step(&mut self, ctx: &mut FfiStepContext<'_>) {
        self.with_context(ctx, |c, sc| {
            c.step(sc);
            None
        });
    }

    fn bind_variable(&self, name: RStr<'_>) -> ROption<u32> {
        if self.poisoned {
            return ROption::RNone;
        }
        catch_unwind(AssertUnwindSafe(|| self.inner.bind_variable(name.as_str())))
            .ok()
            .flatten()
            .map(|id| id.0)
            .into()
    }

    fn read_variable(&self, id: u32, nodes: &FfiNodesRef) -> f64 {
        if self.poisoned {
            return f64::NAN;
        }
        // SAFETY: the host passes the raw parts of a live shared node view.
        let view: NodesRef<'_> = unsafe { nodes.as_nodes_ref() };
        catch_unwind(AssertUnwindSafe(|| {
            self.inner.read_variable(VariableId(id), &view)
        }))
        .unwrap_or(f64::NAN)
    }

    fn finalize(&mut self, ctx: &mut FfiStepContext<'_>) {
        self.with_context(ctx, |c, sc| c.finalize(sc).err());
    }

    fn notes(&self) -> RVec<RString> {
        catch_unwind(AssertUnwindSafe(|| {
            self.inner
                .notes()
                .into_iter()
                .map(RString::from)
                .collect::<RVec<_>>()
        }))
        .unwrap_or_else(|payload| {
            RVec::from(vec![RString::from(format!(
                "panic while listing notes: {}",
                panic_message(&*payload)
            ))])
        })
    }
}
