//! `mountopt`: the command-line front end. Parses arguments, calls the library, prints.
//! Exit codes: 0 success, 2 bad input (problem file, arguments), 130 interrupted (best so
//! far and checkpoint written), 1 any other failure.

mod cmd;

use clap::{Parser, Subcommand};
use cmd::InputError;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "mountopt",
    version,
    about = "Powertrain mounting-system analysis and design"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Modes, KED, torque roll axis, statics and verdicts of one layout.
    Analyze {
        /// Problem file (.toml, or .json).
        file: PathBuf,
        /// Print the analysis as JSON on stdout instead of the text report.
        #[arg(long)]
        json: bool,
        /// Also write analysis.json and modes.csv into this directory.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Search the design space of a problem's [optimize] section for the best layout.
    Optimize {
        /// Problem file with an [optimize] section.
        file: PathBuf,
        /// Root seed (default: optimize.solver.seed, else 0).
        #[arg(long)]
        seed: Option<u64>,
        /// Output directory (default results/<name>/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Continue the run checkpointed in DIR (writes its outputs there).
        #[arg(long, value_name = "DIR", conflicts_with = "out")]
        resume: Option<PathBuf>,
        /// No progress bar or log lines; only the final table.
        #[arg(long)]
        quiet: bool,
        /// Evaluation budget (default: optimize.solver.budget, else 200000).
        #[arg(long, value_name = "EVALS")]
        budget: Option<u64>,
    },
    /// Tolerance sweep (Monte Carlo or Latin hypercube) of a problem's [tolerance] section.
    Robust {
        /// Problem file with a [tolerance] section (e.g. an optimize best.toml plus tolerances).
        file: PathBuf,
        /// Number of samples (default: tolerance.samples, else 100000).
        #[arg(long)]
        samples: Option<u64>,
        /// Sampling method: mc or lhs (default: tolerance.method, else mc).
        #[arg(long)]
        method: Option<String>,
        /// Seed (default: tolerance.seed, else 0).
        #[arg(long)]
        seed: Option<u64>,
        /// Run only shard I of N (0-based, I/N) and write a partial result for `merge`.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Output directory (default results/<name>-robust/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Also write every sample to samples.csv (a sample that could not be solved has
        /// empty output cells).
        #[arg(long)]
        keep_samples: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Merge the partial results of shards of one sweep.
    Merge {
        /// Shard output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write the merged robust.json.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Full vehicle: the powertrain on its mounts on a frame, suspension and tyres.
    Vehicle {
        /// Problem file with a [vehicle] section.
        file: PathBuf,
        /// All four stages for the flexible and the rigid frame (thesis Tables 7 and 8).
        #[arg(long)]
        stages: bool,
        /// Print JSON on stdout instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write the tables (CSV), transmissibility.csv and SVG plots into this directory.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match &cli.command {
        Command::Analyze { file, json, out } => {
            cmd::analyze::analyze(file, *json, out.as_deref()).map(|()| false)
        }
        Command::Optimize {
            file,
            seed,
            out,
            resume,
            quiet,
            budget,
        } => cmd::optimize::optimize(
            file,
            *seed,
            out.as_deref(),
            resume.as_deref(),
            *quiet,
            *budget,
        ),
        Command::Robust {
            file,
            samples,
            method,
            seed,
            shard,
            out,
            keep_samples,
            quiet,
        } => cmd::robust::robust(&cmd::robust::RobustArgs {
            file,
            samples: *samples,
            method: method.as_deref(),
            seed: *seed,
            shard: shard.as_deref(),
            out: out.as_deref(),
            keep_samples: *keep_samples,
            quiet: *quiet,
        }),
        Command::Merge { dirs, out } => cmd::robust::merge(dirs, out).map(|()| false),
        Command::Vehicle {
            file,
            stages,
            json,
            out,
        } => cmd::vehicle::vehicle(file, *stages, *json, out.as_deref()).map(|()| false),
    };
    match result {
        Ok(false) => ExitCode::SUCCESS,
        // Interrupted by Ctrl-C / SIGTERM: outputs and checkpoint written.
        Ok(true) => ExitCode::from(130),
        Err(e) => {
            if e.downcast_ref::<InputError>().is_some() {
                eprintln!("error: {e}");
                ExitCode::from(2)
            } else {
                eprintln!("error: {e:#}");
                ExitCode::from(1)
            }
        }
    }
}
