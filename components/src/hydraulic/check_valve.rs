//! `hydraulic.check_valve` (Q): a non-return valve, open from P1 to P2 only.
//!
//! A sharp-edged orifice (law of book: theory/orifices-and-valves.md#laminar-region, `q = Ks·φ·Δp/(Δp²+p_cr²)^(1/4)`,
//! `Ks = Cq·A·sqrt(2/ρ)`) whose opening fraction `φ` rises smoothly from 0 at
//! `Δp = p1 − p2 = p_crack` to 1 at `p_crack + Δp_open` (cubic smoothstep
//! `φ = 3s² − 2s³`, `s = (Δp − p_crack)/Δp_open`), so the flow is a continuous, nondecreasing
//! function of Δp without a jump that would make the valve chatter (book: theory/orifices-and-valves.md#check-valve:
//! a turbulent orifice open only for p1 > p2 plus cracking). It is solved against the TLM ports in one
//! monotone Newton solve (`solve_pressure_drop_law`), with the pressure floor.
//!
//! Closed (`c1 − c2 ≤ p_crack`): the TLM closed form is `q = 0`, `p1 = c1`, `p2 = c2` — the
//! consistent solution of `p = c + Zc·q` with no flow, whatever the impedances; reverse flow is
//! blocked exactly.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::physics::hydraulics::{
    smooth_sqrt, smooth_sqrt_slope, solve_pressure_drop_law, solve_two_port, turbulent_coefficient,
};
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "hydraulic.check_valve",
    kind: ComponentKind::Q,
    description: "Check valve P1 → P2: turbulent orifice q = φ·Cq·A·sqrt(2/ρ)·g(Δp), opening φ rising \
                  smoothly (smoothstep) from Δp = p_crack to p_crack + dp_open; closed: q = 0, p = c \
                  (book: theory/orifices-and-valves.md#check-valve). One monotone Newton solve against TLM, pressure floor.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "inlet"),
        PortSpec::power("P2", Domain::Hydraulic, "outlet (flow P2 → P1 is blocked)"),
    ],
    params: &[
        ParamSpec::real("A", "m^2", 1e-5, 0.0, 1.0, "full opening area"),
        ParamSpec::real("p_crack", "Pa", 0.0, 0.0, 1e10, "cracking pressure difference"),
        ParamSpec::real("dp_open", "Pa", 1e4, 1e-3, 1e9, "pressure band from cracking to full opening"),
        ParamSpec::real("Cq", "-", 0.65, 0.0, 1.0, "discharge coefficient"),
        ParamSpec::real("rho", "kg/m^3", 870.0, 1.0, 2e4, "oil density"),
        ParamSpec::real("p_cr", "Pa", 1e4, 1e-3, 1e7, "laminar-transition pressure of the orifice law"),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("dp", "Pa", "pressure drop p1 − p2"),
        VariableSpec::new("opening", "-", "opening fraction φ"),
        VariableSpec::new("power_loss", "W", "dissipated hydraulic power (p1 − p2)·q"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(CheckValve {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        law: Law {
            ks: turbulent_coefficient(setup.real("Cq")?, setup.real("A")?, setup.real("rho")?),
            p_crack: setup.real("p_crack")?,
            dp_open: setup.real("dp_open")?,
            p_cr: setup.real("p_cr")?,
        },
    }))
}

#[derive(Clone, Copy)]
struct Law {
    ks: f64,
    p_crack: f64,
    dp_open: f64,
    p_cr: f64,
}

impl Law {
    /// Opening fraction φ and dφ/dΔp.
    #[inline]
    fn opening(&self, dp: f64) -> (f64, f64) {
        let s = (dp - self.p_crack) / self.dp_open;
        if s <= 0.0 {
            (0.0, 0.0)
        } else if s >= 1.0 {
            (1.0, 0.0)
        } else {
            (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / self.dp_open)
        }
    }
    /// Flow from 1 to 2 against the TLM ports.
    #[inline]
    fn flow(&self, c1: f64, zc1: f64, c2: f64, zc2: f64) -> f64 {
        let dc = c1 - c2;
        if dc <= self.p_crack || self.ks <= 0.0 {
            return 0.0; // closed: q = 0, p = c
        }
        solve_pressure_drop_law(dc, zc1 + zc2, |dp| {
            let (phi, dphi) = self.opening(dp);
            let g = smooth_sqrt(dp, self.p_cr);
            (
                self.ks * phi * g,
                self.ks * (dphi * g + phi * smooth_sqrt_slope(dp, self.p_cr)),
            )
        })
    }
}

struct CheckValve {
    p1: HydraulicPort,
    p2: HydraulicPort,
    law: Law,
}

impl Component for CheckValve {
    /// Nothing changes while stepping: nothing to save (book: model-files.md#restart-files).
    fn checkpoint(&mut self, _: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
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
            2 => self.law.opening(n1.p - n2.p).0,
            _ => (n1.p - n2.p) * n2.q,
        }
    }
}
