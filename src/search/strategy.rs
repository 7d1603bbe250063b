//! The default search strategy: multi-start SPSO-2011, then bounded Nelder–Mead polish.
//!
//! Budget `B` objective evaluations, split as follows:
//!
//! 1. **Swarm phase** (`⌈swarm_fraction·B⌉` evaluations, at least one swarm
//!    initialisation): swarms are run one after the other; swarm `r` (restart index,
//!    from 0) draws from its own ChaCha8 stream `(seed, r)`. A swarm ends when it
//!    stagnates ([`super::spso`]), or when the swarm phase cannot pay for another whole
//!    iteration (`S` evaluations); then the next restart starts, up to `max_restarts`.
//!    From each finished swarm, the best `polish_count` mutually distinct personal
//!    bests become candidates.
//! 2. **Polish phase** (the rest): the best `polish_count` candidates that are mutually
//!    at least `polish_distinct` apart (L∞ norm, box units) are polished in order of
//!    cost by Nelder–Mead in the box transform ([`super::nelder_mead`]). Each gets the
//!    remaining budget divided by the number of candidates left; a polish ends when its
//!    simplex converges (cost standard deviation below `nm_sd_tolerance`) or when one
//!    more iteration (worst case `n + 2` evaluations) would exceed its share.
//!
//! The evaluation count never exceeds `B`: every iteration is only started when its
//! worst-case cost fits.
//!
//! Between two iterations the strategy checks the stop flag, reports progress and,
//! if due, writes a [`Checkpoint`]. The solvers are driven through argmin's
//! [`Solver`] interface the way argmin's `Executor` does it (`init`, then repeatedly
//! `terminate_internal` → `next_iter` → `update` → `increment_iter`); the `Executor`
//! itself cannot pause between iterations, which checkpoints and the stop flag need.
//!
//! Everything random descends from `seed`, and every evaluation is bit-deterministic
//! ([`super::objective`]), so a search is reproducible bit for bit, across thread
//! counts and across checkpoint/resume.

use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use argmin::core::{PopulationState, Problem, Solver, State, TerminationStatus};
use serde::{Deserialize, Serialize};

use super::checkpoint::{nm_state_json, population_state_json, Checkpoint, CheckpointPolicy};
use super::nelder_mead::{box_nelder_mead, to_box_point, BoxCost, BoxNelderMead, NmState};
use super::objective::{BatchObjective, Evaluator, DEFAULT_CHUNK, DEFAULT_PENALTY};
use super::spso::{Spso, SpsoConfig};
use super::SearchError;

fn invalid(field: &'static str, reason: String) -> SearchError {
    SearchError::InvalidConfig { field, reason }
}

/// Settings of the search. Build with [`SearchConfig::default`] and the validating
/// `with_*` setters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchConfig {
    seed: u64,
    budget: u64,
    swarm: SpsoConfig,
    swarm_fraction: f64,
    max_restarts: u64,
    polish_count: usize,
    polish_distinct: f64,
    nm_step: f64,
    nm_sd_tolerance: f64,
    chunk: usize,
    penalty: f64,
    #[serde(default = "default_rounds")]
    rounds: bool,
    #[serde(default = "default_swarm_iterations")]
    swarm_iterations: u64,
    #[serde(default)]
    refine_fraction: f64,
}

fn default_swarm_iterations() -> u64 {
    u64::MAX
}

fn default_rounds() -> bool {
    true
}

impl Default for SearchConfig {
    /// seed 0; budget 100 000 evaluations; [`SpsoConfig::default`] (40 particles);
    /// swarm fraction 0.8; at most 1000 restarts; polish 3 candidates at least 0.05
    /// apart; Nelder–Mead step 0.05 (t units), sd tolerance 1e-12; chunk 64 points;
    /// penalty 1e30.
    fn default() -> Self {
        Self {
            seed: 0,
            budget: 100_000,
            swarm: SpsoConfig::default(),
            swarm_fraction: 0.8,
            max_restarts: 1000,
            polish_count: 3,
            polish_distinct: 0.05,
            nm_step: 0.05,
            nm_sd_tolerance: 1e-12,
            chunk: DEFAULT_CHUNK,
            penalty: DEFAULT_PENALTY,
            rounds: true,
            swarm_iterations: u64::MAX,
            refine_fraction: 0.0,
        }
    }
}

impl SearchConfig {
    /// Whether to repeat rounds (swarms, then polish) while the budget lasts (default
    /// true); with `false` the run ends after the first polish phase.
    pub fn with_rounds(mut self, rounds: bool) -> Self {
        self.rounds = rounds;
        self
    }
    /// Whether rounds repeat.
    pub fn rounds(&self) -> bool {
        self.rounds
    }
    /// End each swarm after at most this many iterations (default: no limit; swarms end
    /// by stagnation or budget).
    pub fn with_swarm_iterations(mut self, n: u64) -> Result<Self, SearchError> {
        if n == 0 {
            return Err(invalid("swarm_iterations", "must be at least 1".into()));
        }
        self.swarm_iterations = n;
        Ok(self)
    }
    /// Share of the budget kept for the final refinement (Nelder–Mead restarted from the
    /// overall best while it improves; default 0 = none).
    pub fn with_refine_fraction(mut self, f: f64) -> Result<Self, SearchError> {
        if !(0.0..1.0).contains(&f) {
            return Err(invalid(
                "refine_fraction",
                format!("must be in [0, 1), got {f}"),
            ));
        }
        self.refine_fraction = f;
        Ok(self)
    }
    /// Budget share of the final refinement.
    pub fn refine_fraction(&self) -> f64 {
        self.refine_fraction
    }
    /// Iteration cap of one swarm.
    pub fn swarm_iterations(&self) -> u64 {
        self.swarm_iterations
    }
    /// Root seed of every random stream.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Total objective evaluations (≥ 1; at run time also ≥ the swarm size).
    pub fn with_budget(mut self, budget: u64) -> Result<Self, SearchError> {
        if budget == 0 {
            return Err(invalid("budget", "must be at least 1".into()));
        }
        self.budget = budget;
        Ok(self)
    }
    /// Swarm settings (validated).
    pub fn with_swarm(mut self, swarm: SpsoConfig) -> Result<Self, SearchError> {
        swarm.validate()?;
        self.swarm = swarm;
        Ok(self)
    }
    /// Number of particles per swarm (≥ 2).
    pub fn with_swarm_size(self, size: usize) -> Result<Self, SearchError> {
        let swarm = SpsoConfig {
            swarm_size: size,
            ..self.swarm.clone()
        };
        self.with_swarm(swarm)
    }
    /// Fraction of the budget for the swarm phase, in (0, 1].
    pub fn with_swarm_fraction(mut self, f: f64) -> Result<Self, SearchError> {
        if !(f > 0.0 && f <= 1.0) {
            return Err(invalid(
                "swarm_fraction",
                format!("must be in (0,1], got {f}"),
            ));
        }
        self.swarm_fraction = f;
        Ok(self)
    }
    /// Maximum number of swarms (≥ 1).
    pub fn with_max_restarts(mut self, n: u64) -> Result<Self, SearchError> {
        if n == 0 {
            return Err(invalid("max_restarts", "must be at least 1".into()));
        }
        self.max_restarts = n;
        Ok(self)
    }
    /// Number of candidates polished by Nelder–Mead (0 disables the polish).
    pub fn with_polish_count(mut self, n: usize) -> Result<Self, SearchError> {
        self.polish_count = n;
        Ok(self)
    }
    /// Minimum L∞ distance (box units, ≥ 0) between polished candidates.
    pub fn with_polish_distinct(mut self, d: f64) -> Result<Self, SearchError> {
        if !(d.is_finite() && d >= 0.0) {
            return Err(invalid("polish_distinct", format!("must be >= 0, got {d}")));
        }
        self.polish_distinct = d;
        Ok(self)
    }
    /// Initial Nelder–Mead simplex edge, t units (> 0).
    pub fn with_nm_step(mut self, h: f64) -> Result<Self, SearchError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(invalid("nm_step", format!("must be > 0, got {h}")));
        }
        self.nm_step = h;
        Ok(self)
    }
    /// Nelder–Mead stops when the standard deviation of the simplex costs is below this (≥ 0, cost units).
    pub fn with_nm_sd_tolerance(mut self, tol: f64) -> Result<Self, SearchError> {
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(invalid(
                "nm_sd_tolerance",
                format!("must be >= 0, got {tol}"),
            ));
        }
        self.nm_sd_tolerance = tol;
        Ok(self)
    }
    /// Points per rayon task (≥ 1). Does not change results, only speed.
    pub fn with_chunk(mut self, chunk: usize) -> Result<Self, SearchError> {
        if chunk == 0 {
            return Err(invalid("chunk", "must be at least 1".into()));
        }
        self.chunk = chunk;
        Ok(self)
    }
    /// Finite cost given to non-finite objective values (cost units).
    pub fn with_penalty(mut self, penalty: f64) -> Result<Self, SearchError> {
        if !penalty.is_finite() {
            return Err(invalid("penalty", format!("must be finite, got {penalty}")));
        }
        self.penalty = penalty;
        Ok(self)
    }

    /// Root seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Total evaluation budget.
    pub fn budget(&self) -> u64 {
        self.budget
    }
    /// Swarm settings.
    pub fn swarm(&self) -> &SpsoConfig {
        &self.swarm
    }
    /// Fraction of the budget for the swarm phase.
    pub fn swarm_fraction(&self) -> f64 {
        self.swarm_fraction
    }
    /// Maximum number of swarms.
    pub fn max_restarts(&self) -> u64 {
        self.max_restarts
    }
    /// Number of polished candidates.
    pub fn polish_count(&self) -> usize {
        self.polish_count
    }
    /// Minimum distance between polished candidates (box units, L∞).
    pub fn polish_distinct(&self) -> f64 {
        self.polish_distinct
    }
    /// Nelder–Mead initial step (t units).
    pub fn nm_step(&self) -> f64 {
        self.nm_step
    }
    /// Nelder–Mead cost standard-deviation tolerance.
    pub fn nm_sd_tolerance(&self) -> f64 {
        self.nm_sd_tolerance
    }
    /// Points per rayon task.
    pub fn chunk(&self) -> usize {
        self.chunk
    }
    /// Penalty for non-finite values.
    pub fn penalty(&self) -> f64 {
        self.penalty
    }

    /// Evaluations reserved for the swarm phase: `⌈swarm_fraction·budget⌉`, at least one
    /// swarm initialisation, at most the budget.
    pub fn swarm_budget(&self) -> u64 {
        let s = self.swarm.swarm_size as u64;
        ((self.swarm_fraction * self.budget as f64).ceil() as u64)
            .max(s)
            .min(self.budget)
    }

    /// Checks every field (as the setters do, so that a deserialised configuration is
    /// checked too) and the cross-field constraint budget ≥ swarm size.
    pub fn validate(&self) -> Result<(), SearchError> {
        self.clone()
            .with_budget(self.budget)?
            .with_swarm(self.swarm.clone())?
            .with_swarm_fraction(self.swarm_fraction)?
            .with_max_restarts(self.max_restarts)?
            .with_polish_count(self.polish_count)?
            .with_polish_distinct(self.polish_distinct)?
            .with_nm_step(self.nm_step)?
            .with_nm_sd_tolerance(self.nm_sd_tolerance)?
            .with_chunk(self.chunk)?
            .with_penalty(self.penalty)?;
        if self.budget < self.swarm.swarm_size as u64 {
            return Err(invalid(
                "budget",
                format!(
                    "budget {} is smaller than one swarm initialisation ({} evaluations)",
                    self.budget, self.swarm.swarm_size
                ),
            ));
        }
        Ok(())
    }
}

/// A phase of the strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PhaseKind {
    /// Swarm number `restart` (from 0).
    Swarm {
        /// Restart index, also the swarm's RNG stream number.
        restart: u64,
    },
    /// Nelder–Mead polish of candidate number `candidate` (from 0, best first).
    Polish {
        /// Candidate index in the polish queue.
        candidate: usize,
    },
}

impl PhaseKind {
    /// `"swarm"` or `"polish"`.
    pub fn name(&self) -> &'static str {
        match self {
            PhaseKind::Swarm { .. } => "swarm",
            PhaseKind::Polish { .. } => "polish",
        }
    }
}

impl fmt::Display for PhaseKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PhaseKind::Swarm { restart } => write!(f, "swarm #{restart}"),
            PhaseKind::Polish { candidate } => write!(f, "polish #{candidate}"),
        }
    }
}

/// Why a phase ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PhaseEnd {
    /// The swarm stopped improving.
    Stagnated,
    /// The Nelder–Mead simplex converged.
    Converged,
    /// Its share of the budget could not pay for another iteration.
    BudgetExhausted,
    /// The swarm reached its iteration cap.
    IterationLimit,
    /// The run was stopped during this phase (only in results of interrupted runs).
    Interrupted,
}

/// Summary of one phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseInfo {
    /// Which phase.
    pub kind: PhaseKind,
    /// Objective evaluations it used.
    pub evaluations: u64,
    /// Solver iterations it ran (initialisation not counted).
    pub iterations: u64,
    /// Best cost it found.
    pub best_cost: f64,
    /// Where (box coordinates).
    pub best_point: Vec<f64>,
    /// Why it ended.
    pub end: PhaseEnd,
}

/// One history row: the overall best cost after `evaluations` evaluations, written
/// whenever the overall best improves.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HistoryRow {
    /// Evaluations done when the improvement was found.
    pub evaluations: u64,
    /// New best cost.
    pub best_cost: f64,
}

/// Outcome of a search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchResult {
    /// Best point found, box coordinates `u ∈ [0,1]ⁿ` (all NaN if the run was stopped
    /// before its first evaluation).
    pub best_point: Vec<f64>,
    /// Its (sanitised) cost (NaN if nothing was evaluated).
    pub best_cost: f64,
    /// Objective evaluations used (≤ budget).
    pub evaluations: u64,
    /// Strategy iterations (swarm iterations, Nelder–Mead iterations and initialisations).
    pub iterations: u64,
    /// The stop flag ended the run before the budget or the strategy did.
    pub interrupted: bool,
    /// Phases in the order they ran (the current one last, if interrupted).
    pub phases: Vec<PhaseInfo>,
    /// Improvements of the overall best, in order.
    pub history: Vec<HistoryRow>,
}

/// What a progress observer is told after every strategy iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgressInfo {
    /// Current phase.
    pub phase: PhaseKind,
    /// Evaluations so far.
    pub evaluations: u64,
    /// Total budget.
    pub budget: u64,
    /// Strategy iterations so far.
    pub iterations: u64,
    /// Best cost so far.
    pub best_cost: f64,
    /// `evaluations / budget`, in `[0, 1]`.
    pub done_fraction: f64,
}

/// Receives progress reports (for a CLI progress bar or log); the library never prints.
pub trait Progress {
    /// Called after every strategy iteration.
    fn update(&mut self, info: &ProgressInfo);
}

impl<F: FnMut(&ProgressInfo)> Progress for F {
    fn update(&mut self, info: &ProgressInfo) {
        self(info)
    }
}

/// Run-time controls that do not change results: stop flag, progress, checkpoints.
#[derive(Default)]
pub struct RunControl<'a> {
    stop: Option<&'a AtomicBool>,
    progress: Option<&'a mut dyn Progress>,
    checkpoint: Option<CheckpointPolicy>,
}

impl<'a> RunControl<'a> {
    /// No stop flag, no progress, no checkpoints.
    pub fn new() -> Self {
        Self::default()
    }
    /// The run stops (interrupted) at the first iteration boundary after `flag` becomes true.
    pub fn with_stop(mut self, flag: &'a AtomicBool) -> Self {
        self.stop = Some(flag);
        self
    }
    /// Reports progress after every iteration.
    pub fn with_progress(mut self, progress: &'a mut dyn Progress) -> Self {
        self.progress = Some(progress);
        self
    }
    /// Writes checkpoints according to `policy`.
    pub fn with_checkpoint(mut self, policy: CheckpointPolicy) -> Self {
        self.checkpoint = Some(policy);
        self
    }
}

/// A point and its cost (box coordinates).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Candidate {
    pub(crate) point: Vec<f64>,
    pub(crate) cost: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SwarmRun {
    solver: Spso,
    #[serde(with = "population_state_json")]
    state: PopulationState<Vec<f64>, f64>,
    evaluations: u64,
    iterations: u64,
}

#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct PolishRun {
    solver: BoxNelderMead,
    #[serde(with = "nm_state_json")]
    state: NmState,
    evaluations: u64,
    iterations: u64,
    /// Evaluations this polish may use.
    allowance: u64,
}

#[derive(Clone, Serialize, Deserialize)]
pub(crate) enum Phase {
    Swarm {
        restart: u64,
        run: Option<Box<SwarmRun>>,
    },
    Polish {
        queue: Vec<Candidate>,
        index: usize,
        run: Option<Box<PolishRun>>,
    },
    Done,
}

/// Everything a checkpoint stores (see [`Checkpoint`]).
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct SearchState {
    pub(crate) config: SearchConfig,
    pub(crate) dim: usize,
    pub(crate) evaluations: u64,
    pub(crate) iterations: u64,
    swarm_evaluations: u64,
    /// Round number (a round = swarms, then their polish); rounds repeat while the
    /// budget lasts.
    round: u64,
    /// Evaluation count at which the current round's swarm share ends.
    swarm_limit: u64,
    /// Restart index of the next swarm.
    next_restart: u64,
    /// In the final refinement (Nelder–Mead restarts from the overall best).
    #[serde(default)]
    refining: bool,
    /// Best cost when the current refinement polish started.
    #[serde(default)]
    refine_from: f64,
    best: Option<Candidate>,
    history: Vec<HistoryRow>,
    phases: Vec<PhaseInfo>,
    candidates: Vec<Candidate>,
    phase: Phase,
}

impl SearchState {
    pub(crate) fn is_done(&self) -> bool {
        matches!(self.phase, Phase::Done)
    }

    fn record(&mut self, point: &[f64], cost: f64) {
        let better = match &self.best {
            None => true,
            Some(b) => cost < b.cost,
        };
        if better {
            match &mut self.best {
                Some(b) => {
                    b.point.clear();
                    b.point.extend_from_slice(point);
                    b.cost = cost;
                }
                None => {
                    self.best = Some(Candidate {
                        point: point.to_vec(),
                        cost,
                    })
                }
            }
            self.history.push(HistoryRow {
                evaluations: self.evaluations,
                best_cost: cost,
            });
        }
    }

    fn current_kind(&self) -> Option<PhaseKind> {
        match &self.phase {
            Phase::Swarm { restart, .. } => Some(PhaseKind::Swarm { restart: *restart }),
            Phase::Polish { index, .. } => Some(PhaseKind::Polish { candidate: *index }),
            Phase::Done => None,
        }
    }
}

/// Picks up to `count` candidates, best first, each at least `distinct` (L∞) from the
/// ones already picked. Sorting is stable, so ties keep their order (determinism).
fn distinct_best(mut pool: Vec<Candidate>, count: usize, distinct: f64) -> Vec<Candidate> {
    pool.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let mut picked: Vec<Candidate> = Vec::with_capacity(count);
    for c in pool {
        if picked.len() >= count {
            break;
        }
        let far = picked.iter().all(|p| {
            p.point
                .iter()
                .zip(&c.point)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                >= distinct
        });
        if far {
            picked.push(c);
        }
    }
    picked
}

fn solver_err(e: argmin::core::Error) -> SearchError {
    SearchError::Solver(e.to_string())
}

fn cost_count<O>(p: &Problem<O>) -> u64 {
    p.counts.get("cost_count").copied().unwrap_or(0)
}

/// A search bound to an objective: start it with [`Search::new`] or continue one with
/// [`Search::resume`], then [`Search::run`] (again after an interruption, if wanted).
pub struct Search<'a, B: ?Sized> {
    evaluator: Evaluator<'a, B>,
    state: SearchState,
}

impl<'a, B: BatchObjective + ?Sized> Search<'a, B> {
    /// A new search of `objective` with `config` (validated).
    pub fn new(objective: &'a B, config: SearchConfig) -> Result<Self, SearchError> {
        config.validate()?;
        let evaluator = Evaluator::new(objective, config.chunk, config.penalty)?;
        let state = SearchState {
            dim: objective.dim(),
            config,
            evaluations: 0,
            iterations: 0,
            swarm_evaluations: 0,
            round: 0,
            swarm_limit: 0,
            next_restart: 0,
            refining: false,
            refine_from: 0.0,
            best: None,
            history: Vec::new(),
            phases: Vec::new(),
            candidates: Vec::new(),
            phase: Phase::Swarm {
                restart: 0,
                run: None,
            },
        };
        let mut state = state;
        state.swarm_limit = state.config.swarm_budget();
        Ok(Self { evaluator, state })
    }

    /// Continues the search saved in `checkpoint` (the objective must have its dimension).
    pub fn resume(objective: &'a B, checkpoint: Checkpoint) -> Result<Self, SearchError> {
        let state = checkpoint.state;
        if state.dim != objective.dim() {
            return Err(SearchError::DimensionMismatch {
                expected: state.dim,
                got: objective.dim(),
            });
        }
        state.config.validate()?;
        let evaluator = Evaluator::new(objective, state.config.chunk, state.config.penalty)?;
        Ok(Self { evaluator, state })
    }

    /// The current state as a checkpoint (taken at an iteration boundary).
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint::new(self.state.clone())
    }

    /// Whether the strategy has finished.
    pub fn is_finished(&self) -> bool {
        self.state.is_done()
    }

    /// Runs until the strategy finishes or the stop flag is raised.
    pub fn run(&mut self, control: &mut RunControl<'_>) -> Result<SearchResult, SearchError> {
        let mut swarm_problem = Problem::new(self.evaluator);
        let mut nm_problem = Problem::new(BoxCost::new(self.evaluator));
        let mut last_checkpoint = Instant::now();
        let mut interrupted = false;
        loop {
            if self.state.is_done() {
                break;
            }
            if control.stop.is_some_and(|f| f.load(Ordering::SeqCst)) {
                interrupted = true;
                break;
            }
            if !self.advance(&mut swarm_problem, &mut nm_problem)? {
                continue;
            }
            self.state.iterations += 1;
            if let (Some(progress), Some(phase), Some(best)) = (
                control.progress.as_mut(),
                self.state.current_kind(),
                self.state.best.as_ref(),
            ) {
                progress.update(&ProgressInfo {
                    phase,
                    evaluations: self.state.evaluations,
                    budget: self.state.config.budget,
                    iterations: self.state.iterations,
                    best_cost: best.cost,
                    done_fraction: self.state.evaluations as f64 / self.state.config.budget as f64,
                });
            }
            if let Some(policy) = &control.checkpoint {
                let by_iter = policy
                    .every_iterations()
                    .is_some_and(|k| self.state.iterations % k == 0);
                let by_time = policy
                    .every()
                    .is_some_and(|t| last_checkpoint.elapsed() >= t);
                if by_iter || by_time {
                    self.checkpoint().save(policy.path())?;
                    last_checkpoint = Instant::now();
                }
            }
        }
        if let Some(policy) = &control.checkpoint {
            self.checkpoint().save(policy.path())?;
        }
        Ok(self.result(interrupted))
    }

    /// The result so far (`interrupted` marks the current phase as interrupted).
    pub fn result(&self, interrupted: bool) -> SearchResult {
        let s = &self.state;
        let mut phases = s.phases.clone();
        if interrupted {
            if let Some(kind) = s.current_kind() {
                let mut u = vec![0.0; s.dim];
                let info = match &s.phase {
                    Phase::Swarm { run: Some(r), .. } => Some(PhaseInfo {
                        kind,
                        evaluations: r.evaluations,
                        iterations: r.iterations,
                        best_cost: r.solver.best_cost(),
                        best_point: r.solver.best_position().to_vec(),
                        end: PhaseEnd::Interrupted,
                    }),
                    Phase::Polish { run: Some(r), .. } => r.state.get_best_param().map(|t| {
                        to_box_point(t, &mut u);
                        PhaseInfo {
                            kind,
                            evaluations: r.evaluations,
                            iterations: r.iterations,
                            best_cost: r.state.get_best_cost(),
                            best_point: u.clone(),
                            end: PhaseEnd::Interrupted,
                        }
                    }),
                    _ => None,
                };
                phases.extend(info);
            }
        }
        let (best_point, best_cost) = match &s.best {
            Some(b) => (b.point.clone(), b.cost),
            None => (vec![f64::NAN; s.dim], f64::NAN),
        };
        SearchResult {
            best_point,
            best_cost,
            evaluations: s.evaluations,
            iterations: s.iterations,
            interrupted,
            phases,
            history: s.history.clone(),
        }
    }

    /// Performs phase transitions until one iteration (or initialisation) has been
    /// run; returns `false` if the strategy reached `Done` without running one.
    fn advance(
        &mut self,
        swarm_problem: &mut Problem<Evaluator<'a, B>>,
        nm_problem: &mut Problem<BoxCost<'a, B>>,
    ) -> Result<bool, SearchError> {
        loop {
            let phase = std::mem::replace(&mut self.state.phase, Phase::Done);
            let (phase, iterated) = match phase {
                Phase::Done => return Ok(false),
                Phase::Swarm { restart, run } => self.swarm_step(restart, run, swarm_problem)?,
                Phase::Polish { queue, index, run } => {
                    self.polish_step(queue, index, run, nm_problem)?
                }
            };
            self.state.phase = phase;
            if iterated {
                return Ok(true);
            }
        }
    }

    fn swarm_step(
        &mut self,
        restart: u64,
        run: Option<Box<SwarmRun>>,
        problem: &mut Problem<Evaluator<'a, B>>,
    ) -> Result<(Phase, bool), SearchError> {
        let cfg = &self.state.config;
        let s = cfg.swarm.swarm_size as u64;
        let left = self
            .state
            .swarm_limit
            .saturating_sub(self.state.evaluations);
        match run {
            None => {
                if left < s || restart >= cfg.max_restarts {
                    return Ok((self.start_polish(restart), false));
                }
                let mut solver = Spso::new(self.state.dim, cfg.swarm.clone(), cfg.seed, restart)?;
                let before = solver.evaluations();
                let (mut state, _) = solver
                    .init(problem, PopulationState::new())
                    .map_err(solver_err)?;
                state.update();
                let used = solver.evaluations() - before;
                self.state.evaluations += used;
                self.state.swarm_evaluations += used;
                self.state
                    .record(solver.best_position(), solver.best_cost());
                let run = SwarmRun {
                    solver,
                    state,
                    evaluations: used,
                    iterations: 0,
                };
                Ok((
                    Phase::Swarm {
                        restart,
                        run: Some(Box::new(run)),
                    },
                    true,
                ))
            }
            Some(mut r) => {
                let end = if let TerminationStatus::Terminated(_) =
                    Solver::<Evaluator<'a, B>, _>::terminate_internal(&mut r.solver, &r.state)
                {
                    Some(PhaseEnd::Stagnated)
                } else if r.iterations >= cfg.swarm_iterations {
                    Some(PhaseEnd::IterationLimit)
                } else if left < s {
                    Some(PhaseEnd::BudgetExhausted)
                } else {
                    None
                };
                if let Some(end) = end {
                    self.finish_swarm(restart, &r, end);
                    return Ok((
                        Phase::Swarm {
                            restart: restart + 1,
                            run: None,
                        },
                        false,
                    ));
                }
                let before = r.solver.evaluations();
                let (mut state, _) = r.solver.next_iter(problem, r.state).map_err(solver_err)?;
                state.update();
                state.increment_iter();
                r.state = state;
                let used = r.solver.evaluations() - before;
                r.evaluations += used;
                r.iterations += 1;
                self.state.evaluations += used;
                self.state.swarm_evaluations += used;
                self.state
                    .record(r.solver.best_position(), r.solver.best_cost());
                Ok((
                    Phase::Swarm {
                        restart,
                        run: Some(r),
                    },
                    true,
                ))
            }
        }
    }

    fn finish_swarm(&mut self, restart: u64, r: &SwarmRun, end: PhaseEnd) {
        let cfg = &self.state.config;
        let pool: Vec<Candidate> = r
            .solver
            .personal_bests()
            .map(|(p, c)| Candidate {
                point: p.to_vec(),
                cost: c,
            })
            .collect();
        let picked = distinct_best(pool, cfg.polish_count, cfg.polish_distinct);
        self.state.candidates.extend(picked);
        self.state.phases.push(PhaseInfo {
            kind: PhaseKind::Swarm { restart },
            evaluations: r.evaluations,
            iterations: r.iterations,
            best_cost: r.solver.best_cost(),
            best_point: r.solver.best_position().to_vec(),
            end,
        });
    }

    fn start_polish(&mut self, next_restart: u64) -> Phase {
        self.state.next_restart = next_restart;
        let cfg = &self.state.config;
        let pool = std::mem::take(&mut self.state.candidates);
        let queue = distinct_best(pool, cfg.polish_count, cfg.polish_distinct);
        Phase::Polish {
            queue,
            index: 0,
            run: None,
        }
    }

    fn polish_step(
        &mut self,
        queue: Vec<Candidate>,
        index: usize,
        run: Option<Box<PolishRun>>,
        problem: &mut Problem<BoxCost<'a, B>>,
    ) -> Result<(Phase, bool), SearchError> {
        let n = self.state.dim as u64;
        let cfg = &self.state.config;
        // Worst-case costs: initial simplex n+1, one iteration n+2 (reflection,
        // contraction, shrink of n vertices).
        let (init_cost, iter_cost) = (n + 1, n + 2);
        match run {
            None => {
                // Outside the refinement, the refinement's reserve is not available.
                let reserve = if self.state.refining {
                    0
                } else {
                    (cfg.refine_fraction * cfg.budget as f64).ceil() as u64
                };
                let left = (cfg.budget - self.state.evaluations).saturating_sub(reserve);
                if index >= queue.len() || left < init_cost + iter_cost {
                    return Ok((self.next_round(), false));
                }
                let share = left / (queue.len() - index) as u64;
                let allowance = if share >= init_cost + iter_cost {
                    share
                } else {
                    left
                };
                let mut solver =
                    box_nelder_mead(&queue[index].point, cfg.nm_step, cfg.nm_sd_tolerance)?;
                let before = cost_count(problem);
                let (mut state, _) = solver.init(problem, NmState::new()).map_err(solver_err)?;
                state.update();
                let used = cost_count(problem) - before;
                self.state.evaluations += used;
                let mut run = PolishRun {
                    solver,
                    state,
                    evaluations: used,
                    iterations: 0,
                    allowance,
                };
                self.record_polish(&mut run);
                Ok((
                    Phase::Polish {
                        queue,
                        index,
                        run: Some(Box::new(run)),
                    },
                    true,
                ))
            }
            Some(mut r) => {
                let end = if let TerminationStatus::Terminated(_) =
                    Solver::<BoxCost<'a, B>, _>::terminate_internal(&mut r.solver, &r.state)
                {
                    Some(PhaseEnd::Converged)
                } else if r.evaluations + iter_cost > r.allowance {
                    Some(PhaseEnd::BudgetExhausted)
                } else {
                    None
                };
                if let Some(end) = end {
                    let mut u = vec![0.0; self.state.dim];
                    if let Some(t) = r.state.get_best_param() {
                        to_box_point(t, &mut u);
                    }
                    self.state.phases.push(PhaseInfo {
                        kind: PhaseKind::Polish { candidate: index },
                        evaluations: r.evaluations,
                        iterations: r.iterations,
                        best_cost: r.state.get_best_cost(),
                        best_point: u,
                        end,
                    });
                    return Ok((
                        Phase::Polish {
                            queue,
                            index: index + 1,
                            run: None,
                        },
                        false,
                    ));
                }
                let before = cost_count(problem);
                let (mut state, _) = r.solver.next_iter(problem, r.state).map_err(solver_err)?;
                state.update();
                state.increment_iter();
                r.state = state;
                let used = cost_count(problem) - before;
                r.evaluations += used;
                r.iterations += 1;
                self.state.evaluations += used;
                self.record_polish(&mut r);
                Ok((
                    Phase::Polish {
                        queue,
                        index,
                        run: Some(r),
                    },
                    true,
                ))
            }
        }
    }

    /// After a round's polish: start another round (new swarms on fresh streams, then
    /// their polish) if the budget left can pay for a swarm initialisation and a polish,
    /// else finish.
    fn next_round(&mut self) -> Phase {
        let cfg = &self.state.config;
        let left = cfg.budget - self.state.evaluations;
        let s = cfg.swarm.swarm_size as u64;
        let n = self.state.dim as u64;
        let reserve = (cfg.refine_fraction * cfg.budget as f64).ceil() as u64;
        let round_left = left.saturating_sub(reserve);
        if cfg.rounds
            && !self.state.refining
            && round_left >= 2 * s + 2 * (n + 2)
            && self.state.next_restart < cfg.max_restarts
        {
            self.state.round += 1;
            self.state.swarm_limit = self.state.evaluations
                + ((cfg.swarm_fraction * round_left as f64).ceil() as u64).max(s);
            return Phase::Swarm {
                restart: self.state.next_restart,
                run: None,
            };
        }
        // Refinement: Nelder–Mead restarted from the overall best while it improves
        // (a converged simplex can be degenerate; a fresh one removes that).
        let Some(best) = self.state.best.clone() else {
            return Phase::Done;
        };
        let improved = !self.state.refining
            || best.cost < self.state.refine_from - 1e-12 * best.cost.abs().max(1e-300);
        if cfg.refine_fraction <= 0.0 || !improved || left < 2 * (n + 2) {
            return Phase::Done;
        }
        self.state.refining = true;
        self.state.refine_from = best.cost;
        Phase::Polish {
            queue: vec![best],
            index: 0,
            run: None,
        }
    }

    fn record_polish(&mut self, r: &mut PolishRun) {
        let cost = r.state.get_best_cost();
        let improves = self.state.best.as_ref().is_none_or(|b| cost < b.cost);
        if improves {
            if let Some(t) = r.state.get_best_param() {
                let mut u = vec![0.0; t.len()];
                to_box_point(t, &mut u);
                self.state.record(&u, cost);
            }
        }
    }
}

/// Runs a new search of `objective` with `config` (see the module docs).
pub fn search<B: BatchObjective + ?Sized>(
    objective: &B,
    config: SearchConfig,
    control: &mut RunControl<'_>,
) -> Result<SearchResult, SearchError> {
    Search::new(objective, config)?.run(control)
}

/// Continues the search saved in `checkpoint` to its end (or the next stop).
pub fn resume<B: BatchObjective + ?Sized>(
    objective: &B,
    checkpoint: Checkpoint,
    control: &mut RunControl<'_>,
) -> Result<SearchResult, SearchError> {
    Search::resume(objective, checkpoint)?.run(control)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::objective::PointwiseObjective;

    fn sphere(u: &[f64]) -> f64 {
        u.iter()
            .enumerate()
            .map(|(i, x)| (x - 0.2 - 0.05 * i as f64).powi(2))
            .sum()
    }

    #[test]
    fn setters_validate() {
        let c = SearchConfig::default();
        assert!(c.clone().with_budget(0).is_err());
        assert!(c.clone().with_swarm_fraction(0.0).is_err());
        assert!(c.clone().with_swarm_fraction(1.5).is_err());
        assert!(c.clone().with_max_restarts(0).is_err());
        assert!(c.clone().with_polish_distinct(-1.0).is_err());
        assert!(c.clone().with_nm_step(0.0).is_err());
        assert!(c.clone().with_nm_sd_tolerance(f64::NAN).is_err());
        assert!(c.clone().with_chunk(0).is_err());
        assert!(c.clone().with_penalty(f64::INFINITY).is_err());
        assert!(c.clone().with_swarm_size(1).is_err());
        let small = c.clone().with_budget(10).unwrap();
        assert!(small.validate().is_err());
        // A deserialised configuration is checked field by field too.
        let mut v = serde_json::to_value(&c).unwrap();
        v["nm_step"] = serde_json::json!(-1.0);
        let bad: SearchConfig = serde_json::from_value(v).unwrap();
        assert!(bad.validate().is_err());
        assert!(c.validate().is_ok());
        let f = PointwiseObjective::new(2, sphere);
        assert!(Search::new(&f, small).is_err());
    }

    #[test]
    fn distinct_selection() {
        let pool = vec![
            Candidate {
                point: vec![0.5, 0.5],
                cost: 3.0,
            },
            Candidate {
                point: vec![0.1, 0.1],
                cost: 1.0,
            },
            Candidate {
                point: vec![0.12, 0.1],
                cost: 2.0,
            },
            Candidate {
                point: vec![0.9, 0.9],
                cost: 4.0,
            },
        ];
        let p = distinct_best(pool, 2, 0.05);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].cost, 1.0);
        assert_eq!(p[1].cost, 3.0);
    }

    #[test]
    fn phases_add_up_and_history_is_monotone() {
        let f = PointwiseObjective::new(3, sphere);
        let cfg = SearchConfig::default()
            .with_budget(6000)
            .unwrap()
            .with_seed(5);
        let r = search(&f, cfg, &mut RunControl::new()).unwrap();
        assert!(!r.interrupted);
        let total: u64 = r.phases.iter().map(|p| p.evaluations).sum();
        assert_eq!(total, r.evaluations);
        assert!(r.evaluations <= 6000);
        for w in r.history.windows(2) {
            assert!(w[1].best_cost < w[0].best_cost);
            assert!(w[1].evaluations >= w[0].evaluations);
        }
        assert_eq!(r.history.last().unwrap().best_cost, r.best_cost);
        assert!(r.phases.iter().any(|p| p.kind.name() == "polish"));
        assert!(r.best_cost < 1e-9, "{r:?}");
    }
}
