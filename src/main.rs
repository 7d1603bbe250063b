//! `mountopt`: the command-line front end. Parses arguments, calls the library, prints.
//! Exit codes: 0 success, 2 bad input (problem file, arguments), 130 interrupted (best so
//! far and checkpoint written), 1 any other failure. A panic (a bug: every input is
//! validated at load) is reported as an internal error naming the input, exit code 1,
//! never as a Rust backtrace ([`install_panic_hook`]).

mod cmd;

use clap::{Parser, Subcommand};
use cmd::InputError;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// The input of the running command, for the panic report.
static INPUT: OnceLock<String> = OnceLock::new();

/// The one-paragraph report of a panic while processing `input`.
fn panic_report(input: &str, info: &std::panic::PanicHookInfo) -> String {
    let payload = info.payload();
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    let at = info
        .location()
        .map(|l| format!(" (at {}:{})", l.file(), l.line()))
        .unwrap_or_default();
    format!(
        "error: internal error while processing {input}: {what}{at}; this is a bug in mountopt, \
         please report it with the input"
    )
}

/// Replace the default panic message and backtrace by [`panic_report`] (printed once,
/// whichever thread panics first); `main` turns the unwound panic into exit code 1.
fn install_panic_hook() {
    static REPORTED: AtomicBool = AtomicBool::new(false);
    std::panic::set_hook(Box::new(|info| {
        if !REPORTED.swap(true, Ordering::SeqCst) {
            let input = INPUT.get().map_or("the input", String::as_str);
            eprintln!("{}", panic_report(input, info));
        }
    }));
}

impl Command {
    /// The input files of the command, as the panic report names them.
    fn input(&self) -> String {
        let quote = |p: &PathBuf| format!("`{}`", p.display());
        match self {
            Command::Analyze { file, .. }
            | Command::Optimize { file, .. }
            | Command::Robust { file, .. }
            | Command::Vehicle { file, .. }
            | Command::Response { file, .. }
            | Command::Export { file, .. }
            | Command::Spec { file, .. } => quote(file),
            Command::Merge { dirs, .. } | Command::Report { dirs, .. } => {
                dirs.iter().map(quote).collect::<Vec<_>>().join(", ")
            }
        }
    }
}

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
        /// Also write report.html (the HTML report) into the --out directory.
        #[arg(long, requires = "out")]
        report: bool,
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
        /// Also write report.html (the HTML report) into the output directory.
        #[arg(long)]
        report: bool,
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
        /// Also write report.html (the HTML report) into the output directory (not with
        /// --shard: merge the shards, then `mountopt report`).
        #[arg(long, conflicts_with = "shard")]
        report: bool,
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
    /// Supplier specification of a layout (e.g. an optimize best.toml): per mount a sheet
    /// (CSV, JSON, printable HTML) and an index.
    Spec {
        /// Problem file (.toml or .json).
        file: PathBuf,
        /// Output directory (default results/<name>-spec/).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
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
        /// Also write report.html (the HTML report) into the --out directory.
        #[arg(long, requires = "out")]
        report: bool,
    },
    /// Forced response to the engine's own excitation ([excitation]) over the speed
    /// range: transmitted forces per mount, order by order; the idle table.
    Response {
        /// Problem file with an [excitation] section.
        file: PathBuf,
        /// Print response.json on stdout instead of the idle table.
        #[arg(long)]
        json: bool,
        /// Write response.json, response.csv and response-force.svg into this directory.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// One self-contained HTML page of the outputs of any command (analyze --out,
    /// optimize, robust or merge, vehicle --out).
    Report {
        /// Output directories of mountopt commands.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The page to write (default DIR/report.html of the first directory).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Also print the page to PDF (same name, .pdf) through headless Chromium.
        #[arg(long)]
        pdf: bool,
    },
    /// FE deck for Nastran (bulk data, SOL 103) or CalculiX (*FREQUENCY), SI units.
    Export {
        /// Problem file (with a [vehicle] section for --vehicle).
        file: PathBuf,
        /// Deck format: nastran or calculix.
        #[arg(long, value_name = "FORMAT")]
        format: String,
        /// The complete vehicle of stage 4 (frame, suspension, tyres) instead of the
        /// powertrain on grounded mounts.
        #[arg(long)]
        vehicle: bool,
        /// Output directory (powertrain.bdf|inp or vehicle.bdf|inp).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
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
    let _ = INPUT.set(cli.command.input());
    install_panic_hook();
    match std::panic::catch_unwind(|| run(&cli)) {
        Ok(code) => code,
        Err(_) => ExitCode::from(1),
    }
}

/// After a command that wrote `dir`: its `report.html` when `report` is set (not after
/// an interrupted run, whose outputs are partial). Passes `interrupted` on.
fn with_report(
    report: bool,
    dir: Option<&std::path::Path>,
    interrupted: bool,
) -> anyhow::Result<bool> {
    if let (true, false, Some(d)) = (report, interrupted, dir) {
        cmd::report::write_in(d)?;
    }
    Ok(interrupted)
}

/// Run the command; the exit code.
fn run(cli: &Cli) -> ExitCode {
    let result = match &cli.command {
        Command::Analyze {
            file,
            json,
            out,
            report,
        } => cmd::analyze::analyze(file, *json, out.as_deref())
            .and_then(|()| with_report(*report, out.as_deref(), false)),
        Command::Optimize {
            file,
            seed,
            out,
            resume,
            quiet,
            budget,
            report,
        } => cmd::optimize::optimize(
            file,
            *seed,
            out.as_deref(),
            resume.as_deref(),
            *quiet,
            *budget,
        )
        .and_then(|(interrupted, dir)| with_report(*report, Some(&dir), interrupted)),
        Command::Robust {
            file,
            samples,
            method,
            seed,
            shard,
            out,
            keep_samples,
            quiet,
            report,
        } => cmd::robust::robust(&cmd::robust::RobustArgs {
            file,
            samples: *samples,
            method: method.as_deref(),
            seed: *seed,
            shard: shard.as_deref(),
            out: out.as_deref(),
            keep_samples: *keep_samples,
            quiet: *quiet,
        })
        .and_then(|(interrupted, dir)| with_report(*report, Some(&dir), interrupted)),
        Command::Merge { dirs, out } => cmd::robust::merge(dirs, out).map(|()| false),
        Command::Spec { file, out } => cmd::spec::spec(file, out.as_deref()).map(|()| false),
        Command::Vehicle {
            file,
            stages,
            json,
            out,
            report,
        } => cmd::vehicle::vehicle(file, *stages, *json, out.as_deref())
            .and_then(|()| with_report(*report, out.as_deref(), false)),
        Command::Response { file, json, out } => {
            cmd::response::response(file, *json, out.as_deref()).map(|()| false)
        }
        Command::Report { dirs, out, pdf } => {
            cmd::report::report(dirs, out.as_deref(), *pdf).map(|()| false)
        }
        Command::Export {
            file,
            format,
            vehicle,
            out,
        } => cmd::export::export(file, format, *vehicle, out).map(|()| false),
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
