//! `percussim plugin new NAME --kind component|contact|wear|gap [--path DIR]`: writes a ready
//! plugin crate.
//!
//! The crate depends on the percussim-core sources this program was built from, by path (found
//! at build time from this crate's manifest directory), and gets a copy of their workspace's
//! `Cargo.lock`, so it builds with the same dependency versions — offline, from what building
//! percussim already downloaded. Its files: `Cargo.toml`, `Cargo.lock`, `src/lib.rs` (the
//! export line), `src/<name>.rs` (the type with a test), `model.toml` (a model that uses it and
//! states what its run gives), `README.md`, `.gitignore`.

use std::path::{Path, PathBuf};

use miette::miette;

/// What a new plugin adds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// A network component (a signal-driven orifice, Q-type).
    Component,
    /// A contact law of the structure.
    Contact,
    /// A wear law of the structure (with a per-node history variable).
    Wear,
    /// A sealing-gap parametriser of the structure.
    Gap,
}

impl Kind {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Component => "component",
            Kind::Contact => "contact",
            Kind::Wear => "wear",
            Kind::Gap => "gap",
        }
    }
    fn label(self) -> &'static str {
        match self {
            Kind::Component => "component, Q-type",
            Kind::Contact => "contact law",
            Kind::Wear => "wear law",
            Kind::Gap => "gap parametriser",
        }
    }
    fn templates(self) -> (&'static str, &'static str) {
        match self {
            Kind::Component => (
                include_str!("templates/component.rs"),
                include_str!("templates/component.toml"),
            ),
            Kind::Contact => (
                include_str!("templates/contact.rs"),
                include_str!("templates/contact.toml"),
            ),
            Kind::Wear => (
                include_str!("templates/wear.rs"),
                include_str!("templates/wear.toml"),
            ),
            Kind::Gap => (
                include_str!("templates/gap.rs"),
                include_str!("templates/gap.toml"),
            ),
        }
    }
}

/// The source tree this program was built from (the workspace above the `cli` crate).
pub fn source_root() -> PathBuf {
    let cli = Path::new(env!("CARGO_MANIFEST_DIR"));
    cli.parent().unwrap_or(cli).to_path_buf()
}

/// The percussim-core sources this program was built from.
pub fn core_source() -> PathBuf {
    source_root().join("core")
}

/// The files of a new plugin crate `name` of `kind`, as (path relative to the crate, contents),
/// depending on percussim-core at `core_path`.
pub fn files(name: &str, kind: Kind, core_path: &Path) -> Vec<(PathBuf, String)> {
    let module = name.replace('-', "_");
    let type_name = format!("plugin.{module}");
    let lib = percussim_core::plugin::library_file_name(name);
    let core = core_path.display().to_string();
    let fill = |template: &str| {
        template
            .replace("@CRATE@", name)
            .replace("@MODULE@", &module)
            .replace("@TYPE@", &type_name)
            .replace("@LIB@", &lib)
            .replace("@KIND_LABEL@", kind.label())
            .replace("@KIND@", kind.name())
            .replace("@CORE_PATH@", &core.replace('\\', "/"))
    };
    let (code, model) = kind.templates();
    vec![
        (
            PathBuf::from("Cargo.toml"),
            fill(include_str!("templates/Cargo.toml.in")),
        ),
        (
            PathBuf::from("src/lib.rs"),
            fill(include_str!("templates/lib.rs")),
        ),
        (PathBuf::from(format!("src/{module}.rs")), fill(code)),
        (PathBuf::from("model.toml"), fill(model)),
        (
            PathBuf::from("README.md"),
            fill(include_str!("templates/README.md")),
        ),
        (
            PathBuf::from(".gitignore"),
            include_str!("templates/gitignore").to_string(),
        ),
    ]
}

/// Checks a crate name: a lowercase letter, then lowercase letters, digits, `-` and `_`.
fn check_name(name: &str) -> miette::Result<()> {
    let mut chars = name.chars();
    let ok = chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(miette!(
            "`{name}` is not a plugin name: use a lowercase letter, then lowercase letters, \
             digits, `-` and `_` (e.g. `my-orifice`)"
        ))
    }
}

/// `percussim plugin new`.
pub fn new_plugin(name: &str, kind: Kind, path: Option<&Path>) -> miette::Result<()> {
    check_name(name)?;
    let dir = path.map_or_else(|| PathBuf::from(name), Path::to_path_buf);
    if dir.exists() {
        let empty = std::fs::read_dir(&dir)
            .map(|mut d| d.next().is_none())
            .unwrap_or(false);
        if !empty {
            return Err(miette!(
                "`{}` exists and is not an empty directory: choose another --path",
                dir.display()
            ));
        }
    }
    let core = core_source();
    if !core.join("Cargo.toml").is_file() {
        return Err(miette!(
            "the percussim-core sources this program was built from are not at `{}` any more; \
             a plugin needs them (rebuild percussim from its sources, or write the dependency \
             on percussim-core by hand)",
            core.display()
        ));
    }
    let write = |rel: &Path, text: &str| -> miette::Result<()> {
        let file = dir.join(rel);
        if let Some(parent) = file.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| miette!("cannot create `{}`: {e}", parent.display()))?;
        }
        std::fs::write(&file, text).map_err(|e| miette!("cannot write `{}`: {e}", file.display()))
    };
    for (rel, text) in files(name, kind, &core) {
        write(&rel, &text)?;
    }
    // The dependency versions percussim was built with: the crate builds offline with them.
    let lock = source_root().join("Cargo.lock");
    let pinned = match std::fs::read_to_string(&lock) {
        Ok(text) => {
            write(Path::new("Cargo.lock"), &text)?;
            true
        }
        Err(_) => false,
    };
    let lib = percussim_core::plugin::library_file_name(name);
    println!(
        "wrote the {} plugin `{name}` (type `plugin.{}`) into {}",
        kind.name(),
        name.replace('-', "_"),
        dir.display()
    );
    println!(
        "  percussim-core: path {}{}",
        core.display(),
        if pinned {
            " (Cargo.lock copied from its workspace)"
        } else {
            ""
        }
    );
    println!("next:");
    println!("  cd {}", dir.display());
    println!("  cargo test && cargo build");
    println!("  percussim run model.toml        # loads target/debug/{lib}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked() {
        assert!(check_name("my-orifice").is_ok());
        assert!(check_name("wear_2").is_ok());
        for bad in ["", "My", "1x", "a b", "a.b", "ä"] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn every_placeholder_is_filled() {
        for kind in [Kind::Component, Kind::Contact, Kind::Wear, Kind::Gap] {
            for (path, text) in files("my-plugin", kind, Path::new("/src/core")) {
                assert!(!text.contains('@'), "{}: {text}", path.display());
            }
        }
    }
}
