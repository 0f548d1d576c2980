//! The recorder: chosen variables stored every k-th step, in memory or streamed to
//! `timeseries.csv` block by block ([`Recorder::stream_to`]).

use super::assembly::{BoundVariable, Network};
use super::component::PortNodes;
use super::metadata::{port_variables, Domain};
use crate::results::TimeseriesStream;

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

/// Writes `value` into the node field `probe` names (a host setting an input, as an FMU's
/// importer does); a component variable cannot be written, and is left as it is (false).
pub fn write_probe(network: &mut Network, probe: &Probe, value: f64) -> bool {
    let nodes = &mut network.nodes;
    match *probe {
        Probe::Hydraulic { node, field } => {
            let n = &mut nodes.hydraulic[node as usize];
            *[&mut n.p, &mut n.q, &mut n.c, &mut n.zc][field as usize] = value;
        }
        Probe::Mechanical { node, field } => {
            let n = &mut nodes.mechanical[node as usize];
            *[&mut n.f, &mut n.v, &mut n.x, &mut n.c, &mut n.zc][field as usize] = value;
        }
        Probe::Signal { node } => nodes.signal[node as usize] = value,
        Probe::Variable(_) => return false,
    }
    true
}

/// Recorded time series: one row per recorded step, time first.
///
/// A recorder that streams ([`Recorder::stream_to`]) keeps only its last rows here: the first
/// [`Recording::streamed_rows`] rows are in the stream's file, and the columns the analysis
/// needs whole are kept apart ([`Recorder::whole_column`]).
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Column names, `time_s` first.
    pub names: Vec<String>,
    /// Row-major values, `names.len()` per row.
    pub data: Vec<f64>,
    /// Rows recorded before those in `data` (written to a stream; 0 without one).
    pub streamed_rows: u64,
}

impl Recording {
    /// Number of rows in memory (in `data`).
    pub fn rows(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }
    /// Rows recorded in all, streamed ones included.
    pub fn total_rows(&self) -> u64 {
        self.streamed_rows + self.rows() as u64
    }
    /// One column by index (the rows in memory).
    pub fn column(&self, j: usize) -> Vec<f64> {
        let w = self.names.len();
        self.data.chunks_exact(w).map(|r| r[j]).collect()
    }
    /// One column by name (the rows in memory).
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
#[derive(Debug)]
pub struct Recorder {
    /// Probes in column order (after time).
    pub probes: Vec<Probe>,
    /// Record every this many steps.
    pub every: u64,
    /// What was recorded.
    pub recording: Recording,
    /// Where rows go when `recording.data` is full (none: every row stays in memory).
    stream: Option<TimeseriesStream>,
    /// Columns kept whole while streaming: (column index, every value so far).
    whole: Vec<(usize, Vec<f64>)>,
    /// Columns to keep whole once streaming starts.
    keep: Vec<usize>,
    /// Values `recording.data` holds before it goes to the stream.
    block_values: usize,
    /// The stream stopped taking rows (its writer failed; `finish_stream` says why).
    stream_failed: bool,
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
                streamed_rows: 0,
            },
            stream: None,
            whole: Vec::new(),
            keep: Vec::new(),
            block_values: usize::MAX,
            stream_failed: false,
        }
    }

    /// The most values reserved up front (64 MiB).
    pub const RESERVE_LIMIT: usize = 1 << 23;

    /// Keeps column `name` whole in memory also when the recorder streams (the analysis's tool
    /// stress and the time). Setup-time call. Unknown names are ignored.
    pub fn keep_whole(&mut self, name: &str) {
        if let Some(j) = self.recording.names.iter().position(|n| n == name) {
            if !self.keep.contains(&j) {
                self.keep.push(j);
            }
        }
    }

    /// From now on, hands every full block of rows to `stream` and keeps in memory only the
    /// block being filled and the columns marked by [`Recorder::keep_whole`] (and time). Rows
    /// already recorded stay in memory until the first block goes. Setup-time call.
    pub fn stream_to(&mut self, stream: TimeseriesStream, block_values: usize) {
        let width = self.recording.names.len().max(1);
        // At least one row a block.
        self.block_values = block_values.max(width);
        let data = &mut self.recording.data;
        data.reserve(self.block_values.saturating_sub(data.len()));
        // Time goes with any column kept whole (an analysis reads them against it).
        if !self.keep.is_empty() && !self.keep.contains(&0) {
            self.keep.insert(0, 0);
        }
        if !self.whole.is_empty() {
            // Restored from a restart file: the columns hold every row so far.
            self.stream = Some(stream);
            return;
        }
        let rows = self.recording.rows();
        self.whole = self
            .keep
            .iter()
            .map(|&j| {
                let mut col = Vec::with_capacity(rows);
                col.extend(self.recording.data.chunks_exact(width).map(|r| r[j]));
                (j, col)
            })
            .collect();
        self.stream = Some(stream);
    }

    /// True when rows go to a stream.
    pub fn streams(&self) -> bool {
        self.stream.is_some()
    }

    /// Column `name` over the whole run: the rows in memory, or, for a streaming recorder, the
    /// column kept whole ([`Recorder::keep_whole`]; `None` for one that is not).
    pub fn whole_column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.recording.names.iter().position(|n| n == name)?;
        if self.stream.is_none() && self.recording.streamed_rows == 0 {
            return Some(self.recording.column(j));
        }
        self.whole
            .iter()
            .find(|(k, _)| *k == j)
            .map(|(_, col)| col.clone())
    }

    /// Writes the rows still in memory to the stream and completes its file (none: nothing to
    /// do). The rows stay in memory (the last row for the final values). The error of a stream
    /// that could not be written names the file.
    pub fn finish_stream(&mut self) -> std::io::Result<()> {
        match self.stream.take() {
            Some(s) if self.stream_failed => s.finish(&[]).and(Err(std::io::Error::other(
                "timeseries.csv: the writer stopped",
            ))),
            Some(s) => s.finish(&self.recording.data),
            None => Ok(()),
        }
    }

    /// The state the restart files keep: rows streamed, the rows in memory, the whole columns.
    pub(crate) fn checkpoint(&mut self, s: &mut crate::checkpoint::StateVisitor<'_>) {
        let rec = &mut self.recording;
        s.section(&format!("recording of {}", rec.names.join(",")));
        s.u64(&mut rec.streamed_rows);
        s.vec_f64(&mut rec.data);
        if s.is_restoring()
            && !rec.names.is_empty()
            && !rec.data.len().is_multiple_of(rec.names.len())
        {
            s.fail("the recording is not whole rows");
        }
        let mut n = self.whole.len();
        s.usize(&mut n);
        if s.is_restoring() {
            if n > rec.names.len() {
                s.fail("more whole columns than columns");
                return;
            }
            self.whole.resize_with(n, Default::default);
        }
        for (j, col) in &mut self.whole {
            s.usize(j);
            s.vec_f64(col);
        }
    }

    /// Appends one row at `time`.
    #[inline]
    pub fn record(&mut self, time: f64, network: &Network) {
        let width = self.recording.names.len();
        if self.recording.data.len() + width > self.block_values {
            self.hand_over_block();
        }
        self.recording.data.push(time);
        for p in &self.probes {
            self.recording.data.push(read_probe(network, p));
        }
        if self.stream.is_some() {
            let row = &self.recording.data[self.recording.data.len() - width..];
            for (j, col) in &mut self.whole {
                col.push(row[*j]);
            }
        }
    }

    /// The full block goes to the stream (rows are dropped once it has failed).
    #[cold]
    fn hand_over_block(&mut self) {
        let rows = self.recording.rows() as u64;
        if let Some(stream) = &mut self.stream {
            if !self.stream_failed && !stream.write_block(&mut self.recording.data) {
                self.stream_failed = true;
            }
            self.recording.data.clear();
            self.recording.streamed_rows += rows;
        }
    }
}
