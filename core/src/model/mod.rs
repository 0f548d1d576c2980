//! Model files: TOML (serde, `deny_unknown_fields`) with every error pointing at file, line and
//! column.
//!
//! ```toml
//! [simulation]
//! time_step_s = 1e-6
//! stop_time_s = 0.01
//! record_interval_s = 1e-5
//!
//! [[component]]
//! name = "supply"
//! type = "hydraulic.pressure_source"
//! parameters = { p = 150e5 }
//!
//! [[component]]
//! name = "cavity"
//! type = "hydraulic.volume"
//! drive = { V = "stroke.out" }    # a drivable parameter follows a signal output
//!
//! [network]
//! connections = [["supply.P1", "orifice.P1"]]
//!
//! [record]
//! variables = ["volume.p"]
//! ```

mod coupling;
mod error;
mod finite;
mod fmu;
mod overrides;

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Arc;

use serde::Deserialize;
use serde_spanned::Spanned;

pub use coupling::{CosimSection, CouplingEntry, CAVITY_TYPE, MAX_EXCHANGE_LAG_STEPS, SIGNAL_TYPE};
pub use error::{ModelError, ModelErrorDetails};
pub use fmu::{
    FmuInterface, FmuSection, FmuVariable, FmuVariableKind, FMU_INPUT_TYPE, FMU_INTERFACE_TYPES,
};

use crate::analysis::hammer::HammerProbes;
use crate::analysis::{EnergyAuditObserver, HammerAnalysisSpec, HammerObserver};
use crate::network::recorder::resolve_probe;
use crate::network::{
    assemble, CheckLevel, ConnectionSpec, DriveSpec, InstanceSpec, NetworkSpec, NodeLimits,
    ParamValue, Recorder, Simulation, UnresolvedMass,
};
use crate::registry::Registry;
use crate::structure::{Structure, StructureSection};

/// The tables of a model file that `--set` can edit (besides components' parameters).
pub const TABLES: [&str; 8] = [
    "simulation",
    "structure",
    "cosim",
    "analysis",
    "record",
    "model",
    "network",
    "coupling",
];

/// The tables of [`TABLES`] a model file may leave out, which `--set` writes when it has none.
pub const OPTIONAL_TABLES: [&str; 3] = ["cosim", "analysis", "record"];

/// `[simulation]`: time step, stop time and recording interval.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Fixed time step [s].
    pub time_step_s: Spanned<f64>,
    /// Stop time [s].
    pub stop_time_s: Spanned<f64>,
    /// Recording interval [s]; rounded to whole steps. Default: every step.
    #[serde(default)]
    pub record_interval_s: Option<Spanned<f64>>,
    /// A mass the step does not resolve (`ω·Δt > 1`) refuses the model (`"error"`, the
    /// default) or is a warning (`"warning"`); book: model-files.md#stability-checks.
    #[serde(default)]
    pub step_check: Option<Spanned<CheckLevel>>,
    /// A node value beyond `[simulation.limits]` stops the run (`"error"`, the default) or is
    /// warned about once (`"warning"`).
    #[serde(default)]
    pub divergence_check: Option<Spanned<CheckLevel>>,
    /// The divergence check's limits, SI units (defaults: [`NodeLimits::default`]).
    #[serde(default)]
    pub limits: Option<Spanned<NodeLimits>>,
}

/// A parameter value as written: a number, a list of numbers or a text. Anything else is
/// refused saying what was found and what was expected (at the value's line and column).
#[derive(Clone, Debug)]
pub enum ParamToml {
    /// A number (integers are accepted).
    Real(f64),
    /// A list of numbers.
    Array(Vec<f64>),
    /// A text (a file name, a part name).
    Text(String),
}

impl<'de> Deserialize<'de> for ParamToml {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ParamVisitor)
    }
}

/// Reads a [`ParamToml`] by what the value is.
struct ParamVisitor;

impl<'de> serde::de::Visitor<'de> for ParamVisitor {
    type Value = ParamToml;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a number, a list of numbers or a text")
    }
    fn visit_f64<E>(self, v: f64) -> Result<ParamToml, E> {
        Ok(ParamToml::Real(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<ParamToml, E> {
        Ok(ParamToml::Real(v as f64))
    }
    fn visit_u64<E>(self, v: u64) -> Result<ParamToml, E> {
        Ok(ParamToml::Real(v as f64))
    }
    fn visit_str<E>(self, v: &str) -> Result<ParamToml, E> {
        Ok(ParamToml::Text(v.to_string()))
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<ParamToml, A::Error> {
        let mut values = Vec::new();
        while let Some(ListNumber(v)) = seq.next_element()? {
            values.push(v);
        }
        Ok(ParamToml::Array(values))
    }
}

/// An entry of a list parameter: a number.
struct ListNumber(f64);

impl<'de> Deserialize<'de> for ListNumber {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = ListNumber;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number (a list parameter holds numbers only)")
            }
            fn visit_f64<E>(self, v: f64) -> Result<ListNumber, E> {
                Ok(ListNumber(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<ListNumber, E> {
                Ok(ListNumber(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<ListNumber, E> {
                Ok(ListNumber(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// One `[[component]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentEntry {
    /// Instance name.
    pub name: Spanned<String>,
    /// Registry type name.
    #[serde(rename = "type")]
    pub type_name: Spanned<String>,
    /// Parameters, by name.
    #[serde(default)]
    pub parameters: BTreeMap<Spanned<String>, Spanned<ParamToml>>,
    /// Internal steps per network step (default 1): the component steps at Δt/k, its inputs
    /// held over the network step.
    #[serde(default)]
    pub substeps: Option<Spanned<u32>>,
    /// Parameters driven by signals: `parameter = "component.signal_output"` (only the
    /// parameters its type declares drivable).
    #[serde(default)]
    pub drive: BTreeMap<Spanned<String>, Spanned<String>>,
}

/// `[network]`: the connections.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSection {
    /// Pairs `["comp.port", "comp.port"]`.
    #[serde(default)]
    pub connections: Vec<Spanned<PortPair>>,
}

/// One connection: exactly two port names (a list of any other length is refused, with its
/// location, rather than cut to two).
#[derive(Clone, Debug)]
pub struct PortPair(pub [Spanned<String>; 2]);

impl<'de> Deserialize<'de> for PortPair {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let ports: Vec<Spanned<String>> = Vec::deserialize(deserializer)?;
        let n = ports.len();
        <[Spanned<String>; 2]>::try_from(ports)
            .map(PortPair)
            .map_err(|_| {
                serde::de::Error::custom(format!(
                    "a connection joins two ports, [\"a.P1\", \"b.P1\"]; this one has {n} \
                 (a node joining more ports is several connections to one of them)"
                ))
            })
    }
}

/// `[record]`: what to record.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordSection {
    /// `comp.variable`, `comp.port.variable` or `comp.signal_port`. Default: every component
    /// variable.
    #[serde(default)]
    pub variables: Vec<Spanned<String>>,
}

/// `[model]`: descriptive metadata.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Short name.
    #[serde(default)]
    pub name: Option<String>,
    /// What the model is.
    #[serde(default)]
    pub description: Option<String>,
}

/// The whole model file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// `[model]`.
    #[serde(default)]
    pub model: ModelSection,
    /// `[simulation]` (needed by every model with a network).
    #[serde(default)]
    pub simulation: Option<SimulationSection>,
    /// `[[component]]`.
    #[serde(default)]
    pub component: Vec<ComponentEntry>,
    /// `[network]`.
    #[serde(default)]
    pub network: NetworkSection,
    /// `[record]`.
    #[serde(default)]
    pub record: RecordSection,
    /// `[analysis]`: hammer analysis and energy audit.
    #[serde(default)]
    pub analysis: Option<Spanned<HammerAnalysisSpec>>,
    /// `[structure]`: an explicit finite-element structure, on its own or coupled to the
    /// network by `[[coupling]]`s.
    #[serde(default)]
    pub structure: Option<Spanned<StructureSection>>,
    /// `[[coupling]]`: how the network and the structure are coupled.
    #[serde(default)]
    pub coupling: Vec<CouplingEntry>,
    /// `[cosim]`: settings of a coupled run.
    #[serde(default)]
    pub cosim: CosimSection,
    /// `[plugins]`: plugin libraries whose component types the model uses.
    #[serde(default)]
    pub plugins: PluginsSection,
    /// `[restart]`: restart files written during the run.
    #[serde(default)]
    pub restart: crate::checkpoint::RestartSection,
    /// `[fmu]`: the model's interface as an FMU (`percussim fmu export`).
    #[serde(default)]
    pub fmu: Option<FmuSection>,
}

/// `[plugins]`: plugin libraries to load before the model is built.
///
/// ```toml
/// [plugins]
/// paths = ["plugins/libmy_orifice.so"]   # relative to the model file's directory
/// ```
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PluginsSection {
    /// Library files, absolute or relative to the model file's directory.
    #[serde(default)]
    pub paths: Vec<Spanned<String>>,
}

/// A parsed model with its source, ready to build.
#[derive(Clone, Debug)]
pub struct Model {
    /// File name used in messages.
    pub path: String,
    /// The source text.
    pub source: Arc<String>,
    /// The parsed content.
    pub file: ModelFile,
    /// The `--set`s on components applied so far, in order (an edit of a table re-parses the
    /// source and applies them again).
    component_sets: Vec<String>,
}

/// A model built into a simulation, with what the run needs to know.
pub struct BuiltModel {
    /// The simulation, initialised.
    pub simulation: Simulation,
    /// Stop time [s].
    pub stop_time_s: f64,
    /// Notes from assembly (rounded delays and the like).
    pub notes: Vec<String>,
    /// The finite-element structure of a `[structure]` model (for a structure-only model the
    /// network is empty).
    pub structure: Option<Structure>,
    /// The resolved couplings of a coupled model (network and structure with `[[coupling]]`):
    /// give it and the structure to [`crate::cosim::Coupler::new`].
    pub coupling: Option<crate::cosim::CouplingPlan>,
}

/// A component's text parameter that names a file: `file`, or a name ending in `_file`. Its
/// value is taken from the model file's directory when relative (book: model-files.md).
pub fn is_file_parameter(name: &str) -> bool {
    name == "file" || name.ends_with("_file")
}

impl Model {
    /// The plugin libraries of `[plugins] paths`, absolute (relative entries are taken from the
    /// model file's directory). Load them into the registry before [`Model::build`]; see
    /// [`Model::load_plugins`].
    pub fn plugin_paths(&self) -> Vec<std::path::PathBuf> {
        let base = std::path::Path::new(&self.path)
            .parent()
            .map(|d| d.to_path_buf())
            .unwrap_or_default();
        let base = if base.is_absolute() {
            base
        } else {
            std::env::current_dir().unwrap_or_default().join(base)
        };
        self.file
            .plugins
            .paths
            .iter()
            .map(|p| base.join(p.get_ref()))
            .collect()
    }

    /// The error of loading entry `index` of [`Model::plugin_paths`], pointing at the entry.
    pub fn plugin_error(&self, index: usize, error: &crate::plugin::PluginError) -> ModelError {
        let span = self.file.plugins.paths.get(index).map(|p| p.span());
        self.err(
            span,
            error.to_string(),
            Some("named in [plugins] paths (relative to the model file's directory)".into()),
        )
    }

    /// Loads every library of `[plugins] paths` into `registry`; an error points at the entry.
    pub fn load_plugins(
        &self,
        registry: &mut Registry,
    ) -> Result<Vec<crate::plugin::LoadedPlugin>, ModelError> {
        self.plugin_paths()
            .iter()
            .enumerate()
            .map(|(i, path)| {
                registry
                    .load_plugin(path)
                    .map_err(|e| self.plugin_error(i, &e))
            })
            .collect()
    }

    /// Parses `source`; `path` names it in messages.
    pub fn parse(source: impl Into<String>, path: impl Into<String>) -> Result<Model, ModelError> {
        let source = Arc::new(source.into());
        let path = path.into();
        let file: ModelFile = toml::from_str(&source)
            .map_err(|e| ModelError::at(&path, &source, e.span(), e.message().to_string(), None))?;
        if let Some((span, key, value)) = finite::first_non_finite(&source, "structure") {
            return Err(ModelError::at(
                &path,
                &source,
                Some(span),
                format!("[structure]: `{key}` is {value}; every number of the structure must be finite"),
                Some("write a number (`nan` and `inf` are TOML numbers, but no structure input means them)".into()),
            ));
        }
        Ok(Model {
            path,
            source,
            file,
            component_sets: Vec::new(),
        })
    }

    /// Reads and parses a file.
    pub fn load(path: &std::path::Path) -> Result<Model, ModelError> {
        let source = std::fs::read_to_string(path).map_err(|e| {
            ModelError::plain(
                path.display().to_string(),
                format!("cannot read model file: {e}"),
            )
        })?;
        Model::parse(source, path.display().to_string())
    }

    fn err(
        &self,
        span: Option<Range<usize>>,
        message: impl Into<String>,
        help: Option<String>,
    ) -> ModelError {
        ModelError::at(&self.path, &self.source, span, message.into(), help)
    }

    /// Sets `component.parameter` to `value` (a number, `[a, b, ...]`, or a text in double
    /// quotes, `"part_a"`), as `--set` does; or, when the first name is not a component but a
    /// table of the file, a key of that table: `simulation.time_step_s=1e-7`,
    /// `structure.threads=2`, `structure.material.steel.youngs_modulus_pa=2e11` (an entry of a
    /// list of tables, `[[structure.material]]`, is named by its `name`). A table edit changes
    /// the source text and parses it again, so its errors are reported at the edited line.
    pub fn set_parameter(&mut self, assignment: &str) -> Result<(), ModelError> {
        let bad = |m: String, h: Option<String>| {
            ModelError::plain(format!("--set {assignment}"), m).with_help(h)
        };
        let Some((target, value)) = assignment.split_once('=') else {
            return Err(bad("expected `component.parameter=value`".into(), None));
        };
        let Some((comp, param)) = target.trim().split_once('.') else {
            return Err(bad(
                format!("`{target}` is not `component.parameter` or `table.key`"),
                None,
            ));
        };
        let is_component = self.file.component.iter().any(|c| c.name.get_ref() == comp);
        if !is_component && TABLES.contains(&comp) {
            let edited =
                overrides::set_in_source(&self.source, target.trim(), value, &OPTIONAL_TABLES)
                    .map_err(|m| bad(m, None))?;
            let mut model = Model::parse(edited, self.path.clone())
                .map_err(|e| e.with_help(Some(format!("after --set {assignment}"))))?;
            for s in &self.component_sets {
                model.set_parameter(s)?;
            }
            *self = model;
            return Ok(());
        }
        let value = value.trim();
        let quoted = value.len() >= 2 && value.starts_with('"') && value.ends_with('"');
        let parsed = if value.starts_with('[') {
            toml::from_str::<BTreeMap<String, Vec<f64>>>(&format!("v = {value}"))
                .ok()
                .map(|m| ParamToml::Array(m["v"].clone()))
        } else if quoted {
            Some(ParamToml::Text(value[1..value.len() - 1].to_string()))
        } else {
            value.parse::<f64>().ok().map(ParamToml::Real)
        };
        let Some(parsed) = parsed else {
            return Err(bad(
                format!("`{value}` is not a number, a list of numbers or a quoted text"),
                Some(format!("a text is written in quotes: {target}=\"{value}\"")),
            ));
        };
        let names: Vec<String> = self
            .file
            .component
            .iter()
            .map(|c| c.name.get_ref().clone())
            .collect();
        let Some(entry) = self
            .file
            .component
            .iter_mut()
            .find(|c| c.name.get_ref() == comp)
        else {
            return Err(bad(
                format!("no component named `{comp}`"),
                Some(format!(
                    "components: {}; tables: {}",
                    names.join(", "),
                    TABLES.join(", ")
                )),
            ));
        };
        self.component_sets.push(assignment.to_string());
        let key = entry
            .parameters
            .keys()
            .find(|k| k.get_ref() == param)
            .cloned();
        let key = key.unwrap_or_else(|| Spanned::new(0..0, param.to_string()));
        entry.parameters.insert(key, Spanned::new(0..0, parsed));
        Ok(())
    }

    /// `path` as written in the model file, taken from the model file's directory when it is
    /// relative (an embedded model's directory is the working directory).
    pub fn model_relative(&self, path: &str) -> String {
        let written = std::path::Path::new(path);
        if path.is_empty() || written.is_absolute() {
            return path.to_string();
        }
        let base = std::path::Path::new(&self.path)
            .parent()
            .unwrap_or(std::path::Path::new(""));
        base.join(written).display().to_string()
    }

    /// The network description for assembly.
    pub fn network_spec(&self) -> NetworkSpec {
        let span = |r: Range<usize>| if r.is_empty() { None } else { Some(r) };
        NetworkSpec {
            dt: self
                .file
                .simulation
                .as_ref()
                .map(|s| *s.time_step_s.get_ref())
                .unwrap_or(1.0),
            instances: self
                .file
                .component
                .iter()
                .map(|c| InstanceSpec {
                    name: c.name.get_ref().clone(),
                    name_span: span(c.name.span()),
                    type_name: c.type_name.get_ref().clone(),
                    type_span: span(c.type_name.span()),
                    params: c
                        .parameters
                        .iter()
                        .map(|(k, v)| {
                            let value = match v.get_ref() {
                                ParamToml::Real(x) => ParamValue::Real(*x),
                                ParamToml::Array(a) => ParamValue::Array(a.clone()),
                                ParamToml::Text(t) if is_file_parameter(k.get_ref()) => {
                                    ParamValue::Text(self.model_relative(t))
                                }
                                ParamToml::Text(t) => ParamValue::Text(t.clone()),
                            };
                            let s = span(v.span()).or(span(k.span()));
                            (k.get_ref().clone(), value, s)
                        })
                        .collect(),
                    substeps: c.substeps.as_ref().map_or(1, |k| *k.get_ref()),
                })
                .collect(),
            connections: self
                .file
                .network
                .connections
                .iter()
                .map(|pair| {
                    let [a, b] = &pair.get_ref().0;
                    ConnectionSpec {
                        a: a.get_ref().clone(),
                        a_span: span(a.span()),
                        b: b.get_ref().clone(),
                        b_span: span(b.span()),
                    }
                })
                .collect(),
            unbatched: false,
            bound_ports: Vec::new(),
            drives: self
                .file
                .component
                .iter()
                .flat_map(|c| {
                    c.drive.iter().map(move |(k, v)| DriveSpec {
                        component: c.name.get_ref().clone(),
                        param: k.get_ref().clone(),
                        param_span: span(k.span()),
                        signal: v.get_ref().clone(),
                        signal_span: span(v.span()),
                    })
                })
                .collect(),
        }
    }

    /// The structure's step the model asks for: `[structure] time_step_s`, or, for a coupled
    /// model whose structure has rigid parts only (no stable step of its own), the network's
    /// step. `None`: the structure's stable step.
    pub fn structure_time_step_s(&self) -> Option<f64> {
        let section = self.file.structure.as_ref()?.get_ref();
        section.time_step_s.or_else(|| {
            let rigid_only = section.part.iter().all(|p| p.rigid);
            if rigid_only && !self.file.component.is_empty() {
                self.file
                    .simulation
                    .as_ref()
                    .map(|s| *s.time_step_s.get_ref())
            } else {
                None
            }
        })
    }

    /// Validates and assembles the model, resolves what to record and initialises the simulation.
    pub fn build(&self, registry: &Registry) -> Result<BuiltModel, ModelError> {
        let mut structure = match &self.file.structure {
            None => None,
            Some(section) => {
                let base = std::path::Path::new(&self.path)
                    .parent()
                    .unwrap_or(std::path::Path::new("."));
                // A coupled structure of rigid parts only has no stable step of its own: it
                // steps at the network's step unless the model says otherwise.
                let mut section_used = section.get_ref().clone();
                section_used.time_step_s = self.structure_time_step_s();
                Some(section_used.build_with(base, registry).map_err(|e| {
                    let message = format!("[structure]: {e}");
                    // A step above the stable one is the step's fault, not the part's it names.
                    let span = match &e {
                        crate::structure::StructureError::UnstableTimeStep { .. } => {
                            key_span(&self.source, section.span(), "time_step_s")
                        }
                        // A key of the table itself (`end_time_s`, …): at that key.
                        crate::structure::StructureError::Invalid { what, .. } => {
                            key_span(&self.source, section.span(), what)
                        }
                        _ => None,
                    }
                    .unwrap_or_else(|| quoted_name_span(&self.source, section.span(), &message));
                    self.err(Some(span), message, None)
                })?)
            }
        };
        let coupled = structure.is_some() && !self.file.component.is_empty();
        if let Some(section) = &self.file.structure {
            if coupled && self.file.coupling.is_empty() {
                return Err(self.err(
                    Some(section.span()),
                    "the model has a network and a [structure] but no [[coupling]] between them",
                    Some("add [[coupling]] tables (kind = \"cavity\", \"mechanical\", \"signal\", …), or run the network and the structure as separate models".into()),
                ));
            }
            if coupled && self.file.simulation.is_none() {
                return Err(self.err(
                    Some(section.span()),
                    "a coupled model needs [simulation] (the network's step and the stop time)",
                    None,
                ));
            }
        }
        if !coupled {
            if let Some(c) = self.file.coupling.first() {
                return Err(self.err(
                    Some(c.kind.span()),
                    "[[coupling]] needs both a network ([[component]]s) and a [structure]",
                    None,
                ));
            }
        }
        let Some(sim) = &self.file.simulation else {
            if let Some(structure) = structure {
                let network = assemble(
                    &NetworkSpec {
                        dt: structure.time_step_s(),
                        ..Default::default()
                    },
                    registry,
                )
                .map_err(|e| self.err(None, e.message, e.help))?;
                let recorder = Recorder::new(Vec::new(), Vec::new(), 1, 0);
                return Ok(BuiltModel {
                    simulation: Simulation::new(network, recorder),
                    stop_time_s: 0.0,
                    notes: Vec::new(),
                    structure: Some(structure),
                    coupling: None,
                });
            }
            return Err(self.err(
                Some(0..0),
                "missing table [simulation]",
                Some("add [simulation] with time_step_s and stop_time_s".into()),
            ));
        };
        let dt = *sim.time_step_s.get_ref();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(self.err(
                Some(sim.time_step_s.span()),
                "time_step_s must be a positive number of seconds",
                None,
            ));
        }
        let stop = *sim.stop_time_s.get_ref();
        if !(stop.is_finite() && stop >= 0.0) {
            return Err(self.err(
                Some(sim.stop_time_s.span()),
                "stop_time_s must be a non-negative number of seconds",
                None,
            ));
        }
        if stop > 0.0 && dt > stop {
            return Err(self.err(
                Some(sim.time_step_s.span()),
                format!(
                    "time_step_s = {dt:e} s is longer than stop_time_s = {stop:e} s: the run \
                     would take one step past its end"
                ),
                Some("shorten the step or lengthen the run".into()),
            ));
        }
        let every = match &sim.record_interval_s {
            None => 1,
            Some(r) => {
                let v = *r.get_ref();
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.err(
                        Some(r.span()),
                        "record_interval_s must be positive",
                        None,
                    ));
                }
                ((v / dt).round() as u64).max(1)
            }
        };
        let mut spec = self.network_spec();
        let pending = match (&mut structure, coupled) {
            (Some(s), true) => Some(self.resolve_structure_side(s, &mut spec)?),
            _ => None,
        };
        let network = assemble(&spec, registry)
            .map_err(|e| self.err(e.span.clone(), e.message.clone(), e.help.clone()))?;
        let coupling = match pending {
            Some(p) => Some(self.resolve_network_side(&network, p)?),
            None => None,
        };
        let mut names = Vec::new();
        let mut probes = Vec::new();
        if self.file.record.variables.is_empty() {
            for m in &network.instances {
                for v in m.info.variables.iter() {
                    let name = format!("{}.{}", m.name, v.name);
                    probes.push(
                        resolve_probe(&network, &name)
                            .map_err(|e| self.err(None, e.message, Some(e.help)))?,
                    );
                    names.push(name);
                }
            }
        } else {
            for v in &self.file.record.variables {
                let p = resolve_probe(&network, v.get_ref())
                    .map_err(|e| self.err(Some(v.span()), e.message, Some(e.help)))?;
                probes.push(p);
                names.push(v.get_ref().clone());
            }
        }
        // The tool stress of an analysis is post-processed from the recording.
        if let Some(a) = &self.file.analysis {
            if let Some(stress) = &a.get_ref().tool_stress {
                if !names.contains(stress) {
                    let p = resolve_probe(&network, stress)
                        .map_err(|e| self.err(Some(a.span()), e.message, Some(e.help)))?;
                    probes.push(p);
                    names.push(stress.clone());
                }
            }
        }
        let rows = (stop / dt / every as f64).ceil() as usize + 2;
        let mut recorder = Recorder::new(names, probes, every, rows);
        if let Some(stress) = self
            .file
            .analysis
            .as_ref()
            .and_then(|a| a.get_ref().tool_stress.as_ref())
        {
            recorder.keep_whole(stress);
        }
        let notes = network.notes();
        let mut observers: Vec<Box<dyn crate::network::Observer>> = Vec::new();
        if let Some(a) = &self.file.analysis {
            let spec = a.get_ref().clone();
            spec.validate().map_err(|(key, message)| {
                let span = key_span(&self.source, a.span(), key).unwrap_or(a.span());
                self.err(Some(span), format!("[analysis]: {message}"), None)
            })?;
            let probe = |name: &str| {
                resolve_probe(&network, name).map_err(|e| {
                    self.err(
                        Some(a.span()),
                        format!("[analysis]: {}", e.message),
                        Some(e.help),
                    )
                })
            };
            let probes = HammerProbes {
                x: probe(&spec.piston_position)?,
                v: probe(&spec.piston_velocity)?,
                supply_flow: probe(&spec.supply_flow)?,
                supply_pressure: probe(&spec.supply_pressure)?,
                hp_pressure: spec.hp_pressure.as_deref().map(probe).transpose()?,
            };
            let component_of = |name: &str| name.split('.').next().unwrap_or_default().to_string();
            let supply = spec
                .supply_component
                .clone()
                .unwrap_or_else(|| component_of(&spec.supply_flow));
            let impact = spec
                .impact_component
                .clone()
                .unwrap_or_else(|| component_of(&spec.piston_position));
            observers.push(Box::new(EnergyAuditObserver::new(
                &network, &supply, &impact,
            )));
            observers.push(Box::new(HammerObserver::new(spec, probes)));
        }
        let mut simulation = Simulation::new(network, recorder);
        if let Some(limits) = &sim.limits {
            if let Some(name) = limits.get_ref().invalid() {
                let span = key_span(&self.source, limits.span(), name).unwrap_or(limits.span());
                return Err(self.err(
                    Some(span),
                    format!("[simulation.limits] {name} must be a positive number"),
                    None,
                ));
            }
            simulation.limits = *limits.get_ref();
        }
        simulation.divergence_check = sim
            .divergence_check
            .as_ref()
            .map_or(CheckLevel::Error, |c| *c.get_ref());
        simulation
            .initialize()
            .map_err(|e| self.err(None, e.to_string(), None))?;
        let mut notes = notes;
        if let Some(plan) = coupling.as_ref().filter(|p| p.lag_steps > 0) {
            for c in &plan.couplings {
                if let crate::cosim::Coupling::Mechanical { name, .. } = c {
                    notes.push(format!(
                        "warning: coupling `{name}`: exchange_lag_steps = {} adds a compliance of {}·Δt/(2·Zc) at its port (a mechanical port's line is not compensated; book: theory/coupling.md#exchange-lag)",
                        plan.lag_steps, plan.lag_steps
                    ));
                }
            }
        }
        let step_check = sim
            .step_check
            .as_ref()
            .map_or(CheckLevel::Error, |c| *c.get_ref());
        let unresolved = simulation.unresolved_masses();
        if let Some(first) = unresolved.first() {
            match step_check {
                CheckLevel::Error => {
                    let longest = unresolved
                        .iter()
                        .map(UnresolvedMass::longest_step_s)
                        .fold(f64::INFINITY, f64::min);
                    // Rounded down to three digits, so that the step named passes.
                    let unit = 10f64.powf(longest.log10().floor() - 2.0);
                    let longest = (longest / unit).floor() * unit;
                    let others = if unresolved.len() > 1 {
                        format!(" (and {} more)", unresolved.len() - 1)
                    } else {
                        String::new()
                    };
                    return Err(self.err(
                        Some(sim.time_step_s.span()),
                        format!("{first}{others}"),
                        Some(format!(
                            "a step of at most {longest:.2e} s resolves it; or make the mass \
                             heavier or its spring softer; or, knowing why, set [simulation] \
                             step_check = \"warning\""
                        )),
                    ));
                }
                CheckLevel::Warning => {
                    for u in &unresolved {
                        notes.push(format!("warning: {u}"));
                    }
                }
            }
        }
        for o in observers {
            simulation.add_observer(o);
        }
        Ok(BuiltModel {
            simulation,
            stop_time_s: stop,
            notes,
            structure,
            coupling,
        })
    }

    /// The times of the `[restart]` table before `stop_time_s`
    /// ([`crate::checkpoint::RestartSection::times_until`]), with an error located at the
    /// offending key.
    pub fn restart_times(&self, stop_time_s: f64) -> Result<Vec<f64>, ModelError> {
        self.file
            .restart
            .times_until(stop_time_s)
            .map_err(|message| {
                let table = self
                    .source
                    .find("[restart]")
                    .map(|start| start..self.source.len());
                let key = if message.contains("interval_s") {
                    "interval_s"
                } else {
                    "times_s"
                };
                let span = table
                    .clone()
                    .and_then(|t| key_span(&self.source, t, key))
                    .or(table.map(|t| t.start..t.start + "[restart]".len()));
                ModelError::at(&self.path, &self.source, span, message, None)
            })
    }

    /// A fingerprint of what the model computes, for restart files: a CRC-32 of its text as
    /// run (`--set`s applied) without the stop time, the structure's end time and the
    /// `[restart]` table — the settings a continued run may change. A restart refuses a
    /// model whose fingerprint differs from the file's.
    pub fn restart_fingerprint(&self) -> String {
        let text = match self.source.parse::<toml_edit::DocumentMut>() {
            Ok(mut doc) => {
                if let Some(t) = doc
                    .get_mut("simulation")
                    .and_then(|t| t.as_table_like_mut())
                {
                    t.remove("stop_time_s");
                }
                if let Some(t) = doc.get_mut("structure").and_then(|t| t.as_table_like_mut()) {
                    t.remove("end_time_s");
                }
                doc.remove("restart");
                doc.to_string()
            }
            Err(_) => self.source.to_string(),
        };
        let mut h = crc32fast::Hasher::new();
        h.update(text.as_bytes());
        for set in &self.component_sets {
            h.update(b"\n--set ");
            h.update(set.as_bytes());
        }
        format!("{:08x}", h.finalize())
    }

    /// Sets the stop time [s] of the network (`[simulation] stop_time_s`) or, for a structure-only
    /// model, the structure's end time, as `--stop-time` does.
    pub fn set_stop_time(&mut self, stop_time_s: f64) -> Result<(), ModelError> {
        if !(stop_time_s.is_finite() && stop_time_s >= 0.0) {
            return Err(ModelError::plain(
                "--stop-time".into(),
                format!(
                    "the stop time must be a non-negative number of seconds, got {stop_time_s}"
                ),
            ));
        }
        // Written into the model's text, as `--set` writes a table key: a later `--set` of a
        // table re-reads the text and must keep it (a sweep's grid over `simulation.time_step_s`
        // lost it before).
        let value = format!("{stop_time_s:e}");
        if self.file.simulation.is_some() {
            self.set_parameter(&format!("simulation.stop_time_s={value}"))?;
        }
        if self.file.structure.is_some() {
            self.set_parameter(&format!("structure.end_time_s={value}"))?;
        }
        Ok(())
    }
}

/// Where a structure error points: the first quoted name of `message` (`'piston.zmax'`, `'w'`)
/// written as a TOML string (`"piston.zmax"`) from the start of the `[structure]` table `within`
/// on (its sub-tables, `[[structure.contact]]`, follow it anywhere below), else the table. The structure's tables are checked after parsing, where their spans are gone; the
/// names an error quotes are what the user wrote, so the text finds them again.
fn quoted_name_span(source: &str, within: Range<usize>, message: &str) -> Range<usize> {
    let section = &source[within.start..];
    for quoted in message.split('\'').skip(1).step_by(2) {
        if quoted.is_empty() {
            continue;
        }
        for delimiter in ['"', '\''] {
            let needle = format!("{delimiter}{quoted}{delimiter}");
            if let Some(at) = section.find(&needle) {
                let start = within.start + at;
                return start..start + needle.len();
            }
        }
    }
    within
}

/// The span of `key` where the table `within` writes it (`key = …` at the start of a line).
fn key_span(source: &str, within: Range<usize>, key: &str) -> Option<Range<usize>> {
    let mut at = within.start;
    for line in source[within].split_inclusive('\n') {
        let t = line.trim_start();
        if t.strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with('='))
        {
            let start = at + (line.len() - t.len());
            return Some(start..start + key.len());
        }
        at += line.len();
    }
    None
}

#[cfg(test)]
mod span_tests {
    use super::quoted_name_span;

    #[test]
    fn a_structure_error_points_at_the_name_it_quotes() {
        let src = "[simulation]\nx = 1\n[structure]\na = \"piston.zmax\"\ndofs = \"w\"\n";
        let within = src.find("[structure]").unwrap()..src.len();
        let r = quoted_name_span(
            src,
            within.clone(),
            "unknown segment set 'piston.zmax', known: a",
        );
        assert_eq!(&src[r], "\"piston.zmax\"");
        let r = quoted_name_span(
            src,
            within.clone(),
            "invalid dofs: 'w': use letters x, y, z",
        );
        assert_eq!(&src[r], "\"w\"");
        let r = quoted_name_span(src, within.clone(), "invalid part 'nowhere' mesh");
        assert_eq!(r, within, "a name the section does not write: the section");
    }
}

#[cfg(test)]
mod stop_time_tests {
    use super::Model;

    /// `--stop-time` survives a later `--set` of a table key (which re-reads the model's text),
    /// a component `--set` made before it survives too, and a coupled model's structure ends
    /// with the network.
    #[test]
    fn the_stop_time_survives_a_later_table_edit() {
        let src = "[simulation]\ntime_step_s = 1e-6\nstop_time_s = 0.4\n\n\
                   [[component]]\nname = \"supply\"\ntype = \"hydraulic.pressure_source\"\n\
                   parameters = { p = 150e5 }\n";
        let mut m = Model::parse(src, "m.toml").unwrap();
        m.set_parameter("supply.p=100e5").unwrap();
        m.set_stop_time(0.01).unwrap();
        m.set_parameter("simulation.time_step_s=2e-6").unwrap();
        let sim = m.file.simulation.as_ref().unwrap();
        assert_eq!(*sim.stop_time_s.get_ref(), 0.01);
        assert_eq!(*sim.time_step_s.get_ref(), 2e-6);
        let p = m.file.component[0]
            .parameters
            .iter()
            .find(|(k, _)| k.get_ref() == "p")
            .map(|(_, v)| v.get_ref().clone());
        assert!(
            matches!(p, Some(super::ParamToml::Real(v)) if v == 100e5),
            "{p:?}"
        );
        assert!(m.set_stop_time(f64::NAN).is_err());
        assert!(m.set_stop_time(-1.0).is_err());
    }

    /// `--set coupling.NAME.key=value` edits the `[[coupling]]` of that name; an unknown name
    /// lists the named ones.
    #[test]
    fn couplings_are_edited_by_their_names() {
        let src = "[simulation]\ntime_step_s = 1e-6\nstop_time_s = 0.4\n\n\
                   [[coupling]]\nkind = \"surface_pressure\"\nname = \"housing\"\n\
                   segment_set = \"liner.outer\"\nsignal = \"p.out\"\nscale = 0.0\n";
        let mut m = Model::parse(src, "m.toml").unwrap();
        m.set_parameter("coupling.housing.scale=1").unwrap();
        assert_eq!(
            m.file.coupling[0].scale.as_ref().map(|s| *s.get_ref()),
            Some(1.0)
        );
        let err = m.set_parameter("coupling.channel.scale=1").unwrap_err();
        assert!(err.to_string().contains("housing"), "{err}");
    }
}
