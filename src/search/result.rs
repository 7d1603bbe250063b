//! What a search returns: the best point and cost, counts, and per-phase summaries
//! ([`PhaseInfo`]) and the history of improvements ([`HistoryRow`]).

use std::fmt;

use serde::{Deserialize, Serialize};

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
