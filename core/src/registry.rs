//! The registry: one table of component types keyed by type name.
//!
//! Built-in types register themselves with [`inventory::submit!`] of a [`ComponentRegistration`];
//! [`Registry::with_builtins`] collects them. Types from plugins are added by
//! [`Registry::load_plugin`] (through [`Registry::add`], which refuses a name that is already
//! taken and names both origins).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use crate::network::component::{Component, ComponentFactory, ComponentSetup};
use crate::network::metadata::ComponentInfo;
use crate::plugin::{LoadedPlugin, PluginError, PluginType};

/// A component type, submitted with `inventory::submit!` (by built-ins and plugins alike).
pub struct ComponentRegistration {
    /// Metadata.
    pub info: &'static ComponentInfo,
    /// Constructor.
    pub factory: ComponentFactory,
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

/// How a registered type makes instances.
#[derive(Clone, Debug)]
pub enum Factory {
    /// A constructor linked into the program.
    Builtin(ComponentFactory),
    /// A type of a loaded plugin.
    Plugin(Arc<PluginType>),
}

impl Factory {
    /// Creates an instance.
    pub fn create(&self, setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
        match self {
            Factory::Builtin(f) => f(setup),
            Factory::Plugin(t) => t.create(setup),
        }
    }
}

impl From<ComponentFactory> for Factory {
    fn from(f: ComponentFactory) -> Self {
        Factory::Builtin(f)
    }
}

/// One entry of the registry.
#[derive(Clone)]
pub struct RegisteredComponent {
    /// Metadata.
    pub info: &'static ComponentInfo,
    /// Constructor.
    pub factory: Factory,
    /// Origin.
    pub origin: Origin,
}

/// Error adding a type whose name is taken.
#[derive(Debug, thiserror::Error)]
#[error("component type `{type_name}` from {new} clashes with the one from {existing}")]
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
    components: BTreeMap<&'static str, RegisteredComponent>,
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
            let _ = registry.add(reg.info, reg.factory, Origin::Builtin);
        }
        registry
    }

    /// Adds a type with a plain constructor; a taken name is an error naming both origins.
    pub fn add(
        &mut self,
        info: &'static ComponentInfo,
        factory: ComponentFactory,
        origin: Origin,
    ) -> Result<(), NameClash> {
        self.add_factory(info, Factory::Builtin(factory), origin)
    }

    /// Adds a type with any [`Factory`] (plugin types come this way); a taken name is an error
    /// naming both origins.
    pub fn add_factory(
        &mut self,
        info: &'static ComponentInfo,
        factory: Factory,
        origin: Origin,
    ) -> Result<(), NameClash> {
        if let Some(existing) = self.components.get(info.type_name) {
            return Err(NameClash {
                type_name: info.type_name.to_string(),
                existing: existing.origin.clone(),
                new: origin,
            });
        }
        self.components.insert(
            info.type_name,
            RegisteredComponent {
                info,
                factory,
                origin,
            },
        );
        Ok(())
    }

    /// Loads the plugin library at `path` and adds its component types.
    ///
    /// Nothing is added when it fails: not a loadable library, not a percussim plugin, another
    /// interface version, a failed layout check, or a type name already taken (built-in or
    /// another plugin, or the same plugin loaded twice).
    pub fn load_plugin(&mut self, path: &Path) -> Result<LoadedPlugin, PluginError> {
        crate::plugin::load_plugin(self, path)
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
            .copied()
            .collect::<Vec<_>>()
            .join(", ")
    }
}
