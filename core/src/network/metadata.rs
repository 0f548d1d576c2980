//! Component metadata: what a component type declares about itself.
//!
//! The registry, the model-file validator, `percussim components` and the SDK book's component
//! reference are all generated from these declarations.

use serde::Serialize;

/// The TLM role of a component (DOMAIN.md §2).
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
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PortSpec {
    /// Port name, unique within the component (`P1`, `mech`, `in`, `out`, ...).
    pub name: &'static str,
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
    pub description: &'static str,
}

impl PortSpec {
    /// A required single power port.
    pub const fn power(name: &'static str, domain: Domain, description: &'static str) -> Self {
        PortSpec {
            name,
            domain,
            role: PortRole::Power,
            required: true,
            multi: false,
            description,
        }
    }
    /// An optional single power port.
    pub const fn optional_power(
        name: &'static str,
        domain: Domain,
        description: &'static str,
    ) -> Self {
        PortSpec {
            name,
            domain,
            role: PortRole::Power,
            required: false,
            multi: false,
            description,
        }
    }
    /// A power multiport (at least one connection).
    pub const fn multi_power(
        name: &'static str,
        domain: Domain,
        description: &'static str,
    ) -> Self {
        PortSpec {
            name,
            domain,
            role: PortRole::Power,
            required: true,
            multi: true,
            description,
        }
    }
    /// A required read-only port.
    pub const fn read(name: &'static str, domain: Domain, description: &'static str) -> Self {
        PortSpec {
            name,
            domain,
            role: PortRole::Read,
            required: true,
            multi: false,
            description,
        }
    }
    /// A required signal input.
    pub const fn signal_in(name: &'static str, description: &'static str) -> Self {
        PortSpec {
            name,
            domain: Domain::Signal,
            role: PortRole::SignalIn,
            required: true,
            multi: false,
            description,
        }
    }
    /// An optional signal input (the component falls back on a parameter).
    pub const fn optional_signal_in(name: &'static str, description: &'static str) -> Self {
        PortSpec {
            name,
            domain: Domain::Signal,
            role: PortRole::SignalIn,
            required: false,
            multi: false,
            description,
        }
    }
    /// A signal output (never required to be connected).
    pub const fn signal_out(name: &'static str, description: &'static str) -> Self {
        PortSpec {
            name,
            domain: Domain::Signal,
            role: PortRole::SignalOut,
            required: false,
            multi: false,
            description,
        }
    }
}

/// What kind of value a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum ParamDefault {
    /// A real number with this default.
    Real(f64),
    /// A real number the model must give.
    RequiredReal,
    /// A list of reals the model must give (tables).
    RequiredArray,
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
}

/// Declaration of a recordable variable of the component (beyond its port variables).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct VariableSpec {
    /// Name used in `record` lists (`comp.name`).
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// One line for the component reference.
    pub description: &'static str,
}

impl VariableSpec {
    /// Shorthand constructor.
    pub const fn new(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        VariableSpec {
            name,
            unit,
            description,
        }
    }
}

/// Everything a component type declares.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ComponentInfo {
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

impl ComponentInfo {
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
            .map(|p| p.name)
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
