//! Test plugin for the loader's interface check. Built with `--features mismatch` it exports a
//! `PERCUSSIM_PLUGIN_INTERFACE` one above this program's; without, it is an ordinary plugin.

use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "plugin.wrong_interface",
    kind: ComponentKind::S,
    description: "Test type: a constant 1 on `out`.",
    ports: &[PortSpec::signal_out("out", "1")],
    params: &[],
    variables: &[],
};

percussim_core::inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(One(setup.signal("out")?)))
}

struct One(Option<SignalPort>);

impl Component for One {
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        if let Some(out) = self.0 {
            ctx.nodes[out] = 1.0;
        }
    }
}

percussim_core::export_plugin!(name = "test-wrong-interface");
