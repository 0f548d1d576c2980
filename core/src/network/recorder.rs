//! The recorder: chosen variables stored every k-th step into preallocated memory.

use super::assembly::{BoundVariable, Network};
use super::component::PortNodes;
use super::metadata::{port_variables, Domain};

/// Where a recorded value comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Probe {
    /// A hydraulic node field: 0 p, 1 q, 2 c, 3 zc.
    Hydraulic { node: u32, field: u8 },
    /// A mechanical node field: 0 f, 1 v, 2 x, 3 c, 4 zc.
    Mechanical { node: u32, field: u8 },
    /// A signal node.
    Signal { node: u32 },
    /// A component variable, bound by name when the probe was resolved.
    Variable(BoundVariable),
}

/// Error resolving a record name.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{message}")]
pub struct ProbeError {
    /// What is wrong.
    pub message: String,
    /// What names would work.
    pub help: String,
}

/// Resolves `comp.variable`, `comp.port` (signal ports) or `comp.port.variable` in a network.
pub fn resolve_probe(network: &Network, name: &str) -> Result<Probe, ProbeError> {
    let parts: Vec<&str> = name.split('.').collect();
    let Some(meta) = network.instance(parts[0]) else {
        return Err(ProbeError {
            message: format!("cannot record `{name}`: no component named `{}`", parts[0]),
            help: format!(
                "components: {}",
                network
                    .instances
                    .iter()
                    .map(|m| m.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    };
    let info = &meta.info;
    let available = || {
        let mut names: Vec<String> = info
            .variables
            .iter()
            .map(|v| format!("{}.{}", meta.name, v.name))
            .collect();
        for p in info.ports.iter() {
            for v in port_variables(p.domain) {
                if p.domain == Domain::Signal {
                    names.push(format!("{}.{}", meta.name, p.name));
                } else {
                    names.push(format!("{}.{}.{}", meta.name, p.name, v.name));
                }
            }
        }
        format!("recordable: {}", names.join(", "))
    };
    let port_probe = |port: &str, var: Option<&str>| -> Option<Probe> {
        let (j, p) = info.port(port)?;
        let field = match var {
            None if p.domain == Domain::Signal => 0,
            None => return None,
            Some(v) => port_variables(p.domain).iter().position(|s| s.name == v)? as u8,
        };
        match &meta.ports[j] {
            PortNodes::Hydraulic(n) if n.len() == 1 => Some(Probe::Hydraulic {
                node: n[0].0,
                field,
            }),
            PortNodes::Mechanical(n) if n.len() == 1 => Some(Probe::Mechanical {
                node: n[0].0,
                field,
            }),
            PortNodes::Signal(Some(s)) => Some(Probe::Signal { node: s.0 }),
            _ => None,
        }
    };
    let probe = match parts.len() {
        2 => match info.variable(parts[1]) {
            Some(_) => match network.bind_variable(meta, parts[1]) {
                Some(bound) => Some(Probe::Variable(bound)),
                None => {
                    return Err(ProbeError {
                        message: format!(
                            "cannot record `{name}`: `{}` ({}) declares the variable but does \
                             not provide it",
                            meta.name, info.type_name
                        ),
                        help: "this is a defect of the component type; report it to its author"
                            .into(),
                    })
                }
            },
            None => port_probe(parts[1], None),
        },
        3 => port_probe(parts[1], Some(parts[2])),
        _ => None,
    };
    probe.ok_or_else(|| ProbeError {
        message: format!("cannot record `{name}`"),
        help: available(),
    })
}

/// Reads a probe's current value.
#[inline]
pub fn read_probe(network: &Network, probe: &Probe) -> f64 {
    let nodes = &network.nodes;
    match *probe {
        Probe::Hydraulic { node, field } => {
            let n = &nodes.hydraulic[node as usize];
            [n.p, n.q, n.c, n.zc][field as usize]
        }
        Probe::Mechanical { node, field } => {
            let n = &nodes.mechanical[node as usize];
            [n.f, n.v, n.x, n.c, n.zc][field as usize]
        }
        Probe::Signal { node } => nodes.signal[node as usize],
        Probe::Variable(v) => network.read_variable(&v),
    }
}

/// Recorded time series: one row per recorded step, time first.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Column names, `time_s` first.
    pub names: Vec<String>,
    /// Row-major values, `names.len()` per row.
    pub data: Vec<f64>,
}

impl Recording {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }
    /// One column by index.
    pub fn column(&self, j: usize) -> Vec<f64> {
        let w = self.names.len();
        self.data.chunks_exact(w).map(|r| r[j]).collect()
    }
    /// One column by name.
    pub fn column_by_name(&self, name: &str) -> Option<Vec<f64>> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.column(j))
    }
    /// The last row.
    pub fn last_row(&self) -> Option<&[f64]> {
        let w = self.names.len();
        if w == 0 || self.data.len() < w {
            None
        } else {
            Some(&self.data[self.data.len() - w..])
        }
    }
}

/// Records probes every `every` steps.
#[derive(Clone, Debug)]
pub struct Recorder {
    /// Probes in column order (after time).
    pub probes: Vec<Probe>,
    /// Record every this many steps.
    pub every: u64,
    /// What was recorded.
    pub recording: Recording,
}

impl Recorder {
    /// A recorder for named probes, with room for `expected_rows` rows — or for as many as
    /// [`Recorder::RESERVE_LIMIT`] values, when that is less: a long run (a stop time of 1e9 s)
    /// grows its recording as rows arrive instead of asking for all of it up front.
    pub fn new(names: Vec<String>, probes: Vec<Probe>, every: u64, expected_rows: usize) -> Self {
        let mut all = vec!["time_s".to_string()];
        all.extend(names);
        let width = all.len();
        let reserved = width.saturating_mul(expected_rows).min(Self::RESERVE_LIMIT);
        Recorder {
            probes,
            every: every.max(1),
            recording: Recording {
                names: all,
                data: Vec::with_capacity(reserved),
            },
        }
    }

    /// The most values reserved up front (64 MiB).
    pub const RESERVE_LIMIT: usize = 1 << 23;
    /// Appends one row at `time`.
    #[inline]
    pub fn record(&mut self, time: f64, network: &Network) {
        self.recording.data.push(time);
        for p in &self.probes {
            self.recording.data.push(read_probe(network, p));
        }
    }
}
