//! The guest side: what [`crate::export_plugin!`] puts into a plugin library. It wraps the
//! plugin's own `inventory` registrations (components in [`components`], structure laws in
//! [`laws`]) behind the ABI, every call under `catch_unwind`.
//!
//! Used through [`crate::export_plugin!`]; plugin authors never call these directly.

mod components;
mod laws;

use std::sync::Once;

use abi_stable::prefix_type::PrefixTypeTrait;
use abi_stable::std_types::RStr;

use super::abi::{PluginRoot, PluginRootRef};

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
        component_types: components::component_types,
        instance_info: components::instance_info,
        create_component: components::create_component,
        step_batch: components::step_batch,
        law_types: laws::law_types,
        create_contact_law: laws::create_contact_law,
        create_wear_law: laws::create_wear_law,
        create_gap_parametriser: laws::create_gap_parametriser,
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
