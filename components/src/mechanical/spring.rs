//! `mechanical.spring` (C): a linear translational spring as a one-step TLM line.
//!
//! Hopsan MechanicTranslationalSpring (book: theory/tlm.md#spring): `Zc = k·Δt/(1−α)`,
//! `c1 ← (1−α)·(c2 + 2·Zc·v2) + α·c1`, `c2 ← (1−α)·(c1 + 2·Zc·v1) + α·c2` (old values on the
//! right). Velocities are positive into the spring at both ports (compression), forces compressive.
//! α is a numerical filter only (0 = Hopsan's default, lossless).
//!
//! Stored energy: for α = 0 the line holds the two waves `wᵢ = Fᵢ + Zc·vᵢ` that will arrive at the
//! far ends next step; its energy is exactly `Δt·(w1² + w2²)/(4·Zc) = (w1² + w2²)/(4k)`, which is
//! `F²/(2k)` at rest (for α > 0 the same expression is an approximation).

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "mechanical.spring",
    kind: ComponentKind::C,
    description:
        "Linear spring as a one-step TLM line: Zc = k·Δt/(1−α), c1 ← (1−α)(c2 + 2Zc·v2) + α·c1, \
                  symmetric (Hopsan MechanicTranslationalSpring; book: theory/tlm.md#spring).",
    ports: &[
        PortSpec::power(
            "P1",
            Domain::Mechanical,
            "end 1 (v1 positive into the spring)",
        ),
        PortSpec::power(
            "P2",
            Domain::Mechanical,
            "end 2 (v2 positive into the spring)",
        ),
    ],
    params: &[
        ParamSpec::real("k", "N/m", 1e4, 1e-9, 1e15, "spring stiffness"),
        ParamSpec::real("alpha", "-", 0.0, 0.0, 0.99, "numerical damping factor"),
        ParamSpec::real(
            "F0",
            "N",
            0.0,
            -1e12,
            1e12,
            "start force (preload, compressive positive)",
        ),
    ],
    variables: &[
        VariableSpec::new("f", "N", "spring force (F1 + F2)/2, compressive positive"),
        VariableSpec::new(
            "energy",
            "J",
            "stored energy (w1² + w2²)/(4k), wᵢ = Fᵢ + Zc·vᵢ",
        ),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let (k, alpha) = (setup.real("k")?, setup.real("alpha")?);
    Ok(Box::new(Spring {
        p1: setup.mechanical("P1")?,
        p2: setup.mechanical("P2")?,
        k,
        alpha,
        zc: k * setup.dt / (1.0 - alpha),
        f0: setup.real("F0")?,
    }))
}

struct Spring {
    p1: MechanicalPort,
    p2: MechanicalPort,
    k: f64,
    alpha: f64,
    zc: f64,
    f0: f64,
}

impl Component for Spring {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.zc);
        state.f64(&mut self.f0);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        // At rest with the preload: F = c at both ends.
        for port in [self.p1, self.p2] {
            let n = &mut ctx.nodes[port];
            n.c = self.f0;
            n.zc = self.zc;
            n.f = self.f0;
            n.v = 0.0;
        }
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let (a, zc) = (self.alpha, self.zc);
        let (n1, n2) = (ctx.nodes[self.p1], ctx.nodes[self.p2]);
        // book: theory/tlm.md#spring: c1 ← (1−α)(c2 + 2Zc·v2) + α·c1, and symmetric.
        let c1 = (1.0 - a) * (n2.c + 2.0 * zc * n2.v) + a * n1.c;
        let c2 = (1.0 - a) * (n1.c + 2.0 * zc * n1.v) + a * n2.c;
        let m1 = &mut ctx.nodes[self.p1];
        m1.c = c1;
        m1.zc = zc;
        let m2 = &mut ctx.nodes[self.p2];
        m2.c = c2;
        m2.zc = zc;
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "f" => 0,
            "energy" => 1,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        let (n1, n2) = (nodes[self.p1], nodes[self.p2]);
        match id.0 {
            0 => 0.5 * (n1.f + n2.f),
            _ => {
                let (w1, w2) = (n1.f + self.zc * n1.v, n2.f + self.zc * n2.v);
                (w1 * w1 + w2 * w2) / (4.0 * self.k)
            }
        }
    }
}
