//! Assembly of a [`Structure`] from a [`StructureBuilder`], phase by phase.
//!
//! [`StructureBuilder::build`] lists the phases the way [`Structure::step`] lists its stages;
//! each phase is a function in its own module that takes what the earlier phases produced.

mod constraints;
mod contacts;
mod discrete;
mod gaps;
mod loads;
mod mass;
mod numbering;
mod rigid_bodies;
mod time_step;

pub(crate) use constraints::rigid_constraint_error;

use super::element::ElementState;
use super::error::StructureError;
use super::model::StructureBuilder;
use super::schedule::Execution;
use super::solver::Structure;
use super::state::{Clock, ElementData, EnergyLedger, Loads, NodeState};

impl StructureBuilder {
    /// Assembles the model: global numbering, lumped masses, stable step and mass scaling, rigid
    /// bodies, constraints, loads, discrete elements, contacts, gaps and the element schedule.
    pub fn build(self) -> Result<Structure, StructureError> {
        let StructureBuilder {
            params,
            materials,
            parts: defs,
            contacts: contact_specs,
            constraints: constraint_specs,
            loads: load_specs,
            cavities: cavity_specs,
            discretes: discrete_specs,
            masses: discrete_masses,
            gaps: gap_specs,
        } = self;
        check_parameters(&params, defs.len())?;
        let mut topo = numbering::number(&params, materials, &defs); //    nodes, elements, sets
        let mut masses = mass::lump(&params, &defs, &discrete_masses, &mut topo)?; // ρV/8, Δt_e
        let mut step =
            time_step::choose(&params, &defs, &constraint_specs, &mut topo, &mut masses)?; // Δt, mass scaling
        let rigid = rigid_bodies::assemble(&defs, &mut topo, &masses.nodal)?; // Newton–Euler bodies
        let mut vel = rigid_bodies::initial_velocities(&defs, &topo, &masses.nodal); // v0 + ω × r
        let cons = constraints::apply(&constraint_specs, &topo, &mut vel)?; // fixed, symmetry, velocity
        let loads = loads::resolve(&load_specs, &cavity_specs, &topo)?; //   pressures, forces, cavities
        let discretes = discrete::assemble(
            &discrete_specs,
            &topo,
            &masses.nodal,
            params.tssfac,
            step.dt,
        )?; // springs, dampers
        let contacts = contacts::assemble(
            contact_specs,
            &topo,
            &masses,
            &rigid,
            &cons.fixed_mask,
            &cons.prescribed,
        )?; // penalty contacts
        let contact_warning =
            contacts::limit_time_step(&contacts, &params, &topo, &masses, &mut step)?; // contact Δt
        let gaps = gaps::resolve(gap_specs, &topo)?; //                       sealing gaps
        let exec = schedule(&mut topo, params.threads)?; //                   element schedule, threads

        let nn = topo.pos0.len();
        let ne = topo.conn.len();
        let np = topo.parts.len();
        let mut s = Structure {
            params,
            nodes: NodeState {
                pos: topo.pos0.clone(),
                vel_old: vel.clone(),
                vel,
                force: vec![[0.0; 3]; nn],
                mass: masses.nodal,
                fixed_mask: cons.fixed_mask,
            },
            elements: ElementData {
                state: vec![ElementState::default(); ne],
                hourglass: vec![[0.0; 12]; ne],
                len: masses.elem_len,
            },
            topo,
            exec,
            rigid,
            discretes,
            contacts,
            gaps,
            loads: Loads {
                pressure: loads.pressure,
                cavities: loads.cavities,
                node_forces: loads.node_forces,
                prescribed: cons.prescribed,
                functions: cons.functions,
                coupled_forces: Vec::new(),
                coupled_velocities: Vec::new(),
            },
            clock: Clock::new(step.dt, step.stable, step.stable_limit),
            energy: EnergyLedger::new(np),
            warnings: Vec::new(),
        };
        s.compute_kinetic_energy_now();
        s.energy.initial_energy = s.energy.ke_part.iter().sum();
        s.begin_exchange(); // volume changes count from the initial configuration
        s.warnings.extend(contact_warning);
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
        Ok(s)
    }
}

/// Phase 0: the integration parameters and at least one part.
fn check_parameters(
    params: &super::model::IntegrationParameters,
    parts: usize,
) -> Result<(), StructureError> {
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
fn schedule(
    topo: &mut super::state::Topology,
    threads: usize,
) -> Result<Execution, StructureError> {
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
