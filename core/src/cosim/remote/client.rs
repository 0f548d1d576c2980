//! The network's end of a remote coupling: [`RemoteStructure`], an exchange hook that sends the
//! coupled nodes' numbers to a structure server and writes its answers back (book: remote.md).
//! A library type, so that any host of a network (the command line, an FMU) can be a client.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use super::handshake::{wire_layout, Hello, Welcome, PROTOCOL_VERSION};
use super::report::{read_report, RunStatus};
use super::transport::Address;
use super::wire::{BodyReader, FrameIo, LinkCounters, LinkError, MessageType};
use crate::checkpoint::{NotCheckpointable, StateVisitor};
use crate::cosim::exchange::{ExchangeLayout, ExchangeRing, NetworkPorts};
use crate::cosim::plan::choose_substeps;
use crate::cosim::CouplerReport;
use crate::model::{BuiltModel, Model};
use crate::network::{ExchangeHook, Nodes, NodesRef};

/// How a client connects.
#[derive(Clone, Debug)]
pub struct ClientOptions {
    /// How long any one read or write may wait (the handshake included).
    pub timeout: Duration,
    /// The shared token, if the server asks for one.
    pub token: Option<String>,
    /// Set when the user stops the run (Ctrl-C): the server is told the run was interrupted.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            timeout: Duration::from_secs(30),
            token: None,
            stop: None,
        }
    }
}

/// What the structure server reported at the end of the run.
#[derive(Clone, Debug)]
pub struct RemoteReport {
    /// The server's address.
    pub address: String,
    /// The coupling's report (without the structure's own summary, which the server keeps).
    pub coupler: CouplerReport,
    /// The server's results folder, as the server names it.
    pub server_results: String,
    /// What went over the wire.
    pub counters: LinkCounters,
    /// Network steps exchanged.
    pub steps: u64,
    /// Numbers per step to the structure and back.
    pub values_per_step: (usize, usize),
}

/// A structure in another process or on another machine, coupled like the in-process
/// [`Coupler`](crate::cosim::Coupler): after the C stage the coupled nodes' numbers go to the
/// server, which answers with the structure's. In lock-step (an exchange lag of 0) one message
/// goes each way per network step, and the network waits for each answer. With a lag of `L`
/// steps the answer to step `n` is due at step `n + L`: the numbers of `⌈(L+1)/2⌉` steps go in
/// one message, and both processes compute at the same time (pipelined).
pub struct RemoteStructure {
    name: String,
    address: String,
    ports: NetworkPorts,
    io: FrameIo,
    /// The numbers of the steps whose answers are not yet delivered, both ways.
    ring: ExchangeRing,
    /// Each step's end time, by ring slot.
    times: Vec<f64>,
    batch: u64,
    welcome: Welcome,
    /// Steps gathered.
    step: u64,
    /// Steps sent to the server.
    sent: u64,
    /// Steps the server has answered.
    answered: u64,
    dt_network_s: f64,
    stop_time_s: f64,
    stop: Option<Arc<AtomicBool>>,
    /// The link failed: the peer is not spoken to again.
    broken: bool,
    report: Option<RemoteReport>,
}

impl RemoteStructure {
    /// Connects the couplings of a built coupled model to the structure server at `address`:
    /// takes the coupling plan out of `built` (and drops its structure, whose stable step gives
    /// the sub-steps this model expects) and shakes hands. `None` for a model without
    /// `[[coupling]]`s. The caller adds it to the simulation as a hook.
    pub fn of_model(
        built: &mut BuiltModel,
        model: &Model,
        model_name: &str,
        address: &Address,
        options: &ClientOptions,
    ) -> Result<Option<Self>, String> {
        let Some(plan) = built.coupling.take() else {
            return Ok(None);
        };
        let structure = built
            .structure
            .take()
            .ok_or("a coupled model without a structure")?;
        let dt = built.simulation.network.dt;
        let k = choose_substeps(
            dt,
            structure.stable_time_step_s(),
            model.structure_time_step_s(),
            plan.substeps,
        )?;
        drop(structure);
        let lag = plan.lag_steps;
        let ports = NetworkPorts::new(plan.couplings);
        let hello = Hello {
            version: PROTOCOL_VERSION,
            token: options.token.clone().unwrap_or_default(),
            model: model_name.to_string(),
            dt_network_s: dt,
            start_time_s: built.simulation.time,
            stop_time_s: built.stop_time_s,
            lag_steps: lag,
            batch_steps: lag.div_ceil(2).max(1).min(lag + 1),
            expected_substeps: k,
            expected_structure_step_s: dt / k as f64,
            layout: wire_layout(&ExchangeLayout::of(ports.couplings())),
        };
        Self::connect(address, ports, hello, options).map(Some)
    }

    /// Connects `ports` to the server at `address` with the opening message `hello`.
    pub fn connect(
        address: &Address,
        ports: NetworkPorts,
        hello: Hello,
        options: &ClientOptions,
    ) -> Result<Self, String> {
        let at = address.to_string();
        let conn = address
            .connect(options.timeout)
            .map_err(|e| format!("cannot reach the structure server at {at}: {e}"))?;
        let mut io = FrameIo::new(conn, Some(options.timeout))
            .map_err(|e| format!("cannot set up the connection to {at}: {e}"))?;
        let says = |e: LinkError| format!("the structure server at {at} {e} during the handshake");
        io.send(MessageType::Hello, |w| hello.write(w))
            .map_err(says)?;
        let welcome = match io.recv().map_err(says)? {
            (MessageType::Welcome, body) => Welcome::read(body).map_err(says)?,
            (MessageType::Refuse, body) => {
                let why = BodyReader::new(body, "Refuse").str().map_err(says)?;
                return Err(format!(
                    "the structure server at {at} refused the run: {why}"
                ));
            }
            (t, _) => {
                return Err(says(LinkError::Garbage(format!(
                    "a {t:?} message where a Welcome or Refuse belongs"
                ))))
            }
        };
        if welcome.version != PROTOCOL_VERSION {
            return Err(format!(
                "the structure server at {at} speaks protocol version {}, this client {PROTOCOL_VERSION}",
                welcome.version
            ));
        }
        if welcome.substeps != hello.expected_substeps
            || welcome.structure_step_s.to_bits() != hello.expected_structure_step_s.to_bits()
        {
            return Err(format!(
                "the structure server at {at} takes {} sub-steps of {:e} s per network step of {:e} s; this model expects {} of {:e} s — the two model files differ in their [structure] or [cosim]",
                welcome.substeps,
                welcome.structure_step_s,
                hello.dt_network_s,
                hello.expected_substeps,
                hello.expected_structure_step_s
            ));
        }
        let ring = ExchangeRing::new(&ExchangeLayout::of(ports.couplings()), hello.lag_steps);
        Ok(RemoteStructure {
            name: format!("structure server at {at}"),
            address: at,
            times: vec![0.0; hello.lag_steps as usize + 1],
            batch: hello.batch_steps as u64,
            ring,
            ports,
            io,
            welcome,
            step: 0,
            sent: 0,
            answered: 0,
            dt_network_s: hello.dt_network_s,
            stop_time_s: hello.stop_time_s,
            stop: options.stop.clone(),
            broken: false,
            report: None,
        })
    }

    /// The server's answer to the handshake.
    pub fn welcome(&self) -> &Welcome {
        &self.welcome
    }

    /// The server's report, once the run has ended and the server has answered.
    pub fn report(&self) -> Option<&RemoteReport> {
        self.report.as_ref()
    }

    fn ports_layout(&self) -> ExchangeLayout {
        ExchangeLayout::of(self.ports.couplings())
    }

    /// Network steps by which the structure's answer arrives late (0: lock-step).
    pub fn lag_steps(&self) -> u64 {
        self.ring.lag()
    }

    /// Network steps per `Steps` message.
    pub fn batch_steps(&self) -> u64 {
        self.batch
    }

    /// The server's address.
    pub fn address(&self) -> &str {
        &self.address
    }

    /// Network steps exchanged so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// What went over the wire so far.
    pub fn counters(&self) -> LinkCounters {
        self.io.counters
    }

    fn peer_says(&mut self, e: LinkError) -> String {
        self.broken = true;
        format!("the structure server at {} {e}", self.address)
    }

    /// Sends the gathered steps not yet sent, in one `Steps` message.
    fn flush(&mut self) -> Result<(), String> {
        let (first, count) = (self.sent, self.step - self.sent);
        if count == 0 {
            return Ok(());
        }
        let (ring, times, slots) = (&self.ring, &self.times, self.times.len() as u64);
        let sent = self.io.send(MessageType::Steps, |w| {
            w.u64(first).u32(count as u32);
            for m in first..first + count {
                w.f64(times[(m % slots) as usize]).f64s(ring.both(m).0);
            }
        });
        sent.map_err(|e| self.peer_says(e))?;
        self.sent += count;
        Ok(())
    }

    /// Reads the next message, which must be the `Results` of the steps after those answered;
    /// keeps the answers in the ring.
    fn receive(&mut self) -> Result<(), String> {
        let (answered, sent) = (self.answered, self.sent);
        let got = match self.io.recv() {
            Ok((MessageType::Results, body)) => {
                let mut r = BodyReader::new(body, "Results");
                let ring = &mut self.ring;
                (|| {
                    let index = r.u64()?;
                    let count = r.u32()? as u64;
                    if index != answered || count == 0 || index + count > sent {
                        return Err(LinkError::Garbage(format!(
                            "a Results message for {count} step(s) from step {index}, where the answers from step {answered} to at most step {} were due",
                            sent.saturating_sub(1)
                        )));
                    }
                    for m in index..index + count {
                        r.f64s(ring.both_mut(m).1)?;
                    }
                    r.end()?;
                    Ok(count)
                })()
            }
            Ok((MessageType::Fail, body)) => {
                let mut r = BodyReader::new(body, "Fail");
                let (t, why) = (r.f64().unwrap_or(f64::NAN), r.str().unwrap_or_default());
                self.broken = true;
                return Err(format!(
                    "the structure server at {} failed at t = {t:.6e} s: {why}",
                    self.address
                ));
            }
            Ok((t, _)) => Err(LinkError::Garbage(format!(
                "a {t:?} message where Results belong"
            ))),
            Err(e) => Err(e),
        };
        let count = got.map_err(|e| self.peer_says(e))?;
        self.answered += count;
        Ok(())
    }

    /// One network step: its numbers into the ring (and to the server when a message is
    /// full or the run is at its end), then the answer due now into the nodes.
    fn exchange(&mut self, time: f64, nodes: &mut Nodes<'_>) -> Result<(), String> {
        let n = self.step;
        self.ports.gather(nodes, self.ring.sent_mut(n));
        let slots = self.times.len() as u64;
        self.times[(n % slots) as usize] = time;
        self.step += 1;
        let last = time >= self.stop_time_s - 0.5 * self.dt_network_s;
        if self.step - self.sent >= self.batch || last {
            self.flush()?;
        }
        let lag = self.ring.lag();
        if n >= lag {
            while self.answered <= n - lag {
                if self.sent <= self.answered {
                    // Nothing due can arrive before it is sent (a batch longer than lag + 1).
                    self.flush()?;
                }
                self.receive()?;
            }
        }
        self.ring.deliver(&self.ports, n, nodes);
        Ok(())
    }

    fn finish(&mut self, time: f64) -> Result<(), String> {
        let status = if time >= self.stop_time_s - 0.5 * self.dt_network_s {
            RunStatus::Completed
        } else if self
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            RunStatus::Interrupted
        } else {
            RunStatus::Failed
        };
        // The server advances over every step taken, also those whose answers are not due.
        self.flush()?;
        while self.answered < self.sent {
            self.receive()?;
        }
        let sent = self.io.send(MessageType::Finish, |w| {
            w.f64(time).u8(status as u8);
        });
        sent.map_err(|e| self.peer_says(e))?;
        let report = match self.io.recv() {
            Ok((MessageType::Report, body)) => read_report(body),
            Ok((MessageType::Fail, body)) => {
                let mut r = BodyReader::new(body, "Fail");
                let (t, why) = (r.f64().unwrap_or(f64::NAN), r.str().unwrap_or_default());
                self.broken = true;
                return Err(format!(
                    "the structure server at {} failed at t = {t:.6e} s: {why}",
                    self.address
                ));
            }
            Ok((t, _)) => Err(LinkError::Garbage(format!(
                "a {t:?} message where the Report belongs"
            ))),
            Err(e) => Err(e),
        };
        let (coupler, server_results) = report.map_err(|e| self.peer_says(e))?;
        self.report = Some(RemoteReport {
            address: self.address.clone(),
            coupler,
            server_results,
            counters: self.io.counters,
            steps: self.step,
            values_per_step: (
                self.ports_layout().to_structure(),
                self.ports_layout().to_network(),
            ),
        });
        self.io.connection().shutdown();
        Ok(())
    }
}

impl ExchangeHook for RemoteStructure {
    fn name(&self) -> &str {
        &self.name
    }

    fn after_c(&mut self, time: f64, nodes: &mut Nodes<'_>) -> Result<(), String> {
        if self.broken {
            return Err(format!("the link to {} is down", self.address));
        }
        self.exchange(time, nodes)
    }

    /// Tells the server how the run ended and takes its report ([`RemoteStructure::report`]).
    fn finalize(&mut self, time: f64, _nodes: &NodesRef<'_>) -> Result<(), String> {
        if self.broken || self.report.is_some() {
            return Ok(());
        }
        self.finish(time)
    }

    /// A remote structure's state is the server's: no restart files.
    fn checkpoint(&mut self, _s: &mut StateVisitor<'_>) -> Result<(), NotCheckpointable> {
        Err(NotCheckpointable)
    }

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }
}
