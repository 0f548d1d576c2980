//! The registry: one table of component types keyed by type name.
//!
//! Built-in types register themselves with [`inventory::submit!`] of a [`ComponentRegistration`];
//! [`Registry::with_builtins`] collects them. Types from plugins are added by
//! `Registry::load_plugin` (implemented by the plugin host, [`crate::plugin`]) through
//! [`Registry::add_type`], which refuses a name that is already taken and names both origins.
//! The registry itself knows component types only as [`ComponentType`] trait objects.
//!
//! The same table holds the structure law types — contact laws, wear laws and gap parametrisers
//! ([`crate::structure::law`]) — registered by built-ins with a
//! [`crate::structure::law::LawRegistration`] and added by plugins the same way. One name space
//! covers both: a law may not take a component's name either.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::network::component::{
    BatchSupport, BuiltinType, ComponentFactory, ComponentType, InstanceInfoFn,
};
use crate::network::metadata::{ComponentInfo, StaticComponentInfo};
use crate::structure::law::{
    LawCatalog, LawConstructor, LawEntry, LawInfo, LawKind, LawRegistration, LawSetup, ResolvedLaw,
};
use crate::structure::{ContactLaw, GapParametriser, WearLaw};

/// A component type, submitted with `inventory::submit!` (by built-ins and plugins alike):
///
/// ```ignore
/// inventory::submit! { ComponentRegistration::new(&INFO, create) }
/// ```
pub struct ComponentRegistration {
    /// Metadata.
    pub info: &'static StaticComponentInfo,
    /// Constructor.
    pub factory: ComponentFactory,
    /// Per-instance metadata, for a type whose ports or variables depend on its parameters
    /// (`None`: every instance has the type's).
    pub instance_info: Option<InstanceInfoFn>,
    /// Steps runs of consecutive instances in one call ([`ComponentRegistration::batched`];
    /// `None`: one call per instance).
    pub batch: Option<BatchSupport>,
}

impl ComponentRegistration {
    /// A type whose instances all have the type's metadata.
    pub const fn new(info: &'static StaticComponentInfo, factory: ComponentFactory) -> Self {
        ComponentRegistration {
            info,
            factory,
            instance_info: None,
            batch: None,
        }
    }
    /// A type that builds each instance's metadata from its parameters.
    pub const fn with_instance_info(
        info: &'static StaticComponentInfo,
        factory: ComponentFactory,
        instance_info: InstanceInfoFn,
    ) -> Self {
        ComponentRegistration {
            info,
            factory,
            instance_info: Some(instance_info),
            batch: None,
        }
    }
    /// The same type, its runs of consecutive batchable instances in a stage stepped as one
    /// [`ComponentBatch`](crate::network::ComponentBatch) (book: concepts.md#batches).
    pub const fn batched(mut self, batch: BatchSupport) -> Self {
        self.batch = Some(batch);
        self
    }
    /// The registered type.
    pub fn component_type(&self) -> BuiltinType {
        let t = BuiltinType::new(self.info.to_arc(), self.factory, self.instance_info);
        match self.batch {
            Some(b) => t.with_batches(b),
            None => t,
        }
    }
}

inventory::collect!(ComponentRegistration);

/// Where a registered type comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// Linked into the program.
    Builtin,
    /// Loaded from a plugin library at this path.
    Plugin(String),
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Builtin => write!(f, "built-in"),
            Origin::Plugin(path) => write!(f, "plugin {path}"),
        }
    }
}

/// One entry of the registry.
#[derive(Clone)]
pub struct RegisteredComponent {
    /// Metadata of the type.
    pub info: Arc<ComponentInfo>,
    /// What makes instances.
    pub factory: Arc<dyn ComponentType>,
    /// Origin.
    pub origin: Origin,
}

/// A law type that is not a plain constructor linked into the program (the plugin host's law
/// types implement it).
pub trait LawType: Send + Sync {
    /// Creates a law of the type's kind.
    fn create(&self, setup: &LawSetup<'_>) -> Result<ResolvedLaw, String>;
}

/// How a registered law type makes instances.
#[derive(Clone, Debug)]
pub enum LawFactory {
    /// A constructor linked into the program.
    Builtin(LawConstructor),
    /// A type made elsewhere (a loaded plugin).
    Dynamic(Arc<dyn LawType>),
}

impl std::fmt::Debug for dyn LawType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LawType")
    }
}

/// One law entry of the registry.
#[derive(Clone)]
pub struct RegisteredLaw {
    /// Metadata.
    pub info: &'static LawInfo,
    /// Constructor.
    pub factory: LawFactory,
    /// Origin.
    pub origin: Origin,
}

impl RegisteredLaw {
    /// Creates the law, which must be of kind `kind` (else an error saying what it is).
    pub fn create(&self, kind: LawKind, setup: &LawSetup<'_>) -> Result<ResolvedLaw, String> {
        if self.info.kind != kind {
            return Err(format!(
                "'{}' is a {}, not a {kind}",
                self.info.type_name, self.info.kind
            ));
        }
        match &self.factory {
            LawFactory::Builtin(constructor) => {
                constructor.construct(self.info.type_name, kind, setup)
            }
            LawFactory::Dynamic(t) => t.create(setup),
        }
    }

    /// Creates a contact law.
    pub fn create_contact(&self, setup: &LawSetup<'_>) -> Result<Box<dyn ContactLaw>, String> {
        match self.create(LawKind::Contact, setup)? {
            ResolvedLaw::Contact(l) => Ok(l),
            _ => Err("constructor of the wrong kind".into()),
        }
    }

    /// Creates a wear law.
    pub fn create_wear(&self, setup: &LawSetup<'_>) -> Result<Box<dyn WearLaw>, String> {
        match self.create(LawKind::Wear, setup)? {
            ResolvedLaw::Wear(l) => Ok(l),
            _ => Err("constructor of the wrong kind".into()),
        }
    }

    /// Creates a gap parametriser.
    pub fn create_gap(&self, setup: &LawSetup<'_>) -> Result<Box<dyn GapParametriser>, String> {
        match self.create(LawKind::Gap, setup)? {
            ResolvedLaw::Gap(l) => Ok(l),
            _ => Err("constructor of the wrong kind".into()),
        }
    }
}

impl LawEntry for RegisteredLaw {
    fn law_info(&self) -> &'static LawInfo {
        self.info
    }
    fn create_law(&self, kind: LawKind, setup: &LawSetup<'_>) -> Result<ResolvedLaw, String> {
        self.create(kind, setup)
    }
}

impl LawCatalog for Registry {
    fn law_entry(&self, name: &str) -> Option<&dyn LawEntry> {
        self.law(name).map(|l| l as &dyn LawEntry)
    }
    fn law_names(&self, kind: LawKind) -> String {
        Registry::law_names(self, kind)
    }
}

/// Error adding a type whose name is taken.
#[derive(Debug, thiserror::Error)]
#[error("type `{type_name}` from {new} clashes with the one from {existing}")]
pub struct NameClash {
    /// The type name.
    pub type_name: String,
    /// Origin of the registered type.
    pub existing: Origin,
    /// Origin of the refused type.
    pub new: Origin,
}

/// The table of known component types.
#[derive(Clone, Default)]
pub struct Registry {
    components: BTreeMap<String, RegisteredComponent>,
    laws: BTreeMap<&'static str, RegisteredLaw>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// A registry holding every type submitted with `inventory` in the linked program.
    ///
    /// Panics never: two built-ins with one name are a build defect and the later is skipped
    /// (the test suite checks there are none).
    pub fn with_builtins() -> Self {
        let mut registry = Registry::new();
        for reg in inventory::iter::<ComponentRegistration> {
            let _ = registry.add_type(Arc::new(reg.component_type()), Origin::Builtin);
        }
        let core_laws = crate::structure::law::BUILTIN_LAWS.iter();
        for reg in core_laws.chain(inventory::iter::<LawRegistration>) {
            if reg.constructor.kind() == reg.info.kind {
                let _ = registry.add_law(
                    reg.info,
                    LawFactory::Builtin(reg.constructor),
                    Origin::Builtin,
                );
            }
        }
        registry
    }

    /// Adds a type with a plain constructor; a taken name is an error naming both origins.
    pub fn add(
        &mut self,
        info: &'static StaticComponentInfo,
        factory: ComponentFactory,
        origin: Origin,
    ) -> Result<(), NameClash> {
        self.add_type(Arc::new(BuiltinType::from_static(info, factory)), origin)
    }

    /// Adds any [`ComponentType`] (plugin types come this way); a taken name is an error naming
    /// both origins.
    pub fn add_type(
        &mut self,
        factory: Arc<dyn ComponentType>,
        origin: Origin,
    ) -> Result<(), NameClash> {
        let info = factory.info().clone();
        self.check_free(&info.type_name, &origin)?;
        self.components.insert(
            info.type_name.to_string(),
            RegisteredComponent {
                info,
                factory,
                origin,
            },
        );
        Ok(())
    }

    /// Adds a law type; a taken name (law or component) is an error naming both origins.
    pub fn add_law(
        &mut self,
        info: &'static LawInfo,
        factory: LawFactory,
        origin: Origin,
    ) -> Result<(), NameClash> {
        self.check_free(info.type_name, &origin)?;
        self.laws.insert(
            info.type_name,
            RegisteredLaw {
                info,
                factory,
                origin,
            },
        );
        Ok(())
    }

    /// `Err` naming both origins when `type_name` is taken by a component or a law.
    pub fn check_free(&self, type_name: &str, origin: &Origin) -> Result<(), NameClash> {
        let existing = self
            .components
            .get(type_name)
            .map(|c| &c.origin)
            .or_else(|| self.laws.get(type_name).map(|l| &l.origin));
        match existing {
            Some(existing) => Err(NameClash {
                type_name: type_name.to_string(),
                existing: existing.clone(),
                new: origin.clone(),
            }),
            None => Ok(()),
        }
    }

    /// Looks up a law type.
    pub fn law(&self, type_name: &str) -> Option<&RegisteredLaw> {
        self.laws.get(type_name)
    }

    /// All law types, sorted by name.
    pub fn laws(&self) -> impl Iterator<Item = &RegisteredLaw> {
        self.laws.values()
    }

    /// Comma-separated names of the law types of `kind` (for error messages).
    pub fn law_names(&self, kind: LawKind) -> String {
        self.laws
            .values()
            .filter(|l| l.info.kind == kind)
            .map(|l| l.info.type_name)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Looks up a type.
    pub fn get(&self, type_name: &str) -> Option<&RegisteredComponent> {
        self.components.get(type_name)
    }

    /// All types, sorted by name.
    pub fn iter(&self) -> impl Iterator<Item = &RegisteredComponent> {
        self.components.values()
    }

    /// Number of types.
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// True when no type is registered.
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// Comma-separated type names (for error messages).
    pub fn type_names(&self) -> String {
        self.components
            .keys()
            .map(String::as_str)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The component type whose name is nearest to `name` (a misspelling, a missing domain
    /// prefix), if one is near enough to suggest.
    pub fn closest_type(&self, name: &str) -> Option<&str> {
        closest(name, self.components.keys().map(String::as_str))
    }
}

/// The candidate nearest to `name` by edit distance — against the whole name and against the
/// part after the domain (`volume` for `hydraulic.volume`) — when it is near enough (at least
/// 60 % alike); the first of equals.
pub fn closest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        let tail = c.rsplit_once('.').map_or(c, |(_, t)| t);
        let score = strsim::normalized_damerau_levenshtein(name, c)
            .max(strsim::normalized_damerau_levenshtein(name, tail));
        if score >= 0.6 && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}
