//! The plugin side: wraps the plugin's own `inventory` registrations behind the ABI.
//!
//! Used through [`crate::export_plugin!`]; plugin authors never call these directly.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Once, OnceLock};

use abi_stable::prefix_type::PrefixTypeTrait;
use abi_stable::sabi_trait::TD_Opaque;
use abi_stable::std_types::{RResult, RSliceMut, RStr, RString, RVec};

use super::abi::*;
use crate::network::{
    Component, ComponentKind, ComponentSetup, Domain, HydraulicPort, MechanicalPort, NodesRef,
    ParamDefault, ParamSpec, ParamValue, PortNodes, PortRole, SignalPort, StepContext,
};
use crate::registry::ComponentRegistration;

/// The registrations linked into this plugin, sorted by type name (the `type_index` order).
fn registrations() -> &'static [&'static ComponentRegistration] {
    static LIST: OnceLock<Vec<&'static ComponentRegistration>> = OnceLock::new();
    LIST.get_or_init(|| {
        let mut list: Vec<_> = inventory::iter::<ComponentRegistration>
            .into_iter()
            .collect();
        list.sort_by_key(|r| r.info.type_name);
        list
    })
}

/// Builds the root module of a plugin. Called once by the loader through the symbol
/// [`crate::export_plugin!`] emits.
#[doc(hidden)]
pub fn plugin_root(name: &'static str, version: &'static str) -> PluginRootRef {
    quiet_panics();
    PluginRoot {
        interface_version: super::EXPORTED_INTERFACE_VERSION,
        name: RStr::from_str(name),
        version: RStr::from_str(version),
        core_version: RStr::from_str(env!("CARGO_PKG_VERSION")),
        component_types,
        create_component,
        step_batch,
        law_types: super::export_laws::law_types,
        create_contact_law: super::export_laws::create_contact_law,
        create_wear_law: super::export_laws::create_wear_law,
        create_gap_parametriser: super::export_laws::create_gap_parametriser,
    }
    .leak_into_prefix()
}

/// Replaces this plugin's panic hook (the plugin's copy of `std` has its own) with a silent one:
/// every panic in plugin code is caught and reported to the host as an error value, which says
/// what the default hook would have printed.
fn quiet_panics() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| std::panic::set_hook(Box::new(|_| {})));
}

/// The text of a caught panic.
pub(super) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_string()
    }
}

pub(super) fn rstr(s: &'static str) -> RStr<'static> {
    RStr::from_str(s)
}

extern "C" fn component_types() -> RVec<FfiComponentInfo> {
    let list = catch_unwind(|| {
        registrations()
            .iter()
            .map(|r| {
                let info = r.info;
                FfiComponentInfo {
                    type_name: rstr(info.type_name),
                    kind: match info.kind {
                        ComponentKind::C => FfiKind::C,
                        ComponentKind::Q => FfiKind::Q,
                        ComponentKind::S => FfiKind::S,
                    },
                    description: rstr(info.description),
                    ports: info
                        .ports
                        .iter()
                        .map(|p| FfiPortSpec {
                            name: rstr(p.name),
                            domain: ffi_domain(p.domain),
                            role: match p.role {
                                PortRole::Power => FfiRole::Power,
                                PortRole::Read => FfiRole::Read,
                                PortRole::SignalIn => FfiRole::SignalIn,
                                PortRole::SignalOut => FfiRole::SignalOut,
                            },
                            required: p.required,
                            multi: p.multi,
                            description: rstr(p.description),
                        })
                        .collect(),
                    params: info.params.iter().map(ffi_param_spec).collect(),
                    variables: info
                        .variables
                        .iter()
                        .map(|v| FfiVariableSpec {
                            name: rstr(v.name),
                            unit: rstr(v.unit),
                            description: rstr(v.description),
                        })
                        .collect(),
                }
            })
            .collect()
    });
    list.unwrap_or_default()
}

/// A parameter declaration as it crosses the boundary.
pub(super) fn ffi_param_spec(p: &ParamSpec) -> FfiParamSpec {
    let (default_kind, default_value) = match p.default {
        ParamDefault::Real(v) => (FfiDefaultKind::Real, v),
        ParamDefault::RequiredReal => (FfiDefaultKind::RequiredReal, 0.0),
        ParamDefault::RequiredArray => (FfiDefaultKind::RequiredArray, 0.0),
    };
    FfiParamSpec {
        name: rstr(p.name),
        unit: rstr(p.unit),
        default_kind,
        default_value,
        min: p.min,
        max: p.max,
        description: rstr(p.description),
    }
}

fn ffi_domain(d: Domain) -> FfiDomain {
    match d {
        Domain::Hydraulic => FfiDomain::Hydraulic,
        Domain::Mechanical => FfiDomain::Mechanical,
        Domain::Signal => FfiDomain::Signal,
    }
}

extern "C" fn create_component(setup: &FfiSetup<'_>) -> RResult<FfiComponentBox, RString> {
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
    let Some(reg) = registrations().get(setup.type_index) else {
        return Err(format!("no component type number {}", setup.type_index));
    };
    let params: Vec<ParamValue> = setup
        .params
        .iter()
        .map(|p| {
            if p.is_array {
                ParamValue::Array(p.array.to_vec())
            } else {
                ParamValue::Real(p.real)
            }
        })
        .collect();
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
    if params.len() != reg.info.params.len() || ports.len() != reg.info.ports.len() {
        return Err(format!(
            "the host passed {} parameters and {} ports, the type declares {} and {}",
            params.len(),
            ports.len(),
            reg.info.params.len(),
            reg.info.ports.len()
        ));
    }
    let inner = (reg.factory)(&ComponentSetup {
        name: setup.name.as_str(),
        info: reg.info,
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
extern "C" fn step_batch(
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

    fn variable(&self, index: usize, nodes: &FfiNodesRef) -> f64 {
        if self.poisoned {
            return f64::NAN;
        }
        // SAFETY: the host passes the raw parts of a live shared node view.
        let view: NodesRef<'_> = unsafe { nodes.as_nodes_ref() };
        catch_unwind(AssertUnwindSafe(|| self.inner.variable(index, &view))).unwrap_or(f64::NAN)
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
