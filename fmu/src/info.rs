//! `percussim fmu info`: what an FMU archive declares — its FMI version, model, GUID, kinds,
//! variables (causality, variability, type, unit, start) — and whether it carries a binary for
//! this platform. Reads FMI 2.0 and 3.0 descriptions.

use std::io::Read;
use std::path::Path;

/// One declared variable.
#[derive(Clone, Debug, PartialEq)]
pub struct VariableInfo {
    /// Its name.
    pub name: String,
    /// Its value reference.
    pub value_reference: u32,
    /// `parameter`, `input`, `output`, `local`, … (FMI's default `local` when absent).
    pub causality: String,
    /// `fixed`, `tunable`, `continuous`, … (FMI's default `continuous` when absent).
    pub variability: String,
    /// `Real`, `Integer`, `Boolean`, `String`, `Enumeration` (FMI 2.0) or `Float64`, … (3.0).
    pub type_name: String,
    /// Its unit (`""`: none).
    pub unit: String,
    /// Its start value as written (`""`: none).
    pub start: String,
    /// What it says.
    pub description: String,
}

/// What an FMU declares.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuInfo {
    /// `fmiVersion`.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid` (FMI 2.0) or `instantiationToken` (3.0).
    pub guid: String,
    /// The co-simulation `modelIdentifier`, if the FMU supports co-simulation.
    pub cosimulation: Option<String>,
    /// The model-exchange `modelIdentifier`, if it supports model exchange.
    pub model_exchange: Option<String>,
    /// The archive's path of this platform's binary, and whether the archive has it.
    pub binary: Option<(String, bool)>,
    /// Every variable, in the description's order.
    pub variables: Vec<VariableInfo>,
}

/// Reads `path`: a ZIP archive with a `modelDescription.xml`. Errors name the file and what is
/// wrong (not an archive, no description, XML that does not parse — with its line and column —,
/// a missing attribute).
pub fn read(path: &Path) -> Result<FmuInfo, String> {
    let at = path.display();
    let file = std::fs::File::open(path).map_err(|e| format!("cannot open {at}: {e}"))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| format!("{at} is not an FMU (a ZIP archive): {e}"))?;
    let xml = {
        let mut entry = zip
            .by_name("modelDescription.xml")
            .map_err(|_| format!("{at} has no modelDescription.xml"))?;
        // A description is a few kilobytes to megabytes; refuse one beyond 64 MiB unread.
        if entry.size() > 64 << 20 {
            return Err(format!(
                "{at}: modelDescription.xml claims {} bytes (at most 64 MiB)",
                entry.size()
            ));
        }
        let mut text = String::new();
        entry
            .read_to_string(&mut text)
            .map_err(|e| format!("{at}: modelDescription.xml cannot be read: {e}"))?;
        text
    };
    let mut info = parse(&xml).map_err(|e| format!("{at}: modelDescription.xml: {e}"))?;
    if let Some(id) = info.cosimulation.clone().or(info.model_exchange.clone()) {
        let dir = if info.fmi_version.starts_with('3') {
            "x86_64-linux"
        } else {
            "linux64"
        };
        let name = format!("binaries/{dir}/{id}.so");
        let present = zip.by_name(&name).is_ok();
        info.binary = Some((name, present));
    }
    Ok(info)
}

/// Parses a model description.
pub fn parse(xml: &str) -> Result<FmuInfo, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| {
        let pos = e.pos();
        format!("at line {}, column {}: {e}", pos.row, pos.col)
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        return Err(format!(
            "the root element is <{}>, not <fmiModelDescription>",
            root.tag_name().name()
        ));
    }
    let need = |n: roxmltree::Node, a: &str| -> Result<String, String> {
        n.attribute(a).map(str::to_string).ok_or_else(|| {
            let pos = doc.text_pos_at(n.range().start);
            format!(
                "<{}> at line {}, column {} has no {a}",
                n.tag_name().name(),
                pos.row,
                pos.col
            )
        })
    };
    let fmi_version = need(root, "fmiVersion")?;
    let three = fmi_version.starts_with('3');
    let guid = need(root, if three { "instantiationToken" } else { "guid" })?;
    let model_name = need(root, "modelName")?;
    let kind = |tag: &str| {
        root.children()
            .find(|c| c.has_tag_name(tag))
            .map(|c| need(c, "modelIdentifier"))
            .transpose()
    };
    let cosimulation = kind("CoSimulation")?;
    let model_exchange = kind("ModelExchange")?;
    let mut variables = Vec::new();
    if let Some(list) = root.children().find(|c| c.has_tag_name("ModelVariables")) {
        for v in list.children().filter(|c| c.is_element()) {
            // FMI 2.0: <ScalarVariable> with a type element inside; 3.0: the type is the tag.
            let (type_node, type_name) = if v.has_tag_name("ScalarVariable") {
                let t = v.children().find(|c| c.is_element()).ok_or_else(|| {
                    let pos = doc.text_pos_at(v.range().start);
                    format!(
                        "<ScalarVariable> at line {}, column {} has no type element",
                        pos.row, pos.col
                    )
                })?;
                (t, t.tag_name().name().to_string())
            } else {
                (v, v.tag_name().name().to_string())
            };
            let vr = need(v, "valueReference")?;
            let value_reference = vr.parse::<u32>().map_err(|_| {
                let pos = doc.text_pos_at(v.range().start);
                format!(
                    "valueReference=\"{vr}\" at line {}, column {} is not a number",
                    pos.row, pos.col
                )
            })?;
            variables.push(VariableInfo {
                name: need(v, "name")?,
                value_reference,
                causality: v.attribute("causality").unwrap_or("local").to_string(),
                variability: v
                    .attribute("variability")
                    .unwrap_or("continuous")
                    .to_string(),
                type_name,
                unit: type_node.attribute("unit").unwrap_or("").to_string(),
                start: type_node.attribute("start").unwrap_or("").to_string(),
                description: v.attribute("description").unwrap_or("").to_string(),
            });
        }
    }
    Ok(FmuInfo {
        fmi_version,
        model_name,
        guid,
        cosimulation,
        model_exchange,
        binary: None,
        variables,
    })
}

#[cfg(test)]
mod tests {
    use super::parse;

    #[test]
    fn a_description_gives_its_variables() {
        let xml = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="1" causality="parameter" variability="fixed"><Real start="2.5" unit="N/m"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="2" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;
        let info = parse(xml).unwrap();
        assert_eq!(info.guid, "{g}");
        assert_eq!(info.cosimulation.as_deref(), Some("m"));
        assert_eq!(info.variables.len(), 2);
        assert_eq!(info.variables[0].start, "2.5");
        assert_eq!(info.variables[0].unit, "N/m");
        assert_eq!(info.variables[1].variability, "continuous");
    }

    #[test]
    fn bad_descriptions_say_where() {
        let e = parse("<fmiModelDescription fmiVersion=\"2.0\"").unwrap_err();
        assert!(e.contains("at line 1, column"), "{e}");
        let e = parse(r#"<fmiModelDescription fmiVersion="2.0" modelName="m"/>"#).unwrap_err();
        assert!(e.contains("has no guid") && e.contains("line 1"), "{e}");
        let e = parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><ModelVariables><ScalarVariable name="a" valueReference="x"><Real/></ScalarVariable></ModelVariables></fmiModelDescription>"#,
        )
        .unwrap_err();
        assert!(e.contains("not a number"), "{e}");
    }
}
