//! The `[structure]` table of a model file: a serde description of a structure-only model.
//!
//! ```toml
//! [structure]
//! end_time_s = 8e-5
//! output_interval_s = 2e-5
//! history_interval_s = 1e-7
//!
//! [[structure.material]]
//! name = "steel"
//! youngs_modulus_pa = 2.1e11
//! poisson_ratio = 0.0
//! density_kg_m3 = 7850.0
//!
//! [[structure.part]]
//! name = "striker"
//! material = "steel"
//! mesh = { kind = "block", size_m = [0.01, 0.01, 0.1], divisions = [1, 1, 100] }
//! offset_m = [0.0, 0.0, -0.1]
//! initial_velocity_m_s = [0.0, 0.0, 10.0]
//! unscalable = true
//!
//! [[structure.contact]]
//! name = "impact"
//! surface_a = "striker.zmax"
//! surface_b = "rod.zmin"
//!
//! [[structure.history]]
//! kind = "section"
//! name = "rod_mid"
//! part = "rod"
//! point_m = [0.0, 0.0, 0.1005]
//! normal = [0.0, 0.0, 1.0]
//! ```
//!
//! Sets are named `"part.set"`; the meshers' set names are listed in [`super::mesher`], Gmsh
//! physical group names become set names.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::contact::{ContactIntegration, ContactLaw, PenaltyLaw};
use super::error::StructureError;
use super::gap::{CylinderFitGap, GapParametriser, GapSpec};
use super::gmsh;
use super::law::{resolve_parameters, BuiltinLaws, LawCatalog, LawEntry, LawKind, LawSetup};
use super::mesh::Mesh;
use super::mesher;
use super::model::{
    parse_dofs, CavitySpec, ConstraintSpec, ContactSpec, CurveSpec, DiscreteSpec, HourglassForm,
    InitialVelocitySpec, IntegrationParameters, LoadSpec, Material, PartOptions, RigidConstraint,
    SetKind, SetSelector, SetSpec, StopDamping, StopSpec, StructureBuilder, TieSpec, TimeFunction,
};
use super::oil_film::{OilFilmLaw, Separation, SqueezeFilm, SqueezeFormula};
use super::output::{HistorySpec, RunSettings, VtuEncoding, VtuField, VtuOptions};
use super::solver::Structure;
use super::table::Table2;
use super::wear::{ArchardWear, WearLaw};

/// `[structure]`: a structure-only model.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StructureSection {
    /// End time [s].
    pub end_time_s: f64,
    /// Fixed time step [s]; default: the stable step. With `mass_scaling` the target step.
    #[serde(default)]
    pub time_step_s: Option<f64>,
    /// Scale mass of elements whose stable step is below `time_step_s`.
    #[serde(default)]
    pub mass_scaling: bool,
    /// Time step scale factor (default 0.9).
    #[serde(default)]
    pub tssfac: Option<f64>,
    /// Interval between VTU frames [s]; default: first and last frame.
    #[serde(default)]
    pub output_interval_s: Option<f64>,
    /// Interval between history rows [s]; default: every step.
    #[serde(default)]
    pub history_interval_s: Option<f64>,
    /// VTU frames: `{ enabled = true, encoding = "binary", fields = [...] }` (defaults: on,
    /// binary, every field).
    #[serde(default)]
    pub vtu: Option<VtuToml>,
    /// Gravity [m/s²].
    #[serde(default)]
    pub gravity_m_s2: [f64; 3],
    /// Threads for the element and node loops (default 1).
    #[serde(default)]
    pub threads: Option<usize>,
    /// Bulk viscosity coefficients.
    #[serde(default)]
    pub bulk_viscosity: Option<BulkViscosityToml>,
    /// Materials.
    #[serde(default)]
    pub material: Vec<MaterialToml>,
    /// Parts.
    #[serde(default)]
    pub part: Vec<PartToml>,
    /// Contacts.
    #[serde(default)]
    pub contact: Vec<ContactToml>,
    /// Loads.
    #[serde(default)]
    pub load: Vec<LoadToml>,
    /// Cavities (pressures set by the fluid side through the coupling).
    #[serde(default)]
    pub cavity: Vec<CavityToml>,
    /// Constraints.
    #[serde(default)]
    pub constraint: Vec<ConstraintToml>,
    /// Discrete springs, dampers and masses.
    #[serde(default)]
    pub discrete: Vec<DiscreteToml>,
    /// History channels.
    #[serde(default)]
    pub history: Vec<HistoryToml>,
    /// Sealing gaps (cylinder fits, recorded to `structure/gaps.csv`).
    #[serde(default)]
    pub gap: Vec<GapToml>,
    /// User-defined node, segment and element sets.
    #[serde(default)]
    pub set: Vec<SetToml>,
    /// Named load curves, usable by name wherever a time function is.
    #[serde(default)]
    pub curve: Vec<CurveToml>,
    /// Initial velocities on node sets (over the parts' initial velocities).
    #[serde(default)]
    pub initial_velocity: Vec<InitialVelocityToml>,
    /// Tied contacts (a slave node set glued to a master segment set).
    #[serde(default)]
    pub tie: Vec<TieToml>,
    /// Start from the linear static equilibrium under the loads at t = 0 (a feed-force
    /// pre-stress): [`Structure::apply_static_preload`]. Default `false`.
    #[serde(default)]
    pub static_preload: bool,
    /// Half model with the symmetry plane `y = 0` ([`StructureBuilder::set_half_model`]): the
    /// parts are meshed whole and cut to `y ≥ 0`; everything else is given for the whole
    /// machine. Default `false`.
    #[serde(default)]
    pub half_model: bool,
}

/// `[[structure.curve]]`: a named load curve (LS-DYNA's `*DEFINE_CURVE`), the piecewise linear
/// function through `(time_scale·t + time_offset_s, value_scale·v + value_offset)`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CurveToml {
    /// Name (unique among the curves).
    pub name: String,
    /// `[[t_s, value], ...]`, times non-decreasing, at least one point.
    pub points: Vec<[f64; 2]>,
    /// Factor on the times (default 1, > 0).
    #[serde(default = "unit")]
    pub time_scale: f64,
    /// Factor on the values (default 1).
    #[serde(default = "unit")]
    pub value_scale: f64,
    /// Shift of the scaled times [s] (default 0).
    #[serde(default)]
    pub time_offset_s: f64,
    /// Shift of the scaled values (default 0).
    #[serde(default)]
    pub value_offset: f64,
}

fn unit() -> f64 {
    1.0
}

/// `[[structure.initial_velocity]]`: `v = velocity_m_s + angular_velocity_rad_s × (x − point_m)`
/// on the nodes of a set.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialVelocityToml {
    /// Node set.
    pub node_set: String,
    /// Velocity [m/s] (default 0).
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
    /// Angular velocity about `point_m` [rad/s] (default 0).
    #[serde(default)]
    pub angular_velocity_rad_s: [f64; 3],
    /// The point the rotation is about [m] (default the origin).
    #[serde(default)]
    pub point_m: [f64; 3],
}

/// `[[structure.tie]]`: a tied contact.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TieToml {
    /// Name.
    pub name: String,
    /// Slave node set (the finer side).
    pub slave: String,
    /// Master segment set (the coarser side).
    pub master: String,
    /// Largest distance of a slave node from the master surface [m] (default 5 % of the
    /// segment's size sqrt(A)).
    #[serde(default)]
    pub tolerance_m: Option<f64>,
}

/// `[[structure.set]]`: a named set, picked by exactly one of `ids`, `box`, `plane`, `surface`
/// or `intersection`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SetToml {
    /// Set name.
    pub name: String,
    /// `"nodes"` (default), `"segments"` or `"elements"`.
    #[serde(default)]
    pub kind: SetKind,
    /// The part (required with `ids` and `surface`; restricts `box` and `plane`).
    #[serde(default)]
    pub part: Option<String>,
    /// Part-local node or element ids.
    #[serde(default)]
    pub ids: Option<Vec<u32>>,
    /// `{ min_m = [x, y, z], max_m = [x, y, z] }`.
    #[serde(default, rename = "box")]
    pub in_box: Option<SetBoxToml>,
    /// `{ point_m = [..], normal = [..], tolerance_m = .. }`.
    #[serde(default)]
    pub plane: Option<SetPlaneToml>,
    /// `true`: the part's whole exterior surface.
    #[serde(default)]
    pub surface: bool,
    /// Names of two or more sets of the same kind.
    #[serde(default)]
    pub intersection: Option<Vec<String>>,
}

/// The box of a [`SetToml`].
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SetBoxToml {
    /// Lower corner [m].
    pub min_m: [f64; 3],
    /// Upper corner [m].
    pub max_m: [f64; 3],
}

/// The plane of a [`SetToml`].
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SetPlaneToml {
    /// A point of the plane [m].
    pub point_m: [f64; 3],
    /// The plane's normal.
    pub normal: [f64; 3],
    /// Distance tolerance [m] (default 1e-9).
    #[serde(default = "plane_tolerance")]
    pub tolerance_m: f64,
}

fn plane_tolerance() -> f64 {
    1e-9
}

impl SetToml {
    /// The set as the builder takes it; exactly one selector must be given.
    pub fn spec(&self) -> Result<SetSpec, StructureError> {
        let what = || format!("set '{}'", self.name);
        let given = [
            self.ids.is_some(),
            self.in_box.is_some(),
            self.plane.is_some(),
            self.surface,
            self.intersection.is_some(),
        ]
        .iter()
        .filter(|x| **x)
        .count();
        if given != 1 {
            return Err(StructureError::invalid(
                what(),
                format!(
                    "give exactly one of ids, box, plane, surface = true, intersection ({given} given)"
                ),
            ));
        }
        let need_part = || {
            self.part
                .clone()
                .ok_or_else(|| StructureError::invalid(what(), "needs `part`"))
        };
        let select = if let Some(ids) = &self.ids {
            SetSelector::Ids {
                part: need_part()?,
                ids: ids.clone(),
            }
        } else if let Some(b) = &self.in_box {
            SetSelector::Box {
                part: self.part.clone(),
                min_m: b.min_m,
                max_m: b.max_m,
            }
        } else if let Some(p) = &self.plane {
            SetSelector::Plane {
                part: self.part.clone(),
                point_m: p.point_m,
                normal: p.normal,
                tolerance_m: p.tolerance_m,
            }
        } else if self.surface {
            SetSelector::Surface { part: need_part()? }
        } else {
            SetSelector::Intersection {
                sets: self.intersection.clone().unwrap_or_default(),
            }
        };
        Ok(SetSpec {
            name: self.name.clone(),
            kind: self.kind,
            select,
        })
    }
}

/// `[structure] vtu = { ... }`: what the VTU frames hold.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VtuToml {
    /// Write frames (`false`: no VTU files and no PVD).
    #[serde(default = "yes")]
    pub enabled: bool,
    /// `"binary"` (default), `"compressed"` (zlib) or `"ascii"`.
    #[serde(default)]
    pub encoding: VtuEncoding,
    /// Fields to write (default all): `displacement`, `velocity`, `contact_pressure`, `wear`,
    /// `stress`, `von_mises`, `part_id`.
    #[serde(default)]
    pub fields: Option<Vec<VtuField>>,
}

fn yes() -> bool {
    true
}

/// `[[structure.gap]]`: a sealing gap between two regions.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GapToml {
    /// Name.
    pub name: String,
    /// Liner region: node or segment set `"part.set"`.
    pub liner: String,
    /// Piston region: node or segment set `"part.set"`.
    pub piston: String,
    /// Axis hint for the fit's start (default `[0, 0, 1]`; `cylinder_fit` only).
    #[serde(default)]
    pub axis: Option<[f64; 3]>,
    /// Parametriser type (default `"cylinder_fit"`; plugins add others).
    #[serde(default)]
    pub parametriser: Option<String>,
    /// Parameters of the parametriser, by name (SI units).
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
}

/// A 2D table in a model file: `x`, `y` axes and `values[i][j] = f(x[i], y[j])`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TableToml {
    /// First axis.
    pub x: Vec<f64>,
    /// Second axis.
    pub y: Vec<f64>,
    /// One row per first-axis point.
    pub values: Vec<Vec<f64>>,
}

impl TableToml {
    fn build(&self, what: &str) -> Result<Table2, StructureError> {
        Table2::from_rows(self.x.clone(), self.y.clone(), &self.values).map_err(|e| match e {
            StructureError::Invalid { reason, .. } => StructureError::invalid(what, reason),
            o => o,
        })
    }
}

/// `oil_film = { ... }` of a contact with `law = "oil_film"`: either a squeeze-film generator
/// (`viscosity_pa_s`, `film_length_m`, `clearance_m`) or a `table` over gap × gap rate.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OilFilmToml {
    /// Dynamic viscosity μ [Pa·s] (generator).
    #[serde(default)]
    pub viscosity_pa_s: Option<f64>,
    /// Film length l [m] (generator).
    #[serde(default)]
    pub film_length_m: Option<f64>,
    /// Radial clearance h [m] (generator).
    #[serde(default)]
    pub clearance_m: Option<f64>,
    /// `"short_bearing"` (default) or `"eq16"` (generator).
    #[serde(default)]
    pub formula: Option<String>,
    /// Largest tabulated gap rate magnitude [m/s] (generator, default 10).
    #[serde(default)]
    pub max_rate_m_s: Option<f64>,
    /// Largest tabulated gap [m] (generator, default 3·h): the search distance.
    #[serde(default)]
    pub max_gap_m: Option<f64>,
    /// Gap points (generator, default 256).
    #[serde(default)]
    pub gap_points: Option<usize>,
    /// Explicit table: `x` = gap [m], `y` = gap rate [m/s], `values` = pressure [Pa].
    #[serde(default)]
    pub table: Option<TableToml>,
    /// Pressure cap [Pa] (default: none).
    #[serde(default)]
    pub max_pressure_pa: Option<f64>,
    /// Gap below which penalty contact takes over [m] (default: the table's smallest gap).
    #[serde(default)]
    pub min_gap_m: Option<f64>,
    /// `"zero"` (default, half film) or `"table"` (full film) while separating.
    #[serde(default)]
    pub separation: Option<String>,
    /// Damping cap factor on `m*/Δt` (default 0.5).
    #[serde(default)]
    pub damping_cap: Option<f64>,
}

/// `wear = { law = "archard", k = ..., table = ... }` of a contact.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WearToml {
    /// Wear law: `"archard"` (built in) or a plugin's wear law type.
    pub law: String,
    /// Wear constant k (dimensionless; `archard`).
    #[serde(default)]
    pub k: Option<f64>,
    /// Parameters of a registered wear law type, by name (SI units).
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    /// Optional `k(p, v)` table: `x` = pressure [Pa], `y` = sliding speed [m/s], `values` = k.
    #[serde(default)]
    pub table: Option<TableToml>,
}

/// `bulk_viscosity = { q1 = 1.5, q2 = 0.06 }`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BulkViscosityToml {
    /// Quadratic coefficient.
    pub q1: f64,
    /// Linear coefficient.
    pub q2: f64,
}

/// `[[structure.material]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialToml {
    /// Name.
    pub name: String,
    /// Young's modulus [Pa].
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density [kg/m³].
    pub density_kg_m3: f64,
    /// Hardness H [Pa] for wear laws.
    #[serde(default)]
    pub hardness_pa: Option<f64>,
}

/// `mesh = { kind = ..., ... }`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum MeshToml {
    /// Rectangular block `[0, size]`.
    Block {
        /// Edge lengths [m].
        size_m: [f64; 3],
        /// Elements per direction.
        divisions: [usize; 3],
    },
    /// Solid cylinder along z (O-grid).
    Cylinder {
        /// Radius [m].
        radius_m: f64,
        /// Length [m].
        length_m: f64,
        /// Elements across the central square (4× this around).
        core_divisions: usize,
        /// Rings between the square and the surface.
        radial_divisions: usize,
        /// Elements along z.
        axial_divisions: usize,
    },
    /// Stepped solid shaft along z (O-grid at the smallest radius, a ring per larger radius):
    /// pistons with stems and collars, spools.
    Shaft {
        /// Sections from z = 0 upwards.
        sections: Vec<ShaftSectionToml>,
        /// Elements across the central square (4× this around).
        core_divisions: usize,
        /// Rings between the square and the smallest radius.
        radial_divisions: usize,
        /// `"through"` (default): one ring per larger radius through every section that reaches
        /// it; `"graded"`: each section's rings spread over its own radius, thin rings only on
        /// the shoulder faces (a larger stable step; book: structure.md#stepped-shafts-and-the-time-step).
        #[serde(default, skip_serializing_if = "is_through")]
        rings: mesher::ShaftRings,
        /// The O-grid core's half-width over the smallest radius (default 0.55; smaller makes
        /// the rings thicker and the core's hexes smaller).
        #[serde(
            default = "default_core_fraction",
            skip_serializing_if = "is_default_core_fraction"
        )]
        core_fraction: f64,
    },
    /// Tube along z.
    Tube {
        /// Inner radius [m].
        inner_radius_m: f64,
        /// Outer radius [m].
        outer_radius_m: f64,
        /// Length [m].
        length_m: f64,
        /// Elements around.
        circumferential_divisions: usize,
        /// Elements through the wall.
        radial_divisions: usize,
        /// Elements along z.
        axial_divisions: usize,
    },
    /// Gmsh MSH 4.1 ASCII file.
    Gmsh {
        /// File path (relative to the model file's directory).
        file: String,
        /// Physical volume to take; default: all volume elements.
        #[serde(default)]
        volume: Option<String>,
    },
}

fn default_core_fraction() -> f64 {
    mesher::CORE_FRACTION
}

/// Whether a shaft's core fraction is the default (then not written out).
fn is_default_core_fraction(f: &f64) -> bool {
    *f == mesher::CORE_FRACTION
}

/// Whether a shaft's ring layout is the default (then not written out).
fn is_through(r: &mesher::ShaftRings) -> bool {
    *r == mesher::ShaftRings::Through
}

/// One section of a `kind = "shaft"` mesh.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShaftSectionToml {
    /// Radius [m].
    pub radius_m: f64,
    /// Length [m].
    pub length_m: f64,
    /// Elements along z.
    pub axial_divisions: usize,
}

/// `[[structure.part]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PartToml {
    /// Name.
    pub name: String,
    /// Material name.
    pub material: String,
    /// Mesh source.
    pub mesh: MeshToml,
    /// Translation applied to the mesh [m].
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// Rotation applied after the translation: the rotation vector (axis × angle) in degrees,
    /// e.g. `[0, 0.5, 0]` tilts the part by 0.5° about y.
    #[serde(default)]
    pub rotation_deg: [f64; 3],
    /// The point the rotation turns about, in the model's coordinates [m].
    #[serde(default)]
    pub rotation_point_m: [f64; 3],
    /// Initial velocity [m/s].
    #[serde(default)]
    pub initial_velocity_m_s: [f64; 3],
    /// Initial angular velocity about the centre of mass [rad/s].
    #[serde(default)]
    pub initial_angular_velocity_rad_s: [f64; 3],
    /// Rigid part.
    #[serde(default)]
    pub rigid: bool,
    /// Rigid part fixed in space.
    #[serde(default)]
    pub rigid_fixed: bool,
    /// Rigid part guided: translations held at zero velocity, e.g. `"xy"` (a piston in its
    /// liner moves along z only).
    #[serde(default)]
    pub rigid_held_translations: Option<String>,
    /// Rigid part guided: rotations held at zero, e.g. `"xyz"`.
    #[serde(default)]
    pub rigid_held_rotations: Option<String>,
    /// Rigid-body mass [kg] (default: from the elements).
    #[serde(default)]
    pub rigid_mass_kg: Option<f64>,
    /// Refuse mass scaling for this part.
    #[serde(default)]
    pub unscalable: bool,
    /// Mass-proportional damping α [1/s].
    #[serde(default)]
    pub damping_per_s: f64,
    /// `"viscous"` (default) or `"stiffness"`.
    #[serde(default)]
    pub hourglass: Option<String>,
    /// Hourglass coefficient QH (default 0.1).
    #[serde(default)]
    pub hourglass_qh: Option<f64>,
}

/// `[[structure.contact]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactToml {
    /// Name.
    pub name: String,
    /// Segment set of the first surface.
    pub surface_a: String,
    /// Segment set of the second surface.
    pub surface_b: String,
    /// Normal law: `"penalty"` (default), `"oil_film"` (needs `oil_film`) or a plugin's contact
    /// law type (parameters in `law_parameters`).
    #[serde(default)]
    pub law: Option<String>,
    /// Parameters of a registered contact law type, by name (SI units).
    #[serde(default)]
    pub law_parameters: BTreeMap<String, f64>,
    /// Oil-film parameters (`law = "oil_film"`).
    #[serde(default)]
    pub oil_film: Option<OilFilmToml>,
    /// `"node"` or `"segment"` (2×2 Gauss points per face); default node for penalty, segment
    /// for the oil film.
    #[serde(default)]
    pub integration: Option<String>,
    /// Wear law, accumulated on the slave nodes.
    #[serde(default)]
    pub wear: Option<WearToml>,
    /// Coulomb friction coefficient.
    #[serde(default)]
    pub friction: f64,
    /// Penalty scale f (default 0.1).
    #[serde(default)]
    pub penalty_scale: Option<f64>,
    /// Soft option `k = 0.5·f·m*/Δt²`.
    #[serde(default)]
    pub soft: bool,
    /// Only a's nodes against b's segments.
    #[serde(default)]
    pub one_way: bool,
}

/// A time function: a number, `[[t_s, value], ...]` or the name of a `[[structure.curve]]`
/// (anything else is refused saying what was found and what was expected).
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum TimeFunctionToml {
    /// Constant.
    Constant(f64),
    /// Piecewise linear table.
    Table(Vec<[f64; 2]>),
    /// A named curve.
    Curve(String),
}

impl<'de> Deserialize<'de> for TimeFunctionToml {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = TimeFunctionToml;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "a number, a table [[t_s, value], ...] of numbers or a curve name (a string)",
                )
            }
            fn visit_str<E>(self, v: &str) -> Result<TimeFunctionToml, E> {
                Ok(TimeFunctionToml::Curve(v.to_string()))
            }
            fn visit_f64<E>(self, v: f64) -> Result<TimeFunctionToml, E> {
                Ok(TimeFunctionToml::Constant(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<TimeFunctionToml, E> {
                Ok(TimeFunctionToml::Constant(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<TimeFunctionToml, E> {
                Ok(TimeFunctionToml::Constant(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<TimeFunctionToml, A::Error> {
                let mut rows = Vec::new();
                while let Some(row) = seq.next_element::<[f64; 2]>()? {
                    rows.push(row);
                }
                Ok(TimeFunctionToml::Table(rows))
            }
        }
        d.deserialize_any(V)
    }
}

impl TimeFunctionToml {
    fn to_fn(&self) -> TimeFunction {
        match self {
            TimeFunctionToml::Constant(v) => TimeFunction::Constant(*v),
            TimeFunctionToml::Table(t) => TimeFunction::Table(t.clone()),
            TimeFunctionToml::Curve(name) => TimeFunction::Curve(name.clone()),
        }
    }
}

fn one() -> TimeFunctionToml {
    TimeFunctionToml::Constant(1.0)
}
fn xyz() -> String {
    "xyz".into()
}

/// `[[structure.load]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LoadToml {
    /// Pressure on a segment set.
    Pressure {
        /// Segment set.
        segment_set: String,
        /// Pressure [Pa] (number or table).
        pressure_pa: TimeFunctionToml,
    },
    /// Force on a node set, shared equally.
    NodeForce {
        /// Node set.
        node_set: String,
        /// Total force [N].
        force_n: [f64; 3],
        /// Time scale (default 1).
        #[serde(default = "one")]
        scale: TimeFunctionToml,
    },
}

/// `[[structure.cavity]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CavityToml {
    /// Name.
    pub name: String,
    /// Wetted segment sets.
    pub segment_sets: Vec<String>,
    /// A point on the axis [m].
    #[serde(default)]
    pub axis_origin_m: [f64; 3],
    /// Axis direction (default +z).
    #[serde(default)]
    pub axis_direction: Option<[f64; 3]>,
    /// Axial interval [m].
    pub interval_m: [f64; 2],
    /// Initial pressure [Pa].
    #[serde(default)]
    pub initial_pressure_pa: f64,
}

/// `[[structure.constraint]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ConstraintToml {
    /// Zero velocity in `dofs` (default `"xyz"`).
    Fixed {
        /// Node set.
        node_set: String,
        /// Degrees of freedom.
        #[serde(default = "xyz")]
        dofs: String,
    },
    /// Prescribed velocity.
    Velocity {
        /// Node set.
        node_set: String,
        /// Degrees of freedom.
        #[serde(default = "xyz")]
        dofs: String,
        /// Velocity [m/s].
        velocity_m_s: [f64; 3],
        /// Time scale (default 1).
        #[serde(default = "one")]
        scale: TimeFunctionToml,
    },
    /// Symmetry plane normal to `axis` (`"x"`, `"y"` or `"z"`).
    Symmetry {
        /// Node set on the plane.
        node_set: String,
        /// Plane normal axis.
        axis: String,
    },
}

/// `[[structure.discrete]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DiscreteToml {
    /// Spring (with optional damping) between two node sets or to ground.
    Spring {
        /// First node set.
        node_set_a: String,
        /// Second node set (default: ground).
        #[serde(default)]
        node_set_b: Option<String>,
        /// Stiffness [N/m].
        stiffness_n_m: f64,
        /// Damping [N·s/m].
        #[serde(default)]
        damping_n_s_m: f64,
        /// Direction (default: all three).
        #[serde(default)]
        direction: Option<[f64; 3]>,
    },
    /// Damper between two node sets or to ground.
    Damper {
        /// First node set.
        node_set_a: String,
        /// Second node set (default: ground).
        #[serde(default)]
        node_set_b: Option<String>,
        /// Damping [N·s/m].
        damping_n_s_m: f64,
        /// Direction (default: all three).
        #[serde(default)]
        direction: Option<[f64; 3]>,
    },
    /// One-sided spring–damper along `direction` after `travel_m` of free travel: an end stop,
    /// a cushion, or a hard impact given by its coefficient of restitution.
    Stop {
        /// The node set the stop acts on.
        node_set_a: String,
        /// The other side (default: ground).
        #[serde(default)]
        node_set_b: Option<String>,
        /// Direction of the motion of a that closes the stop.
        direction: [f64; 3],
        /// Free travel before it engages [m] (default 0: engaged by any motion along direction).
        #[serde(default)]
        travel_m: f64,
        /// Stiffness [N/m].
        stiffness_n_m: f64,
        /// Damping while engaged [N·s/m] (or give `restitution`).
        #[serde(default)]
        damping_n_s_m: Option<f64>,
        /// Coefficient of restitution of an impact on the stop, 0–1 (instead of damping).
        #[serde(default)]
        restitution: Option<f64>,
    },
    /// Point mass shared by the nodes of a set.
    Mass {
        /// Node set.
        node_set: String,
        /// Mass [kg].
        mass_kg: f64,
    },
}

/// `[[structure.history]]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum HistoryToml {
    /// Node nearest to a point.
    Node {
        /// Column prefix.
        name: String,
        /// Part.
        part: String,
        /// Point [m].
        point_m: [f64; 3],
    },
    /// Part energy and centre of mass.
    Part {
        /// Column prefix.
        name: String,
        /// Part.
        part: String,
    },
    /// Stress tensor and von Mises of the element nearest to a point.
    Element {
        /// Column prefix.
        name: String,
        /// Part.
        part: String,
        /// Point [m].
        point_m: [f64; 3],
    },
    /// Reaction force and moment of the constraints on a node set.
    Reaction {
        /// Column prefix.
        name: String,
        /// Node set.
        node_set: String,
        /// Moment reference point [m] (default the origin).
        #[serde(default)]
        point_m: [f64; 3],
    },
    /// Contact force on a contact's `surface_a`: resultant, normal and friction parts.
    Contact {
        /// Column prefix.
        name: String,
        /// Contact name.
        contact: String,
    },
    /// A contact's smallest gap, largest pressure and area in contact.
    Clearance {
        /// Column prefix.
        name: String,
        /// Contact name.
        contact: String,
    },
    /// Cross-section mean normal stress.
    Section {
        /// Column prefix.
        name: String,
        /// Part.
        part: String,
        /// Point on the plane [m].
        point_m: [f64; 3],
        /// Plane normal.
        normal: [f64; 3],
    },
    /// Equivalent radiated power of a surface (the radiated noise indicator).
    Radiation {
        /// Column prefix.
        name: String,
        /// Segment set of the radiating surface (`"part.set"`).
        surface: String,
        /// Density of the air [kg/m³] (default 1.204, 20 °C).
        #[serde(default = "air_density")]
        air_density_kg_m3: f64,
        /// Speed of sound in the air [m/s] (default 343.2, 20 °C).
        #[serde(default = "air_sound_speed")]
        sound_speed_m_s: f64,
        /// Lowest one-third-octave band of the spectrum [Hz] (default 50).
        #[serde(default)]
        spectrum_min_hz: Option<f64>,
        /// Highest band [Hz] (default 10 000, or the highest the time step samples).
        #[serde(default)]
        spectrum_max_hz: Option<f64>,
    },
}

fn air_density() -> f64 {
    super::radiation::AIR_DENSITY_KG_M3
}

fn air_sound_speed() -> f64 {
    super::radiation::AIR_SOUND_SPEED_M_S
}

fn axis_index(s: &str) -> Result<usize, StructureError> {
    match s {
        "x" | "X" => Ok(0),
        "y" | "Y" => Ok(1),
        "z" | "Z" => Ok(2),
        _ => Err(StructureError::invalid(
            "symmetry axis",
            format!("'{s}': use \"x\", \"y\" or \"z\""),
        )),
    }
}

impl OilFilmToml {
    /// The oil-film law: from the table, or generated from μ, l, h (Andersson (2022) Eqs. 16–17; book: theory/oil-film.md#squeeze-film-pressure).
    pub fn build(&self, what: &str) -> Result<OilFilmLaw, StructureError> {
        let generator = [self.viscosity_pa_s, self.film_length_m, self.clearance_m];
        let separation = match self.separation.as_deref() {
            None | Some("zero") => Separation::Zero,
            Some("table") => Separation::Table,
            Some(o) => {
                return Err(StructureError::invalid(
                    format!("{what} separation"),
                    format!("'{o}': use \"zero\" or \"table\""),
                ))
            }
        };
        let table = match (&self.table, generator) {
            (Some(t), [None, None, None]) => t.build(&format!("{what} table"))?,
            (None, [Some(mu), Some(l), Some(h)]) => {
                let mut g = SqueezeFilm::new(mu, l, h);
                g.formula = match self.formula.as_deref() {
                    None | Some("short_bearing") => SqueezeFormula::ShortBearing,
                    Some("eq16") => SqueezeFormula::SeedEq16,
                    Some(o) => {
                        return Err(StructureError::invalid(
                            format!("{what} formula"),
                            format!("'{o}': use \"short_bearing\" or \"eq16\""),
                        ))
                    }
                };
                if let Some(v) = self.max_rate_m_s {
                    g.max_rate_m_s = v;
                }
                if let Some(v) = self.max_gap_m {
                    g.max_gap_m = v;
                }
                if let Some(v) = self.gap_points {
                    g.gap_points = v;
                }
                if let Some(v) = self.min_gap_m {
                    g.min_gap_m = g.min_gap_m.min(v);
                }
                g.full_film = separation == Separation::Table;
                g.table().map_err(|e| match e {
                    StructureError::Invalid { reason, .. } => StructureError::invalid(what, reason),
                    o => o,
                })?
            }
            _ => {
                return Err(StructureError::invalid(
                    what,
                    "give either table = { x, y, values } or all of viscosity_pa_s, film_length_m, clearance_m",
                ))
            }
        };
        let mut law = OilFilmLaw::new(table);
        law.separation = separation;
        if let Some(v) = self.max_pressure_pa {
            law.max_pressure_pa = v;
        }
        if let Some(v) = self.min_gap_m {
            law.min_gap_m = v;
        }
        if let Some(v) = self.damping_cap {
            law.damping_cap = v;
        }
        law.validate().map_err(|e| match e {
            StructureError::Invalid { reason, .. } => StructureError::invalid(what, reason),
            o => o,
        })?;
        Ok(law)
    }
}

impl MeshToml {
    /// Builds the mesh (Gmsh files relative to `base_dir`); appends import warnings.
    pub fn build(
        &self,
        base_dir: &Path,
        warnings: &mut Vec<String>,
    ) -> Result<Mesh, StructureError> {
        match self {
            MeshToml::Block { size_m, divisions } => mesher::block(*size_m, *divisions),
            MeshToml::Cylinder {
                radius_m,
                length_m,
                core_divisions,
                radial_divisions,
                axial_divisions,
            } => mesher::cylinder(
                *radius_m,
                *length_m,
                *core_divisions,
                *radial_divisions,
                *axial_divisions,
            ),
            MeshToml::Shaft {
                sections,
                core_divisions,
                radial_divisions,
                rings,
                core_fraction,
            } => {
                let sections: Vec<_> = sections
                    .iter()
                    .map(|s| mesher::ShaftSection {
                        radius_m: s.radius_m,
                        length_m: s.length_m,
                        axial_divisions: s.axial_divisions,
                    })
                    .collect();
                match rings {
                    mesher::ShaftRings::Through => mesher::shaft(
                        &sections,
                        *core_divisions,
                        *radial_divisions,
                        *core_fraction,
                    ),
                    mesher::ShaftRings::Graded => mesher::shaft_graded(
                        &sections,
                        *core_divisions,
                        *radial_divisions,
                        *core_fraction,
                    ),
                }
            }
            MeshToml::Tube {
                inner_radius_m,
                outer_radius_m,
                length_m,
                circumferential_divisions,
                radial_divisions,
                axial_divisions,
            } => mesher::tube(
                *inner_radius_m,
                *outer_radius_m,
                *length_m,
                *circumferential_divisions,
                *radial_divisions,
                *axial_divisions,
            ),
            MeshToml::Gmsh { file, volume } => {
                let path = base_dir.join(file);
                let g = gmsh::read_msh(&path)?;
                warnings.extend(g.warnings.iter().cloned());
                g.part_mesh(volume.as_deref())
            }
        }
    }
}

impl StructureSection {
    /// Integration parameters from this section.
    pub fn integration_parameters(&self) -> IntegrationParameters {
        let mut p = IntegrationParameters {
            time_step_s: self.time_step_s,
            mass_scaling: self.mass_scaling,
            gravity_m_s2: self.gravity_m_s2,
            threads: self.threads.unwrap_or(1),
            ..Default::default()
        };
        if let Some(t) = self.tssfac {
            p.tssfac = t;
        }
        if let Some(b) = &self.bulk_viscosity {
            p.bulk_q1 = b.q1;
            p.bulk_q2 = b.q2;
        }
        p
    }

    /// Builds the structure with the law types linked into the program only: see
    /// [`Self::build_with`].
    pub fn build(&self, base_dir: &Path) -> Result<Structure, StructureError> {
        self.build_with(base_dir, &BuiltinLaws)
    }

    /// Builds the structure: meshes (Gmsh paths relative to `base_dir`), parts, contacts, loads,
    /// cavities, constraints, discrete elements; [`Self::run_settings`] are what to run and record.
    /// Contact laws, wear laws and gap parametrisers other than the built-ins' special forms
    /// (`oil_film` tables, `archard` with `k` or a table) are looked up in `registry` (the
    /// program's [`crate::registry::Registry`], or any [`LawCatalog`]), so plugin laws work once
    /// their plugin is loaded.
    pub fn build_with(
        &self,
        base_dir: &Path,
        registry: &dyn LawCatalog,
    ) -> Result<Structure, StructureError> {
        // The run's times (the step is checked with the stable step, below).
        for (key, value) in [
            ("end_time_s", Some(self.end_time_s)),
            ("output_interval_s", self.output_interval_s),
            ("history_interval_s", self.history_interval_s),
        ] {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(StructureError::invalid(
                    key,
                    format!("must be a positive number of seconds, got {v}"),
                ));
            }
        }
        let mut b = StructureBuilder::new(self.integration_parameters());
        b.set_half_model(self.half_model);
        for m in &self.material {
            let mut mat = Material::new(
                &m.name,
                m.youngs_modulus_pa,
                m.poisson_ratio,
                m.density_kg_m3,
            );
            mat.hardness_pa = m.hardness_pa;
            b.add_material(mat)?;
        }
        let mut warnings = Vec::new();
        for p in &self.part {
            let mut mesh = p.mesh.build(base_dir, &mut warnings).map_err(|e| match e {
                StructureError::Invalid { what, reason } => StructureError::Invalid {
                    what: format!("part '{}' mesh: {what}", p.name),
                    reason,
                },
                other => other,
            })?;
            mesh.translate(p.offset_m);
            if p.rotation_deg.iter().any(|&a| a != 0.0) {
                if p.rotation_deg.iter().any(|a| !a.is_finite())
                    || p.rotation_point_m.iter().any(|a| !a.is_finite())
                {
                    return Err(StructureError::invalid(
                        format!("part '{}' rotation_deg", p.name),
                        "the rotation and its point must be finite numbers",
                    ));
                }
                mesh.rotate(p.rotation_point_m, p.rotation_deg.map(f64::to_radians));
            }
            let hourglass = match p.hourglass.as_deref() {
                None | Some("viscous") => HourglassForm::Viscous,
                Some("stiffness") => HourglassForm::Stiffness,
                Some(o) => {
                    return Err(StructureError::invalid(
                        format!("part '{}' hourglass", p.name),
                        format!("'{o}': use \"viscous\" or \"stiffness\""),
                    ))
                }
            };
            let opts = PartOptions {
                rigid: p.rigid,
                rigid_constraint: if p.rigid_fixed {
                    RigidConstraint::Fixed
                } else if p.rigid_held_translations.is_some() || p.rigid_held_rotations.is_some() {
                    if !p.rigid {
                        return Err(StructureError::invalid(
                            format!("part '{}'", p.name),
                            "rigid_held_translations / rigid_held_rotations need rigid = true",
                        ));
                    }
                    let held =
                        |s: &Option<String>, key: &str| -> Result<[bool; 3], StructureError> {
                            match s {
                                None => Ok([false; 3]),
                                Some(s) => {
                                    let d = parse_dofs(s).map_err(|_| {
                                        StructureError::invalid(
                                            format!("part '{}' {key}", p.name),
                                            format!("'{s}': use letters x, y, z (e.g. \"xy\")"),
                                        )
                                    })?;
                                    Ok([d & 1 != 0, d & 2 != 0, d & 4 != 0])
                                }
                            }
                        };
                    RigidConstraint::Guided {
                        translations: held(&p.rigid_held_translations, "rigid_held_translations")?,
                        rotations: held(&p.rigid_held_rotations, "rigid_held_rotations")?,
                    }
                } else {
                    RigidConstraint::Free
                },
                rigid_mass_kg: p.rigid_mass_kg,
                rigid_inertia_kg_m2: None,
                unscalable: p.unscalable,
                damping_per_s: p.damping_per_s,
                initial_velocity_m_s: p.initial_velocity_m_s,
                initial_angular_velocity_rad_s: p.initial_angular_velocity_rad_s,
                hourglass,
                hourglass_qh: p.hourglass_qh.unwrap_or(0.1),
            };
            if p.rigid_fixed && !p.rigid {
                return Err(StructureError::invalid(
                    format!("part '{}'", p.name),
                    "rigid_fixed needs rigid = true",
                ));
            }
            b.add_part(&p.name, &p.material, mesh, opts)?;
        }
        for c in &self.contact {
            let what = |k: &str| format!("contact '{}' {k}", c.name);
            if !c.law_parameters.is_empty()
                && matches!(c.law.as_deref(), None | Some("penalty" | "oil_film"))
            {
                return Err(StructureError::invalid(
                    what("law_parameters"),
                    "given, but the law is a built-in without parameters (penalty_scale, soft and \
                     oil_film = { ... } configure those)",
                ));
            }
            let law: Box<dyn ContactLaw> = match c.law.as_deref() {
                None | Some("penalty") => {
                    if c.oil_film.is_some() {
                        return Err(StructureError::invalid(
                            what("oil_film"),
                            "given, but law is not \"oil_film\"",
                        ));
                    }
                    Box::new(PenaltyLaw)
                }
                Some("oil_film") => {
                    let o = c.oil_film.as_ref().ok_or_else(|| {
                        StructureError::invalid(
                            what("law"),
                            "\"oil_film\" needs oil_film = { ... }",
                        )
                    })?;
                    Box::new(o.build(&what("oil_film"))?)
                }
                Some(name) => {
                    if c.oil_film.is_some() {
                        return Err(StructureError::invalid(
                            what("oil_film"),
                            "given, but law is not \"oil_film\"",
                        ));
                    }
                    let (law, values) = registered_law(
                        registry,
                        LawKind::Contact,
                        name,
                        &c.law_parameters,
                        &what("law"),
                    )?;
                    let setup = LawSetup {
                        name: &c.name,
                        info: law.law_info(),
                        params: &values,
                    };
                    law.create_contact(&setup)
                        .map_err(|e| StructureError::invalid(what("law"), e))?
                }
            };
            let integration = match c.integration.as_deref() {
                // A film pressure and wear need the pressure integrated over the faces.
                None if c.law.as_deref() == Some("oil_film") || c.wear.is_some() => {
                    ContactIntegration::Segment
                }
                None | Some("node") => ContactIntegration::Node,
                Some("segment") => ContactIntegration::Segment,
                Some(o) => {
                    return Err(StructureError::invalid(
                        what("integration"),
                        format!("'{o}': use \"node\" or \"segment\""),
                    ))
                }
            };
            let wear: Option<Box<dyn WearLaw>> = match &c.wear {
                None => None,
                Some(w) if w.law == "archard" => {
                    if !w.parameters.is_empty() {
                        return Err(StructureError::invalid(
                            what("wear parameters"),
                            "archard takes k = ... or table = ..., not parameters",
                        ));
                    }
                    let table = match &w.table {
                        Some(t) => Some(t.build(&what("wear table"))?),
                        None => None,
                    };
                    let k = match (w.k, &table) {
                        (Some(k), _) if k >= 0.0 && k.is_finite() => k,
                        (None, Some(_)) => 0.0,
                        _ => {
                            return Err(StructureError::invalid(
                                what("wear"),
                                "archard needs k ≥ 0 or a table",
                            ))
                        }
                    };
                    Some(Box::new(ArchardWear { k, table }))
                }
                Some(w) => {
                    if w.k.is_some() || w.table.is_some() {
                        return Err(StructureError::invalid(
                            what("wear"),
                            format!(
                                "k and table belong to archard; give the parameters of '{}' in \
                                 parameters = {{ ... }}",
                                w.law
                            ),
                        ));
                    }
                    let (law, values) = registered_law(
                        registry,
                        LawKind::Wear,
                        &w.law,
                        &w.parameters,
                        &what("wear law"),
                    )?;
                    let setup = LawSetup {
                        name: &c.name,
                        info: law.law_info(),
                        params: &values,
                    };
                    Some(
                        law.create_wear(&setup)
                            .map_err(|e| StructureError::invalid(what("wear law"), e))?,
                    )
                }
            };
            b.add_contact(ContactSpec {
                name: c.name.clone(),
                surface_a: c.surface_a.clone(),
                surface_b: c.surface_b.clone(),
                law,
                friction: c.friction,
                penalty_scale: c.penalty_scale.unwrap_or(0.1),
                soft: c.soft,
                two_way: !c.one_way,
                integration,
                wear,
            });
        }
        for set in &self.set {
            b.add_set(set.spec()?);
        }
        for g in &self.gap {
            let what = |k: &str| format!("gap '{}' {k}", g.name);
            let parametriser: Box<dyn GapParametriser> = match g.parametriser.as_deref() {
                None | Some("cylinder_fit") if g.parameters.is_empty() => {
                    Box::new(CylinderFitGap::new(g.axis.unwrap_or([0.0, 0.0, 1.0])))
                }
                name => {
                    let name = name.unwrap_or("cylinder_fit");
                    if g.axis.is_some() {
                        return Err(StructureError::invalid(
                            what("axis"),
                            "axis is for cylinder_fit without parameters; use parameters = { ... }",
                        ));
                    }
                    let (law, values) = registered_law(
                        registry,
                        LawKind::Gap,
                        name,
                        &g.parameters,
                        &what("parametriser"),
                    )?;
                    let setup = LawSetup {
                        name: &g.name,
                        info: law.law_info(),
                        params: &values,
                    };
                    law.create_gap(&setup)
                        .map_err(|e| StructureError::invalid(what("parametriser"), e))?
                }
            };
            b.add_gap(GapSpec {
                name: g.name.clone(),
                liner: g.liner.clone(),
                piston: g.piston.clone(),
                parametriser,
            });
        }
        for l in &self.load {
            b.add_load(match l {
                LoadToml::Pressure {
                    segment_set,
                    pressure_pa,
                } => LoadSpec::Pressure {
                    segment_set: segment_set.clone(),
                    pressure_pa: pressure_pa.to_fn(),
                },
                LoadToml::NodeForce {
                    node_set,
                    force_n,
                    scale,
                } => LoadSpec::NodeForce {
                    node_set: node_set.clone(),
                    force_n: *force_n,
                    scale: scale.to_fn(),
                },
            });
        }
        for c in &self.cavity {
            b.add_cavity(CavitySpec {
                name: c.name.clone(),
                segment_sets: c.segment_sets.clone(),
                axis_origin_m: c.axis_origin_m,
                axis_direction: c.axis_direction.unwrap_or([0.0, 0.0, 1.0]),
                interval_m: c.interval_m,
                initial_pressure_pa: c.initial_pressure_pa,
            });
        }
        for c in &self.constraint {
            b.add_constraint(match c {
                ConstraintToml::Fixed { node_set, dofs } => ConstraintSpec::Fixed {
                    node_set: node_set.clone(),
                    dofs: parse_dofs(dofs)?,
                },
                ConstraintToml::Velocity {
                    node_set,
                    dofs,
                    velocity_m_s,
                    scale,
                } => ConstraintSpec::Velocity {
                    node_set: node_set.clone(),
                    dofs: parse_dofs(dofs)?,
                    velocity_m_s: *velocity_m_s,
                    scale: scale.to_fn(),
                },
                ConstraintToml::Symmetry { node_set, axis } => ConstraintSpec::Symmetry {
                    node_set: node_set.clone(),
                    axis: axis_index(axis)?,
                },
            });
        }
        for d in &self.discrete {
            match d {
                DiscreteToml::Spring {
                    node_set_a,
                    node_set_b,
                    stiffness_n_m,
                    damping_n_s_m,
                    direction,
                } => {
                    b.add_discrete(DiscreteSpec {
                        node_set_a: node_set_a.clone(),
                        node_set_b: node_set_b.clone(),
                        stiffness_n_m: *stiffness_n_m,
                        damping_n_s_m: *damping_n_s_m,
                        direction: *direction,
                    });
                }
                DiscreteToml::Damper {
                    node_set_a,
                    node_set_b,
                    damping_n_s_m,
                    direction,
                } => {
                    b.add_discrete(DiscreteSpec {
                        node_set_a: node_set_a.clone(),
                        node_set_b: node_set_b.clone(),
                        stiffness_n_m: 0.0,
                        damping_n_s_m: *damping_n_s_m,
                        direction: *direction,
                    });
                }
                DiscreteToml::Stop {
                    node_set_a,
                    node_set_b,
                    direction,
                    travel_m,
                    stiffness_n_m,
                    damping_n_s_m,
                    restitution,
                } => {
                    let damping = match (damping_n_s_m, restitution) {
                        (Some(_), Some(_)) => {
                            return Err(StructureError::invalid(
                                format!("stop on '{node_set_a}'"),
                                "give damping_n_s_m or restitution, not both",
                            ))
                        }
                        (_, Some(e)) => StopDamping::Restitution(*e),
                        (c, None) => StopDamping::Viscous(c.unwrap_or(0.0)),
                    };
                    b.add_stop(StopSpec {
                        node_set_a: node_set_a.clone(),
                        node_set_b: node_set_b.clone(),
                        direction: *direction,
                        travel_m: *travel_m,
                        stiffness_n_m: *stiffness_n_m,
                        damping,
                    });
                }
                DiscreteToml::Mass { node_set, mass_kg } => {
                    b.add_mass(node_set, *mass_kg);
                }
            }
        }
        for c in &self.curve {
            b.add_curve(CurveSpec {
                name: c.name.clone(),
                points: c.points.clone(),
                time_scale: c.time_scale,
                value_scale: c.value_scale,
                time_offset_s: c.time_offset_s,
                value_offset: c.value_offset,
            })?;
        }
        for v in &self.initial_velocity {
            b.add_initial_velocity(InitialVelocitySpec {
                node_set: v.node_set.clone(),
                velocity_m_s: v.velocity_m_s,
                angular_velocity_rad_s: v.angular_velocity_rad_s,
                point_m: v.point_m,
            });
        }
        for t in &self.tie {
            b.add_tie(TieSpec {
                name: t.name.clone(),
                slave: t.slave.clone(),
                master: t.master.clone(),
                tolerance_m: t.tolerance_m,
            });
        }
        let mut s = b.build()?;
        s.warnings.extend(warnings);
        s.resolve_history(&self.run_settings().history)?; // fail at build time on bad names
        if self.static_preload {
            s.apply_static_preload()?;
        }
        Ok(s)
    }

    /// The run settings of the table: end time, frame and history intervals, history channels
    /// (for [`Structure::run_with`] or a [`super::output::StructureWriter`]).
    pub fn run_settings(&self) -> RunSettings {
        let history = self
            .history
            .iter()
            .map(|h| match h {
                HistoryToml::Node {
                    name,
                    part,
                    point_m,
                } => HistorySpec::Node {
                    name: name.clone(),
                    part: part.clone(),
                    point_m: *point_m,
                },
                HistoryToml::Part { name, part } => HistorySpec::Part {
                    name: name.clone(),
                    part: part.clone(),
                },
                HistoryToml::Element {
                    name,
                    part,
                    point_m,
                } => HistorySpec::Element {
                    name: name.clone(),
                    part: part.clone(),
                    point_m: *point_m,
                },
                HistoryToml::Reaction {
                    name,
                    node_set,
                    point_m,
                } => HistorySpec::Reaction {
                    name: name.clone(),
                    node_set: node_set.clone(),
                    point_m: *point_m,
                },
                HistoryToml::Contact { name, contact } => HistorySpec::Contact {
                    name: name.clone(),
                    contact: contact.clone(),
                },
                HistoryToml::Clearance { name, contact } => HistorySpec::Clearance {
                    name: name.clone(),
                    contact: contact.clone(),
                },
                HistoryToml::Section {
                    name,
                    part,
                    point_m,
                    normal,
                } => HistorySpec::Section {
                    name: name.clone(),
                    part: part.clone(),
                    point_m: *point_m,
                    normal: *normal,
                },
                HistoryToml::Radiation {
                    name,
                    surface,
                    air_density_kg_m3,
                    sound_speed_m_s,
                    spectrum_min_hz,
                    spectrum_max_hz,
                } => HistorySpec::Radiation {
                    name: name.clone(),
                    surface: surface.clone(),
                    air_density_kg_m3: *air_density_kg_m3,
                    sound_speed_m_s: *sound_speed_m_s,
                    spectrum_min_hz: *spectrum_min_hz,
                    spectrum_max_hz: *spectrum_max_hz,
                },
            })
            .collect::<Vec<_>>();
        RunSettings {
            end_time_s: self.end_time_s,
            output_interval_s: self.output_interval_s,
            history_interval_s: self.history_interval_s,
            history,
            vtu: match &self.vtu {
                None => VtuOptions::default(),
                Some(v) => VtuOptions {
                    enabled: v.enabled,
                    encoding: v.encoding,
                    fields: v.fields.clone().unwrap_or_else(|| VtuField::ALL.to_vec()),
                },
            },
        }
    }
}

/// The registered law `name` of `kind` and the model's `parameters` for it, checked against the
/// type's metadata and in declaration order. An unknown name or a law of another kind is an
/// error listing the types of `kind`.
fn registered_law<'r>(
    registry: &'r dyn LawCatalog,
    kind: LawKind,
    name: &str,
    parameters: &BTreeMap<String, f64>,
    what: &str,
) -> Result<(&'r dyn LawEntry, Vec<f64>), StructureError> {
    let law = match registry.law_entry(name) {
        Some(l) if l.law_info().kind == kind => l,
        Some(l) => {
            return Err(StructureError::invalid(
                what,
                format!(
                    "'{name}' is a {}, not a {kind}; {kind} types: {}",
                    l.law_info().kind,
                    registry.law_names(kind)
                ),
            ))
        }
        None => {
            return Err(StructureError::invalid(
                what,
                format!(
                    "unknown {kind} '{name}'; known: {} (a plugin's laws need the plugin loaded: \
                     [plugins] paths, --plugin or PERCUSSIM_PLUGIN_PATH)",
                    registry.law_names(kind)
                ),
            ))
        }
    };
    Ok((law, resolve_parameters(law.law_info(), parameters, what)?))
}
