//! Phase 2: lumped masses `ρV/8` per node, discrete masses, element volumes and critical steps.

use super::super::element::{element_critical_step, hex_volume};
use super::super::error::StructureError;
use super::super::model::StructureBuilder;
use super::super::state::Topology;

/// Nodal masses and the element quantities the later phases need.
pub(super) struct Masses {
    /// Lumped nodal masses [kg] (mass scaling adds to them).
    pub nodal: Vec<f64>,
    /// Initial element volumes [m³].
    pub vol: Vec<f64>,
    /// Element stable steps `TSSFAC·L_e/c_eff` [s] (∞ for rigid parts).
    pub dt_e: Vec<f64>,
    /// Element lengths `[L_e, V^(2/3)]`.
    pub elem_len: Vec<[f64; 2]>,
}

/// Lumps `ρV/8` to each node of each element, adds the discrete masses and sets the parts' mass
/// and own stable step. A non-positive element volume is an error.
pub(super) fn lump(b: &StructureBuilder, topo: &mut Topology) -> Result<Masses, StructureError> {
    let (params, defs, discrete_masses) = (&b.params, &b.parts, &b.masses);
    let (conn, pos0, elem_part) = (&topo.conn, &topo.pos0, &topo.elem_part);
    let nn = pos0.len();
    let ne = conn.len();
    let mut mass = vec![0.0; nn];
    let mut vol = vec![0.0; ne];
    let mut dt_e = vec![f64::INFINITY; ne];
    let mut elem_len = vec![[0.0; 2]; ne];
    for e in 0..ne {
        let p = conn[e].map(|n| pos0[n as usize]);
        let x = p.map(|q| q[0]);
        let y = p.map(|q| q[1]);
        let z = p.map(|q| q[2]);
        let v = hex_volume(&x, &y, &z);
        let part = &topo.parts[elem_part[e] as usize];
        if !(v > 0.0) {
            return Err(StructureError::NegativeVolume {
                element: e,
                part_element: e - part.elements.start,
                part: part.name.clone(),
                time_s: 0.0,
                volume_m3: v,
            });
        }
        vol[e] = v;
        elem_len[e] = [element_critical_step(&p, 1.0), v.powf(2.0 / 3.0)];
        if !defs[elem_part[e] as usize].options.rigid {
            // Stable step with the linear bulk viscosity (LS-DYNA Theory Manual §20.2):
            // Δt_e = TSSFAC·L_e/(Q + sqrt(Q² + c²)), Q = Q2·c (the quadratic term vanishes
            // at rest). Without it, Q2 = 0.06 with viscous hourglass control at QH = 0.1
            // goes unstable at 0.9·L_e/c on cube meshes.
            let q = params.bulk_q2 * part.params.c;
            let c_eff = q + (q * q + part.params.c * part.params.c).sqrt();
            dt_e[e] = params.tssfac * element_critical_step(&p, c_eff);
        }
        let me = part.params.rho * v;
        for &n in &conn[e] {
            mass[n as usize] += me / 8.0;
        }
    }
    for p in topo.parts.iter_mut() {
        p.mass_kg = p.elements.clone().map(|e| vol[e] * p.params.rho).sum();
        p.stable_step_s = p
            .elements
            .clone()
            .map(|e| dt_e[e])
            .fold(f64::INFINITY, f64::min);
    }
    // Discrete masses.
    for (set, m) in discrete_masses {
        let nodes = topo.node_set(set)?;
        if !(*m >= 0.0) {
            return Err(StructureError::invalid(
                format!("mass on '{set}'"),
                "must be ≥ 0",
            ));
        }
        for (&n, w) in nodes.iter().zip(topo.shares(nodes)) {
            mass[n as usize] += m * w;
        }
    }
    Ok(Masses {
        nodal: mass,
        vol,
        dt_e,
        elem_len,
    })
}
