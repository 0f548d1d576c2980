//! What crosses a coupling every network step, as two flat vectors of numbers (book:
//! theory/coupling.md#the-exchange-vectors): the network's side (`c`, `Zc`, signals) into the
//! structure, the structure's answer (flows, pressures, velocities, forces, positions, signals)
//! back. The in-process [`Coupler`](super::Coupler) and the remote link
//! ([`super::remote`]) move the same vectors, so they compute the same numbers.

use super::plan::Coupling;
use crate::network::Nodes;

/// Which way a quantity goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From the network to the structure.
    ToStructure,
    /// From the structure to the network.
    ToNetwork,
}

/// One exchanged number of the layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Quantity {
    /// The coupling's name.
    pub coupling: String,
    /// The coupling's kind (`cavity`, `mechanical`, `signal`, `node_force`, `node_velocity`,
    /// `surface_pressure`).
    pub kind: &'static str,
    /// The quantity (`c`, `Zc`, `q`, `p`, `v`, `F`, `x`, `value`, `scale`).
    pub name: &'static str,
    /// Its SI unit (`1` for a pure number).
    pub unit: &'static str,
    /// Which way it goes.
    pub direction: Direction,
}

/// The numbers one coupling exchanges: `(name, unit)` into the structure, then back.
type Slots = (
    &'static [(&'static str, &'static str)],
    &'static [(&'static str, &'static str)],
);

fn slots(c: &Coupling) -> (&'static str, Slots) {
    match c {
        Coupling::Cavity { .. } => (
            "cavity",
            (
                &[("c", "Pa"), ("Zc", "Pa·s/m³")],
                &[("q", "m³/s"), ("p", "Pa")],
            ),
        ),
        Coupling::Mechanical { .. } => (
            "mechanical",
            (
                &[("c", "N"), ("Zc", "N·s/m")],
                &[("v", "m/s"), ("F", "N"), ("x", "m")],
            ),
        ),
        Coupling::Signal { .. } => ("signal", (&[], &[("value", "SI")])),
        Coupling::NodeForce { .. } => ("node_force", (&[("scale", "1")], &[])),
        Coupling::NodeVelocity { .. } => ("node_velocity", (&[("scale", "1")], &[])),
        Coupling::SurfacePressure { .. } => ("surface_pressure", (&[("value", "SI")], &[])),
    }
}

/// The exchanged quantities of a list of couplings, in order: every coupling's numbers into the
/// structure in [`Direction::ToStructure`] order, and its numbers back.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExchangeLayout {
    /// Every quantity, coupling by coupling (both directions mixed, in coupling order).
    pub quantities: Vec<Quantity>,
}

impl ExchangeLayout {
    /// The layout of `couplings`.
    pub fn of(couplings: &[Coupling]) -> Self {
        let mut quantities = Vec::new();
        for c in couplings {
            let (kind, (to_structure, to_network)) = slots(c);
            for (direction, list) in [
                (Direction::ToStructure, to_structure),
                (Direction::ToNetwork, to_network),
            ] {
                for &(name, unit) in list {
                    quantities.push(Quantity {
                        coupling: c.name().to_string(),
                        kind,
                        name,
                        unit,
                        direction,
                    });
                }
            }
        }
        ExchangeLayout { quantities }
    }

    /// Numbers per exchange from the network to the structure.
    pub fn to_structure(&self) -> usize {
        self.count(Direction::ToStructure)
    }

    /// Numbers per exchange from the structure to the network.
    pub fn to_network(&self) -> usize {
        self.count(Direction::ToNetwork)
    }

    fn count(&self, d: Direction) -> usize {
        self.quantities.iter().filter(|q| q.direction == d).count()
    }
}

/// The network's end of the couplings: reads the coupled nodes into the vector the structure
/// takes, and writes the structure's answer into the nodes (no arithmetic, so every link
/// computes the same numbers).
#[derive(Clone, Debug)]
pub struct NetworkPorts {
    couplings: Vec<Coupling>,
}

impl NetworkPorts {
    /// The network ends of `couplings`.
    pub fn new(couplings: Vec<Coupling>) -> Self {
        NetworkPorts { couplings }
    }

    /// The couplings.
    pub fn couplings(&self) -> &[Coupling] {
        &self.couplings
    }

    /// Fills `to_structure` (length [`ExchangeLayout::to_structure`]) from the nodes after the
    /// network's C stage. No allocation.
    #[inline]
    pub fn gather(&self, nodes: &Nodes<'_>, to_structure: &mut [f64]) {
        let mut i = 0;
        for c in &self.couplings {
            match c {
                Coupling::Cavity { wall, .. } => {
                    let n = &nodes[*wall];
                    to_structure[i] = n.c;
                    to_structure[i + 1] = n.zc;
                    i += 2;
                }
                Coupling::Mechanical { port, .. } => {
                    let n = &nodes[*port];
                    to_structure[i] = n.c;
                    to_structure[i + 1] = n.zc;
                    i += 2;
                }
                Coupling::NodeForce { signal, .. }
                | Coupling::NodeVelocity { signal, .. }
                | Coupling::SurfacePressure { signal, .. } => {
                    to_structure[i] = nodes[*signal];
                    i += 1;
                }
                Coupling::Signal { .. } => {}
            }
        }
    }

    /// Writes `to_network` (length [`ExchangeLayout::to_network`]) into the nodes, as the
    /// structure's Q side of every coupled port. No allocation.
    #[inline]
    pub fn scatter(&self, to_network: &[f64], nodes: &mut Nodes<'_>) {
        let mut i = 0;
        for c in &self.couplings {
            match c {
                Coupling::Cavity { wall, .. } => {
                    let n = &mut nodes[*wall];
                    n.q = to_network[i];
                    n.p = to_network[i + 1];
                    i += 2;
                }
                Coupling::Mechanical { port, .. } => {
                    let n = &mut nodes[*port];
                    n.v = to_network[i];
                    n.f = to_network[i + 1];
                    n.x = to_network[i + 2];
                    i += 3;
                }
                Coupling::Signal { out, .. } => {
                    nodes[*out] = to_network[i];
                    i += 1;
                }
                Coupling::NodeForce { .. }
                | Coupling::NodeVelocity { .. }
                | Coupling::SurfacePressure { .. } => {}
            }
        }
    }

    /// Writes the structure's answer `to_network` to a step `L ≥ 1` steps after the one it
    /// answers, whose network numbers were `sent`: as the far end of a lossless line of `L`
    /// steps. The wave the structure sent, `w = p + Zc·q` with the `Zc` it saw, arrives now; the
    /// flow written is the one for which the port's current `c`, `Zc` give that wave,
    /// `q' = (w − c)/(2·Zc)`, `p' = c + Zc·q'` (the same for `F`, `v` of a mechanical port), so
    /// the C side scatters the wave the structure sent and no energy is made (book:
    /// theory/coupling.md#exchange-lag). Positions and signals arrive as they were. No allocation.
    #[inline]
    pub fn scatter_lagged(&self, to_network: &[f64], sent: &[f64], nodes: &mut Nodes<'_>) {
        let (mut i, mut o) = (0, 0);
        for c in &self.couplings {
            match c {
                Coupling::Cavity { wall, .. } => {
                    let (q, p, zc_then) = (to_network[o], to_network[o + 1], sent[i + 1]);
                    let n = &mut nodes[*wall];
                    let w = p + zc_then * q;
                    n.q = (w - n.c) / (2.0 * n.zc);
                    n.p = n.c + n.zc * n.q;
                    i += 2;
                    o += 2;
                }
                Coupling::Mechanical { port, .. } => {
                    let (v, f, x, zc_then) = (
                        to_network[o],
                        to_network[o + 1],
                        to_network[o + 2],
                        sent[i + 1],
                    );
                    let n = &mut nodes[*port];
                    let w = f + zc_then * v;
                    n.v = (w - n.c) / (2.0 * n.zc);
                    n.f = n.c + n.zc * n.v;
                    n.x = x;
                    i += 2;
                    o += 3;
                }
                Coupling::Signal { out, .. } => {
                    nodes[*out] = to_network[o];
                    o += 1;
                }
                Coupling::NodeForce { .. }
                | Coupling::NodeVelocity { .. }
                | Coupling::SurfacePressure { .. } => i += 1,
            }
        }
    }
}

/// The exchanges of the last `L + 1` network steps, for a coupling whose answers arrive `L`
/// steps late: slot `n mod (L+1)` holds step `n`'s numbers both ways.
#[derive(Clone, Debug)]
pub struct ExchangeRing {
    lag: usize,
    to_structure: Vec<f64>,
    to_network: Vec<f64>,
    n_in: usize,
    n_out: usize,
}

impl ExchangeRing {
    /// A ring for `layout` and a lag of `lag` steps (checked by the model: at most
    /// `MAX_EXCHANGE_LAG_STEPS`).
    pub fn new(layout: &ExchangeLayout, lag: u32) -> Self {
        let (n_in, n_out) = (layout.to_structure(), layout.to_network());
        let slots = lag as usize + 1;
        ExchangeRing {
            lag: lag as usize,
            to_structure: vec![0.0; slots * n_in],
            to_network: vec![0.0; slots * n_out],
            n_in,
            n_out,
        }
    }

    /// Saves or restores the ring (the answers still on their way).
    pub fn checkpoint(&mut self, s: &mut crate::checkpoint::StateVisitor<'_>) {
        s.section("exchange lag");
        s.f64s(&mut self.to_structure);
        s.f64s(&mut self.to_network);
    }

    /// The lag in network steps.
    pub fn lag(&self) -> u64 {
        self.lag as u64
    }

    fn slot(&self, step: u64) -> usize {
        (step % (self.lag as u64 + 1)) as usize
    }

    /// Step `step`'s network numbers.
    pub fn sent_mut(&mut self, step: u64) -> &mut [f64] {
        let s = self.slot(step) * self.n_in;
        &mut self.to_structure[s..s + self.n_in]
    }

    /// Step `step`'s network numbers and the structure's answer to them, for writing it.
    pub fn both_mut(&mut self, step: u64) -> (&[f64], &mut [f64]) {
        let (a, b) = (self.slot(step) * self.n_in, self.slot(step) * self.n_out);
        (
            &self.to_structure[a..a + self.n_in],
            &mut self.to_network[b..b + self.n_out],
        )
    }

    /// Step `step`'s numbers both ways.
    pub fn both(&self, step: u64) -> (&[f64], &[f64]) {
        let (a, b) = (self.slot(step) * self.n_in, self.slot(step) * self.n_out);
        (
            &self.to_structure[a..a + self.n_in],
            &self.to_network[b..b + self.n_out],
        )
    }

    /// Writes into the nodes at step `step` the answer due then: the one to step `step − L`
    /// ([`NetworkPorts::scatter_lagged`]); with no lag the answer as it is
    /// ([`NetworkPorts::scatter`]). Before step `L` nothing is due and the nodes keep their
    /// start values.
    #[inline]
    pub fn deliver(&self, ports: &NetworkPorts, step: u64, nodes: &mut Nodes<'_>) {
        if self.lag == 0 {
            ports.scatter(self.both(step).1, nodes);
        } else if step >= self.lag as u64 {
            let (sent, answer) = self.both(step - self.lag as u64);
            ports.scatter_lagged(answer, sent, nodes);
        }
    }
}
