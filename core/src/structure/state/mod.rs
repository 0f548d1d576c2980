//! The state of an assembled [`Structure`](super::Structure), grouped by what it is:
//!
//! - [`Topology`]: what does not change while stepping — materials, parts, connectivity, named
//!   sets, the initial configuration.
//! - [`NodeState`]: the node fields the step advances (structure of arrays).
//! - [`ElementData`]: per-element state (stress, hourglass forces, lengths) and the discrete
//!   springs and dampers.
//! - [`Loads`]: pressure loads, cavities, node forces, prescribed velocities and the coupling's
//!   node-set forces and velocities.
//! - [`EnergyLedger`]: kinetic energy per part and the work and dissipation sums.
//! - [`Clock`]: time, step and step count.
//! - `Tie`: the tied contacts' slave nodes, master segments and weights.

mod clock;
mod elements;
mod energy;
mod loads;
mod nodes;
mod ties;
mod topology;

pub use clock::Clock;
pub(crate) use elements::{Discrete, ElementData, GROUND};
pub(crate) use energy::EnergyLedger;
pub use loads::Cavity;
pub(crate) use loads::{
    perp_part, AxialBody, AxialSplit, CoupledForce, CoupledPressure, CoupledVelocity, Loads,
    NodeForce, Prescribed, PressureLoad, SegmentLoad,
};
pub(crate) use nodes::NodeState;
pub use ties::TieSummary;
pub(crate) use ties::{Tie, TIED};
pub use topology::PartInfo;
pub(crate) use topology::{lookup, Topology};
