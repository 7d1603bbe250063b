//! Settings of the search ([`SearchConfig`]): seed, evaluation budget, swarm settings and
//! share, restarts, polish count and distinctness, Nelder–Mead step and tolerance,
//! chunk and penalty of the evaluator, rounds and the final refinement share. Every
//! `with_*` setter validates; [`SearchConfig::validate`] re-checks a deserialised one.

use serde::{Deserialize, Serialize};

use super::objective::{DEFAULT_CHUNK, DEFAULT_PENALTY};
use super::spso::SpsoConfig;
use super::SearchError;

fn invalid(field: &'static str, reason: String) -> SearchError {
    SearchError::InvalidConfig { field, reason }
}

/// Settings of the search. Build with [`SearchConfig::default`] and the validating
/// `with_*` setters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchConfig {
    pub(super) seed: u64,
    pub(super) budget: u64,
    pub(super) swarm: SpsoConfig,
    pub(super) swarm_fraction: f64,
    pub(super) max_restarts: u64,
    pub(super) polish_count: usize,
    pub(super) polish_distinct: f64,
    pub(super) nm_step: f64,
    pub(super) nm_sd_tolerance: f64,
    pub(super) chunk: usize,
    pub(super) penalty: f64,
    #[serde(default = "default_rounds")]
    pub(super) rounds: bool,
    #[serde(default = "default_swarm_iterations")]
    pub(super) swarm_iterations: u64,
    #[serde(default)]
    pub(super) refine_fraction: f64,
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
