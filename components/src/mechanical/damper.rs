//! `mechanical.damper` (Q): a massless linear damper between two C-type ports.
//!
//! Port velocities are positive out of the damper into the C-side components, so the damper
//! lengthens at `v1 + v2` and its (compressive) force is `F = −B·(v1 + v2)`; being massless it
//! carries the same force at both ends. With `Fᵢ = cᵢ + Zcᵢ·vᵢ` (book: theory/tlm.md#damper) the three equations
//! solve in closed form, with `D = Zc1·Zc2 + B·(Zc1 + Zc2)`:
//!
//! `F = B·(c1·Zc2 + c2·Zc1)/D`, `v1 = (B·(c2 − c1) − c1·Zc2)/D`, `v2 = (B·(c1 − c2) − c2·Zc1)/D`
//!
//! (no division by a single impedance, so an ideal force source, `Zc = 0`, on one side is fine).
//! Port positions are the trapezoidal integrals of the port velocities from 0.
//! Dissipated power `power_loss = B·(v1 + v2)² = −F·(v1 + v2)`.

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "mechanical.damper",
    kind: ComponentKind::Q,
    description: "Massless linear damper F = −B·(v1 + v2) (v out of the damper at both ports), solved in closed \
                  form against F = c + Zc·v at both ports (book: theory/tlm.md#damper).",
    ports: &[
        PortSpec::power("P1", Domain::Mechanical, "end 1 (v1 positive out of the damper)"),
        PortSpec::power("P2", Domain::Mechanical, "end 2 (v2 positive out of the damper)"),
    ],
    params: &[ParamSpec::real("B", "N s/m", 100.0, 0.0, 1e12, "damping coefficient")],
    variables: &[
        VariableSpec::new("f", "N", "damper force, compressive positive"),
        VariableSpec::new("power_loss", "W", "dissipated power B·(v1 + v2)²"),
    ],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Damper {
        p1: setup.mechanical("P1")?,
        p2: setup.mechanical("P2")?,
        b: setup.real("B")?,
        h: setup.dt,
        f: 0.0,
    }))
}

struct Damper {
    p1: MechanicalPort,
    p2: MechanicalPort,
    b: f64,
    h: f64,
    f: f64,
}

impl Damper {
    /// Force and port velocities from the wave variables; `None` when the damper is undetermined
    /// (both sides ideal force sources, or B = 0 with one of them).
    #[inline]
    fn solve(&self, n1: &MechanicalNode, n2: &MechanicalNode) -> Option<(f64, f64, f64)> {
        let (c1, z1, c2, z2, b) = (n1.c, n1.zc, n2.c, n2.zc, self.b);
        let d = z1 * z2 + b * (z1 + z2);
        if d <= 0.0 || !d.is_finite() {
            return None;
        }
        let f = b * (c1 * z2 + c2 * z1) / d;
        let v1 = (b * (c2 - c1) - c1 * z2) / d;
        let v2 = (b * (c1 - c2) - c2 * z1) / d;
        Some((f, v1, v2))
    }
}

impl Component for Damper {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.f);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        let (n1, n2) = (ctx.nodes[self.p1], ctx.nodes[self.p2]);
        let (f, v1, v2) = self.solve(&n1, &n2).unwrap_or((0.0, 0.0, 0.0));
        self.f = f;
        for (port, v) in [(self.p1, v1), (self.p2, v2)] {
            let n = &mut ctx.nodes[port];
            n.f = f;
            n.v = v;
            n.x = 0.0;
        }
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let (n1, n2) = (ctx.nodes[self.p1], ctx.nodes[self.p2]);
        let Some((f, v1, v2)) = self.solve(&n1, &n2) else {
            ctx.fail("damper between two ideal force sources (Zc = 0 on both sides, or B = 0 with one): \
                      its velocity is undetermined");
            return;
        };
        self.f = f;
        let h2 = 0.5 * self.h;
        for (port, v) in [(self.p1, v1), (self.p2, v2)] {
            let n = &mut ctx.nodes[port];
            n.x += h2 * (n.v + v);
            n.f = f;
            n.v = v;
        }
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "f" => 0,
            "power_loss" => 1,
            _ => return None,
        }))
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => self.f,
            _ => {
                let dv = nodes[self.p1].v + nodes[self.p2].v;
                self.b * dv * dv
            }
        }
    }
}
