//! `percussim`: the command-line program, thin over the library.

mod commands;
mod diagnostics;
mod interrupt;
mod outdir;
mod plots;
mod plugins;
mod scaffold;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};

/// Co-simulation of hydraulic percussion units: TLM fluid networks and explicit FE structures.
#[derive(Parser)]
#[command(name = "percussim", version, about, long_about = None, disable_version_flag = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Print the version; with --verbose also the plugin interface, its layout hash and the SDK
    /// source this program was built from (what `percussim plugin new` depends on).
    #[arg(short = 'V', long)]
    version: bool,
    #[command(flatten)]
    plugins: plugins::PluginArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run a model (default: the embedded REF-200 reference hammer) and write the results.
    Run {
        /// Model file (TOML). Without it, the embedded reference model runs.
        model: Option<PathBuf>,
        /// Override a parameter: `component.parameter=value`, or a key of a table:
        /// `simulation.time_step_s=1e-7`, `structure.threads=2`,
        /// `structure.material.steel.youngs_modulus_pa=2e11` (an entry of a list of tables named
        /// by its `name`) (repeatable).
        #[arg(long = "set", value_name = "COMP.PARAM=VALUE")]
        set: Vec<String>,
        /// Results folder (default: results/<model name>).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Stop time [s], overriding the model's.
        #[arg(long, value_name = "S")]
        stop_time: Option<f64>,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
        /// Do not draw `plots/*.png` (a hammer run draws them by default).
        #[arg(long)]
        no_plots: bool,
        /// Start the structure from the linear static equilibrium under its loads at t = 0 (a
        /// feed-force pre-stress), as `static_preload = true` in its `[structure]` does.
        #[arg(long)]
        static_preload: bool,
        /// Continue a run from a restart file, or from the latest one in a folder (a results
        /// folder or its `restart/`). The model must be the one that wrote it; only the stop
        /// time and `[restart]` may differ. Results go to `<folder>-continued` unless --out.
        #[arg(long, value_name = "FILE|DIR")]
        restart: Option<PathBuf>,
        /// Couple to the structure of a `percussim serve` at ADDR (`tcp://HOST:PORT` or
        /// `unix:PATH`) instead of running the structure in this process. Both load the same
        /// model file; the structure's files are written by the server.
        #[arg(long, value_name = "ADDR")]
        remote_structure: Option<String>,
        #[command(flatten)]
        link: LinkOptions,
    },
    /// Serve the structure of a coupled model to a `percussim run --remote-structure ADDR` in
    /// another process or on another machine, one run at a time.
    Serve {
        /// Coupled model file (TOML) with a [structure] and [[coupling]] tables.
        model: PathBuf,
        /// Where to listen: `tcp://HOST:PORT` or `unix:PATH`. Anything but loopback or a Unix
        /// socket needs a shared token (PERCUSSIM_TOKEN or --token-file).
        #[arg(long, value_name = "ADDR", default_value = commands::serve::DEFAULT_LISTEN)]
        listen: String,
        /// Override a parameter as `run --set` does (repeatable).
        #[arg(long = "set", value_name = "COMP.PARAM=VALUE")]
        set: Vec<String>,
        /// Results folder of each served run (default: results/<model name>-server).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Serve one run, then exit (with an error if that run failed).
        #[arg(long)]
        once: bool,
        /// Print nothing but the listening line and errors.
        #[arg(long, short)]
        quiet: bool,
        #[command(flatten)]
        link: LinkOptions,
    },
    /// Draw the plots of a results folder into DIR/plots/ (from timeseries.csv and summary.json).
    Plot {
        /// Results folder of `percussim run` (or one case of a sweep).
        dir: PathBuf,
    },
    /// Parameter study: run every combination of the --grid values in parallel and tabulate them.
    ///
    /// Example, the four running conditions of Andersson (2022), Table 2 (150/100 bar × 6.0/5.4 mm restrictor):
    /// percussim sweep --grid supply.p=150e5,100e5 --grid restrictor.A=2.827433e-5,2.290221e-5
    ///
    /// On a cluster: `--shard I/N` per job of a job array and `percussim sweep merge`, or
    /// `mpirun -np N percussim sweep ... --mpi`.
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        command: Option<SweepCommand>,
        /// Model file (TOML). Without it, the embedded reference model.
        model: Option<PathBuf>,
        /// A swept parameter and its values: `component.parameter=v1,v2,...` (repeatable; the
        /// cases are the cartesian product, the first axis varying slowest).
        #[arg(long = "grid", value_name = "COMP.PARAM=V1,V2,...")]
        grid: Vec<String>,
        /// Override a parameter in every case: `component.parameter=value` or `table.key=value`,
        /// as `run --set` (repeatable).
        #[arg(long = "set", value_name = "COMP.PARAM=VALUE")]
        set: Vec<String>,
        /// Sweep folder: one sub-folder per case, sweep.csv, sweep.md, sweep_power.png.
        #[arg(long, value_name = "DIR", default_value = "results/sweep")]
        out: PathBuf,
        /// Cases run at once (default: one per core).
        #[arg(long, short, value_name = "N")]
        jobs: Option<usize>,
        /// Stop time [s], overriding the model's.
        #[arg(long, value_name = "S")]
        stop_time: Option<f64>,
        /// Do not draw each case's plots (sweep_power.png is drawn all the same).
        #[arg(long)]
        no_plots: bool,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
        /// Run a grid of more than 100 000 cases (refused without it).
        #[arg(long, short)]
        yes: bool,
        /// Run only every N-th case, from case I (0 ≤ I < N), into --out with its sweep.json;
        /// `percussim sweep merge` joins the N shards' folders.
        #[arg(long, value_name = "I/N")]
        shard: Option<commands::sweep::Shard>,
        /// Hand the cases out to the ranks of an MPI job (`mpirun -np N percussim sweep ...
        /// --mpi`): rank 0 dispatches, the others run one case at a time; --out must be on a
        /// file system every rank sees. Needs a percussim built with `--features mpi`.
        #[arg(long)]
        mpi: bool,
    },
    /// The seed's studies on a co-simulated model: `percussim study gaps MODEL` (the four
    /// sealing-gap cases of Andersson (2022) Paper IV, Table 5).
    Study {
        #[command(subcommand)]
        command: StudyCommand,
    },
    /// Parse, validate and assemble a model without running it.
    Check {
        /// Model file (TOML).
        model: PathBuf,
        /// Override a parameter as `run --set` does (repeatable).
        #[arg(long = "set", value_name = "COMP.PARAM=VALUE")]
        set: Vec<String>,
    },
    /// List every component type with its ports and parameters.
    Components {
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// FMI 2.0 and 3.0 co-simulation FMUs: `percussim fmu export [MODEL] --output NAME.fmu`,
    /// `percussim fmu info FILE.fmu`.
    Fmu {
        #[command(subcommand)]
        command: FmuCommand,
    },
    /// Plugin authoring: `percussim plugin new NAME --kind component|contact|wear|gap`.
    Plugin {
        #[command(subcommand)]
        command: PluginCommand,
    },
}

/// The link of a remote coupling (both ends).
#[derive(clap::Args, Clone)]
struct LinkOptions {
    /// Seconds any one message may take to arrive (or to leave) before the run ends with a
    /// timeout.
    #[arg(long = "timeout", value_name = "S", default_value_t = 30.0)]
    timeout_s: f64,
    /// A file whose first line is the shared token (else the environment variable
    /// PERCUSSIM_TOKEN; never on the command line).
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
}

impl LinkOptions {
    fn args(self) -> commands::serve::LinkArgs {
        commands::serve::LinkArgs {
            timeout_s: self.timeout_s,
            token_file: self.token_file,
        }
    }
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the folders of a sweep's shards (`--shard I/N`) into one sweep folder with the
    /// tables the whole sweep writes.
    Merge {
        /// The shards' folders (each holds a sweep.json).
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// The merged sweep's folder (the case folders are hard-linked, or copied, into it).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Merge even when some cases are in none of the folders (they show as not run).
        #[arg(long)]
        partial: bool,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
}

#[derive(Subcommand)]
enum StudyCommand {
    /// Sealing-gap study: four runs of a coupled model whose sealing gaps are fitted from the
    /// FE surfaces and fed to the network — I constant concentric, II constant fully eccentric,
    /// III dynamic (straight impact), IV dynamic with a misaligned impact — and per gap over
    /// time h/h0, e/h and the normalised leakage, as gap_study.csv/.md/.json and
    /// plots/gaps_<gap>.png.
    ///
    /// Example: percussim study gaps models/ref200-fsi.toml --stop-time 0.002
    Gaps {
        /// Coupled model file (TOML) with sealing gaps fed to the network.
        model: PathBuf,
        /// Override a parameter in every case, as `run --set` (repeatable).
        #[arg(long = "set", value_name = "COMP.PARAM=VALUE")]
        set: Vec<String>,
        /// Study folder: a sub-folder per case and the tables (default:
        /// results/<model>-gap-study).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Stop time [s] of every case, overriding the model's.
        #[arg(long, value_name = "S")]
        stop_time: Option<f64>,
        /// The cases to run, e.g. `--cases I,III` (default: all four).
        #[arg(long, value_delimiter = ',', value_name = "I,II,III,IV")]
        cases: Vec<commands::study::gaps::GapCase>,
        /// What makes case IV's impact misaligned, as `--set` edits (repeatable; default: the
        /// part `tool` tilted 0.5° about y through the edge of its top face:
        /// `structure.part.tool.rotation_deg=[0.0, 0.5, 0.0]` and
        /// `structure.part.tool.rotation_point_m=[-0.032923667674396, 0.0, 0.0]`).
        #[arg(long, value_name = "TABLE.KEY=VALUE")]
        misaligned: Vec<String>,
        /// Do not draw plots/gaps_<gap>.png.
        #[arg(long)]
        no_plots: bool,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Wear study (Andersson (2022) Paper V, Table 3): the supply pressure raised in five steps
    /// (0.69, 0.78, 0.89, 0.92, 1.0 of the top) with the housing's oil squeezing the liner, from
    /// the start of the first return stroke, and a misaligned impact; per case the largest
    /// outside-minus-inside pressure of the liner, the smallest piston–liner gap, the worn area,
    /// the deepest wear and where, scaled to an operating time; wear maps per case, as
    /// wear_study.csv/.md/.json and plots/wear_study.png.
    ///
    /// Example: percussim study wear models/ref200-fsi.toml
    Wear {
        /// Coupled model file (TOML) with a wear law on its contacts.
        model: PathBuf,
        /// Override a parameter in every case, as `run --set` (repeatable).
        #[arg(long = "set", value_name = "COMP.PARAM=VALUE")]
        set: Vec<String>,
        /// Study folder (default: results/<model>-wear-study).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// The top supply pressure [Pa]; the conditions are Table 3's fractions of it
        /// (default 300e5: REF-200's liner closes its clearance at about 246 bar).
        #[arg(long, value_name = "PA")]
        top_pressure: Option<f64>,
        /// The conditions' supply pressures [Pa], instead of the fractions of the top one,
        /// e.g. `--pressures 150e5,400e5`.
        #[arg(long, value_delimiter = ',', value_name = "PA,PA,...")]
        pressures: Vec<f64>,
        /// Stop time [s] of the pressure conditions (default 0.006).
        #[arg(long, value_name = "S")]
        stop_time: Option<f64>,
        /// Edits every case gets, as `--set` (repeatable; default:
        /// `coupling.liner_housing.scale=1` and `structure.contact.metal_collar.one_way=false`).
        #[arg(long, value_name = "TABLE.KEY=VALUE")]
        setup: Vec<String>,
        /// Edits that set a condition's pressure, `{p}` the pressure and `{p*K}` a multiple
        /// (repeatable; default: supply.p, hp.p_start, cavity_b.p0, pilot_chamber.p0, the
        /// cavities b and pilot's initial pressures, and relief.p_crack={p*1.3333333333}).
        #[arg(long, value_name = "COMP.PARAM={p}")]
        condition_set: Vec<String>,
        /// What makes the misaligned impact, as `--set` edits (repeatable; default: the tool
        /// tilted 0.5° as in the gap study and the piston 0.5 mm above it at 8.7 m/s).
        #[arg(long, value_name = "TABLE.KEY=VALUE")]
        misaligned: Vec<String>,
        /// Stop time [s] of the misaligned impact (default 0.0015).
        #[arg(long, value_name = "S")]
        misaligned_stop_time: Option<f64>,
        /// Leave the misaligned impact out.
        #[arg(long)]
        no_misaligned: bool,
        /// The recorded pressure outside the liner.
        #[arg(long, value_name = "PROBE", default_value = "hp.p")]
        outside: String,
        /// The recorded pressures inside the liner (default: cavity_a.p, cavity_b.p).
        #[arg(long, value_delimiter = ',', value_name = "PROBE,...")]
        inside: Vec<String>,
        /// Cycles per hour of operation, for the scaled wear (default: REF-200's 21.4 Hz).
        #[arg(long, value_name = "N", default_value_t = commands::study::wear::DEFAULT_CYCLES_PER_HOUR)]
        cycles_per_hour: f64,
        /// Hours of operation, for the scaled wear.
        #[arg(long, value_name = "H", default_value_t = 1.0)]
        hours: f64,
        /// Do not draw the plots.
        #[arg(long)]
        no_plots: bool,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
}

#[derive(Subcommand)]
enum FmuCommand {
    /// Pack a network model (default: the embedded REF-200) into an FMI 2.0 or 3.0 co-simulation FMU:
    /// its `[fmu]` table names the FMU's outputs and parameters.
    Export {
        /// Model file (TOML). Without it, the embedded reference model.
        model: Option<PathBuf>,
        /// The FMU file to write.
        #[arg(long, short, value_name = "NAME.fmu")]
        output: PathBuf,
        /// FMI version: 2 (FMI 2.0) or 3 (FMI 3.0).
        #[arg(long, value_name = "2|3", default_value_t = 2)]
        fmi: u8,
        /// The FMU library (default: `libpercussim_fmu.so` beside this program, or
        /// PERCUSSIM_FMU_LIBRARY).
        #[arg(long, value_name = "LIB")]
        library: Option<PathBuf>,
        /// A coupled model's structure runs at this `percussim serve` (`tcp://HOST:PORT` or
        /// `unix:PATH`) instead of inside the FMU: the FMU is a thin client of it.
        #[arg(long, value_name = "ADDR")]
        remote_structure: Option<String>,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Print an FMU's FMI version, model, GUID, binary and variables (causality, variability,
    /// type, unit, start value).
    Info {
        /// The FMU file.
        file: PathBuf,
    },
}

#[derive(Subcommand)]
enum PluginCommand {
    /// Write a ready plugin crate: Cargo.toml depending on this program's SDK source, the type's
    /// skeleton with a test, and a model file that uses it.
    New {
        /// Crate name (lowercase letters, digits, `-` and `_`); the type is `plugin.<name>`.
        name: String,
        /// What the plugin adds.
        #[arg(long, value_enum)]
        kind: scaffold::Kind,
        /// Directory of the new crate (default: ./NAME); it must not exist or be empty.
        #[arg(long, value_name = "DIR")]
        path: Option<PathBuf>,
    },
}

/// Output format of `percussim components`.
#[derive(Clone, Copy, ValueEnum)]
pub enum Format {
    /// Plain text.
    Text,
    /// Markdown (the SDK book's component reference).
    Markdown,
    /// JSON.
    Json,
}

fn main() -> ExitCode {
    // Long file paths in messages stay on one line (they are what users copy).
    let _ = miette::set_hook(Box::new(|_| {
        Box::new(miette::MietteHandlerOpts::new().wrap_lines(false).build())
    }));
    let cli = Cli::parse();
    plugins::set_args(cli.plugins.clone());
    quiet_on_closed_pipe();
    let command = match cli.command {
        Some(command) => command,
        None if cli.version => {
            let verbose = cli.plugins.verbose;
            return match std::panic::catch_unwind(|| print_version(verbose)) {
                Err(payload) if !closed_pipe(&*payload) => std::panic::resume_unwind(payload),
                _ => ExitCode::SUCCESS,
            };
        }
        None => {
            let _ = Cli::command().print_help();
            return ExitCode::from(2);
        }
    };
    if matches!(
        command,
        Command::Run { .. } | Command::Sweep { .. } | Command::Serve { .. } | Command::Study { .. }
    ) {
        // Ctrl-C and SIGTERM stop a run at its next step and keep what it recorded.
        if let Err(report) = interrupt::install() {
            eprintln!("{report:?}");
            return ExitCode::FAILURE;
        }
    }
    let result = std::panic::catch_unwind(|| dispatch(command));
    let result = match result {
        Ok(result) => result,
        // Only a closed stdout or stderr gets here (other panics resume unwinding below).
        Err(payload) if closed_pipe(&*payload) => return ExitCode::SUCCESS,
        Err(payload) => std::panic::resume_unwind(payload),
    };
    if let Err(report) = &result {
        eprintln!("{report:?}");
    }
    match (interrupt::exit_code(), result) {
        // Stopped by a signal: 128 + its number, whatever else happened.
        (Some(code), _) => ExitCode::from(code),
        (None, Ok(())) => ExitCode::SUCCESS,
        (None, Err(_)) => ExitCode::FAILURE,
    }
}

/// `percussim --version [--verbose]`.
fn print_version(verbose: bool) {
    println!("percussim {}", env!("CARGO_PKG_VERSION"));
    if verbose {
        println!(
            "plugin interface: v{}, layout hash {}",
            percussim_core::plugin::PLUGIN_INTERFACE_VERSION,
            percussim_core::plugin::hash_text(percussim_core::plugin::layout_hash())
        );
        println!(
            "percussim-core: {} at {}",
            env!("CARGO_PKG_VERSION"),
            scaffold::core_source().display()
        );
        println!(
            "plugin libraries here are named {}",
            percussim_core::plugin::library_file_name("NAME")
        );
    }
}

/// A reader that stops early (`percussim components | head`) closes the pipe: printing then
/// fails with EPIPE, which `println!` turns into a panic. That panic is no error of the program:
/// no message, no backtrace; [`main`] ends quietly with success.
fn quiet_on_closed_pipe() {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !closed_pipe(info.payload()) {
            default_hook(info);
        }
    }));
}

/// Whether a panic's payload is `println!`'s or `eprintln!`'s on a closed pipe.
fn closed_pipe(payload: &(dyn std::any::Any + Send)) -> bool {
    let message = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    message.starts_with("failed printing to std")
        && (message.contains("Broken pipe") || message.contains("os error 32"))
}

fn dispatch(command: Command) -> miette::Result<()> {
    match command {
        Command::Run {
            model,
            mut set,
            out,
            stop_time,
            quiet,
            no_plots,
            static_preload,
            restart,
            remote_structure,
            link,
        } => commands::run::run(commands::run::RunArgs {
            model,
            set: {
                if static_preload {
                    set.push("structure.static_preload=true".into());
                }
                set
            },
            out,
            stop_time,
            quiet,
            no_plots,
            restart,
            remote_structure,
            link: link.args(),
        }),
        Command::Serve {
            model,
            listen,
            set,
            out,
            once,
            quiet,
            link,
        } => commands::serve::serve(commands::serve::ServeArgs {
            model,
            set,
            listen,
            out,
            once,
            quiet,
            link: link.args(),
        }),
        Command::Plot { dir } => commands::plot::plot(&dir),
        Command::Sweep {
            command:
                Some(SweepCommand::Merge {
                    dirs,
                    out,
                    partial,
                    quiet,
                }),
            ..
        } => commands::sweep::merge(commands::sweep::MergeArgs {
            dirs,
            out,
            partial,
            quiet,
        }),
        Command::Sweep {
            command: None,
            model,
            grid,
            set,
            out,
            jobs,
            stop_time,
            no_plots,
            quiet,
            yes,
            shard,
            mpi,
        } => commands::sweep::sweep(commands::sweep::SweepArgs {
            model,
            grid,
            set,
            out,
            jobs,
            stop_time,
            no_plots,
            quiet,
            yes,
            shard,
            mpi,
        }),
        Command::Study {
            command:
                StudyCommand::Gaps {
                    model,
                    set,
                    out,
                    stop_time,
                    cases,
                    misaligned,
                    no_plots,
                    quiet,
                },
        } => commands::study::gap_study(commands::study::GapStudyArgs {
            model,
            set,
            out,
            stop_time,
            cases,
            misaligned,
            quiet,
            no_plots,
        }),
        Command::Study {
            command:
                StudyCommand::Wear {
                    model,
                    set,
                    out,
                    top_pressure,
                    pressures,
                    stop_time,
                    setup,
                    condition_set,
                    misaligned,
                    misaligned_stop_time,
                    no_misaligned,
                    outside,
                    inside,
                    cycles_per_hour,
                    hours,
                    no_plots,
                    quiet,
                },
        } => commands::study::wear_study(commands::study::WearStudyArgs {
            model,
            set,
            out,
            top_pressure,
            pressures,
            stop_time,
            setup,
            condition_set,
            misaligned,
            misaligned_stop_time,
            no_misaligned,
            outside,
            inside,
            cycles_per_hour,
            hours,
            quiet,
            no_plots,
        }),
        Command::Check { model, set } => commands::check::check(&model, &set),
        Command::Components { format } => commands::components::components(format),
        Command::Fmu {
            command:
                FmuCommand::Export {
                    model,
                    output,
                    fmi,
                    library,
                    remote_structure,
                    quiet,
                },
        } => commands::fmu::export(
            model.as_deref(),
            &output,
            library.as_deref(),
            fmi,
            remote_structure.as_deref(),
            quiet,
        ),
        Command::Fmu {
            command: FmuCommand::Info { file },
        } => commands::fmu::info(&file),
        Command::Plugin {
            command: PluginCommand::New { name, kind, path },
        } => scaffold::new_plugin(&name, kind, path.as_deref()),
    }
}
