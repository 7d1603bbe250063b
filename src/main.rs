//! `mountopt`: the command-line front end. Parses arguments, calls the library, prints.
//! Exit codes: 0 success, 2 bad input (problem file, arguments), 1 any other failure.

use anyhow::Context;
use clap::{Parser, Subcommand};
use mountopt::error::ProblemError;
use std::path::{Path, PathBuf};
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
}

/// An error that maps to exit code 2: bad problem file or bad arguments.
#[derive(Debug, thiserror::Error)]
enum InputError {
    #[error(transparent)]
    Problem(#[from] ProblemError),
    #[error("{0}")]
    Argument(String),
}

/// `--out DIR` must be a directory or not exist yet; checked before any work is done.
fn check_out_dir(dir: Option<&Path>) -> Result<(), InputError> {
    match dir {
        Some(d) if d.exists() && !d.is_dir() => Err(InputError::Argument(format!(
            "--out `{}`: expected a directory (or a path to create), found an existing file",
            d.display()
        ))),
        _ => Ok(()),
    }
}

fn analyze(file: &Path, json: bool, out: Option<&Path>) -> anyhow::Result<()> {
    check_out_dir(out)?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    let analysis = mountopt::analysis::analyze(&problem)
        .with_context(|| format!("analysing {}", file.display()))?;
    for w in &analysis.warnings {
        eprintln!("warning: {w}");
    }
    let json_text = serde_json::to_string_pretty(&analysis)?;
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating output directory {}", dir.display()))?;
        let csv = mountopt::report::modes_csv(&analysis)?;
        mountopt::io::write_atomic(&dir.join("analysis.json"), json_text.as_bytes())
            .with_context(|| format!("writing {}", dir.join("analysis.json").display()))?;
        mountopt::io::write_atomic(&dir.join("modes.csv"), &csv)
            .with_context(|| format!("writing {}", dir.join("modes.csv").display()))?;
    }
    if json {
        println!("{json_text}");
    } else {
        let text = mountopt::report::text(&analysis);
        // Warnings already went to stderr; keep stdout to the report proper.
        for line in text.lines().filter(|l| !l.starts_with("warning: ")) {
            println!("{line}");
        }
    }
    Ok(())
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
        Command::Analyze { file, json, out } => analyze(file, *json, out.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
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
