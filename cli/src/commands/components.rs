//! `percussim components`: every type with ports and parameters, from the metadata.

use percussim_core::reference::{
    component_reference_markdown, default_text, range_text, role_name as role,
};

use percussim_core::network::metadata::port_variables;
use percussim_core::network::{ComponentInfo, Domain, ParamSpec};

use std::fmt::Write as _;
use std::io::Write as _;

use crate::Format;

/// Prints the component list. A reader that stops early (`percussim components | head`) ends the
/// listing quietly: a closed pipe is not an error.
pub fn components(format: Format) -> miette::Result<()> {
    let registry = crate::plugins::registry(None)?;
    let mut out = String::new();
    match format {
        Format::Markdown => out = component_reference_markdown(&registry),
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
            out = serde_json::to_string_pretty(&list).unwrap_or_default() + "\n";
        }
        Format::Text => {
            for reg in registry.iter() {
                let info = &reg.info;
                let _ = writeln!(
                    out,
                    "{} ({}-type, {})",
                    info.type_name,
                    info.kind.letter(),
                    reg.origin
                );
                let _ = writeln!(out, "    {}", info.description);
                for p in info.ports.iter() {
                    let _ = writeln!(
                        out,
                        "    port  {:<10} {:<10} {:<10} {}",
                        p.name,
                        p.domain.name(),
                        role(p.role),
                        p.description
                    );
                }
                print_params(&mut out, &info.params);
                print_variables(&mut out, info);
                out.push('\n');
            }
            for reg in registry.laws() {
                let info = reg.info;
                let _ = writeln!(out, "{} ({}, {})", info.type_name, info.kind, reg.origin);
                let _ = writeln!(out, "    {}", info.description);
                print_params(&mut out, info.params);
                out.push('\n');
            }
        }
    }
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(out.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(miette::miette!("cannot write the component list: {e}"))
        }
        _ => Ok(()),
    }
}

/// The recordable variables of a type, as a `record` list names them after the instance's name:
/// its own variables (`NAME.var`), then each port's node variables (`NAME.PORT.var`; a signal
/// port is recorded by its name, `NAME.PORT`).
fn print_variables(out: &mut String, info: &ComponentInfo) {
    for v in info.variables.iter() {
        let _ = writeln!(
            out,
            "    var   {:<10} {:<8} {}",
            v.name, v.unit, v.description
        );
    }
    for p in info.ports.iter() {
        if p.domain == Domain::Signal {
            let _ = writeln!(out, "    var   {:<19} (the signal port's value)", p.name);
            continue;
        }
        let names: Vec<&str> = port_variables(p.domain)
            .iter()
            .map(|v| v.name.as_ref())
            .collect();
        let _ = writeln!(
            out,
            "    var   {}.{{{}}}  (the port's node)",
            p.name,
            names.join(",")
        );
    }
}

/// The parameter lines of a type.
fn print_params(out: &mut String, params: &[ParamSpec]) {
    for p in params {
        let _ = writeln!(
            out,
            "    param {:<10} {:<8} default {:<12} range {}  {}",
            p.name,
            p.unit,
            default_text(p.default),
            range_text(p),
            p.description
        );
    }
}
