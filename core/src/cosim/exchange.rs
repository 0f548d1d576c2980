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
    /// The coupling's kind (`cavity`, `mechanical`, `signal`, `node_force`, `node_velocity`).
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
                Coupling::NodeForce { signal, .. } | Coupling::NodeVelocity { signal, .. } => {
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
                Coupling::NodeForce { .. } | Coupling::NodeVelocity { .. } => {}
            }
        }
    }
}
