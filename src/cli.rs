//! The command line over a registry: argument parsing and error reporting.

use clap::{Parser, Subcommand};
use quasiflex_runtime::Registry;
use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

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
        /// The variant with geometric stiffening (the module `<name>_stiff` of a body that
        /// declares `stiffening: geometric;`).
        #[arg(long)]
        stiffening: bool,
        /// Print, instead of the code, each generated function's operation counts after and
        /// before sharing and its bytes, and the module's size (compile time: `cargo bench -p
        /// quasiflex-bench --bench compile`).
        #[arg(long)]
        stats: bool,
        /// Generate with this many modes in every field instead of the declared count.
        #[arg(long)]
        modes: Option<usize>,
        /// With --stats: count only the functions of these orders (`zero`, `first`, `full`,
        /// comma-separated; the first order needs the zero order), as a `.body` with
        /// `orders: [..];` generates them.
        #[arg(long, requires = "stats")]
        orders: Option<String>,
    },
    /// Compare generated, hand-derived and printed equations (17)-(23) at random states.
    Check {
        /// A `.body` file of a planar beam (the registry's compiled module of the same file is
        /// checked too, if the build has it).
        body: PathBuf,
        /// Number of random states.
        #[arg(long, default_value_t = 1000)]
        states: usize,
    },
    /// Run a scene and write its trajectory as CSV (and charts with `--plot DIR`).
    Run(crate::run::RunArgs),
    /// Work-precision charts: every model x integrator x mode count against a reference.
    Chart(crate::chart::ChartArgs),
    /// The cheapest model, mode count, stiffening and integrator within a tolerance, from a
    /// few probe runs; writes the chosen scene (`--verify` runs it against the reference).
    Plan(crate::plan::PlanArgs),
    /// Stability maps: step (or tolerance) x a scene parameter, each cell classed by outcome.
    Stability(crate::stability::StabilityArgs),
    /// Run a grid of scene variants across cores, one summary CSV row per case; shard it over
    /// machines (`--shard K/N`, `--merge`), resume it after an interruption (`--resume`).
    Sweep(crate::sweep::SweepArgs),
    /// List the bodies of this build (registry names, mode counts, loads).
    Bodies,
}

/// Runs the command line given by the process's arguments over `registry`.
pub fn main(registry: &Registry) -> ExitCode {
    main_from(registry, std::env::args_os())
}

/// Runs the command line given by `args` (the first is the program name) over `registry`.
pub fn main_from(registry: &Registry, args: impl IntoIterator<Item = OsString>) -> ExitCode {
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match cli.command {
        Command::Expand {
            body,
            equations_only,
            stiffening,
            stats,
            modes,
            orders,
        } => crate::expand::run(
            &body,
            crate::expand::Options {
                equations_only,
                stiffening,
                stats,
                modes,
                orders,
            },
        ),
        Command::Check { body, states } => crate::check::run(registry, &body, states),
        Command::Run(args) => crate::run::run(registry, &args),
        Command::Chart(args) => crate::chart::run(registry, &args),
        Command::Plan(args) => crate::plan::run(registry, &args),
        Command::Stability(args) => crate::stability::run(registry, &args),
        Command::Sweep(args) => crate::sweep::run(registry, &args),
        Command::Bodies => {
            for b in registry.bodies() {
                let info = b.info();
                println!(
                    "{:24} {:>3} modes  loads: {:24} from {}",
                    info.name,
                    info.n_modes,
                    info.loads.join(", "),
                    info.source
                );
            }
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<crate::sweep::Interrupted>().is_some() => {
            eprintln!("{e}");
            // The shell's status for a process stopped by SIGINT.
            ExitCode::from(130)
        }
        Err(e) => {
            // A source error already reads `file:line:col: error: …` with an excerpt.
            if e.downcast_ref::<quasiflex_codegen::error::SourceError>()
                .is_some()
                || e.downcast_ref::<quasiflex_codegen::BuildError>().is_some()
            {
                eprintln!("{e}");
            } else {
                eprintln!("error: {e:#}");
            }
            ExitCode::FAILURE
        }
    }
}
