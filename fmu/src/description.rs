//! The `modelDescription.xml` of an exported model (FMI 2.0.4, chapter 2.2 and 4.3).

use std::collections::BTreeSet;
use std::fmt::Write;

use percussim_core::model::{FmuInterface, FmuVariable, FmuVariableKind};

/// What the description says besides the variables.
#[derive(Clone, Debug)]
pub struct DescriptionInfo {
    /// `modelName`.
    pub model_name: String,
    /// `description`.
    pub description: String,
    /// `guid` ([`crate::guid`] of the model text).
    pub guid: String,
    /// The C identifier of the library (`binaries/linux64/<id>.so`).
    pub model_identifier: String,
    /// The model's network step [s]: the default communication step.
    pub step_size_s: f64,
    /// The model's stop time [s].
    pub stop_time_s: f64,
}

/// XML-escapes an attribute value.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' && c != '\r' => {}
            c => out.push(c),
        }
    }
    out
}

/// A real as `xs:double` text (Rust's shortest round-trip form).
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// The description of `interface`: parameters (`causality="parameter"`, `variability="fixed"`,
/// `initial="exact"`, their start values the model's), inputs (`causality="input"`, their
/// `value0` as start), then outputs (`causality="output"`,
/// `variability="continuous"`, calculated), each with its unit; the outputs under
/// `<Outputs>` and `<InitialUnknowns>`.
pub fn model_description(info: &DescriptionInfo, interface: &FmuInterface) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="percussim {}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        esc(&info.model_name),
        esc(&info.guid),
        esc(&info.description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
        esc(&info.model_identifier)
    );
    units_and_experiment(&mut x, info, interface, None);
    let _ = writeln!(x, "  <ModelVariables>");
    for v in &interface.variables {
        let _ = writeln!(
            x,
            r#"    <ScalarVariable {}><Real{}{}/></ScalarVariable>"#,
            attributes(v),
            start(v),
            unit(v)
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<usize> = interface
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| matches!(v.kind, FmuVariableKind::Output(_)))
        .map(|(i, _)| i + 1)
        .collect();
    if !outputs.is_empty() {
        for section in ["Outputs", "InitialUnknowns"] {
            let _ = writeln!(x, "    <{section}>");
            for i in &outputs {
                let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
            }
            let _ = writeln!(x, "    </{section}>");
        }
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// The FMI 3.0 description of `interface`: the independent variable `time` (value reference
/// 0), then the parameters and outputs as in [`model_description`], as `<Float64>` variables;
/// the outputs under `<Output>` and `<InitialUnknown>`.
pub fn model_description_3(info: &DescriptionInfo, interface: &FmuInterface) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" generationTool="percussim {}" variableNamingConvention="structured">"#,
        esc(&info.model_name),
        esc(&info.guid),
        esc(&info.description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" fixedInternalStepSize="{}" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#,
        esc(&info.model_identifier),
        real(info.step_size_s)
    );
    units_and_experiment(&mut x, info, interface, Some("s"));
    let _ = writeln!(x, "  <ModelVariables>");
    let _ = writeln!(
        x,
        r#"    <Float64 name="time" valueReference="0" description="simulation time" causality="independent" variability="continuous" unit="s"/>"#
    );
    for v in &interface.variables {
        let _ = writeln!(
            x,
            r#"    <Float64 {}{}{}/>"#,
            attributes(v),
            start(v),
            unit(v)
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<u32> = interface
        .variables
        .iter()
        .filter(|v| matches!(v.kind, FmuVariableKind::Output(_)))
        .map(|v| v.value_reference)
        .collect();
    for tag in ["Output", "InitialUnknown"] {
        for vr in &outputs {
            let _ = writeln!(x, r#"    <{tag} valueReference="{vr}"/>"#);
        }
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `<UnitDefinitions>` (every unit the variables use, and `extra`) and `<DefaultExperiment>`
/// (the model's stop time and network step), alike in both versions.
fn units_and_experiment(
    x: &mut String,
    info: &DescriptionInfo,
    interface: &FmuInterface,
    extra: Option<&str>,
) {
    let units: BTreeSet<&str> = extra
        .into_iter()
        .chain(interface.variables.iter().map(|v| v.unit.as_str()))
        .filter(|u| !u.is_empty())
        .collect();
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &units {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, esc(u));
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        real(info.stop_time_s),
        real(info.step_size_s)
    );
}

/// A variable's attributes both versions write alike: name, value reference, description,
/// causality, variability (and `initial="exact"` for a parameter).
fn attributes(v: &FmuVariable) -> String {
    let (causality, variability) = match v.kind {
        FmuVariableKind::Parameter { .. } => ("parameter", r#"fixed" initial="exact"#),
        FmuVariableKind::Tunable { .. } => ("parameter", r#"tunable" initial="exact"#),
        FmuVariableKind::Input(_) => ("input", "continuous"),
        FmuVariableKind::Output(_) => ("output", "continuous"),
    };
    format!(
        r#"name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}""#,
        esc(&v.name),
        v.value_reference,
        esc(&v.description)
    )
}

/// ` start="…"` for a parameter or an input (an output's start is calculated).
fn start(v: &FmuVariable) -> String {
    match v.kind {
        FmuVariableKind::Output(_) => String::new(),
        _ => format!(r#" start="{}""#, real(v.start)),
    }
}

/// ` unit="…"`, or nothing for a pure number.
fn unit(v: &FmuVariable) -> String {
    if v.unit.is_empty() {
        String::new()
    } else {
        format!(r#" unit="{}""#, esc(&v.unit))
    }
}

/// A C identifier from a model's file stem: other characters become `_`, a leading digit is
/// prefixed with `m_`.
pub fn model_identifier(stem: &str) -> String {
    let mut id: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert_str(0, "m_");
    }
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers_are_c_identifiers() {
        assert_eq!(model_identifier("ref200"), "ref200");
        assert_eq!(model_identifier("ref200-rigid"), "ref200_rigid");
        assert_eq!(model_identifier("2stage"), "m_2stage");
        assert_eq!(model_identifier(""), "m_");
    }

    #[test]
    fn attributes_are_escaped() {
        assert_eq!(esc(r#"a<b & "c">"#), "a&lt;b &amp; &quot;c&quot;&gt;");
    }
}
