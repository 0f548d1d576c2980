//! Structure laws as registry types: contact laws, wear laws and gap parametrisers by type name.
//!
//! A law type declares its metadata ([`LawInfo`]: name, kind, description, real parameters with
//! units, defaults and ranges, the same [`ParamSpec`] components use) and a constructor, and is
//! submitted with `inventory::submit!` of a [`LawRegistration`] — in the program (built-ins) or in
//! a plugin, exactly like components:
//!
//! ```ignore
//! use percussim_core::structure::law::*;
//!
//! static INFO: LawInfo = LawInfo {
//!     type_name: "plugin.power_law_wear",
//!     kind: LawKind::Wear,
//!     description: "ẇ = k·p^a·ḋ^b/H",
//!     params: &[/* ParamSpec { name: "k", ... } */],
//! };
//! percussim_core::inventory::submit! {
//!     LawRegistration { info: &INFO, constructor: LawConstructor::Wear(create) }
//! }
//! fn create(setup: &LawSetup<'_>) -> Result<Box<dyn WearLaw>, String> { /* ... */ }
//! ```
//!
//! [`crate::registry::Registry`] holds them beside the component types; model files name them
//! (`law = "..."` of a contact, `wear = { law = "..." }`, `parametriser = "..."` of a gap) with
//! their parameters in a `parameters = { ... }` table, checked against the metadata by
//! [`resolve_parameters`].

use std::collections::BTreeMap;

use super::contact::PenaltyLaw;
use super::error::StructureError;
use super::gap::CylinderFitGap;
use super::wear::ArchardWear;

// What a law author needs, in one place.
pub use super::contact::{ContactBatch, ContactLaw};
pub use super::gap::{GapBatch, GapParametriser, GAP_SIGNALS};
pub use super::oil_film::{FilmRules, Separation};
pub use super::wear::{WearBatch, WearHistory, WearHistoryVariable, WearLaw};
pub use crate::network::{ParamDefault, ParamSpec};

/// What a law type is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LawKind {
    /// A contact normal law ([`ContactLaw`]).
    Contact,
    /// A wear law ([`WearLaw`]).
    Wear,
    /// A sealing-gap parametriser ([`GapParametriser`]).
    Gap,
}

impl LawKind {
    /// `"contact law"`, `"wear law"` or `"gap parametriser"`.
    pub fn label(self) -> &'static str {
        match self {
            LawKind::Contact => "contact law",
            LawKind::Wear => "wear law",
            LawKind::Gap => "gap parametriser",
        }
    }
}

impl std::fmt::Display for LawKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// Metadata of a law type.
#[derive(Debug)]
pub struct LawInfo {
    /// Registry key (plugins: `"plugin.<name>"` by convention).
    pub type_name: &'static str,
    /// Kind.
    pub kind: LawKind,
    /// One paragraph: the law and its source.
    pub description: &'static str,
    /// Real parameters (SI units); lists are not allowed for laws.
    pub params: &'static [ParamSpec],
}

/// What a law constructor receives.
pub struct LawSetup<'a> {
    /// What uses the law: the contact's or the gap's name.
    pub name: &'a str,
    /// The type's metadata.
    pub info: &'static LawInfo,
    /// Parameter values in declaration order, defaults applied and ranges checked.
    pub params: &'a [f64],
}

impl LawSetup<'_> {
    /// The value of parameter `name`, like [`crate::network::ComponentSetup::real`]: an error
    /// naming the law type when the type declares no such parameter (a defect of the law, which
    /// the host reports as the law's construction error instead of panicking).
    pub fn param(&self, name: &str) -> Result<f64, String> {
        match self.info.params.iter().position(|p| p.name == name) {
            Some(i) if i < self.params.len() => Ok(self.params[i]),
            _ => Err(format!(
                "{} `{}` has no parameter `{name}`",
                self.info.kind, self.info.type_name
            )),
        }
    }
}

/// Constructor of a contact law.
pub type ContactLawFactory = fn(&LawSetup<'_>) -> Result<Box<dyn ContactLaw>, String>;
/// Constructor of a wear law.
pub type WearLawFactory = fn(&LawSetup<'_>) -> Result<Box<dyn WearLaw>, String>;
/// Constructor of a gap parametriser.
pub type GapParametriserFactory = fn(&LawSetup<'_>) -> Result<Box<dyn GapParametriser>, String>;

/// A constructor of one of the three kinds.
#[derive(Clone, Copy, Debug)]
pub enum LawConstructor {
    /// Contact law.
    Contact(ContactLawFactory),
    /// Wear law.
    Wear(WearLawFactory),
    /// Gap parametriser.
    Gap(GapParametriserFactory),
}

impl LawConstructor {
    /// The kind it constructs.
    pub fn kind(&self) -> LawKind {
        match self {
            LawConstructor::Contact(_) => LawKind::Contact,
            LawConstructor::Wear(_) => LawKind::Wear,
            LawConstructor::Gap(_) => LawKind::Gap,
        }
    }
}

/// A constructed law of one of the three kinds.
pub enum ResolvedLaw {
    /// Contact law.
    Contact(Box<dyn ContactLaw>),
    /// Wear law.
    Wear(Box<dyn WearLaw>),
    /// Gap parametriser.
    Gap(Box<dyn GapParametriser>),
}

/// A law type, submitted with `inventory::submit!` (by built-ins and plugins alike).
pub struct LawRegistration {
    /// Metadata.
    pub info: &'static LawInfo,
    /// Constructor (its kind must be `info.kind`).
    pub constructor: LawConstructor,
}

inventory::collect!(LawRegistration);

impl LawConstructor {
    /// Calls the constructor; `kind` must be the kind it constructs (else an error saying what
    /// the type `type_name` is).
    pub fn construct(
        &self,
        type_name: &str,
        kind: LawKind,
        setup: &LawSetup<'_>,
    ) -> Result<ResolvedLaw, String> {
        if self.kind() != kind {
            return Err(format!("'{type_name}' is a {}, not a {kind}", self.kind()));
        }
        match self {
            LawConstructor::Contact(f) => f(setup).map(ResolvedLaw::Contact),
            LawConstructor::Wear(f) => f(setup).map(ResolvedLaw::Wear),
            LawConstructor::Gap(f) => f(setup).map(ResolvedLaw::Gap),
        }
    }
}

/// One law type as the structure's model input sees it: its metadata and a way to create it.
/// The registry's entries (built-in or from a plugin) implement it, and so does a
/// [`LawRegistration`].
pub trait LawEntry {
    /// The type's metadata.
    fn law_info(&self) -> &'static LawInfo;
    /// Creates a law, which must be of kind `kind`.
    fn create_law(&self, kind: LawKind, setup: &LawSetup<'_>) -> Result<ResolvedLaw, String>;
}

impl LawEntry for LawRegistration {
    fn law_info(&self) -> &'static LawInfo {
        self.info
    }
    fn create_law(&self, kind: LawKind, setup: &LawSetup<'_>) -> Result<ResolvedLaw, String> {
        self.constructor.construct(self.info.type_name, kind, setup)
    }
}

impl dyn LawEntry + '_ {
    /// Creates a contact law.
    pub fn create_contact(&self, setup: &LawSetup<'_>) -> Result<Box<dyn ContactLaw>, String> {
        match self.create_law(LawKind::Contact, setup)? {
            ResolvedLaw::Contact(l) => Ok(l),
            _ => Err("constructor of the wrong kind".into()),
        }
    }
    /// Creates a wear law.
    pub fn create_wear(&self, setup: &LawSetup<'_>) -> Result<Box<dyn WearLaw>, String> {
        match self.create_law(LawKind::Wear, setup)? {
            ResolvedLaw::Wear(l) => Ok(l),
            _ => Err("constructor of the wrong kind".into()),
        }
    }
    /// Creates a gap parametriser.
    pub fn create_gap(&self, setup: &LawSetup<'_>) -> Result<Box<dyn GapParametriser>, String> {
        match self.create_law(LawKind::Gap, setup)? {
            ResolvedLaw::Gap(l) => Ok(l),
            _ => Err("constructor of the wrong kind".into()),
        }
    }
}

/// Where the structure's model input ([`crate::structure::StructureSection`]) looks law types
/// up by name. The registry implements it (built-in and plugin laws); [`BuiltinLaws`] holds the
/// laws linked into the program. The structure depends on this trait, not on the registry.
pub trait LawCatalog {
    /// The law type called `name`, of any kind.
    fn law_entry(&self, name: &str) -> Option<&dyn LawEntry>;
    /// Comma-separated names of the law types of `kind`, sorted (for error messages).
    fn law_names(&self, kind: LawKind) -> String;
}

/// The law types linked into the program: the core's built-ins ([`BUILTIN_LAWS`]) and every
/// [`LawRegistration`] submitted with `inventory`, as `Registry::with_builtins` adds them.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuiltinLaws;

impl BuiltinLaws {
    fn registrations() -> impl Iterator<Item = &'static LawRegistration> {
        BUILTIN_LAWS
            .iter()
            .chain(inventory::iter::<LawRegistration>)
            .filter(|reg| reg.constructor.kind() == reg.info.kind)
    }
}

impl LawCatalog for BuiltinLaws {
    fn law_entry(&self, name: &str) -> Option<&dyn LawEntry> {
        Self::registrations()
            .find(|reg| reg.info.type_name == name)
            .map(|reg| reg as &dyn LawEntry)
    }
    fn law_names(&self, kind: LawKind) -> String {
        let mut names: Vec<&str> = Self::registrations()
            .filter(|reg| reg.info.kind == kind)
            .map(|reg| reg.info.type_name)
            .collect();
        names.sort_unstable();
        names.dedup();
        names.join(", ")
    }
}

/// Checks the `parameters = { ... }` a model gives a law against its metadata: unknown names are
/// refused with the list of known ones, missing required ones named, ranges checked, defaults
/// filled in. Returns the values in declaration order.
pub fn resolve_parameters(
    info: &LawInfo,
    given: &BTreeMap<String, f64>,
    what: &str,
) -> Result<Vec<f64>, StructureError> {
    for name in given.keys() {
        if !info.params.iter().any(|p| p.name == name) {
            let known: Vec<&str> = info.params.iter().map(|p| p.name).collect();
            return Err(StructureError::invalid(
                format!("{what} parameter '{name}'"),
                if known.is_empty() {
                    format!("{} '{}' takes no parameters", info.kind, info.type_name)
                } else {
                    format!(
                        "{} '{}' has parameters: {}",
                        info.kind,
                        info.type_name,
                        known.join(", ")
                    )
                },
            ));
        }
    }
    let mut values = Vec::with_capacity(info.params.len());
    for p in info.params {
        let v = match (given.get(p.name), &p.default) {
            (Some(&v), _) => v,
            (None, ParamDefault::Real(v)) => *v,
            (None, _) => {
                return Err(StructureError::invalid(
                    format!("{what} parameters"),
                    format!(
                        "missing '{}' [{}]: {}",
                        p.name,
                        p.unit,
                        p.description.trim_end_matches('.')
                    ),
                ))
            }
        };
        if !(v >= p.min && v <= p.max) {
            return Err(StructureError::invalid(
                format!("{what} parameter '{}'", p.name),
                format!("{v} is outside [{}, {}] {}", p.min, p.max, p.unit),
            ));
        }
        values.push(v);
    }
    Ok(values)
}

// ---- built-in law types ----------------------------------------------------------------------

static PENALTY: LawInfo = LawInfo {
    type_name: "penalty",
    kind: LawKind::Contact,
    description: "Penalty contact p = k_A·max(0, −g) with k = f·K·A²/V or the soft option \
                  (LS-DYNA Theory Manual §23.8); the contact's penalty_scale and soft set it.",
    params: &[],
};

static OIL_FILM: LawInfo = LawInfo {
    type_name: "oil_film",
    kind: LawKind::Contact,
    description: "Prescribed film pressure p(g, ġ) from a table or the squeeze-film generator \
                  (Andersson (2022) Section 3.4); configured by the contact's oil_film = { ... } table.",
    params: &[],
};

static ARCHARD: LawInfo = LawInfo {
    type_name: "archard",
    kind: LawKind::Wear,
    description:
        "Archard's law ẇ = k·p·ḋ/H (Andersson (2022) Eq. 18); a k(p, ḋ) table may replace k \
                  (wear = { law = \"archard\", table = ... }).",
    params: &[ParamSpec {
        name: "k",
        unit: "-",
        default: ParamDefault::RequiredReal,
        min: 0.0,
        max: f64::INFINITY,
        description: "dimensionless wear constant",
        drivable: false,
    }],
};

static CYLINDER_FIT: LawInfo = LawInfo {
    type_name: "cylinder_fit",
    kind: LawKind::Gap,
    description: "Least-squares cylinders fitted to the liner and piston regions (Kåsa start, \
                  Levenberg–Marquardt): h = r_c − r_p (Andersson (2022) Eq. 11), e, tilt, overlap.",
    params: &[
        axis_param("axis_x", 0.0),
        axis_param("axis_y", 0.0),
        axis_param("axis_z", 1.0),
    ],
};

const fn axis_param(name: &'static str, default: f64) -> ParamSpec {
    ParamSpec {
        name,
        unit: "-",
        default: ParamDefault::Real(default),
        min: -1.0,
        max: 1.0,
        description: "component of the axis hint that starts the fit",
        drivable: false,
    }
}

fn create_penalty(_: &LawSetup<'_>) -> Result<Box<dyn ContactLaw>, String> {
    Ok(Box::new(PenaltyLaw))
}

fn create_oil_film(_: &LawSetup<'_>) -> Result<Box<dyn ContactLaw>, String> {
    Err("the oil film is configured by the contact's oil_film = { ... } table".into())
}

fn create_archard(setup: &LawSetup<'_>) -> Result<Box<dyn WearLaw>, String> {
    Ok(Box::new(ArchardWear::new(setup.param("k")?)))
}

fn create_cylinder_fit(setup: &LawSetup<'_>) -> Result<Box<dyn GapParametriser>, String> {
    let axis = [
        setup.param("axis_x")?,
        setup.param("axis_y")?,
        setup.param("axis_z")?,
    ];
    if axis.iter().map(|a| a * a).sum::<f64>() < 1e-12 {
        return Err("the axis hint must not be zero".into());
    }
    Ok(Box::new(CylinderFitGap::new(axis)))
}

/// The law types built into percussim-core. They are listed here, not submitted with
/// `inventory`: every plugin links percussim-core, and its `inventory` would otherwise export
/// them again. [`crate::registry::Registry::with_builtins`] adds them.
pub static BUILTIN_LAWS: [LawRegistration; 4] = [
    LawRegistration {
        info: &PENALTY,
        constructor: LawConstructor::Contact(create_penalty),
    },
    LawRegistration {
        info: &OIL_FILM,
        constructor: LawConstructor::Contact(create_oil_film),
    },
    LawRegistration {
        info: &ARCHARD,
        constructor: LawConstructor::Wear(create_archard),
    },
    LawRegistration {
        info: &CYLINDER_FIT,
        constructor: LawConstructor::Gap(create_cylinder_fit),
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_checked_against_the_metadata() {
        let mut given = BTreeMap::new();
        assert!(resolve_parameters(&ARCHARD, &given, "wear")
            .unwrap_err()
            .to_string()
            .contains("missing 'k'"));
        given.insert("k".to_string(), 2e-5);
        assert_eq!(
            resolve_parameters(&ARCHARD, &given, "wear").unwrap(),
            [2e-5]
        );
        given.insert("k".to_string(), -1.0);
        assert!(resolve_parameters(&ARCHARD, &given, "wear")
            .unwrap_err()
            .to_string()
            .contains("outside"));
        given.clear();
        given.insert("kk".to_string(), 1.0);
        let e = resolve_parameters(&ARCHARD, &given, "wear").unwrap_err();
        assert!(e.to_string().contains("has parameters: k"), "{e}");
        assert_eq!(
            resolve_parameters(&CYLINDER_FIT, &BTreeMap::new(), "gap").unwrap(),
            [0.0, 0.0, 1.0]
        );
    }
}
