//! Model-building types: materials, part options, loads, constraints, discrete elements and the
//! [`StructureBuilder`] that assembles part meshes into one [`super::Structure`].

use super::contact::{ContactIntegration, ContactLaw, PenaltyLaw};
use super::error::StructureError;
use super::gap::GapSpec;
use super::mesh::Mesh;
use super::wear::WearLaw;

/// Linear elastic isotropic material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name the parts refer to.
    pub name: String,
    /// Young's modulus E [Pa].
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν [-].
    pub poisson_ratio: f64,
    /// Density ρ [kg/m³].
    pub density_kg_m3: f64,
    /// Hardness H [Pa] for wear laws (Andersson (2022) Eq. 18; book: theory/wear.md#archards-law); `None`: no wear on this material.
    pub hardness_pa: Option<f64>,
}

impl Material {
    /// A material from E [Pa], ν and ρ [kg/m³].
    pub fn new(name: &str, youngs_modulus_pa: f64, poisson_ratio: f64, density_kg_m3: f64) -> Self {
        Material {
            name: name.into(),
            youngs_modulus_pa,
            poisson_ratio,
            density_kg_m3,
            hardness_pa: None,
        }
    }

    /// The material with hardness H [Pa] (for wear).
    pub fn with_hardness(mut self, hardness_pa: f64) -> Self {
        self.hardness_pa = Some(hardness_pa);
        self
    }

    /// Lamé constants (λ, μ) [Pa].
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.youngs_modulus_pa, self.poisson_ratio);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }

    /// Bulk modulus K = E / (3(1−2ν)) [Pa].
    pub fn bulk_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
    }

    /// Dilatational wave speed `c = sqrt(E(1−ν)/((1+ν)(1−2ν)ρ))` [m/s] (book: theory/fe.md#stable-step).
    pub fn wave_speed_m_s(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus_pa, self.poisson_ratio);
        (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * self.density_kg_m3)).sqrt()
    }

    /// Bar wave speed `c0 = sqrt(E/ρ)` [m/s].
    pub fn bar_wave_speed_m_s(&self) -> f64 {
        (self.youngs_modulus_pa / self.density_kg_m3).sqrt()
    }

    pub(crate) fn validate(&self) -> Result<(), StructureError> {
        let ok = self.youngs_modulus_pa.is_finite()
            && self.youngs_modulus_pa > 0.0
            && self.density_kg_m3.is_finite()
            && self.density_kg_m3 > 0.0
            && self.poisson_ratio > -1.0
            && self.poisson_ratio < 0.5
            && !matches!(self.hardness_pa, Some(h) if !(h > 0.0 && h.is_finite()));
        if ok {
            Ok(())
        } else {
            Err(StructureError::invalid(
                format!("material '{}'", self.name),
                format!(
                    "need E > 0, ρ > 0, −1 < ν < 0.5 and hardness > 0; got E = {}, ν = {}, ρ = {}, H = {:?}",
                    self.youngs_modulus_pa, self.poisson_ratio, self.density_kg_m3, self.hardness_pa
                ),
            ))
        }
    }
}

/// The Flanagan–Belytschko hourglass form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HourglassForm {
    /// Viscous: force ∝ hourglass velocity (LS-DYNA IHQ 2/3).
    #[default]
    Viscous,
    /// Stiffness: force ∝ integrated hourglass velocity (LS-DYNA IHQ 4/5).
    Stiffness,
}

/// How a rigid part is held.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum RigidConstraint {
    /// Free: Newton–Euler on the resultant force and moment.
    #[default]
    Free,
    /// Fixed in space (a rigid wall or anvil).
    Fixed,
    /// Guided: the marked translations and rotations (global x, y, z) held at zero velocity,
    /// the rest free (LS-DYNA `*MAT_RIGID` CON1/CON2): a piston guided by its liner moves along
    /// its axis only. A rotation held about one or two axes is exact when they are principal
    /// axes of the body.
    Guided {
        /// Held translations along x, y, z.
        translations: [bool; 3],
        /// Held rotations about x, y, z.
        rotations: [bool; 3],
    },
}

/// Options of one part.
#[derive(Clone, Debug, PartialEq)]
pub struct PartOptions {
    /// Rigid part: 6 DOF, Newton–Euler; its E only sets the contact stiffness.
    pub rigid: bool,
    /// Constraint of a rigid part.
    pub rigid_constraint: RigidConstraint,
    /// Given rigid-body mass [kg] (default: from the elements).
    pub rigid_mass_kg: Option<f64>,
    /// Given rigid-body inertia about the centre of mass, `[Ixx, Iyy, Izz, Ixy, Iyz, Izx]` [kg·m²]
    /// in global axes (default: from the elements' lumped masses).
    pub rigid_inertia_kg_m2: Option<[f64; 6]>,
    /// Mass scaling refused for this part (piston, tool: it changes wave speed and impedance).
    pub unscalable: bool,
    /// Mass-proportional damping coefficient α [1/s] (`C = α M`).
    pub damping_per_s: f64,
    /// Initial velocity [m/s].
    pub initial_velocity_m_s: [f64; 3],
    /// Initial angular velocity about the centre of mass [rad/s] (rigid and deformable parts).
    pub initial_angular_velocity_rad_s: [f64; 3],
    /// Hourglass form.
    pub hourglass: HourglassForm,
    /// Hourglass coefficient QH (default 0.1).
    pub hourglass_qh: f64,
}

impl Default for PartOptions {
    fn default() -> Self {
        PartOptions {
            rigid: false,
            rigid_constraint: RigidConstraint::Free,
            rigid_mass_kg: None,
            rigid_inertia_kg_m2: None,
            unscalable: false,
            damping_per_s: 0.0,
            initial_velocity_m_s: [0.0; 3],
            initial_angular_velocity_rad_s: [0.0; 3],
            hourglass: HourglassForm::Viscous,
            hourglass_qh: 0.1,
        }
    }
}

/// A scalar function of time: constant, piecewise linear through `(t, value)` points (held
/// constant outside them), or a named curve of the model.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeFunction {
    /// The same value at all times.
    Constant(f64),
    /// Piecewise linear through `[t_s, value]` points with non-decreasing times (two points at
    /// the same time make a jump: the value up to that time is the first's, after it the
    /// second's).
    Table(Vec<[f64; 2]>),
    /// A curve added with [`StructureBuilder::add_curve`], by name. The build replaces it by the
    /// curve's table; an unknown name is an error there. [`TimeFunction::at`] of a name that was
    /// never resolved is NaN (the energy check stops such a run at its first step).
    Curve(String),
}

impl TimeFunction {
    /// Value at time `t` [s] (no allocation; a table is searched by bisection, so a long curve
    /// costs `log2(points)` comparisons per call and the result does not depend on the calls
    /// before it).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            TimeFunction::Constant(v) => *v,
            TimeFunction::Table(p) => {
                if p.is_empty() {
                    return 0.0;
                }
                if t <= p[0][0] {
                    return p[0][1];
                }
                // The first point at or after t (t > p[0] here, so i ≥ 1): the interval
                // [i − 1, i], the one a scan from the start would stop at.
                let i = p.partition_point(|q| q[0] < t);
                if i == p.len() {
                    return p[p.len() - 1][1];
                }
                let (a, b) = (p[i - 1], p[i]);
                let dt = b[0] - a[0];
                let s = if dt > 0.0 { (t - a[0]) / dt } else { 1.0 };
                a[1] + s * (b[1] - a[1])
            }
            TimeFunction::Curve(_) => f64::NAN,
        }
    }

    /// Checks the points of a table: at least one, all finite, times non-decreasing. `what`
    /// names the input in the error.
    pub fn validate(&self, what: &str) -> Result<(), StructureError> {
        match self {
            TimeFunction::Constant(v) if !v.is_finite() => Err(StructureError::invalid(
                what,
                format!("the value must be finite, got {v}"),
            )),
            TimeFunction::Table(p) => check_points(p, what),
            _ => Ok(()),
        }
    }
}

/// The checks of [`TimeFunction::validate`] on `[t, value]` points.
fn check_points(p: &[[f64; 2]], what: &str) -> Result<(), StructureError> {
    if p.is_empty() {
        return Err(StructureError::invalid(
            what,
            "a table needs at least one point [t_s, value]",
        ));
    }
    for (i, q) in p.iter().enumerate() {
        if !(q[0].is_finite() && q[1].is_finite()) {
            return Err(StructureError::invalid(
                what,
                format!("point {i} [{}, {}] is not finite", q[0], q[1]),
            ));
        }
        if i > 0 && q[0] < p[i - 1][0] {
            return Err(StructureError::invalid(
                what,
                format!(
                    "times must not decrease: point {i} at t = {} s follows t = {} s",
                    q[0],
                    p[i - 1][0]
                ),
            ));
        }
    }
    Ok(())
}

/// A named load curve (LS-DYNA's `*DEFINE_CURVE`): a table of `[t, value]` points, scaled and
/// shifted. The curve is the piecewise linear function through the points
/// `(time_scale·t_i + time_offset_s, value_scale·v_i + value_offset)`, held constant before the
/// first and after the last. Any time function — a pressure, a node-force scale, a
/// prescribed-velocity scale — may name it ([`TimeFunction::Curve`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CurveSpec {
    /// Curve name (unique among the model's curves).
    pub name: String,
    /// `[t, value]` points, times non-decreasing (at least one).
    pub points: Vec<[f64; 2]>,
    /// Factor on the times (> 0; default 1). LS-DYNA's SFA.
    pub time_scale: f64,
    /// Factor on the values (default 1). LS-DYNA's SFO.
    pub value_scale: f64,
    /// Shift of the (scaled) times [s] (default 0): the curve starts later by this much.
    /// LS-DYNA's OFFA.
    pub time_offset_s: f64,
    /// Shift of the (scaled) values (default 0). LS-DYNA's OFFO.
    pub value_offset: f64,
}

impl CurveSpec {
    /// A curve through `points`, unscaled and unshifted.
    pub fn new(name: &str, points: Vec<[f64; 2]>) -> Self {
        CurveSpec {
            name: name.into(),
            points,
            time_scale: 1.0,
            value_scale: 1.0,
            time_offset_s: 0.0,
            value_offset: 0.0,
        }
    }

    /// The points the curve passes through: `(time_scale·t + time_offset_s,
    /// value_scale·v + value_offset)`.
    pub fn table(&self) -> Vec<[f64; 2]> {
        self.points
            .iter()
            .map(|p| {
                [
                    self.time_scale * p[0] + self.time_offset_s,
                    self.value_scale * p[1] + self.value_offset,
                ]
            })
            .collect()
    }

    /// The curve as a time function.
    pub fn function(&self) -> TimeFunction {
        TimeFunction::Table(self.table())
    }

    pub(crate) fn validate(&self) -> Result<(), StructureError> {
        let what = format!("curve '{}'", self.name);
        if self.name.is_empty() {
            return Err(StructureError::invalid("curve ''", "needs a name"));
        }
        check_points(&self.points, &what)?;
        if !(self.time_scale > 0.0 && self.time_scale.is_finite()) {
            return Err(StructureError::invalid(
                what,
                format!("time_scale must be finite and > 0, got {}", self.time_scale),
            ));
        }
        for (key, v) in [
            ("value_scale", self.value_scale),
            ("time_offset_s", self.time_offset_s),
            ("value_offset", self.value_offset),
        ] {
            if !v.is_finite() {
                return Err(StructureError::invalid(
                    what,
                    format!("{key} must be finite, got {v}"),
                ));
            }
        }
        check_points(&self.table(), &what)
    }
}

/// An initial velocity on a node set: the rigid-body velocity field
/// `v(x) = velocity_m_s + angular_velocity_rad_s × (x − point_m)` at the nodes' initial
/// positions (LS-DYNA's `*INITIAL_VELOCITY_GENERATION` on a node set). It replaces the per-part
/// initial velocity of those nodes; several are applied in the order added, a later one
/// replacing an earlier one on the nodes they share; fixed and prescribed degrees of freedom and
/// tied nodes then take their own velocity. Nodes of rigid parts are refused (a rigid part moves
/// as one body: give the part's initial velocity).
#[derive(Clone, Debug, PartialEq)]
pub struct InitialVelocitySpec {
    /// Node set name.
    pub node_set: String,
    /// Translational velocity [m/s].
    pub velocity_m_s: [f64; 3],
    /// Angular velocity [rad/s] about `point_m`.
    pub angular_velocity_rad_s: [f64; 3],
    /// The point the rotation is about [m] (default the origin).
    pub point_m: [f64; 3],
}

impl InitialVelocitySpec {
    /// A uniform velocity on a node set.
    pub fn uniform(node_set: &str, velocity_m_s: [f64; 3]) -> Self {
        InitialVelocitySpec {
            node_set: node_set.into(),
            velocity_m_s,
            angular_velocity_rad_s: [0.0; 3],
            point_m: [0.0; 3],
        }
    }
}

/// A tied contact (LS-DYNA's `*CONTACT_TIED_NODES_TO_SURFACE`): every node of the slave node
/// set is bound to the point of the master segment set nearest to it, so a fine mesh can be
/// glued to a coarse one. At build each slave node is projected on the nearest master segment
/// (bilinear quad, isoparametric coordinates `(ξ, η)` by Newton); in the step its mass and force
/// go to the segment's four nodes with the weights `N_a(ξ, η)` and it moves with them,
/// `v_s = Σ N_a v_a` (book: theory/fe.md#tied-contact). Both sides must be deformable parts.
#[derive(Clone, Debug, PartialEq)]
pub struct TieSpec {
    /// Tie name (for errors and reports).
    pub name: String,
    /// Slave node set (a segment set's nodes work too: every segment set has its node set).
    pub slave: String,
    /// Master segment set.
    pub master: String,
    /// Largest distance of a slave node from the master surface [m]; `None`: 5 % of the
    /// nearest segment's size `sqrt(A)`. A slave node farther than this from every master
    /// segment is an error.
    pub tolerance_m: Option<f64>,
}

impl TieSpec {
    /// A tie with the default tolerance.
    pub fn new(name: &str, slave: &str, master: &str) -> Self {
        TieSpec {
            name: name.into(),
            slave: slave.into(),
            master: master.into(),
            tolerance_m: None,
        }
    }
}

/// Degrees of freedom as a bit mask: bit 0 = x, bit 1 = y, bit 2 = z.
pub type DofMask = u8;
/// All three translational degrees of freedom.
pub const DOF_XYZ: DofMask = 0b111;

/// Parses `"x"`, `"xy"`, `"xyz"`, ... into a [`DofMask`].
pub fn parse_dofs(s: &str) -> Result<DofMask, StructureError> {
    let mut m = 0;
    for ch in s.chars() {
        m |= match ch {
            'x' | 'X' => 1,
            'y' | 'Y' => 2,
            'z' | 'Z' => 4,
            _ => {
                return Err(StructureError::invalid(
                    "dofs",
                    format!("'{s}': use letters x, y, z"),
                ))
            }
        };
    }
    if m == 0 {
        return Err(StructureError::invalid("dofs", "empty"));
    }
    Ok(m)
}

/// A kinematic constraint on a node set ("part.set").
#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintSpec {
    /// Velocity zero in `dofs`.
    Fixed {
        /// Node set name.
        node_set: String,
        /// Constrained degrees of freedom.
        dofs: DofMask,
    },
    /// Velocity `velocity_m_s[k]·scale(t)` in `dofs`.
    Velocity {
        /// Node set name.
        node_set: String,
        /// Constrained degrees of freedom.
        dofs: DofMask,
        /// Velocity vector [m/s].
        velocity_m_s: [f64; 3],
        /// Time scale factor.
        scale: TimeFunction,
    },
    /// Symmetry plane normal to a global axis (0 = x, 1 = y, 2 = z): normal velocity zero.
    Symmetry {
        /// Node set name (the nodes lying on the plane).
        node_set: String,
        /// Axis normal to the plane.
        axis: usize,
    },
}

/// A load.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadSpec {
    /// Pressure `p(t)` on a segment set (positive pushes into the solid).
    Pressure {
        /// Segment set name.
        segment_set: String,
        /// Pressure [Pa].
        pressure_pa: TimeFunction,
    },
    /// Force `force_n·scale(t)` shared equally by the nodes of a set.
    NodeForce {
        /// Node set name.
        node_set: String,
        /// Total force [N].
        force_n: [f64; 3],
        /// Time scale factor.
        scale: TimeFunction,
    },
}

/// A fluid cavity acting on segment sets through the cavity rule of Andersson (2022) (Section 4.2.1): a
/// segment is loaded only while its centroid lies inside the axial interval.
#[derive(Clone, Debug, PartialEq)]
pub struct CavitySpec {
    /// Cavity name (the coupling addresses it by name).
    pub name: String,
    /// Segment sets wetted by the cavity.
    pub segment_sets: Vec<String>,
    /// A point on the cavity axis [m].
    pub axis_origin_m: [f64; 3],
    /// Axis direction (normalised on build).
    pub axis_direction: [f64; 3],
    /// Axial interval `[s_min, s_max]` measured from the origin along the axis [m].
    pub interval_m: [f64; 2],
    /// Initial pressure [Pa].
    pub initial_pressure_pa: f64,
}

/// A linear spring–damper (small relative displacement) between two node sets, or from a node set
/// to ground. Each node of `node_set_a` gets `k/n` and `c/n`; with `node_set_b` the sets are
/// paired by order (equal sizes) or all to the single node of b.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteSpec {
    /// First node set.
    pub node_set_a: String,
    /// Second node set, or `None` for ground.
    pub node_set_b: Option<String>,
    /// Total stiffness [N/m].
    pub stiffness_n_m: f64,
    /// Total damping [N·s/m].
    pub damping_n_s_m: f64,
    /// Acting direction (normalised), or `None` for all three directions.
    pub direction: Option<[f64; 3]>,
}

/// How a [`StopSpec`] dissipates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopDamping {
    /// Viscous damping while engaged [N·s/m].
    Viscous(f64),
    /// Coefficient of restitution `e` of an impact on the stop (0 ≤ e ≤ 1): the damping of the
    /// engaged linear spring–damper that rebounds with `v_after = −e·v_before`,
    /// `c = 2ζ·sqrt(k·m)`, `ζ = −ln e / sqrt(π² + ln² e)`, with `m` the mass the stop moves (the
    /// rigid body's mass when `node_set_a` lies in one rigid part, else the set's nodal mass;
    /// the reduced mass against `node_set_b`). Book: theory/fe.md#end-stops.
    Restitution(f64),
}

/// A one-sided spring–damper (an end stop, a cushion, a hard impact) along `direction`: node set
/// a moving by `s = (u_a − u_b)·n` relative to b (or to the ground) travels `travel_m` freely;
/// beyond it, with penetration `δ = s − travel_m > 0`, the force on a is
/// `F = −(k·δ + c·(v_a − v_b)·n)·n` (the law of `mechanical.mass`'s soft end stops, no clamp).
/// Stiffness and damping are shared evenly by the nodes of a, as [`DiscreteSpec`].
#[derive(Clone, Debug, PartialEq)]
pub struct StopSpec {
    /// The node set the stop acts on.
    pub node_set_a: String,
    /// The other side, or `None` for ground.
    pub node_set_b: Option<String>,
    /// Direction of the motion of a that closes the stop (normalised when built).
    pub direction: [f64; 3],
    /// Free travel before the stop engages [m] (≥ 0).
    pub travel_m: f64,
    /// Total stiffness [N/m].
    pub stiffness_n_m: f64,
    /// Damping or restitution.
    pub damping: StopDamping,
}

/// A contact between two segment sets.
pub struct ContactSpec {
    /// Contact name.
    pub name: String,
    /// First surface (segment set name).
    pub surface_a: String,
    /// Second surface (segment set name).
    pub surface_b: String,
    /// Normal law.
    pub law: Box<dyn ContactLaw>,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Penalty scale factor f (default 0.1).
    pub penalty_scale: f64,
    /// Soft option: `k = max(f·K·A²/V, 0.5·f·m*/Δt²)` (for dissimilar parts), m* the reduced
    /// mass of slave node and master segment with kinematically driven nodes infinitely heavy
    /// (node integration only).
    pub soft: bool,
    /// Node-to-surface both ways (`true`, default) or a slaves → b segments only.
    pub two_way: bool,
    /// Node (default) or segment (2×2 Gauss points per slave face) integration.
    pub integration: ContactIntegration,
    /// Wear law, accumulated on the slave nodes (hardness from their materials).
    pub wear: Option<Box<dyn WearLaw>>,
}

impl ContactSpec {
    /// A two-way penalty contact with f = 0.1 and no friction.
    pub fn penalty(name: &str, surface_a: &str, surface_b: &str) -> Self {
        ContactSpec {
            name: name.into(),
            surface_a: surface_a.into(),
            surface_b: surface_b.into(),
            law: Box::new(PenaltyLaw),
            friction: 0.0,
            penalty_scale: 0.1,
            soft: false,
            two_way: true,
            integration: ContactIntegration::Node,
            wear: None,
        }
    }

    /// A contact with the given law (two-way, f = 0.1, no friction, node integration).
    pub fn with_law(
        name: &str,
        surface_a: &str,
        surface_b: &str,
        law: Box<dyn ContactLaw>,
    ) -> Self {
        ContactSpec {
            law,
            ..ContactSpec::penalty(name, surface_a, surface_b)
        }
    }

    /// The same contact with a wear law, integrated at the slave faces' Gauss points
    /// ([`ContactIntegration::Segment`]): the pressure wear laws see is then uniform on a
    /// uniformly loaded flat face, where node integration lumps it unevenly (one penalty spring
    /// per node whatever its area: interior nodes too low, edges and corners too high).
    pub fn with_wear(self, wear: Box<dyn WearLaw>) -> Self {
        ContactSpec {
            wear: Some(wear),
            integration: ContactIntegration::Segment,
            ..self
        }
    }
}

/// Integration parameters of the explicit solver, in one place.
#[derive(Clone, Debug, PartialEq)]
pub struct IntegrationParameters {
    /// Time step scale factor on the critical step (TSSFAC, default 0.9).
    pub tssfac: f64,
    /// Fixed time step [s]; `None`: the stable step. With `mass_scaling` it is the target step.
    pub time_step_s: Option<f64>,
    /// Add mass to elements whose stable step is below `time_step_s`.
    pub mass_scaling: bool,
    /// Quadratic bulk viscosity coefficient Q1 (default 1.5).
    pub bulk_q1: f64,
    /// Linear bulk viscosity coefficient Q2 (default 0.06).
    pub bulk_q2: f64,
    /// Gravity [m/s²].
    pub gravity_m_s2: [f64; 3],
    /// Threads for the element and node loops (1: serial, no thread pool).
    pub threads: usize,
    /// Stop when kinetic energy exceeds this many times the reference energy.
    pub blow_up_factor: f64,
}

impl Default for IntegrationParameters {
    fn default() -> Self {
        IntegrationParameters {
            tssfac: 0.9,
            time_step_s: None,
            mass_scaling: false,
            bulk_q1: 1.5,
            bulk_q2: 0.06,
            gravity_m_s2: [0.0; 3],
            threads: 1,
            blow_up_factor: 10.0,
        }
    }
}

pub(crate) struct PartDef {
    pub name: String,
    pub material: usize,
    pub mesh: Mesh,
    pub options: PartOptions,
}

/// What a user-defined set holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SetKind {
    /// Nodes (constraints, node forces, masses, discrete elements).
    #[default]
    Nodes,
    /// Exterior element faces, outward (contacts, pressure loads, cavities, gaps); its nodes
    /// form a node set of the same name.
    Segments,
    /// Elements (history outputs).
    Elements,
}

/// How a user-defined set picks its members (initial configuration).
#[derive(Clone, Debug, PartialEq)]
pub enum SetSelector {
    /// Part-local ids, counted from 0 in the part's mesh (nodes or elements).
    Ids {
        /// Part name.
        part: String,
        /// Ids within the part.
        ids: Vec<u32>,
    },
    /// Inside an axis-aligned box (bounds included): nodes; elements by their centroid; faces
    /// with all their nodes inside.
    Box {
        /// Restrict to one part.
        part: Option<String>,
        /// Lower corner [m].
        min_m: [f64; 3],
        /// Upper corner [m].
        max_m: [f64; 3],
    },
    /// Within `tolerance_m` of a plane: nodes; the elements it cuts; faces lying on it.
    Plane {
        /// Restrict to one part.
        part: Option<String>,
        /// A point of the plane [m].
        point_m: [f64; 3],
        /// Its normal (any length).
        normal: [f64; 3],
        /// Distance tolerance [m].
        tolerance_m: f64,
    },
    /// The whole exterior surface of a part (faces, or their nodes).
    Surface {
        /// Part name.
        part: String,
    },
    /// The members common to two or more sets of the same kind.
    Intersection {
        /// Set names.
        sets: Vec<String>,
    },
}

/// A user-defined set: a name, a kind and a selector.
#[derive(Clone, Debug, PartialEq)]
pub struct SetSpec {
    /// Set name (used as is, without a part prefix; unique).
    pub name: String,
    /// Nodes, segments or elements.
    pub kind: SetKind,
    /// How the members are picked.
    pub select: SetSelector,
}

/// Assembles materials and part meshes into a [`super::Structure`].
///
/// Sets are addressed as `"part.set"` (for example `"striker.zmin"`); every part has the node set
/// `"part.all"`.
#[derive(Default)]
pub struct StructureBuilder {
    pub(crate) params: IntegrationParameters,
    pub(crate) materials: Vec<Material>,
    pub(crate) parts: Vec<PartDef>,
    pub(crate) contacts: Vec<ContactSpec>,
    pub(crate) constraints: Vec<ConstraintSpec>,
    pub(crate) loads: Vec<LoadSpec>,
    pub(crate) cavities: Vec<CavitySpec>,
    pub(crate) discretes: Vec<DiscreteSpec>,
    pub(crate) stops: Vec<StopSpec>,
    pub(crate) masses: Vec<(String, f64)>,
    pub(crate) gaps: Vec<GapSpec>,
    pub(crate) sets: Vec<SetSpec>,
    pub(crate) curves: Vec<CurveSpec>,
    pub(crate) initial_velocities: Vec<InitialVelocitySpec>,
    pub(crate) ties: Vec<TieSpec>,
    /// Half model: only `y ≥ 0` is meshed, `y = 0` is a symmetry plane
    /// ([`StructureBuilder::set_half_model`]).
    pub(crate) half_model: bool,
}

impl StructureBuilder {
    /// An empty model with the given integration parameters.
    pub fn new(params: IntegrationParameters) -> Self {
        StructureBuilder {
            params,
            ..Default::default()
        }
    }

    /// Makes the model a half model with the symmetry plane `y = 0` (book:
    /// structure.md#half-models), as the seed's LS-DYNA model of a hammer that is symmetric
    /// about a plane through its axis: the build keeps each part's elements at `y ≥ 0`, holds
    /// the `y` velocity of every deformable node on the plane and the `y` translation and the
    /// `x`, `z` rotations of every rigid part, and halves what is given for the whole machine:
    /// a rigid part's given mass and inertia, and the totals spread over node sets (node forces,
    /// discrete springs, dampers, stops and masses, coupled node-set forces), a node on the plane
    /// counting half. The structure's own outputs are the half's; a co-simulation hands the
    /// network the whole machine's volumes and flows ([`super::Structure::mirror_count`]).
    pub fn set_half_model(&mut self, half: bool) -> &mut Self {
        self.half_model = half;
        self
    }

    /// Adds a material; names must be unique.
    pub fn add_material(&mut self, m: Material) -> Result<&mut Self, StructureError> {
        m.validate()?;
        if self.materials.iter().any(|x| x.name == m.name) {
            return Err(StructureError::invalid(
                format!("material '{}'", m.name),
                "defined twice",
            ));
        }
        self.materials.push(m);
        Ok(self)
    }

    /// Adds a part made of `material` with its mesh (in global coordinates).
    pub fn add_part(
        &mut self,
        name: &str,
        material: &str,
        mesh: Mesh,
        options: PartOptions,
    ) -> Result<&mut Self, StructureError> {
        if name.is_empty() || name.contains('.') {
            return Err(StructureError::invalid(
                format!("part '{name}'"),
                "names must be non-empty and contain no '.'",
            ));
        }
        if self.parts.iter().any(|p| p.name == name) {
            return Err(StructureError::invalid(
                format!("part '{name}'"),
                "defined twice",
            ));
        }
        let mat = self
            .materials
            .iter()
            .position(|m| m.name == material)
            .ok_or_else(|| {
                StructureError::unknown(
                    "material",
                    material,
                    self.materials.iter().map(|m| m.name.as_str()),
                )
            })?;
        if mesh.elements.is_empty() {
            return Err(StructureError::invalid(
                format!("part '{name}'"),
                "mesh has no elements",
            ));
        }
        let nn = mesh.nodes.len() as u32;
        if let Some(e) = mesh
            .elements
            .iter()
            .position(|e| e.iter().any(|&n| n >= nn))
        {
            return Err(StructureError::invalid(
                format!("part '{name}' element {e}"),
                "node index out of range",
            ));
        }
        if options.damping_per_s < 0.0 || !options.damping_per_s.is_finite() {
            return Err(StructureError::invalid(
                format!("part '{name}' damping"),
                "must be ≥ 0",
            ));
        }
        self.parts.push(PartDef {
            name: name.into(),
            material: mat,
            mesh,
            options,
        });
        Ok(self)
    }

    /// Adds a contact.
    pub fn add_contact(&mut self, c: ContactSpec) -> &mut Self {
        self.contacts.push(c);
        self
    }

    /// Adds a constraint.
    pub fn add_constraint(&mut self, c: ConstraintSpec) -> &mut Self {
        self.constraints.push(c);
        self
    }

    /// Adds a load.
    pub fn add_load(&mut self, l: LoadSpec) -> &mut Self {
        self.loads.push(l);
        self
    }

    /// Adds a cavity (pressure settable each step with [`super::Structure::set_cavity_pressure`]).
    pub fn add_cavity(&mut self, c: CavitySpec) -> &mut Self {
        self.cavities.push(c);
        self
    }

    /// Adds a discrete spring–damper.
    pub fn add_discrete(&mut self, d: DiscreteSpec) -> &mut Self {
        self.discretes.push(d);
        self
    }

    /// Adds a one-sided spring–damper (an end stop).
    pub fn add_stop(&mut self, d: StopSpec) -> &mut Self {
        self.stops.push(d);
        self
    }

    /// Adds a sealing gap (evaluated by [`super::Structure::update_gaps`]).
    pub fn add_gap(&mut self, g: GapSpec) -> &mut Self {
        self.gaps.push(g);
        self
    }

    /// Adds a named set of nodes, segments or elements, usable wherever a `"part.set"` name is
    /// (a set may intersect the sets added before it). Checked at build.
    pub fn add_set(&mut self, s: SetSpec) -> &mut Self {
        self.sets.push(s);
        self
    }

    /// Adds a discrete mass [kg] shared equally by the nodes of a set.
    pub fn add_mass(&mut self, node_set: &str, mass_kg: f64) -> &mut Self {
        self.masses.push((node_set.into(), mass_kg));
        self
    }

    /// Adds a named load curve, which any time function may name
    /// ([`TimeFunction::Curve`]). Names must be unique; the points are checked here (at least
    /// one, finite, times non-decreasing; `time_scale > 0`).
    pub fn add_curve(&mut self, c: CurveSpec) -> Result<&mut Self, StructureError> {
        c.validate()?;
        if self.curves.iter().any(|x| x.name == c.name) {
            return Err(StructureError::invalid(
                format!("curve '{}'", c.name),
                "defined twice",
            ));
        }
        self.curves.push(c);
        Ok(self)
    }

    /// Adds an initial velocity on a node set (applied after the parts' initial velocities,
    /// in the order added). Checked at build.
    pub fn add_initial_velocity(&mut self, v: InitialVelocitySpec) -> &mut Self {
        self.initial_velocities.push(v);
        self
    }

    /// Adds a tied contact between a slave node set and a master segment set. Checked at build.
    pub fn add_tie(&mut self, t: TieSpec) -> &mut Self {
        self.ties.push(t);
        self
    }
}
