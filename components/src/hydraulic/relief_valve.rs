//! `hydraulic.relief_valve` (Q): a pressure relief valve P1 → P2 (tank) with a linear
//! flow–overpressure characteristic.
//!
//! Static law (REF-200, HP → tank; book: theory/orifices-and-valves.md#relief-valve): `q = K·max(0, p − p_crack)`, `p = p1` (or
//! `p1 − p2` with `differential = 1`). Two optional dynamics (an opening that grows with p − p_crack
//! through a first-order lag, with hysteresis; book: theory/orifices-and-valves.md#relief-valve):
//!
//! - hysteresis `Δh` as play (backlash) on the overpressure `u = p − p_crack`: the opening
//!   variable follows `y = max(min(y_old, u + Δh), u)`, so the valve opens at `p_crack` and
//!   closes at `p_crack − Δh`, with no jump in flow;
//! - a first-order lag `τ·ṡ = max(0, y) − s` on the opening `s` [Pa], by implicit Euler:
//!   `s = a·s_old + (1 − a)·max(0, y)`, `a = τ/(τ + Δt)`.
//!
//! `q = K·s`. With `τ = Δh = 0` this is exactly the static law. The flow is a continuous,
//! nondecreasing, piecewise-linear function of `p`, solved implicitly against the TLM port
//! equations `p1 = c1 − Zc1·q`, `p2 = c2 + Zc2·q` (the residual is strictly increasing in `q`:
//! unique root, found by Illinois regula falsi, exact on each linear piece), with the pressure
//! floor. While the lag keeps the valve open after the pressure has fallen, the lagging part
//! of the flow keeps passing (the valve closes with `τ`).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::solve_two_port;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.relief_valve",
    kind: ComponentKind::Q,
    description: "Pressure relief valve P1 → P2: q = K·s, opening s → max(0, p − p_crack) through \
                  optional hysteresis (play Δh, closes at p_crack − Δh) and first-order lag τ; static \
                  law q = K·max(0, p1 − p_crack) (book: theory/orifices-and-valves.md#relief-valve), solved implicitly against TLM.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "pressure side (inlet)"),
        PortSpec::power("P2", Domain::Hydraulic, "tank side (outlet)"),
    ],
    params: &[
        ParamSpec::real("p_crack", "Pa", 200e5, 0.0, 1e10, "cracking pressure"),
        ParamSpec::real("K", "m^3/(s Pa)", 1.333e-9, 0.0, 1.0, "flow gain: flow per overpressure"),
        ParamSpec::real("tau", "s", 0.0, 0.0, 1e3, "opening time constant (0 = no lag)"),
        ParamSpec::real("hysteresis", "Pa", 0.0, 0.0, 1e10, "closing below p_crack by this much (0 = none)"),
        ParamSpec::real(
            "differential",
            "-",
            0.0,
            0.0,
            1.0,
            "0: opening driven by p1 (REF-200); 1: by p1 − p2",
        ),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("opening", "Pa", "opening s as equivalent overpressure (q = K·s)"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let tau = setup.real("tau")?;
    Ok(Box::new(ReliefValve {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        law: Law {
            p_crack: setup.real("p_crack")?,
            k: setup.real("K")?,
            a: tau / (tau + setup.dt),
            hyst: setup.real("hysteresis")?,
            differential: setup.real("differential")? >= 0.5,
            y_old: f64::NEG_INFINITY,
            s_old: 0.0,
        },
    }))
}

#[derive(Clone, Copy)]
struct Law {
    p_crack: f64,
    k: f64,
    a: f64,
    hyst: f64,
    differential: bool,
    /// Play state (overpressure followed with backlash) of the last step.
    y_old: f64,
    /// Opening of the last step [Pa].
    s_old: f64,
}

impl Law {
    /// Play output and opening for the port pressures `p1`, `p2`.
    #[inline]
    fn opening(&self, p1: f64, p2: f64) -> (f64, f64) {
        let p = if self.differential { p1 - p2 } else { p1 };
        let u = p - self.p_crack;
        let y = if self.hyst > 0.0 {
            self.y_old.min(u + self.hyst).max(u)
        } else {
            u
        };
        (y, self.a * self.s_old + (1.0 - self.a) * y.max(0.0))
    }

    /// Flow from 1 to 2 against the TLM ports: root of `r(q) = q − K·s(p1(q), p2(q))`.
    #[inline]
    fn flow(&self, c1: f64, zc1: f64, c2: f64, zc2: f64) -> f64 {
        let r = |q: f64| q - self.k * self.opening(c1 - zc1 * q, c2 + zc2 * q).1;
        let (mut lo, mut hi) = (0.0_f64, -r(0.0));
        if hi <= 0.0 {
            return 0.0;
        }
        let (mut r_lo, mut r_hi) = (r(lo), r(hi));
        if r_hi <= 0.0 {
            return hi; // no impedance on the ports: q = K·s(c1, c2)
        }
        // Illinois regula falsi on the bracket [lo, hi], r(lo) < 0 < r(hi).
        let mut side = 0;
        let mut q = hi;
        for _ in 0..100 {
            q = (lo * r_hi - hi * r_lo) / (r_hi - r_lo);
            let rq = r(q);
            if rq == 0.0 || (hi - lo) <= 1e-14 * hi {
                break;
            }
            if rq < 0.0 {
                lo = q;
                r_lo = rq;
                if side == -1 {
                    r_hi *= 0.5;
                }
                side = -1;
            } else {
                hi = q;
                r_hi = rq;
                if side == 1 {
                    r_lo *= 0.5;
                }
                side = 1;
            }
            if rq.abs() <= 1e-15 * hi {
                break;
            }
        }
        q
    }
}

struct ReliefValve {
    p1: HydraulicPort,
    p2: HydraulicPort,
    law: Law,
}

impl Component for ReliefValve {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.law.y_old);
        state.f64(&mut self.law.s_old);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let law = self.law;
        solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            law.flow(c1, zc1, c2, zc2)
        });
        let (y, s) = law.opening(ctx.nodes[self.p1].p, ctx.nodes[self.p2].p);
        self.law.y_old = y;
        self.law.s_old = s;
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "q" => 0,
            "dp" => 1,
            "opening" => 2,
            "power_loss" => 3,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        match id.0 {
            0 => n2.q,
            1 => n1.p - n2.p,
            2 => self.law.s_old,
            _ => (n1.p - n2.p) * n2.q,
        }
    }
}
