//! Wear as post-processing of the contact (Andersson (2022) Section 3.5; book: theory/wear.md), as LS-DYNA's
//! `*CONTACT_ADD_WEAR`: the geometry is not changed; per slave node of each contact side the wear
//! depth `w` and the sliding distance `d` are accumulated from the contact pressure `p` and the
//! sliding speed `ḋ` through the object-safe [`WearLaw`] trait.
//!
//! The built-in law is Archard's (Andersson (2022) Eq. 18; book: theory/wear.md#archards-law): `ẇ = k·p·ḋ / H` with the wear constant `k` of the
//! contact (or a `k(p, ḋ)` table) and the hardness `H` of the slave node's material.
//!
//! Per step and slave node, while the node is in contact (`p > 0` or gap ≤ 0): `d += ḋ·Δt`,
//! `w += ẇ·Δt`. The
//! pressure is the one the contact side applied ([`super::ContactSideState::pressure_pa`]); in a
//! two-way penalty contact each side carries part of the load, so wear is best evaluated on a
//! one-way contact (slaves on the wearing surface).

use super::table::Table2;

/// Inputs of one wear-law evaluation: one entry per slave node of a contact side.
pub struct WearBatch<'a> {
    /// Contact pressure [Pa] (0: not in contact).
    pub pressure_pa: &'a [f64],
    /// Sliding (tangential relative) speed [m/s].
    pub sliding_speed_m_s: &'a [f64],
    /// Hardness of the node's material [Pa].
    pub hardness_pa: &'a [f64],
    /// Time step [s].
    pub time_step_s: f64,
    /// Simulation time [s].
    pub time_s: f64,
}

/// A wear law: wear depth rate from pressure, sliding speed and hardness.
///
/// Object safe and coarse: one call per contact side per step over all its slave nodes, so it can
/// later be implemented by plugins across a C ABI.
pub trait WearLaw: Send + Sync {
    /// Type name, e.g. `"archard"`.
    fn name(&self) -> &str;
    /// Parameters as `(name, value)` pairs in SI units (metadata for reports).
    fn parameters(&self) -> Vec<(String, f64)>;
    /// Writes the wear depth rate ẇ [m/s] for each entry.
    ///
    /// An `Err` stops the run with the contact's name, the law and the time (plugin laws report a
    /// panic this way); it must not allocate on the good path.
    fn wear_rate(&self, batch: &WearBatch<'_>, rate_m_s: &mut [f64]) -> Result<(), String>;
}

/// Archard's law (Andersson (2022) Eq. 18): `ẇ = k·p·ḋ/H`, `k` constant or from a `k(p, ḋ)` table
/// (bilinear, clamped; first axis pressure [Pa], second sliding speed [m/s]).
#[derive(Clone, Debug, PartialEq)]
pub struct ArchardWear {
    /// Dimensionless wear constant k (used when `table` is `None`).
    pub k: f64,
    /// Optional `k(p, ḋ)` table.
    pub table: Option<Table2>,
}

impl ArchardWear {
    /// Constant wear coefficient.
    pub fn new(k: f64) -> Self {
        ArchardWear { k, table: None }
    }
}

impl WearLaw for ArchardWear {
    fn name(&self) -> &str {
        "archard"
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        vec![("k".into(), self.k)]
    }
    fn wear_rate(&self, b: &WearBatch<'_>, rate: &mut [f64]) -> Result<(), String> {
        for i in 0..rate.len() {
            let (p, v) = (b.pressure_pa[i].max(0.0), b.sliding_speed_m_s[i]);
            let k = match &self.table {
                Some(t) => t.eval(p, v),
                None => self.k,
            };
            // Andersson (2022) Eq. 18: ẇ = k p ḋ / H.
            rate[i] = k * p * v / b.hardness_pa[i];
        }
        Ok(())
    }
}

/// Accumulated wear of one contact side (per slave node).
#[derive(Clone, Debug, Default)]
pub struct WearState {
    /// Wear depth [m].
    pub depth_m: Vec<f64>,
    /// Sliding distance while in contact [m].
    pub sliding_distance_m: Vec<f64>,
    /// Hardness per slave node [Pa].
    pub hardness_pa: Vec<f64>,
    pub(crate) rate: Vec<f64>,
}

impl WearState {
    pub(crate) fn new(hardness_pa: Vec<f64>) -> Self {
        let n = hardness_pa.len();
        WearState {
            depth_m: vec![0.0; n],
            sliding_distance_m: vec![0.0; n],
            hardness_pa,
            rate: vec![0.0; n],
        }
    }
}

/// Wear summary of a contact (all its sides).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct WearSummary {
    /// Largest wear depth [m].
    pub max_depth_m: f64,
    /// Worn area: Σ nodal area where depth > 0 [m²].
    pub worn_area_m2: f64,
    /// Worn volume: Σ depth·nodal area [m³].
    pub worn_volume_m3: f64,
}
