//! `percussim plugin new`: the crates it writes build outside the workspace, load, and their
//! models give the numbers their comments work out by hand; the book's plugin tutorials are its
//! output, word for word.
//!
//! The crates are built one after the other into `target/plugin-build`, the target directory of
//! the test plugins, with the same settings (see `tests/plugins/build.rs`): percussim-core's
//! dependencies are compiled there once for all, then each crate takes seconds. They build with
//! `--offline`: the copied `Cargo.lock` pins what building percussim already downloaded.

#[path = "../../tests/plugins/build.rs"]
mod build;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn percussim() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percussim"));
    cmd.env_remove("PERCUSSIM_PLUGIN_PATH");
    cmd
}

fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("percussim-scaffold-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn ok(out: Output, what: &str) -> String {
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{what} failed:\n{stdout}\n{stderr}");
    stdout
}

/// `percussim plugin new NAME --kind KIND --path DIR`.
fn scaffold(name: &str, kind: &str, dir: &Path) {
    let out = percussim()
        .args(["plugin", "new", name, "--kind", kind, "--path"])
        .arg(dir)
        .output()
        .unwrap();
    let stdout = ok(out, "percussim plugin new");
    eprintln!("{stdout}");
    assert!(stdout.contains(&format!("plugin.{}", name.replace('-', "_"))));
}

/// `cargo <args>` in `dir`, offline, into the shared nested-build target directory.
fn cargo(dir: &Path, args: &[&str]) {
    let started = std::time::Instant::now();
    let status = build::nested_cargo(dir)
        .args(args)
        .arg("--offline")
        .env_remove("RUSTFLAGS")
        .status()
        .unwrap();
    assert!(
        status.success(),
        "cargo {args:?} in {} failed ({status}); its messages are above",
        dir.display()
    );
    eprintln!(
        "cargo {args:?} in {}: {:.1} s",
        dir.display(),
        started.elapsed().as_secs_f64()
    );
}

/// The library cargo built for crate `name`, copied to `<crate>/target/debug/` where the crate's
/// `model.toml` expects it (as a build without `CARGO_TARGET_DIR` leaves it).
fn place_library(dir: &Path, name: &str) -> PathBuf {
    let file = percussim_core::plugin::library_file_name(name);
    let built = build::plugin_target_dir().join("debug").join(&file);
    assert!(built.is_file(), "{} was not built", built.display());
    let placed = dir.join("target/debug").join(&file);
    std::fs::create_dir_all(placed.parent().unwrap()).unwrap();
    std::fs::copy(&built, &placed).unwrap();
    placed
}

/// A column of a CSV file by its header name.
fn column(csv: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{}: no column {name} in {header:?}", csv.display()));
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Scaffolds, tests, builds and loads a crate of `kind`; runs its model into `out`.
fn build_and_run(root: &Path, name: &str, kind: &str) -> PathBuf {
    let dir = root.join(name);
    scaffold(name, kind, &dir);
    for file in [
        "Cargo.toml",
        "Cargo.lock",
        "src/lib.rs",
        "model.toml",
        "README.md",
    ] {
        assert!(dir.join(file).is_file(), "{file} missing");
    }
    cargo(&dir, &["test", "--quiet"]);
    cargo(&dir, &["build", "--quiet"]);
    let lib = place_library(&dir, name);
    // The type is listed with its origin.
    let listing = ok(
        percussim()
            .arg("components")
            .arg("--plugin")
            .arg(&lib)
            .output()
            .unwrap(),
        "percussim components",
    );
    let type_name = format!("plugin.{}", name.replace('-', "_"));
    let line = listing
        .lines()
        .find(|l| l.starts_with(&type_name))
        .unwrap_or_else(|| panic!("{type_name} not listed"));
    assert!(line.contains("plugin "), "{line}");
    let model = dir.join("model.toml");
    ok(
        percussim().arg("check").arg(&model).output().unwrap(),
        "percussim check",
    );
    let out = dir.join("results");
    ok(
        percussim()
            .args(["run", "--quiet", "--no-plots"])
            .arg(&model)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap(),
        "percussim run",
    );
    out
}

/// One test for the four kinds, one after the other, so percussim-core is compiled once.
#[test]
fn scaffolded_plugins_build_outside_the_workspace_and_match_hand_calculations() {
    let root = temp_dir("crates");

    // Component: q = Kc·x·(p_supply − p_tank) = 1e-11 · 0.5 · (100e5 − 1e5).
    let out = build_and_run(&root, "my-orifice", "component");
    let q = column(&out.join("timeseries.csv"), "restriction.q");
    let x = column(&out.join("timeseries.csv"), "restriction.x");
    let exact = 1e-11 * 0.5 * (100e5 - 1e5);
    let last = *q.last().unwrap();
    eprintln!(
        "component: q = {last:.12e} m³/s vs {exact:.12e} (rel {:.1e}), x = {}",
        rel(last, exact),
        x.last().unwrap()
    );
    assert!(q.iter().all(|q| rel(*q, exact) < 1e-12), "{q:?}");
    assert_eq!(*x.last().unwrap(), 0.5);

    // Contact: the bottom face sinks into the plate by p/k = 10e6 / 1e13.
    let out = build_and_run(&root, "my-contact", "contact");
    let uz = column(&out.join("structure/history.csv"), "bottom.uz_m");
    let last = *uz.last().unwrap();
    eprintln!(
        "contact: bottom uz = {last:.6e} m vs −1.0e-6 (rel {:.2e})",
        rel(last, -1e-6)
    );
    assert!(rel(last, -1e-6) < 5e-3, "{last}");

    // Wear: 1 nm of coating at 2e-6 m/s, through at t₁ = 25 µs + 0.5 ms, then 2e-5 m/s.
    let out = build_and_run(&root, "my-wear", "wear");
    let depth = column(&out.join("structure/wear_sliding.csv"), "max_depth_m");
    let time = column(&out.join("structure/wear_sliding.csv"), "time_s");
    let (t, w) = (*time.last().unwrap(), *depth.last().unwrap());
    let t1 = 2.5e-5 + 1e-9 / 2e-6;
    let exact = 1e-9 + 2e-5 * (t - t1);
    eprintln!(
        "wear: max depth {w:.6e} m at t = {t:.6e} s vs {exact:.6e} (rel {:.2e})",
        rel(w, exact)
    );
    assert!((t - 1e-3).abs() < 1e-6, "{t}");
    assert!(rel(w, exact) < 0.01, "{w} vs {exact}");
    // The slopes: 2e-6 m/s in the coating (0.1 – 0.45 ms), 2e-5 m/s after (0.6 – 1.0 ms). (The
    // depth itself lags the hand value by the few µs the damped block takes to follow the
    // load ramp: 0.8 % at the end.)
    let at = |t0: f64| {
        (0..time.len())
            .min_by(|&a, &b| (time[a] - t0).abs().total_cmp(&(time[b] - t0).abs()))
            .unwrap()
    };
    let slope = |a: usize, b: usize| (depth[b] - depth[a]) / (time[b] - time[a]);
    let coating = slope(at(1e-4), at(4.5e-4));
    let substrate = slope(at(6e-4), at(1e-3));
    eprintln!(
        "wear: rate {coating:.6e} m/s in the coating (rel {:.2e} to 2e-6), {substrate:.6e} m/s \
         after (rel {:.2e} to 2e-5)",
        rel(coating, 2e-6),
        rel(substrate, 2e-5)
    );
    assert!(rel(coating, 2e-6) < 2e-3, "{coating}");
    assert!(rel(substrate, 2e-5) < 2e-3, "{substrate}");
    // The history variable is written with the wear fields: all coating gone at the end.
    let vtus: Vec<PathBuf> = std::fs::read_dir(out.join("structure"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "vtu"))
        .collect();
    let last_frame = vtus.iter().max().expect("VTU frames");
    let vtu = std::fs::read_to_string(last_frame).unwrap();
    // The frame's arrays are VTK "binary": base64 of a UInt64 byte count and the f64 values.
    let field = |name: &str| -> Vec<f64> {
        use base64::Engine as _;
        let text = vtu
            .split(&format!("Name=\"{name}\" format=\"binary\">\n"))
            .nth(1)
            .unwrap_or_else(|| panic!("no {name} in the VTU frame"))
            .lines()
            .next()
            .unwrap();
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(text)
            .unwrap();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert_eq!(n, bytes.len() - 8, "{name}: header and data agree");
        bytes[8..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    // Segment integration (the default with wear): every node of the face wears alike.
    let worn: Vec<f64> = field("wear_depth")
        .into_iter()
        .filter(|d| *d > 0.0)
        .collect();
    let (lo, hi) = worn
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
    eprintln!("wear: {} nodes worn, {lo:.6e} .. {hi:.6e} m", worn.len());
    assert_eq!(worn.len(), 9, "the 3 × 3 nodes of the face");
    assert!(hi / lo < 1.01, "{lo} .. {hi}");
    let values = field("wear_coating_left_m");
    assert!(!values.is_empty());
    // Nodes of the face: 0 left; nodes elsewhere keep the initial 1 nm.
    assert!(values.contains(&0.0), "{values:?}");
    assert!(values.iter().all(|v| *v == 0.0 || *v == 1e-9), "{values:?}");

    // Gap: h = 0.0202 − 0.02, e = 50 µm, exact on circles.
    let out = build_and_run(&root, "my-gap", "gap");
    let h = column(&out.join("structure/gaps.csv"), "seal.h_m");
    let e = column(&out.join("structure/gaps.csv"), "seal.e_m");
    eprintln!(
        "gap: h = {:.12e} m (rel {:.1e}), e = {:.12e} m (rel {:.1e})",
        h[0],
        rel(h[0], 2e-4),
        e[0],
        rel(e[0], 5e-5)
    );
    assert!(rel(h[0], 0.0202 - 0.02) < 1e-9);
    assert!(rel(e[0], 5e-5) < 1e-6);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn plugin_new_refuses_bad_names_and_full_directories() {
    let dir = temp_dir("refuse");
    let out = percussim()
        .args(["plugin", "new", "My Plugin", "--kind", "wear", "--path"])
        .arg(dir.join("x"))
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    assert!(!out.status.success());
    assert!(stderr.contains("is not a plugin name"), "{stderr}");
    std::fs::write(dir.join("keep.txt"), "mine").unwrap();
    let out = percussim()
        .args(["plugin", "new", "ok", "--kind", "gap", "--path"])
        .arg(&dir)
        .output()
        .unwrap();
    let (_, stderr) = text(&out);
    assert!(!out.status.success());
    assert!(stderr.contains("is not an empty directory"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(dir.join("keep.txt")).unwrap(),
        "mine"
    );
}

/// The placeholder the tutorials show for the percussim-core path.
const CORE_PLACEHOLDER: &str = "/path/to/percussim/core";

/// The tutorial `page` with every block after a `<!-- scaffold: FILE -->` marker replaced by
/// FILE of the crate in `dir` (its percussim-core path shown as [`CORE_PLACEHOLDER`]).
fn with_scaffold_blocks(page: &str, dir: &Path) -> (String, usize) {
    let core = percussim_core_path();
    let mut out = String::new();
    let mut lines = page.lines();
    let mut count = 0;
    while let Some(line) = lines.next() {
        out.push_str(line);
        out.push('\n');
        let Some(file) = line
            .strip_prefix("<!-- scaffold: ")
            .and_then(|l| l.strip_suffix(" -->"))
        else {
            continue;
        };
        let fence = lines.next().expect("a code block after the marker");
        assert!(fence.starts_with("```"), "{fence}");
        out.push_str(fence);
        out.push('\n');
        for l in lines.by_ref() {
            if l == "```" {
                break;
            }
        }
        let text = std::fs::read_to_string(dir.join(file))
            .unwrap_or_else(|e| panic!("{file}: {e}"))
            .replace(&core, CORE_PLACEHOLDER);
        out.push_str(&text);
        if !text.ends_with('\n') {
            out.push('\n');
        }
        out.push_str("```\n");
        count += 1;
    }
    (out, count)
}

fn percussim_core_path() -> String {
    build::workspace_root()
        .join("core")
        .display()
        .to_string()
        .replace('\\', "/")
}

/// The tutorials show the scaffold's files verbatim (so a reader of the raw Markdown sees the
/// code, and it cannot drift from what the command writes and the test above builds). With
/// `PERCUSSIM_BLESS=1` the pages are rewritten from the scaffold.
#[test]
fn the_plugin_tutorials_are_the_scaffold_output() {
    let root = temp_dir("tutorials");
    for (page, name, kind) in [
        ("tutorial-first-plugin.md", "my-orifice", "component"),
        ("tutorial-wear-law.md", "my-wear", "wear"),
    ] {
        let dir = root.join(name);
        scaffold(name, kind, &dir);
        let path = build::workspace_root().join("sdk-docs/src").join(page);
        let written = std::fs::read_to_string(&path).unwrap();
        assert!(
            written.contains(&format!("percussim plugin new {name} --kind {kind}")),
            "{page} starts from the scaffold"
        );
        let (expected, blocks) = with_scaffold_blocks(&written, &dir);
        assert!(blocks >= 4, "{page}: {blocks} scaffold blocks");
        assert!(!written.contains("{{#include"), "{page}");
        if std::env::var_os("PERCUSSIM_BLESS").is_some() {
            std::fs::write(&path, &expected).unwrap();
            continue;
        }
        assert!(
            written == expected,
            "{page} differs from the output of `percussim plugin new {name} --kind {kind}`; \
             rewrite it with PERCUSSIM_BLESS=1 cargo test -p percussim --test scaffold"
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}
