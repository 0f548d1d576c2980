//! Builds the plugin crates for the tests, once per test binary.
//!
//! The first run compiles them (and percussim-core, twice: once with the feature that makes the
//! wrong-interface test plugin) with `cargo build` into `target/plugin-build`, a target directory
//! of their own so that the outer `cargo test` (which holds the lock of `target/`) does not
//! block; later runs find them fresh and take a second. Shared with `cli/tests/plugins.rs`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("plugins").is_dir() && d.join("core").is_dir())
        .expect("workspace root above the test crate")
        .to_path_buf()
}

/// The target directory of the plugin builds.
pub fn plugin_target_dir() -> PathBuf {
    workspace_root().join("target").join("plugin-build")
}

fn cargo_build(packages: &[&str], features: &[&str]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace_root())
        .arg("build")
        .arg("--quiet")
        .arg("--target-dir")
        .arg(plugin_target_dir());
    for p in packages {
        cmd.arg("-p").arg(p);
    }
    for f in features {
        cmd.arg("--features").arg(f);
    }
    let started = std::time::Instant::now();
    let out = cmd
        .output()
        .map_err(|e| format!("cannot run cargo to build the test plugins: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "building {packages:?} failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    eprintln!(
        "built plugins {packages:?} in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Panics with the build's error (every test that needs the plugins fails the same way; the
/// build is tried once).
fn check(built: &Result<(), String>) {
    if let Err(e) = built {
        panic!("{e}");
    }
}

fn so_path(package: &str) -> PathBuf {
    let lib = percussim_core::plugin::library_file_name(package);
    plugin_target_dir().join("debug").join(lib)
}

/// Path of the built `.so` of an example or test plugin crate (`tabulated-orifice`,
/// `aerated-cavity`, `oil-film-formula`, `power-law-wear`, `centroid-gap`, `test-panicking`,
/// `test-empty`),
/// building them all on first use.
pub fn plugin(name: &str) -> PathBuf {
    static BUILT: OnceLock<Result<(), String>> = OnceLock::new();
    check(BUILT.get_or_init(|| {
        cargo_build(
            &[
                "percussim-plugin-tabulated-orifice",
                "percussim-plugin-aerated-cavity",
                "percussim-plugin-test-panicking",
                "percussim-plugin-oil-film-formula",
                "percussim-plugin-power-law-wear",
                "percussim-plugin-centroid-gap",
                "percussim-plugin-test-empty",
            ],
            &[],
        )
    }));
    let path = so_path(&format!("percussim-plugin-{name}"));
    assert!(path.is_file(), "{} was not built", path.display());
    path
}

/// Path of `plugins/test-wrong-interface` built with `--features mismatch` (it exports another
/// interface version).
pub fn wrong_interface_plugin() -> PathBuf {
    static BUILT: OnceLock<Result<(), String>> = OnceLock::new();
    // Built on its own: features unify within one cargo invocation.
    check(BUILT.get_or_init(|| {
        cargo_build(
            &["percussim-plugin-test-wrong-interface"],
            &["percussim-plugin-test-wrong-interface/mismatch"],
        )
    }));
    so_path("percussim-plugin-test-wrong-interface")
}

/// Path of `plugins/test-wrong-layout` built with `--features mismatch` (the interface number of
/// this program, another layout: its percussim-core has one more field in an ABI type).
pub fn wrong_layout_plugin() -> PathBuf {
    static BUILT: OnceLock<Result<(), String>> = OnceLock::new();
    check(BUILT.get_or_init(|| {
        cargo_build(
            &["percussim-plugin-test-wrong-layout"],
            &["percussim-plugin-test-wrong-layout/mismatch"],
        )
    }));
    so_path("percussim-plugin-test-wrong-layout")
}
