//! `mountopt optimize FILE [--seed N] [--out DIR] [--resume DIR] [--quiet] [--budget EVALS]`.

use super::{check_out_dir, InputError};
use indicatif::{ProgressBar, ProgressStyle};
use mountopt::error::ProblemError;
use mountopt::optimize::run;
use mountopt::optimize::DesignEvaluator;
use mountopt::search::{PhaseKind, Progress, ProgressInfo};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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

/// The library's error with the binary's exit code: bad settings, a refused resume and a
/// directory in use are an [`InputError`] (exit 2).
fn input(file: &Path, e: run::OptimizeError) -> anyhow::Error {
    use mountopt::io::LockError;
    use run::OptimizeError as E;
    match e {
        E::Input(m) => InputError::Argument(m).into(),
        E::Field(error) => InputError::Problem(ProblemError::Invalid {
            path: file.to_path_buf(),
            error,
        })
        .into(),
        e @ (E::Resume(_) | E::Lock(LockError::Busy { .. })) => {
            InputError::Argument(e.to_string()).into()
        }
        e => e.into(),
    }
}

/// Run (or resume) an optimization; returns whether it was interrupted, and the output
/// directory.
pub fn optimize(
    file: &Path,
    seed: Option<u64>,
    out: Option<&Path>,
    resume: Option<&Path>,
    quiet: bool,
    budget: Option<u64>,
) -> anyhow::Result<(bool, std::path::PathBuf)> {
    check_out_dir(out.or(resume))?;
    if budget == Some(0) {
        return Err(InputError::Argument(
            "--budget: expected at least 1 evaluation, found 0".into(),
        )
        .into());
    }
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    let ev = DesignEvaluator::new(&problem).map_err(|error| {
        InputError::Problem(ProblemError::Invalid {
            path: file.to_path_buf(),
            error,
        })
    })?;
    let robust = run::robust_objective(&ev).map_err(|error| {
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
    let mut prepared =
        run::prepare(&ev, &dir, resume.is_some(), seed, budget).map_err(|e| input(file, e))?;
    let config = prepared.config().clone();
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
    let outcome = run::run(
        &ev,
        robust.as_ref(),
        &mut prepared,
        Some(&STOP),
        Some(&mut reporter),
    )
    .map_err(|e| input(file, e))?;
    if let Some(b) = &reporter.bar {
        b.finish_and_clear();
    }
    mountopt::io::write_outputs(&dir, &run::outputs(&ev, &outcome)?)?;
    println!(
        "{}",
        mountopt::optimize::output::before_after(&ev, &outcome.before, &outcome.after)
    );
    if let Some(r) = &outcome.robust {
        println!(
            "robust ({} samples, mean + {}·std): before J {:.6} ± {:.6}, P(infeasible) {:.3}, cost {:.6}; \
             after J {:.6} ± {:.6}, P(infeasible) {:.3}, cost {:.6}",
            r.settings.samples,
            r.settings.k,
            r.before.mean,
            r.before.std,
            r.before.p_infeasible,
            r.before.cost,
            r.after.mean,
            r.after.std,
            r.after.p_infeasible,
            r.after.cost
        );
    }
    if let Some(v) = &outcome.vehicle {
        println!("{}", mountopt::optimize::output::vehicle_table(v));
        for w in &v.warnings {
            eprintln!("warning: {w}");
        }
    }
    println!(
        "{} evaluations in {:.2} s; outputs in {}",
        outcome.result.evaluations,
        outcome.wall_seconds,
        dir.display()
    );
    drop(prepared);
    if outcome.result.interrupted {
        eprintln!(
            "interrupted: best so far written; continue with `mountopt optimize {} --resume {}`",
            file.display(),
            dir.display()
        );
    }
    Ok((outcome.result.interrupted, dir))
}
