//! quasiflex: the command line. Runs scenes, prints generated equations, checks the generated
//! equations against the hand-derived and printed ones.
//!
//! Owns the CLI, scene files and reports; it must not re-implement physics that belongs to a
//! crate (derivation: `quasiflex-codegen`; integration: `quasiflex-runtime`; models:
//! `quasiflex-bodies`).

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod chart;
mod plots;
mod run;
mod shape;

use quasiflex::{check, expand};

#[derive(Parser)]
#[command(
    name = "quasiflex",
    version,
    about = "Generated equations of motion for flexible bodies"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a body's derived equations (readable text) and the generated Rust.
    Expand {
        /// A `.body` file.
        body: PathBuf,
        /// Print only the derived equations, not the Rust code.
        #[arg(long)]
        equations_only: bool,
    },
    /// Compare generated, hand-derived and printed equations (17)-(23) at random states.
    Check {
        /// A `.body` file (default: the shipped end-origin beam, where every term is non-zero).
        body: Option<PathBuf>,
        /// Number of random states.
        #[arg(long, default_value_t = 1000)]
        states: usize,
    },
    /// Run a scene and write its trajectory as CSV (and charts with `--plot DIR`).
    Run(run::RunArgs),
    /// Work-precision charts: every model x integrator x mode count against a reference.
    Chart(chart::ChartArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Expand {
            body,
            equations_only,
        } => expand::run(&body, equations_only),
        Command::Check { body, states } => check::run(body.as_deref(), states),
        Command::Run(args) => run::run(&args),
        Command::Chart(args) => chart::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A source error already reads `file:line:col: error: …` with an excerpt.
            if e.downcast_ref::<quasiflex_codegen::error::SourceError>()
                .is_some()
            {
                eprintln!("{e}");
            } else {
                eprintln!("error: {e:#}");
            }
            ExitCode::FAILURE
        }
    }
}
