//! `percussim fmu export`: a model as an FMI 2.0 co-simulation FMU (book: fmi.md#the-archive).
//!
//! The archive holds `modelDescription.xml`, the FMU library (this crate's cdylib, which
//! exports both the FMI 2.0 and the 3.0 functions) as `binaries/linux64/<modelIdentifier>.so`
//! (FMI 2.0) or `binaries/x86_64-linux/<modelIdentifier>.so` (FMI 3.0), and the model file as
//! `resources/model.toml`, which the library reads when it is instantiated.

use std::io::Write;
use std::path::{Path, PathBuf};

use percussim_core::model::Model;
use percussim_core::registry::Registry;

use crate::description::{
    model_description, model_description_3, model_identifier, DescriptionInfo,
};

/// The FMI version of an export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `binaries/linux64/`.
    Fmi2,
    /// FMI 3.0: `binaries/x86_64-linux/`.
    Fmi3,
}

/// The FMU library's file name as cargo builds it.
pub const LIBRARY_FILE: &str = "libpercussim_fmu.so";

/// Where the FMU library is: `PERCUSSIM_FMU_LIBRARY`, else beside the running program (as cargo
/// lays out `target/<profile>/` — the program, and the library in `deps/`), the newest found.
pub fn find_library(explicit: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = explicit {
        return if p.is_file() {
            Ok(p.to_path_buf())
        } else {
            Err(format!("the FMU library {} does not exist", p.display()))
        };
    }
    if let Some(p) = std::env::var_os("PERCUSSIM_FMU_LIBRARY") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!(
                "PERCUSSIM_FMU_LIBRARY names {}, which does not exist",
                p.display()
            ))
        };
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let candidates = [
        dir.join(LIBRARY_FILE),
        dir.join("deps").join(LIBRARY_FILE),
        dir.join("..").join(LIBRARY_FILE),
        dir.join("..").join("deps").join(LIBRARY_FILE),
    ];
    // The newest: cargo refreshes `deps/` whenever the CLI is built, the copy beside the program
    // only when the library's own package is, so the copy can be stale.
    candidates
        .iter()
        .filter_map(|p| Some((std::fs::metadata(p).ok()?.modified().ok()?, p)))
        .max_by_key(|(modified, _)| *modified)
        .map(|(_, p)| p.clone())
        .ok_or_else(|| {
            format!(
                "cannot find the FMU library {LIBRARY_FILE} beside {} (looked in {}); build it with `cargo build --release -p percussim-fmu`, or name it with --library or PERCUSSIM_FMU_LIBRARY",
                exe.display(),
                candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}

/// What an export wrote.
#[derive(Clone, Debug)]
pub struct Exported {
    /// The FMU's `modelIdentifier`.
    pub model_identifier: String,
    /// Its GUID.
    pub guid: String,
    /// Parameters and outputs.
    pub variables: usize,
    /// The archive's size in bytes.
    pub bytes: u64,
}

/// The file under `resources/` that names the structure server of a thin-client FMU.
pub const REMOTE_STRUCTURE_FILE: &str = "remote-structure";

/// The structure server a thin-client FMU couples to: the address in `resources/remote-structure`
/// (`None` when the FMU runs its structure itself).
pub fn remote_structure_of(resources: &Path) -> Result<Option<String>, String> {
    let path = resources.join(REMOTE_STRUCTURE_FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => Ok(Some(text.trim().to_string())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("cannot read {}: {e}", path.display())),
    }
}

/// The folder under `resources/` that holds the model's plugin libraries.
pub const PLUGIN_FOLDER: &str = "plugins";

/// The model's `[plugins] paths` as they go into the archive: `resources/plugins/<k>-<file>`, `k`
/// the entry's index (so the FMU loads them in the model's order).
fn packed_plugins(model: &Model) -> Result<Vec<(String, PathBuf)>, String> {
    model
        .plugin_paths()
        .into_iter()
        .enumerate()
        .map(|(k, path)| {
            let file = path
                .file_name()
                .ok_or_else(|| format!("plugin path {} names no file", path.display()))?;
            Ok((format!("{k}-{}", file.to_string_lossy()), path))
        })
        .collect()
}

/// The Gmsh files of the structure's parts as they go into the archive: at their path under
/// `resources/`, so that the FMU's `resources/model.toml` finds them where the model file found
/// them. A path that leaves the model file's folder (absolute, or with `..`) cannot be packed so.
fn packed_meshes(model: &Model) -> Result<Vec<(String, PathBuf)>, String> {
    let Some(structure) = &model.file.structure else {
        return Ok(Vec::new());
    };
    let mut meshes = Vec::new();
    for part in &structure.get_ref().part {
        let percussim_core::structure::input::MeshToml::Gmsh { file, .. } = &part.mesh else {
            continue;
        };
        let written = Path::new(file);
        let inside = written.components().all(|c| {
            matches!(
                c,
                std::path::Component::Normal(_) | std::path::Component::CurDir
            )
        });
        if !inside {
            return Err(format!(
                "part `{}`: its mesh file `{file}` is not inside the model file's folder, so the FMU cannot carry it at the same place; put the mesh beside the model (or below it)",
                part.name
            ));
        }
        let name = written
            .components()
            .filter_map(|c| match c {
                std::path::Component::Normal(n) => Some(n.to_string_lossy().into_owned()),
                _ => None,
            })
            .collect::<Vec<_>>()
            .join("/");
        // Two parts may share a file; it goes in once.
        if !meshes.iter().any(|(n, _)| *n == name) {
            meshes.push((name, PathBuf::from(model.model_relative(file))));
        }
    }
    Ok(meshes)
}

/// The registry an FMU builds its model with: the built-in components and the plugins packed
/// in `resources/plugins/` (found beside `resources/model.toml`), loaded in their order. The
/// model's own `[plugins] paths` are not used inside the FMU: they name files on the machine
/// that exported it.
pub fn registry_with_packed_plugins(resources: &Path) -> Result<Registry, String> {
    let mut registry = crate::registry();
    let folder = resources.join(PLUGIN_FOLDER);
    let Ok(entries) = std::fs::read_dir(&folder) else {
        return Ok(registry);
    };
    let mut libraries: Vec<(usize, PathBuf)> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let k = name.split_once('-')?.0.parse().ok()?;
            Some((k, e.path()))
        })
        .collect();
    libraries.sort();
    for (_, library) in libraries {
        registry
            .load_plugin(&library)
            .map_err(|e| format!("the FMU's plugin {}: {e}", library.display()))?;
    }
    Ok(registry)
}

/// Packs `model` (whose file stem names the FMU's library) into the FMI `fmi` archive `output`, with
/// the FMU library at `library`. The model is built once to resolve its `[fmu]` interface and
/// its start values; the archive is written under a temporary name and renamed into place.
pub fn export(
    model: &Model,
    stem: &str,
    library: &Path,
    output: &Path,
    fmi: FmiVersion,
    remote_structure: Option<&str>,
) -> Result<Exported, String> {
    let mut registry = crate::registry();
    model
        .load_plugins(&mut registry)
        .map_err(|e| e.to_string())?;
    let plugins = packed_plugins(model)?;
    let meshes = packed_meshes(model)?;
    let (built, interface) = model.build_fmu(&registry).map_err(|e| e.to_string())?;
    if remote_structure.is_some() && built.coupling.is_none() {
        return Err(
            "--remote-structure: the model has no [[coupling]] tables, so no structure to serve"
                .into(),
        );
    }
    if built.structure.is_some() && built.coupling.is_none() {
        return Err(
            "the model's [structure] is not coupled to its network: an FMU steps a network, and a coupled structure with it ([[coupling]] tables; book: fmi.md)"
                .into(),
        );
    }
    if interface.variables.is_empty() {
        return Err(
            "the model has no [fmu] table (or an empty one): list its outputs and parameters, e.g. [fmu] outputs = [\"piston_mass.x\"], parameters = [\"supply.p\"]"
                .into(),
        );
    }
    let model_identifier = model_identifier(stem);
    let guid = crate::guid(&model.source);
    let info = DescriptionInfo {
        model_name: model
            .file
            .model
            .name
            .clone()
            .unwrap_or_else(|| stem.to_string()),
        description: model.file.model.description.clone().unwrap_or_default(),
        guid: guid.clone(),
        model_identifier: model_identifier.clone(),
        step_size_s: built.simulation.network.dt,
        stop_time_s: built.stop_time_s,
    };
    let (xml, platform) = match fmi {
        FmiVersion::Fmi2 => (model_description(&info, &interface), "linux64"),
        FmiVersion::Fmi3 => (model_description_3(&info, &interface), "x86_64-linux"),
    };
    let binary = std::fs::read(library)
        .map_err(|e| format!("cannot read the FMU library {}: {e}", library.display()))?;

    let dir = output.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let tmp = tempfile::NamedTempFile::new_in(dir)
        .map_err(|e| format!("cannot write into {}: {e}", dir.display()))?;
    {
        let mut zip = zip::ZipWriter::new(tmp.as_file());
        let deflated = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let mut put = |name: &str, bytes: &[u8]| -> Result<(), String> {
            zip.start_file(name, deflated)
                .and_then(|_| zip.write_all(bytes).map_err(Into::into))
                .map_err(|e| format!("cannot write {name} into {}: {e}", output.display()))
        };
        put("modelDescription.xml", xml.as_bytes())?;
        put(
            &format!("binaries/{platform}/{model_identifier}.so"),
            &binary,
        )?;
        put("resources/model.toml", model.source.as_bytes())?;
        if let Some(address) = remote_structure {
            put(
                &format!("resources/{REMOTE_STRUCTURE_FILE}"),
                format!("{address}\n").as_bytes(),
            )?;
        }
        for (name, path) in &meshes {
            let bytes = std::fs::read(path)
                .map_err(|e| format!("cannot read the mesh {}: {e}", path.display()))?;
            put(&format!("resources/{name}"), &bytes)?;
        }
        for (name, path) in &plugins {
            let bytes = std::fs::read(path)
                .map_err(|e| format!("cannot read the plugin {}: {e}", path.display()))?;
            put(&format!("resources/{PLUGIN_FOLDER}/{name}"), &bytes)?;
        }
        zip.finish()
            .map_err(|e| format!("cannot finish {}: {e}", output.display()))?;
    }
    tmp.persist(output)
        .map_err(|e| format!("cannot write {}: {e}", output.display()))?;
    let bytes = std::fs::metadata(output).map(|m| m.len()).unwrap_or(0);
    Ok(Exported {
        model_identifier,
        guid,
        variables: interface.variables.len(),
        bytes,
    })
}
