//! Phase 7: discrete springs, dampers and one-sided stops, each checked against the time step.

use super::super::error::StructureError;
use super::super::mesh::{norm, scale};
use super::super::model::{StopDamping, StructureBuilder};
use super::super::rigid::RigidBody;
use super::super::state::{Discrete, Topology, GROUND};
use super::mass::Masses;
use super::time_step::TimeStep;

/// What one spec of either kind gives the element loop.
struct Elements<'a> {
    what: &'a str,
    node_set_a: &'a str,
    node_set_b: Option<&'a str>,
    stiffness_n_m: f64,
    damping_n_s_m: f64,
    direction: Option<[f64; 3]>,
    stop_travel: Option<f64>,
}

/// One element per node of set a (to the matching node of set b, its single node, or the
/// ground), with the set's stiffness and damping shared evenly. Refused when its stable step
/// `TSSFAC·2/(a + sqrt(a² + ω²))` is below `dt`, with `ω² = k (1/m_a + 1/m_b)` and
/// `a = c (1/m_a + 1/m_b)/2`, with nodal masses, or for nodes of a rigid body the body's mass
/// shared by the set's nodes on it (its translation; a free body's rotation is not checked).
pub(super) fn assemble(
    b: &StructureBuilder,
    topo: &Topology,
    masses: &Masses,
    rigid: &[RigidBody],
    step: &TimeStep,
) -> Result<Vec<Discrete>, StructureError> {
    let mut discretes = Vec::new();
    for d in &b.discretes {
        push_elements(
            &Elements {
                what: "discrete element",
                node_set_a: &d.node_set_a,
                node_set_b: d.node_set_b.as_deref(),
                stiffness_n_m: d.stiffness_n_m,
                damping_n_s_m: d.damping_n_s_m,
                direction: d.direction,
                stop_travel: None,
            },
            b,
            topo,
            masses,
            rigid,
            step,
            &mut discretes,
        )?;
    }
    for s in &b.stops {
        let what = format!("stop on '{}'", s.node_set_a);
        if !(s.travel_m >= 0.0 && s.travel_m.is_finite()) {
            return Err(StructureError::invalid(what, "travel_m must be ≥ 0"));
        }
        if !(s.stiffness_n_m > 0.0 && s.stiffness_n_m.is_finite()) {
            return Err(StructureError::invalid(
                what,
                "stiffness_n_m must be positive",
            ));
        }
        let damping = match s.damping {
            StopDamping::Viscous(c) => c,
            StopDamping::Restitution(e) => {
                if !(0.0..=1.0).contains(&e) {
                    return Err(StructureError::invalid(
                        what,
                        format!("restitution must lie in [0, 1], got {e}"),
                    ));
                }
                // The whole machine's mass: the stiffness is the whole machine's too.
                let m = topo.mirror_count()
                    * moved_mass(topo, masses, rigid, &s.node_set_a, s.node_set_b.as_deref())?;
                restitution_damping(e, s.stiffness_n_m, m)
            }
        };
        push_elements(
            &Elements {
                what: &what,
                node_set_a: &s.node_set_a,
                node_set_b: s.node_set_b.as_deref(),
                stiffness_n_m: s.stiffness_n_m,
                damping_n_s_m: damping,
                direction: Some(s.direction),
                stop_travel: Some(s.travel_m),
            },
            b,
            topo,
            masses,
            rigid,
            step,
            &mut discretes,
        )?;
    }
    Ok(discretes)
}

/// The damping `c = 2ζ·sqrt(k·m)` of a linear spring–damper contact that rebounds a mass `m`
/// with restitution `e`: the half period of the damped oscillation ends at
/// `e = exp(−ζπ/sqrt(1 − ζ²))`, so `ζ = −ln e / sqrt(π² + ln² e)` (ζ = 1 for e = 0).
pub(crate) fn restitution_damping(e: f64, k: f64, m: f64) -> f64 {
    let zeta = if e <= 0.0 {
        1.0
    } else {
        let l = e.ln();
        -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
    };
    2.0 * zeta * (k * m).sqrt()
}

/// The mass a set moves: a rigid body's mass when every node lies in one rigid part (infinite
/// when it is fixed), else the sum of its nodal masses; against a second set, the reduced mass.
fn moved_mass(
    topo: &Topology,
    masses: &Masses,
    rigid: &[RigidBody],
    a: &str,
    b: Option<&str>,
) -> Result<f64, StructureError> {
    let of = |set: &str| -> Result<f64, StructureError> {
        let nodes = topo.node_set(set)?;
        if let Some(body) = rigid
            .iter()
            .find(|r| nodes.iter().all(|&n| r.nodes.contains(&(n as usize))))
        {
            return Ok(if body.fixed {
                f64::INFINITY
            } else {
                body.mass_kg
            });
        }
        Ok(nodes.iter().map(|&n| masses.nodal[n as usize]).sum())
    };
    let ma = of(a)?;
    Ok(match b {
        None => ma,
        Some(b) => {
            let mb = of(b)?;
            if ma.is_infinite() {
                mb
            } else if mb.is_infinite() {
                ma
            } else {
                ma * mb / (ma + mb)
            }
        }
    })
}

fn push_elements(
    d: &Elements<'_>,
    builder: &StructureBuilder,
    topo: &Topology,
    masses: &Masses,
    rigid: &[RigidBody],
    step: &TimeStep,
    discretes: &mut Vec<Discrete>,
) -> Result<(), StructureError> {
    let (tssfac, dt) = (builder.params.tssfac, step.dt);
    let pos0 = &topo.pos0;
    let a = topo.node_set(d.node_set_a)?;
    let b: Option<&Vec<u32>> = match d.node_set_b {
        Some(s) => Some(topo.node_set(s)?),
        None => None,
    };
    if let Some(b) = b {
        if b.len() != a.len() && b.len() != 1 {
            return Err(StructureError::invalid(
                format!(
                    "{} '{}'–'{}'",
                    d.what,
                    d.node_set_a,
                    d.node_set_b.unwrap_or("")
                ),
                format!(
                    "node sets must have equal sizes or b one node ({} vs {})",
                    a.len(),
                    b.len()
                ),
            ));
        }
    }
    let dir = match d.direction {
        Some(v) => {
            let l = norm(v);
            if !(l > 0.0) {
                return Err(StructureError::invalid(
                    format!("{} direction", d.what),
                    "must be non-zero",
                ));
            }
            Some(scale(v, 1.0 / l))
        }
        None => None,
    };
    // 1/m of a node for the step check: a rigid body's mass shared by the set's nodes on it.
    let body_of = |n: u32| rigid.iter().position(|r| r.nodes.contains(&(n as usize)));
    // The set's total spread by node shares (`1/n`; a half model's plane nodes count half:
    // `Topology::shares`); the body's `1/m` scaled so that the element's share of the body's
    // elements of the set sees the body's mass: `(Σ_body share / share_i)/m`.
    let shares_a = topo.shares(a);
    let share_on_bodies = |set: &[u32], shares: &[f64]| {
        let mut sum = vec![0.0; rigid.len()];
        for (&n, &w) in set.iter().zip(shares) {
            if let Some(r) = body_of(n) {
                sum[r] += w;
            }
        }
        sum
    };
    let on_body_a = share_on_bodies(a, &shares_a);
    let shares_b = b.map(|b| topo.shares(b)).unwrap_or_default();
    let on_body_b = b.map(|b| share_on_bodies(b, &shares_b)).unwrap_or_default();
    let inverse_mass = |n: u32, on_body: &[f64], share: f64| -> f64 {
        match body_of(n) {
            Some(r) if rigid[r].fixed => 0.0,
            Some(r) => on_body[r] / share / rigid[r].mass_kg,
            None => 1.0 / masses.nodal[n as usize],
        }
    };
    if !(d.stiffness_n_m >= 0.0 && d.damping_n_s_m >= 0.0) {
        return Err(StructureError::invalid(
            d.what,
            "stiffness and damping must be ≥ 0",
        ));
    }
    for (i, &na) in a.iter().enumerate() {
        let (k, c) = (d.stiffness_n_m * shares_a[i], d.damping_n_s_m * shares_a[i]);
        let (nb, share_b) = match b {
            Some(b) if b.len() == 1 => (b[0], shares_a[i]),
            Some(b) => (b[i], shares_b[i]),
            None => (GROUND, 1.0),
        };
        let inv_m = inverse_mass(na, &on_body_a, shares_a[i])
            + if nb != GROUND {
                inverse_mass(nb, &on_body_b, share_b)
            } else {
                0.0
            };
        if k > 0.0 || c > 0.0 {
            // Central difference with linear damping: Δt ≤ (2/ω)(sqrt(1+ξ²) − ξ)
            // (Belytschko, Liu & Moran, Nonlinear Finite Elements, Box 6.1) with
            // ω² = k/m, ξω = c/(2m): Δt ≤ 2/(a + sqrt(a² + ω²)), a = c/(2m), which is
            // 2/ω for a spring and 2m/c for a damper alone.
            let (w, a) = ((k * inv_m).sqrt(), 0.5 * c * inv_m);
            let ds = tssfac * 2.0 / (a + (a * a + w * w).sqrt());
            if ds < dt {
                let what = if d.stop_travel.is_some() {
                    "stop"
                } else {
                    match (k > 0.0, c > 0.0) {
                        (true, true) => "spring–damper",
                        (true, false) => "spring",
                        _ => "damper",
                    }
                };
                return Err(StructureError::UnstableTimeStep {
                    requested_s: dt,
                    stable_s: ds,
                    limit: format!("{what} on '{}' ({})", d.node_set_a, topo.node_label(na)),
                });
            }
        }
        discretes.push(Discrete {
            a: na,
            b: nb,
            k,
            c,
            dir,
            ref_a: pos0[na as usize],
            ref_b: if nb == GROUND {
                [0.0; 3]
            } else {
                pos0[nb as usize]
            },
            stop_travel: d.stop_travel,
            force: [0.0; 3],
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::restitution_damping;

    /// The damping from a restitution reproduces it: integrating m·ẍ = −k·x − c·ẋ from
    /// x = 0, ẋ = −1 until x returns to 0 gives ẋ = e (exact solution of the damped oscillator).
    #[test]
    fn restitution_damping_gives_the_restitution() {
        for e in [0.1, 0.5, 0.9] {
            let (k, m) = (1e8, 10.0);
            let c = restitution_damping(e, k, m);
            let (wn, zeta) = ((k / m).sqrt(), c / (2.0 * (k * m).sqrt()));
            let wd = wn * (1.0 - zeta * zeta).sqrt();
            // x(t) = −e^(−ζωt)·sin(ω_d t)/ω_d returns to 0 at t = π/ω_d.
            let t = std::f64::consts::PI / wd;
            let v = (-zeta * wn * t).exp() * (zeta * wn * (wd * t).sin() / wd - (wd * t).cos());
            assert!((v - e).abs() < 1e-12, "e = {e}: rebound {v}");
        }
        assert_eq!(restitution_damping(1.0, 1e8, 10.0), 0.0);
        assert!((restitution_damping(0.0, 1e8, 10.0) - 2.0 * (1e9f64).sqrt()).abs() < 1e-6);
    }
}
