//! Typed errors of the robustness engine.
//!
//! Every way a tolerance specification, a shard specification or a merge of partial
//! results can be wrong has its own variant, so that callers (CLI, tests) can tell them
//! apart without parsing messages. Merging never silently mixes runs: any difference in
//! run identity is an error naming the field.

use thiserror::Error;

/// Errors of [`crate::robust`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RobustError {
    /// A parameter's distribution is invalid (negative σ, empty truncation interval, ...).
    #[error("parameter `{parameter}`: {reason}")]
    InvalidDistribution {
        /// Parameter name.
        parameter: String,
        /// What is wrong.
        reason: String,
    },
    /// Two parameters share a name (names identify correlation-group members).
    #[error("parameter name `{0}` is used twice")]
    DuplicateParameter(String),
    /// A correlation group names an unknown parameter, repeats one, or reuses one that
    /// already belongs to another group.
    #[error("correlation group {group}: member `{member}`: {reason}")]
    CorrelationMember {
        /// Index of the group in the specification.
        group: usize,
        /// Offending member name.
        member: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// The matrix is not `m × m` for a group of `m` members.
    #[error("correlation group {group}: matrix must be {members}×{members}")]
    CorrelationShape {
        /// Group index.
        group: usize,
        /// Number of members.
        members: usize,
    },
    /// An entry is outside [−1, 1] or not finite.
    #[error("correlation group {group}: entry ({row},{col}) = {value} is outside [-1, 1]")]
    CorrelationOutOfRange {
        /// Group index.
        group: usize,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// Offending value.
        value: f64,
    },
    /// `C[row][col] != C[col][row]`.
    #[error("correlation group {group}: matrix is not symmetric at ({row},{col})")]
    CorrelationNotSymmetric {
        /// Group index.
        group: usize,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A diagonal entry is not 1.
    #[error("correlation group {group}: diagonal entry {index} = {value}, must be 1")]
    CorrelationDiagonal {
        /// Group index.
        group: usize,
        /// Diagonal index.
        index: usize,
        /// Offending value.
        value: f64,
    },
    /// The Cholesky factorisation failed: the matrix is not positive definite.
    #[error("correlation group {group}: matrix is not positive definite")]
    CorrelationNotPositiveDefinite {
        /// Group index.
        group: usize,
    },
    /// A sweep of zero samples was requested.
    #[error("the sweep has no samples")]
    NoSamples,
    /// A sample range reaches beyond the sweep's total.
    #[error("sample range {start}..{end} is not inside 0..{total}")]
    RangeOutside {
        /// Range start.
        start: u64,
        /// Range end.
        end: u64,
        /// Total samples of the sweep.
        total: u64,
    },
    /// Invalid histogram or output specification.
    #[error("output `{output}`: {reason}")]
    InvalidOutput {
        /// Output name.
        output: String,
        /// What is wrong.
        reason: String,
    },
    /// A shard specification `I/N` does not parse or is out of range.
    #[error("shard `{spec}`: {reason} (expected I/N with 0 <= I < N, 0-based)")]
    InvalidShard {
        /// The text given.
        spec: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// Nothing to merge.
    #[error("no partial results to merge")]
    MergeEmpty,
    /// Two partials belong to different runs.
    #[error("cannot merge partials of different runs: {field} differs ({left} vs {right})")]
    MergeMismatch {
        /// Which identity field differs.
        field: &'static str,
        /// Value in the first partial.
        left: String,
        /// Value in the other partial.
        right: String,
    },
    /// The same shard index appears twice.
    #[error("shard {index} is given twice")]
    DuplicateShard {
        /// 0-based shard index.
        index: u32,
    },
    /// A shard index is missing.
    #[error("shard {index} of {count} is missing")]
    MissingShard {
        /// 0-based shard index.
        index: u32,
        /// Shard count.
        count: u32,
    },
    /// A partial was stopped before its range was done, or its range is not its shard's.
    #[error("shard {index} is incomplete: covers {covered}, expected {expected}")]
    IncompleteShard {
        /// 0-based shard index.
        index: u32,
        /// Range covered.
        covered: String,
        /// Range expected from the shard spec.
        expected: String,
    },
    /// A partial's numbers do not agree with each other (an edited or damaged file).
    #[error("inconsistent partial result: {0}")]
    InconsistentPartial(String),
    /// Reading or writing a partial failed.
    #[error("{path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// Error text.
        message: String,
    },
}

/// Result alias of the module.
pub type Result<T> = std::result::Result<T, RobustError>;
