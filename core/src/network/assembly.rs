//! Assembly: from a list of instances and connections to a runnable [`Network`].
//!
//! Connection rules (DOMAIN.md §2): a power node joins at most one C-type and one Q-type power
//! port of one domain (plus any number of read-only sensor ports); C–C and Q–Q are refused; a
//! signal node has exactly one output; required ports must be connected. S-type components are
//! sorted so every signal block runs after the blocks that feed it.

use std::collections::HashMap;
use std::ops::Range;

use super::component::{Component, ComponentSetup, ParamValue, PortNodes};
use super::metadata::{ComponentInfo, ComponentKind, Domain, ParamDefault, PortRole};
use super::nodes::{NodeStore, SignalPort};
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
    /// Parameters driven by signals.
    pub drives: Vec<DriveSpec>,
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
    /// Type metadata.
    pub info: &'static ComponentInfo,
    /// Which list the instance is in, and where.
    pub slot: (ComponentKind, usize),
    /// Port nodes in the order of `info.ports`.
    pub ports: Vec<PortNodes>,
    /// Parameter values in the order of `info.params`.
    pub params: Vec<ParamValue>,
}

/// An assembled network: node storage and the instances in step order.
pub struct Network {
    /// Node data.
    pub nodes: NodeStore,
    /// Signal components in topological order.
    pub s: Vec<Box<dyn Component>>,
    /// C-type components.
    pub c: Vec<Box<dyn Component>>,
    /// Q-type components.
    pub q: Vec<Box<dyn Component>>,
    /// Instance metadata, in model order.
    pub instances: Vec<InstanceMeta>,
    /// Time step [s].
    pub dt: f64,
    /// The indices of `s`, `c` and `q` the scheduler calls each step, in order: all of them
    /// except the members of plugin batches, which their batch's first instance steps
    /// ([`crate::plugin::batch_plugin_runs`]).
    pub stepped: [Vec<u32>; 3],
}

impl Network {
    /// The instance called `name`.
    pub fn instance(&self, name: &str) -> Option<&InstanceMeta> {
        self.instances.iter().find(|i| i.name == name)
    }
    /// The component behind an instance.
    pub fn component(&self, meta: &InstanceMeta) -> &dyn Component {
        let (kind, i) = meta.slot;
        match kind {
            ComponentKind::S => self.s[i].as_ref(),
            ComponentKind::C => self.c[i].as_ref(),
            ComponentKind::Q => self.q[i].as_ref(),
        }
    }
    /// Notes the components have for the user (rounded delays and the like).
    pub fn notes(&self) -> Vec<String> {
        self.instances
            .iter()
            .flat_map(|m| {
                self.component(m)
                    .notes()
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
        .zip(info.params)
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
    let mut infos = Vec::new();
    let mut factories = Vec::new();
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
            .help(format!("known types: {}", registry.type_names())));
        };
        params.push(check_params(inst, reg.info)?);
        infos.push(reg.info);
        factories.push(&reg.factory);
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
        let info = infos[inst];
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
            if unconnected && p.required && p.role != PortRole::SignalOut {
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
                .help(p.description));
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

    // 5. Create the components.
    let mut net = Network {
        nodes,
        s: Vec::new(),
        c: Vec::new(),
        q: Vec::new(),
        instances: Vec::new(),
        dt: spec.dt,
        stepped: Default::default(),
    };
    let mut s_of_instance = Vec::new();
    for (i, inst) in spec.instances.iter().enumerate() {
        let setup = ComponentSetup {
            name: &inst.name,
            info: infos[i],
            params: &params[i],
            ports: &port_nodes[i],
            dt: spec.dt,
            drives: &drives[i],
        };
        let comp = factories[i].create(&setup).map_err(|e| {
            AssemblyError::new(
                format!(
                    "cannot create `{}` ({}): {e}",
                    inst.name, infos[i].type_name
                ),
                &inst.name_span,
            )
        })?;
        let list = match infos[i].kind {
            ComponentKind::S => &mut net.s,
            ComponentKind::C => &mut net.c,
            ComponentKind::Q => &mut net.q,
        };
        list.push(comp);
        let slot = (infos[i].kind, list.len() - 1);
        if infos[i].kind == ComponentKind::S {
            s_of_instance.push(i);
        }
        net.instances.push(InstanceMeta {
            name: inst.name.clone(),
            info: infos[i],
            slot,
            ports: port_nodes[i].clone(),
            params: params[i].clone(),
        });
    }

    // 6. Topological order of the signal blocks.
    sort_signal_blocks(&mut net, &s_of_instance, &drives)?;

    // 7. Consecutive instances of one plugin type step in one plugin call (same order).
    let lists = [&mut net.s, &mut net.c, &mut net.q];
    for (stepped, list) in net.stepped.iter_mut().zip(lists) {
        *stepped = crate::plugin::batch_plugin_runs(list);
    }
    Ok(net)
}

/// The signal node driving each parameter of each instance (an empty list for an instance with
/// no driven parameter), after checking every drive.
fn resolve_drives(
    spec: &NetworkSpec,
    by_name: &HashMap<&str, usize>,
    infos: &[&'static ComponentInfo],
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
        let info = infos[inst];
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
        let src_info = infos[src];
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

fn sort_signal_blocks(
    net: &mut Network,
    s_instances: &[usize],
    drives: &[Vec<Option<SignalPort>>],
) -> Result<(), AssemblyError> {
    let n = s_instances.len();
    let mut driver: HashMap<u32, usize> = HashMap::new(); // signal node → S index driving it
    for (k, &i) in s_instances.iter().enumerate() {
        let m = &net.instances[i];
        for (p, nodes) in m.info.ports.iter().zip(&m.ports) {
            if let (PortRole::SignalOut, PortNodes::Signal(Some(s))) = (p.role, nodes) {
                driver.insert(s.0, k);
            }
        }
    }
    let mut indegree = vec![0usize; n];
    let mut edges: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (k, &i) in s_instances.iter().enumerate() {
        let m = &net.instances[i];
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
        let names: Vec<&str> = (0..n)
            .filter(|&k| indegree[k] > 0)
            .map(|k| net.instances[s_instances[k]].name.as_str())
            .collect();
        return Err(AssemblyError::new(
            format!("algebraic loop among signal blocks: {}", names.join(", ")),
            &None,
        )
        .help("break the loop with a dynamic block such as signal.low_pass"));
    }
    // Reorder net.s and fix the slots.
    let mut old: Vec<Option<Box<dyn Component>>> =
        std::mem::take(&mut net.s).into_iter().map(Some).collect();
    for (new_pos, &k) in order.iter().enumerate() {
        net.s.push(old[k].take().expect("each block once"));
        net.instances[s_instances[k]].slot = (ComponentKind::S, new_pos);
    }
    Ok(())
}
