//! `mountopt`: the command-line front end. Parses arguments, calls the library, prints.
//! Exit codes: 0 success, 2 bad input (problem file, arguments), 130 interrupted (best so
//! far and checkpoint written), 1 any other failure.

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use mountopt::error::ProblemError;
use mountopt::optimize::run::{self, search_config};
use mountopt::optimize::DesignEvaluator;
use mountopt::search::{PhaseKind, Progress, ProgressInfo};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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
        /// Evaluation budget (default: optimize.solver.budget, else 20000).
        #[arg(long, value_name = "EVALS")]
        budget: Option<u64>,
    },
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Progress on stderr: an indicatif bar on a terminal, plain log lines otherwise.
struct Reporter {
    bar: Option<ProgressBar>,
    start: Instant,
    last_log: Instant,
    quiet: bool,
}

impl Reporter {
    fn new(quiet: bool, budget: u64) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(budget);
            b.set_style(
                ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} evals ({per_sec}, ETA {eta}) {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        let now = Instant::now();
        Self {
            bar,
            start: now,
            last_log: now,
            quiet,
        }
    }
}

impl Progress for Reporter {
    fn update(&mut self, info: &ProgressInfo) {
        let phase = match info.phase {
            PhaseKind::Swarm { restart } => format!("swarm {restart}"),
            PhaseKind::Polish { candidate } => format!("polish {candidate}"),
        };
        if let Some(b) = &self.bar {
            b.set_position(info.evaluations);
            b.set_message(format!("{phase}, best J {:.6}", info.best_cost));
        } else if !self.quiet && self.last_log.elapsed().as_secs_f64() >= 5.0 {
            self.last_log = Instant::now();
            let t = self.start.elapsed().as_secs_f64();
            let rate = info.evaluations as f64 / t.max(1e-9);
            let eta = (info.budget - info.evaluations.min(info.budget)) as f64 / rate.max(1e-9);
            eprintln!(
                "[{t:8.1} s] {phase}: {}/{} evals ({rate:.0}/s, ETA {eta:.0} s), best J {:.6}",
                info.evaluations, info.budget, info.best_cost
            );
        }
    }
}

fn optimize(
    file: &Path,
    seed: Option<u64>,
    out: Option<&Path>,
    resume: Option<&Path>,
    quiet: bool,
    budget: Option<u64>,
) -> anyhow::Result<bool> {
    check_out_dir(out.or(resume))?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    let base = file.parent().unwrap_or(Path::new("."));
    let ev = DesignEvaluator::new(&problem, base).map_err(|error| {
        InputError::Problem(ProblemError::Invalid {
            path: file.to_path_buf(),
            error,
        })
    })?;
    let config = search_config(&ev, seed, budget).map_err(|error| {
        InputError::Problem(ProblemError::Invalid {
            path: file.to_path_buf(),
            error,
        })
    })?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let dir = match (out, resume) {
        (Some(d), _) | (None, Some(d)) => d.to_path_buf(),
        (None, None) => Path::new("results").join(&problem.name),
    };
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    let mut reporter = Reporter::new(quiet, config.budget());
    if !quiet {
        eprintln!(
            "optimizing {} ({} variables, budget {} evaluations, seed {}) into {}",
            problem.name,
            ev.space.dim(),
            config.budget(),
            config.seed(),
            dir.display()
        );
    }
    let outcome = match run::optimize(
        &ev,
        config,
        &dir,
        resume.is_some(),
        Some(&STOP),
        Some(&mut reporter),
    ) {
        Ok(o) => o,
        Err(run::OptimizeError::Input(m)) => return Err(InputError::Argument(m).into()),
        Err(e) => return Err(e.into()),
    };
    if let Some(b) = &reporter.bar {
        b.finish_and_clear();
    }
    run::write_outputs(&ev, &outcome, &dir)?;
    println!(
        "{}",
        mountopt::optimize::output::before_after(&ev, &outcome.before, &outcome.after)
    );
    println!(
        "{} evaluations in {:.2} s; outputs in {}",
        outcome.result.evaluations,
        outcome.wall_seconds,
        dir.display()
    );
    if outcome.result.interrupted {
        eprintln!(
            "interrupted: best so far written; continue with `mountopt optimize {} --resume {}`",
            file.display(),
            dir.display()
        );
    }
    Ok(outcome.result.interrupted)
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
        Command::Analyze { file, json, out } => {
            analyze(file, *json, out.as_deref()).map(|()| false)
        }
        Command::Optimize {
            file,
            seed,
            out,
            resume,
            quiet,
            budget,
        } => optimize(
            file,
            *seed,
            out.as_deref(),
            resume.as_deref(),
            *quiet,
            *budget,
        ),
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
