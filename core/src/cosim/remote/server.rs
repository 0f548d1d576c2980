//! The structure's end of a remote coupling: a [`Server`] that accepts one client at a time and
//! runs a [`StructureSide`] for it ([`serve_connection`]); book: remote.md.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use super::handshake::{layout_difference, wire_layout, Hello, Welcome, PROTOCOL_VERSION};
use super::report::{write_report, RunStatus};
use super::transport::{Address, Connection, Listener};
use super::wire::{BodyReader, FrameIo, LinkCounters, LinkError, MessageType};
use crate::cosim::StructureSide;

/// How a server runs.
#[derive(Clone, Debug)]
pub struct ServerOptions {
    /// The shared token clients must present; required to listen beyond loopback.
    pub token: Option<String>,
    /// How long any one read or write may wait.
    pub timeout: Duration,
    /// Set to stop (Ctrl-C, SIGTERM): a run in progress fails with a message to its client.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for ServerOptions {
    fn default() -> Self {
        ServerOptions {
            token: None,
            timeout: Duration::from_secs(30),
            stop: None,
        }
    }
}

/// How one coupled run went, seen from the server.
pub struct ServedRun {
    /// The client.
    pub peer: String,
    /// Its opening message, if it got that far.
    pub hello: Option<Hello>,
    /// The structure as the run left it (`None` when the handshake failed before it was built).
    pub side: Option<StructureSide>,
    /// `completed`, `interrupted` or `failed`.
    pub status: RunStatus,
    /// What went wrong, in words.
    pub error: Option<String>,
    /// The network time the last exchange ended at [s].
    pub end_time_s: f64,
    /// Network steps exchanged.
    pub steps: u64,
    /// What went over the wire.
    pub counters: LinkCounters,
}

/// A bound structure server.
pub struct Server {
    listener: Arc<Listener>,
    options: ServerOptions,
}

impl Server {
    /// Binds to `address`. Beyond loopback (TCP on an address other machines reach) a token is
    /// required, or the server does not start.
    pub fn bind(address: &Address, options: ServerOptions) -> Result<Server, String> {
        let listener =
            Listener::bind(address).map_err(|e| format!("cannot listen on {address}: {e}"))?;
        if !listener.is_local() && options.token.as_deref().unwrap_or("").is_empty() {
            return Err(format!(
                "{} is reachable from other machines: a structure server there needs a shared token (PERCUSSIM_TOKEN or --token-file FILE); without one, listen on loopback (tcp://127.0.0.1:PORT) or a Unix socket",
                listener.address()
            ));
        }
        Ok(Server {
            listener: Arc::new(listener),
            options,
        })
    }

    /// Where clients reach the server.
    pub fn address(&self) -> Address {
        self.listener.address()
    }

    /// Serves clients one at a time: each is handed to `serve` (usually a call of
    /// [`serve_connection`]); a client that comes while one is served is refused with a message
    /// naming the one being served. Returns after `runs` clients (`None`: until the stop flag).
    pub fn run(&self, runs: Option<u64>, mut serve: impl FnMut(Connection)) -> Result<(), String> {
        let (tx, rx) = mpsc::channel::<(Connection, String)>();
        let busy = Arc::new(std::sync::Mutex::new(None::<String>));
        let (listener, busy_a) = (self.listener.clone(), busy.clone());
        let timeout = self.options.timeout.min(Duration::from_secs(5));
        std::thread::spawn(move || loop {
            let Ok(conn) = listener.accept() else {
                continue;
            };
            let peer = conn.peer();
            let serving = busy_a.lock().map(|b| b.clone()).unwrap_or(None);
            match serving {
                Some(other) => {
                    std::thread::spawn(move || {
                        refuse(
                            conn,
                            timeout,
                            &format!("the server is serving a coupled run for {other}; it serves one run at a time — try again when that run has ended"),
                        )
                    });
                }
                None => {
                    if let Ok(mut b) = busy_a.lock() {
                        *b = Some(peer.clone());
                    }
                    if tx.send((conn, peer)).is_err() {
                        return;
                    }
                }
            }
        });
        let mut served = 0;
        while runs.is_none_or(|n| served < n) {
            if self.stopped() {
                break;
            }
            match rx.recv_timeout(Duration::from_millis(100)) {
                Ok((conn, _peer)) => {
                    serve(conn);
                    served += 1;
                    if let Ok(mut b) = busy.lock() {
                        *b = None;
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err("the server's listener stopped".into())
                }
            }
        }
        Ok(())
    }

    fn stopped(&self) -> bool {
        self.options
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// The options.
    pub fn options(&self) -> &ServerOptions {
        &self.options
    }
}

impl Drop for Server {
    /// Removes a Unix socket's file (the accepting thread may outlive the server).
    fn drop(&mut self) {
        if let Some(p) = self.listener.socket_path() {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// Reads the refused client's opening message (so that it reads the refusal rather than a
/// reset), tells it why, and waits for it to close.
fn refuse(conn: Connection, timeout: Duration, why: &str) {
    let Ok(mut io) = FrameIo::new(conn, Some(timeout)) else {
        return;
    };
    let _ = io.recv();
    let _ = io.send(MessageType::Refuse, |w| {
        w.str(why);
    });
    let _ = io.recv();
}

/// Runs one coupled run over `conn`: the handshake (refusing another protocol version, a wrong
/// token, another layout, another step or a structure `build` cannot make), then the step loop
/// until the client finishes, fails or goes away, or the stop flag is set. The structure's files
/// are closed in every case; the returned run says how it went.
///
/// `build` makes the structure side for the client's `Hello` (its stop time sets the end of the
/// structure's files); an error refuses the client with that message. `model` and `results`
/// (the server's model and results folder) are told to the client.
pub fn serve_connection(
    conn: Connection,
    options: &ServerOptions,
    model: &str,
    results: &str,
    build: impl FnOnce(&Hello) -> Result<StructureSide, String>,
) -> ServedRun {
    let peer = conn.peer();
    let mut run = ServedRun {
        peer: peer.clone(),
        hello: None,
        side: None,
        status: RunStatus::Failed,
        error: None,
        end_time_s: 0.0,
        steps: 0,
        counters: LinkCounters::default(),
    };
    let mut io = match FrameIo::new(conn, Some(options.timeout)) {
        Ok(io) => io,
        Err(e) => {
            run.error = Some(format!("cannot set up the connection to {peer}: {e}"));
            return run;
        }
    };
    if let Err(e) = handshake(&mut io, options, model, build, &mut run) {
        run.error = Some(e);
        run.counters = io.counters;
        return run;
    }
    let result = step_loop(&mut io, options, &mut run);
    let side = run.side.as_mut().expect("built in the handshake");
    let closed = side.finalize();
    match result {
        Ok(Some(status)) => {
            run.status = status;
            let report = side.report();
            let _ = io.send(MessageType::Report, |w| write_report(w, &report, results));
            if let Err(e) = closed {
                run.error = Some(format!("cannot close the structure's files: {e}"));
            }
        }
        Ok(None) => {}
        Err(Ended::Told(e)) => {
            run.status = RunStatus::Failed;
            run.error = Some(e);
        }
        Err(Ended::Link(e)) => {
            // Best effort: a client that can still read learns why.
            let t = run.end_time_s;
            let _ = io.send(MessageType::Fail, |w| {
                w.f64(t).str(&e);
            });
            run.status = RunStatus::Failed;
            run.error = Some(e);
        }
    }
    run.counters = io.counters;
    io.connection().shutdown();
    run
}

fn handshake(
    io: &mut FrameIo,
    options: &ServerOptions,
    model: &str,
    build: impl FnOnce(&Hello) -> Result<StructureSide, String>,
    run: &mut ServedRun,
) -> Result<(), String> {
    let peer = run.peer.clone();
    let says = |e: LinkError| format!("the client {peer} {e} during the handshake");
    let hello = match io.recv().map_err(says)? {
        (MessageType::Hello, body) => Hello::read(body).map_err(says)?,
        (t, _) => {
            return Err(says(LinkError::Garbage(format!(
                "a {t:?} message where the Hello belongs"
            ))))
        }
    };
    let mut refuse = |why: String| {
        let _ = io.send(MessageType::Refuse, |w| {
            w.str(&why);
        });
        Err(format!("refused the client {peer}: {why}"))
    };
    if hello.version != PROTOCOL_VERSION {
        return refuse(format!(
            "the client speaks protocol version {}, this server {PROTOCOL_VERSION}",
            hello.version
        ));
    }
    if let Some(token) = options.token.as_deref().filter(|t| !t.is_empty()) {
        if !same_token(token.as_bytes(), hello.token.as_bytes()) {
            return refuse("the token does not match the server's".into());
        }
    }
    let side = match build(&hello) {
        Ok(side) => side,
        Err(e) => return refuse(e),
    };
    let mut checks = Vec::new();
    if let Some(d) = layout_difference(&hello.layout, &wire_layout(&side.layout())) {
        checks.push(format!("the coupling layouts differ: {d}"));
    }
    if hello.dt_network_s.to_bits() != side.dt_network_s().to_bits() {
        checks.push(format!(
            "the network step is {:e} s at the client, {:e} s in the server's model",
            hello.dt_network_s,
            side.dt_network_s()
        ));
    }
    let t0 = side.structure().time_s();
    if hello.start_time_s.to_bits() != t0.to_bits() {
        checks.push(format!(
            "the client starts at t = {:e} s, the server's structure at {t0:e} s (a remote run does not restart)",
            hello.start_time_s
        ));
    }
    if let Some(why) = checks.into_iter().next() {
        return refuse(why);
    }
    let welcome = Welcome {
        version: PROTOCOL_VERSION,
        substeps: side.substeps(),
        structure_step_s: side.structure().time_step_s(),
        structure_stable_step_s: side.structure().stable_time_step_s(),
        model: model.to_string(),
    };
    io.send(MessageType::Welcome, |w| welcome.write(w))
        .map_err(says)?;
    run.end_time_s = hello.start_time_s;
    run.hello = Some(hello);
    run.side = Some(side);
    Ok(())
}

/// Compares tokens in time that does not depend on where they differ.
fn same_token(a: &[u8], b: &[u8]) -> bool {
    let mut diff = (a.len() ^ b.len()) as u8 | (a.len() != b.len()) as u8;
    for (x, y) in a.iter().zip(b) {
        diff |= x ^ y;
    }
    diff == 0
}

/// Why a step loop ended early.
enum Ended {
    /// The link failed (the client may not know).
    Link(String),
    /// The structure failed, and the client was told.
    Told(String),
}

/// The exchanges until `Finish` (`Some(status)`), a `Fail` from the client or the stop flag
/// (`None`, with `run.error` set), a broken link or a failed structure (`Err`).
fn step_loop(
    io: &mut FrameIo,
    options: &ServerOptions,
    run: &mut ServedRun,
) -> Result<Option<RunStatus>, Ended> {
    let side = run.side.as_mut().expect("built in the handshake");
    let layout = side.layout();
    let (n_in, n_out) = (layout.to_structure(), layout.to_network());
    let batch = run.hello.as_ref().map_or(1, |h| h.batch_steps as u64);
    // Sized for the largest message once (the Hello's batch is checked against its lag, which
    // the model bounds): no allocation in the loop.
    let mut incoming = Vec::with_capacity(batch as usize * (1 + n_in));
    let mut answers = Vec::with_capacity(batch as usize * n_out);
    let peer = run.peer.clone();
    loop {
        let t = run.end_time_s;
        let says = |e: LinkError| Ended::Link(format!("the client {peer} {e} (at t = {t:.6e} s)"));
        if options
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            let why = "the structure server was stopped (interrupted)";
            let _ = io.send(MessageType::Fail, |w| {
                w.f64(t).str(why);
            });
            run.status = RunStatus::Interrupted;
            run.error = Some(format!("{why} at t = {t:.6e} s"));
            return Ok(None);
        }
        let (kind, body) = io.recv().map_err(says)?;
        match kind {
            MessageType::Steps => {
                // The steps' times and numbers, copied out of the frame (its buffer is also the
                // one the answer is written through).
                let mut r = BodyReader::new(body, "Steps");
                let due = run.steps;
                let parsed = (|| {
                    let index = r.u64()?;
                    let count = r.u32()? as u64;
                    if index != due || count == 0 || count > batch {
                        return Err(LinkError::Garbage(format!(
                            "a Steps message for {count} step(s) from step {index}, where step {due} and at most {batch} steps were due"
                        )));
                    }
                    incoming.resize(count as usize * (1 + n_in), 0.0);
                    r.f64s(&mut incoming)?;
                    r.end()?;
                    Ok(count)
                })();
                let count = parsed.map_err(says)?;
                answers.resize(count as usize * n_out, 0.0);
                for j in 0..count as usize {
                    let step_in = &incoming[j * (1 + n_in)..(j + 1) * (1 + n_in)];
                    let answer = &mut answers[j * n_out..(j + 1) * n_out];
                    let time = step_in[0];
                    if let Err(e) = side.exchange(time, &step_in[1..], answer) {
                        let _ = io.send(MessageType::Fail, |w| {
                            w.f64(time).str(&e);
                        });
                        run.end_time_s = time;
                        return Err(Ended::Told(e));
                    }
                    run.steps += 1;
                    run.end_time_s = time;
                }
                io.send(MessageType::Results, |w| {
                    w.u64(due).u32(count as u32).f64s(&answers);
                })
                .map_err(says)?;
            }
            MessageType::Finish => {
                let mut r = BodyReader::new(body, "Finish");
                let time = r.f64().map_err(says)?;
                let status = r.u8().map_err(says)?;
                let status = RunStatus::from_u8(status).ok_or_else(|| {
                    says(LinkError::Garbage(format!("a Finish with status {status}")))
                })?;
                run.end_time_s = time;
                if status != RunStatus::Completed {
                    run.error = Some(format!(
                        "the client's run ended {} at t = {time:.6e} s",
                        status.as_str()
                    ));
                }
                return Ok(Some(status));
            }
            MessageType::Fail => {
                let mut r = BodyReader::new(body, "Fail");
                let time = r.f64().unwrap_or(t);
                let why = r.str().unwrap_or_default();
                run.error = Some(format!(
                    "the client {peer} failed at t = {time:.6e} s: {why}"
                ));
                return Ok(None);
            }
            other => {
                return Err(says(LinkError::Garbage(format!(
                    "a {other:?} message in the step loop"
                ))))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_compare_whole() {
        assert!(same_token(b"abc", b"abc"));
        assert!(!same_token(b"abc", b"abd"));
        assert!(!same_token(b"abc", b"ab"));
        assert!(!same_token(b"", b"a"));
    }

    #[test]
    fn beyond_loopback_a_token_is_required() {
        let any = Address::parse("tcp://0.0.0.0:0").unwrap();
        let e = Server::bind(&any, ServerOptions::default()).err().unwrap();
        assert!(e.contains("needs a shared token"), "{e}");
        let with_token = ServerOptions {
            token: Some("t0k3n".into()),
            ..ServerOptions::default()
        };
        assert!(Server::bind(&any, with_token).is_ok());
        let local = Address::parse("tcp://127.0.0.1:0").unwrap();
        assert!(Server::bind(&local, ServerOptions::default()).is_ok());
    }
}
