//! Checkpoints: the complete strategy state as JSON, written atomically.
//!
//! A [`Checkpoint`] is taken at an iteration boundary (after a whole swarm iteration
//! or a whole Nelder–Mead iteration) and holds everything the continuation depends on:
//! configuration, phase, swarm positions/velocities/personal bests/topology, the
//! ChaCha8 RNG state (seed, stream, word position), the Nelder–Mead simplex, the argmin
//! states, counters, candidates and history. Resuming therefore reproduces the
//! uninterrupted run bit for bit.
//!
//! JSON details: floats are written by `serde_json` in shortest round-trip form and
//! read back exactly (the crate's `float_roundtrip` feature is enabled in Cargo.toml).
//! JSON has no ±∞/NaN, but argmin states start with `cost = +∞` and keep
//! `target_cost = −∞`; those five cost fields are therefore stored as their IEEE-754
//! bit patterns (`f64::to_bits`; the serde adapters live with the state, [`super::state`]).
//!
//! A checkpoint may carry the identity of the run it belongs to ([`RunTag`]: the caller's
//! fingerprint of the objective, the seed and the budget), given through
//! [`CheckpointPolicy::with_run`]; the engine stores it and the caller checks it before
//! resuming (`optimize` refuses a checkpoint of another run, or one without a tag).
//!
//! Writing is atomic: the JSON goes to a temporary file in the target's directory,
//! is flushed and synced, then renamed over the target (`crate::io::write_atomic`, mode
//! from the umask), so a crash never leaves a truncated checkpoint.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::config::SearchConfig;
use super::state::SearchState;
use super::SearchError;

/// Format tag written into every checkpoint.
pub const CHECKPOINT_FORMAT: &str = "mountopt-search/1";

/// What run a checkpoint belongs to: set by the caller, stored, never interpreted by
/// the engine.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunTag {
    /// The caller's fingerprint of what is searched (e.g. the problem's run hash).
    pub problem_hash: String,
    /// Root seed.
    pub seed: u64,
    /// Evaluation budget.
    pub budget: u64,
}

/// The complete, resumable state of a search (see the module docs).
#[derive(Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    format: String,
    /// The run this checkpoint belongs to (absent in checkpoints of older versions and
    /// of runs that set none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    run: Option<RunTag>,
    pub(crate) state: SearchState,
}

impl std::fmt::Debug for Checkpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Checkpoint")
            .field("format", &self.format)
            .field("run", &self.run)
            .field("dim", &self.state.dim)
            .field("evaluations", &self.state.evaluations)
            .field("iterations", &self.state.iterations)
            .field("finished", &self.state.is_done())
            .finish()
    }
}

impl Checkpoint {
    pub(crate) fn new(state: SearchState) -> Self {
        Self {
            format: CHECKPOINT_FORMAT.to_string(),
            run: None,
            state,
        }
    }

    /// This checkpoint bound to `run`.
    pub fn with_run(mut self, run: Option<RunTag>) -> Self {
        self.run = run;
        self
    }

    /// The run this checkpoint belongs to, if it says.
    pub fn run(&self) -> Option<&RunTag> {
        self.run.as_ref()
    }

    /// Configuration of the search this checkpoint belongs to.
    pub fn config(&self) -> &SearchConfig {
        &self.state.config
    }

    /// Number of variables of the objective.
    pub fn dim(&self) -> usize {
        self.state.dim
    }

    /// Objective evaluations done so far.
    pub fn evaluations(&self) -> u64 {
        self.state.evaluations
    }

    /// Strategy iterations done so far.
    pub fn iterations(&self) -> u64 {
        self.state.iterations
    }

    /// Whether the search had finished when this checkpoint was taken.
    pub fn is_finished(&self) -> bool {
        self.state.is_done()
    }

    /// Serialises to JSON.
    pub fn to_json(&self) -> Result<String, SearchError> {
        Ok(serde_json::to_string(self)?)
    }

    /// Parses JSON produced by [`Self::to_json`]; rejects other formats.
    pub fn from_json(json: &str) -> Result<Self, SearchError> {
        let ck: Checkpoint = serde_json::from_str(json)?;
        if ck.format != CHECKPOINT_FORMAT {
            return Err(SearchError::Checkpoint(format!(
                "unknown checkpoint format {:?}, expected {CHECKPOINT_FORMAT:?}",
                ck.format
            )));
        }
        Ok(ck)
    }

    /// Writes the checkpoint atomically to `path` (temporary file in the same directory,
    /// then rename: [`crate::io::write_atomic`], so its mode follows the umask like every
    /// other output, not the `0o600` of a bare temporary file).
    pub fn save(&self, path: &Path) -> Result<(), SearchError> {
        let json = self.to_json()?;
        crate::io::write_atomic(path, json.as_bytes()).map_err(|e| SearchError::Io {
            path: path.to_path_buf(),
            source: e,
        })
    }

    /// Reads a checkpoint written by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self, SearchError> {
        let json = std::fs::read_to_string(path).map_err(|e| SearchError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::from_json(&json)
    }
}

/// When the strategy writes checkpoints. A checkpoint is always written when the run
/// stops (finished or interrupted); in between, after every `every_iterations`
/// strategy iterations and/or when `every` wall time has passed since the last one.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckpointPolicy {
    path: PathBuf,
    every_iterations: Option<u64>,
    every: Option<Duration>,
    run: Option<RunTag>,
}

impl CheckpointPolicy {
    /// Checkpoints to `path`, only at the end of a run until an interval is set.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            every_iterations: None,
            every: None,
            run: None,
        }
    }

    /// Every checkpoint written carries `run` ([`Checkpoint::run`]).
    pub fn with_run(mut self, run: RunTag) -> Self {
        self.run = Some(run);
        self
    }

    /// The run tag written into the checkpoints, if any.
    pub fn run(&self) -> Option<&RunTag> {
        self.run.as_ref()
    }

    /// Also after every `k ≥ 1` strategy iterations.
    pub fn with_every_iterations(mut self, k: u64) -> Result<Self, SearchError> {
        if k == 0 {
            return Err(SearchError::InvalidConfig {
                field: "checkpoint.every_iterations",
                reason: "must be at least 1".into(),
            });
        }
        self.every_iterations = Some(k);
        Ok(self)
    }

    /// Also whenever `seconds > 0` (wall clock) have passed since the last checkpoint.
    pub fn with_every_seconds(mut self, seconds: f64) -> Result<Self, SearchError> {
        if !(seconds.is_finite() && seconds > 0.0) {
            return Err(SearchError::InvalidConfig {
                field: "checkpoint.every_seconds",
                reason: format!("must be finite and > 0, got {seconds}"),
            });
        }
        self.every = Some(Duration::from_secs_f64(seconds));
        Ok(self)
    }

    /// Target file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Iteration interval, if any.
    pub fn every_iterations(&self) -> Option<u64> {
        self.every_iterations
    }

    /// Wall-time interval, if any.
    pub fn every(&self) -> Option<Duration> {
        self.every
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy_validation() {
        assert!(CheckpointPolicy::new("x").with_every_iterations(0).is_err());
        assert!(CheckpointPolicy::new("x").with_every_seconds(0.0).is_err());
        assert!(CheckpointPolicy::new("x")
            .with_every_seconds(f64::NAN)
            .is_err());
        let p = CheckpointPolicy::new("x").with_every_iterations(3).unwrap();
        assert_eq!(p.every_iterations(), Some(3));
    }
}
