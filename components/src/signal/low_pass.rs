//! `signal.low_pass` (S): first-order low-pass filter `G(s) = 1/(1 + s·τ)`, `τ = 1/(2π·f_c)`,
//! discretised with the bilinear (Tustin) transform as Hopsan's FirstOrderTransferFunction:
//!
//! `y⁺·(τ/Δt + ½) = y·(τ/Δt − ½) + ½·(u⁺ + u)`
//!
//! (trapezoidal rule on `τ·ẏ = u − y`; no frequency pre-warping, so the time constant is exact).

use std::f64::consts::TAU;

use percussim_core::checkpoint::{NotCheckpointable, StateVisitor};
use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

/// Metadata.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "signal.low_pass",
    kind: ComponentKind::S,
    description: "First-order low-pass 1/(1 + sτ), τ = 1/(2π·f_c), Tustin: y⁺(τ/Δt + ½) = y(τ/Δt − ½) + (u⁺ + u)/2 \
                  (Hopsan FirstOrderTransferFunction).",
    ports: &[PortSpec::signal_in("in", "input u"), PortSpec::signal_out("out", "filtered output y")],
    params: &[
        ParamSpec::real("f_c", "Hz", 10.0, 1e-12, 1e12, "cut-off frequency"),
        ParamSpec::real("y0", "", 0.0, -1e30, 1e30, "start value of the output"),
    ],
    variables: &[VariableSpec::new("tau", "s", "time constant 1/(2π·f_c)")],
};

inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let tau = 1.0 / (TAU * setup.real("f_c")?);
    let r = tau / setup.dt;
    Ok(Box::new(LowPass {
        input: setup.signal_required("in")?,
        out: setup.signal_required("out")?,
        tau,
        a: (r - 0.5) / (r + 0.5),
        b: 0.5 / (r + 0.5),
        y0: setup.real("y0")?,
        y: 0.0,
        u: 0.0,
    }))
}

struct LowPass {
    input: SignalPort,
    out: SignalPort,
    tau: f64,
    /// y⁺ = a·y + b·(u⁺ + u).
    a: f64,
    b: f64,
    y0: f64,
    y: f64,
    u: f64,
}

impl Component for LowPass {
    /// The state that changes while stepping (book: model-files.md#restart-files).
    fn checkpoint(&mut self, state: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        state.f64(&mut self.y);
        state.f64(&mut self.u);
        Ok(())
    }

    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.y = self.y0;
        self.u = ctx.nodes[self.input];
        ctx.nodes[self.out] = self.y;
        Ok(())
    }
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        let u = ctx.nodes[self.input];
        self.y = self.a * self.y + self.b * (u + self.u);
        self.u = u;
        ctx.nodes[self.out] = self.y;
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "tau" => 0,
            _ => return None,
        }))
    }

    fn read_variable(&self, _id: VariableId, _nodes: &NodesRef) -> f64 {
        self.tau
    }
}
