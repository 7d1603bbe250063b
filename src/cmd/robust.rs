//! `mountopt robust FILE [--samples N] [--method mc|lhs] [--seed S] [--shard I/N] [--out DIR] [--keep-samples]`
//! and `mountopt merge DIR... --out DIR`.

use super::{check_out_dir, InputError};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use mountopt::error::ProblemError;
use mountopt::io::{write_atomic_with, write_outputs, DirLock, LockError};
use mountopt::robust::{Method, Shard};
use mountopt::tolerance::run::{self, Overrides, RunOutcome, ToleranceRun, ToleranceRunError};
use mountopt::tolerance::sweep::summary_table;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// The library's error with the binary's exit code: bad input is an [`InputError`].
fn input(file: &Path, e: ToleranceRunError) -> anyhow::Error {
    match e {
        ToleranceRunError::Field(error) => InputError::Problem(ProblemError::Invalid {
            path: file.to_path_buf(),
            error,
        })
        .into(),
        // The sweep's errors come from the `[tolerance]` section's samples.
        e @ ToleranceRunError::Sweep(_) => InputError::Argument(format!(
            "problem file `{}`: `tolerance`: {e}",
            file.display()
        ))
        .into(),
        e @ ToleranceRunError::Input(_) => {
            InputError::Argument(format!("problem file `{}`: {e}", file.display())).into()
        }
        e => e.into(),
    }
}

/// Lock an output directory for this run: another run on it is an [`InputError`].
fn lock(dir: &Path) -> anyhow::Result<DirLock> {
    DirLock::acquire(dir).map_err(|e| match e {
        e @ LockError::Busy { .. } => InputError::Argument(e.to_string()).into(),
        e => e.into(),
    })
}

fn write_run(dir: &Path, o: &RunOutcome) -> anyhow::Result<()> {
    write_outputs(dir, &run::outputs(o)?)?;
    Ok(())
}

/// Options of `mountopt robust`.
pub struct RobustArgs<'a> {
    /// Problem file.
    pub file: &'a Path,
    /// Sample count.
    pub samples: Option<u64>,
    /// Method.
    pub method: Option<&'a str>,
    /// Seed.
    pub seed: Option<u64>,
    /// Shard `I/N`.
    pub shard: Option<&'a str>,
    /// Output directory.
    pub out: Option<&'a Path>,
    /// Write every sample to samples.csv.
    pub keep_samples: bool,
    /// No progress output.
    pub quiet: bool,
}

/// Run a tolerance sweep (or one shard of it). Returns whether it was interrupted, and the
/// output directory.
pub fn robust(a: &RobustArgs) -> anyhow::Result<(bool, PathBuf)> {
    check_out_dir(a.out)?;
    let shard: Shard = match a.shard {
        Some(s) => s.parse().map_err(|e| {
            InputError::Argument(format!(
                "--shard {s:?}: {e}; shards count from 0, as SLURM_ARRAY_TASK_ID"
            ))
        })?,
        None => Shard::WHOLE,
    };
    let method = a
        .method
        .map(|m| {
            m.parse::<Method>()
                .map_err(|e| InputError::Argument(format!("--method {m:?}: {e}")))
        })
        .transpose()?;
    let problem = mountopt::problem::load(a.file).map_err(InputError::Problem)?;
    let cli = Overrides {
        samples: a.samples,
        seed: a.seed,
        method,
    };
    let job = ToleranceRun::new(&problem, cli, shard).map_err(|e| input(a.file, e))?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let dir: PathBuf = match a.out {
        Some(d) => d.to_path_buf(),
        None => Path::new("results").join(format!("{}-robust", problem.name)),
    };
    // Held until the files are written: two runs never mix their files in one directory.
    let _lock = lock(&dir)?;
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    let range = job.range();
    let bar = (!a.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(range.end - range.start);
        b.set_style(
            ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30} {pos}/{len} samples ({per_sec}, ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    });
    let progress = |done: u64, _total: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let start = std::time::Instant::now();
    let outcome = job
        .run(Some(&progress), Some(&STOP))
        .map_err(|e| input(a.file, e))?;
    let secs = start.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    write_run(&dir, &outcome)?;
    if a.keep_samples {
        let path = dir.join("samples.csv");
        write_atomic_with(&path, |w| {
            job.write_samples(w).map_err(std::io::Error::other)
        })
        .with_context(|| format!("writing {}", path.display()))?;
    }
    if !outcome.partial.complete {
        eprintln!(
            "interrupted: partial statistics of the samples done so far are in {}",
            dir.display()
        );
        return Ok((true, dir));
    }
    let samples = job.spec.sampling.samples;
    match &outcome.report {
        Some(r) => print!("{}", summary_table(r)),
        None => println!(
            "shard {}/{}: samples {}..{} of {} done; merge the shard directories with `mountopt merge`",
            shard.index, shard.count, range.start, range.end, samples
        ),
    }
    let n = range.end - range.start;
    println!(
        "{n} samples in {secs:.2} s ({:.0} samples/s); outputs in {}",
        n as f64 / secs.max(1e-9),
        dir.display()
    );
    Ok((false, dir))
}

/// Merge shard directories into one result.
pub fn merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    check_out_dir(Some(out))?;
    let _lock = lock(out)?;
    let merged = run::merge(dirs).map_err(|e| match e {
        ToleranceRunError::Input(m) => InputError::Argument(m).into(),
        e => anyhow::Error::new(e),
    })?;
    write_run(out, &merged)?;
    if let Some(r) = &merged.report {
        print!("{}", summary_table(r));
    }
    println!("merged {} shards into {}", dirs.len(), out.display());
    Ok(())
}
