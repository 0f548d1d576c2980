//! The node fields the step advances.

/// Node state, one array per field (structure of arrays).
pub(crate) struct NodeState {
    /// Current positions [m].
    pub pos: Vec<[f64; 3]>,
    /// Velocities at the last half step `v^(n+½)` [m/s].
    pub vel: Vec<[f64; 3]>,
    /// Velocities at the half step before, `v^(n−½)` [m/s].
    pub vel_old: Vec<[f64; 3]>,
    /// Force accumulator of the current step [N] (cleared by the node update).
    pub force: Vec<[f64; 3]>,
    /// Lumped masses, including added and discrete mass [kg].
    pub mass: Vec<f64>,
    /// Fixed degrees of freedom per node (bit k: dof k).
    pub fixed_mask: Vec<u8>,
    /// Reaction of the last step on fixed and prescribed degrees of freedom [N]:
    /// `m (v_held − v_free)/Δt`, the force the constraint exerted (0 in free dofs).
    pub reaction: Vec<[f64; 3]>,
}
