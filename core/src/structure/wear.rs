//! Wear as post-processing of the contact (Andersson (2022) Section 3.5; book: theory/wear.md), as LS-DYNA's
//! `*CONTACT_ADD_WEAR`: the geometry is not changed; per slave node of each contact side the wear
//! depth `w` and the sliding distance `d` are accumulated from the contact pressure `p` and the
//! sliding speed `ḋ` through the object-safe [`WearLaw`] trait.
//!
//! The built-in law is Archard's (Andersson (2022) Eq. 18; book: theory/wear.md#archards-law): `ẇ = k·p·ḋ / H` with the wear constant `k` of the
//! contact (or a `k(p, ḋ)` table) and the hardness `H` of the slave node's material.
//!
//! Per step and slave node, while the node is in contact (`p > 0` or gap ≤ 0): `d += ḋ·Δt`,
//! `w += ẇ·Δt`. The law sees, besides the step's pressure and sliding speed, each node's
//! identity (its global index), the depth and sliding distance accumulated so far and whether it
//! is in contact, and it may keep **history variables** of its own per node
//! ([`WearLaw::history_variables`], [`WearHistory`]) — as LS-DYNA's user wear routines do — so wear
//! that depends on its own history (running-in, a coating worn through) can be written. The
//! history variables are written to the VTU frames beside the wear depth (`wear_<name>`). The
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
    /// Whether the entry is in contact this step (pressure above zero, or touching): only these
    /// accumulate depth and sliding distance, `rate·Δt` and `ḋ·Δt`, after the call.
    pub in_contact: &'a [bool],
    /// Wear depth accumulated before this step [m].
    pub depth_m: &'a [f64],
    /// Sliding distance accumulated before this step [m].
    pub sliding_distance_m: &'a [f64],
    /// The entry's node: its global index in the structure (the same node keeps its index and
    /// its entry over the run).
    pub node: &'a [u32],
    /// Time step [s].
    pub time_step_s: f64,
    /// Simulation time [s].
    pub time_s: f64,
}

/// A history variable a wear law keeps per node ([`WearLaw::history_variables`]).
#[derive(Clone, Debug, PartialEq)]
pub struct WearHistoryVariable {
    /// Name (the VTU point data is `wear_<name>`): letters, digits and `_`.
    pub name: String,
    /// Unit (SI).
    pub unit: String,
    /// Value at the start of the run, on every node.
    pub initial: f64,
}

impl WearHistoryVariable {
    /// A history variable `name` [`unit`] starting at `initial`.
    pub fn new(name: impl Into<String>, unit: impl Into<String>, initial: f64) -> Self {
        WearHistoryVariable {
            name: name.into(),
            unit: unit.into(),
            initial,
        }
    }
}

/// The history variables of one contact side: [`WearHistory::count`] values per entry of the
/// batch, in the order the law declared them ([`WearLaw::history_variables`]). The law reads and
/// updates them in [`WearLaw::wear_rate`]; they persist from step to step.
pub struct WearHistory<'a> {
    values: &'a mut [f64],
    count: usize,
}

impl<'a> WearHistory<'a> {
    /// History of `values.len() / count` entries, `count` values each, entry by entry.
    pub fn new(values: &'a mut [f64], count: usize) -> Self {
        debug_assert!(count == 0 || values.len() % count == 0);
        WearHistory { values, count }
    }
    /// Variables per entry.
    pub fn count(&self) -> usize {
        self.count
    }
    /// The variables of entry `i`, in declaration order.
    #[inline]
    pub fn entry(&mut self, i: usize) -> &mut [f64] {
        &mut self.values[i * self.count..(i + 1) * self.count]
    }
    /// Variable `j` of entry `i`.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.count + j]
    }
    /// Sets variable `j` of entry `i`.
    #[inline]
    pub fn set(&mut self, i: usize, j: usize, value: f64) {
        self.values[i * self.count + j] = value;
    }
    /// All values, entry by entry.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        self.values
    }
}

/// A wear law: wear depth rate from pressure, sliding speed, hardness and the law's own history.
///
/// Object safe and coarse: one call per contact side per step over all its slave nodes, so it can
/// be implemented by plugins across a C ABI.
pub trait WearLaw: Send + Sync {
    /// Type name, e.g. `"archard"`.
    fn name(&self) -> &str;
    /// Parameters as `(name, value)` pairs in SI units (metadata for reports).
    fn parameters(&self) -> Vec<(String, f64)>;
    /// The history variables the law keeps per node (default: none). Asked once, when the
    /// structure is built; [`WearLaw::wear_rate`] then gets them in this order.
    fn history_variables(&self) -> Vec<WearHistoryVariable> {
        Vec::new()
    }
    /// Writes the wear depth rate ẇ [m/s] for each entry, and updates the history variables.
    ///
    /// Called every step for every entry, in contact or not (`batch.in_contact`): the host adds
    /// `ẇ·Δt` to the depth of the entries in contact only. An `Err` stops the run with the
    /// contact's name, the law and the time (plugin laws report a panic this way); it must not
    /// allocate on the good path.
    fn wear_rate(
        &self,
        batch: &WearBatch<'_>,
        history: &mut WearHistory<'_>,
        rate_m_s: &mut [f64],
    ) -> Result<(), String>;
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
    fn wear_rate(
        &self,
        b: &WearBatch<'_>,
        _history: &mut WearHistory<'_>,
        rate: &mut [f64],
    ) -> Result<(), String> {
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
    /// The law's history variables ([`WearLaw::history_variables`]), `history_count` per slave
    /// node, node by node.
    pub history: Vec<f64>,
    /// History variables per slave node.
    pub history_count: usize,
    pub(crate) in_contact: Vec<bool>,
    pub(crate) rate: Vec<f64>,
}

impl WearState {
    pub(crate) fn new(hardness_pa: Vec<f64>, history: &[WearHistoryVariable]) -> Self {
        let n = hardness_pa.len();
        WearState {
            depth_m: vec![0.0; n],
            sliding_distance_m: vec![0.0; n],
            hardness_pa,
            history: (0..n)
                .flat_map(|_| history.iter().map(|h| h.initial))
                .collect(),
            history_count: history.len(),
            in_contact: vec![false; n],
            rate: vec![0.0; n],
        }
    }

    /// History variable `j` of slave node `i` (see [`WearHistory`]).
    pub fn history_value(&self, i: usize, j: usize) -> f64 {
        self.history[i * self.history_count + j]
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
