//! Test plugin for the loader's layout check. Built with `--features mismatch` it is built
//! against a percussim-core whose `FfiWearBatch` has one more field: the same interface number
//! as this program, another layout. Without the feature it is an ordinary (empty-handed) plugin
//! with one signal type.

use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;

static INFO: StaticComponentInfo = StaticComponentInfo {
    type_name: "plugin.wrong_layout",
    kind: ComponentKind::S,
    description: "Test type: a constant 2 on `out`.",
    ports: &[PortSpec::signal_out("out", "2")],
    params: &[],
    variables: &[],
};

percussim_core::inventory::submit! { ComponentRegistration::new(&INFO, create) }

fn create(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    Ok(Box::new(Two(setup.signal("out")?)))
}

struct Two(Option<SignalPort>);

impl Component for Two {
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        if let Some(out) = self.0 {
            ctx.nodes[out] = 2.0;
        }
    }
}

percussim_core::export_plugin!(name = "test-wrong-layout");
