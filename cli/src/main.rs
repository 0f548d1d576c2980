//! `percussim`: the command-line program, thin over the library.

mod commands;
mod diagnostics;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

/// Co-simulation of hydraulic percussion units: TLM fluid networks and explicit FE structures.
#[derive(Parser)]
#[command(name = "percussim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a model (default: the embedded REF-200 reference hammer) and write the results.
    Run {
        /// Model file (TOML). Without it, the embedded reference model runs.
        model: Option<PathBuf>,
        /// Override a parameter: `component.parameter=value` (repeatable).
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
    },
    /// Parse, validate and assemble a model without running it.
    Check {
        /// Model file (TOML).
        model: PathBuf,
    },
    /// List every component type with its ports and parameters.
    Components {
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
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
    let result = match cli.command {
        Command::Run {
            model,
            set,
            out,
            stop_time,
            quiet,
        } => commands::run::run(commands::run::RunArgs {
            model,
            set,
            out,
            stop_time,
            quiet,
        }),
        Command::Check { model } => commands::check::check(&model),
        Command::Components { format } => commands::components::components(format),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(report) => {
            eprintln!("{report:?}");
            ExitCode::FAILURE
        }
    }
}
