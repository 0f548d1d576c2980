//! Out-of-process coupling (issue 14): `percussim serve` and `percussim run --remote-structure`,
//! through the built binary. A remote run must give the in-process run's numbers bit for bit, and
//! every fault — a peer killed, silent, sending garbage or a truncated message, another protocol
//! version or layout, a second client, a bind beyond loopback without a token — must end the run
//! on both sides with one message and the results so far. No test waits more than 10 s for any
//! one thing.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::thread;
use std::time::{Duration, Instant};

fn percussim() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percussim"));
    cmd.env_remove("PERCUSSIM_PLUGIN_PATH")
        .env_remove("PERCUSSIM_TOKEN");
    cmd
}

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percussim-remote-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn summary(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Waits at most `limit` for `child` to end; kills it (and fails) otherwise.
fn wait(mut child: Child, limit: Duration, what: &str) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!(
                "{what} did not end within {limit:?}: {}{}",
                text(&o.stdout),
                text(&o.stderr)
            );
        }
        thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

const LIMIT: Duration = Duration::from_secs(10);

/// A `percussim serve` child, killed when dropped.
struct Served {
    child: Option<Child>,
    address: String,
    out: PathBuf,
}

impl Served {
    /// Serves `model` once at `listen` into `dir/server`, with `extra` options and environment.
    fn start(model: &Path, listen: &str, dir: &Path, extra: &[&str], env: &[(&str, &str)]) -> Self {
        let out = dir.join("server");
        let mut cmd = percussim();
        cmd.arg("serve")
            .arg(model)
            .args(["--listen", listen, "--once", "--quiet"])
            .arg("--out")
            .arg(&out)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        for (k, v) in env {
            cmd.env(k, v);
        }
        let mut child = cmd.spawn().unwrap();
        // The first line names the address (a port 0 becomes the one the system chose).
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let address = match line.trim().rsplit_once("listening on ") {
            Some((_, a)) => a.to_string(),
            None => {
                let o = wait(child, LIMIT, "a server that did not start");
                panic!("the server did not start: {line}{}", text(&o.stderr));
            }
        };
        Served {
            child: Some(child),
            address,
            out,
        }
    }

    fn pid(&self) -> u32 {
        self.child.as_ref().unwrap().id()
    }

    fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .arg(format!("-{sig}"))
            .arg(self.pid().to_string())
            .status()
            .unwrap();
        assert!(ok.success());
    }

    fn finish(mut self) -> Output {
        wait(self.child.take().unwrap(), LIMIT, "the server")
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `percussim run MODEL --remote-structure ADDR` into `out`, as a child.
fn client(model: &Path, address: &str, out: &Path, extra: &[&str]) -> Child {
    percussim()
        .arg("run")
        .arg(model)
        .args(["--remote-structure", address, "--no-plots", "--quiet"])
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn run_in_process(model: &Path, out: &Path, extra: &[&str]) {
    let o = percussim()
        .arg("run")
        .arg(model)
        .args(["--no-plots", "--quiet"])
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
}

fn assert_same_file(a: &Path, b: &Path) {
    let (x, y) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(
        x == y,
        "{} and {} differ ({} and {} bytes)",
        a.display(),
        b.display(),
        x.len(),
        y.len()
    );
}

/// A remote run of `name` over `listen` against the in-process one: the network's time series,
/// the structure's history and energy files and every coupling's energy audit, bit for bit.
fn assert_bit_for_bit(name: &str, listen: &str, stop: &str, dir: &Path) {
    assert_bit_for_bit_with_lag(name, listen, stop, 0, dir)
}

/// As [`assert_bit_for_bit`], both runs with `[cosim] exchange_lag_steps = lag`.
fn assert_bit_for_bit_with_lag(name: &str, listen: &str, stop: &str, lag: u64, dir: &Path) {
    let m = model(name);
    let set = format!("cosim.exchange_lag_steps={lag}");
    let extra = ["--stop-time", stop, "--set", &set];
    run_in_process(&m, &dir.join("in-process"), &extra);
    let server = Served::start(&m, listen, dir, &[], &[]);
    let c = client(&m, &server.address, &dir.join("client"), &extra);
    let o = wait(c, LIMIT, "the client");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = server.finish();
    assert!(s.status.success(), "{}", text(&s.stderr));
    let (here, client_out, server_out) = (
        dir.join("in-process"),
        dir.join("client"),
        dir.join("server"),
    );
    assert_same_file(
        &here.join("timeseries.csv"),
        &client_out.join("timeseries.csv"),
    );
    for f in ["history.csv", "energy.csv"] {
        assert_same_file(
            &here.join("structure").join(f),
            &server_out.join("structure").join(f),
        );
    }
    let (a, b, srv) = (
        summary(&here.join("summary.json")),
        summary(&client_out.join("summary.json")),
        summary(&server_out.join("summary.json")),
    );
    assert_eq!(a["coupling"], b["coupling"], "the energy audits differ");
    assert_eq!(a["coupling"], srv["coupling"]);
    assert_eq!(b["status"], "completed");
    assert_eq!(srv["status"], "completed");
    let steps = b["steps"].as_u64().unwrap();
    assert_eq!(b["remote"]["network_steps"].as_u64(), Some(steps));
    // Lock-step: a Steps message per network step; pipelined: one per ⌈lag/2⌉ steps (the last
    // one may hold fewer); and the handshake and end.
    let per_message = lag.div_ceil(2).max(1);
    assert_eq!(b["remote"]["steps_per_message"].as_u64(), Some(per_message));
    assert_eq!(
        b["remote"]["mode"],
        if lag == 0 { "lock-step" } else { "pipelined" }
    );
    assert_eq!(
        b["remote"]["link"]["messages_sent"].as_u64(),
        Some(steps.div_ceil(per_message) + 2)
    );
    assert_eq!(srv["network_steps"].as_u64(), Some(steps));
}

#[test]
fn pipelined_runs_are_the_in_process_runs_with_the_same_lag_bit_for_bit() {
    let dir = temp_dir("pipelined");
    // 16 steps: 8 per message; 5 steps: 3 per message, which do not divide the run's steps.
    assert_bit_for_bit_with_lag(
        "ref200-rigid.toml",
        "tcp://127.0.0.1:0",
        "5e-3",
        16,
        &dir.join("rigid-tcp"),
    );
    assert_bit_for_bit_with_lag(
        "ref200-elastic.toml",
        &format!("unix:{}", dir.join("elastic.sock").display()),
        "5e-5",
        5,
        &dir.join("elastic-unix"),
    );
}

#[test]
fn lock_step_runs_are_the_in_process_runs_bit_for_bit_over_tcp_and_a_unix_socket() {
    let dir = temp_dir("bit-for-bit");
    assert_bit_for_bit(
        "ref200-rigid.toml",
        "tcp://127.0.0.1:0",
        "5e-3",
        &dir.join("rigid-tcp"),
    );
    let sock = dir.join("rigid.sock");
    assert_bit_for_bit(
        "ref200-rigid.toml",
        &format!("unix:{}", sock.display()),
        "5e-3",
        &dir.join("rigid-unix"),
    );
    assert!(!sock.exists(), "the server removes its socket file");
    assert_bit_for_bit(
        "ref200-elastic.toml",
        "tcp://127.0.0.1:0",
        "5e-5",
        &dir.join("elastic-tcp"),
    );
    assert_bit_for_bit(
        "ref200-elastic.toml",
        &format!("unix:{}", dir.join("elastic.sock").display()),
        "5e-5",
        &dir.join("elastic-unix"),
    );
}

/// A run long enough to be cut: oil_column for 100 s (10⁸ steps).
const LONG: [&str; 2] = ["--stop-time", "100"];

/// Waits until `path` has grown (the run is exchanging steps).
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < LIMIT, "{} never appeared", path.display());
        thread::sleep(Duration::from_millis(10));
    }
    thread::sleep(Duration::from_millis(300));
}

/// The stderr of a process that ended with exit code 1 (a failed run or a refusal).
fn failed_stderr(o: &Output) -> String {
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    e
}

/// The client's run failed with one message naming the server and the time, and kept its
/// results: a time series with rows and `"status": "failed"`.
fn assert_client_failed(o: &Output, out: &Path, address: &str, what: &str) {
    let err = failed_stderr(o);
    assert!(err.contains(what), "expected `{what}`: {err}");
    assert!(err.contains(address), "the server is named: {err}");
    assert!(err.contains("at t = "), "the time is named: {err}");
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().unwrap().contains(what));
    let rows = std::fs::read_to_string(out.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 10, "the rows so far are kept: {rows}");
}

/// The server's run failed and kept its results: the structure's files and a summary that
/// says `failed` with `what`.
fn assert_server_failed(server: Served, what: &str) {
    let out = server.out.clone();
    let o = server.finish();
    let err = failed_stderr(&o);
    assert!(err.contains(what), "expected `{what}`: {err}");
    let s = summary(&out.join("summary.json"));
    assert_eq!(s["status"], "failed", "{s}");
    assert!(s["error"].as_str().unwrap().contains(what), "{s}");
    assert!(s["error"].as_str().unwrap().contains("at t = "), "{s}");
    assert!(out.join("structure/history.csv").exists());
    assert!(s["network_steps"].as_u64().unwrap() > 0);
}

#[test]
fn a_killed_server_ends_the_client_run_with_its_results() {
    let dir = temp_dir("server-killed");
    let m = model("oil_column.toml");
    let server = Served::start(&m, "tcp://127.0.0.1:0", &dir, &[], &[]);
    let out = dir.join("client");
    let c = client(&m, &server.address, &out, &LONG);
    wait_for(&out);
    server.signal("KILL");
    let o = wait(c, LIMIT, "the client of a killed server");
    assert_client_failed(&o, &out, &server.address, "closed the connection");
}

#[test]
fn a_killed_client_ends_the_server_run_with_its_results() {
    let dir = temp_dir("client-killed");
    let m = model("oil_column.toml");
    let server = Served::start(&m, "tcp://127.0.0.1:0", &dir, &[], &[]);
    let out = dir.join("client");
    let mut c = client(&m, &server.address, &out, &LONG);
    wait_for(&out);
    c.kill().unwrap();
    c.wait().unwrap();
    assert_server_failed(server, "closed the connection");
}

#[test]
fn a_silent_server_or_client_times_out_on_the_other_side() {
    let dir = temp_dir("silent");
    let m = model("oil_column.toml");
    // The server stops answering (SIGSTOP): the client gives up after its 1 s timeout.
    let server = Served::start(&m, "tcp://127.0.0.1:0", &dir.join("a"), &[], &[]);
    let out = dir.join("a/client");
    let started = Instant::now();
    let c = client(
        &m,
        &server.address,
        &out,
        &["--stop-time", "100", "--timeout", "1"],
    );
    wait_for(&out);
    server.signal("STOP");
    let o = wait(c, LIMIT, "the client of a silent server");
    assert_client_failed(
        &o,
        &out,
        &server.address,
        "sent nothing for 1.0 s (timeout)",
    );
    assert!(started.elapsed() < Duration::from_secs(8));
    server.signal("KILL");
    // The client stops sending (SIGSTOP): the server gives up after its 1 s timeout.
    let server = Served::start(
        &m,
        "tcp://127.0.0.1:0",
        &dir.join("b"),
        &["--timeout", "1"],
        &[],
    );
    let out = dir.join("b/client");
    let c = client(&m, &server.address, &out, &LONG);
    wait_for(&out);
    let stop = Command::new("kill")
        .arg("-STOP")
        .arg(c.id().to_string())
        .status();
    assert!(stop.unwrap().success());
    assert_server_failed(server, "sent nothing for 1.0 s (timeout)");
    let _ = Command::new("kill")
        .arg("-KILL")
        .arg(c.id().to_string())
        .status();
    let _ = wait(c, LIMIT, "a stopped client");
}

/// What a [`Proxy`] does to the frames it passes on, after `after` whole frames.
#[derive(Clone, Copy)]
enum Fault {
    /// Sends bytes that are no frame instead of the next frame.
    Garbage,
    /// Sends the next frame's header and half its body, then closes both connections.
    Truncate,
    /// Sets the protocol version of the next frame (the Hello) to 99.
    Version,
}

/// A man in the middle between a client and a server on TCP loopback, passing every frame on
/// until it applies `fault` to frame number `after` of one direction (`to_server` or not).
struct Proxy {
    address: String,
}

impl Proxy {
    fn start(server: &str, fault: Fault, to_server: bool, after: usize) -> Proxy {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let address = format!("tcp://{}", listener.local_addr().unwrap());
        let target = server.trim_start_matches("tcp://").to_string();
        thread::spawn(move || {
            let (c, _) = listener.accept().unwrap();
            let s = TcpStream::connect(&target).unwrap();
            // Every frame leaves at once, as the two ends send them (no Nagle delay).
            c.set_nodelay(true).unwrap();
            s.set_nodelay(true).unwrap();
            let (c2, s2) = (c.try_clone().unwrap(), s.try_clone().unwrap());
            let (up, down) = if to_server {
                (Some(fault), None)
            } else {
                (None, Some(fault))
            };
            thread::spawn(move || pump(c2, s2, up, after));
            pump(s, c, down, after);
        });
        Proxy { address }
    }
}

/// Passes frames from `from` to `to`; applies `fault` to frame `after`.
fn pump(mut from: TcpStream, mut to: TcpStream, fault: Option<Fault>, after: usize) {
    for n in 0.. {
        let mut header = [0u8; 8];
        if from.read_exact(&mut header).is_err() {
            break;
        }
        let len = u32::from_le_bytes(header[..4].try_into().unwrap()) as usize;
        let mut body = vec![0u8; len];
        if from.read_exact(&mut body).is_err() {
            break;
        }
        let ok = match (fault, n == after) {
            (Some(Fault::Garbage), true) => to.write_all(b"\xde\xad\xbe\xef this is not a frame"),
            (Some(Fault::Truncate), true) => {
                let _ = to.write_all(&header);
                let _ = to.write_all(&body[..len / 2]);
                let _ = to.shutdown(std::net::Shutdown::Both);
                let _ = from.shutdown(std::net::Shutdown::Both);
                break;
            }
            (Some(Fault::Version), true) => {
                body[4..6].copy_from_slice(&99u16.to_le_bytes());
                to.write_all(&[&header[..], &body].concat())
            }
            _ => to.write_all(&[&header[..], &body].concat()),
        };
        if ok.is_err() {
            break;
        }
    }
    let _ = to.shutdown(std::net::Shutdown::Write);
}

#[test]
fn garbage_and_truncated_messages_end_both_runs_naming_them() {
    let m = model("oil_column.toml");
    // Frame 0 is the handshake, then one per step: fault the 2000th step's message.
    for (fault, to_server, what) in [
        (Fault::Garbage, false, "sent garbage"),
        (Fault::Truncate, false, "sent a truncated message"),
        (Fault::Garbage, true, "sent garbage"),
        (Fault::Truncate, true, "sent a truncated message"),
    ] {
        let dir = temp_dir(&format!("fault-{what}-{to_server}").replace(' ', "-"));
        let server = Served::start(&m, "tcp://127.0.0.1:0", &dir, &[], &[]);
        let proxy = Proxy::start(&server.address, fault, to_server, 2000);
        let out = dir.join("client");
        let o = wait(client(&m, &proxy.address, &out, &LONG), LIMIT, "the client");
        let server_is_told = matches!(fault, Fault::Garbage) && to_server;
        if to_server {
            // The server saw the fault; the client learns that its server failed or went away.
            let e = failed_stderr(&o);
            assert_eq!(summary(&out.join("summary.json"))["status"], "failed");
            assert_server_failed(server, what);
            if server_is_told {
                assert!(e.contains(what), "the server says why: {e}");
            }
        } else {
            assert_client_failed(&o, &out, &proxy.address, what);
            // The server's run ends too: its client closed the connection.
            assert_server_failed(server, "closed the connection");
        }
    }
}

#[test]
fn another_protocol_version_or_coupling_layout_is_refused_by_name() {
    let m = model("oil_column.toml");
    let dir = temp_dir("refused");
    // Another version: the server refuses, the client says so.
    let server = Served::start(&m, "tcp://127.0.0.1:0", &dir.join("version"), &[], &[]);
    let proxy = Proxy::start(&server.address, Fault::Version, true, 0);
    let o = wait(
        client(&m, &proxy.address, &dir.join("v"), &[]),
        LIMIT,
        "the client",
    );
    let e = failed_stderr(&o);
    assert!(
        e.contains("refused the run: the client speaks protocol version 99, this server 1"),
        "{e}"
    );
    let s = server.finish();
    assert!(text(&s.stderr).contains("protocol version 99"));
    // Another layout: a client whose model couples a signal more.
    let other = dir.join("other.toml");
    let source = std::fs::read_to_string(&m).unwrap();
    let extra = "\n[[component]]\nname = \"v_piston\"\ntype = \"cosim.structure_signal\"\n";
    let coupling = "\n[[coupling]]\nkind = \"signal\"\ncomponent = \"v_piston\"\nquantity = \"velocity\"\npart = \"piston\"\naxis = [0.0, 0.0, 1.0]\n";
    let changed = source
        .replacen("\n[network]", &format!("{extra}\n[network]"), 1)
        .replacen("\n[structure]", &format!("{coupling}\n[structure]"), 1);
    std::fs::write(&other, changed).unwrap();
    let server = Served::start(&m, "tcp://127.0.0.1:0", &dir.join("layout"), &[], &[]);
    let o = wait(
        client(&other, &server.address, &dir.join("l"), &[]),
        LIMIT,
        "the client",
    );
    let e = failed_stderr(&o);
    assert!(e.contains("the coupling layouts differ"), "{e}");
    assert!(
        e.contains("signal coupling `v_piston`: value"),
        "the quantity is named: {e}"
    );
    drop(server);
}

#[test]
fn a_second_client_is_refused_while_a_run_is_served() {
    let m = model("oil_column.toml");
    let dir = temp_dir("second");
    let server = Served::start(&m, "tcp://127.0.0.1:0", &dir, &[], &[]);
    let first_out = dir.join("first");
    let mut first = client(&m, &server.address, &first_out, &LONG);
    wait_for(&first_out);
    let o = wait(
        client(&m, &server.address, &dir.join("second"), &[]),
        LIMIT,
        "the second client",
    );
    let e = failed_stderr(&o);
    assert!(
        e.contains("refused the run: the server is serving a coupled run for tcp://127.0.0.1:"),
        "{e}"
    );
    assert!(first.try_wait().unwrap().is_none(), "the first run goes on");
    first.kill().unwrap();
    first.wait().unwrap();
}

#[test]
fn beyond_loopback_the_server_needs_a_token_and_checks_it() {
    let m = model("oil_column.toml");
    let dir = temp_dir("token");
    // No token: the server does not start.
    let o = percussim()
        .arg("serve")
        .arg(&m)
        .args(["--listen", "tcp://0.0.0.0:0", "--once"])
        .output()
        .unwrap();
    let e = failed_stderr(&o);
    assert!(
        e.contains("needs a shared token (PERCUSSIM_TOKEN or --token-file FILE)"),
        "{e}"
    );
    // With one (from the environment), a client without it or with another is refused, one
    // with it (from a file) runs.
    let server = Served::start(
        &m,
        "tcp://0.0.0.0:0",
        &dir,
        &[],
        &[("PERCUSSIM_TOKEN", "s3cret")],
    );
    let port = server.address.rsplit(':').next().unwrap().to_string();
    let address = format!("tcp://127.0.0.1:{port}");
    let o = wait(
        client(&m, &address, &dir.join("none"), &[]),
        LIMIT,
        "a client without a token",
    );
    assert!(
        text(&o.stderr).contains("refused the run: the token does not match"),
        "{}",
        text(&o.stderr)
    );
    // The refused client ended the served run (--once): start again for the good client.
    drop(server);
    let server = Served::start(
        &m,
        "tcp://0.0.0.0:0",
        &dir,
        &[],
        &[("PERCUSSIM_TOKEN", "s3cret")],
    );
    let port = server.address.rsplit(':').next().unwrap().to_string();
    let address = format!("tcp://127.0.0.1:{port}");
    let token = dir.join("token");
    std::fs::write(&token, "s3cret\n").unwrap();
    let token_arg = token.display().to_string();
    let o = wait(
        client(
            &m,
            &address,
            &dir.join("good"),
            &["--token-file", &token_arg, "--stop-time", "1e-3"],
        ),
        LIMIT,
        "a client with the token",
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(server.finish().status.success());
}
