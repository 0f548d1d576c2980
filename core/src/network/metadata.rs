//! Component metadata: what a component type declares about itself.
//!
//! The registry, the model-file validator, `percussim components` and the SDK book's component
//! reference are all generated from these declarations.

use std::borrow::Cow;
use std::sync::Arc;

use serde::Serialize;

/// The TLM role of a component (book: theory/tlm.md#component-kinds).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum ComponentKind {
    /// Capacitive: computes `c`, `Zc` at its power ports (volumes, lines, springs).
    C,
    /// Resistive: computes `p`, `q` (`F`, `v`) from the `c`, `Zc` it sees (orifices, masses, valves).
    Q,
    /// Signal block.
    S,
}

impl ComponentKind {
    /// One-letter name.
    pub fn letter(self) -> &'static str {
        match self {
            ComponentKind::C => "C",
            ComponentKind::Q => "Q",
            ComponentKind::S => "S",
        }
    }
}

/// The physical domain of a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Domain {
    /// Pressure / flow.
    Hydraulic,
    /// Force / velocity (translational).
    Mechanical,
    /// A scalar signal.
    Signal,
}

impl Domain {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Domain::Hydraulic => "hydraulic",
            Domain::Mechanical => "mechanical",
            Domain::Signal => "signal",
        }
    }
}

/// How a port takes part in its node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum PortRole {
    /// A power port: the component is the node's C- or Q-side according to its kind.
    Power,
    /// A power-domain port that only reads the node (sensors); it counts neither as C nor Q.
    Read,
    /// A signal input.
    SignalIn,
    /// A signal output; one output can feed any number of inputs.
    SignalOut,
}

/// Declaration of one port.
///
/// The name is a [`Cow`] so that a type may build its ports per instance (one per cavity of a
/// coupled structure, one per variable of an FMU); the `const` constructors borrow.
#[derive(Clone, Debug, Serialize)]
pub struct PortSpec {
    /// Port name, unique within the component (`P1`, `mech`, `in`, `out`, ...).
    pub name: Cow<'static, str>,
    /// Domain of the node the port attaches to.
    pub domain: Domain,
    /// Role in the node.
    pub role: PortRole,
    /// A required port must be connected; an unconnected optional power port sees a free node
    /// (`c = 0`, `Zc = 0`), an unconnected optional signal input is `None`.
    pub required: bool,
    /// A multiport accepts any number of connections, each on its own node.
    pub multi: bool,
    /// One line for the component reference.
    pub description: Cow<'static, str>,
}

impl PortSpec {
    /// A port with every field given.
    pub const fn new(
        name: &'static str,
        domain: Domain,
        role: PortRole,
        required: bool,
        multi: bool,
        description: &'static str,
    ) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain,
            role,
            required,
            multi,
            description: Cow::Borrowed(description),
        }
    }
    /// A port with an owned name and description (for metadata built per instance).
    pub fn owned(
        name: impl Into<String>,
        domain: Domain,
        role: PortRole,
        required: bool,
        description: impl Into<String>,
    ) -> Self {
        PortSpec {
            name: Cow::Owned(name.into()),
            domain,
            role,
            required,
            multi: false,
            description: Cow::Owned(description.into()),
        }
    }
    /// A required single power port.
    pub const fn power(name: &'static str, domain: Domain, description: &'static str) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain,
            role: PortRole::Power,
            required: true,
            multi: false,
            description: Cow::Borrowed(description),
        }
    }
    /// An optional single power port.
    pub const fn optional_power(
        name: &'static str,
        domain: Domain,
        description: &'static str,
    ) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain,
            role: PortRole::Power,
            required: false,
            multi: false,
            description: Cow::Borrowed(description),
        }
    }
    /// A power multiport (at least one connection).
    pub const fn multi_power(
        name: &'static str,
        domain: Domain,
        description: &'static str,
    ) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain,
            role: PortRole::Power,
            required: true,
            multi: true,
            description: Cow::Borrowed(description),
        }
    }
    /// A required read-only port.
    pub const fn read(name: &'static str, domain: Domain, description: &'static str) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain,
            role: PortRole::Read,
            required: true,
            multi: false,
            description: Cow::Borrowed(description),
        }
    }
    /// A required signal input.
    pub const fn signal_in(name: &'static str, description: &'static str) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain: Domain::Signal,
            role: PortRole::SignalIn,
            required: true,
            multi: false,
            description: Cow::Borrowed(description),
        }
    }
    /// An optional signal input (the component falls back on a parameter).
    pub const fn optional_signal_in(name: &'static str, description: &'static str) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain: Domain::Signal,
            role: PortRole::SignalIn,
            required: false,
            multi: false,
            description: Cow::Borrowed(description),
        }
    }
    /// A signal output (never required to be connected).
    pub const fn signal_out(name: &'static str, description: &'static str) -> Self {
        PortSpec {
            name: Cow::Borrowed(name),
            domain: Domain::Signal,
            role: PortRole::SignalOut,
            required: false,
            multi: false,
            description: Cow::Borrowed(description),
        }
    }
}

/// What kind of value a parameter takes. Serialized as the default itself: a number, a text, or
/// null when the model must give the value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ParamDefault {
    /// A real number with this default.
    Real(f64),
    /// A real number the model must give.
    RequiredReal,
    /// A list of reals the model must give (tables).
    RequiredArray,
    /// A text (a file name, a part name) with this default.
    Text(&'static str),
    /// A text the model must give.
    RequiredText,
}

impl ParamDefault {
    /// True for the text kinds ([`ParamDefault::Text`], [`ParamDefault::RequiredText`]).
    pub fn is_text(self) -> bool {
        matches!(self, ParamDefault::Text(_) | ParamDefault::RequiredText)
    }
}

/// Declaration of one parameter.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ParamSpec {
    /// Name used in model files.
    pub name: &'static str,
    /// SI unit (`"Pa"`, `"m^3"`, `"-"`).
    pub unit: &'static str,
    /// Default or requirement.
    pub default: ParamDefault,
    /// Smallest allowed value (inclusive).
    pub min: f64,
    /// Largest allowed value (inclusive).
    pub max: f64,
    /// One line for the component reference.
    pub description: &'static str,
    /// The model may drive this parameter by a signal (`drive = { name = "comp.out" }` in its
    /// `[[component]]`); the component then reads it through
    /// [`crate::network::DrivenParam`]. Set with [`ParamSpec::drivable`].
    pub drivable: bool,
}

impl ParamSpec {
    /// A real parameter with a default and an allowed range.
    pub const fn real(
        name: &'static str,
        unit: &'static str,
        default: f64,
        min: f64,
        max: f64,
        description: &'static str,
    ) -> Self {
        ParamSpec {
            name,
            unit,
            default: ParamDefault::Real(default),
            min,
            max,
            description,
            drivable: false,
        }
    }
    /// A real parameter without default.
    pub const fn required(
        name: &'static str,
        unit: &'static str,
        min: f64,
        max: f64,
        description: &'static str,
    ) -> Self {
        ParamSpec {
            name,
            unit,
            default: ParamDefault::RequiredReal,
            min,
            max,
            description,
            drivable: false,
        }
    }
    /// The same parameter, drivable by a signal: the model may write
    /// `drive = { name = "comp.out" }` instead of a value, and the component reads it through
    /// [`crate::network::ComponentSetup::driven`]. Only a real parameter with a default can be
    /// drivable (checked at compile time in a `static`).
    pub const fn drivable(self) -> Self {
        assert!(
            matches!(self.default, ParamDefault::Real(_)),
            "only a real parameter with a default can be drivable"
        );
        ParamSpec {
            drivable: true,
            ..self
        }
    }
    /// A list of reals without default; every element must lie in the range.
    pub const fn array(
        name: &'static str,
        unit: &'static str,
        min: f64,
        max: f64,
        description: &'static str,
    ) -> Self {
        ParamSpec {
            name,
            unit,
            default: ParamDefault::RequiredArray,
            min,
            max,
            description,
            drivable: false,
        }
    }
    /// A text parameter with a default (a file name, a part name); it has no range.
    pub const fn text(
        name: &'static str,
        default: &'static str,
        description: &'static str,
    ) -> Self {
        ParamSpec {
            name,
            unit: "",
            default: ParamDefault::Text(default),
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            description,
            drivable: false,
        }
    }
    /// A text parameter the model must give.
    pub const fn required_text(name: &'static str, description: &'static str) -> Self {
        ParamSpec {
            name,
            unit: "",
            default: ParamDefault::RequiredText,
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            description,
            drivable: false,
        }
    }
}

/// Declaration of a recordable variable of the component (beyond its port variables).
///
/// The component binds each declared name to a value it can read
/// ([`crate::network::Component::bind_variable`]); the order of the list is only the order of
/// the component reference and of the default recording.
#[derive(Clone, Debug, Serialize)]
pub struct VariableSpec {
    /// Name used in `record` lists (`comp.name`).
    pub name: Cow<'static, str>,
    /// SI unit.
    pub unit: Cow<'static, str>,
    /// One line for the component reference.
    pub description: Cow<'static, str>,
}

impl VariableSpec {
    /// Shorthand constructor.
    pub const fn new(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        VariableSpec {
            name: Cow::Borrowed(name),
            unit: Cow::Borrowed(unit),
            description: Cow::Borrowed(description),
        }
    }
    /// A variable with owned strings (for metadata built per instance).
    pub fn owned(
        name: impl Into<String>,
        unit: impl Into<String>,
        description: impl Into<String>,
    ) -> Self {
        VariableSpec {
            name: Cow::Owned(name.into()),
            unit: Cow::Owned(unit.into()),
            description: Cow::Owned(description.into()),
        }
    }
}

/// Everything a component type (or one instance of it) declares, as the core holds it: owned or
/// borrowed from a [`StaticComponentInfo`], shared as `Arc<ComponentInfo>`.
///
/// A type whose ports or variables depend on its parameters (a coupling participant with one
/// port per cavity, an FMU whose variables come from its description file) builds one per
/// instance ([`crate::network::ComponentType::instance_info`]); it keeps the type's name, kind
/// and parameters.
#[derive(Clone, Debug, Serialize)]
pub struct ComponentInfo {
    /// Registry key, `domain.name` (`hydraulic.volume`).
    pub type_name: Cow<'static, str>,
    /// TLM role.
    pub kind: ComponentKind,
    /// One paragraph: what it models, its equations and their source.
    pub description: Cow<'static, str>,
    /// Ports.
    pub ports: Cow<'static, [PortSpec]>,
    /// Parameters.
    pub params: Cow<'static, [ParamSpec]>,
    /// Recordable internal variables.
    pub variables: Cow<'static, [VariableSpec]>,
}

/// The `const` form of [`ComponentInfo`] that built-in and plugin components declare as a
/// `static INFO` table:
///
/// ```ignore
/// pub static INFO: StaticComponentInfo = StaticComponentInfo {
///     type_name: "hydraulic.volume",
///     kind: ComponentKind::C,
///     description: "...",
///     ports: &[PortSpec::multi_power("P1", Domain::Hydraulic, "ports")],
///     params: &[ParamSpec::real("V", "m^3", 1e-3, 1e-15, 1e3, "volume")],
///     variables: &[VariableSpec::new("p", "Pa", "mean pressure")],
/// };
/// ```
#[derive(Debug)]
pub struct StaticComponentInfo {
    /// Registry key, `domain.name` (`hydraulic.volume`).
    pub type_name: &'static str,
    /// TLM role.
    pub kind: ComponentKind,
    /// One paragraph: what it models, its equations and their source.
    pub description: &'static str,
    /// Ports.
    pub ports: &'static [PortSpec],
    /// Parameters.
    pub params: &'static [ParamSpec],
    /// Recordable internal variables.
    pub variables: &'static [VariableSpec],
}

impl StaticComponentInfo {
    /// The [`ComponentInfo`] borrowing this table (no copy).
    pub fn to_info(&'static self) -> ComponentInfo {
        ComponentInfo {
            type_name: Cow::Borrowed(self.type_name),
            kind: self.kind,
            description: Cow::Borrowed(self.description),
            ports: Cow::Borrowed(self.ports),
            params: Cow::Borrowed(self.params),
            variables: Cow::Borrowed(self.variables),
        }
    }
    /// [`StaticComponentInfo::to_info`] in an `Arc`.
    pub fn to_arc(&'static self) -> Arc<ComponentInfo> {
        Arc::new(self.to_info())
    }
}

impl ComponentInfo {
    /// Looks up a variable by name.
    pub fn variable(&self, name: &str) -> Option<(usize, &VariableSpec)> {
        self.variables
            .iter()
            .enumerate()
            .find(|(_, v)| v.name == name)
    }
    /// Looks up a port by name.
    pub fn port(&self, name: &str) -> Option<(usize, &PortSpec)> {
        self.ports.iter().enumerate().find(|(_, p)| p.name == name)
    }
    /// Looks up a parameter by name.
    pub fn param(&self, name: &str) -> Option<(usize, &ParamSpec)> {
        self.params.iter().enumerate().find(|(_, p)| p.name == name)
    }
    /// Comma-separated port names.
    pub fn port_names(&self) -> String {
        self.ports
            .iter()
            .map(|p| &*p.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
    /// Comma-separated names of the parameters a signal may drive (empty when none).
    pub fn drivable_param_names(&self) -> String {
        self.params
            .iter()
            .filter(|p| p.drivable)
            .map(|p| p.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
    /// Comma-separated parameter names.
    pub fn param_names(&self) -> String {
        self.params
            .iter()
            .map(|p| p.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Variables every port exposes for recording, by domain.
pub fn port_variables(domain: Domain) -> &'static [VariableSpec] {
    const HYD: &[VariableSpec] = &[
        VariableSpec::new("p", "Pa", "pressure"),
        VariableSpec::new("q", "m^3/s", "flow into the C-side component"),
        VariableSpec::new("c", "Pa", "wave variable"),
        VariableSpec::new("zc", "Pa s/m^3", "characteristic impedance"),
    ];
    const MECH: &[VariableSpec] = &[
        VariableSpec::new("f", "N", "force"),
        VariableSpec::new("v", "m/s", "velocity"),
        VariableSpec::new("x", "m", "position"),
        VariableSpec::new("c", "N", "wave variable"),
        VariableSpec::new("zc", "N s/m", "characteristic impedance"),
    ];
    const SIG: &[VariableSpec] = &[VariableSpec::new("value", "", "signal value")];
    match domain {
        Domain::Hydraulic => HYD,
        Domain::Mechanical => MECH,
        Domain::Signal => SIG,
    }
}
