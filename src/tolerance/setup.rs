//! The validated `[tolerance]` section: the tolerances (SI), the objective whose terms the
//! sweep reports (the problem's `[optimize.objective]`, else the defaults; no rate-ratio
//! limits, which belong to the design space), and the sampling settings as given. Built
//! once, at load ([`crate::problem::load`]).
//!
//! Precedence of the sampling settings: the command line over these over the defaults
//! ([`super::run::settings`]).

use super::Tolerances;
use crate::error::FieldError;
use crate::excitation::Excitation;
use crate::load_case::LoadCases;
use crate::model::Problem;
use crate::objective::Objective;
use crate::problem::raw_optimize::ObjectiveSpec;
use crate::problem::raw_tolerance::ToleranceSpec;
use crate::robust::Method;

/// The validated `[tolerance]` section.
#[derive(Debug, Clone)]
pub struct ToleranceSetup {
    /// Toleranced parameters, their distributions and correlations.
    pub tolerances: Tolerances,
    /// The sweep's objective.
    pub objective: Objective,
    /// `samples`, if given (≥ 1).
    pub samples: Option<u64>,
    /// `seed`, if given.
    pub seed: Option<u64>,
    /// `method`, if given.
    pub method: Option<Method>,
}

impl ToleranceSetup {
    /// Validate `spec` for `problem`; `objective` is the problem's `[optimize.objective]`
    /// if it has one, `load_cases` its load cases and `excitation` its `[excitation]` (for
    /// the objective's load-case limits and response terms).
    pub fn new(
        problem: &Problem,
        spec: &ToleranceSpec,
        objective: Option<&ObjectiveSpec>,
        load_cases: Option<&LoadCases>,
        excitation: Option<&Excitation>,
    ) -> Result<Self, FieldError> {
        let tolerances = Tolerances::new(problem, spec)?;
        if spec.samples == Some(0) {
            return Err(FieldError::new(
                "tolerance.samples",
                "expected at least 1 sample, found 0",
            ));
        }
        let objective = Objective::new(
            problem,
            &objective.cloned().unwrap_or_default(),
            Vec::new(),
            load_cases,
            excitation,
        )?;
        Ok(Self {
            tolerances,
            objective,
            samples: spec.samples,
            seed: spec.seed,
            method: spec.method,
        })
    }
}
