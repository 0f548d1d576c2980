//! `[[coupling]]` and `[cosim]`: the couplings of a network to a `[structure]`
//! (book: theory/coupling.md).
//!
//! ```toml
//! [cosim]
//! structure_substeps = 4          # structure steps per network step (default: the fewest stable)
//! exchange_lag_steps = 0          # network steps the structure's answer arrives late (default 0)
//!
//! [[coupling]]                    # a network chamber on a structure cavity
//! kind = "cavity"
//! component = "chamber_a"         # a cosim.cavity
//! cavity = "A"                    # a [[structure.cavity]]
//!
//! [[coupling]]                    # a network mechanical port on a node set
//! kind = "mechanical"
//! port = "foundation.P1"          # a mechanical port of a C-type component
//! node_set = "tool.zmin"          # or part = "tool"
//! axis = [0.0, 0.0, -1.0]         # direction of positive port velocity
//!
//! [[coupling]]                    # a structure quantity into the network
//! kind = "signal"
//! component = "x_piston"          # a cosim.structure_signal
//! quantity = "position"           # position, velocity, gap_h, gap_e, gap_tilt, gap_overlap, section_stress
//! part = "piston"
//! axis = [0.0, 0.0, 1.0]
//!
//! [[coupling]]                    # a network signal scaling a force on a node set
//! kind = "node_force"
//! node_set = "piston.zmax"
//! force_n = [0.0, 0.0, -1.0]
//! signal = "friction.out"
//!
//! [[coupling]]                    # a network pressure on a segment set (no volume back)
//! kind = "surface_pressure"
//! segment_set = "liner.outer"
//! signal = "p_hp.out"             # e.g. a hydraulic.pressure_sensor [Pa]
//! scale = 1.0                     # p = scale × signal (default 1)
//! ```
//!
//! The structure side is resolved first (its start values — a cavity's volume, a signal's value
//! — are filled into the network components' parameters `V_wall0` and `value0`), then the
//! network side; every error points at the entry.

use std::ops::Range;

use serde::Deserialize;
use serde_spanned::Spanned;

use super::{Model, ModelError};
use crate::cosim::{Coupling, CouplingPlan, GapQuantity, SignalSource, SubstepChoice};
use crate::network::{ComponentKind, Domain, Network, NetworkSpec, ParamValue, PortNodes};
use crate::structure::{parse_dofs, CavityId, ForceSetId, PressureSetId, Structure, VelocitySetId};

/// The network type a cavity coupling binds.
pub const CAVITY_TYPE: &str = "cosim.cavity";
/// The network type a signal coupling writes.
pub const SIGNAL_TYPE: &str = "cosim.structure_signal";

/// `[cosim]`: settings of a coupled run.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CosimSection {
    /// Structure steps per network step; default: the fewest that keep the structure stable.
    #[serde(default)]
    pub structure_substeps: Option<Spanned<u32>>,
    /// Network steps by which the structure's answer reaches the network late: a lossless TLM
    /// delay between the two that lets a remote structure run at the same time as the network
    /// (book: theory/coupling.md#exchange-lag); default 0, at most [`MAX_EXCHANGE_LAG_STEPS`].
    #[serde(default)]
    pub exchange_lag_steps: Option<Spanned<u32>>,
}

/// The longest exchange lag a model may ask for, in network steps.
pub const MAX_EXCHANGE_LAG_STEPS: u32 = 10_000;

/// One `[[coupling]]`; which fields apply depends on `kind`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingEntry {
    /// `cavity`, `mechanical`, `signal`, `node_force`, `node_velocity` or `surface_pressure`.
    pub kind: Spanned<String>,
    /// Name in messages and in the summary (default: the component, port or node set).
    #[serde(default)]
    pub name: Option<Spanned<String>>,
    /// The network component (cavity: a `cosim.cavity`; signal: a `cosim.structure_signal`).
    #[serde(default)]
    pub component: Option<Spanned<String>>,
    /// A structure cavity (`[[structure.cavity]] name`).
    #[serde(default)]
    pub cavity: Option<Spanned<String>>,
    /// A network port `component.port` (mechanical).
    #[serde(default)]
    pub port: Option<Spanned<String>>,
    /// A structure node set `part.set`.
    #[serde(default)]
    pub node_set: Option<Spanned<String>>,
    /// A structure part (its node set `part.all`; a section's part).
    #[serde(default)]
    pub part: Option<Spanned<String>>,
    /// A direction in structure coordinates.
    #[serde(default)]
    pub axis: Option<Spanned<[f64; 3]>>,
    /// Where a position signal is 0 [m] (default the origin).
    #[serde(default)]
    pub origin_m: Option<Spanned<[f64; 3]>>,
    /// What a signal measures.
    #[serde(default)]
    pub quantity: Option<Spanned<String>>,
    /// A sealing gap (`[[structure.gap]] name`).
    #[serde(default)]
    pub gap: Option<Spanned<String>>,
    /// A point on a section plane [m].
    #[serde(default)]
    pub point_m: Option<Spanned<[f64; 3]>>,
    /// A section plane's normal.
    #[serde(default)]
    pub normal: Option<Spanned<[f64; 3]>>,
    /// Force per unit signal [N].
    #[serde(default)]
    pub force_n: Option<Spanned<[f64; 3]>>,
    /// Velocity per unit signal [m/s].
    #[serde(default)]
    pub velocity_m_s: Option<Spanned<[f64; 3]>>,
    /// Prescribed degrees of freedom (`"z"`, `"xyz"`).
    #[serde(default)]
    pub dofs: Option<Spanned<String>>,
    /// A network signal `component.port`.
    #[serde(default)]
    pub signal: Option<Spanned<String>>,
    /// A structure segment set `part.set` (surface_pressure).
    #[serde(default)]
    pub segment_set: Option<Spanned<String>>,
    /// Factor on the signal (surface_pressure: pressure per unit signal, default 1).
    #[serde(default)]
    pub scale: Option<Spanned<f64>>,
}

/// The fields each kind takes (besides `kind` and `name`).
const FIELDS: &[(&str, &[&str])] = &[
    ("cavity", &["component", "cavity"]),
    ("mechanical", &["port", "node_set", "part", "axis"]),
    (
        "signal",
        &[
            "component",
            "quantity",
            "node_set",
            "part",
            "axis",
            "origin_m",
            "gap",
            "point_m",
            "normal",
        ],
    ),
    ("node_force", &["node_set", "part", "force_n", "signal"]),
    (
        "node_velocity",
        &["node_set", "part", "velocity_m_s", "dofs", "signal"],
    ),
    ("surface_pressure", &["segment_set", "signal", "scale"]),
];

/// A coupling with its structure side resolved, waiting for the network.
pub(super) enum Pending {
    Cavity {
        name: String,
        component: Spanned<String>,
        cavity: CavityId,
    },
    Mechanical {
        name: String,
        port: Spanned<String>,
        force: ForceSetId,
        nodes: Vec<u32>,
        axis: [f64; 3],
        x0_m: f64,
    },
    Signal {
        name: String,
        component: Spanned<String>,
        source: SignalSource,
    },
    NodeForce {
        name: String,
        force: ForceSetId,
        force_n: [f64; 3],
        signal: Spanned<String>,
    },
    NodeVelocity {
        name: String,
        set: VelocitySetId,
        velocity_m_s: [f64; 3],
        signal: Spanned<String>,
    },
    SurfacePressure {
        name: String,
        set: PressureSetId,
        scale: f64,
        signal: Spanned<String>,
    },
}

fn span<T>(s: &Spanned<T>) -> Option<Range<usize>> {
    let r = s.span();
    (!r.is_empty()).then_some(r)
}

impl CouplingEntry {
    /// `(name, span)` of every field that is set, besides `kind` and `name`.
    fn present(&self) -> Vec<(&'static str, Option<Range<usize>>)> {
        let mut v = Vec::new();
        macro_rules! field {
            ($f:ident) => {
                if let Some(x) = &self.$f {
                    v.push((stringify!($f), span(x)));
                }
            };
        }
        field!(component);
        field!(cavity);
        field!(port);
        field!(node_set);
        field!(part);
        field!(axis);
        field!(origin_m);
        field!(quantity);
        field!(gap);
        field!(point_m);
        field!(normal);
        field!(force_n);
        field!(velocity_m_s);
        field!(dofs);
        field!(signal);
        field!(segment_set);
        field!(scale);
        v
    }
}

impl Model {
    fn coupling_err(
        &self,
        span: Option<Range<usize>>,
        message: impl Into<String>,
        help: Option<String>,
    ) -> ModelError {
        self.err(span, message, help)
    }

    /// A required field of entry `e`, or an error at its `kind`.
    fn need<'a, T>(
        &self,
        e: &CouplingEntry,
        field: &'a Option<Spanned<T>>,
        name: &str,
    ) -> Result<&'a Spanned<T>, ModelError> {
        field.as_ref().ok_or_else(|| {
            self.coupling_err(
                span(&e.kind),
                format!("a {} coupling needs `{name}`", e.kind.get_ref()),
                None,
            )
        })
    }

    /// The node set of `node_set` or `part` (`part.all`), with its span.
    fn set_of(&self, e: &CouplingEntry) -> Result<(String, Option<Range<usize>>), ModelError> {
        match (&e.node_set, &e.part) {
            (Some(s), None) => Ok((s.get_ref().clone(), span(s))),
            (None, Some(p)) => Ok((format!("{}.all", p.get_ref()), span(p))),
            (Some(s), Some(_)) => {
                Err(self.coupling_err(span(s), "give either `node_set` or `part`, not both", None))
            }
            (None, None) => Err(self.coupling_err(
                span(&e.kind),
                format!("a {} coupling needs `node_set` or `part`", e.kind.get_ref()),
                None,
            )),
        }
    }

    fn unit(&self, v: &Spanned<[f64; 3]>, what: &str) -> Result<[f64; 3], ModelError> {
        let a = *v.get_ref();
        let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if !l.is_finite() || l <= 0.0 {
            return Err(self.coupling_err(
                span(v),
                format!("`{what}` must be a non-zero direction"),
                None,
            ));
        }
        Ok(a.map(|x| x / l))
    }

    fn finite3(&self, v: &Spanned<[f64; 3]>, what: &str) -> Result<[f64; 3], ModelError> {
        let a = *v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(a)
        } else {
            Err(self.coupling_err(span(v), format!("`{what}` must be finite"), None))
        }
    }

    /// Sets parameter `param` of instance `component` in `spec` (a value the coupling owns);
    /// errors when the component is unknown, of another type, or sets the value itself.
    fn inject(
        &self,
        spec: &mut NetworkSpec,
        component: &Spanned<String>,
        type_name: &str,
        param: &str,
        value: f64,
    ) -> Result<(), ModelError> {
        let names: Vec<String> = spec.instances.iter().map(|i| i.name.clone()).collect();
        let Some(inst) = spec
            .instances
            .iter_mut()
            .find(|i| &i.name == component.get_ref())
        else {
            return Err(self.coupling_err(
                span(component),
                format!("no component named `{}`", component.get_ref()),
                Some(format!("components: {}", names.join(", "))),
            ));
        };
        if inst.type_name != type_name {
            return Err(self.coupling_err(
                span(component),
                format!(
                    "`{}` is a {}, but this coupling binds a {type_name}",
                    component.get_ref(),
                    inst.type_name
                ),
                None,
            ));
        }
        if let Some((_, _, s)) = inst.params.iter().find(|(k, _, _)| k == param) {
            return Err(self.coupling_err(
                s.clone().or(span(component)),
                format!(
                    "`{param}` of `{}` is set by the coupling",
                    component.get_ref()
                ),
                Some(format!("remove `{param}` from its parameters")),
            ));
        }
        inst.params
            .push((param.to_string(), ParamValue::Real(value), None));
        Ok(())
    }

    /// `[cosim] exchange_lag_steps`, checked (default 0).
    fn exchange_lag_steps(&self) -> Result<u32, ModelError> {
        match &self.file.cosim.exchange_lag_steps {
            Some(l) if *l.get_ref() > MAX_EXCHANGE_LAG_STEPS => Err(self.coupling_err(
                span(l),
                format!(
                    "exchange_lag_steps = {}: at most {MAX_EXCHANGE_LAG_STEPS} network steps",
                    l.get_ref()
                ),
                Some("a lag of a few network steps (8 to 64) hides a socket's round trip".into()),
            )),
            Some(l) => Ok(*l.get_ref()),
            None => Ok(0),
        }
    }

    /// Resolves the structure side of every `[[coupling]]` and fills the start values (and the
    /// exchange lag) into the network components' parameters.
    pub(super) fn resolve_structure_side(
        &self,
        structure: &mut Structure,
        spec: &mut NetworkSpec,
    ) -> Result<Vec<Pending>, ModelError> {
        let serr = |s: Option<Range<usize>>, e: crate::structure::StructureError| {
            self.coupling_err(s, e.to_string(), None)
        };
        if !structure.gaps().is_empty() {
            structure.update_gaps().map_err(|e| serr(None, e))?;
        }
        let mut out = Vec::new();
        for e in &self.file.coupling {
            let kind = e.kind.get_ref().as_str();
            let Some((_, allowed)) = FIELDS.iter().find(|(k, _)| *k == kind) else {
                return Err(self.coupling_err(
                    span(&e.kind),
                    format!("unknown coupling kind `{kind}`"),
                    Some(format!(
                        "kinds: {}",
                        FIELDS
                            .iter()
                            .map(|(k, _)| *k)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                ));
            };
            for (f, s) in e.present() {
                if !allowed.contains(&f) {
                    return Err(self.coupling_err(
                        s,
                        format!("`{f}` does not apply to a {kind} coupling"),
                        Some(format!("a {kind} coupling takes: {}", allowed.join(", "))),
                    ));
                }
            }
            let name_or = |default: &str| {
                e.name
                    .as_ref()
                    .map(|n| n.get_ref().clone())
                    .unwrap_or_else(|| default.to_string())
            };
            out.push(match kind {
                "cavity" => {
                    let component = self.need(e, &e.component, "component")?;
                    let cav = self.need(e, &e.cavity, "cavity")?;
                    let cavity = structure
                        .cavity_id(cav.get_ref())
                        .map_err(|x| serr(span(cav), x))?;
                    let area = structure.cavity_area_inside_m2(cavity);
                    if area.is_nan() || area <= 0.0 {
                        let c = &structure.cavities()[cavity.index()];
                        return Err(self.coupling_err(
                            span(cav),
                            format!(
                                "cavity `{}` has no segment inside its interval [{:e}, {:e}] m at the start",
                                cav.get_ref(), c.interval_m[0], c.interval_m[1]
                            ),
                            Some("check the cavity's segment sets, axis and interval".into()),
                        ));
                    }
                    let v0 = structure.cavity_volume_m3(cavity);
                    if v0.is_nan() || v0 < 0.0 {
                        return Err(self.coupling_err(
                            span(cav),
                            format!(
                                "cavity `{}` encloses a negative volume ({v0:e} m³) at the start",
                                cav.get_ref()
                            ),
                            Some("a cavity's segments are the walls around the oil: a bore adds, a rod subtracts".into()),
                        ));
                    }
                    // The whole machine's chamber (a half model's mesh bounds half of it).
                    let v0 = v0 * structure.mirror_count();
                    self.inject(spec, component, CAVITY_TYPE, "V_wall0", v0)?;
                    // The chamber's line takes in the lag (book: theory/coupling.md#exchange-lag).
                    let lag = self.exchange_lag_steps()?;
                    self.inject(spec, component, CAVITY_TYPE, "wall_lag_steps", lag.into())?;
                    Pending::Cavity {
                        name: name_or(component.get_ref()),
                        component: component.clone(),
                        cavity,
                    }
                }
                "mechanical" => {
                    let port = self.need(e, &e.port, "port")?;
                    let axis = self.unit(self.need(e, &e.axis, "axis")?, "axis")?;
                    let (set, s) = self.set_of(e)?;
                    let nodes = structure.node_set(&set).map_err(|x| serr(s.clone(), x))?;
                    let nodes = structure.whole_machine_nodes(nodes);
                    let force = structure
                        .add_node_set_force(&set)
                        .map_err(|x| serr(s.clone(), x))?;
                    let x0_m = crate::cosim::mean_position(structure, &nodes, axis);
                    // The structure is the port's Q side: the network leaves it unconnected.
                    spec.bound_ports.push(port.get_ref().clone());
                    Pending::Mechanical {
                        name: name_or(port.get_ref()),
                        port: port.clone(),
                        force,
                        nodes,
                        axis,
                        x0_m,
                    }
                }
                "signal" => {
                    let component = self.need(e, &e.component, "component")?;
                    let q = self.need(e, &e.quantity, "quantity")?;
                    let source = self.signal_source(e, q, structure)?;
                    if source.needs_gaps() && structure.gaps().is_empty() {
                        return Err(self.coupling_err(span(q), "the structure has no [[structure.gap]]", None));
                    }
                    let v0 = source.value(structure);
                    self.inject(spec, component, SIGNAL_TYPE, "value0", v0)?;
                    Pending::Signal {
                        name: name_or(component.get_ref()),
                        component: component.clone(),
                        source,
                    }
                }
                "node_force" => {
                    let f = self.finite3(self.need(e, &e.force_n, "force_n")?, "force_n")?;
                    let signal = self.need(e, &e.signal, "signal")?;
                    let (set, s) = self.set_of(e)?;
                    let force = structure
                        .add_node_set_force(&set)
                        .map_err(|x| serr(s.clone(), x))?;
                    Pending::NodeForce {
                        name: name_or(&set),
                        force,
                        force_n: f,
                        signal: signal.clone(),
                    }
                }
                "surface_pressure" => {
                    let set = self.need(e, &e.segment_set, "segment_set")?;
                    let signal = self.need(e, &e.signal, "signal")?;
                    let scale = match &e.scale {
                        Some(k) if !k.get_ref().is_finite() => {
                            return Err(self.coupling_err(span(k), "`scale` must be finite", None))
                        }
                        Some(k) => *k.get_ref(),
                        None => 1.0,
                    };
                    let id = structure
                        .add_segment_set_pressure(set.get_ref())
                        .map_err(|x| serr(span(set), x))?;
                    Pending::SurfacePressure {
                        name: name_or(set.get_ref()),
                        set: id,
                        scale,
                        signal: signal.clone(),
                    }
                }
                _ => {
                    let v = self.finite3(
                        self.need(e, &e.velocity_m_s, "velocity_m_s")?,
                        "velocity_m_s",
                    )?;
                    let signal = self.need(e, &e.signal, "signal")?;
                    let dofs_s = self.need(e, &e.dofs, "dofs")?;
                    let dofs = parse_dofs(dofs_s.get_ref()).map_err(|x| serr(span(dofs_s), x))?;
                    let (set, s) = self.set_of(e)?;
                    let vs = structure
                        .add_node_set_velocity(&set, dofs)
                        .map_err(|x| serr(s.clone(), x))?;
                    Pending::NodeVelocity {
                        name: name_or(&set),
                        set: vs,
                        velocity_m_s: v,
                        signal: signal.clone(),
                    }
                }
            });
        }
        Ok(out)
    }

    fn signal_source(
        &self,
        e: &CouplingEntry,
        q: &Spanned<String>,
        structure: &Structure,
    ) -> Result<SignalSource, ModelError> {
        let serr = |s: Option<Range<usize>>, x: crate::structure::StructureError| {
            self.coupling_err(s, x.to_string(), None)
        };
        let gap = |quantity| -> Result<SignalSource, ModelError> {
            let g = self.need(e, &e.gap, "gap")?;
            let index = structure
                .gap_id(g.get_ref())
                .map_err(|x| serr(span(g), x))?;
            Ok(SignalSource::Gap {
                gap: index,
                quantity,
            })
        };
        let nodes = || -> Result<Vec<u32>, ModelError> {
            let (set, s) = self.set_of(e)?;
            let nodes = structure.node_set(&set).map_err(|x| serr(s, x))?;
            Ok(structure.whole_machine_nodes(nodes))
        };
        Ok(match q.get_ref().as_str() {
            "position" => SignalSource::Position {
                nodes: nodes()?,
                axis: self.unit(self.need(e, &e.axis, "axis")?, "axis")?,
                origin_m: match &e.origin_m {
                    Some(o) => self.finite3(o, "origin_m")?,
                    None => [0.0; 3],
                },
            },
            "velocity" => SignalSource::Velocity {
                nodes: nodes()?,
                axis: self.unit(self.need(e, &e.axis, "axis")?, "axis")?,
            },
            "gap_h" => gap(GapQuantity::Height)?,
            "gap_e" => gap(GapQuantity::Eccentricity)?,
            "gap_tilt" => gap(GapQuantity::Tilt)?,
            "gap_overlap" => gap(GapQuantity::Overlap)?,
            "section_stress" => {
                let part = self.need(e, &e.part, "part")?;
                let point = self.finite3(self.need(e, &e.point_m, "point_m")?, "point_m")?;
                let normal = self.unit(self.need(e, &e.normal, "normal")?, "normal")?;
                SignalSource::SectionStress(
                    structure
                        .select_section(part.get_ref(), point, normal)
                        .map_err(|x| serr(span(part), x))?,
                )
            }
            other => {
                return Err(self.coupling_err(
                    span(q),
                    format!("unknown signal quantity `{other}`"),
                    Some("quantities: position, velocity, gap_h, gap_e, gap_tilt, gap_overlap, section_stress".into()),
                ))
            }
        })
    }

    /// Resolves the network side of the couplings against the assembled network.
    pub(super) fn resolve_network_side(
        &self,
        network: &Network,
        pending: Vec<Pending>,
    ) -> Result<CouplingPlan, ModelError> {
        let mut couplings = Vec::new();
        for p in pending {
            couplings.push(match p {
                Pending::Cavity {
                    name,
                    component,
                    cavity,
                } => {
                    let wall = self.port_nodes(network, &component, "W")?;
                    let PortNodes::Hydraulic(v) = wall else {
                        unreachable!("cosim.cavity's W is hydraulic")
                    };
                    let node = v[0];
                    self.alone_on_node(network, Domain::Hydraulic, node.0 as usize, &format!("{}.W", component.get_ref()), span(&component))?;
                    Coupling::Cavity {
                        name,
                        wall: node,
                        cavity,
                    }
                }
                Pending::Mechanical {
                    name,
                    port,
                    force,
                    nodes,
                    axis,
                    x0_m,
                } => {
                    let (comp, pname) = self.split_port(&port)?;
                    let meta = self.instance(network, &comp, span(&port))?;
                    if meta.info.kind != ComponentKind::C {
                        return Err(self.coupling_err(
                            span(&port),
                            format!(
                                "`{comp}` is a {}-type component; the structure is the Q side of a mechanical coupling, so it binds a C-type port (a spring, a line)",
                                meta.info.kind.letter()
                            ),
                            None,
                        ));
                    }
                    let node = match self.port_nodes(network, &Spanned::new(port.span(), comp.clone()), &pname)? {
                        PortNodes::Mechanical(v) if v.len() == 1 => v[0],
                        _ => {
                            return Err(self.coupling_err(
                                span(&port),
                                format!("`{}` is not a single mechanical port", port.get_ref()),
                                None,
                            ))
                        }
                    };
                    self.alone_on_node(network, Domain::Mechanical, node.0 as usize, port.get_ref(), span(&port))?;
                    Coupling::Mechanical {
                        name,
                        port: node,
                        force,
                        nodes,
                        axis,
                        x0_m,
                    }
                }
                Pending::Signal {
                    name,
                    component,
                    source,
                } => {
                    let PortNodes::Signal(Some(out)) = self.port_nodes(network, &component, "out")? else {
                        unreachable!("cosim.structure_signal's out has a node")
                    };
                    Coupling::Signal { name, out, source }
                }
                Pending::NodeForce {
                    name,
                    force,
                    force_n,
                    signal,
                } => Coupling::NodeForce {
                    name,
                    force,
                    force_n,
                    signal: self.signal_node(network, &signal)?,
                },
                Pending::NodeVelocity {
                    name,
                    set,
                    velocity_m_s,
                    signal,
                } => Coupling::NodeVelocity {
                    name,
                    set,
                    velocity_m_s,
                    signal: self.signal_node(network, &signal)?,
                },
                Pending::SurfacePressure {
                    name,
                    set,
                    scale,
                    signal,
                } => Coupling::SurfacePressure {
                    name,
                    set,
                    scale,
                    signal: self.signal_node(network, &signal)?,
                },
            });
        }
        let substeps = match &self.file.cosim.structure_substeps {
            Some(k) => SubstepChoice::Fixed(*k.get_ref()),
            None => SubstepChoice::Auto,
        };
        let lag_steps = self.exchange_lag_steps()?;
        Ok(CouplingPlan {
            couplings,
            substeps,
            lag_steps,
        })
    }

    fn split_port(&self, s: &Spanned<String>) -> Result<(String, String), ModelError> {
        match s.get_ref().split_once('.') {
            Some((c, p)) if !c.is_empty() && !p.is_empty() => Ok((c.into(), p.into())),
            _ => Err(self.coupling_err(
                span(s),
                format!("`{}` is not `component.port`", s.get_ref()),
                None,
            )),
        }
    }

    fn instance<'n>(
        &self,
        network: &'n Network,
        comp: &str,
        s: Option<Range<usize>>,
    ) -> Result<&'n crate::network::InstanceMeta, ModelError> {
        network.instance(comp).ok_or_else(|| {
            self.coupling_err(
                s,
                format!("no component named `{comp}`"),
                Some(format!(
                    "components: {}",
                    network
                        .instances
                        .iter()
                        .map(|m| m.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            )
        })
    }

    fn port_nodes(
        &self,
        network: &Network,
        component: &Spanned<String>,
        port: &str,
    ) -> Result<PortNodes, ModelError> {
        let meta = self.instance(network, component.get_ref(), span(component))?;
        let Some((j, _)) = meta.info.port(port) else {
            return Err(self.coupling_err(
                span(component),
                format!("`{}` has no port `{port}`", component.get_ref()),
                Some(format!("ports: {}", meta.info.port_names())),
            ));
        };
        Ok(meta.ports[j].clone())
    }

    fn signal_node(
        &self,
        network: &Network,
        s: &Spanned<String>,
    ) -> Result<crate::network::SignalPort, ModelError> {
        let (comp, port) = self.split_port(s)?;
        match self.port_nodes(network, &Spanned::new(s.span(), comp), &port)? {
            PortNodes::Signal(Some(n)) => Ok(n),
            _ => Err(self.coupling_err(
                span(s),
                format!("`{}` is not a connected signal port", s.get_ref()),
                Some("name a signal output, `component.out`".into()),
            )),
        }
    }

    /// The structure is the only Q side of a coupled node: nothing else may be connected there.
    fn alone_on_node(
        &self,
        network: &Network,
        domain: Domain,
        node: usize,
        port: &str,
        s: Option<Range<usize>>,
    ) -> Result<(), ModelError> {
        let others: Vec<String> = network
            .instances_at(domain, node)
            .into_iter()
            .filter(|n| n != port)
            .collect();
        if others.is_empty() {
            return Ok(());
        }
        Err(self.coupling_err(
            s,
            format!(
                "`{port}` is bound by the coupling, but [network] also connects it to {}",
                others.join(", ")
            ),
            Some(
                "the structure is the port's Q side: leave the port out of [network] connections"
                    .into(),
            ),
        ))
    }
}
