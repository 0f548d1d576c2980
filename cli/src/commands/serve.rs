//! `percussim serve`: the structure of a coupled model as a server, for a `percussim run
//! --remote-structure` in another process or on another machine (book: remote.md).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use miette::miette;
use percussim_core::cosim::remote::{
    serve_connection, Address, ClientOptions, Hello, RunStatus, ServedRun, Server, ServerOptions,
};
use percussim_core::cosim::StructureSide;
use percussim_core::model::Model;
use percussim_core::registry::Registry;
use percussim_core::results::write_json;
use serde_json::json;

use crate::diagnostics::model_report;

/// The address a server listens on unless told otherwise: loopback only.
pub const DEFAULT_LISTEN: &str = "tcp://127.0.0.1:7870";
/// The environment variable that holds the shared token.
pub const TOKEN_VARIABLE: &str = "PERCUSSIM_TOKEN";

/// The link options both ends take from the command line.
pub struct LinkArgs {
    /// Seconds any one read or write may wait.
    pub timeout_s: f64,
    /// A file holding the shared token (else `PERCUSSIM_TOKEN`).
    pub token_file: Option<PathBuf>,
}

impl LinkArgs {
    /// The timeout, checked: more than 0 and at most an hour.
    pub fn timeout(&self) -> miette::Result<Duration> {
        if !(self.timeout_s > 0.0 && self.timeout_s <= 3600.0) {
            return Err(miette!(
                "--timeout {} s: expected a time above 0 and at most 3600 s",
                self.timeout_s
            ));
        }
        Ok(Duration::from_secs_f64(self.timeout_s))
    }

    /// The token: the first line of --token-file, else `PERCUSSIM_TOKEN`, else none.
    pub fn token(&self) -> miette::Result<Option<String>> {
        if let Some(f) = &self.token_file {
            let text = std::fs::read_to_string(f)
                .map_err(|e| miette!("cannot read the token file {}: {e}", f.display()))?;
            let token = text.lines().next().unwrap_or("").trim().to_string();
            if token.is_empty() {
                return Err(miette!("the token file {} is empty", f.display()));
            }
            return Ok(Some(token));
        }
        Ok(std::env::var(TOKEN_VARIABLE)
            .ok()
            .map(|t| t.trim().to_string())
            .filter(|t| !t.is_empty()))
    }

    /// The client's options (the stop flag is Ctrl-C's).
    pub fn client(&self) -> miette::Result<ClientOptions> {
        Ok(ClientOptions {
            timeout: self.timeout()?,
            token: self.token()?,
            stop: Some(crate::interrupt::flag()),
        })
    }
}

/// Reads an address argument.
pub fn address(text: &str) -> miette::Result<Address> {
    Address::parse(text).map_err(|e| miette!("{e}"))
}

/// Arguments of `percussim serve`.
pub struct ServeArgs {
    pub model: PathBuf,
    pub set: Vec<String>,
    pub listen: String,
    pub out: Option<PathBuf>,
    pub once: bool,
    pub quiet: bool,
    pub link: LinkArgs,
}

/// Serves the model's structure until stopped (or for one run with --once).
pub fn serve(args: ServeArgs) -> miette::Result<()> {
    let mut model = super::load_model(Some(&args.model))?;
    for s in &args.set {
        model.set_parameter(s).map_err(model_report)?;
    }
    let model_name = args.model.display().to_string();
    if model.file.coupling.is_empty() || model.file.structure.is_none() {
        return Err(miette!(
            help = "a model to serve has a [structure] and [[coupling]] tables (e.g. models/ref200-rigid.toml)",
            "{model_name} has no coupled structure to serve"
        ));
    }
    let registry = crate::plugins::registry(Some(&model))?;
    // A model that does not build is refused now, not when the first client comes.
    model.build(&registry).map_err(model_report)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args.model.file_stem().unwrap_or_default().to_string_lossy();
        PathBuf::from("results").join(format!("{stem}-server"))
    });
    let options = ServerOptions {
        token: args.link.token()?,
        timeout: args.link.timeout()?,
        stop: Some(crate::interrupt::flag()),
    };
    let server = Server::bind(&address(&args.listen)?, options).map_err(|e| miette!("{e}"))?;
    // The first line says where the server is (a port 0 becomes the one the system chose).
    println!(
        "percussim serve: {model_name} listening on {}",
        server.address()
    );
    let _ = std::io::stdout().flush();
    let mut failure = None;
    server
        .run(args.once.then_some(1), |conn| {
            let served = serve_one(conn, &server, &model, &model_name, &registry, &out);
            match served {
                Ok(run) => {
                    if !args.quiet || run.error.is_some() {
                        report_run(&run, &out);
                    }
                    if args.once && run.status != RunStatus::Completed {
                        failure = run.error.clone();
                    }
                }
                Err(e) => {
                    eprintln!("{e:?}");
                    failure = Some(e.to_string());
                }
            }
        })
        .map_err(|e| miette!("{e}"))?;
    match failure {
        Some(e) => Err(miette!("the coupled run failed: {e}")),
        None => Ok(()),
    }
}

fn serve_one(
    conn: percussim_core::cosim::remote::Connection,
    server: &Server,
    model: &Model,
    model_name: &str,
    registry: &Registry,
    out: &Path,
) -> miette::Result<ServedRun> {
    let lock = crate::outdir::lock(out)?;
    crate::outdir::clean(out, &lock);
    let results = out.display().to_string();
    let run = serve_connection(conn, server.options(), model_name, &results, |hello| {
        build_side(model, registry, hello, out)
    });
    write_summary(&run, model_name, out)?;
    Ok(run)
}

/// The structure side for a client: the model built afresh, its files ending at the client's
/// stop time.
fn build_side(
    model: &Model,
    registry: &Registry,
    hello: &Hello,
    out: &Path,
) -> Result<StructureSide, String> {
    let mut built = model.build(registry).map_err(|e| e.to_string())?;
    let plan = built.coupling.take().ok_or("the model has no couplings")?;
    let structure = built.structure.take().ok_or("the model has no structure")?;
    let mut settings = model
        .file
        .structure
        .as_ref()
        .map(|s| s.get_ref().run_settings())
        .ok_or("the model has no structure")?;
    if !(hello.stop_time_s.is_finite() && hello.stop_time_s >= 0.0) {
        return Err(format!("the client's stop time {} s", hello.stop_time_s));
    }
    settings.end_time_s = hello.stop_time_s;
    StructureSide::new(
        structure,
        plan,
        built.simulation.network.dt,
        model.structure_time_step_s(),
        Some((&settings, out)),
    )
}

/// `summary.json` of a served run: how it ended, the client, the coupling and the structure.
fn write_summary(run: &ServedRun, model_name: &str, out: &Path) -> miette::Result<()> {
    let mut summary = json!({
        "model": model_name,
        "role": "structure server",
        "status": run.status.as_str(),
        "error": run.error,
        "client": run.peer,
        "client_model": run.hello.as_ref().map(|h| h.model.clone()),
        "end_time_s": run.end_time_s,
        "network_steps": run.steps,
        "link": super::cosim::counters_json(&run.counters, run.steps),
    });
    if let (Some(obj), Some(side)) = (summary.as_object_mut(), &run.side) {
        obj.extend(super::cosim::summary_entries(&side.report()));
    }
    std::fs::create_dir_all(out).map_err(|e| miette!("cannot create {}: {e}", out.display()))?;
    write_json(&out.join("summary.json"), &summary).map_err(|e| miette!("cannot write {e}"))
}

fn report_run(run: &ServedRun, out: &Path) {
    let what = match (&run.error, run.status) {
        (None, _) => "completed".to_string(),
        (Some(e), s) => format!("{}: {e}", s.as_str()),
    };
    eprintln!(
        "run for {}: {} network steps to t = {:.6e} s, {what}; results in {}",
        run.peer,
        run.steps,
        run.end_time_s,
        out.display()
    );
}
