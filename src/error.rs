//! Typed errors of the library.
//!
//! Input problems are reported as [`ProblemError`]: each names the file, the key path
//! inside it (e.g. `mount[2].stiffness`, indices counted from 0) and what was expected.
//! The CLI maps every `ProblemError` to exit code 2.

use std::path::PathBuf;

/// A field-level validation failure, before the file name is known.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}`: {message}")]
pub struct FieldError {
    /// Key path inside the problem file, e.g. `powertrain.inertia` or `mount[1].orientation`.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl FieldError {
    /// Build a field error from a key path and a message.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Everything that can be wrong with a problem file.
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    /// The file could not be read.
    #[error("cannot read problem file `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The file is not valid TOML or JSON, or a key is unknown, missing or of the wrong type.
    #[error("problem file `{path}`: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Parser message, with line and column where the parser gives them.
        message: String,
    },
    /// The file parses but a value is not acceptable.
    #[error("problem file `{path}`: {error}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Which field, and why.
        error: FieldError,
    },
    /// An optional section (today `[vehicle]`) is not acceptable; its error names the
    /// key path.
    #[error("problem file `{path}`: {error}")]
    Section {
        /// The file.
        path: PathBuf,
        /// The section's own typed error.
        error: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// Failures of the numerical core on an already validated problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The mass matrix is not symmetric positive definite.
    #[error("the mass matrix is not positive definite")]
    MassNotPositiveDefinite,
    /// The stiffness matrix is singular: the layout leaves a rigid-body motion free.
    #[error("the mount layout does not restrain the powertrain: {0}")]
    Unrestrained(String),
    /// The modes at their own frequencies were not found (`modal_rates = "at_mode"`).
    #[error(transparent)]
    ModalRates(#[from] ModalRateError),
    /// A load case has no equilibrium (`[[load_case]]`, the mounts' curves).
    #[error(transparent)]
    LoadCase(#[from] LoadCaseError),
}

/// An `at_mode` modal solve that failed (`crate::modal_rates`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalRateError {
    /// The fixed point of a mode was not found.
    #[error(
        "modal_rates = \"at_mode\": mode {mode} did not converge in {iterations} modal solves (last {f_hz:.6} Hz, residual {residual:.2e} relative; tolerance 1e-10, search up to 1e4 Hz): the rates change too fast with frequency near this mode; check the rate models, or use modal_rates = \"at_frequency\""
    )]
    NotConverged {
        /// Mode number, from 1.
        mode: usize,
        /// Solves done.
        iterations: u32,
        /// The last frequency tried, Hz.
        f_hz: f64,
        /// `|g(f) − f| / f` there.
        residual: f64,
    },
    /// A mode's iterate ran past the frequencies a powertrain mode can have.
    #[error(
        "modal_rates = \"at_mode\": mode {mode} ran past 1e4 Hz ({f_hz:.0} Hz after {iterations} modal solves): its rates rise so fast with frequency that it has no fixed point among powertrain frequencies; check the rate models, or use modal_rates = \"at_frequency\""
    )]
    RunAway {
        /// Mode number, from 1.
        mode: usize,
        /// Solves done.
        iterations: u32,
        /// The frequency reached, Hz.
        f_hz: f64,
    },
    /// A mode has no positive frequency to start from.
    #[error("modal_rates = \"at_mode\": mode {mode} has no positive natural frequency ({f_hz} Hz) to iterate from")]
    NotPositive {
        /// Mode number, from 1.
        mode: usize,
        /// Its frequency, Hz.
        f_hz: f64,
    },
}

/// A forced harmonic response that has no solution (`response`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResponseError {
    /// `K*(f) − ω²M` is singular at this frequency (an undamped resonance hit exactly).
    #[error("forced response at {f_hz} Hz: K*(f) - w^2 M is singular (an undamped resonance exactly at this frequency); give the mounts some loss or move the frequency")]
    Singular {
        /// The frequency, Hz.
        f_hz: f64,
    },
    /// The layout has more springs than the forced response's fixed-size split holds.
    #[error(
        "forced response: the layout has more than {max} mount springs (16 three-spring mounts)"
    )]
    TooManySprings {
        /// The most springs.
        max: usize,
    },
}

/// A load case without a (found) equilibrium (`crate::load_solve`); each names the case.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadCaseError {
    /// Newton's method did not reach the residual tolerance.
    #[error(
        "load case {case:?}: no equilibrium found: Newton's method stopped after {iterations} iterations at a force residual of {residual:.2e} of the applied load (tolerance 1e-9); check the case's loads and the mounts' curves"
    )]
    NotConverged {
        /// The case.
        case: String,
        /// Iterations done.
        iterations: u32,
        /// The last scaled residual, relative to the applied load.
        residual: f64,
    },
    /// The equilibrium lies beyond the end of a mount's table.
    #[error(
        "load case {case:?}: no equilibrium on the curves: mount {mount:?} would deflect {deflection_mm:.3} mm along {axis}, beyond the end of its curve at {end_mm:.3} mm (the curve runs out); extend the table or stiffen the layout"
    )]
    CurveRunsOut {
        /// The case.
        case: String,
        /// The mount.
        mount: String,
        /// The local direction, `u`, `v` or `w`.
        axis: &'static str,
        /// The deflection the equilibrium needs, mm.
        deflection_mm: f64,
        /// The curve's end on that side, mm.
        end_mm: f64,
    },
    /// The tangent stiffness is singular: a mechanism.
    #[error(
        "load case {case:?}: the tangent stiffness is singular (a mechanism): the mounts do not restrain the powertrain at this deflection"
    )]
    Mechanism {
        /// The case.
        case: String,
    },
}
