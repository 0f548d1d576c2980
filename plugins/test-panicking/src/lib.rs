//! Test plugin: `plugin.panic_at` (S) writes the time to `out` and panics once the time reaches
//! `t_panic`, to check that a panic in a plugin stops the run with an error instead of aborting.
//! `plugin.panic_wear` (wear law) does the same inside the structure solver: zero wear until
//! `t_panic`, then a panic. `plugin.fan_out` (S) checks what crosses the boundary besides the
//! step: ports and variables built per instance from a parameter, a text parameter, `finalize`.

use percussim_core::network::*;
use percussim_core::registry::ComponentRegistration;
use percussim_core::structure::law::{
    LawConstructor, LawInfo, LawKind, LawRegistration, LawSetup, WearBatch, WearHistory, WearLaw,
};

static INFO: StaticComponentInfo = StaticComponentInfo {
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

percussim_core::inventory::submit! { ComponentRegistration::new(&INFO, create) }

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
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        Some(VariableId(match name {
            "t" => 0,
            _ => return None,
        }))
    }

    fn read_variable(&self, _id: VariableId, _nodes: &NodesRef) -> f64 {
        self.t
    }
}

static FAN_OUT: StaticComponentInfo = StaticComponentInfo {
    type_name: "plugin.fan_out",
    kind: ComponentKind::S,
    description: "Test type: n signal outputs out1 … outN (n a parameter), out_k = k·t; \
                  variables v1 … vN the same; `label` is told in a note and in the error of \
                  `finalize` when `fail_finalize` = 1.",
    ports: &[],
    params: &[
        ParamSpec::real("n", "-", 2.0, 1.0, 16.0, "number of outputs"),
        ParamSpec::text("label", "fan", "a name told in the notes"),
        ParamSpec::real("fail_finalize", "-", 0.0, 0.0, 1.0, "1: finalize fails"),
    ],
    variables: &[],
};

percussim_core::inventory::submit! {
    ComponentRegistration::with_instance_info(&FAN_OUT, create_fan_out, fan_out_info)
}

/// Number of outputs of a `plugin.fan_out` with these parameters.
fn outputs(info: &ComponentInfo, params: &[ParamValue]) -> Result<usize, String> {
    let (i, _) = info.param("n").ok_or("no parameter n")?;
    match params[i] {
        ParamValue::Real(n) => Ok(n as usize),
        _ => Err("n must be a number".into()),
    }
}

fn fan_out_info(ty: &ComponentInfo, params: &[ParamValue]) -> Result<ComponentInfo, String> {
    let n = outputs(ty, params)?;
    let mut info = ty.clone();
    info.ports = (1..=n)
        .map(|k| {
            PortSpec::owned(
                format!("out{k}"),
                Domain::Signal,
                PortRole::SignalOut,
                false,
                format!("{k}·t"),
            )
        })
        .collect::<Vec<_>>()
        .into();
    info.variables = (1..=n)
        .map(|k| VariableSpec::owned(format!("v{k}"), "s", format!("{k}·t")))
        .collect::<Vec<_>>()
        .into();
    Ok(info)
}

fn create_fan_out(setup: &ComponentSetup<'_>) -> Result<Box<dyn Component>, String> {
    let n = outputs(setup.info, setup.params)?;
    let outs = (1..=n)
        .map(|k| setup.signal_required(&format!("out{k}")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Box::new(FanOut {
        outs,
        label: setup.text("label")?.to_string(),
        fail_finalize: setup.real("fail_finalize")? > 0.5,
        t: 0.0,
    }))
}

struct FanOut {
    outs: Vec<SignalPort>,
    label: String,
    fail_finalize: bool,
    t: f64,
}

impl Component for FanOut {
    fn step(&mut self, ctx: &mut StepContext<'_>) {
        self.t = ctx.time;
        for (k, &out) in self.outs.iter().enumerate() {
            ctx.nodes[out] = (k + 1) as f64 * ctx.time;
        }
    }
    fn bind_variable(&self, name: &str) -> Option<VariableId> {
        let k: u32 = name.strip_prefix('v')?.parse().ok()?;
        (1..=self.outs.len() as u32)
            .contains(&k)
            .then_some(VariableId(k))
    }
    fn read_variable(&self, id: VariableId, _nodes: &NodesRef) -> f64 {
        id.0 as f64 * self.t
    }
    fn notes(&self) -> Vec<String> {
        vec![format!("label {}", self.label)]
    }
    fn finalize(&mut self, ctx: &mut StepContext<'_>) -> Result<(), String> {
        if self.fail_finalize {
            Err(format!(
                "{} could not finish at t = {:e} s",
                self.label, ctx.time
            ))
        } else {
            Ok(())
        }
    }
}

static WEAR_INFO: LawInfo = LawInfo {
    type_name: "plugin.panic_wear",
    kind: LawKind::Wear,
    description: "Test wear law: zero wear; panics when t ≥ t_panic.",
    params: &[ParamSpec::real(
        "t_panic",
        "s",
        1e-3,
        0.0,
        1e9,
        "time of the panic",
    )],
};

percussim_core::inventory::submit! {
    LawRegistration { info: &WEAR_INFO, constructor: LawConstructor::Wear(create_wear) }
}

fn create_wear(setup: &LawSetup<'_>) -> Result<Box<dyn WearLaw>, String> {
    Ok(Box::new(PanicWear {
        t_panic: setup.param("t_panic")?,
    }))
}

struct PanicWear {
    t_panic: f64,
}

impl WearLaw for PanicWear {
    fn name(&self) -> &str {
        WEAR_INFO.type_name
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        vec![("t_panic".into(), self.t_panic)]
    }
    fn wear_rate(
        &self,
        batch: &WearBatch<'_>,
        _history: &mut WearHistory<'_>,
        rate: &mut [f64],
    ) -> Result<(), String> {
        if batch.time_s >= self.t_panic {
            panic!("deliberate test panic at t = {:.6e} s", batch.time_s);
        }
        rate.fill(0.0);
        Ok(())
    }
}

percussim_core::export_plugin!(name = "test-panicking");
