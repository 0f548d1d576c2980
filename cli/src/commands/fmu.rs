//! `percussim fmu export` and `percussim fmu info`: models as FMI 2.0 and 3.0 co-simulation FMUs
//! (book: fmi.md).

use std::path::Path;

use miette::miette;

/// `percussim fmu export [MODEL] --output NAME.fmu [--fmi 2|3] [--library LIB]
/// [--remote-structure ADDR]`.
pub fn export(
    model: Option<&Path>,
    output: &Path,
    library: Option<&Path>,
    fmi: u8,
    remote_structure: Option<&str>,
    quiet: bool,
) -> miette::Result<()> {
    if let Some(address) = remote_structure {
        super::serve::address(address)?;
    }
    let version = match fmi {
        2 => percussim_fmu::package::FmiVersion::Fmi2,
        3 => percussim_fmu::package::FmiVersion::Fmi3,
        other => {
            return Err(miette!(
                help = "--fmi 2 or --fmi 3",
                "FMI version {other}: percussim exports FMI 2.0 and 3.0"
            ))
        }
    };
    let m = super::load_model(model)?;
    let stem = model
        .and_then(|p| p.file_stem())
        .map_or("ref200".to_string(), |s| s.to_string_lossy().into_owned());
    let library = percussim_fmu::package::find_library(library).map_err(|e| miette!("{e}"))?;
    let done =
        percussim_fmu::package::export(&m, &stem, &library, output, version, remote_structure)
            .map_err(|e| {
                miette!(
                help =
                    "the model's [fmu] table lists the FMU's outputs and parameters (book: fmi.md)",
                "cannot export {}: {e}",
                m.path
            )
            })?;
    if !quiet {
        println!(
            "wrote {}: FMI {fmi}.0 co-simulation, model identifier {}, {} variables, GUID {}, {:.1} MB",
            output.display(),
            done.model_identifier,
            done.variables,
            done.guid,
            done.bytes as f64 / 1e6
        );
    }
    Ok(())
}

/// `percussim fmu info FILE.fmu`: the FMU's kinds, binary and variables.
pub fn info(file: &Path) -> miette::Result<()> {
    let i = percussim_fmu::info::read(file).map_err(|e| miette!("{e}"))?;
    println!(
        "{}: FMI {}, model {}",
        file.display(),
        i.fmi_version,
        i.model_name
    );
    println!("  guid                {}", i.guid);
    if let Some(id) = &i.cosimulation {
        println!("  co-simulation       {id}");
    }
    if let Some(id) = &i.model_exchange {
        println!("  model exchange      {id}");
    }
    match &i.binary {
        Some((path, true)) => println!("  binary              {path}"),
        Some((path, false)) => {
            println!("  binary              {path} MISSING: no binary for this platform")
        }
        None => println!("  binary              none (no modelIdentifier)"),
    }
    println!("  {} variables:", i.variables.len());
    let width = i
        .variables
        .iter()
        .map(|v| v.name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    println!(
        "    {:>5}  {:<width$}  {:<9}  {:<10}  {:<8}  {:<10}  {:>14}  description",
        "vr", "name", "causality", "variability", "type", "unit", "start"
    );
    for v in &i.variables {
        println!(
            "    {:>5}  {:<width$}  {:<9}  {:<10}  {:<8}  {:<10}  {:>14}  {}",
            v.value_reference,
            v.name,
            v.causality,
            v.variability,
            v.type_name,
            v.unit,
            v.start,
            v.description
        );
    }
    Ok(())
}
