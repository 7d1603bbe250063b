//! The optimization run: search settings from the problem and the command line, the
//! run record that ties a checkpoint to its problem and seed, checkpointed search with
//! stop flag and progress, and the result files as named outputs ([`outputs`]; the
//! binary writes them with [`crate::io::write_outputs`]).
//!
//! Files in the output directory: `checkpoint.json` (search state, rewritten every
//! `checkpoint_seconds`, tagged with its run's identity: run hash, seed, budget),
//! `run.json` (hash of the problem file and its catalogues, seed, budget), and at the end
//! `best.toml`, `summary.json`, `history.csv`, `mounts.csv`.
//!
//! A run is [`prepare`]d, then [`run`]: [`Prepared`] holds the directory's [`DirLock`]
//! (a second run on the same directory is refused, [`OptimizeError::Lock`]) and, for a
//! resume, the checked checkpoint. A resume takes seed and budget from `run.json` unless
//! given (then they must be the same), and refuses ([`ResumeError`]) a `run.json` of
//! another problem, and a checkpoint whose tag is not `run.json`'s run or that has no tag
//! (checkpoints of mountopt versions before the tag cannot be resumed). Nothing is written
//! before every check has passed.
//!
//! With `[optimize.vehicle]` ([`super::vehicle`]) the run ends with the full-vehicle step:
//! the design written as the best is then the vehicle-best candidate, and `summary.json`
//! has a `vehicle` section with every candidate's rigid-base and vehicle figures.

use super::evaluator::{Assessment, DesignEvaluator};
use super::output;
use super::robust::{RobustFigures, RobustObjective, RobustSettings};
use super::vehicle::{after_search, VehicleOutcome};
use crate::error::FieldError;
use crate::io::{write_atomic, DirLock, LockError, Output};
use crate::problem::raw::ProblemFile;
use crate::robust::fnv1a64_hex;
use crate::search::{
    resume, search, Checkpoint, CheckpointPolicy, Progress, RunControl, RunTag, SearchConfig,
    SearchError, SearchResult,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

pub use super::setup::{
    DEFAULT_BUDGET, DEFAULT_CHECKPOINT_SECONDS, DEFAULT_PARTICLES, DEFAULT_POLISH,
    DEFAULT_REFINE_FRACTION, DEFAULT_SWARM_FRACTION, NM_SD_TOLERANCE,
    SWARM_ITERATIONS_PER_VARIABLE,
};

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// Bad settings or a resume that does not match (exit code 2).
    #[error("{0}")]
    Input(String),
    /// A setting of the problem is invalid (exit code 2, with the problem file).
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A resume that does not match its directory (exit code 2).
    #[error(transparent)]
    Resume(#[from] ResumeError),
    /// The output directory is in use by another run ([`LockError::Busy`], exit code 2)
    /// or cannot be locked.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// The search engine failed (its message follows in the error chain).
    #[error("search failed")]
    Search(#[from] SearchError),
    /// Writing an output failed.
    #[error("writing `{path}`")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// Why `--resume DIR` refuses (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    /// The directory holds no readable `run.json`.
    #[error("--resume `{}`: cannot read run.json ({source}); is this an optimize output directory?", dir.display())]
    NoRun {
        /// The directory.
        dir: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// `run.json` does not parse.
    #[error("--resume: `{}`: {message}", path.display())]
    BadRecord {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// `run.json` belongs to another problem (file or catalogues changed).
    #[error(
        "--resume `{}`: the checkpoint belongs to a different problem (problem {saved_problem:?}, hash {saved_hash}; this file is {problem:?}, hash {hash})",
        dir.display()
    )]
    OtherProblem {
        /// The directory.
        dir: PathBuf,
        /// Problem name in `run.json`.
        saved_problem: String,
        /// Run hash in `run.json`.
        saved_hash: String,
        /// This problem's name.
        problem: String,
        /// This problem's run hash.
        hash: String,
    },
    /// `--seed` or `--budget` given, and not those of the run.
    #[error(
        "--resume `{}`: the checkpoint was made with seed {saved_seed} and budget {saved_budget}, not seed {seed} and budget {budget}; \
         pass the same --seed and --budget, or neither (a resume takes them from run.json)",
        dir.display()
    )]
    OtherSettings {
        /// The directory.
        dir: PathBuf,
        /// Seed in `run.json`.
        saved_seed: u64,
        /// Budget in `run.json`.
        saved_budget: u64,
        /// Seed asked for.
        seed: u64,
        /// Budget asked for.
        budget: u64,
    },
    /// `checkpoint.json` is missing or unreadable.
    #[error("--resume `{}`: {source}", path.display())]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// The error.
        source: SearchError,
    },
    /// The checkpoint has no run tag: written by an older version.
    #[error(
        "--resume `{}`: the checkpoint does not say which run it belongs to (a checkpoint of an older mountopt version, before checkpoints were tied to their run); it cannot be resumed: start the run again",
        path.display()
    )]
    Untagged {
        /// The file.
        path: PathBuf,
    },
    /// The checkpoint belongs to another run than `run.json` (two runs on one directory).
    #[error(
        "--resume `{}`: the checkpoint belongs to another run than run.json ({what}); it cannot be resumed: start the run again",
        path.display()
    )]
    OtherRun {
        /// The file.
        path: PathBuf,
        /// What differs.
        what: String,
    },
}

/// `run.json`: what a checkpoint belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Problem name.
    pub problem: String,
    /// FNV-1a hash of the problem file's canonical JSON form and its catalogues' parts
    /// ([`run_hash`]).
    pub problem_hash: String,
    /// Root seed.
    pub seed: u64,
    /// Evaluation budget.
    pub budget: u64,
    /// mountopt version.
    pub version: String,
}

/// Stable fingerprint of a problem file (canonical JSON of the parsed file).
pub fn problem_hash(file: &ProblemFile) -> String {
    fnv1a64_hex(serde_json::to_string(file).unwrap_or_default().as_bytes())
}

/// Fingerprint of everything a run depends on: the problem file and the contents of the
/// supplier catalogues it reads (a changed catalogue changes the design space).
pub fn run_hash(ev: &DesignEvaluator) -> String {
    let mut text = ev.source.identity_json();
    for c in ev.space.catalogues.iter().flatten() {
        text.push('\n');
        text.push_str(&serde_json::to_string(&c.parts).unwrap_or_default());
    }
    fnv1a64_hex(text.as_bytes())
}

/// The search settings: `[optimize.solver]` of the problem, then the command line's
/// `seed` and `budget` if given.
pub fn search_config(
    ev: &DesignEvaluator,
    seed: Option<u64>,
    budget: Option<u64>,
) -> Result<SearchConfig, FieldError> {
    super::setup::search_config(&ev.search, ev.space.dim(), seed, budget)
}

/// Checkpoint interval of a problem, seconds.
pub fn checkpoint_seconds(ev: &DesignEvaluator) -> f64 {
    super::setup::checkpoint_seconds(&ev.search)
}

/// A finished (or interrupted) run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// What the engine returned.
    pub result: SearchResult,
    /// The nominal design.
    pub before: Assessment,
    /// The best design, re-assessed with the scalar solver (with `[optimize.vehicle]`:
    /// the vehicle-best candidate).
    pub after: Assessment,
    /// Wall time of this process's part of the run, s.
    pub wall_seconds: f64,
    /// Settings used.
    pub config: SearchConfig,
    /// Whether this run continued a checkpoint.
    pub resumed: bool,
    /// Robust figures of the nominal and the best design (robust optimization only).
    pub robust: Option<RobustOutcome>,
    /// The full-vehicle step (`[optimize.vehicle]` only).
    pub vehicle: Option<VehicleOutcome>,
}

/// The robust figures of a robust-optimization run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RobustOutcome {
    /// Settings.
    pub settings: RobustSettings,
    /// The nominal design over the sample set.
    pub before: RobustFigures,
    /// The best design over the sample set.
    pub after: RobustFigures,
}

/// The robust objective of a problem with `[optimize.robust]` (and `[tolerance]`), if any.
pub fn robust_objective(ev: &DesignEvaluator) -> Result<Option<RobustObjective>, FieldError> {
    match (ev.robust, &ev.tolerances) {
        (Some(settings), Some(tolerances)) => {
            RobustObjective::new(ev.clone(), settings, tolerances).map(Some)
        }
        _ => Ok(None),
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OptimizeError + '_ {
    move |source| OptimizeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A run ready to start: its directory locked, its settings resolved, and for a resume
/// the checked checkpoint. Keep it until the outputs are written: dropping it releases
/// the directory.
#[derive(Debug)]
pub struct Prepared {
    lock: DirLock,
    config: SearchConfig,
    record: RunRecord,
    checkpoint: Option<Checkpoint>,
}

impl Prepared {
    /// The search settings (for a resume: the checkpointed run's).
    pub fn config(&self) -> &SearchConfig {
        &self.config
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        self.lock.dir()
    }

    /// Whether this run continues a checkpoint.
    pub fn resumes(&self) -> bool {
        self.checkpoint.is_some()
    }
}

impl RunRecord {
    fn tag(&self) -> RunTag {
        RunTag {
            problem_hash: self.problem_hash.clone(),
            seed: self.seed,
            budget: self.budget,
        }
    }
}

fn record(ev: &DesignEvaluator, seed: u64, budget: u64) -> RunRecord {
    RunRecord {
        problem: ev.problem.name.clone(),
        problem_hash: run_hash(ev),
        seed,
        budget,
        version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// Lock `dir` and resolve the run: a new run with `seed` and `budget` (else the
/// problem's), or with `resume` the run checkpointed in `dir`, its seed and budget from
/// `run.json` unless given (see the module docs for the checks). Writes nothing but the
/// lock file (removed again when the [`Prepared`] is dropped).
pub fn prepare(
    ev: &DesignEvaluator,
    dir: &Path,
    resume_run: bool,
    seed: Option<u64>,
    budget: Option<u64>,
) -> Result<Prepared, OptimizeError> {
    if !resume_run {
        let config = search_config(ev, seed, budget)?;
        let record = record(ev, config.seed(), config.budget());
        let lock = DirLock::acquire(dir)?;
        return Ok(Prepared {
            lock,
            config,
            record,
            checkpoint: None,
        });
    }
    let rec_path = dir.join("run.json");
    if !dir.is_dir() {
        return Err(ResumeError::NoRun {
            dir: dir.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such directory"),
        }
        .into());
    }
    let lock = DirLock::acquire(dir)?;
    let text = std::fs::read_to_string(&rec_path).map_err(|source| ResumeError::NoRun {
        dir: dir.to_path_buf(),
        source,
    })?;
    let saved: RunRecord = serde_json::from_str(&text).map_err(|e| ResumeError::BadRecord {
        path: rec_path.clone(),
        message: e.to_string(),
    })?;
    let hash = run_hash(ev);
    if saved.problem_hash != hash {
        return Err(ResumeError::OtherProblem {
            dir: dir.to_path_buf(),
            saved_problem: saved.problem,
            saved_hash: saved.problem_hash,
            problem: ev.problem.name.clone(),
            hash,
        }
        .into());
    }
    let (s, b) = (seed.unwrap_or(saved.seed), budget.unwrap_or(saved.budget));
    if (s, b) != (saved.seed, saved.budget) {
        return Err(ResumeError::OtherSettings {
            dir: dir.to_path_buf(),
            saved_seed: saved.seed,
            saved_budget: saved.budget,
            seed: s,
            budget: b,
        }
        .into());
    }
    let config = search_config(ev, Some(s), Some(b))?;
    let record = record(ev, s, b);
    let ck_path = dir.join("checkpoint.json");
    let checkpoint = Checkpoint::load(&ck_path).map_err(|source| ResumeError::Checkpoint {
        path: ck_path.clone(),
        source,
    })?;
    check_checkpoint(&checkpoint, &record, &config, &ck_path)?;
    Ok(Prepared {
        lock,
        config,
        record,
        checkpoint: Some(checkpoint),
    })
}

/// The checkpoint must be tagged with `run.json`'s run and hold its search settings.
fn check_checkpoint(
    ck: &Checkpoint,
    record: &RunRecord,
    config: &SearchConfig,
    path: &Path,
) -> Result<(), ResumeError> {
    let tag = ck.run().ok_or_else(|| ResumeError::Untagged {
        path: path.to_path_buf(),
    })?;
    let want = record.tag();
    let mut what = Vec::new();
    if tag.problem_hash != want.problem_hash {
        what.push(format!(
            "problem hash {} in the checkpoint, {} in run.json",
            tag.problem_hash, want.problem_hash
        ));
    }
    if tag.seed != want.seed {
        what.push(format!(
            "seed {} in the checkpoint, seed {} in run.json",
            tag.seed, want.seed
        ));
    }
    if tag.budget != want.budget {
        what.push(format!(
            "budget {} in the checkpoint, budget {} in run.json",
            tag.budget, want.budget
        ));
    }
    if what.is_empty() && ck.config() != config {
        what.push("its search settings are not the problem's".into());
    }
    if what.is_empty() {
        Ok(())
    } else {
        Err(ResumeError::OtherRun {
            path: path.to_path_buf(),
            what: what.join("; "),
        })
    }
}

/// Run (or resume) the search, checkpointing into `dir`: [`prepare`] with the seed and
/// budget of `config`, then [`run`]. The directory's lock is released on return; a
/// caller that writes the outputs into `dir` afterwards should use the two steps.
pub fn optimize(
    ev: &DesignEvaluator,
    robust_obj: Option<&RobustObjective>,
    config: SearchConfig,
    dir: &Path,
    resume_run: bool,
    stop: Option<&AtomicBool>,
    progress: Option<&mut dyn Progress>,
) -> Result<Outcome, OptimizeError> {
    let mut p = prepare(
        ev,
        dir,
        resume_run,
        Some(config.seed()),
        Some(config.budget()),
    )?;
    if !resume_run {
        p.config = config;
    }
    run(ev, robust_obj, &mut p, stop, progress)
}

/// Run the prepared search: write `run.json`, search (or resume) with checkpoints tagged
/// with the run, and assess the result. `prepared` keeps the directory locked.
pub fn run(
    ev: &DesignEvaluator,
    robust_obj: Option<&RobustObjective>,
    prepared: &mut Prepared,
    stop: Option<&AtomicBool>,
    progress: Option<&mut dyn Progress>,
) -> Result<Outcome, OptimizeError> {
    let dir = prepared.dir().to_path_buf();
    let config = prepared.config.clone();
    let record = &prepared.record;
    let ck_path = dir.join("checkpoint.json");
    let rec_path = dir.join("run.json");
    let checkpoint = prepared.checkpoint.take();
    let rec_json = serde_json::to_string_pretty(record).unwrap_or_default();
    write_atomic(&rec_path, rec_json.as_bytes()).map_err(io_err(&rec_path))?;

    let policy = CheckpointPolicy::new(&ck_path)
        .with_every_seconds(checkpoint_seconds(ev))?
        .with_run(record.tag());
    let mut control = RunControl::new().with_checkpoint(policy);
    if let Some(s) = stop {
        control = control.with_stop(s);
    }
    if let Some(p) = progress {
        control = control.with_progress(p);
    }
    let start = Instant::now();
    let resumed = checkpoint.is_some();
    let result = match (checkpoint, robust_obj) {
        (Some(c), None) => resume(ev, c, &mut control)?,
        (None, None) => search(ev, config.clone(), &mut control)?,
        (Some(c), Some(r)) => resume(r, c, &mut control)?,
        (None, Some(r)) => search(r, config.clone(), &mut control)?,
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    let nominal = ev.space.nominal_coordinates();
    let before = ev.assess(&nominal);
    // A run stopped before its first evaluation has no best point (NaN): the best design
    // known is then the nominal one, and the outputs say so in numbers, not nulls.
    let after = if result.best_point.iter().all(|x| x.is_finite()) {
        ev.assess(&result.best_point)
    } else {
        before.clone()
    };
    let robust = robust_obj.map(|r| RobustOutcome {
        settings: r.settings,
        before: r.figures(&before.u),
        after: r.figures(&after.u),
    });
    let (vehicle, after) = match ev.vehicle() {
        Some(step) => {
            let (v, chosen) =
                after_search(ev, step, &result, &before, &after, config.polish_distinct());
            (Some(v), chosen)
        }
        None => (None, after),
    };
    // The vehicle step is part of the run's wall time.
    let wall_seconds = if vehicle.is_some() {
        start.elapsed().as_secs_f64()
    } else {
        wall_seconds
    };
    Ok(Outcome {
        result,
        before,
        after,
        wall_seconds,
        config,
        resumed,
        robust,
        vehicle,
    })
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary<'a> {
    /// Problem name.
    pub problem: &'a str,
    /// mountopt version.
    pub version: &'static str,
    /// Root seed.
    pub seed: u64,
    /// Objective of the best design (scalar re-assessment).
    pub objective: f64,
    /// Its terms.
    pub terms: crate::objective::Terms,
    /// Its constraint violations and feasibility.
    pub violations: crate::objective::Violations,
    /// The nominal design's objective and terms.
    pub nominal: crate::objective::Terms,
    /// Best design's frequencies, Hz.
    pub frequencies_hz: [f64; 6],
    /// Nominal frequencies, Hz.
    pub nominal_frequencies_hz: [f64; 6],
    /// Evaluations used.
    pub evaluations: u64,
    /// Budget.
    pub budget: u64,
    /// Wall time of the last process, s.
    pub wall_seconds: f64,
    /// The run continued a checkpoint.
    pub resumed: bool,
    /// The run was stopped before its end (best so far).
    pub interrupted: bool,
    /// Solver settings.
    pub solver: &'a SearchConfig,
    /// Design variables at the optimum (file units), by label.
    pub variables: Vec<(String, f64)>,
    /// Best point in normalised coordinates.
    pub best_point: &'a [f64],
    /// Phases of the search.
    pub phases: &'a [crate::search::PhaseInfo],
    /// Robust figures (robust optimization only): the objective above is then the
    /// nominal one of the best robust design.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustOutcome>,
    /// The full-vehicle step (`[optimize.vehicle]` only): settings, the nominal design and
    /// the candidates with their rigid-base and vehicle figures (Hz, %, objective terms),
    /// vehicle-best first (that is the design above and in `best.toml`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<&'a VehicleOutcome>,
}

/// The result files of a run: `best.toml`, `summary.json`, `history.csv` and
/// `mounts.csv`, for [`crate::io::write_outputs`] (the run itself keeps `run.json` and
/// `checkpoint.json` up to date as it goes).
pub fn outputs(ev: &DesignEvaluator, o: &Outcome) -> Result<Vec<Output>, OptimizeError> {
    let note = format!(
        "best layout of mountopt optimize (seed {}, J = {:.6}{})",
        o.config.seed(),
        o.after.terms.total,
        if o.result.interrupted {
            ", interrupted run"
        } else {
            ""
        }
    );
    let note = match &o.vehicle {
        Some(v) => format!(
            "{note}; full vehicle (stage {}, {} frame, evaluate = \"{}\"): J = {:.6}",
            v.settings.stage,
            v.settings.frame,
            v.settings.evaluate.name(),
            v.candidates
                .first()
                .map_or(f64::NAN, |c| c.vehicle.terms.total)
        ),
        None => note,
    };
    let best = super::best_toml::best_toml(ev, &o.after, &note).map_err(OptimizeError::Input)?;
    let summary = Summary {
        problem: &ev.problem.name,
        version: env!("CARGO_PKG_VERSION"),
        seed: o.config.seed(),
        objective: o.after.terms.total,
        terms: o.after.terms,
        violations: o.after.violations,
        nominal: o.before.terms,
        frequencies_hz: o.after.modal.frequencies_hz.into(),
        nominal_frequencies_hz: o.before.modal.frequencies_hz.into(),
        evaluations: o.result.evaluations,
        budget: o.config.budget(),
        wall_seconds: o.wall_seconds,
        resumed: o.resumed,
        interrupted: o.result.interrupted,
        solver: &o.config,
        variables: ev.variable_values(&o.after.u),
        best_point: &o.after.u,
        phases: &o.result.phases,
        robust: o.robust,
        vehicle: o.vehicle.as_ref(),
    };
    // Output::json refuses a non-finite number (crate::finite), naming its key.
    let summary_json = Output::json("summary.json", &summary)
        .map_err(|e| OptimizeError::Input(format!("the results are not finite: {e}")))?;
    let spec = crate::spec::build(&output::spec_input(ev, &o.after))
        .map_err(|e| OptimizeError::Input(format!("spec: {e}")))?;
    let spec_files = crate::spec::outputs_in("spec", &spec)
        .map_err(|e| OptimizeError::Input(format!("spec: {e}")))?;
    Ok([
        Output::new("best.toml", best),
        summary_json,
        Output::new(
            "history.csv",
            output::history_csv(&o.result.history)
                .map_err(|e| OptimizeError::Input(format!("history.csv: {e}")))?,
        ),
        Output::new(
            "mounts.csv",
            output::mounts_csv(ev, &o.after)
                .map_err(|e| OptimizeError::Input(format!("mounts.csv: {e}")))?,
        ),
    ]
    .into_iter()
    .chain(spec_files)
    .collect())
}
