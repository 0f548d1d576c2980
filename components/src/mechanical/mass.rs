//! `mechanical.mass` (Q): a translational mass with viscous friction, a spring to ground, gravity and
//! end stops.
//!
//! Equation of motion (Hopsan MechanicTranslationalMass; book: theory/tlm.md#mass), with `F = c + Zc·v` at both
//! ports, `v2 = v`, `v1 = −v`:
//!
//! `m·a = F1 − F2 − B·v − k·x + m·g + F_stop = (c1 − c2 + m·g) − (B + Zc1 + Zc2)·v − k·x + F_stop`
//!
//! integrated with the trapezoidal rule (the bilinear/Tustin transform of Hopsan's transfer
//! functions): `v⁺ = v + Δt/2·(a + a⁺)`, `x⁺ = x + Δt/2·(v + v⁺)`, with `a⁺` evaluated at the new
//! state, so the port impedances act as implicit damping. Solving for `v⁺`:
//!
//! `v⁺·(m + Δt/2·b + Δt²/4·k') = m·v + Δt/2·m·a + Δt/2·(u − k'·(x + Δt/2·v))`
//!
//! where `b`, `k'`, `u` include a soft end stop when the new position lies beyond it. Using the
//! stored acceleration `a` (instead of the previous inputs) keeps the rule exact when the
//! coefficients change from step to step (port impedances, stops engaging).
//!
//! End stops (Hopsan's mass has only a clamp with v → 0; the restitution model is ours, book: theory/tlm.md#mass):
//! - soft (`k_stop_* > 0`): `F_stop = −k_stop·(x − x_lim) − b_stop·v` beyond the limit (REF-200:
//!   "acts for x ≥ x_geo"), folded into the implicit step by choosing the piecewise-linear region
//!   the new position lies in (active-set iteration; when no region is self-consistent the mass ends
//!   the step on the limit);
//! - hard (`k_stop_* = 0`): on crossing, `x` is clamped to the limit and `v → −e·v`. The kinetic
//!   energy lost, `½·m·(1 − e²)·v²` (plus the potential of the tiny position correction), is added
//!   to the cumulative `energy_loss`. An arrival slower than `max(|a|·Δt, v_contact)` (`|a|·Δt` is
//!   what the present force gives in one step) is resting contact, not an impact: the mass stays on
//!   the limit at rest and no impact is counted (this ends the Zeno sequence of ever smaller
//!   bounces).
//!
//! Energy audit: `energy` = ½·m·v² − m·g·x + ½·k·x² + ½·k_stop·δ² (δ: soft-stop penetration);
//! `power_loss` = B·v² + b_stop·v² (viscous friction and soft-stop damping, instantaneous);
//! `energy_loss` = cumulative hard-stop impact and contact losses only (not ∫power_loss).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "mechanical.mass",
    kind: ComponentKind::Q,
    description: "Translational mass: m·a = c1 − c2 + m·g − (B + Zc1 + Zc2)·v − k·x + F_stop, trapezoidal \
                  (Tustin) step (Hopsan MechanicTranslationalMass; book: theory/tlm.md#mass). End stops at x_min, x_max: \
                  hard (clamp, v → −e·v, loss ½m(1−e²)v² into energy_loss) or soft (k_stop, b_stop beyond the \
                  limit, implicit). Port 2 moves with the mass (x2 = x, v2 = v), port 1 opposite.",
    ports: &[
        PortSpec::optional_power("P1", Domain::Mechanical, "end 1: v1 = −v, x1 = −x (free when unconnected)"),
        PortSpec::optional_power("P2", Domain::Mechanical, "end 2: v2 = v, x2 = x (free when unconnected)"),
        PortSpec::signal_out("x_out", "position x [m]"),
        PortSpec::signal_out("v_out", "velocity v [m/s]"),
        PortSpec::signal_out("a_out", "acceleration a [m/s^2]"),
    ],
    params: &[
        ParamSpec::real("m", "kg", 1.0, 1e-12, 1e9, "mass"),
        ParamSpec::real("B", "N s/m", 0.0, 0.0, 1e12, "viscous friction coefficient"),
        ParamSpec::real("k", "N/m", 0.0, 0.0, 1e15, "spring to ground (force −k·x)"),
        ParamSpec::real("g", "m/s^2", 0.0, -1e3, 1e3, "acceleration of gravity along +x (REF-200, x up: −9.81)"),
        ParamSpec::real("x0", "m", 0.0, -1e30, 1e30, "start position"),
        ParamSpec::real("v0", "m/s", 0.0, -1e6, 1e6, "start velocity"),
        ParamSpec::real("x_min", "m", -1e30, -1e30, 1e30, "lower end stop (−1e30: none)"),
        ParamSpec::real("x_max", "m", 1e30, -1e30, 1e30, "upper end stop (1e30: none)"),
        ParamSpec::real("e_min", "-", 0.0, 0.0, 1.0, "coefficient of restitution of the hard lower stop"),
        ParamSpec::real("e_max", "-", 0.0, 0.0, 1.0, "coefficient of restitution of the hard upper stop"),
        ParamSpec::real("k_stop_min", "N/m", 0.0, 0.0, 1e15, "stiffness of a soft lower stop (0: hard stop)"),
        ParamSpec::real("k_stop_max", "N/m", 0.0, 0.0, 1e15, "stiffness of a soft upper stop (0: hard stop)"),
        ParamSpec::real("b_stop_min", "N s/m", 0.0, 0.0, 1e12, "damping of a soft lower stop"),
        ParamSpec::real("b_stop_max", "N s/m", 0.0, 0.0, 1e12, "damping of a soft upper stop"),
        ParamSpec::real(
            "v_contact",
            "m/s",
            0.0,
            0.0,
            1e6,
            "hard-stop arrivals slower than this (or than |a|·Δt) are resting contact, not impacts",
        ),
    ],
    variables: &[
        VariableSpec::new("x", "m", "position"),
        VariableSpec::new("v", "m/s", "velocity"),
        VariableSpec::new("a", "m/s^2", "acceleration (0 in resting contact with a hard stop)"),
        VariableSpec::new("energy", "J", "stored energy ½mv² − m·g·x + ½kx² + ½k_stop·δ²"),
        VariableSpec::new("power_loss", "W", "dissipated power B·v² + b_stop·v² (soft stop engaged)"),
        VariableSpec::new("energy_loss", "J", "cumulative energy lost in hard-stop impacts and contact"),
        VariableSpec::new("n_impacts", "-", "number of hard-stop impacts so far"),
        VariableSpec::new("v_impact", "m/s", "speed just before the last hard-stop impact"),
        VariableSpec::new("t_impact", "s", "time of the last hard-stop impact (0 before the first)"),
        VariableSpec::new("f_stop", "N", "soft end-stop force on the mass along +x"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

/// One end stop.
#[derive(Clone, Copy, Debug)]
struct Stop {
    /// Limit position [m].
    lim: f64,
    /// Coefficient of restitution (hard stop).
    e: f64,
    /// Penalty stiffness [N/m]; 0 means hard.
    k: f64,
    /// Penalty damping [N·s/m].
    b: f64,
}

impl Stop {
    fn soft(&self) -> bool {
        self.k > 0.0
    }
}

/// End-of-step state of a trial solve.
#[derive(Clone, Copy, Debug)]
struct State {
    x: f64,
    v: f64,
    a: f64,
}

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let lo = Stop {
        lim: setup.real("x_min")?,
        e: setup.real("e_min")?,
        k: setup.real("k_stop_min")?,
        b: setup.real("b_stop_min")?,
    };
    let hi = Stop {
        lim: setup.real("x_max")?,
        e: setup.real("e_max")?,
        k: setup.real("k_stop_max")?,
        b: setup.real("b_stop_max")?,
    };
    if lo.lim >= hi.lim {
        return Err(format!(
            "x_min = {} must be below x_max = {}",
            lo.lim, hi.lim
        ));
    }
    let x0 = setup.real("x0")?;
    if (!lo.soft() && x0 < lo.lim) || (!hi.soft() && x0 > hi.lim) {
        return Err(format!(
            "start position x0 = {x0} lies outside the hard end stops [{}, {}]",
            lo.lim, hi.lim
        ));
    }
    Ok(Box::new(Mass {
        p1: setup.mechanical("P1")?,
        p2: setup.mechanical("P2")?,
        x_out: setup.signal_required("x_out")?,
        v_out: setup.signal_required("v_out")?,
        a_out: setup.signal_required("a_out")?,
        m: setup.real("m")?,
        b: setup.real("B")?,
        k: setup.real("k")?,
        g: setup.real("g")?,
        x0,
        v0: setup.real("v0")?,
        lo,
        hi,
        h: setup.dt,
        x: x0,
        v: 0.0,
        a: 0.0,
        energy_loss: 0.0,
        n_impacts: 0,
        v_impact: 0.0,
        t_impact: 0.0,
        v_contact: setup.real("v_contact")?,
    }))
}

struct Mass {
    p1: MechanicalPort,
    p2: MechanicalPort,
    x_out: SignalPort,
    v_out: SignalPort,
    a_out: SignalPort,
    m: f64,
    b: f64,
    k: f64,
    g: f64,
    x0: f64,
    v0: f64,
    lo: Stop,
    hi: Stop,
    h: f64,
    // State at the end of the last step.
    x: f64,
    v: f64,
    a: f64,
    energy_loss: f64,
    n_impacts: u64,
    v_impact: f64,
    t_impact: f64,
    v_contact: f64,
}

impl Mass {
    /// Region of a position: −1 inside the soft lower stop, +1 inside the soft upper stop, 0 free.
    #[inline]
    fn region(&self, x: f64) -> i8 {
        if self.lo.soft() && x < self.lo.lim {
            -1
        } else if self.hi.soft() && x > self.hi.lim {
            1
        } else {
            0
        }
    }

    /// Stiffness, damping and constant force of region `r` on top of `k`, `bt`, `u`.
    #[inline]
    fn coefficients(&self, r: i8, u: f64, bt: f64) -> (f64, f64, f64) {
        match r {
            // F_stop = −k_s·(x − x_lim) − b_s·v = −k_s·x − b_s·v + k_s·x_lim.
            -1 => (
                self.k + self.lo.k,
                bt + self.lo.b,
                u + self.lo.k * self.lo.lim,
            ),
            1 => (
                self.k + self.hi.k,
                bt + self.hi.b,
                u + self.hi.k * self.hi.lim,
            ),
            _ => (self.k, bt, u),
        }
    }

    /// Acceleration at a state with the force law of region `r`.
    #[inline]
    fn acceleration(&self, r: i8, u: f64, bt: f64, x: f64, v: f64) -> f64 {
        let (kr, br, ur) = self.coefficients(r, u, bt);
        (ur - br * v - kr * x) / self.m
    }

    /// One trapezoidal step with the force law of region `r`.
    #[inline]
    fn solve(&self, r: i8, u: f64, bt: f64) -> State {
        let (kr, br, ur) = self.coefficients(r, u, bt);
        let (h, m) = (self.h, self.m);
        // v⁺(m + h/2·b + h²/4·k) = m·v + h/2·m·a + h/2·(u − k·(x + h/2·v))   (trapezoidal rule)
        let lhs = m + 0.5 * h * br + 0.25 * h * h * kr;
        let rhs =
            m * self.v + 0.5 * h * m * self.a + 0.5 * h * (ur - kr * (self.x + 0.5 * h * self.v));
        let v = rhs / lhs;
        let x = self.x + 0.5 * h * (self.v + v);
        State {
            x,
            v,
            a: (ur - br * v - kr * x) / m,
        }
    }

    /// The trapezoidal step in the region the new position lies in (active-set iteration).
    fn implicit_step(&self, u: f64, bt: f64) -> State {
        let mut r = self.region(self.x);
        let mut previous: Option<i8> = None;
        for _ in 0..4 {
            let s = self.solve(r, u, bt);
            let rn = self.region(s.x);
            if rn == r {
                return s;
            }
            let next = r + (rn - r).signum();
            if previous == Some(next) {
                return self.on_boundary(r, next);
            }
            previous = Some(r);
            r = next;
        }
        self.on_boundary(r, r + 1)
    }

    /// Ends the step on the limit between regions `r` and `s` (no region is self-consistent: the
    /// stop damping would pull the mass back in). Trapezoidal rule backwards for v and a.
    fn on_boundary(&self, r: i8, s: i8) -> State {
        let lim = if r.min(s) < 0 {
            self.lo.lim
        } else {
            self.hi.lim
        };
        let v = 2.0 * (lim - self.x) / self.h - self.v;
        State {
            x: lim,
            v,
            a: 2.0 * (v - self.v) / self.h - self.a,
        }
    }

    /// Stored energy at a state.
    fn energy_at(&self, x: f64, v: f64) -> f64 {
        let mut e = 0.5 * self.m * v * v - self.m * self.g * x + 0.5 * self.k * x * x;
        if self.lo.soft() && x < self.lo.lim {
            e += 0.5 * self.lo.k * (x - self.lo.lim).powi(2);
        }
        if self.hi.soft() && x > self.hi.lim {
            e += 0.5 * self.hi.k * (x - self.hi.lim).powi(2);
        }
        e
    }

    /// Soft end-stop force at a state.
    fn stop_force(&self, x: f64, v: f64) -> f64 {
        match self.region(x) {
            -1 => -self.lo.k * (x - self.lo.lim) - self.lo.b * v,
            1 => -self.hi.k * (x - self.hi.lim) - self.hi.b * v,
            _ => 0.0,
        }
    }

    /// Applies a hard stop to the free end-of-step state `s`, which lies beyond `stop.lim`;
    /// `toward` is the sign of a velocity into the stop.
    fn hard_stop(&mut self, s: State, stop: Stop, toward: f64, time: f64, u: f64, bt: f64) {
        let into = s.v * toward;
        if into <= (self.h * s.a.abs()).max(self.v_contact) {
            // Resting contact (or leaving): stay on the limit at rest. The energy the step would
            // have changed is taken out by the stop, counted from the state before the step.
            self.energy_loss += self.energy_at(self.x, self.v) - self.energy_at(stop.lim, 0.0);
            self.x = stop.lim;
            self.v = 0.0;
            self.a = 0.0;
        } else {
            // Impact: x clamped to the limit, v → −e·v.
            let before = self.energy_at(s.x, s.v);
            self.n_impacts += 1;
            self.v_impact = into;
            self.t_impact = time;
            self.x = stop.lim;
            self.v = -stop.e * s.v;
            self.a = self.acceleration(0, u, bt, self.x, self.v);
            self.energy_loss += before - self.energy_at(self.x, self.v);
        }
    }

    /// Writes the state to the ports and signal outputs.
    fn write(&self, nodes: &mut Nodes) {
        let n1 = &mut nodes[self.p1];
        n1.v = -self.v;
        n1.x = -self.x;
        n1.f = n1.c + n1.zc * n1.v;
        n1.me = self.m;
        let n2 = &mut nodes[self.p2];
        n2.v = self.v;
        n2.x = self.x;
        n2.f = n2.c + n2.zc * n2.v;
        n2.me = self.m;
        nodes[self.x_out] = self.x;
        nodes[self.v_out] = self.v;
        nodes[self.a_out] = self.a;
    }

    /// Constant force `u = c1 − c2 + m·g` and total damping `bt = B + Zc1 + Zc2` this step.
    #[inline]
    fn inputs(&self, nodes: &Nodes) -> (f64, f64) {
        let (n1, n2) = (&nodes[self.p1], &nodes[self.p2]);
        (n1.c - n2.c + self.m * self.g, self.b + n1.zc + n2.zc)
    }
}

impl Component for Mass {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.x);
        state.f64(&mut self.v);
        state.f64(&mut self.a);
        state.f64(&mut self.energy_loss);
        state.u64(&mut self.n_impacts);
        state.f64(&mut self.v_impact);
        state.f64(&mut self.t_impact);
        state.f64(&mut self.v_contact);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.x = self.x0;
        self.v = self.v0;
        self.energy_loss = 0.0;
        self.n_impacts = 0;
        self.v_impact = 0.0;
        self.t_impact = 0.0;
        let (u, bt) = self.inputs(ctx.nodes);
        self.a = self.acceleration(self.region(self.x), u, bt, self.x, self.v);
        self.write(ctx.nodes);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let (u, bt) = self.inputs(ctx.nodes);
        let s = self.implicit_step(u, bt);
        if !self.lo.soft() && s.x < self.lo.lim {
            self.hard_stop(s, self.lo, -1.0, ctx.time, u, bt);
        } else if !self.hi.soft() && s.x > self.hi.lim {
            self.hard_stop(s, self.hi, 1.0, ctx.time, u, bt);
        } else {
            self.x = s.x;
            self.v = s.v;
            self.a = s.a;
        }
        self.write(ctx.nodes);
    }

    /// The mass, its spring to ground (the soft end stops act only when engaged and are not
    /// counted) and both ports, for the step-size check.
    fn inertia(&self) -> Option<Inertia> {
        Some(Inertia {
            mass_kg: self.m,
            own_stiffness_n_m: self.k,
            ports: vec![self.p1, self.p2],
        })
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "x" => 0,
            "v" => 1,
            "a" => 2,
            "energy" => 3,
            "power_loss" => 4,
            "energy_loss" => 5,
            "n_impacts" => 6,
            "v_impact" => 7,
            "t_impact" => 8,
            "f_stop" => 9,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, _nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.x,
            1 => self.v,
            2 => self.a,
            3 => self.energy_at(self.x, self.v),
            4 => {
                let b_stop = match self.region(self.x) {
                    -1 => self.lo.b,
                    1 => self.hi.b,
                    _ => 0.0,
                };
                (self.b + b_stop) * self.v * self.v
            }
            5 => self.energy_loss,
            6 => self.n_impacts as f64,
            7 => self.v_impact,
            8 => self.t_impact,
            _ => self.stop_force(self.x, self.v),
        }
    }
}
