//! The pieces of the plugin ABI that the component and the law interfaces share: declarations
//! (kinds, domains, parameter and port specs, metadata), node views as raw parts, call status,
//! parameter values, and their conversions to and from the SDK's types. Both sides of the
//! boundary (guest and host) use them.
//!
//! Everything here crosses the library boundary. A change to any of these types (or to the node
//! records they mirror) is an interface change: bump [`super::PLUGIN_INTERFACE_VERSION`].

use std::borrow::Cow;
use std::mem::{align_of, offset_of, size_of};

use abi_stable::std_types::{RSlice, RStr, RString, RVec};
use abi_stable::StableAbi;

use crate::network::{
    ComponentInfo, ComponentKind, Domain, HydraulicNode, MechanicalNode, Nodes, NodesRef,
    ParamDefault, ParamSpec, ParamValue, PortRole, PortSpec, VariableSpec,
};

/// TLM role ([`crate::network::ComponentKind`]).
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiKind {
    /// Capacitive.
    C,
    /// Resistive.
    Q,
    /// Signal.
    S,
}

/// Port domain ([`crate::network::Domain`]).
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiDomain {
    /// Pressure / flow.
    Hydraulic,
    /// Force / velocity.
    Mechanical,
    /// Scalar signal.
    Signal,
}

/// Port role ([`crate::network::PortRole`]).
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiRole {
    /// Power port.
    Power,
    /// Read-only power-domain port.
    Read,
    /// Signal input.
    SignalIn,
    /// Signal output.
    SignalOut,
}

/// Kind of a parameter default ([`crate::network::ParamDefault`]).
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiDefaultKind {
    /// A real with the default in `default_value`.
    Real,
    /// A real the model must give.
    RequiredReal,
    /// A list the model must give.
    RequiredArray,
    /// A text with the default in `default_text`.
    Text,
    /// A text the model must give.
    RequiredText,
}

/// A port declaration ([`crate::network::PortSpec`]).
#[repr(C)]
#[derive(StableAbi, Clone, Debug)]
pub struct FfiPortSpec {
    /// Name.
    pub name: RString,
    /// Domain.
    pub domain: FfiDomain,
    /// Role.
    pub role: FfiRole,
    /// Must be connected.
    pub required: bool,
    /// Multiport.
    pub multi: bool,
    /// One line.
    pub description: RString,
}

/// A parameter declaration ([`crate::network::ParamSpec`]).
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiParamSpec {
    /// Name.
    pub name: RStr<'static>,
    /// SI unit.
    pub unit: RStr<'static>,
    /// Default kind.
    pub default_kind: FfiDefaultKind,
    /// Default value when `default_kind` is `Real` (else 0).
    pub default_value: f64,
    /// Default text when `default_kind` is `Text` (else empty).
    pub default_text: RStr<'static>,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// One line.
    pub description: RStr<'static>,
}

/// A recordable variable ([`crate::network::VariableSpec`]).
#[repr(C)]
#[derive(StableAbi, Clone, Debug)]
pub struct FfiVariableSpec {
    /// Name.
    pub name: RString,
    /// SI unit.
    pub unit: RString,
    /// One line.
    pub description: RString,
}

/// Everything a plugin component type declares ([`crate::network::ComponentInfo`]).
///
/// Owned strings: a type may build it per instance ([`crate::network::ComponentType::instance_info`]).
#[repr(C)]
#[derive(StableAbi, Clone, Debug)]
pub struct FfiComponentInfo {
    /// Registry key.
    pub type_name: RString,
    /// TLM role.
    pub kind: FfiKind,
    /// One paragraph.
    pub description: RString,
    /// Ports.
    pub ports: RVec<FfiPortSpec>,
    /// Parameters.
    pub params: RVec<FfiParamSpec>,
    /// Recordable variables.
    pub variables: RVec<FfiVariableSpec>,
}

/// Mirror of [`HydraulicNode`] (same layout, checked at compile time) so the node record's
/// layout is part of what `abi_stable` checks.
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiHydraulicNode {
    /// Pressure [Pa].
    pub p: f64,
    /// Flow [m³/s].
    pub q: f64,
    /// Wave variable [Pa].
    pub c: f64,
    /// Impedance [Pa·s/m³].
    pub zc: f64,
}

/// Mirror of [`MechanicalNode`] (same layout, checked at compile time).
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiMechanicalNode {
    /// Force [N].
    pub f: f64,
    /// Velocity [m/s].
    pub v: f64,
    /// Position [m].
    pub x: f64,
    /// Wave variable [N].
    pub c: f64,
    /// Impedance [N·s/m].
    pub zc: f64,
    /// Equivalent mass [kg].
    pub me: f64,
}

// The mirrors must match the records they stand for, field by field.
const _: () = {
    assert!(size_of::<FfiHydraulicNode>() == size_of::<HydraulicNode>());
    assert!(align_of::<FfiHydraulicNode>() == align_of::<HydraulicNode>());
    assert!(offset_of!(FfiHydraulicNode, p) == offset_of!(HydraulicNode, p));
    assert!(offset_of!(FfiHydraulicNode, q) == offset_of!(HydraulicNode, q));
    assert!(offset_of!(FfiHydraulicNode, c) == offset_of!(HydraulicNode, c));
    assert!(offset_of!(FfiHydraulicNode, zc) == offset_of!(HydraulicNode, zc));
    assert!(size_of::<FfiMechanicalNode>() == size_of::<MechanicalNode>());
    assert!(align_of::<FfiMechanicalNode>() == align_of::<MechanicalNode>());
    assert!(offset_of!(FfiMechanicalNode, f) == offset_of!(MechanicalNode, f));
    assert!(offset_of!(FfiMechanicalNode, v) == offset_of!(MechanicalNode, v));
    assert!(offset_of!(FfiMechanicalNode, x) == offset_of!(MechanicalNode, x));
    assert!(offset_of!(FfiMechanicalNode, c) == offset_of!(MechanicalNode, c));
    assert!(offset_of!(FfiMechanicalNode, zc) == offset_of!(MechanicalNode, zc));
    assert!(offset_of!(FfiMechanicalNode, me) == offset_of!(MechanicalNode, me));
};

/// The raw parts of a [`Nodes`] view: three (pointer, length) pairs.
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiNodes {
    /// First hydraulic node.
    pub hydraulic: *mut FfiHydraulicNode,
    /// Number of hydraulic nodes.
    pub n_hydraulic: usize,
    /// First mechanical node.
    pub mechanical: *mut FfiMechanicalNode,
    /// Number of mechanical nodes.
    pub n_mechanical: usize,
    /// First signal value.
    pub signal: *mut f64,
    /// Number of signal values.
    pub n_signal: usize,
}

impl FfiNodes {
    /// The raw parts of `nodes` (valid while `nodes` is borrowed).
    #[inline(always)]
    pub fn new(nodes: &mut Nodes<'_>) -> Self {
        FfiNodes {
            hydraulic: nodes.hydraulic.as_mut_ptr().cast(),
            n_hydraulic: nodes.hydraulic.len(),
            mechanical: nodes.mechanical.as_mut_ptr().cast(),
            n_mechanical: nodes.mechanical.len(),
            signal: nodes.signal.as_mut_ptr(),
            n_signal: nodes.signal.len(),
        }
    }
    /// Rebuilds the view.
    ///
    /// # Safety
    /// The parts must come from [`FfiNodes::new`] on a view that is still mutably borrowed for
    /// `'a` and not used otherwise meanwhile.
    #[inline(always)]
    pub unsafe fn as_nodes<'a>(&self) -> Nodes<'a> {
        // SAFETY: by the caller's contract; the mirrors have the records' layout (checked above).
        unsafe {
            Nodes {
                hydraulic: slice_mut(self.hydraulic.cast::<HydraulicNode>(), self.n_hydraulic),
                mechanical: slice_mut(self.mechanical.cast::<MechanicalNode>(), self.n_mechanical),
                signal: slice_mut(self.signal, self.n_signal),
            }
        }
    }
}

/// A slice from raw parts that tolerates the dangling pointer of an empty `Vec`.
#[inline(always)]
unsafe fn slice_mut<'a, T>(ptr: *mut T, len: usize) -> &'a mut [T] {
    if len == 0 {
        &mut []
    } else {
        // SAFETY: non-empty parts come from a live slice (caller's contract).
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }
}

/// The raw parts of a [`NodesRef`] view.
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiNodesRef {
    /// First hydraulic node.
    pub hydraulic: *const FfiHydraulicNode,
    /// Number of hydraulic nodes.
    pub n_hydraulic: usize,
    /// First mechanical node.
    pub mechanical: *const FfiMechanicalNode,
    /// Number of mechanical nodes.
    pub n_mechanical: usize,
    /// First signal value.
    pub signal: *const f64,
    /// Number of signal values.
    pub n_signal: usize,
}

impl FfiNodesRef {
    /// The raw parts of `nodes`.
    pub fn new(nodes: &NodesRef<'_>) -> Self {
        FfiNodesRef {
            hydraulic: nodes.hydraulic.as_ptr().cast(),
            n_hydraulic: nodes.hydraulic.len(),
            mechanical: nodes.mechanical.as_ptr().cast(),
            n_mechanical: nodes.mechanical.len(),
            signal: nodes.signal.as_ptr(),
            n_signal: nodes.signal.len(),
        }
    }
    /// Rebuilds the view.
    ///
    /// # Safety
    /// The parts must come from [`FfiNodesRef::new`] on a view still borrowed for `'a`.
    pub unsafe fn as_nodes_ref<'a>(&self) -> NodesRef<'a> {
        fn part<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
            if len == 0 {
                &[]
            } else {
                // SAFETY: non-empty parts come from a live slice (caller's contract).
                unsafe { std::slice::from_raw_parts(ptr, len) }
            }
        }
        NodesRef {
            hydraulic: part(self.hydraulic.cast::<HydraulicNode>(), self.n_hydraulic),
            mechanical: part(self.mechanical.cast::<MechanicalNode>(), self.n_mechanical),
            signal: part(self.signal, self.n_signal),
        }
    }
}

/// How a plugin call ended.
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiStatus {
    /// Normally.
    Ok,
    /// The component reported a failure (`ctx.fail`); the message is in the context.
    Failed,
    /// The component panicked; the panic message is in the context.
    Panicked,
}

/// Kind of a parameter value.
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiParamKind {
    /// A real, in `real`.
    Real,
    /// A list, in `array`.
    Array,
    /// A text, in `text`.
    Text,
}

/// A parameter value ([`crate::network::ParamValue`]).
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiParamValue<'a> {
    /// Which field holds the value.
    pub kind: FfiParamKind,
    /// The real value.
    pub real: f64,
    /// The list.
    pub array: RSlice<'a, f64>,
    /// The text.
    pub text: RStr<'a>,
}

impl<'a> FfiParamValue<'a> {
    /// The value as it crosses (borrowing `value`).
    pub fn new(value: &'a ParamValue) -> Self {
        let mut v = FfiParamValue {
            kind: FfiParamKind::Real,
            real: 0.0,
            array: RSlice::from_slice(&[]),
            text: RStr::from_str(""),
        };
        match value {
            ParamValue::Real(x) => v.real = *x,
            ParamValue::Array(a) => {
                v.kind = FfiParamKind::Array;
                v.array = RSlice::from_slice(a);
            }
            ParamValue::Text(t) => {
                v.kind = FfiParamKind::Text;
                v.text = RStr::from_str(t);
            }
        }
        v
    }
    /// Back to the SDK's value (copying).
    pub fn to_value(&self) -> ParamValue {
        match self.kind {
            FfiParamKind::Real => ParamValue::Real(self.real),
            FfiParamKind::Array => ParamValue::Array(self.array.to_vec()),
            FfiParamKind::Text => ParamValue::Text(self.text.as_str().to_string()),
        }
    }
}

/// The text of a caught panic.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_string()
    }
}

impl From<Domain> for FfiDomain {
    fn from(d: Domain) -> Self {
        match d {
            Domain::Hydraulic => FfiDomain::Hydraulic,
            Domain::Mechanical => FfiDomain::Mechanical,
            Domain::Signal => FfiDomain::Signal,
        }
    }
}

impl From<FfiDomain> for Domain {
    fn from(d: FfiDomain) -> Self {
        match d {
            FfiDomain::Hydraulic => Domain::Hydraulic,
            FfiDomain::Mechanical => Domain::Mechanical,
            FfiDomain::Signal => Domain::Signal,
        }
    }
}

impl FfiParamSpec {
    /// A parameter declaration as it crosses (its strings are the plugin's static data).
    pub fn new(p: &ParamSpec) -> Self {
        let (default_kind, default_value, default_text) = match p.default {
            ParamDefault::Real(v) => (FfiDefaultKind::Real, v, ""),
            ParamDefault::RequiredReal => (FfiDefaultKind::RequiredReal, 0.0, ""),
            ParamDefault::RequiredArray => (FfiDefaultKind::RequiredArray, 0.0, ""),
            ParamDefault::Text(t) => (FfiDefaultKind::Text, 0.0, t),
            ParamDefault::RequiredText => (FfiDefaultKind::RequiredText, 0.0, ""),
        };
        FfiParamSpec {
            name: RStr::from_str(p.name),
            unit: RStr::from_str(p.unit),
            default_kind,
            default_value,
            default_text: RStr::from_str(default_text),
            min: p.min,
            max: p.max,
            description: RStr::from_str(p.description),
        }
    }
    /// Back to the SDK's declaration. The strings stay in the plugin's static data, which lives
    /// as long as the program: plugins are never unloaded.
    pub fn to_spec(&self) -> ParamSpec {
        ParamSpec {
            name: self.name.as_str(),
            unit: self.unit.as_str(),
            default: match self.default_kind {
                FfiDefaultKind::Real => ParamDefault::Real(self.default_value),
                FfiDefaultKind::RequiredReal => ParamDefault::RequiredReal,
                FfiDefaultKind::RequiredArray => ParamDefault::RequiredArray,
                FfiDefaultKind::Text => ParamDefault::Text(self.default_text.as_str()),
                FfiDefaultKind::RequiredText => ParamDefault::RequiredText,
            },
            min: self.min,
            max: self.max,
            description: self.description.as_str(),
            // The plugin ABI does not carry the flag yet: a plugin's parameters cannot be driven.
            drivable: false,
        }
    }
}

impl FfiComponentInfo {
    /// Metadata as it crosses (copied into owned strings).
    pub fn new(info: &ComponentInfo) -> Self {
        FfiComponentInfo {
            type_name: RString::from(&*info.type_name),
            kind: match info.kind {
                ComponentKind::C => FfiKind::C,
                ComponentKind::Q => FfiKind::Q,
                ComponentKind::S => FfiKind::S,
            },
            description: RString::from(&*info.description),
            ports: info
                .ports
                .iter()
                .map(|p| FfiPortSpec {
                    name: RString::from(&*p.name),
                    domain: p.domain.into(),
                    role: match p.role {
                        PortRole::Power => FfiRole::Power,
                        PortRole::Read => FfiRole::Read,
                        PortRole::SignalIn => FfiRole::SignalIn,
                        PortRole::SignalOut => FfiRole::SignalOut,
                    },
                    required: p.required,
                    multi: p.multi,
                    description: RString::from(&*p.description),
                })
                .collect(),
            params: info.params.iter().map(FfiParamSpec::new).collect(),
            variables: info
                .variables
                .iter()
                .map(|v| FfiVariableSpec {
                    name: RString::from(&*v.name),
                    unit: RString::from(&*v.unit),
                    description: RString::from(&*v.description),
                })
                .collect(),
        }
    }
    /// Back to the SDK's metadata, owning its strings (nothing is leaked).
    pub fn to_info(&self) -> ComponentInfo {
        let owned = |s: &RString| Cow::Owned(s.as_str().to_string());
        ComponentInfo {
            type_name: owned(&self.type_name),
            kind: match self.kind {
                FfiKind::C => ComponentKind::C,
                FfiKind::Q => ComponentKind::Q,
                FfiKind::S => ComponentKind::S,
            },
            description: owned(&self.description),
            ports: Cow::Owned(
                self.ports
                    .iter()
                    .map(|p| PortSpec {
                        name: owned(&p.name),
                        domain: p.domain.into(),
                        role: match p.role {
                            FfiRole::Power => PortRole::Power,
                            FfiRole::Read => PortRole::Read,
                            FfiRole::SignalIn => PortRole::SignalIn,
                            FfiRole::SignalOut => PortRole::SignalOut,
                        },
                        required: p.required,
                        multi: p.multi,
                        description: owned(&p.description),
                    })
                    .collect(),
            ),
            params: Cow::Owned(self.params.iter().map(FfiParamSpec::to_spec).collect()),
            variables: Cow::Owned(
                self.variables
                    .iter()
                    .map(|v| VariableSpec {
                        name: owned(&v.name),
                        unit: owned(&v.unit),
                        description: owned(&v.description),
                    })
                    .collect(),
            ),
        }
    }
}
