//! Explicit finite-element structural solver (tracker issue 4).
//!
//! A 3D explicit FE model of the hammer's structural parts, to be coupled to the TLM fluid network:
//!
//! - [`mesh`], [`mesher`], [`gmsh`]: part meshes (nodes, hex8, named node and segment sets) from
//!   parametric meshers (block, O-grid cylinder, tube) or Gmsh MSH 4.1 files.
//! - [`model`]: materials, part options, loads, load curves ([`CurveSpec`], [`TimeFunction`]),
//!   initial velocities on node sets, cavities, constraints, ties ([`TieSpec`]), discrete
//!   elements, contacts, [`IntegrationParameters`], and the [`StructureBuilder`].
//! - `build`: [`StructureBuilder::build`], the assembly in named phases (numbering, mass, time
//!   step, rigid bodies, initial velocities, constraints, loads and their load curves, discrete
//!   elements, contacts, ties, gaps, schedule).
//! - [`state`]: the [`Structure`]'s state grouped — topology, node state, elements, loads, energy
//!   ledger, [`Clock`].
//! - [`element`]: the one-point hexahedron with Flanagan–Belytschko hourglass control.
//! - [`solver`]: the [`Structure`] and its explicit step (central difference, Andersson (2022) Eqs. 8–10; book: theory/fe.md#central-difference);
//!   `schedule`: the coloured element schedule and the thread pool.
//! - [`coupling`]: the per-step coupling interface (cavity pressures, volumes and their change
//!   over an exchange, node-set forces and velocities, reactions), with typed handles.
//! - `stable_step`: the global (Lanczos) estimate of the assembled mesh's highest mode, which
//!   bounds the stable step where the element estimate `L_e/c` is optimistic (thin parts).
//! - [`contact`]: node-to-surface contact (node or 2×2 Gauss-point segment integration) through the
//!   object-safe [`ContactLaw`] trait.
//! - [`oil_film`]: the oil film as a tabulated prescribed pressure `p(g, ġ)` ([`OilFilmLaw`]) and
//!   the squeeze-film table generator ([`SqueezeFilm`], Andersson (2022) Eqs. 16–17).
//! - [`wear`]: Archard wear (Andersson (2022) Eq. 18) through the object-safe [`WearLaw`] trait.
//! - [`gap`]: sealing-gap parametrisation (cylinder fits, Andersson (2022) Section 3.3.1) through the
//!   object-safe [`GapParametriser`] trait.
//! - [`law`]: contact laws, wear laws and gap parametrisers as registry types ([`law::LawInfo`],
//!   [`law::LawRegistration`]), built-in or from plugins.
//! - [`table`]: bilinear clamped tables.
//! - [`rigid`]: rigid parts (Newton–Euler).
//! - [`output`]: VTU/PVD, history and energy files through the [`StructureWriter`]
//!   (`open / record / finish`, for a structure stepped by anyone), and the run driver
//!   [`Structure::run_with`].
//! - [`energy`], [`section`]: the energy report; cross-sections and their mean stress.
//! - [`input`]: [`StructureSection`], the `[structure]` table of model files.
//!
//! Coupling hooks (see [`coupling`]): [`Structure::set_cavity_pressure`],
//! [`Structure::cavity_volume_m3`], [`Structure::begin_exchange`] and
//! [`Structure::volume_change_since_exchange_m3`], [`Structure::cavity_volume_rate_m3_s`],
//! [`Structure::set_node_set_force`], [`Structure::set_node_set_velocity`] and
//! [`Structure::node_set_reaction_force`], per-contact-node pressure, sliding speed and wear in
//! [`contact::ContactSideState`], and the gap signals [`Structure::gap_signals`] of a [`GapId`].

// Kernels index several fixed-size arrays with one index (clearer than zips), and `!(x > 0.0)`
// deliberately rejects NaN as well as non-positive values; `%` is kept where the
// code predates `is_multiple_of`.
#![allow(
    clippy::needless_range_loop,
    clippy::neg_cmp_op_on_partial_ord,
    unknown_lints,
    clippy::manual_is_multiple_of
)]

mod accessors;
mod build;
mod cavity_volume;
mod checkpoint;
pub mod contact;
pub mod coupling;
pub mod element;
pub mod energy;
pub mod error;
pub mod gap;
pub mod gmsh;
pub mod input;
pub mod law;
pub mod mesh;
pub mod mesher;
pub mod model;
pub mod oil_film;
pub mod output;
pub mod preload;
pub mod radiation;
pub mod rigid;
mod schedule;
pub mod section;
pub mod solver;
mod stable_step;
pub mod state;
pub mod table;
pub mod wear;

pub use accessors::PrescribedVelocityId;
pub use contact::{ContactBatch, ContactIntegration, ContactLaw, ContactSideState, PenaltyLaw};
pub use coupling::{CavityId, ForceSetId, PressureSetId, VelocitySetId};
pub use energy::{EnergyReport, PartEnergy};
pub use error::StructureError;
pub use gap::{
    fit_cylinder, Cylinder, CylinderFitGap, Gap, GapBatch, GapId, GapParametriser, GapSpec,
    GAP_SIGNALS,
};
pub use input::StructureSection;
pub use mesh::Mesh;
pub use model::*;
pub use oil_film::{FilmRules, OilFilmLaw, Separation, SqueezeFilm, SqueezeFormula};
pub use output::{
    HistorySpec, Recorded, RunSettings, StructureSummary, StructureWriter, WrittenFiles,
};
pub use preload::PreloadReport;
pub use schedule::StepThreads;
pub use section::SectionSelection;
pub use solver::Structure;
pub use state::{Cavity, Clock, PartInfo, TieSummary};
pub use table::Table2;
pub use wear::{
    ArchardWear, WearBatch, WearHistory, WearHistoryVariable, WearLaw, WearState, WearSummary,
};
