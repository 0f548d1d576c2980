//! Phase 8: contacts — slave nodes with tributary areas, master segments with penalty stiffness
//! `f·K·A²/V` — and the stable step of the penalty springs.

use std::collections::{BTreeMap, HashMap};

use super::super::contact::{Contact, ContactSideState, SideData};
use super::super::error::StructureError;
use super::super::mesh::{face_key, norm, quad_area_vector, HEX_FACES};
use super::super::model::{ContactSpec, IntegrationParameters};
use super::super::rigid::RigidBody;
use super::super::state::Topology;
use super::super::wear::WearState;
use super::constraints::Constraints;
use super::mass::Masses;
use super::time_step::{dt_e_min, TimeStep};

/// Builds the contacts. The nodal masses for their stability caps are effective ones:
/// kinematically driven nodes (fixed, fully prescribed, fixed rigid parts) are infinitely heavy;
/// nodes of free rigid parts carry their share of the body mass.
pub(super) fn assemble(
    specs: Vec<ContactSpec>,
    topo: &Topology,
    masses: &Masses,
    rigid: &[RigidBody],
    cons: &Constraints,
) -> Result<Vec<Contact>, StructureError> {
    let (fixed_mask, prescribed) = (&cons.fixed_mask, &cons.prescribed);
    let (conn, pos0, mass) = (&topo.conn, &topo.pos0, &masses.nodal);
    let (parts, elem_part, node_part) = (&topo.parts, &topo.elem_part, &topo.node_part);
    let materials = &topo.materials;
    let vol = &masses.vol;
    let nn = pos0.len();
    let mut face_owner: HashMap<[u32; 4], usize> = HashMap::new();
    for (e, c) in conn.iter().enumerate() {
        for f in HEX_FACES {
            if let Some(k) = face_key(&[c[f[0]], c[f[1]], c[f[2]], c[f[3]]]) {
                face_owner.insert(k, e);
            }
        }
    }
    let mut eff_mass = mass.clone();
    for b in rigid {
        let m_el: f64 = mass[b.nodes.clone()].iter().sum();
        for i in b.nodes.clone() {
            eff_mass[i] = if b.fixed {
                f64::INFINITY
            } else {
                mass[i] * b.mass_kg / m_el
            };
        }
    }
    for (i, &m) in fixed_mask.iter().enumerate() {
        if m & 0b111 == 0b111 {
            eff_mass[i] = f64::INFINITY;
        }
    }
    {
        let mut pm = vec![0u8; nn];
        for p in prescribed {
            pm[p.node as usize] |= p.dofs;
        }
        for (i, m) in pm.iter().enumerate() {
            if (m | fixed_mask[i]) & 0b111 == 0b111 {
                eff_mass[i] = f64::INFINITY;
            }
        }
    }
    let mut contacts = Vec::new();
    for cs in specs {
        let sa = topo.segment_set(&cs.surface_a)?.clone();
        let sb = topo.segment_set(&cs.surface_b)?.clone();
        if !(cs.penalty_scale > 0.0) || !(cs.friction >= 0.0) {
            return Err(StructureError::invalid(
                format!("contact '{}'", cs.name),
                "penalty scale must be > 0 and friction ≥ 0",
            ));
        }
        let mk_side = |slave_segs: &[[u32; 4]], master: &[[u32; 4]]| -> SideData {
            let mut area: BTreeMap<u32, f64> = BTreeMap::new();
            for s in slave_segs {
                let a = norm(quad_area_vector(s.map(|n| pos0[n as usize])));
                let mut uniq = s.to_vec();
                uniq.sort_unstable();
                uniq.dedup();
                for n in &uniq {
                    *area.entry(*n).or_default() += a / uniq.len() as f64;
                }
            }
            let slaves: Vec<u32> = area.keys().copied().collect();
            let areas: Vec<f64> = area.values().copied().collect();
            let seff: Vec<f64> = slaves.iter().map(|&n| eff_mass[n as usize]).collect();
            let mut mk = Vec::new();
            let mut me = Vec::new();
            let mut ma = Vec::new();
            for s in master {
                let a = norm(quad_area_vector(s.map(|n| pos0[n as usize])));
                let (v, kb) = match face_key(s).and_then(|k| face_owner.get(&k)) {
                    Some(&e) => (
                        vol[e],
                        materials[parts[elem_part[e] as usize].material].bulk_modulus_pa(),
                    ),
                    None => {
                        let p = node_part[s[0] as usize] as usize;
                        (a.powf(1.5), materials[parts[p].material].bulk_modulus_pa())
                    }
                };
                mk.push(cs.penalty_scale * kb * a * a / v);
                me.push(s.iter().map(|&n| eff_mass[n as usize]).sum::<f64>() / 4.0);
                ma.push(a.max(f64::MIN_POSITIVE));
            }
            SideData {
                slaves,
                slave_area: areas,
                slave_eff_mass: seff,
                slave_segments: slave_segs.to_vec(),
                master: master.to_vec(),
                master_k: mk,
                master_eff_mass: me,
                master_area: ma,
            }
        };
        let mut datas = vec![mk_side(&sa, &sb)];
        if cs.two_way {
            datas.push(mk_side(&sb, &sa));
        }
        let wear_history = cs
            .wear
            .as_ref()
            .map(|law| law.history_variables())
            .unwrap_or_default();
        check_history_names(&cs.name, &wear_history)?;
        let mut sides = Vec::new();
        for d in datas {
            let hardness = if cs.wear.is_some() {
                let mut h = Vec::with_capacity(d.slaves.len());
                for &n in &d.slaves {
                    let m = &materials[parts[node_part[n as usize] as usize].material];
                    h.push(m.hardness_pa.ok_or_else(|| {
                        StructureError::invalid(
                            format!("contact '{}' wear", cs.name),
                            format!("material '{}' has no hardness_pa", m.name),
                        )
                    })?);
                }
                Some(h)
            } else {
                None
            };
            let mut side = ContactSideState::new(d, cs.integration);
            side.wear = hardness.map(|h| WearState::new(h, &wear_history));
            sides.push(side);
        }
        contacts.push(Contact {
            name: cs.name,
            law: cs.law,
            friction: cs.friction,
            penalty_scale: cs.penalty_scale,
            soft: cs.soft,
            sides,
            energy_j: 0.0,
            integration: cs.integration,
            wear: cs.wear,
            wear_history,
        });
    }
    Ok(contacts)
}

/// A wear law's history variables must have distinct names of letters, digits and `_` (they
/// name VTU arrays).
fn check_history_names(
    contact: &str,
    history: &[super::super::wear::WearHistoryVariable],
) -> Result<(), StructureError> {
    for (i, h) in history.iter().enumerate() {
        let ok = !h.name.is_empty()
            && h.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(StructureError::invalid(
                format!("contact '{contact}' wear law"),
                format!("history variable '{}': use letters, digits and _", h.name),
            ));
        }
        if history[..i].iter().any(|o| o.name == h.name) {
            return Err(StructureError::invalid(
                format!("contact '{contact}' wear law"),
                format!("history variable '{}' is declared twice", h.name),
            ));
        }
    }
    Ok(())
}

/// Penalty contact in the stable step; returns a warning when the springs cost more than 1 % of
/// the element step.
///
/// The contact springs stiffen the slave nodes and the master surface; unaccounted, a stiff
/// master (a thin, wide plate segment: k = f·K·A²/V is large) under light slave nodes (the
/// corners of a coarse block) exceeds the element step. LS-DYNA checks each penalty spring with
/// the nodal masses against the step and only warns ("the time step size should not exceed ...
/// to avoid contact instabilities ... scale the penalty"); here the step is reduced instead, with
/// a warning, so the model as given runs stably. Per slave node, with the contact frequencies of
/// `Contact::add_stability_terms` and the frequency ω_e = 2/Δt_crit of the elements there (Weyl:
/// λ_max(K_e + K_c) ≤ λ_max(K_e) + λ_max(K_c)), the central difference needs
/// Δt·sqrt(ω_e² + ω_c² + ω_soft²) ≤ 2·TSSFAC (Δt ≤ 2/ω_max: Belytschko, Liu & Moran, Nonlinear
/// Finite Elements for Continua and Structures, Ch. 6), with ω_soft²Δt² = 0.5·f for the soft
/// option, so Δt ≤ sqrt(4·TSSFAC² − 0.5·f)/sqrt(ω_e² + ω_c²).
pub(super) fn limit_time_step(
    contacts: &[Contact],
    params: &IntegrationParameters,
    topo: &Topology,
    masses: &Masses,
    step: &mut TimeStep,
) -> Result<Option<String>, StructureError> {
    let mut contact_warning = None;
    if contacts.is_empty() {
        return Ok(contact_warning);
    }
    let (conn, dt_e) = (&topo.conn, &masses.dt_e);
    let nn = topo.pos0.len();
    let ne = conn.len();
    let (global_est, scaled_to) = (step.global_est, step.scaled_to);
    let tssfac = params.tssfac;
    // The mesh's own frequency at a node: its elements' estimate, but at least the
    // global estimate where that is the lower step (coarse parts, light nodes).
    let w_global = if global_est.is_finite() && global_est < dt_e_min(dt_e, scaled_to) {
        2.0 * tssfac / global_est
    } else {
        0.0
    };
    let mut node_omega = vec![0.0; nn];
    for e in 0..ne {
        if dt_e[e].is_finite() {
            let w = (2.0 * tssfac / dt_e[e].max(scaled_to)).max(w_global);
            for &n in &conn[e] {
                node_omega[n as usize] = f64::max(node_omega[n as usize], w);
            }
        }
    }
    let (mut w_el2, mut w_c2, mut soft) = (vec![0.0; nn], vec![0.0; nn], vec![0.0; nn]);
    for c in contacts {
        c.add_stability_terms(&node_omega, &mut w_el2, &mut w_c2, &mut soft);
    }
    let (mut min_step, mut node) = (f64::INFINITY, usize::MAX);
    for a in 0..nn {
        if w_c2[a] == 0.0 && soft[a] == 0.0 {
            continue;
        }
        let room = 4.0 * tssfac * tssfac - soft[a];
        if !(room > 0.0) {
            return Err(StructureError::invalid(
                "soft contact",
                format!(
                    "node {a}: the soft penalty scales 0.5·Σf = {:.3} leave no stable step \
                     at TSSFAC {tssfac} (need 0.5·f < 4·TSSFAC²)",
                    soft[a]
                ),
            ));
        }
        let w2 = w_el2[a] + w_c2[a];
        let d = if w2 > 0.0 {
            room.sqrt() / w2.sqrt()
        } else {
            f64::INFINITY
        };
        if d < min_step {
            (min_step, node) = (d, a);
        }
    }
    let stable = step.stable;
    if min_step < stable {
        let name = contacts
            .iter()
            .find(|c| {
                c.sides
                    .iter()
                    .any(|sd| sd.slave_nodes.binary_search(&(node as u32)).is_ok())
            })
            .map(|c| c.name.clone())
            .unwrap_or_default();
        let limit = format!(
            "contact '{name}' at slave node {node} (penalty springs with the elements \
             there; a smaller penalty_scale or the soft option allows a larger step)"
        );
        if params.time_step_s.is_some() && step.dt > min_step * (1.0 + 1e-12) {
            return Err(StructureError::UnstableTimeStep {
                requested_s: step.dt,
                stable_s: min_step,
                limit,
            });
        }
        // Warn when the springs cost more than 1 % of the element step.
        if stable.is_finite() && min_step < 0.99 * stable {
            contact_warning = Some(format!(
                "{limit} limits the time step to {min_step:.4e} s (elements alone: {stable:.4e} s)"
            ));
        }
        step.stable = min_step;
        step.stable_limit = limit;
        if params.time_step_s.is_none() {
            step.dt = min_step;
        }
    }
    Ok(contact_warning)
}
