//! One FMU instance: its model, its parameters, its built simulation and where it is in the
//! FMI 2.0 co-simulation state machine (book: fmi.md#the-instance).

use percussim_core::model::{BuiltModel, FmuInterface, FmuVariableKind, Model};
use percussim_core::network::recorder::{read_probe, write_probe, Probe};
use percussim_core::registry::Registry;

/// Where an instance is in its life (FMI 2.0, section 4.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` (and `fmi2Reset`): parameters may be set.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initializing,
    /// Stepping.
    Stepping,
    /// After `fmi2Terminate`.
    Terminated,
    /// A step or a call failed: only reading values, `fmi2Reset` and `fmi2FreeInstance` remain.
    Failed,
}

/// An FMU instance.
pub struct Instance {
    /// The model, as in the FMU's resources.
    model: Model,
    /// The component types it is built with: the built-in ones and the FMU's plugins.
    registry: Registry,
    /// The structure server a coupled model's structure runs at (`None`: in this process).
    remote_structure: Option<String>,
    /// The interface, resolved once at instantiation (its parameters' indices and the outputs'
    /// names hold for every build of the model).
    pub interface: FmuInterface,
    /// The current value of every interface variable (parameters as set, outputs as last read).
    values: Vec<f64>,
    /// The simulation, built when initialisation ends.
    built: Option<BuiltModel>,
    /// Where the instance is.
    pub phase: Phase,
    /// The start time the importer set up.
    start_time: f64,
}

impl Instance {
    /// An instance of `model`, built with the component types of `registry`: it is built once
    /// here, so that a model that cannot be built or an `[fmu]` entry that does not resolve
    /// fails at instantiation, with the model's message.
    pub fn new(
        model: Model,
        registry: Registry,
        remote_structure: Option<String>,
    ) -> Result<Instance, String> {
        let (_, interface) = model
            .build_fmu(&registry)
            .map_err(|e| format!("the FMU's model or its [fmu] interface: {e}"))?;
        let values = interface.variables.iter().map(|v| v.start).collect();
        Ok(Instance {
            model,
            registry,
            remote_structure,
            interface,
            values,
            built: None,
            phase: Phase::Instantiated,
            start_time: 0.0,
        })
    }

    /// Back to the state after instantiation (parameters at their start values).
    pub fn reset(&mut self) {
        self.values = self.interface.variables.iter().map(|v| v.start).collect();
        self.built = None;
        self.phase = Phase::Instantiated;
        self.start_time = 0.0;
    }

    /// `fmi2SetupExperiment`: the model starts at time 0 and runs as far as the importer steps.
    pub fn setup(&mut self, start_time: f64) -> Result<(), String> {
        if start_time != 0.0 {
            return Err(format!(
                "a start time of {start_time} s: a percussim model starts at 0 s"
            ));
        }
        self.start_time = start_time;
        Ok(())
    }

    /// Initialisation begins (parameters may still be set).
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        if self.phase != Phase::Instantiated {
            return Err(format!("called in phase {:?}", self.phase));
        }
        self.phase = Phase::Initializing;
        Ok(())
    }

    /// Initialisation ends: the model is built with the parameters as set, and steps next (a
    /// model that does not build fails the instance).
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        if self.phase != Phase::Initializing {
            return Err(format!("called in phase {:?}", self.phase));
        }
        if let Err(e) = self.build() {
            self.phase = Phase::Failed;
            return Err(e);
        }
        self.phase = Phase::Stepping;
        Ok(())
    }

    /// One communication step, in the stepping phase ([`Instance::do_step`]); a failed step
    /// fails the instance.
    pub fn step(&mut self, time: f64, h: f64) -> Result<(), String> {
        if self.phase != Phase::Stepping {
            return Err(format!("called in phase {:?}", self.phase));
        }
        let result = self.do_step(time, h);
        if result.is_err() {
            self.phase = Phase::Failed;
        }
        result
    }

    /// Builds the model with the parameters as set.
    fn build(&mut self) -> Result<(), String> {
        let mut model = self.model.clone();
        // Parameters, and the values inputs and tunable parameters start with (so that the
        // model initialises with them, as it steps with them after).
        for (v, value) in self.interface.variables.iter().zip(&self.values) {
            if let Some(parameter) = &v.start_parameter {
                model
                    .set_parameter(&format!("{parameter}={value:e}"))
                    .map_err(|e| format!("{}: {e}", v.name))?;
            }
        }
        // The outputs' probes of this build (the same names resolve to the same places).
        let (mut built, interface) = model
            .build_fmu(&self.registry)
            .map_err(|e| format!("the model does not build with these parameters: {e}"))?;
        // A coupled model's structure steps in this process, coupled as in `percussim run`
        // (without its result files), or at the structure server the FMU was exported for
        // (`--remote-structure`; the token, if the server asks for one, from PERCUSSIM_TOKEN).
        match &self.remote_structure {
            None => {
                if let Some(coupler) =
                    percussim_core::cosim::Coupler::of_model(&mut built, &model, None)
                        .map_err(|e| format!("cannot couple the structure: {e}"))?
                {
                    built.simulation.add_hook(Box::new(coupler));
                }
            }
            Some(address) => {
                use percussim_core::cosim::remote::{Address, ClientOptions, RemoteStructure};
                let address = Address::parse(address).map_err(|e| e.to_string())?;
                let options = ClientOptions {
                    token: std::env::var("PERCUSSIM_TOKEN").ok(),
                    ..ClientOptions::default()
                };
                let remote =
                    RemoteStructure::of_model(&mut built, &model, &model.path, &address, &options)
                        .map_err(|e| format!("the structure server at {address}: {e}"))?
                        .ok_or("a thin-client FMU of a model without [[coupling]] tables")?;
                built.simulation.add_hook(Box::new(remote));
            }
        }
        self.interface = FmuInterface {
            variables: self
                .interface
                .variables
                .iter()
                .zip(interface.variables)
                .map(|(old, new)| percussim_core::model::FmuVariable {
                    start: old.start,
                    ..new
                })
                .collect(),
        };
        self.built = Some(built);
        self.write_inputs();
        self.read_outputs();
        Ok(())
    }

    /// Writes the inputs' and tunable parameters' values into their nodes.
    fn write_inputs(&mut self) {
        let Some(built) = self.built.as_mut() else {
            return;
        };
        let network = &mut built.simulation.network;
        for (v, value) in self.interface.variables.iter().zip(&self.values) {
            match &v.kind {
                FmuVariableKind::Tunable { node } => {
                    write_probe(network, &Probe::Signal { node: *node }, *value);
                }
                FmuVariableKind::Input(probe) => {
                    write_probe(network, probe, *value);
                }
                _ => {}
            }
        }
    }

    fn read_outputs(&mut self) {
        let Some(built) = &self.built else { return };
        let network = &built.simulation.network;
        for (v, value) in self.interface.variables.iter().zip(self.values.iter_mut()) {
            if let FmuVariableKind::Output(probe) = &v.kind {
                *value = read_probe(network, probe);
            }
        }
    }

    /// The value of variable `vr`.
    pub fn get(&self, vr: u32) -> Result<f64, String> {
        let i = self.index(vr)?;
        Ok(self.values[i])
    }

    /// Sets parameter `vr` (before initialisation ends), or tunable parameter or input `vr`
    /// (any time before the instance terminates; it holds from the next step on). The value must
    /// be finite and inside the variable's range.
    pub fn set(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let i = self.index(vr)?;
        let v = &self.interface.variables[i];
        let what = match v.kind {
            FmuVariableKind::Output(_) => {
                return Err(format!("{} is an output: it cannot be set", v.name))
            }
            FmuVariableKind::Parameter { .. } => {
                if !matches!(self.phase, Phase::Instantiated | Phase::Initializing) {
                    return Err(format!(
                        "parameter {} is fixed once initialisation has ended",
                        v.name
                    ));
                }
                "parameter"
            }
            FmuVariableKind::Tunable { .. } | FmuVariableKind::Input(_) => {
                let what = if matches!(v.kind, FmuVariableKind::Tunable { .. }) {
                    "tunable parameter"
                } else {
                    "input"
                };
                if matches!(self.phase, Phase::Terminated | Phase::Failed) {
                    return Err(format!("{what} {} set after the run ended", v.name));
                }
                what
            }
        };
        if !value.is_finite() {
            return Err(format!("{what} {} = {value}: not a finite number", v.name));
        }
        let (min, max) = v.range;
        if !(min..=max).contains(&value) {
            return Err(format!(
                "{what} {} = {value}: outside its range [{min}, {max}]",
                v.name
            ));
        }
        self.values[i] = value;
        Ok(())
    }

    fn index(&self, vr: u32) -> Result<usize, String> {
        self.interface
            .by_reference(vr)
            .map(|v| v.value_reference as usize - 1)
            .ok_or_else(|| {
                format!(
                    "no variable with value reference {vr} (the FMU has 1 to {})",
                    self.interface.variables.len()
                )
            })
    }

    /// A communication step: the inputs as set go into their nodes, then the network steps from
    /// `time` to `time + h`, which must be a whole number of network steps.
    fn do_step(&mut self, time: f64, h: f64) -> Result<(), String> {
        let Some((now, dt)) = self
            .built
            .as_ref()
            .map(|b| (b.simulation.time, b.simulation.network.dt))
        else {
            return Err("a step before initialisation ended".into());
        };
        if (time - now).abs() > 1e-9 * dt.max(now.abs()) + 1e-12 * dt {
            return Err(format!(
                "fmi2DoStep from t = {time} s, but the model is at t = {now} s"
            ));
        }
        if !(h.is_finite() && h >= 0.0) {
            return Err(format!("a communication step of {h} s"));
        }
        let steps = (h / dt).round();
        if (steps * dt - h).abs() > 1e-9 * h.max(dt) {
            return Err(format!(
                "a communication step of {h} s is not a whole number of the model's steps of {dt} s"
            ));
        }
        self.write_inputs();
        let Some(built) = self.built.as_mut() else {
            return Err("a step before initialisation ended".into());
        };
        for _ in 0..steps as u64 {
            if let Err(e) = built.simulation.step() {
                let at = built.simulation.time;
                self.read_outputs();
                return Err(format!("the model failed at t = {at} s: {e}"));
            }
        }
        self.read_outputs();
        Ok(())
    }

    /// The time the model has reached [s].
    pub fn time(&self) -> f64 {
        self.built
            .as_ref()
            .map_or(self.start_time, |b| b.simulation.time)
    }

    /// `fmi2Terminate`: the model's components and hooks finish (their files, if any).
    pub fn terminate(&mut self) -> Result<(), String> {
        self.phase = Phase::Terminated;
        match self.built.as_mut() {
            Some(b) => b.simulation.finalize().map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
}
