//! Signal-driven parameters: a parameter value, or the current value of a signal.
//!
//! A component declares which of its parameters a model may drive ([`ParamSpec::drivable`])
//! and reads each of them through one [`DrivenParam`] taken from
//! [`ComponentSetup::driven`]. The model drives one with
//!
//! ```toml
//! [[component]]
//! name = "cavity"
//! type = "hydraulic.volume"
//! drive = { V = "stroke.out" }   # V follows the signal output `stroke.out`
//! ```
//!
//! and the assembler checks the rest (the parameter exists and is drivable, is not also given a
//! value, and the signal is a signal output), so no component has code of its own for it. Signal
//! blocks run before C- and Q-type components each step, so the value read is that of the
//! current step.
//!
//! [`ParamSpec::drivable`]: super::metadata::ParamSpec::drivable

use super::component::{ComponentSetup, ParamValue, StepContext};
use super::nodes::{NodesRef, SignalPort};

/// A parameter that is either its model value or, when the model drives it, the value of a
/// signal node. Clamped to the parameter's range when read.
#[derive(Clone, Debug, PartialEq)]
pub struct DrivenParam {
    name: String,
    value: f64,
    signal: Option<SignalPort>,
    min: f64,
    max: f64,
}

impl DrivenParam {
    /// A parameter that is not driven: always `value`.
    pub fn constant(name: impl Into<String>, value: f64) -> Self {
        DrivenParam {
            name: name.into(),
            value,
            signal: None,
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
        }
    }
    /// True when a signal drives the parameter.
    #[inline]
    pub fn is_driven(&self) -> bool {
        self.signal.is_some()
    }
    /// The signal node driving it, if any.
    pub fn signal(&self) -> Option<SignalPort> {
        self.signal
    }
    /// The parameter's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The model value (the default when the parameter is driven).
    pub fn model_value(&self) -> f64 {
        self.value
    }
    /// The allowed range `[min, max]`.
    pub fn range(&self) -> (f64, f64) {
        (self.min, self.max)
    }

    /// The value now: the model value, or the driving signal's value clamped to the range
    /// (NaN gives the lower bound). No allocation.
    #[inline]
    pub fn value(&self, nodes: &NodesRef<'_>) -> f64 {
        match self.signal {
            None => self.value,
            Some(s) => clamp(nodes[s], self.min, self.max),
        }
    }

    /// The value now, as [`DrivenParam::value`], reporting a failure through `ctx` when the
    /// signal is outside the parameter's range (the run then stops after this step with the
    /// component's name and this message). For `step`.
    #[inline]
    pub fn get(&self, ctx: &mut StepContext<'_>) -> f64 {
        match self.signal {
            None => self.value,
            Some(s) => {
                let v = ctx.nodes[s];
                if v >= self.min && v <= self.max {
                    v
                } else {
                    if !ctx.has_failed() {
                        ctx.fail(self.out_of_range(v));
                    }
                    clamp(v, self.min, self.max)
                }
            }
        }
    }

    /// The value at initialisation (signals are initialised before C- and Q-type components):
    /// an error when the signal is outside the parameter's range.
    pub fn initial(&self, nodes: &NodesRef<'_>) -> Result<f64, String> {
        match self.signal {
            None => Ok(self.value),
            Some(s) => {
                let v = nodes[s];
                if v >= self.min && v <= self.max {
                    Ok(v)
                } else {
                    Err(self.out_of_range(v))
                }
            }
        }
    }

    fn out_of_range(&self, v: f64) -> String {
        format!(
            "driven parameter `{}` = {v} is outside its range [{}, {}]",
            self.name, self.min, self.max
        )
    }
}

#[inline]
fn clamp(v: f64, min: f64, max: f64) -> f64 {
    if v >= min {
        v.min(max)
    } else {
        min
    }
}

impl ComponentSetup<'_> {
    /// A drivable real parameter: its value, or the signal the model drives it with.
    /// An error for a parameter that is not declared [`drivable`] (so a component cannot
    /// silently ignore a drive) or not a number.
    ///
    /// [`drivable`]: super::metadata::ParamSpec::drivable
    pub fn driven(&self, name: &str) -> Result<DrivenParam, String> {
        let Some((i, spec)) = self.info.param(name) else {
            return Err(format!(
                "component type `{}` has no parameter `{name}`",
                self.info.type_name
            ));
        };
        if !spec.drivable {
            return Err(format!(
                "parameter `{name}` of `{}` is not declared drivable",
                self.info.type_name
            ));
        }
        let value = match self.params.get(i) {
            Some(ParamValue::Real(v)) => *v,
            _ => {
                return Err(format!(
                    "parameter `{name}` of `{}` must be a number",
                    self.name
                ))
            }
        };
        Ok(DrivenParam {
            name: name.to_string(),
            value,
            signal: self.drives.get(i).copied().flatten(),
            min: spec.min,
            max: spec.max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::{
        assemble, Component, ComponentKind, DriveSpec, InstanceSpec, NetworkSpec, ParamSpec,
        PortNodes, PortSpec, Recorder, Simulation, StaticComponentInfo,
    };
    use crate::registry::{Origin, Registry};

    static CLOCK: StaticComponentInfo = StaticComponentInfo {
        type_name: "test.clock",
        kind: ComponentKind::S,
        description: "out = t",
        ports: &[PortSpec::signal_out("out", "time")],
        params: &[],
        variables: &[],
    };
    static FOLLOW: StaticComponentInfo = StaticComponentInfo {
        type_name: "test.follow",
        kind: ComponentKind::S,
        description: "out = k",
        ports: &[PortSpec::signal_out("out", "k")],
        params: &[ParamSpec::real("k", "-", 0.5, -1.0, 1.0, "value").drivable()],
        variables: &[],
    };

    struct Clock(SignalPort);
    impl Component for Clock {
        fn step(&mut self, ctx: &mut StepContext<'_>) {
            ctx.nodes[self.0] = ctx.time;
        }
    }
    struct Follow(SignalPort, DrivenParam);
    impl Component for Follow {
        fn step(&mut self, ctx: &mut StepContext<'_>) {
            ctx.nodes[self.0] = self.1.get(ctx);
        }
    }

    fn registry() -> Registry {
        let mut r = Registry::new();
        r.add(
            &CLOCK,
            |s| Ok(Box::new(Clock(s.signal_required("out")?))),
            Origin::Builtin,
        )
        .unwrap();
        r.add(
            &FOLLOW,
            |s| Ok(Box::new(Follow(s.signal_required("out")?, s.driven("k")?))),
            Origin::Builtin,
        )
        .unwrap();
        r
    }

    fn instance(name: &str, type_name: &str) -> InstanceSpec {
        InstanceSpec {
            name: name.into(),
            name_span: None,
            type_name: type_name.into(),
            type_span: None,
            params: Vec::new(),
            substeps: 1,
        }
    }

    /// A signal block with a driven parameter runs after the block driving it, whatever the
    /// model order, so it reads the value of the current step; an undriven one keeps its value.
    #[test]
    fn a_driven_signal_block_runs_after_its_driver() {
        let spec = NetworkSpec {
            dt: 1e-3,
            instances: vec![
                instance("follow", "test.follow"),
                instance("still", "test.follow"),
                instance("clock", "test.clock"),
            ],
            connections: Vec::new(),
            unbatched: false,
            bound_ports: Vec::new(),
            drives: vec![DriveSpec {
                component: "follow".into(),
                param: "k".into(),
                param_span: None,
                signal: "clock.out".into(),
                signal_span: None,
            }],
        };
        let net = assemble(&spec, &registry()).expect("assembles");
        let out = |name: &str| match &net.instance(name).unwrap().ports[0] {
            PortNodes::Signal(Some(s)) => *s,
            _ => unreachable!(),
        };
        let (follow, still) = (out("follow"), out("still"));
        let mut sim = Simulation::new(net, Recorder::new(Vec::new(), Vec::new(), 1, 0));
        sim.initialize().unwrap();
        for _ in 0..5 {
            sim.step().unwrap();
            let nodes = sim.network.nodes.view_ref();
            assert_eq!(nodes[follow], sim.time);
            assert_eq!(nodes[still], 0.5);
        }
        // Past the range [−1, 1] the run stops with the parameter named.
        let mut failed = None;
        for _ in 0..2000 {
            if let Err(e) = sim.step() {
                failed = Some(e.to_string());
                break;
            }
        }
        let failed = failed.expect("k > 1000 stops the run");
        assert!(failed.contains("driven parameter `k`"), "{failed}");
        assert!((sim.time - 1.001).abs() < 1e-9, "t = {}", sim.time);
    }

    #[test]
    fn driving_refusals() {
        let mut spec = NetworkSpec {
            dt: 1e-3,
            instances: vec![instance("a", "test.follow"), instance("b", "test.clock")],
            connections: Vec::new(),
            unbatched: false,
            bound_ports: Vec::new(),
            drives: vec![DriveSpec {
                component: "a".into(),
                param: "k".into(),
                param_span: Some(3..4),
                signal: "b.out".into(),
                signal_span: Some(9..14),
            }],
        };
        spec.drives.push(spec.drives[0].clone());
        let e = assemble(&spec, &registry()).err().unwrap();
        assert!(e.message.contains("driven twice"), "{e}");
        spec.drives.pop();
        spec.drives[0].component = "b".into();
        let e = assemble(&spec, &registry()).err().unwrap();
        assert!(e.message.contains("no parameter `k`"), "{e}");
        assert_eq!(
            e.help.as_deref(),
            Some("test.clock has no drivable parameters")
        );
        assert_eq!(e.span, Some(3..4));
        spec.drives[0].component = "a".into();
        spec.drives[0].signal = "a.out".into();
        // A block driving itself is an algebraic loop.
        let e = assemble(&spec, &registry()).err().unwrap();
        assert!(e.message.contains("algebraic loop"), "{e}");
    }

    #[test]
    fn values_are_clamped_to_the_range() {
        let mut store = crate::network::NodeStore::default();
        let s = store.add_signal();
        let p = DrivenParam {
            name: "V".into(),
            value: 1.0,
            signal: Some(s),
            min: 0.5,
            max: 2.0,
        };
        for (signal, value) in [(1.5, 1.5), (3.0, 2.0), (0.1, 0.5), (f64::NAN, 0.5)] {
            store.signal[0] = signal;
            assert_eq!(p.value(&store.view_ref()), value);
        }
        store.signal[0] = 3.0;
        assert!(p
            .initial(&store.view_ref())
            .unwrap_err()
            .contains("outside"));
        let c = DrivenParam::constant("V", 4.0);
        assert!(!c.is_driven());
        assert_eq!(c.value(&store.view_ref()), 4.0);
    }
}
