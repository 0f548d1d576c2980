//! Co-simulation: the fluid network and the finite-element structure in one run
//! (book: theory/coupling.md; Andersson (2022) Section 3, Fig. 6).
//!
//! The structure takes part in the network's step as a **Q-type participant**: it sits on the
//! nodes of the network ports it is coupled to, after the C stage reads their waves `c` and
//! impedances `Zc`, advances `k` sub-steps, and writes back the step-averaged flows and
//! velocities, as any Q-type component would. The [`Coupler`] is the
//! [`ExchangeHook`](crate::network::ExchangeHook) that does this; one network step is
//!
//! ```text
//!  S ─▶ C ─▶ after C: Coupler ──────────────────────────────────────────────┐ ─▶ Q ─▶ record
//!            │ read c, Zc of every cavity wall W and mechanical port          │
//!            │ read network signals (node forces, node velocities)           │
//!            │ k × { p = max(c + Zc·q, 0) on each cavity, q = −dV/dt          │
//!            │       F = c + Zc·v on each mechanical set, −F along its axis   │
//!            │       structure step at Δt_n/k; structure files }              │
//!            │ write q_W = −ΔV̄/Δt_n, p_W = c + Zc·q_W at each wall,           │
//!            │       v = Δx̄/Δt_n, F = c + Zc·v at each mechanical port        │
//!            │       (Δ̄: centred on the loads, ½ of the change over the       │
//!            │        exchange + ½ of it one structure step earlier)         │
//!            └ write the structure signals (positions, velocities, gaps)  ────┘
//! ```
//!
//! Because the structure sees the chamber through its characteristic `p = c + Zc·q`, the
//! coupling is as stable as the network alone (a TLM delay of one network step separates the
//! two sides, as it separates any C and Q component). Every coupling keeps an energy audit
//! ([`CouplingAudit`]): the work that leaves the network through it against the work its load
//! does on the structure.
//!
//! A [`CouplingPlan`] is what a model file's `[[coupling]]` tables resolve to (handles into the
//! network and the structure, checked at build time); [`Coupler::new`] turns it and the
//! structure into the hook. The coupler is two halves joined by two flat vectors of numbers
//! ([`ExchangeLayout`]): [`NetworkPorts`] reads and writes the network's nodes,
//! [`StructureSide`] advances the structure. [`remote`] puts a socket between the halves, so
//! that the structure runs in another process or on another machine.

mod audit;
mod coupler;
mod exchange;
mod plan;
pub mod remote;
mod structure_side;

pub use audit::{CouplingAudit, CouplingKind};
pub use coupler::Coupler;
pub use exchange::{Direction, ExchangeLayout, ExchangeRing, NetworkPorts, Quantity};
pub use plan::{
    choose_substeps, mean_position, Coupling, CouplingPlan, GapQuantity, SignalSource,
    SubstepChoice,
};
pub use structure_side::{CouplerReport, StructureSide};
