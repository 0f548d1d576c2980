//! The structure's state for a restart file (book: model-files.md#restart-files): every field the
//! step changes — nodes, elements, rigid bodies, discrete elements, contacts with their wear,
//! gaps, loads and cavities, the energy ledger and the clock. What the build fixes (topology,
//! masses' layout, sets, the element schedule) is rebuilt from the model.

use nalgebra::{Matrix3, Rotation3};

use super::contact::ContactSideState;
use super::solver::Structure;
use super::wear::WearState;
use crate::checkpoint::StateVisitor;

impl Structure {
    /// Saves (or, with a restoring visitor, restores) the structure's state: a restored
    /// structure steps on exactly as the saved one would have. The structure must be built
    /// from the same model; a restore stops at the first part whose size does not fit.
    pub fn checkpoint(&mut self, s: &mut StateVisitor<'_>) {
        s.section("structure clock");
        self.clock.checkpoint(s);

        s.section("structure nodes");
        let n = &mut self.nodes;
        s.f64_arrays(&mut n.pos);
        s.f64_arrays(&mut n.vel);
        s.f64_arrays(&mut n.vel_old);
        s.f64_arrays(&mut n.force);
        s.f64_arrays(&mut n.reaction);
        s.f64s(&mut n.mass);

        s.section("structure elements");
        let e = &mut self.elements;
        let mut count = e.state.len();
        s.usize(&mut count);
        if count != e.state.len() {
            s.fail(format!(
                "{count} elements in the file, {} in the model",
                e.state.len()
            ));
            return;
        }
        for st in &mut e.state {
            s.f64s(&mut st.stress);
            s.f64(&mut st.internal_energy_j);
            s.f64(&mut st.hourglass_energy_j);
        }
        s.f64_arrays(&mut e.hourglass);
        s.f64_arrays(&mut e.len);

        s.section("structure discrete elements");
        for d in &mut self.discretes {
            s.f64s(&mut d.force);
        }

        s.section("structure rigid bodies");
        for b in &mut self.rigid {
            s.f64s(b.com_m.as_mut_slice());
            s.f64s(b.velocity_m_s.as_mut_slice());
            s.f64s(b.angular_momentum.as_mut_slice());
            s.f64s(b.angular_velocity_rad_s.as_mut_slice());
            let mut r: Matrix3<f64> = *b.rotation.matrix();
            s.f64s(r.as_mut_slice());
            if s.is_restoring() {
                // The saved matrix is a rotation already (bit for bit the one saved).
                b.rotation = Rotation3::from_matrix_unchecked(r);
                // Its nodes' velocities are the restored ones.
                b.at_rest = false;
            }
        }

        for c in &mut self.contacts {
            s.section(&format!("contact '{}'", c.name));
            s.f64(&mut c.energy_j);
            let mut sides = c.sides.len();
            s.usize(&mut sides);
            if sides != c.sides.len() {
                s.fail("another number of contact sides");
                return;
            }
            for side in &mut c.sides {
                side_checkpoint(side, s);
            }
        }

        for g in &mut self.gaps {
            s.section(&format!("gap '{}'", g.name));
            s.f64s(&mut g.signals);
            s.bool(&mut g.valid);
        }

        s.section("structure loads");
        let l = &mut self.loads;
        for p in &mut l.pressure {
            s.f64_arrays(&mut p.load.seg_force);
            s.f64(&mut p.load.work_j);
        }
        for c in &mut l.cavities {
            s.section(&format!("cavity '{}'", c.name));
            s.f64_arrays(&mut c.load.seg_force);
            s.f64(&mut c.load.work_j);
            s.f64s(&mut c.interval_m);
            s.f64(&mut c.pressure_pa);
            bools(s, &mut c.inside);
            s.f64(&mut c.exchange_volume_m3);
            s.option_with(
                &mut c.split,
                || (Vec::new(), 0.0),
                |s, (moving, fixed_volume)| {
                    let mut n = moving.len() as u64;
                    s.u64(&mut n);
                    if s.is_restoring() {
                        if n > c.load.segments.len() as u64 {
                            s.fail("more moving segments than segments");
                            return;
                        }
                        moving.resize(n as usize, 0);
                    }
                    s.u32s(moving);
                    s.f64(fixed_volume);
                },
            );
            s.option_with(
                &mut c.end_volume,
                || (0, 0.0),
                |s, (step, v)| {
                    s.u64(step);
                    s.f64(v);
                },
            );
        }
        if s.is_restoring() {
            // The axial profiles are not saved: they follow from the restored split and bodies
            // exactly as the saved run built them.
            for c in &mut l.cavities {
                c.axial = None;
            }
        }
        s.section("structure node forces");
        for f in &mut l.node_forces {
            s.f64s(&mut f.current);
            s.f64(&mut f.work_j);
        }
        for f in &mut l.coupled_forces {
            s.f64s(&mut f.total_n);
            s.f64(&mut f.work_j);
        }
        for v in &mut l.coupled_velocities {
            s.f64s(&mut v.velocity_m_s);
            s.f64s(&mut v.reaction_n);
            s.f64s(&mut v.impulse_n_s);
            s.f64(&mut v.work_j);
        }
        for p in &mut l.coupled_pressures {
            s.f64(&mut p.pressure_pa);
            s.f64_arrays(&mut p.load.seg_force);
            s.f64(&mut p.load.work_j);
        }

        s.section("structure energy");
        let en = &mut self.energy;
        s.f64s(&mut en.ke_part);
        s.f64s(&mut en.damp_part);
        for v in [
            &mut en.gravity_work,
            &mut en.reaction_work,
            &mut en.discrete_energy,
            &mut en.abs_work,
            &mut en.initial_energy,
        ] {
            s.f64(v);
        }
        for p in &en.peak_internal_part {
            let mut v = p.get();
            s.f64(&mut v);
            p.set(v);
        }
        if s.is_restoring() && !s.failed() {
            self.build_axial_splits();
        }
    }
}

/// Flags, one byte each, of a length the model fixes.
fn bools(s: &mut StateVisitor<'_>, v: &mut [bool]) {
    let mut n = v.len();
    s.usize(&mut n);
    if n != v.len() {
        s.fail(format!("{n} flags in the file, {} in the model", v.len()));
        return;
    }
    for b in v {
        s.bool(b);
    }
}

/// One side of a contact: its per-slave results, the tracked segments and the wear.
fn side_checkpoint(side: &mut ContactSideState, s: &mut StateVisitor<'_>) {
    s.f64s(&mut side.gap_m);
    s.f64s(&mut side.gap_rate_m_s);
    s.f64s(&mut side.pressure_pa);
    s.f64s(&mut side.sliding_speed_m_s);
    s.f64s(&mut side.resultant_force_n);
    s.f64s(&mut side.penalty_pa_per_m);
    s.f64s(&mut side.entry_mass);
    s.u32s(&mut side.seg_of_slave);
    s.f64_arrays(&mut side.st_of_slave);
    s.f64_arrays(&mut side.force);
    let mut has_gauss = side.gauss.is_some();
    s.bool(&mut has_gauss);
    if has_gauss != side.gauss.is_some() {
        s.fail("the contact's integration differs");
        return;
    }
    if let Some(g) = &mut side.gauss {
        s.f64s(&mut g.gap_m);
        s.f64s(&mut g.gap_rate_m_s);
        s.f64s(&mut g.penalty_pa_per_m);
        s.f64s(&mut g.area_m2);
        s.f64s(&mut g.mass_kg);
        s.f64s(&mut g.pressure_pa);
        s.u32s(&mut g.seg);
        s.f64_arrays(&mut g.st);
        s.f64_arrays(&mut g.force);
    }
    let mut has_wear = side.wear.is_some();
    s.bool(&mut has_wear);
    if has_wear != side.wear.is_some() {
        s.fail("the contact's wear law differs");
        return;
    }
    if let Some(w) = &mut side.wear {
        wear_checkpoint(w, s);
    }
}

fn wear_checkpoint(w: &mut WearState, s: &mut StateVisitor<'_>) {
    s.f64s(&mut w.depth_m);
    s.f64s(&mut w.sliding_distance_m);
    s.f64s(&mut w.hardness_pa);
    s.f64s(&mut w.history);
    s.usize(&mut w.history_count);
    bools(s, &mut w.in_contact);
    s.f64s(&mut w.rate);
}
