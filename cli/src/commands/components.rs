//! `percussim components`: every type with ports and parameters, from the metadata.

use percussim_core::reference::{
    component_reference_markdown, default_text, range_text, role_name as role,
};

use percussim_core::network::ParamSpec;

use crate::Format;

/// Prints the component list.
pub fn components(format: Format) -> miette::Result<()> {
    let registry = crate::plugins::registry(None)?;
    match format {
        Format::Markdown => print!("{}", component_reference_markdown(&registry)),
        Format::Json => {
            let mut list: Vec<serde_json::Value> = registry
                .iter()
                .map(|r| {
                    let mut v = serde_json::to_value(&*r.info).unwrap_or_default();
                    v["origin"] = serde_json::Value::String(r.origin.to_string());
                    v
                })
                .collect();
            list.extend(registry.laws().map(|r| {
                serde_json::json!({
                    "type_name": r.info.type_name,
                    "kind": r.info.kind.label(),
                    "description": r.info.description,
                    "params": r.info.params,
                    "origin": r.origin.to_string(),
                })
            }));
            println!(
                "{}",
                serde_json::to_string_pretty(&list).unwrap_or_default()
            );
        }
        Format::Text => {
            for reg in registry.iter() {
                let info = &reg.info;
                println!(
                    "{} ({}-type, {})",
                    info.type_name,
                    info.kind.letter(),
                    reg.origin
                );
                println!("    {}", info.description);
                for p in info.ports.iter() {
                    println!(
                        "    port  {:<10} {:<10} {:<10} {}",
                        p.name,
                        p.domain.name(),
                        role(p.role),
                        p.description
                    );
                }
                print_params(&info.params);
                println!();
            }
            for reg in registry.laws() {
                let info = reg.info;
                println!("{} ({}, {})", info.type_name, info.kind, reg.origin);
                println!("    {}", info.description);
                print_params(info.params);
                println!();
            }
        }
    }
    Ok(())
}

/// The parameter lines of a type.
fn print_params(params: &[ParamSpec]) {
    for p in params {
        println!(
            "    param {:<10} {:<8} default {:<12} range {}  {}",
            p.name,
            p.unit,
            default_text(p.default),
            range_text(p),
            p.description
        );
    }
}
