//! Generic bounded search engine over the unit box `u ∈ [0,1]ⁿ`, independent of the physics.
//!
//! - [`objective`]: the [`BatchObjective`] contract and the chunked, deterministic,
//!   sanitising [`Evaluator`] (rayon `par_chunks`, bit-identical for any thread count).
//! - [`spso`]: SPSO-2011 particle swarm as an argmin `Solver` ([`Spso`]).
//! - [`nelder_mead`]: argmin's Nelder–Mead on the box through `u = (1 − cos πt)/2`.
//! - [`strategy`]: the driver: multi-start swarm + Nelder–Mead polish under an
//!   evaluation budget ([`Search`], [`search`], [`resume`]).
//! - [`config`]: its settings ([`SearchConfig`], validating setters).
//! - [`state`]: its complete resumable state (what a checkpoint stores).
//! - [`result`]: what it returns ([`SearchResult`], phases, history).
//! - [`control`]: stop flag, progress reports, checkpoint policy ([`RunControl`]).
//! - [`checkpoint`]: the state as JSON, atomic writes, exact resume.
//! - [`testfns`]: bounded test functions with known optima (sphere, Rosenbrock,
//!   Rastrigin, boundary optimum, non-finite regions).
//!
//! Units: box coordinates are dimensionless; costs are in the objective's own units.
//!
//! # Example
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use mountopt::search::{
//!     resume, search, Checkpoint, CheckpointPolicy, PointwiseObjective, ProgressInfo,
//!     RunControl, SearchConfig,
//! };
//!
//! // Any `BatchObjective`; here a point-wise cost with its minimum at (0.3, 1).
//! let f = PointwiseObjective::new(2, |u: &[f64]| (u[0] - 0.3).powi(2) + (u[1] - 1.2).powi(2));
//! let config = SearchConfig::default().with_seed(7).with_budget(5_000)?;
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("search.json");
//! let stop = AtomicBool::new(false); // e.g. set by a Ctrl-C handler
//! let mut last = 0.0;
//! let mut progress = |p: &ProgressInfo| last = p.done_fraction;
//! let mut control = RunControl::new()
//!     .with_stop(&stop)
//!     .with_progress(&mut progress)
//!     .with_checkpoint(CheckpointPolicy::new(&path).with_every_seconds(60.0)?);
//! let r = search(&f, config, &mut control)?;
//! assert!(!r.interrupted && r.evaluations <= 5_000);
//! assert!((r.best_point[0] - 0.3).abs() < 1e-5 && r.best_point[1] == 1.0);
//! // The final checkpoint is a finished search: resuming returns the same result.
//! let again = resume(&f, Checkpoint::load(&path)?, &mut RunControl::new())?;
//! assert_eq!(again, r);
//! # Ok::<(), mountopt::search::SearchError>(())
//! ```

pub mod checkpoint;
pub mod config;
pub mod control;
pub mod nelder_mead;
pub mod objective;
pub mod result;
pub mod spso;
pub mod state;
pub mod strategy;
pub mod testfns;

pub use checkpoint::{Checkpoint, CheckpointPolicy, RunTag};
pub use config::SearchConfig;
pub use control::{Progress, ProgressInfo, RunControl};
pub use objective::{BatchObjective, Evaluator, PointwiseObjective};
pub use result::{HistoryRow, PhaseEnd, PhaseInfo, PhaseKind, SearchResult};
pub use spso::{RadiusLaw, Spso, SpsoConfig};
pub use strategy::{resume, search, Search};

use std::path::PathBuf;

/// Errors of the search engine.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// A setting is out of its documented range.
    #[error("invalid search setting `{field}`: {reason}")]
    InvalidConfig {
        /// Name of the setting.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A point or checkpoint has the wrong number of variables.
    #[error("dimension mismatch: expected {expected} variables, got {got}")]
    DimensionMismatch {
        /// Dimension required.
        expected: usize,
        /// Dimension given.
        got: usize,
    },
    /// An argmin solver reported an error.
    #[error("solver error: {0}")]
    Solver(String),
    /// A checkpoint is not valid.
    #[error("invalid checkpoint: {0}")]
    Checkpoint(String),
    /// JSON (de)serialisation failed.
    #[error("checkpoint JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// Reading or writing a file failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
}
