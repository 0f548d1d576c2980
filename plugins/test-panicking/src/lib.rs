//! Test plugin: `plugin.panic_at` (S) writes the time to `out` and panics once the time reaches
//! `t_panic`, to check that a panic in a plugin stops the run with an error instead of aborting.

use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

static INFO: ComponentInfo = ComponentInfo {
    type_name: "plugin.panic_at",
    kind: ComponentKind::S,
    description: "Test type: out = t; panics when t ≥ t_panic.",
    ports: &[PortSpec::signal_out("out", "time [s]")],
    params: &[ParamSpec::real(
        "t_panic",
        "s",
        1e-3,
        0.0,
        1e9,
        "time of the panic",
    )],
    variables: &[VariableSpec::new("t", "s", "time of the last step")],
};

percussim_core::inventory::submit! { ComponentRegistration { info: &INFO, factory: create } }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(PanicAt {
        out: setup.signal("out")?,
        t_panic: setup.real("t_panic")?,
        t: 0.0,
    }))
}

struct PanicAt {
    out: Option<SignalPort>,
    t_panic: f64,
    t: f64,
}

impl Component for PanicAt {
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        self.t = ctx.time;
        if let Some(out) = self.out {
            ctx.nodes[out] = ctx.time;
        }
        if ctx.time >= self.t_panic {
            panic!("deliberate test panic at t = {:.6e} s", ctx.time);
        }
    }
    fn variable(&self, _index: usize, _nodes: &NodesRef) -> f64 {
        self.t
    }
}

percussim_core::export_plugin!(name = "test-panicking");
