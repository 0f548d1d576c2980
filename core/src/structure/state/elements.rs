//! Per-element state and the discrete springs and dampers.

use super::super::element::ElementState;

/// Element state (one entry per element, in element order).
pub(crate) struct ElementData {
    /// Stress and energies.
    pub state: Vec<ElementState>,
    /// Hourglass forces (Flanagan–Belytschko, four modes × three directions).
    pub hourglass: Vec<[f64; 12]>,
    /// Characteristic lengths `[L_e, V^(2/3)]` of the initial configuration [m, m²].
    pub len: Vec<[f64; 2]>,
}

/// Node index standing for the ground (a discrete element with one end fixed in space).
pub(crate) const GROUND: u32 = u32::MAX;

/// A linear spring–damper between two nodes, or a node and the ground; or a one-sided stop.
pub(crate) struct Discrete {
    pub a: u32,
    pub b: u32,
    pub k: f64,
    pub c: f64,
    /// Unit direction the force acts along (`None`: all directions).
    pub dir: Option<[f64; 3]>,
    pub ref_a: [f64; 3],
    pub ref_b: [f64; 3],
    /// A one-sided stop: the free travel along `dir` before it engages [m].
    pub stop_travel: Option<f64>,
    /// Force on `a` in the last step [N].
    pub force: [f64; 3],
}
