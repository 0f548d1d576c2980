//! The plugin SDK: component types in dynamically loaded libraries.
//!
//! A plugin is a `cdylib` crate that depends on `percussim-core` only. Its components (and its
//! law types, [`crate::structure::law::LawRegistration`]) are written
//! exactly like built-ins — the same [`crate::network::Component`] trait, the same
//! [`crate::network::ComponentInfo`] metadata, the same `inventory::submit!` of a
//! [`crate::registry::ComponentRegistration`] (written `percussim_core::inventory::submit!`: a
//! plugin needs no `inventory` dependency of its own) — plus one line that exports them all,
//! components and laws:
//!
//! ```ignore
//! use percussim_core::network::*;
//! use percussim_core::registry::ComponentRegistration;
//!
//! static INFO: StaticComponentInfo = StaticComponentInfo { type_name: "plugin.my_orifice", /* ... */ };
//! percussim_core::inventory::submit! { ComponentRegistration::new(&INFO, create) }
//! fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> { /* ... */ }
//!
//! percussim_core::export_plugin!(name = "my-plugin");
//! ```
//!
//! The host loads it with [`crate::registry::Registry::load_plugin`] (the CLI: `--plugin PATH`,
//! `[plugins] paths` in a model file, or every library — `*.so`, `*.dylib` or `*.dll`, the
//! platform's [`std::env::consts::DLL_SUFFIX`] — in the directories of `PERCUSSIM_PLUGIN_PATH`),
//! and its types join the registry beside the built-ins.
//!
//! # How it is checked
//!
//! 1. The library must export the plain symbol `PERCUSSIM_PLUGIN_INTERFACE: u32`; it is read
//!    first, with `libloading`, and must equal [`PLUGIN_INTERFACE_VERSION`] — a mismatch gives a
//!    short message naming both versions.
//! 2. Then `abi_stable` checks the layout of every type crossing the boundary ([`abi`]), as a
//!    second line of defence. A mismatch is told in one line naming the type that differs and
//!    both sides' layout hashes ([`layout`]); `abi_stable`'s long report is only in
//!    [`PluginError::details`].
//!
//! # What crosses
//!
//! Metadata crosses once per type, as `#[repr(C)]` descriptors with owned strings
//! ([`ffi::FfiComponentInfo`]), and again per instance when assembly asks for the metadata of an
//! instance with its parameter values (`PluginRoot::instance_info`: a plugin type may give each
//! instance its own ports and variables). The host keeps it as `Arc<ComponentInfo>`; nothing is
//! leaked. Each instance is a `#[sabi_trait]` object: one call per component per step, with node
//! data as raw parts (pointers and lengths of the three node slices) that the plugin side turns
//! back into [`crate::network::Nodes`]. Parameters cross as reals, lists or texts; recorded
//! variables are bound by name once and read by the plugin's handle. Every plugin-side call
//! runs the user code under `catch_unwind`: a panic becomes an error value (in `step`, a failure
//! of the step naming the plugin and the component type).
//!
//! Batches: at assembly, every run of two or more consecutive instances of one plugin type in a
//! stage (S, C or Q) becomes one [`host::PluginBatch`] stepper: it owns the run's objects and
//! steps them all, in the same order, in one call (`PluginRoot::step_batch`, one `catch_unwind`
//! per batch and step); the results are those of stepping them one by one, and a failure is
//! still traced to the instance that failed.
//!
//! # Layout
//!
//! [`ffi`] holds what both interfaces share; [`abi`] (components, the root module) and
//! [`law_abi`] (structure laws) build on it. [`guest`] is what a plugin library runs, [`host`]
//! what the program runs; neither uses the other.
//!
//! Structure laws ([`crate::structure::law`]: contact laws, wear laws, gap parametrisers) cross
//! the same way ([`law_abi`]): metadata once, then one call per contact side (or gap) per
//! evaluation with the whole batch as slices; a panic becomes a law error that stops the run
//! with the law, the contact or gap and the time.
//!
//! The root module is an `abi_stable` prefix type, so later interface versions may append
//! optional fields.

pub mod abi;
pub mod ffi;
#[doc(hidden)]
pub mod guest;
pub mod host;
pub mod law_abi;
pub mod layout;

pub use abi::{PluginRoot, PluginRootRef};
pub use host::{
    is_library_file, library_file_name, load_plugin, plugins_from_env, plugins_in_search_path,
    LoadedPlugin, PluginError, PluginLawType, PluginType,
};
pub use layout::{hash_text, layout_hash};

#[doc(hidden)]
pub use abi_stable;

/// Version of the plugin interface: bumped on any change to the types in [`abi`] or to what the
/// plugin side of [`crate::export_plugin!`] does with them.
pub const PLUGIN_INTERFACE_VERSION: u32 = 4;

/// The interface version [`crate::export_plugin!`] writes into a plugin. Equal to
/// [`PLUGIN_INTERFACE_VERSION`] except with the `test-interface-mismatch` feature, which the
/// test suite uses to build a plugin "from another version".
pub const EXPORTED_INTERFACE_VERSION: u32 = if cfg!(feature = "test-interface-mismatch") {
    PLUGIN_INTERFACE_VERSION + 1
} else {
    PLUGIN_INTERFACE_VERSION
};

/// Name of the plain interface-version symbol, nul-terminated.
pub const INTERFACE_SYMBOL: &[u8] = b"PERCUSSIM_PLUGIN_INTERFACE\0";

/// Environment variable listing plugin directories (separated like `PATH`: `:`, `;` on Windows).
pub const PLUGIN_PATH_VAR: &str = "PERCUSSIM_PLUGIN_PATH";

/// Exports every type registered with `percussim_core::inventory::submit!` in this crate — the
/// component types ([`crate::registry::ComponentRegistration`]) and the structure laws
/// ([`crate::structure::law::LawRegistration`]: contact laws, wear laws, gap parametrisers)
/// alike — as a percussim plugin. Put it once in the root of a `cdylib` crate:
///
/// ```ignore
/// percussim_core::export_plugin!(name = "tabulated-orifice");
/// ```
///
/// It emits the `PERCUSSIM_PLUGIN_INTERFACE` symbol and the `abi_stable` root module. A crate
/// that registers nothing still loads (the program warns that it adds no types).
/// `percussim plugin new` writes a crate with this line.
#[macro_export]
macro_rules! export_plugin {
    (name = $name:expr $(,)?) => {
        /// The percussim plugin interface version this library was built against.
        #[no_mangle]
        pub static PERCUSSIM_PLUGIN_INTERFACE: u32 = $crate::plugin::EXPORTED_INTERFACE_VERSION;

        fn __percussim_plugin_root() -> $crate::plugin::PluginRootRef {
            $crate::plugin::guest::plugin_root($name, env!("CARGO_PKG_VERSION"))
        }

        /// The `abi_stable` library header (what `#[export_root_module]` emits; the name is
        /// `abi_stable::library::ROOT_MODULE_LOADER_NAME`, checked by percussim-core's tests).
        #[no_mangle]
        pub static _1as_0lib_1header_0root_bmodule_bloader:
            $crate::plugin::abi_stable::library::LibHeader = {
            extern "C" fn __percussim_erased_root_module(
            ) -> $crate::plugin::abi_stable::library::RootModuleResult {
                $crate::plugin::abi_stable::library::__call_root_module_loader(
                    __percussim_plugin_root,
                )
            }
            // SAFETY: the constructor returns the root module of type `PluginRootRef`.
            unsafe {
                $crate::plugin::abi_stable::library::LibHeader::from_constructor::<
                    $crate::plugin::PluginRootRef,
                >(
                    __percussim_erased_root_module,
                    $crate::plugin::abi_stable::library::CheckTypeLayout::Yes,
                )
            }
        };
    };
}

#[cfg(test)]
mod tests {
    #[test]
    fn header_symbol_name_is_abi_stables() {
        assert_eq!(
            abi_stable::library::ROOT_MODULE_LOADER_NAME,
            "_1as_0lib_1header_0root_bmodule_bloader"
        );
    }
}
