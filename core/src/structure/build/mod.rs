//! Assembly of a [`Structure`] from a [`StructureBuilder`], phase by phase.
//!
//! [`StructureBuilder::build`] lists the phases the way [`Structure::step`] lists its stages;
//! each phase is a function in its own module that takes what the earlier phases produced.

mod constraints;
mod contacts;
mod curves;
mod discrete;
mod gaps;
mod half_model;
mod loads;
mod mass;
mod node_velocities;
mod numbering;
mod rigid_bodies;
mod sets;
mod ties;
mod time_step;

pub(crate) use constraints::rigid_constraint_error;
pub(crate) use curves::resolve_time_function;

use super::contact::ContactIntegration;
use super::element::ElementState;
use super::error::StructureError;
use super::model::{IntegrationParameters, StructureBuilder};
use super::schedule::Execution;
use super::solver::Structure;
use super::state::{Clock, ElementData, EnergyLedger, Loads, NodeState, Topology};

impl StructureBuilder {
    /// Assembles the model phase by phase: global numbering, lumped masses, stable step and mass
    /// scaling, rigid bodies, initial velocities (parts, then node sets), constraints, loads
    /// (curve names resolved), discrete elements, contacts, ties, gaps and the element schedule.
    pub fn build(mut self) -> Result<Structure, StructureError> {
        let b = &mut self;
        check_parameters(b)?; //                                 TSSFAC, at least one part
        let plane_tol = half_model::plane_tolerance_m(b);
        half_model::cut(b)?; //                                   half model: y ≥ 0, rigid parts
        let mut topo = numbering::number(b); //                  nodes, elements, "part.set" sets
        if b.half_model {
            topo.on_plane = topo.pos0.iter().map(|x| x[1].abs() <= plane_tol).collect();
        }
        sets::define(b, &mut topo)?; //                          the user's named sets
        let mut m = mass::lump(b, &mut topo)?; //                ρV/8, discrete masses, Δt_e
        let mut step = time_step::choose(b, &mut topo, &mut m)?; // Δt, global estimate, scaling
        let rigid = rigid_bodies::assemble(b, &mut topo, &m)?; //  Newton–Euler bodies
        let mut vel = rigid_bodies::initial_velocities(b, &topo, &m); // v0 + ω × (x − x_c)
        node_velocities::apply(b, &topo, &mut vel)?; //          node sets: v0 + ω × (x − x0)
        let mut cons = constraints::apply(b, &topo, &mut vel)?; // fixed, symmetry, velocity
        let loads = loads::resolve(b, &topo)?; //                pressures, node forces, cavities
        let discretes = discrete::assemble(b, &topo, &m, &rigid, &step)?; // springs, stops (vs Δt)
        let specs = std::mem::take(&mut b.contacts);
        let contacts = contacts::assemble(specs, &topo, &m, &rigid, &cons)?; // penalty contacts
        let warning = contacts::limit_time_step(&contacts, &b.params, &topo, &m, &mut step)?;
        let ties = ties::assemble(b, &topo, &mut m, &mut cons, &mut vel)?; // slaves → masters
        let gaps = gaps::resolve(std::mem::take(&mut b.gaps), &topo)?; // sealing gaps
        let exec = schedule(&mut topo, b.params.threads)?; //    element schedule, threads
        let assembled = Assembled {
            topo,
            masses: m,
            step,
            rigid,
            vel,
            cons,
            loads,
            discretes,
            contacts,
            ties,
            gaps,
            exec,
            curves: std::mem::take(&mut b.curves),
        };
        Ok(finish(self.params, assembled, warning))
    }
}

/// What the phases produced.
struct Assembled {
    topo: Topology,
    masses: mass::Masses,
    step: time_step::TimeStep,
    rigid: Vec<super::rigid::RigidBody>,
    vel: Vec<[f64; 3]>,
    cons: constraints::Constraints,
    loads: loads::ResolvedLoads,
    discretes: Vec<super::state::Discrete>,
    contacts: Vec<super::contact::Contact>,
    ties: Vec<super::state::Tie>,
    gaps: Vec<super::gap::Gap>,
    exec: Execution,
    curves: Vec<super::model::CurveSpec>,
}

/// The structure at rest in its initial state: initial kinetic energy, warnings (the contacts'
/// limit on the step, mass scaling), cavity volumes as the first exchange's reference.
fn finish(
    params: IntegrationParameters,
    a: Assembled,
    contact_warning: Option<String>,
) -> Structure {
    let nn = a.topo.pos0.len();
    let ne = a.topo.conn.len();
    let np = a.topo.parts.len();
    let mut s = Structure {
        params,
        nodes: NodeState {
            pos: a.topo.pos0.clone(),
            vel_old: a.vel.clone(),
            vel: a.vel,
            force: vec![[0.0; 3]; nn],
            reaction: vec![[0.0; 3]; nn],
            mass: a.masses.nodal,
            fixed_mask: a.cons.fixed_mask,
        },
        elements: ElementData {
            state: vec![ElementState::default(); ne],
            hourglass: vec![[0.0; 12]; ne],
            len: a.masses.elem_len,
        },
        topo: a.topo,
        exec: a.exec,
        rigid: a.rigid,
        discretes: a.discretes,
        contacts: a.contacts,
        ties: a.ties,
        curves: a.curves,
        gaps: a.gaps,
        loads: Loads {
            pressure: a.loads.pressure,
            cavities: a.loads.cavities,
            node_forces: a.loads.node_forces,
            prescribed: a.cons.prescribed,
            functions: a.cons.functions,
            coupled_forces: Vec::new(),
            coupled_velocities: Vec::new(),
            coupled_pressures: Vec::new(),
        },
        clock: Clock::new(a.step.dt, a.step.stable, a.step.stable_limit),
        energy: EnergyLedger::new(np),
        warnings: Vec::new(),
        preload: None,
    };
    s.compute_kinetic_energy_now();
    s.energy.initial_energy = s.energy.ke_part.iter().sum();
    s.begin_exchange(); // volume changes count from the initial configuration
    s.warnings.extend(contact_warning);
    for c in &s.contacts {
        if c.wear.is_some() && c.integration == ContactIntegration::Node {
            s.warnings.push(format!(
                "contact '{}': wear with node integration — one penalty spring per slave node \
                 whatever its area gives a flat face too little pressure inside and too much at \
                 its edges and corners, and wear follows; integration = \"segment\" (the \
                 default with wear) integrates the pressure over the faces",
                c.name
            ));
        }
    }
    for p in &s.topo.parts {
        if p.added_mass_kg > 0.0 {
            s.warnings.push(format!(
                "mass scaling added {:.4e} kg ({:.3} %) to part '{}'",
                p.added_mass_kg,
                100.0 * p.added_mass_kg / p.mass_kg,
                p.name
            ));
        }
    }
    s
}

/// Phase 0: the integration parameters and at least one part.
fn check_parameters(b: &StructureBuilder) -> Result<(), StructureError> {
    let (params, parts) = (&b.params, b.parts.len());
    if !(params.tssfac > 0.0 && params.tssfac <= 1.0) {
        return Err(StructureError::invalid(
            "tssfac",
            format!("must be in (0, 1], got {}", params.tssfac),
        ));
    }
    if parts == 0 {
        return Err(StructureError::invalid("structure", "no parts"));
    }
    Ok(())
}

/// Phase 10: the element ranges of the deformable parts (the fused kernel runs part by part),
/// their coloured schedule and the thread pool.
fn schedule(topo: &mut Topology, threads: usize) -> Result<Execution, StructureError> {
    let mut deformable_ranges = Vec::new();
    for (pi, p) in topo.parts.iter().enumerate() {
        if p.rigid.is_none() {
            deformable_ranges.push((pi, p.elements.clone()));
        }
    }
    topo.deformable_ranges = deformable_ranges;
    Execution::new(
        &topo.conn,
        &topo.deformable_ranges,
        topo.pos0.len(),
        threads,
    )
}
