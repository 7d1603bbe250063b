//! Run-time controls that do not change results ([`RunControl`]): the stop flag,
//! progress reports ([`Progress`], [`ProgressInfo`]) and the checkpoint policy.

use std::sync::atomic::AtomicBool;

use super::checkpoint::CheckpointPolicy;
use super::result::PhaseKind;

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
    pub(super) stop: Option<&'a AtomicBool>,
    pub(super) progress: Option<&'a mut dyn Progress>,
    pub(super) checkpoint: Option<CheckpointPolicy>,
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
