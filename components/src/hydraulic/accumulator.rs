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

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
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
        series: [0.0; SERIES_TERMS],
    };
    let gas = Gas {
        vg_start: gas.vg(gas.p_start),
        series: binomial_coefficients(-1.0 / gas.n),
        ..gas
    };
    Ok(Box::new(Accumulator {
        chamber: Chamber::new(ports, setup.real("alpha")?),
        gas,
        dt: setup.dt,
        w: 0.0,
        compliance: 0.0,
        vg: 0.0,
    }))
}

/// Terms of the binomial series of the gas law near an anchor pressure.
const SERIES_TERMS: usize = 6;

/// Largest relative distance `|p/p_a − 1|` from the anchor at which the series replaces `powf`:
/// the first neglected term is below `|binom(m, 7)|·(1e-3)⁷ < 1e-21`.
const SERIES_REACH: f64 = 1e-3;

/// `binom(m, k)` for k = 1 … SERIES_TERMS: `(1 + d)^m = 1 + Σ binom(m, k)·d^k`.
fn binomial_coefficients(m: f64) -> [f64; SERIES_TERMS] {
    let mut c = [0.0; SERIES_TERMS];
    let mut term = 1.0;
    for (k, ck) in c.iter_mut().enumerate() {
        term *= (m - k as f64) / (k as f64 + 1.0);
        *ck = term;
    }
    c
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
    /// Binomial coefficients of `(1 + d)^(−1/n)` ([`binomial_coefficients`]).
    series: [f64; SERIES_TERMS],
}

/// The accumulator's state at one stored volume.
#[derive(Clone, Copy)]
struct GasState {
    /// Pressure [Pa].
    p: f64,
    /// Compliance dW/dp [m³/Pa].
    compliance: f64,
    /// Gas volume [m³].
    vg: f64,
}

/// The gas state at one pressure, from which the gas volume at nearby pressures follows without
/// a `powf` (book: theory/tlm.md#accumulator).
#[derive(Clone, Copy)]
struct GasAnchor {
    /// Anchor pressure [Pa] (above the pre-charge, or the anchor is not used).
    p: f64,
    /// 1/p [1/Pa].
    inv_p: f64,
    /// Gas volume at `p` [m³], from `powf`.
    vg: f64,
}

impl Gas {
    /// Anchors the gas law at `p` (one `powf`).
    #[inline]
    fn anchor(&self, p: f64) -> GasAnchor {
        GasAnchor {
            p,
            inv_p: 1.0 / p,
            vg: self.vg(p),
        }
    }
    /// Gas volume at `p` near the anchor: `Vg(p) = Vg(p_a)·(1 + d)^(−1/n)`, `d = p/p_a − 1`,
    /// the power by its binomial series where `|d| ≤ 1e-3` (round-off: the series' first
    /// neglected term is below 1e-21), else `powf`. Below the pre-charge the gas is bottomed.
    #[inline]
    fn vg_near(&self, anchor: &GasAnchor, p: f64) -> f64 {
        if p <= self.p0 || anchor.p <= self.p0 {
            return self.vg(p);
        }
        let d = p * anchor.inv_p - 1.0;
        if d.abs() > SERIES_REACH {
            return self.vg(p);
        }
        let c = &self.series;
        let poly = c[0] + d * (c[1] + d * (c[2] + d * (c[3] + d * (c[4] + d * c[5]))));
        anchor.vg * (1.0 + d * poly)
    }
    /// Gas volume: polytropic above the pre-charge, bottomed (V0) below.
    #[inline]
    fn vg(&self, p: f64) -> f64 {
        if p > self.p0 {
            self.v0 * (self.p0 / p).powf(1.0 / self.n)
        } else {
            self.v0
        }
    }
    /// Stored volume W(p) and compliance dW/dp, with the gas volume `vg` = Vg(p).
    #[inline]
    fn stored_with(&self, p: f64, vg: f64) -> (f64, f64) {
        let w = self.v_oil * (p - self.p_start) / self.beta + self.vg_start - vg;
        let mut c = self.v_oil / self.beta;
        if p > self.p0 {
            c += vg / (self.n * p);
        }
        (w, c)
    }
    /// Stored volume W(p) and compliance dW/dp.
    #[inline]
    fn stored(&self, p: f64) -> (f64, f64) {
        self.stored_with(p, self.vg(p))
    }
    /// Pressure of stored volume `w` (inverse of W(p), 0 Pa floor) by safeguarded Newton from
    /// `p_guess`, with the compliance and the gas volume there. The gas law is anchored once at
    /// the start and evaluated near it by its series ([`Gas::vg_near`]), so a step costs one
    /// `powf`.
    fn pressure(&self, w: f64, p_guess: f64) -> GasState {
        if w <= self.stored(0.0).0 {
            return GasState {
                p: 0.0,
                compliance: self.stored(0.0).1,
                vg: self.v0,
            };
        }
        // Bracket: W(p) ≥ V_oil·(p − p_start)/β + Vg_start − V0 gives an upper bound.
        let mut lo = 0.0_f64;
        let mut hi =
            (self.p_start + self.beta * (w - self.vg_start + self.v0) / self.v_oil).max(1.0);
        let mut p = p_guess.clamp(lo, hi);
        let anchor = self.anchor(p);
        for _ in 0..100 {
            let (wp, cp) = self.stored_with(p, self.vg_near(&anchor, p));
            let r = wp - w;
            if r > 0.0 {
                hi = p;
            } else {
                lo = p;
            }
            let newton = p - r / cp;
            let (next, bisected) = if newton > lo && newton < hi {
                (newton, false)
            } else {
                (0.5 * (lo + hi), true)
            };
            // Newton's error after a step δ is |W''|/(2C)·δ² ≤ (1 + 1/n)/(2p)·δ² (W'' = dC/dp,
            // |dC/dp| ≤ C·(1 + 1/n)/p), at most (δ/p)²·p: a Newton step of 3e-8·p leaves
            // ≤ 1e-15·p. (A bisection step says nothing of the error but the bracket's.)
            let done =
                (!bisected && (next - p).abs() <= 3e-8 * p.max(1.0)) || hi - lo <= 1e-13 * hi;
            p = next;
            if done {
                break;
            }
        }
        let vg = self.vg_near(&anchor, p);
        GasState {
            p,
            compliance: self.stored_with(p, vg).1,
            vg,
        }
    }
    /// Energy taken in since the start, ∫p·dW: oil V_oil·(p² − p_s²)/(2β) plus the polytropic
    /// work on the gas (pg·Vg − pg_s·Vg_s)/(n − 1) (p0·V0·ln(Vg_s/Vg) for n = 1).
    /// `vg` is the gas volume at `p`.
    fn energy(&self, p: f64, vg: f64) -> f64 {
        let oil = self.v_oil * (p * p - self.p_start * self.p_start) / (2.0 * self.beta);
        let (pg, pg_s) = (p.max(self.p0), self.p_start.max(self.p0));
        let vg_s = self.vg_start;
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
    /// Compliance dW/dp at the last step's pressure [m³/Pa]: the next step's predictor.
    compliance: f64,
    /// Gas volume at the last step's pressure [m³].
    vg: f64,
}

impl Accumulator {
    fn zc(&self, compliance: f64) -> f64 {
        let n = self.chamber.ports().len() as f64;
        Chamber::impedance_of_compliance(n, self.dt, compliance)
    }
}

impl Component for Accumulator {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        self.chamber.checkpoint(state);
        state.f64(&mut self.w);
        state.f64(&mut self.compliance);
        state.f64(&mut self.vg);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.w = 0.0;
        let p = self.gas.p_start;
        self.compliance = self.gas.stored(p).1;
        self.vg = self.gas.vg(p);
        self.chamber.set_impedance(self.zc(self.compliance));
        self.chamber.initialize(ctx.nodes, p);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        // Multiport volume update with the impedance the Q side used, for the deviations only.
        let q_sum = self.chamber.state_deviations(ctx.nodes);
        // Exact volume integration and the state equation, solved from the linear prediction
        // p + Δt·Σq/C.
        self.w += self.dt * q_sum;
        let p_guess = self.chamber.pressure() + self.dt * q_sum / self.compliance;
        let state = self.gas.pressure(self.w, p_guess);
        (self.compliance, self.vg) = (state.compliance, state.vg);
        self.chamber
            .set_state(ctx.nodes, state.p, self.zc(state.compliance));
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
            1 => self.vg,
            2 => self.chamber.ports().iter().map(|&p| nodes[p].q).sum(),
            3 => self.w,
            _ => self.gas.energy(p, self.vg),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gas(n: f64) -> Gas {
        let gas = Gas {
            p0: 60e5,
            v0: 0.5e-3,
            n,
            v_oil: 60e-6,
            beta: 1.4e9,
            p_start: 1e5,
            vg_start: 0.0,
            series: binomial_coefficients(-1.0 / n),
        };
        Gas {
            vg_start: gas.vg(gas.p_start),
            ..gas
        }
    }

    #[test]
    fn the_series_near_an_anchor_is_the_gas_law_to_round_off() {
        for n in [1.0, 1.2, 1.4, 2.0] {
            let gas = gas(n);
            for p_a in [61e5, 150e5, 4e7] {
                let anchor = gas.anchor(p_a);
                let mut worst: f64 = 0.0;
                for k in -100..=100 {
                    let p = p_a * (1.0 + k as f64 * 1e-5);
                    let exact = gas.vg(p);
                    worst = worst.max((gas.vg_near(&anchor, p) - exact).abs() / exact);
                }
                assert!(worst <= 1e-15, "n = {n}, p_a = {p_a}: {worst:e}");
            }
        }
    }

    #[test]
    fn the_pressure_solve_inverts_the_exact_gas_law() {
        let gas = gas(1.4);
        for p_true in [30e5, 59.9e5, 60.1e5, 120e5, 150e5, 3e7] {
            let (w, c) = gas.stored(p_true);
            // From a guess near (the predictor's case) and far (a jump) from the solution.
            for guess in [
                p_true * (1.0 + 1e-6),
                p_true * (1.0 - 1e-5),
                p_true * (1.0 + 1e-4),
                p_true * (1.0 + 1e-3),
                p_true * (1.0 - 1e-2),
                p_true * 0.5,
                p_true * 3.0,
            ] {
                let GasState { p, compliance, vg } = gas.pressure(w, guess);
                assert!((vg - gas.vg(p_true)).abs() <= 1e-12 * vg, "vg {vg}");
                assert!(
                    (p - p_true).abs() <= 1e-12 * p_true,
                    "p = {p}, expected {p_true} (guess {guess})"
                );
                assert!(
                    (compliance - c).abs() <= 1e-12 * c,
                    "compliance {compliance} vs {c}"
                );
            }
        }
    }
}
