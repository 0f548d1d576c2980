//! The energy audit of a coupling (book: theory/coupling.md#energy-audit).

use serde::Serialize;

/// What a coupling connects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingKind {
    /// A network chamber and a structure cavity.
    Cavity,
    /// A network mechanical port and a node set.
    Mechanical,
    /// A structure quantity into a network signal.
    Signal,
    /// A network signal scaling a force on a node set.
    NodeForce,
    /// A network signal scaling a velocity prescribed on a node set.
    NodeVelocity,
}

/// Work through one coupling since the start of the run [J].
///
/// `network_out_j` is the work that left the network through the coupling, summed over the
/// network steps from the exchanged node values (`Σ p_W·ΔV` for a cavity, `−Σ F·v·Δt_n` for a
/// mechanical port); `structure_in_j` is the work the coupling's load did on the structure,
/// summed over the structure's steps (`Σ F·v̄·Δt_s` of the segment or node forces). Their
/// difference is energy the coupling created (positive) or destroyed; `residual_relative` relates
/// it to the work that passed through the coupling in either direction, `Σ |p_W·ΔV|`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct CouplingAudit {
    /// The coupling's name.
    pub name: String,
    /// What it connects.
    pub kind: Option<CouplingKind>,
    /// Work that left the network through the coupling [J].
    pub network_out_j: f64,
    /// Work the coupling's load did on the structure [J].
    pub structure_in_j: f64,
    /// `network_out_j − structure_in_j` [J].
    pub residual_j: f64,
    /// Work through the coupling in either direction, `Σ |ΔW|` over the exchanges [J].
    pub throughput_j: f64,
    /// `|residual_j| / throughput_j` (0 when nothing passed).
    pub residual_relative: f64,
}

impl CouplingAudit {
    /// An empty audit.
    pub fn new(name: &str, kind: CouplingKind) -> Self {
        CouplingAudit {
            name: name.to_string(),
            kind: Some(kind),
            ..Default::default()
        }
    }

    /// Adds one exchange's network-side work `w_j` (leaving the network).
    #[inline]
    pub fn add_network_work(&mut self, w_j: f64) {
        self.network_out_j += w_j;
        self.throughput_j += w_j.abs();
    }

    /// Sets the structure-side total and derives the residual.
    pub fn settle(&mut self, structure_in_j: f64) {
        self.structure_in_j = structure_in_j;
        self.residual_j = self.network_out_j - structure_in_j;
        self.residual_relative = if self.throughput_j > 0.0 {
            self.residual_j.abs() / self.throughput_j
        } else {
            0.0
        };
    }
}
