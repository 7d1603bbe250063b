//! The validated `[optimize]` section: the design space (catalogues read), the objective,
//! the search settings, and the robust and full-vehicle options. Built once, at load
//! ([`crate::problem::load`]); the evaluator and the run driver only read it.
//!
//! Everything here is SI (the design space and objective convert at validation); the
//! search settings are counts, fractions and seconds, which have no file units.
//!
//! Precedence of the search settings: the command line's `seed` and `budget` (given to
//! [`search_config`]) over `[optimize.solver]` over the defaults below.

use crate::design::DesignSpace;
use crate::error::FieldError;
use crate::excitation::Excitation;
use crate::load_case::LoadCases;
use crate::model::Problem;
use crate::objective::Objective;
use crate::problem::raw_optimize::{
    OptimizeSpec, RobustSpec, SolverSpec, VehicleEvaluate, VehicleOptionSpec,
};
use crate::problem::raw_vehicle::FrameVariant;
use crate::search::{SearchConfig, SearchError};
use crate::tolerance::{Target, Tolerances};
use crate::vehicle::coupled::variant_name;
use serde::Serialize;
use std::path::Path;

/// Default evaluation budget of one run (well under a second on two cores for the
/// shipped yardsticks; see the README's table).
pub const DEFAULT_BUDGET: u64 = 200_000;
/// Default particles per swarm.
pub const DEFAULT_PARTICLES: usize = 20;
/// Default iteration cap of one swarm, per design variable (`4·n` iterations).
pub const SWARM_ITERATIONS_PER_VARIABLE: u64 = 4;
/// Default share of the budget for the swarms of each round.
pub const DEFAULT_SWARM_FRACTION: f64 = 0.2;
/// Default number of distinct candidates polished per round.
pub const DEFAULT_POLISH: usize = 2;
/// Share of the budget kept for the final Nelder–Mead restarts from the best.
pub const DEFAULT_REFINE_FRACTION: f64 = 0.1;
/// Nelder–Mead convergence: standard deviation of the simplex's costs.
pub const NM_SD_TOLERANCE: f64 = 1e-11;
/// Default checkpoint interval, seconds.
pub const DEFAULT_CHECKPOINT_SECONDS: f64 = 30.0;
/// Default number of candidates re-ranked on the vehicle with `evaluate = "final"`.
pub const DEFAULT_CANDIDATES: usize = 5;
/// Largest accepted `optimize.solver.particles`: every particle holds a position, a
/// velocity and a best point of the design's dimension; 10 000 is far past any useful
/// swarm (the default is 20).
pub const MAX_PARTICLES: usize = 10_000;
/// Largest accepted `optimize.solver.polish` (candidates polished per round, each with a
/// simplex of `n + 1` points): 1000.
pub const MAX_POLISH: usize = 1000;
/// Largest accepted `optimize.solver.restarts`: 10⁶ swarms.
pub const MAX_RESTARTS: usize = 1_000_000;
/// Largest accepted `optimize.solver.checkpoint_seconds`: one year (31 536 000 s); a
/// larger interval is "never" and would overflow the timer.
pub const MAX_CHECKPOINT_SECONDS: f64 = 31_536_000.0;
/// Largest accepted `optimize.robust.samples` (samples per design, all held and
/// evaluated for every design): 100 000.
pub const MAX_ROBUST_SAMPLES: usize = 100_000;
/// Largest accepted `optimize.robust.k` (the cost is `mean + k·std`): 100 standard
/// deviations.
pub const MAX_ROBUST_K: f64 = 100.0;
/// Largest accepted `optimize.vehicle.candidates` (each is a full vehicle solve): 1000.
pub const MAX_CANDIDATES: usize = 1000;
/// The vehicle stage the optimizer evaluates: the complete vehicle (frame, suspension,
/// unsprung masses, tyres).
pub const VEHICLE_STAGE: u8 = 4;

/// Validated robust-optimization settings (`[optimize.robust]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobustSettings {
    /// Samples per design.
    pub samples: usize,
    /// Seed of the sample set.
    pub seed: u64,
    /// `k` of `mean + k·std`.
    pub k: f64,
    /// `P(infeasible) ≤ p`, if set.
    pub max_violation_probability: Option<f64>,
    /// Penalty weight of that constraint.
    pub rho: f64,
}

/// Validated `[optimize.vehicle]` settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VehicleSettings {
    /// `"final"` or `"every"`.
    pub evaluate: VehicleEvaluate,
    /// Candidates judged on the full model and re-ranked by it (both modes).
    pub candidates: usize,
    /// Vehicle stage (always [`VEHICLE_STAGE`]).
    pub stage: u8,
    /// Frame variant of the `[vehicle]` section: `"flexible"` or `"rigid"`.
    pub frame: &'static str,
}

/// The validated `[optimize]` section.
#[derive(Debug, Clone)]
pub struct OptimizeSetup {
    /// Design variables, bounds, catalogues, mirrors (SI).
    pub space: DesignSpace,
    /// The objective, with the design space's rate-ratio limits.
    pub objective: Objective,
    /// `[optimize.solver]` as given (each value checked; see [`Self::search_config`]).
    pub solver: SolverSpec,
    /// `[optimize.robust]`, if any.
    pub robust: Option<RobustSettings>,
    /// `[optimize.vehicle]`, if any.
    pub vehicle: Option<VehicleSettings>,
}

impl OptimizeSetup {
    /// Validate `spec` for `problem`. `base_dir` resolves catalogue paths; `tolerances`
    /// and `vehicle` are the problem's validated `[tolerance]` and the frame variant of
    /// its `[vehicle]`, which the robust and full-vehicle options need; `load_cases` its
    /// load cases, which the objective's load-case limits need, and `excitation` its
    /// `[excitation]`, which the response terms need.
    pub fn new(
        problem: &Problem,
        spec: &OptimizeSpec,
        base_dir: &Path,
        tolerances: Option<&Tolerances>,
        vehicle: Option<FrameVariant>,
        load_cases: Option<&LoadCases>,
        excitation: Option<&Excitation>,
    ) -> Result<Self, FieldError> {
        let space = DesignSpace::new(problem, spec, base_dir)?;
        let objective = Objective::new(
            problem,
            &spec.objective,
            space.ratio_limits.clone(),
            load_cases,
            excitation,
        )?;
        let robust = spec
            .robust
            .as_ref()
            .map(|r| robust_settings(r, tolerances))
            .transpose()?;
        let vehicle = spec
            .vehicle
            .as_ref()
            .map(|v| vehicle_settings(v, vehicle, robust.is_some()))
            .transpose()?;
        // The file's own settings must be valid whatever the command line adds later.
        search_config(&spec.solver, space.dim(), None, None)?;
        Ok(Self {
            space,
            objective,
            solver: spec.solver,
            robust,
            vehicle,
        })
    }
}

/// The search settings of `solver` for `dim` design variables, then the command line's
/// `seed` and `budget` if given.
pub fn search_config(
    solver: &SolverSpec,
    dim: usize,
    seed: Option<u64>,
    budget: Option<u64>,
) -> Result<SearchConfig, FieldError> {
    let s = solver;
    let bad = |field: &str, e: SearchError| {
        FieldError::new(format!("optimize.solver.{field}"), e.to_string())
    };
    let at_most = |field: &str, value: Option<usize>, max: usize| match value {
        Some(v) if v > max => Err(FieldError::new(
            format!("optimize.solver.{field}"),
            format!("expected at most {max}, found {v}"),
        )),
        _ => Ok(()),
    };
    at_most("particles", s.particles, MAX_PARTICLES)?;
    at_most("polish", s.polish, MAX_POLISH)?;
    at_most("restarts", s.restarts, MAX_RESTARTS)?;
    if let Some(t) = s.checkpoint_seconds {
        if !(t.is_finite() && t > 0.0 && t <= MAX_CHECKPOINT_SECONDS) {
            return Err(FieldError::new(
                "optimize.solver.checkpoint_seconds",
                format!(
                    "expected a number of seconds > 0 and at most {MAX_CHECKPOINT_SECONDS} (one year), found {t}"
                ),
            ));
        }
    }
    // One swarm's initialisation evaluates every particle once: the budget must cover it.
    let particles = s.particles.unwrap_or(DEFAULT_PARTICLES);
    let total = budget.or(s.budget).unwrap_or(DEFAULT_BUDGET);
    if total < particles as u64 {
        let key = if budget.is_some() {
            "--budget"
        } else {
            "optimize.solver.budget"
        };
        return Err(FieldError::new(
            key,
            format!(
                "expected at least {particles} evaluations (one swarm of optimize.solver.particles = {particles}), found {total}"
            ),
        ));
    }
    // Tuned on the shipped yardsticks (README): many short rounds of small swarms, each
    // round's best two candidates polished by Nelder–Mead, and a final refinement.
    let n = dim as u64;
    let mut c = SearchConfig::default()
        .with_seed(seed.or(s.seed).unwrap_or(0))
        .with_budget(budget.or(s.budget).unwrap_or(DEFAULT_BUDGET))
        .map_err(|e| bad("budget", e))?
        .with_swarm_size(s.particles.unwrap_or(DEFAULT_PARTICLES))
        .map_err(|e| bad("particles", e))?
        .with_swarm_iterations((SWARM_ITERATIONS_PER_VARIABLE * n).max(20))
        .map_err(|e| bad("swarm_iterations", e))?
        .with_swarm_fraction(s.swarm_fraction.unwrap_or(DEFAULT_SWARM_FRACTION))
        .map_err(|e| bad("swarm_fraction", e))?
        .with_polish_count(s.polish.unwrap_or(DEFAULT_POLISH))
        .map_err(|e| bad("polish", e))?
        .with_refine_fraction(DEFAULT_REFINE_FRACTION)
        .map_err(|e| bad("refine", e))?
        .with_nm_sd_tolerance(NM_SD_TOLERANCE)
        .map_err(|e| bad("nm_sd_tolerance", e))?;
    if let Some(r) = s.restarts {
        c = c
            .with_max_restarts(r as u64)
            .map_err(|e| bad("restarts", e))?;
    }
    Ok(c)
}

/// Checkpoint interval of `solver`, seconds.
pub fn checkpoint_seconds(solver: &SolverSpec) -> f64 {
    solver
        .checkpoint_seconds
        .unwrap_or(DEFAULT_CHECKPOINT_SECONDS)
}

/// Validate `[optimize.robust]` against the problem's `[tolerance]`.
fn robust_settings(
    spec: &RobustSpec,
    tolerances: Option<&Tolerances>,
) -> Result<RobustSettings, FieldError> {
    let f = "optimize.robust";
    let tolerances = tolerances.ok_or_else(|| {
        FieldError::new(
            f,
            "robust optimization needs a [tolerance] section to sample",
        )
    })?;
    if tolerances.mass_varies
        || tolerances
            .targets
            .iter()
            .any(|t| matches!(t, Target::Cg(_) | Target::Mass | Target::Inertia(_)))
    {
        return Err(FieldError::new(
            f,
            "robust optimization samples mount tolerances only; remove [tolerance.powertrain] or run `mountopt robust` on the result",
        ));
    }
    let samples = spec.samples.unwrap_or(32);
    if !(2..=MAX_ROBUST_SAMPLES).contains(&samples) {
        return Err(FieldError::new(
            format!("{f}.samples"),
            format!(
                "expected at least 2 and at most {MAX_ROBUST_SAMPLES} samples, found {samples}"
            ),
        ));
    }
    let k = spec.k.unwrap_or(3.0);
    if !(k.is_finite() && (0.0..=MAX_ROBUST_K).contains(&k)) {
        return Err(FieldError::new(
            format!("{f}.k"),
            format!("expected 0 <= k <= {MAX_ROBUST_K}, found {k}"),
        ));
    }
    if let Some(p) = spec.max_violation_probability {
        if !(0.0..=1.0).contains(&p) {
            return Err(FieldError::new(
                format!("{f}.max_violation_probability"),
                format!("expected a probability in [0, 1], found {p}"),
            ));
        }
    }
    let rho = spec.rho.unwrap_or(100.0);
    if !(rho.is_finite() && rho >= 0.0) {
        return Err(FieldError::new(
            format!("{f}.rho"),
            format!("expected a finite weight >= 0, found {rho}"),
        ));
    }
    Ok(RobustSettings {
        samples,
        seed: spec.seed.unwrap_or(0),
        k,
        max_violation_probability: spec.max_violation_probability,
        rho,
    })
}

/// Validate `[optimize.vehicle]`: it needs a `[vehicle]` section (whose frame variant is
/// `vehicle`) and excludes `[optimize.robust]`.
fn vehicle_settings(
    spec: &VehicleOptionSpec,
    vehicle: Option<FrameVariant>,
    robust: bool,
) -> Result<VehicleSettings, FieldError> {
    let f = "optimize.vehicle";
    let variant = vehicle.ok_or_else(|| {
        FieldError::new(
            f,
            "the full-vehicle option needs a [vehicle] section (frame, attachments, suspension) in the same file",
        )
    })?;
    if robust {
        return Err(FieldError::new(
            f,
            "cannot be combined with [optimize.robust]: remove one of the two",
        ));
    }
    let candidates = spec.candidates.unwrap_or(DEFAULT_CANDIDATES);
    if !(1..=MAX_CANDIDATES).contains(&candidates) {
        return Err(FieldError::new(
            format!("{f}.candidates"),
            format!(
                "expected at least 1 and at most {MAX_CANDIDATES} candidates, found {candidates}"
            ),
        ));
    }
    Ok(VehicleSettings {
        evaluate: spec.evaluate,
        candidates,
        stage: VEHICLE_STAGE,
        frame: variant_name(variant),
    })
}
