//! Builds the plugin crates for the tests, once per test binary.
//!
//! The plugins are `cdylib`s, which `cargo test --workspace` does not produce, so a test that
//! needs one runs a nested `cargo build` into `target/plugin-build`: a target directory of its
//! own, because the outer `cargo test` holds the lock of `target/` while the tests run. The
//! scaffold tests (`cli/tests/scaffold.rs`) build their crates into the same directory with the
//! same settings ([`nested_cargo`]), so percussim-core's dependencies are compiled there once
//! for all of them. The nested builds are unoptimised and carry no debug information: they are
//! loaded by short test runs, and a fresh clone should not compile the dependency tree at full
//! optimisation a second time. Cargo's own progress lines go to the test's real standard error
//! (the harness does not capture a child process), so a first build is visible in the log.
//! Later runs find everything fresh and take a second. Shared with `cli/tests/plugins.rs`.

#![allow(dead_code)]

use std::io::Write as _;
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

/// A `cargo` command with the settings of every nested test build: the shared target directory
/// `target/plugin-build`, no optimisation, no debug information. `cargo`'s standard error is the
/// test's, so its `Compiling …` lines show in the log.
pub fn nested_cargo(dir: &Path) -> Command {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(dir)
        .env("CARGO_TARGET_DIR", plugin_target_dir())
        .args(["--config", "profile.dev.opt-level=0"])
        .args(["--config", "profile.dev.package.\"*\".opt-level=0"])
        .args(["--config", "profile.dev.debug=0"])
        .stderr(std::process::Stdio::inherit());
    cmd
}

fn cargo_build(packages: &[&str], features: &[&str]) -> Result<(), String> {
    let mut cmd = nested_cargo(&workspace_root());
    cmd.arg("build");
    for p in packages {
        cmd.arg("-p").arg(p);
    }
    for f in features {
        cmd.arg("--features").arg(f);
    }
    let started = std::time::Instant::now();
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run cargo to build the test plugins: {e}"))?;
    if !status.success() {
        return Err(format!(
            "building {packages:?} failed ({status}); cargo's messages are above"
        ));
    }
    // Past the harness's capture, to the log, with cargo's lines.
    let _ = writeln!(
        std::io::stderr(),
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
