//! The ABI of structure laws in plugins: contact laws, wear laws and gap parametrisers.
#![allow(non_local_definitions)] // the impls `#[sabi_trait]` generates inside a const block
//!
//! Like components, each law instance is a `#[sabi_trait]` object called once per contact side
//! (or gap) per evaluation with the whole batch as slices — no per-entry crossing. A change to any
//! of these types is an interface change: bump [`super::PLUGIN_INTERFACE_VERSION`].

use abi_stable::std_types::{RBox, RResult, RSlice, RSliceMut, RStr, RString, RVec, Tuple2};
use abi_stable::{sabi_trait, StableAbi};

use super::ffi::FfiParamSpec;
use crate::structure::law::{ContactBatch, GapBatch, LawKind, WearBatch, WearHistoryVariable};

/// Kind of a law type ([`LawKind`]).
#[repr(u8)]
#[derive(StableAbi, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FfiLawKind {
    /// Contact normal law.
    Contact,
    /// Wear law.
    Wear,
    /// Gap parametriser.
    Gap,
}

impl From<LawKind> for FfiLawKind {
    fn from(k: LawKind) -> Self {
        match k {
            LawKind::Contact => FfiLawKind::Contact,
            LawKind::Wear => FfiLawKind::Wear,
            LawKind::Gap => FfiLawKind::Gap,
        }
    }
}

impl From<FfiLawKind> for LawKind {
    fn from(k: FfiLawKind) -> Self {
        match k {
            FfiLawKind::Contact => LawKind::Contact,
            FfiLawKind::Wear => LawKind::Wear,
            FfiLawKind::Gap => LawKind::Gap,
        }
    }
}

/// Everything a plugin law type declares ([`crate::structure::law::LawInfo`]).
#[repr(C)]
#[derive(StableAbi, Clone, Debug)]
pub struct FfiLawInfo {
    /// Registry key.
    pub type_name: RStr<'static>,
    /// Kind.
    pub kind: FfiLawKind,
    /// One paragraph.
    pub description: RStr<'static>,
    /// Real parameters.
    pub params: RVec<FfiParamSpec>,
}

/// What a plugin law constructor receives ([`crate::structure::law::LawSetup`]).
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiLawSetup<'a> {
    /// Index of the type in the plugin's `law_types` list.
    pub type_index: usize,
    /// The contact's or gap's name.
    pub name: RStr<'a>,
    /// Parameter values in declaration order, defaults applied.
    pub params: RSlice<'a, f64>,
}

/// Why a law call failed.
#[repr(C)]
#[derive(StableAbi, Clone, Debug)]
pub struct FfiLawError {
    /// True when the law panicked (the message is the panic's).
    pub panicked: bool,
    /// The message.
    pub message: RString,
}

/// [`ContactBatch`] as slices.
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiContactBatch<'a> {
    /// Signed gap [m].
    pub gap_m: RSlice<'a, f64>,
    /// Gap rate [m/s].
    pub gap_rate_m_s: RSlice<'a, f64>,
    /// Penalty stiffness per unit area [Pa/m].
    pub penalty_pa_per_m: RSlice<'a, f64>,
    /// Area of each entry [m²].
    pub area_m2: RSlice<'a, f64>,
    /// Reduced mass of each entry [kg].
    pub mass_kg: RSlice<'a, f64>,
    /// Simulation time [s].
    pub time_s: f64,
    /// Time step [s].
    pub time_step_s: f64,
}

impl<'a> FfiContactBatch<'a> {
    /// The host's batch as slices.
    pub fn new(b: &ContactBatch<'a>) -> Self {
        FfiContactBatch {
            gap_m: RSlice::from_slice(b.gap_m),
            gap_rate_m_s: RSlice::from_slice(b.gap_rate_m_s),
            penalty_pa_per_m: RSlice::from_slice(b.penalty_pa_per_m),
            area_m2: RSlice::from_slice(b.area_m2),
            mass_kg: RSlice::from_slice(b.mass_kg),
            time_s: b.time_s,
            time_step_s: b.time_step_s,
        }
    }
    /// Back to the SDK's batch (plugin side).
    pub fn as_batch(&self) -> ContactBatch<'a> {
        ContactBatch {
            gap_m: self.gap_m.as_slice(),
            gap_rate_m_s: self.gap_rate_m_s.as_slice(),
            penalty_pa_per_m: self.penalty_pa_per_m.as_slice(),
            time_s: self.time_s,
            area_m2: self.area_m2.as_slice(),
            mass_kg: self.mass_kg.as_slice(),
            time_step_s: self.time_step_s,
        }
    }
}

/// [`WearBatch`] as slices.
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiWearBatch<'a> {
    /// Contact pressure [Pa].
    pub pressure_pa: RSlice<'a, f64>,
    /// Sliding speed [m/s].
    pub sliding_speed_m_s: RSlice<'a, f64>,
    /// Hardness [Pa].
    pub hardness_pa: RSlice<'a, f64>,
    /// In contact this step.
    pub in_contact: RSlice<'a, bool>,
    /// Accumulated wear depth [m].
    pub depth_m: RSlice<'a, f64>,
    /// Accumulated sliding distance [m].
    pub sliding_distance_m: RSlice<'a, f64>,
    /// Global node index of each entry.
    pub node: RSlice<'a, u32>,
    /// History variables per entry.
    pub history_count: usize,
    /// Time step [s].
    pub time_step_s: f64,
    /// Simulation time [s].
    pub time_s: f64,
    /// A field only a test build has (feature `test-layout-mismatch`): a plugin built so has the
    /// interface number of this program but another layout.
    #[cfg(feature = "test-layout-mismatch")]
    pub test_only: f64,
}

impl<'a> FfiWearBatch<'a> {
    /// The host's batch as slices.
    pub fn new(b: &WearBatch<'a>, history_count: usize) -> Self {
        FfiWearBatch {
            pressure_pa: RSlice::from_slice(b.pressure_pa),
            sliding_speed_m_s: RSlice::from_slice(b.sliding_speed_m_s),
            hardness_pa: RSlice::from_slice(b.hardness_pa),
            in_contact: RSlice::from_slice(b.in_contact),
            depth_m: RSlice::from_slice(b.depth_m),
            sliding_distance_m: RSlice::from_slice(b.sliding_distance_m),
            node: RSlice::from_slice(b.node),
            history_count,
            time_step_s: b.time_step_s,
            time_s: b.time_s,
            #[cfg(feature = "test-layout-mismatch")]
            test_only: 0.0,
        }
    }
    /// Back to the SDK's batch (plugin side).
    pub fn as_batch(&self) -> WearBatch<'a> {
        WearBatch {
            pressure_pa: self.pressure_pa.as_slice(),
            sliding_speed_m_s: self.sliding_speed_m_s.as_slice(),
            hardness_pa: self.hardness_pa.as_slice(),
            in_contact: self.in_contact.as_slice(),
            depth_m: self.depth_m.as_slice(),
            sliding_distance_m: self.sliding_distance_m.as_slice(),
            node: self.node.as_slice(),
            time_step_s: self.time_step_s,
            time_s: self.time_s,
        }
    }
}

/// A history variable of a wear law ([`WearHistoryVariable`]).
#[repr(C)]
#[derive(StableAbi, Clone, Debug)]
pub struct FfiWearHistoryVariable {
    /// Name.
    pub name: RString,
    /// Unit.
    pub unit: RString,
    /// Initial value.
    pub initial: f64,
}

impl FfiWearHistoryVariable {
    /// The SDK's declaration as an ABI value (plugin side).
    pub fn new(v: &WearHistoryVariable) -> Self {
        FfiWearHistoryVariable {
            name: RString::from(v.name.as_str()),
            unit: RString::from(v.unit.as_str()),
            initial: v.initial,
        }
    }
    /// Back to the SDK's declaration (host side).
    pub fn to_variable(&self) -> WearHistoryVariable {
        WearHistoryVariable::new(self.name.as_str(), self.unit.as_str(), self.initial)
    }
}

/// [`GapBatch`] as slices.
#[repr(C)]
#[derive(StableAbi, Clone, Copy, Debug)]
pub struct FfiGapBatch<'a> {
    /// Liner region points [m].
    pub liner_m: RSlice<'a, [f64; 3]>,
    /// Piston region points [m].
    pub piston_m: RSlice<'a, [f64; 3]>,
    /// Simulation time [s].
    pub time_s: f64,
}

impl<'a> FfiGapBatch<'a> {
    /// The host's batch as slices.
    pub fn new(b: &GapBatch<'a>) -> Self {
        FfiGapBatch {
            liner_m: RSlice::from_slice(b.liner_m),
            piston_m: RSlice::from_slice(b.piston_m),
            time_s: b.time_s,
        }
    }
    /// Back to the SDK's batch (plugin side).
    pub fn as_batch(&self) -> GapBatch<'a> {
        GapBatch {
            liner_m: self.liner_m.as_slice(),
            piston_m: self.piston_m.as_slice(),
            time_s: self.time_s,
        }
    }
}

/// A `(name, value)` parameter report.
pub type FfiParameters = RVec<Tuple2<RString, f64>>;

/// A contact law living in a plugin ([`crate::structure::ContactLaw`]).
#[sabi_trait]
pub trait FfiContactLaw: Send + Sync {
    /// [`crate::structure::ContactLaw::parameters`].
    fn parameters(&self) -> FfiParameters;
    /// [`crate::structure::ContactLaw::search_distance_m`].
    fn search_distance_m(&self) -> f64;
    /// [`crate::structure::ContactLaw::prescribed_pressure`].
    fn prescribed_pressure(&self) -> bool;
    /// [`crate::structure::ContactLaw::pressure`].
    #[sabi(last_prefix_field)]
    fn pressure(
        &self,
        batch: &FfiContactBatch<'_>,
        out: RSliceMut<'_, f64>,
    ) -> RResult<(), FfiLawError>;
}

/// An owned plugin contact law.
pub type FfiContactLawBox = FfiContactLaw_TO<'static, RBox<()>>;

/// A wear law living in a plugin ([`crate::structure::WearLaw`]).
#[sabi_trait]
pub trait FfiWearLaw: Send + Sync {
    /// [`crate::structure::WearLaw::parameters`].
    fn parameters(&self) -> FfiParameters;
    /// [`crate::structure::WearLaw::history_variables`] (asked once, at creation).
    fn history_variables(&self) -> RVec<FfiWearHistoryVariable>;
    /// [`crate::structure::WearLaw::wear_rate`]: `history` holds `batch.history_count` values
    /// per entry.
    #[sabi(last_prefix_field)]
    fn wear_rate(
        &self,
        batch: &FfiWearBatch<'_>,
        history: RSliceMut<'_, f64>,
        out: RSliceMut<'_, f64>,
    ) -> RResult<(), FfiLawError>;
}

/// An owned plugin wear law.
pub type FfiWearLawBox = FfiWearLaw_TO<'static, RBox<()>>;

/// A gap parametriser living in a plugin ([`crate::structure::GapParametriser`]).
#[sabi_trait]
pub trait FfiGapParametriser: Send + Sync {
    /// [`crate::structure::GapParametriser::parameters`].
    fn parameters(&self) -> FfiParameters;
    /// [`crate::structure::GapParametriser::parametrise`].
    #[sabi(last_prefix_field)]
    fn parametrise(
        &mut self,
        batch: &FfiGapBatch<'_>,
        out: RSliceMut<'_, f64>,
    ) -> RResult<bool, FfiLawError>;
}

/// An owned plugin gap parametriser.
pub type FfiGapParametriserBox = FfiGapParametriser_TO<'static, RBox<()>>;
