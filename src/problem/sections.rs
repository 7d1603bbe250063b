//! Validation of the optional sections, `[vehicle]`, `[tolerance]`, `[optimize]`,
//! `[excitation]` and the load cases (`load_cases`, `[[load_case]]`, the mounts' curves), once
//! the core (powertrain, mounts, criteria) is a validated [`Problem`]: each becomes its
//! typed, SI part ([`LoadCases`], [`VehicleModel`], [`ToleranceSetup`], [`OptimizeSetup`]).
//! They are validated in that order, because the objectives' load-case limits need the
//! load cases, and the robust and full-vehicle options of `[optimize]` the vehicle and
//! the tolerances. Catalogue paths resolve against `base_dir` (the problem file's
//! directory).

use super::raw::ProblemFile;
use crate::error::FieldError;
use crate::excitation::Excitation;
use crate::load_case::LoadCases;
use crate::model::Problem;
use crate::optimize::setup::OptimizeSetup;
use crate::tolerance::setup::ToleranceSetup;
use crate::vehicle::spec::{VehicleError, VehicleModel};
use std::path::Path;

/// The validated optional sections of a problem.
#[derive(Debug, Clone, Default)]
pub struct Sections {
    /// `[optimize]`.
    pub optimize: Option<OptimizeSetup>,
    /// `[tolerance]`.
    pub tolerance: Option<ToleranceSetup>,
    /// `[vehicle]`.
    pub vehicle: Option<VehicleModel>,
    /// `load_cases`, `[[load_case]]` with the mounts' curves.
    pub load_cases: Option<LoadCases>,
    /// `[excitation]`.
    pub excitation: Option<Excitation>,
}

/// What is wrong with an optional section.
#[derive(Debug, thiserror::Error)]
pub enum SectionError {
    /// A field of `[optimize]` or `[tolerance]`.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// The `[vehicle]` section (its messages carry their key paths).
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
}

/// Validate the optional sections of `file` for `problem`.
pub fn validate(
    problem: &Problem,
    file: &ProblemFile,
    base_dir: &Path,
) -> Result<Sections, SectionError> {
    let load_cases = crate::load_case::setup::validate(problem, file)?;
    let excitation = file
        .excitation
        .as_ref()
        .map(|e| crate::excitation::setup::validate(problem, e))
        .transpose()?;
    let vehicle = file
        .vehicle
        .as_ref()
        .map(|v| VehicleModel::from_spec(v, problem, file.powertrain.products_of_inertia))
        .transpose()?;
    let objective = file.optimize.as_ref().map(|o| &o.objective);
    let tolerance = file
        .tolerance
        .as_ref()
        .map(|t| {
            ToleranceSetup::new(
                problem,
                t,
                objective,
                load_cases.as_ref(),
                excitation.as_ref(),
            )
        })
        .transpose()?;
    let optimize = file
        .optimize
        .as_ref()
        .map(|o| {
            OptimizeSetup::new(
                problem,
                o,
                base_dir,
                tolerance.as_ref().map(|t| &t.tolerances),
                vehicle.as_ref().map(|v| v.variant),
                load_cases.as_ref(),
                excitation.as_ref(),
            )
        })
        .transpose()?;
    Ok(Sections {
        load_cases,
        excitation,
        optimize,
        tolerance,
        vehicle,
    })
}
