//! Assembly: from a list of instances and connections to a runnable [`Network`].
//!
//! Connection rules (book: theory/tlm.md#component-kinds): a power node joins at most one C-type and one Q-type power
//! port of one domain (plus any number of read-only sensor ports); C–C and Q–Q are refused; a
//! signal node has exactly one output; required ports must be connected. S-type components are
//! sorted so every signal block runs after the blocks that feed it.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;

use super::component::{
    Component, ComponentBatch, ComponentSetup, ComponentType, ParamValue, PortNodes, VariableId,
};
use super::metadata::{ComponentInfo, ComponentKind, Domain, ParamDefault, PortRole};
use super::nodes::{NodeStore, NodesRef, SignalPort};
use crate::registry::Registry;

/// A byte range in the model source, for error messages.
pub type Span = Option<Range<usize>>;

/// One component instance to create.
#[derive(Clone, Debug)]
pub struct InstanceSpec {
    /// Unique instance name (letters, digits, `_`, `-`).
    pub name: String,
    /// Where the name is written.
    pub name_span: Span,
    /// Registry type name.
    pub type_name: String,
    /// Where the type is written.
    pub type_span: Span,
    /// Parameters given in the model, with where each is written.
    pub params: Vec<(String, ParamValue, Span)>,
    /// Internal steps per network step (at least 1): the component is created with the time
    /// step Δt/k and stepped k times per network step, its inputs held.
    pub substeps: u32,
}

/// One connection `a ↔ b` between two `component.port` references.
#[derive(Clone, Debug)]
pub struct ConnectionSpec {
    /// First end.
    pub a: String,
    /// Where it is written.
    pub a_span: Span,
    /// Second end.
    pub b: String,
    /// Where it is written.
    pub b_span: Span,
}

/// One parameter driven by a signal: `drive = { param = "comp.out" }` of a `[[component]]`.
#[derive(Clone, Debug)]
pub struct DriveSpec {
    /// Instance whose parameter is driven.
    pub component: String,
    /// The parameter (declared [`crate::network::ParamSpec::drivable`] by its type).
    pub param: String,
    /// Where the parameter is written.
    pub param_span: Span,
    /// The driving signal output, `comp.port`.
    pub signal: String,
    /// Where the signal is written.
    pub signal_span: Span,
}

/// What to assemble.
#[derive(Clone, Debug, Default)]
pub struct NetworkSpec {
    /// Time step [s].
    pub dt: f64,
    /// Instances.
    pub instances: Vec<InstanceSpec>,
    /// Connections.
    pub connections: Vec<ConnectionSpec>,
    /// Step every instance on its own, never in batches (benchmarks of the one-call-per-instance
    /// path); default false: consecutive instances of a batching type (plugin types) in a stage
    /// are stepped in one call.
    pub unbatched: bool,
    /// Parameters driven by signals.
    pub drives: Vec<DriveSpec>,
    /// Ports `component.port` whose other side is outside the network (a co-simulation coupling
    /// is their Q side): a required one may be left out of the connections and gets a node of
    /// its own.
    pub bound_ports: Vec<String>,
}

/// An assembly error with the place in the model it refers to.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{message}")]
pub struct AssemblyError {
    /// What is wrong.
    pub message: String,
    /// What would be right, when it can be said.
    pub help: Option<String>,
    /// Where.
    pub span: Span,
}

impl AssemblyError {
    fn new(message: impl Into<String>, span: &Span) -> Self {
        AssemblyError {
            message: message.into(),
            help: None,
            span: span.clone(),
        }
    }
    fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

/// Metadata of one instance of an assembled network.
#[derive(Clone, Debug)]
pub struct InstanceMeta {
    /// Instance name.
    pub name: String,
    /// The instance's metadata (its type's, or built for it from its parameters).
    pub info: Arc<ComponentInfo>,
    /// Its stage, and its position in the stage (counting the members of batches one by one):
    /// what [`crate::network::StepContext::current`] says while it steps.
    pub slot: (ComponentKind, usize),
    /// Which stepper of the stage holds it, and which member of that stepper it is.
    pub place: (usize, usize),
    /// Port nodes in the order of `info.ports`.
    pub ports: Vec<PortNodes>,
    /// Parameter values in the order of `info.params`.
    pub params: Vec<ParamValue>,
    /// Internal steps per network step.
    pub substeps: u32,
}

/// A component stepped `substeps` times per network step at `dt / substeps`, its inputs (the
/// node values the others wrote) held over the network step.
pub struct Substepped {
    /// The component (created with the time step `dt`).
    pub component: Box<dyn Component>,
    /// Internal steps per network step (≥ 2).
    pub substeps: u32,
    /// The component's time step [s].
    pub dt: f64,
}

/// What the scheduler calls in a stage: one component, one component with internal steps, or a
/// batch of instances of one type stepped in one call.
pub enum Stepper {
    /// One component, one step per network step.
    Native(Box<dyn Component>),
    /// One component with internal steps.
    Substepped(Box<Substepped>),
    /// Consecutive instances of one batching type (a plugin type), stepped in one call.
    Batch(Box<dyn ComponentBatch>),
}

impl Stepper {
    /// Number of instances it steps.
    pub fn len(&self) -> usize {
        match self {
            Stepper::Native(_) | Stepper::Substepped(_) => 1,
            Stepper::Batch(b) => b.len(),
        }
    }
    /// True when it steps no instance (never, for an assembled network).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Whether it is a batch.
    pub fn is_batch(&self) -> bool {
        matches!(self, Stepper::Batch(_))
    }
    fn single(&self) -> Option<&dyn Component> {
        match self {
            Stepper::Native(c) => Some(c.as_ref()),
            Stepper::Substepped(s) => Some(s.component.as_ref()),
            Stepper::Batch(_) => None,
        }
    }
    /// [`Component::bind_variable`] of member `k`.
    pub fn bind_variable(&self, k: usize, name: &str) -> Option<VariableId> {
        match self.single() {
            Some(c) => c.bind_variable(name),
            None => match self {
                Stepper::Batch(b) => b.bind_variable(k, name),
                _ => None,
            },
        }
    }
    /// [`Component::read_variable`] of member `k`.
    #[inline]
    pub fn read_variable(&self, k: usize, id: VariableId, nodes: &NodesRef) -> f64 {
        match self {
            Stepper::Native(c) => c.read_variable(id, nodes),
            Stepper::Substepped(s) => s.component.read_variable(id, nodes),
            Stepper::Batch(b) => b.read_variable(k, id, nodes),
        }
    }
    /// [`Component::notes`] of member `k`.
    pub fn notes(&self, k: usize) -> Vec<String> {
        match self {
            Stepper::Native(c) => c.notes(),
            Stepper::Substepped(s) => s.component.notes(),
            Stepper::Batch(b) => b.notes(k),
        }
    }
}

/// The steppers of one stage (S, C or Q) in step order.
pub struct Stage {
    /// Which stage.
    pub kind: ComponentKind,
    /// Steppers in order.
    pub steppers: Vec<Stepper>,
    /// Position in the stage of each stepper's first instance.
    pub first: Vec<usize>,
}

impl Stage {
    fn new(kind: ComponentKind) -> Self {
        Stage {
            kind,
            steppers: Vec::new(),
            first: Vec::new(),
        }
    }
    /// Number of instances in the stage (members of batches counted one by one).
    pub fn len(&self) -> usize {
        self.steppers.iter().map(Stepper::len).sum()
    }
    /// True when the stage has no instance.
    pub fn is_empty(&self) -> bool {
        self.steppers.is_empty()
    }
    fn push(&mut self, stepper: Stepper) -> usize {
        let position = self.len();
        self.first.push(position);
        self.steppers.push(stepper);
        position
    }
}

/// A component variable bound for reading ([`Network::bind_variable`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoundVariable {
    /// Stage.
    pub kind: ComponentKind,
    /// Stepper in the stage.
    pub stepper: u32,
    /// Member of the stepper.
    pub member: u32,
    /// The component's handle.
    pub id: VariableId,
}

/// An assembled network: node storage and the instances in step order, stage by stage.
pub struct Network {
    /// Node data.
    pub nodes: NodeStore,
    /// The S (signal blocks, topologically sorted), C and Q stages, in this order.
    pub stages: [Stage; 3],
    /// Instance metadata, in model order.
    pub instances: Vec<InstanceMeta>,
    /// Time step [s].
    pub dt: f64,
}

/// Index of a stage in [`Network::stages`].
#[inline]
pub fn stage_index(kind: ComponentKind) -> usize {
    match kind {
        ComponentKind::S => 0,
        ComponentKind::C => 1,
        ComponentKind::Q => 2,
    }
}

impl Network {
    /// The instance called `name`.
    pub fn instance(&self, name: &str) -> Option<&InstanceMeta> {
        self.instances.iter().find(|i| i.name == name)
    }
    /// The stage of `kind`.
    pub fn stage(&self, kind: ComponentKind) -> &Stage {
        &self.stages[stage_index(kind)]
    }
    /// The stepper holding an instance.
    pub fn stepper(&self, meta: &InstanceMeta) -> &Stepper {
        &self.stage(meta.slot.0).steppers[meta.place.0]
    }
    /// Binds variable `name` of an instance (once, when a recorder or observer is built).
    pub fn bind_variable(&self, meta: &InstanceMeta, name: &str) -> Option<BoundVariable> {
        let id = self.stepper(meta).bind_variable(meta.place.1, name)?;
        Some(BoundVariable {
            kind: meta.slot.0,
            stepper: meta.place.0 as u32,
            member: meta.place.1 as u32,
            id,
        })
    }
    /// The current value of a bound variable.
    #[inline]
    pub fn read_variable(&self, v: &BoundVariable) -> f64 {
        self.stages[stage_index(v.kind)].steppers[v.stepper as usize].read_variable(
            v.member as usize,
            v.id,
            &self.nodes.view_ref(),
        )
    }
    /// Notes the components have for the user (rounded delays and the like).
    pub fn notes(&self) -> Vec<String> {
        self.instances
            .iter()
            .flat_map(|m| {
                self.stepper(m)
                    .notes(m.place.1)
                    .into_iter()
                    .map(move |n| format!("{}: {n}", m.name))
            })
            .collect()
    }
    /// Names of the instances attached to a node, for error messages.
    pub fn instances_at(&self, domain: Domain, node: usize) -> Vec<String> {
        let mut names = Vec::new();
        for m in &self.instances {
            for (spec, nodes) in m.info.ports.iter().zip(&m.ports) {
                let hit = match (domain, nodes) {
                    (Domain::Hydraulic, PortNodes::Hydraulic(v)) => {
                        v.iter().any(|p| p.0 as usize == node)
                    }
                    (Domain::Mechanical, PortNodes::Mechanical(v)) => {
                        v.iter().any(|p| p.0 as usize == node)
                    }
                    (Domain::Signal, PortNodes::Signal(Some(s))) => s.0 as usize == node,
                    _ => false,
                };
                if hit {
                    names.push(format!("{}.{}", m.name, spec.name));
                }
            }
        }
        names
    }
}

fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

fn check_params(
    spec: &InstanceSpec,
    info: &ComponentInfo,
) -> Result<Vec<ParamValue>, AssemblyError> {
    let mut values: Vec<Option<ParamValue>> = info
        .params
        .iter()
        .map(|p| match p.default {
            ParamDefault::Real(v) => Some(ParamValue::Real(v)),
            ParamDefault::Text(t) => Some(ParamValue::Text(t.to_string())),
            _ => None,
        })
        .collect();
    let mut given = vec![false; info.params.len()];
    for (name, value, span) in &spec.params {
        let Some((i, p)) = info.param(name) else {
            return Err(AssemblyError::new(
                format!(
                    "`{}` ({}) has no parameter `{name}`",
                    spec.name, info.type_name
                ),
                span,
            )
            .help(format!("its parameters are: {}", info.param_names())));
        };
        if given[i] {
            return Err(AssemblyError::new(
                format!("parameter `{name}` of `{}` is given twice", spec.name),
                span,
            ));
        }
        given[i] = true;
        let in_range = |v: f64| v >= p.min && v <= p.max;
        let range = format!("[{}, {}] {}", p.min, p.max, p.unit);
        match (p.default, value) {
            (ParamDefault::Text(_) | ParamDefault::RequiredText, ParamValue::Text(_)) => {}
            (ParamDefault::Text(_) | ParamDefault::RequiredText, _) => {
                return Err(AssemblyError::new(
                    format!("parameter `{name}` of `{}` must be a text", spec.name),
                    span,
                )
                .help(format!("e.g. {name} = \"...\" ({})", p.description)));
            }
            (_, ParamValue::Text(_)) => {
                let what = if p.default == ParamDefault::RequiredArray {
                    "a list of numbers"
                } else {
                    "a number"
                };
                return Err(AssemblyError::new(
                    format!(
                        "parameter `{name}` of `{}` must be {what}, not a text",
                        spec.name
                    ),
                    span,
                )
                .help(format!("allowed: {range} ({})", p.description)));
            }
            (ParamDefault::RequiredArray, ParamValue::Array(a)) => {
                if let Some(bad) = a.iter().find(|v| !in_range(**v)) {
                    return Err(AssemblyError::new(
                        format!(
                            "parameter `{name}` of `{}` holds {bad}, outside its range",
                            spec.name
                        ),
                        span,
                    )
                    .help(format!("every element must lie in {range}")));
                }
            }
            (ParamDefault::RequiredArray, ParamValue::Real(_)) => {
                return Err(AssemblyError::new(
                    format!(
                        "parameter `{name}` of `{}` must be a list of numbers",
                        spec.name
                    ),
                    span,
                )
                .help(format!("e.g. {name} = [0.0, 1.0]")));
            }
            (_, ParamValue::Array(_)) => {
                return Err(AssemblyError::new(
                    format!(
                        "parameter `{name}` of `{}` must be a number, not a list",
                        spec.name
                    ),
                    span,
                ));
            }
            (_, ParamValue::Real(v)) => {
                if !in_range(*v) {
                    return Err(AssemblyError::new(
                        format!(
                            "parameter `{name}` of `{}` is {v}, outside its range",
                            spec.name
                        ),
                        span,
                    )
                    .help(format!("allowed: {range} ({})", p.description)));
                }
            }
        }
        values[i] = Some(value.clone());
    }
    values
        .into_iter()
        .zip(info.params.iter())
        .map(|(v, p)| {
            v.ok_or_else(|| {
                AssemblyError::new(
                    format!(
                        "`{}` ({}) needs parameter `{}`",
                        spec.name, info.type_name, p.name
                    ),
                    &spec.name_span,
                )
                .help(format!("{} [{}]: {}", p.name, p.unit, p.description))
            })
        })
        .collect()
}

/// The metadata of one instance: the type's, or what the type builds from the parameters (which
/// must keep the type's name, kind and parameters).
fn instance_info(
    spec: &InstanceSpec,
    factory: &dyn ComponentType,
    params: &[ParamValue],
) -> Result<Arc<ComponentInfo>, AssemblyError> {
    let ty = factory.info();
    let info = factory.instance_info(params).map_err(|e| {
        AssemblyError::new(
            format!("cannot create `{}` ({}): {e}", spec.name, ty.type_name),
            &spec.name_span,
        )
    })?;
    let same_params = info.params.len() == ty.params.len()
        && info
            .params
            .iter()
            .zip(ty.params.iter())
            .all(|(a, b)| a.name == b.name);
    if info.type_name != ty.type_name || info.kind != ty.kind || !same_params {
        return Err(AssemblyError::new(
            format!(
                "component type `{}` described instance `{}` as another type (name, kind or \
                 parameters changed)",
                ty.type_name, spec.name
            ),
            &spec.name_span,
        ));
    }
    Ok(info)
}

struct UnionFind {
    parent: Vec<usize>,
}
impl UnionFind {
    fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }
}

/// One port end taking part in a node: instance, port, and (for multiports) which connection.
#[derive(Clone, Copy)]
struct Slot {
    instance: usize,
    port: usize,
}

#[derive(Clone, Copy, Default)]
struct GroupCount {
    c_power: usize,
    q_power: usize,
    power_other: usize,
    read: usize,
    sig_out: usize,
    sig_in: usize,
    first: usize,
}

/// Builds a network from a spec with the types of `registry`.
pub fn assemble(spec: &NetworkSpec, registry: &Registry) -> Result<Network, AssemblyError> {
    if !(spec.dt.is_finite() && spec.dt > 0.0) {
        return Err(AssemblyError::new(
            format!("time step must be positive, got {}", spec.dt),
            &None,
        ));
    }
    // 1. Instances: names, types, parameters.
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    let mut infos: Vec<Arc<ComponentInfo>> = Vec::new();
    let mut factories: Vec<Arc<dyn ComponentType>> = Vec::new();
    let mut params = Vec::new();
    for (i, inst) in spec.instances.iter().enumerate() {
        if !valid_name(&inst.name) {
            return Err(AssemblyError::new(
                format!("component name `{}` is not valid", inst.name),
                &inst.name_span,
            )
            .help("use letters, digits, `_` and `-` only"));
        }
        if by_name.insert(&inst.name, i).is_some() {
            return Err(AssemblyError::new(
                format!("component name `{}` is used twice", inst.name),
                &inst.name_span,
            ));
        }
        let Some(reg) = registry.get(&inst.type_name) else {
            return Err(AssemblyError::new(
                format!("unknown component type `{}`", inst.type_name),
                &inst.type_span,
            )
            .help(match registry.closest_type(&inst.type_name) {
                Some(near) => format!(
                    "did you mean `{near}`? known types: {}",
                    registry.type_names()
                ),
                None => format!("known types: {}", registry.type_names()),
            }));
        };
        if inst.substeps == 0 {
            return Err(AssemblyError::new(
                format!("`{}` has substeps = 0", inst.name),
                &inst.name_span,
            )
            .help("substeps is the number of internal steps per network step, at least 1"));
        }
        let values = check_params(inst, &reg.info)?;
        infos.push(instance_info(inst, reg.factory.as_ref(), &values)?);
        params.push(values);
        factories.push(reg.factory.clone());
    }

    // 2. Slots: one per single port, one per connection end on a multiport.
    let mut slots: Vec<Slot> = Vec::new();
    let mut single_slot: Vec<Vec<Option<usize>>> = infos
        .iter()
        .map(|info| vec![None; info.ports.len()])
        .collect();
    let mut multi_slots: Vec<Vec<Vec<usize>>> = infos
        .iter()
        .map(|info| vec![Vec::new(); info.ports.len()])
        .collect();
    let resolve = |end: &str, span: &Span| -> Result<(usize, usize), AssemblyError> {
        let Some((comp, port)) = end.split_once('.') else {
            return Err(
                AssemblyError::new(format!("`{end}` is not a port reference"), span)
                    .help("write `component.port`, e.g. `orifice.P1`"),
            );
        };
        let Some(&inst) = by_name.get(comp) else {
            return Err(
                AssemblyError::new(format!("no component named `{comp}`"), span).help(format!(
                    "components: {}",
                    spec.instances
                        .iter()
                        .map(|i| i.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            );
        };
        let info = &infos[inst];
        let Some((p, _)) = info.port(port) else {
            return Err(AssemblyError::new(
                format!("`{comp}` ({}) has no port `{port}`", info.type_name),
                span,
            )
            .help(format!("its ports are: {}", info.port_names())));
        };
        Ok((inst, p))
    };
    let mut pairs = Vec::new();
    for conn in &spec.connections {
        let ends = [
            resolve(&conn.a, &conn.a_span)?,
            resolve(&conn.b, &conn.b_span)?,
        ];
        // A read-only port on a multiport would be one more sub-port of it, of no flow, which
        // changes how the multiport shares its impedance: refused, with what to do instead.
        for k in 0..2 {
            let (multi, read) = (ends[k], ends[1 - k]);
            if infos[multi.0].ports[multi.1].multi
                && infos[read.0].ports[read.1].role == PortRole::Read
            {
                let (m, r) = if k == 0 {
                    (&conn.a, &conn.b)
                } else {
                    (&conn.b, &conn.a)
                };
                return Err(AssemblyError::new(
                    format!(
                        "read-only port `{r}` cannot be connected to multiport `{m}`: it would \
                         be one more port of `{m}`, of no flow, and change how it shares its \
                         impedance"
                    ),
                    if k == 0 { &conn.b_span } else { &conn.a_span },
                )
                .help(format!(
                    "connect `{r}` to the port of a component joined to `{m}`, or record \
                     `{}`'s own variables",
                    m.split('.').next().unwrap_or(m)
                )));
            }
        }
        let mut ids = [0usize; 2];
        for (k, (inst, port)) in ends.into_iter().enumerate() {
            let pspec = &infos[inst].ports[port];
            ids[k] = if pspec.multi {
                slots.push(Slot {
                    instance: inst,
                    port,
                });
                multi_slots[inst][port].push(slots.len() - 1);
                slots.len() - 1
            } else {
                *single_slot[inst][port].get_or_insert_with(|| {
                    slots.push(Slot {
                        instance: inst,
                        port,
                    });
                    slots.len() - 1
                })
            };
        }
        let (da, db) = (
            infos[ends[0].0].ports[ends[0].1].domain,
            infos[ends[1].0].ports[ends[1].1].domain,
        );
        if da != db {
            return Err(AssemblyError::new(
                format!(
                    "cannot connect {} port `{}` to {} port `{}`",
                    da.name(),
                    conn.a,
                    db.name(),
                    conn.b
                ),
                &conn.b_span,
            ));
        }
        if ids[0] == ids[1] {
            return Err(AssemblyError::new(
                format!("`{}` is connected to itself", conn.a),
                &conn.a_span,
            ));
        }
        pairs.push((ids, conn));
    }

    // 3. Join slots into nodes, checking the rules as each connection joins two groups.
    let mut uf = UnionFind {
        parent: (0..slots.len()).collect(),
    };
    let slot_name = |s: &Slot| {
        format!(
            "{}.{}",
            spec.instances[s.instance].name, infos[s.instance].ports[s.port].name
        )
    };
    let mut counts: Vec<GroupCount> = slots
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let p = &infos[s.instance].ports[s.port];
            let mut g = GroupCount {
                first: i,
                ..Default::default()
            };
            match (p.role, infos[s.instance].kind) {
                (PortRole::Power, ComponentKind::C) => g.c_power = 1,
                (PortRole::Power, ComponentKind::Q) => g.q_power = 1,
                (PortRole::Power, ComponentKind::S) => g.power_other = 1,
                (PortRole::Read, _) => g.read = 1,
                (PortRole::SignalOut, _) => g.sig_out = 1,
                (PortRole::SignalIn, _) => g.sig_in = 1,
            }
            g
        })
        .collect();
    let mut members: Vec<Vec<usize>> = (0..slots.len()).map(|i| vec![i]).collect();
    for ([a, b], conn) in &pairs {
        let (ra, rb) = (uf.find(*a), uf.find(*b));
        if ra == rb {
            continue;
        }
        let (ga, gb) = (counts[ra], counts[rb]);
        let merged = GroupCount {
            c_power: ga.c_power + gb.c_power,
            q_power: ga.q_power + gb.q_power,
            power_other: ga.power_other + gb.power_other,
            read: ga.read + gb.read,
            sig_out: ga.sig_out + gb.sig_out,
            sig_in: ga.sig_in + gb.sig_in,
            first: ga.first.min(gb.first),
        };
        let names_of = |r: usize, want: ComponentKind, members: &Vec<Vec<usize>>| -> Vec<String> {
            members[r]
                .iter()
                .filter(|&&s| {
                    let sl = &slots[s];
                    infos[sl.instance].ports[sl.port].role == PortRole::Power
                        && infos[sl.instance].kind == want
                })
                .map(|&s| slot_name(&slots[s]))
                .collect()
        };
        let span = conn
            .a_span
            .clone()
            .zip(conn.b_span.clone())
            .map(|(x, y)| x.start.min(y.start)..x.end.max(y.end));
        if merged.c_power > 1 {
            let mut n = names_of(ra, ComponentKind::C, &members);
            n.extend(names_of(rb, ComponentKind::C, &members));
            return Err(AssemblyError::new(format!("C–C connection: {} are both C-type ports on one node", n.join(" and ")), &span)
                .help("put a Q-type component (an orifice, a mass, a valve) between two C-type components"));
        }
        if merged.q_power > 1 {
            let mut n = names_of(ra, ComponentKind::Q, &members);
            n.extend(names_of(rb, ComponentKind::Q, &members));
            return Err(AssemblyError::new(
                format!(
                    "Q–Q connection: {} are both Q-type ports on one node",
                    n.join(" and ")
                ),
                &span,
            )
            .help(
                "put a C-type component (a volume, a line, a spring) between two Q-type components",
            ));
        }
        if merged.sig_out > 1 {
            return Err(AssemblyError::new(
                format!("`{}` ↔ `{}` joins two signal outputs", conn.a, conn.b),
                &span,
            )
            .help("a signal node has exactly one output; use signal.sum to combine signals"));
        }
        uf.parent[rb] = ra;
        counts[ra] = merged;
        let moved = std::mem::take(&mut members[rb]);
        members[ra].extend(moved);
    }

    // 4. One node per group; free nodes for unconnected optional ports.
    let mut nodes = NodeStore::default();
    let mut group_node: HashMap<usize, u32> = HashMap::new();
    let mut slot_node = vec![0u32; slots.len()];
    for s in 0..slots.len() {
        let r = uf.find(s);
        let g = counts[r];
        let domain = infos[slots[s].instance].ports[slots[s].port].domain;
        let id = *group_node.entry(r).or_insert_with(|| match domain {
            Domain::Hydraulic => nodes.add_hydraulic().0,
            Domain::Mechanical => nodes.add_mechanical().0,
            Domain::Signal => nodes.add_signal().0,
        });
        slot_node[s] = id;
        if domain == Domain::Signal && g.sig_out == 0 {
            let sl = &slots[g.first];
            return Err(AssemblyError::new(
                format!(
                    "signal input `{}` is connected, but no signal output drives its node",
                    slot_name(sl)
                ),
                &spec.instances[sl.instance].name_span,
            )
            .help("connect it to a signal output (`comp.out`)"));
        }
        if domain != Domain::Signal && g.c_power + g.q_power + g.power_other == 0 {
            let sl = &slots[g.first];
            return Err(AssemblyError::new(
                format!(
                    "read-only port `{}` is connected only to other read-only ports",
                    slot_name(sl)
                ),
                &spec.instances[sl.instance].name_span,
            )
            .help("connect the sensor to a power port of a component"));
        }
    }

    let mut port_nodes: Vec<Vec<PortNodes>> = Vec::with_capacity(infos.len());
    for (i, info) in infos.iter().enumerate() {
        let mut list = Vec::with_capacity(info.ports.len());
        for (j, p) in info.ports.iter().enumerate() {
            let ids: Vec<u32> = if p.multi {
                multi_slots[i][j].iter().map(|&s| slot_node[s]).collect()
            } else {
                single_slot[i][j]
                    .map(|s| slot_node[s])
                    .into_iter()
                    .collect()
            };
            let unconnected = ids.is_empty();
            let bound = || {
                spec.bound_ports.iter().any(|b| {
                    b.split_once('.')
                        .is_some_and(|(c, q)| c == spec.instances[i].name && q == p.name)
                })
            };
            if unconnected && p.required && p.role != PortRole::SignalOut && !bound() {
                return Err(AssemblyError::new(
                    format!(
                        "port `{}.{}` ({} {}) must be connected",
                        spec.instances[i].name,
                        p.name,
                        info.type_name,
                        p.domain.name()
                    ),
                    &spec.instances[i].name_span,
                )
                .help(p.description.clone()));
            }
            list.push(match p.domain {
                Domain::Hydraulic => PortNodes::Hydraulic(if unconnected {
                    vec![nodes.add_hydraulic()]
                } else {
                    ids.iter()
                        .map(|&n| super::nodes::HydraulicPort(n))
                        .collect()
                }),
                Domain::Mechanical => PortNodes::Mechanical(if unconnected {
                    vec![nodes.add_mechanical()]
                } else {
                    ids.iter()
                        .map(|&n| super::nodes::MechanicalPort(n))
                        .collect()
                }),
                Domain::Signal => PortNodes::Signal(match (unconnected, p.role) {
                    (false, _) => Some(super::nodes::SignalPort(ids[0])),
                    (true, PortRole::SignalOut) => Some(nodes.add_signal()),
                    (true, _) => None,
                }),
            });
        }
        port_nodes.push(list);
    }

    // 4b. Parameters driven by signal outputs.
    let drives = resolve_drives(spec, &by_name, &infos, &port_nodes)?;

    // 5. The instances' metadata, then the order of the signal blocks.
    let mut instances: Vec<InstanceMeta> = spec
        .instances
        .iter()
        .enumerate()
        .map(|(i, inst)| InstanceMeta {
            name: inst.name.clone(),
            info: infos[i].clone(),
            slot: (infos[i].kind, 0),
            place: (0, 0),
            ports: port_nodes[i].clone(),
            params: params[i].clone(),
            substeps: inst.substeps,
        })
        .collect();
    let s_order = sort_signal_blocks(&instances, &drives)?;
    let c_order: Vec<usize> = (0..instances.len())
        .filter(|&i| instances[i].info.kind == ComponentKind::C)
        .collect();
    let q_order: Vec<usize> = (0..instances.len())
        .filter(|&i| instances[i].info.kind == ComponentKind::Q)
        .collect();

    // 6. Create the components stage by stage: a run of consecutive instances of one batching
    // type (plugin types, the hot built-ins) becomes one batch, stepped in one call.
    let mut stages = [
        Stage::new(ComponentKind::S),
        Stage::new(ComponentKind::C),
        Stage::new(ComponentKind::Q),
    ];
    let cannot_create = |i: usize, e: String| {
        AssemblyError::new(
            format!(
                "cannot create `{}` ({}): {e}",
                spec.instances[i].name, infos[i].type_name
            ),
            &spec.instances[i].name_span,
        )
    };
    let setup_of = |i: usize| ComponentSetup {
        name: &spec.instances[i].name,
        info: &infos[i],
        params: &params[i],
        ports: &port_nodes[i],
        dt: spec.dt / spec.instances[i].substeps as f64,
        drives: &drives[i],
    };
    for (stage, order) in stages.iter_mut().zip([s_order, c_order, q_order]) {
        let mut k = 0;
        while k < order.len() {
            let i = order[k];
            let batchable = |j: usize| {
                !spec.unbatched
                    && spec.instances[j].substeps == 1
                    && Arc::ptr_eq(&factories[j], &factories[i])
                    && factories[j].batches_instance(&setup_of(j))
            };
            let mut end = k + 1;
            if batchable(i) {
                while end < order.len() && batchable(order[end]) {
                    end += 1;
                }
            }
            let stepper_index = stage.steppers.len();
            let stepper = if end - k >= 2 {
                let setups: Vec<ComponentSetup<'_>> =
                    order[k..end].iter().map(|&j| setup_of(j)).collect();
                let batch = factories[i]
                    .create_batch(&setups)
                    .map_err(|(m, e)| cannot_create(order[k + m.min(end - k - 1)], e))?;
                Stepper::Batch(batch)
            } else {
                let component = factories[i]
                    .create(&setup_of(i))
                    .map_err(|e| cannot_create(i, e))?;
                match spec.instances[i].substeps {
                    1 => Stepper::Native(component),
                    n => Stepper::Substepped(Box::new(Substepped {
                        component,
                        substeps: n,
                        dt: spec.dt / n as f64,
                    })),
                }
            };
            let first = stage.push(stepper);
            for (m, &j) in order[k..end].iter().enumerate() {
                instances[j].slot = (stage.kind, first + m);
                instances[j].place = (stepper_index, m);
            }
            k = end;
        }
    }
    Ok(Network {
        nodes,
        stages,
        instances,
        dt: spec.dt,
    })
}

/// The signal node driving each parameter of each instance (an empty list for an instance with
/// no driven parameter), after checking every drive.
fn resolve_drives(
    spec: &NetworkSpec,
    by_name: &HashMap<&str, usize>,
    infos: &[Arc<ComponentInfo>],
    port_nodes: &[Vec<PortNodes>],
) -> Result<Vec<Vec<Option<SignalPort>>>, AssemblyError> {
    let mut drives: Vec<Vec<Option<SignalPort>>> = vec![Vec::new(); infos.len()];
    for d in &spec.drives {
        let Some(&inst) = by_name.get(d.component.as_str()) else {
            return Err(AssemblyError::new(
                format!("no component named `{}` to drive", d.component),
                &d.param_span,
            ));
        };
        let info = &infos[inst];
        let name = &spec.instances[inst].name;
        let drivable = info.drivable_param_names();
        let drivable_help = || {
            if drivable.is_empty() {
                format!("{} has no drivable parameters", info.type_name)
            } else {
                format!("drivable parameters of {}: {drivable}", info.type_name)
            }
        };
        let Some((param, pspec)) = info.param(&d.param) else {
            return Err(AssemblyError::new(
                format!(
                    "`{name}` ({}) has no parameter `{}` to drive",
                    info.type_name, d.param
                ),
                &d.param_span,
            )
            .help(drivable_help()));
        };
        if !pspec.drivable {
            return Err(AssemblyError::new(
                format!(
                    "parameter `{}` of `{name}` ({}) cannot be driven by a signal",
                    d.param, info.type_name
                ),
                &d.param_span,
            )
            .help(drivable_help()));
        }
        if let Some((_, _, span)) = spec.instances[inst]
            .params
            .iter()
            .find(|(p, _, _)| *p == d.param)
        {
            return Err(AssemblyError::new(
                format!(
                    "parameter `{}` of `{name}` is both given a value and driven by `{}`",
                    d.param, d.signal
                ),
                if span.is_some() { span } else { &d.param_span },
            )
            .help("a driven parameter takes the signal's value; remove one of the two"));
        }
        let Some((comp, port)) = d.signal.split_once('.') else {
            return Err(AssemblyError::new(
                format!("`{}` is not a signal output reference", d.signal),
                &d.signal_span,
            )
            .help("write `component.port`, e.g. `ramp.out`"));
        };
        let Some(&src) = by_name.get(comp) else {
            return Err(AssemblyError::new(
                format!("no component named `{comp}` to drive `{name}.{}`", d.param),
                &d.signal_span,
            )
            .help(format!(
                "components: {}",
                spec.instances
                    .iter()
                    .map(|i| i.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        };
        let src_info = &infos[src];
        let Some((p, pspec)) = src_info.port(port) else {
            return Err(AssemblyError::new(
                format!("`{comp}` ({}) has no port `{port}`", src_info.type_name),
                &d.signal_span,
            )
            .help(format!("its ports are: {}", src_info.port_names())));
        };
        let node = match (&port_nodes[src][p], pspec.role) {
            (PortNodes::Signal(Some(node)), PortRole::SignalOut) => *node,
            _ => {
                return Err(AssemblyError::new(
                    format!(
                        "`{}` is not a signal output: a parameter is driven by a signal output",
                        d.signal
                    ),
                    &d.signal_span,
                )
                .help(format!(
                    "drive `{name}.{}` from a signal output such as `ramp.out`",
                    d.param
                )));
            }
        };
        let list = &mut drives[inst];
        if list.is_empty() {
            *list = vec![None; info.params.len()];
        }
        if list[param].replace(node).is_some() {
            return Err(AssemblyError::new(
                format!("parameter `{}` of `{name}` is driven twice", d.param),
                &d.param_span,
            ));
        }
    }
    Ok(drives)
}

/// The signal blocks (indices into `instances`) in an order where every block comes after the
/// blocks that feed it; among independent blocks, model order.
fn sort_signal_blocks(
    instances: &[InstanceMeta],
    drives: &[Vec<Option<SignalPort>>],
) -> Result<Vec<usize>, AssemblyError> {
    let s_instances: Vec<usize> = (0..instances.len())
        .filter(|&i| instances[i].info.kind == ComponentKind::S)
        .collect();
    let n = s_instances.len();
    let mut driver: HashMap<u32, usize> = HashMap::new(); // signal node → S index driving it
    for (k, &i) in s_instances.iter().enumerate() {
        let m = &instances[i];
        for (p, nodes) in m.info.ports.iter().zip(&m.ports) {
            if let (PortRole::SignalOut, PortNodes::Signal(Some(s))) = (p.role, nodes) {
                driver.insert(s.0, k);
            }
        }
    }
    let mut indegree = vec![0usize; n];
    let mut edges: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (k, &i) in s_instances.iter().enumerate() {
        let m = &instances[i];
        for (p, nodes) in m.info.ports.iter().zip(&m.ports) {
            if let (PortRole::SignalIn, PortNodes::Signal(Some(s))) = (p.role, nodes) {
                if let Some(&from) = driver.get(&s.0) {
                    edges[from].push(k);
                    indegree[k] += 1;
                }
            }
        }
        // A signal block with a driven parameter runs after the block driving it.
        for s in drives[i].iter().flatten() {
            if let Some(&from) = driver.get(&s.0) {
                edges[from].push(k);
                indegree[k] += 1;
            }
        }
    }
    let mut ready: Vec<usize> = (0..n).rev().filter(|&k| indegree[k] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while let Some(k) = ready.pop() {
        order.push(k);
        for &to in edges[k].iter().rev() {
            indegree[to] -= 1;
            if indegree[to] == 0 {
                ready.push(to);
            }
        }
    }
    if order.len() < n {
        let left: Vec<usize> = (0..n).filter(|&k| indegree[k] > 0).collect();
        return Err(signal_loop_error(instances, &s_instances, &edges, &left));
    }
    Ok(order.into_iter().map(|k| s_instances[k]).collect())
}

/// The error of signal blocks that feed each other: one loop among the blocks `left` unsorted
/// (`a → b → a`), the others waiting on it, and advice that fits what is in the loop.
fn signal_loop_error(
    instances: &[InstanceMeta],
    s_instances: &[usize],
    edges: &[Vec<usize>],
    left: &[usize],
) -> AssemblyError {
    // Every unsorted block has an unsorted block feeding it: walking back from one, a block
    // repeats, and the walk between its two visits is a loop.
    let mut feeder = vec![None; edges.len()];
    for &from in left {
        for &to in &edges[from] {
            if left.contains(&to) {
                feeder[to] = Some(from);
            }
        }
    }
    let mut walk = vec![left[0]];
    while let Some(prev) = feeder[walk[walk.len() - 1]] {
        if let Some(at) = walk.iter().position(|&k| k == prev) {
            walk.drain(..at);
            break;
        }
        walk.push(prev);
    }
    walk.reverse();
    let meta = |k: usize| &instances[s_instances[k]];
    let mut cycle: Vec<&str> = walk.iter().map(|&k| meta(k).name.as_str()).collect();
    cycle.push(cycle[0]);
    let mut message = format!(
        "algebraic loop among signal blocks: {} (each needs the other's output of the same step)",
        cycle.join(" → ")
    );
    let waiting: Vec<&str> = left
        .iter()
        .filter(|k| !walk.contains(k))
        .map(|&k| meta(k).name.as_str())
        .collect();
    if !waiting.is_empty() {
        message += &format!("; waiting on it: {}", waiting.join(", "));
    }
    let filters: Vec<String> = walk
        .iter()
        .map(|&k| meta(k))
        .filter(|m| m.info.type_name == "signal.low_pass")
        .map(|m| format!("`{}`", m.name))
        .collect();
    let why = if filters.is_empty() {
        "no signal block breaks a loop: every one, a signal.low_pass too, passes its input on \
         within the step"
            .to_string()
    } else {
        format!(
            "the low-pass {} in the loop does not break it: a signal block, a filter too, passes \
             its input on within the step",
            filters.join(", ")
        )
    };
    AssemblyError::new(message, &None).help(format!(
        "{why}; close the feedback through the network instead (drive a component and read a \
         sensor of its node back, e.g. mechanical.position_sensor: sensors see the last step's \
         values)"
    ))
}
