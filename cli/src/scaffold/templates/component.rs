//! `@TYPE@` (Q): a laminar restriction whose opening follows a signal.
//!
//! `q = Kc·x·(p1 − p2)`, the opening `x` from the optional signal input `x_in` (clamped to
//! [0, 1]) or, when nothing is connected to it, the parameter `x`. Solved in closed form against
//! the TLM port equations `p1 = c1 − Zc1·q`, `p2 = c2 + Zc2·q`:
//! `q = K·(c1 − c2)/(1 + K·(Zc1 + Zc2))` with `K = Kc·x` (the pressure floor of
//! `solve_two_port` keeps both pressures ≥ 0). The flow also goes out on the signal `q_out`.

use percussim_core::network::*;
use percussim_core::physics::hydraulics::{laminar_flow, solve_two_port};
use percussim_core::registry::ComponentRegistration;

/// Metadata: ports, parameters (unit, default, range), recordable variables.
pub static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "@TYPE@",
    kind: ComponentKind::Q,
    description: "Laminar restriction q = Kc·x·Δp whose opening x follows the signal x_in \
                  (or the parameter x); q also on the signal q_out.",
    ports: &[
        PortSpec::power("P1", Domain::Hydraulic, "inlet (positive flow 1 → 2)"),
        PortSpec::power("P2", Domain::Hydraulic, "outlet"),
        PortSpec::optional_signal_in("x_in", "opening [-], 0…1; overrides `x` when connected"),
        PortSpec::signal_out("q_out", "flow from P1 to P2 [m^3/s]"),
    ],
    params: &[
        ParamSpec::real(
            "Kc",
            "m^3/(s Pa)",
            1e-11,
            0.0,
            1.0,
            "flow coefficient, open",
        ),
        ParamSpec::real("x", "-", 1.0, 0.0, 1.0, "opening without x_in"),
    ],
    variables: &[
        VariableSpec::new("q", "m^3/s", "flow from P1 to P2"),
        VariableSpec::new("x", "-", "opening of the last step"),
    ],
};

percussim_core::inventory::submit! { ComponentRegistration::new(&INFO, create) }

/// Reads the parameters and the port nodes once; `step` then uses only these handles.
fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Restriction {
        p1: setup.hydraulic("P1")?,
        p2: setup.hydraulic("P2")?,
        x_in: setup.signal("x_in")?, // None: the optional input is not connected
        q_out: setup.signal("q_out")?, // None: nothing reads the output
        kc: setup.real("Kc")?,
        x: setup.real("x")?,
    }))
}

struct Restriction {
    p1: HydraulicPort,
    p2: HydraulicPort,
    x_in: Option<SignalPort>,
    q_out: Option<SignalPort>,
    kc: f64,
    x: f64,
}

impl Component for Restriction {
    fn initialize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        self.step(ctx);
        Ok(())
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) {
        if let Some(x_in) = self.x_in {
            self.x = ctx.nodes[x_in].clamp(0.0, 1.0); // a signal node is one f64
        }
        let k = self.kc * self.x;
        let q = solve_two_port(ctx.nodes, self.p1, self.p2, |c1, zc1, c2, zc2| {
            laminar_flow(k, c1, zc1, c2, zc2)
        });
        if let Some(q_out) = self.q_out {
            ctx.nodes[q_out] = q;
        }
    }

    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        match name {
            "q" => Some(VariableId(0)),
            "x" => Some(VariableId(1)),
            _ => None,
        }
    }

    fn read_variable(&self, id: VariableId, nodes: &NodesRef) -> f64 {
        match id.0 {
            0 => nodes[self.p2].q,
            _ => self.x,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step on hand-made nodes: c1 = 100 bar, c2 = 1 bar, Zc = 1e9 Pa·s/m³ on both sides,
    /// the opening 0.5 from the signal: q = Kc·x·(c1 − c2)/(1 + Kc·x·(Zc1 + Zc2)).
    #[test]
    fn one_step_is_the_closed_form() {
        let mut store = NodeStore::default();
        let (p1, p2) = (store.add_hydraulic(), store.add_hydraulic());
        let (x_in, q_out) = (store.add_signal(), store.add_signal());
        store[p1].c = 100e5;
        store[p1].zc = 1e9;
        store[p2].c = 1e5;
        store[p2].zc = 1e9;
        store[x_in] = 0.5;
        let info = INFO.to_info();
        let setup = ComponentSetup {
            name: "test",
            info: &info,
            params: &[ParamValue::Real(1e-11), ParamValue::Real(1.0)],
            ports: &[
                PortNodes::Hydraulic(vec![p1]),
                PortNodes::Hydraulic(vec![p2]),
                PortNodes::Signal(Some(x_in)),
                PortNodes::Signal(Some(q_out)),
            ],
            dt: 1e-6,
            drives: &[],
        };
        let mut component = create(&setup).unwrap();
        let mut nodes = store.view();
        let mut ctx = StepContext::new(1e-6, 1e-6, &mut nodes);
        component.step(&mut ctx);
        let k = 1e-11 * 0.5;
        let exact = k * (100e5 - 1e5) / (1.0 + k * 2e9);
        assert!((store[q_out] - exact).abs() <= 1e-12 * exact);
        assert!((store[p2].q - exact).abs() <= 1e-12 * exact);
    }
}
