//! `hydraulic.accumulator` (C): a gas-loaded (diaphragm/bladder) accumulator with its oil
//! volume, any number of ports.
//!
//! Physics (book: theory/tlm.md#accumulator): the gas follows the polytropic law
//! `p·Vgⁿ = p0·V0ⁿ` (pre-charge `p0`, `V0`, exponent `n`) while `p > p0`; for `p ≤ p0` the
//! diaphragm is bottomed (`Vg = V0`) and only the oil volume `V_oil` (compressibility `β`) is
//! compliant. The oil volume stored relative to the start state, as a function of pressure,
//!
//! ```text
//! W(p) = V_oil·(p − p_start)/β + Vg(p_start) − Vg(p),   Vg(p) = V0·(p0/max(p, p0))^(1/n),
//! ```
//!
//! is continuous and increasing; its slope is the compliance
//! `C(p) = V_oil/β + [p > p0]·Vg/(n·p)` (oil dead volume + gas).
//!
//! Discretisation (ours, documented because it differs from a plain volume): the accumulator
//! integrates the net inflow exactly, `W ← W + Δt·Σqᵢ`, and takes its pressure from the state
//! equation, `p = W⁻¹(W)` (safeguarded Newton), so the pressure never drifts from the gas law and
//! the stored energy is a function of the state. Towards the Q-type side it behaves as the
//! multiport volume ([`Chamber`], its state-equation formulation; book: theory/tlm.md) with the
//! local compliance: `Zc = N·Δt/(2·C(p))`, and each
//! port's wave `cᵢ = p + dᵢ`, where the port deviations `dᵢ` follow the volume's update
//! `cᵢ ← 2p̄ − cᵢ − 2Zc·qᵢ` minus its mean (α-filtered: α damps only the ringing between ports,
//! never the pressure). For constant compliance and α = 0 this is exactly `hydraulic.volume`
//! (trapezoidal, passive); a compliance that changes with p is re-linearised every step from
//! the exact state, so no energy is created by the switch at `p0`. Below 0 Pa (`W < W(0)`) the
//! pressure stays at 0 (cavitation) until the deficit is refilled.

use percussim_core::network::*;
use percussim_core::physics::chamber::Chamber;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.accumulator",
    kind: ComponentKind::C,
    description:
        "Gas accumulator with oil volume: polytropic p·Vgⁿ = p0·V0ⁿ above the pre-charge, \
                  diaphragm bottomed below it; exact volume integration W += Δt·Σq, p = W⁻¹(W), \
                  Zc = N·Δt/(2C(p)), C = V_oil/β + Vg/(n·p) (book: theory/tlm.md#accumulator).",
    ports: &[PortSpec::multi_power(
        "P1",
        Domain::Hydraulic,
        "ports (multiport: connect any number)",
    )],
    params: &[
        ParamSpec::real("p0", "Pa", 60e5, 1.0, 1e10, "gas pre-charge pressure"),
        ParamSpec::real(
            "V0",
            "m^3",
            0.5e-3,
            0.0,
            1e3,
            "gas volume at pre-charge (accumulator size)",
        ),
        ParamSpec::real("n", "-", 1.4, 1.0, 2.0, "polytropic exponent"),
        ParamSpec::real(
            "V_oil",
            "m^3",
            1e-6,
            1e-12,
            1e3,
            "oil volume at the port (dead volume, node volume)",
        ),
        ParamSpec::real(
            "beta",
            "Pa",
            1.4e9,
            1e3,
            1e12,
            "effective bulk modulus of the oil",
        ),
        ParamSpec::real(
            "alpha",
            "-",
            0.1,
            0.0,
            0.99,
            "damping of the waves between ports (not of p)",
        ),
        ParamSpec::real("p_start", "Pa", 1e5, 0.0, 1e10, "start pressure"),
    ],
    variables: &[
        VariableSpec::new("p", "Pa", "pressure"),
        VariableSpec::new("Vg", "m^3", "gas volume"),
        VariableSpec::new("q", "m^3/s", "net flow into the accumulator"),
        VariableSpec::new("V_in", "m^3", "oil volume taken in since the start, W"),
        VariableSpec::new(
            "energy",
            "J",
            "energy taken in since the start, ∫p·dV (oil compression + gas work)",
        ),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let ports = setup.hydraulic_multi("P1")?;
    let gas = Gas {
        p0: setup.real("p0")?,
        v0: setup.real("V0")?,
        n: setup.real("n")?,
        v_oil: setup.real("V_oil")?,
        beta: setup.real("beta")?,
        p_start: setup.real("p_start")?,
        vg_start: 0.0,
    };
    let gas = Gas {
        vg_start: gas.vg(gas.p_start),
        ..gas
    };
    Ok(Box::new(Accumulator {
        chamber: Chamber::new(ports, setup.real("alpha")?),
        gas,
        dt: setup.dt,
        w: 0.0,
    }))
}

#[derive(Clone, Copy)]
struct Gas {
    p0: f64,
    v0: f64,
    n: f64,
    v_oil: f64,
    beta: f64,
    p_start: f64,
    vg_start: f64,
}

impl Gas {
    /// Gas volume: polytropic above the pre-charge, bottomed (V0) below.
    #[inline]
    fn vg(&self, p: f64) -> f64 {
        if p > self.p0 {
            self.v0 * (self.p0 / p).powf(1.0 / self.n)
        } else {
            self.v0
        }
    }
    /// Stored volume W(p) and compliance dW/dp.
    #[inline]
    fn stored(&self, p: f64) -> (f64, f64) {
        let vg = self.vg(p);
        let w = self.v_oil * (p - self.p_start) / self.beta + self.vg_start - vg;
        let mut c = self.v_oil / self.beta;
        if p > self.p0 {
            c += vg / (self.n * p);
        }
        (w, c)
    }
    /// Pressure of stored volume `w` (inverse of W(p), 0 Pa floor), from the guess `p_guess`.
    fn pressure(&self, w: f64, p_guess: f64) -> f64 {
        if w <= self.stored(0.0).0 {
            return 0.0;
        }
        // Bracket: W(p) ≥ V_oil·(p − p_start)/β + Vg_start − V0 gives an upper bound.
        let mut lo = 0.0_f64;
        let mut hi =
            (self.p_start + self.beta * (w - self.vg_start + self.v0) / self.v_oil).max(1.0);
        let mut p = p_guess.clamp(lo, hi);
        for _ in 0..100 {
            let (wp, cp) = self.stored(p);
            let r = wp - w;
            if r > 0.0 {
                hi = p;
            } else {
                lo = p;
            }
            let mut next = p - r / cp;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            let done = (next - p).abs() <= 1e-13 * p.max(1.0) || hi - lo <= 1e-13 * hi;
            p = next;
            if done {
                break;
            }
        }
        p
    }
    /// Energy taken in since the start, ∫p·dW: oil V_oil·(p² − p_s²)/(2β) plus the polytropic
    /// work on the gas (pg·Vg − pg_s·Vg_s)/(n − 1) (p0·V0·ln(Vg_s/Vg) for n = 1).
    fn energy(&self, p: f64) -> f64 {
        let oil = self.v_oil * (p * p - self.p_start * self.p_start) / (2.0 * self.beta);
        let (pg, pg_s) = (p.max(self.p0), self.p_start.max(self.p0));
        let (vg, vg_s) = (self.vg(p), self.vg_start);
        let gas = if (self.n - 1.0).abs() < 1e-12 {
            self.p0 * self.v0 * (vg_s / vg).ln()
        } else {
            (pg * vg - pg_s * vg_s) / (self.n - 1.0)
        };
        oil + gas
    }
}

struct Accumulator {
    /// The chamber law (state-equation formulation): its pressure is the state's.
    chamber: Chamber,
    gas: Gas,
    dt: f64,
    /// Oil volume taken in since the start [m³].
    w: f64,
}

impl Accumulator {
    fn zc(&self, p: f64) -> f64 {
        let n = self.chamber.ports().len() as f64;
        Chamber::impedance_of_compliance(n, self.dt, self.gas.stored(p).1)
    }
}

impl Component for Accumulator {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.w = 0.0;
        let p = self.gas.p_start;
        let zc = self.zc(p);
        self.chamber.set_impedance(zc);
        self.chamber.initialize(ctx.nodes, p);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        // Multiport volume update with the impedance the Q side used, for the deviations only.
        let q_sum = self.chamber.state_deviations(ctx.nodes);
        // Exact volume integration and the state equation.
        self.w += self.dt * q_sum;
        let p = self.gas.pressure(self.w, self.chamber.pressure());
        let zc = self.zc(p);
        self.chamber.set_state(ctx.nodes, p, zc);
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "p" => 0,
            "Vg" => 1,
            "q" => 2,
            "V_in" => 3,
            "energy" => 4,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let p = self.chamber.pressure();
        match id.0 {
            0 => p,
            1 => self.gas.vg(p),
            2 => self.chamber.ports().iter().map(|&p| nodes[p].q).sum(),
            3 => self.w,
            _ => self.gas.energy(p),
        }
    }
}
