//! The vehicle of an optimization run (`[optimize.vehicle]` with a `[vehicle]` section):
//! the validated settings, the vehicle model and, for `evaluate = "every"`, its reduction
//! built once; and one design's [`Figures`] on a model. What the step does with them
//! (the vehicle objective, `"final"` and `"every"`) is in [`super::vehicle`]. This module
//! knows nothing of the design evaluator, which holds a [`VehicleStep`].
//!
//! Units: frequencies Hz, energy shares %, objective terms as in [`crate::objective`].

use crate::error::FieldError;
use crate::model::{MountLayout, Problem};
use crate::objective::{Objective, Terms, Violations, NON_FINITE_COST};
use crate::problem::raw_optimize::{VehicleEvaluate, VehicleOptionSpec};
use crate::problem::raw_vehicle::FrameVariant;
use crate::problem::LoadedProblem;
use crate::vehicle::cb::ReducedVehicle;
use crate::vehicle::coupled::{run_stage, variant_name};
use crate::vehicle::spec::{VehicleError, VehicleModel};
use nalgebra::Matrix6;
use serde::Serialize;

/// Default number of candidates re-ranked on the vehicle with `evaluate = "final"`.
pub const DEFAULT_CANDIDATES: usize = 5;
/// The vehicle stage the optimizer evaluates: the complete vehicle (frame, suspension,
/// unsprung masses, tyres).
pub const VEHICLE_STAGE: u8 = 4;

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

/// The vehicle of an optimization run: the validated model, and the reduction when it is
/// used inside the loop.
#[derive(Debug, Clone)]
pub struct VehicleStep {
    /// Settings.
    pub settings: VehicleSettings,
    /// The validated `[vehicle]` section (SI).
    pub model: VehicleModel,
    variant: FrameVariant,
    reduced: Option<ReducedVehicle>,
}

fn vehicle_field(e: VehicleError) -> FieldError {
    FieldError::new("vehicle", e.to_string())
}

impl VehicleStep {
    /// Validate `spec` against `problem` (which must have a `[vehicle]` section); builds
    /// the reduced vehicle (once, ~0.1 s in release) for `evaluate = "every"`.
    pub fn new(problem: &LoadedProblem, spec: &VehicleOptionSpec) -> Result<Self, FieldError> {
        let f = "optimize.vehicle";
        if problem.source.vehicle().is_none() {
            return Err(FieldError::new(
                f,
                "the full-vehicle option needs a [vehicle] section (frame, attachments, suspension) in the same file",
            ));
        }
        if problem
            .source
            .optimize()
            .is_some_and(|o| o.robust.is_some())
        {
            return Err(FieldError::new(
                f,
                "cannot be combined with [optimize.robust]: remove one of the two",
            ));
        }
        let candidates = spec.candidates.unwrap_or(DEFAULT_CANDIDATES);
        if candidates == 0 {
            return Err(FieldError::new(
                format!("{f}.candidates"),
                "expected at least 1 candidate, found 0",
            ));
        }
        let model = VehicleModel::from_problem(problem).map_err(vehicle_field)?;
        let variant = model.variant;
        let reduced = match spec.evaluate {
            VehicleEvaluate::Every => Some(ReducedVehicle::new(problem).map_err(vehicle_field)?),
            VehicleEvaluate::Final => None,
        };
        Ok(Self {
            settings: VehicleSettings {
                evaluate: spec.evaluate,
                candidates,
                stage: VEHICLE_STAGE,
                frame: variant_name(variant),
            },
            model,
            variant,
            reduced,
        })
    }

    /// The reduced vehicle (`evaluate = "every"` only).
    pub fn reduced(&self) -> Option<&ReducedVehicle> {
        self.reduced.as_ref()
    }

    /// The figures of `layout` (the problem's mounts, same order) on the full stage-4
    /// model: powertrain modes and the vehicle objective (module docs). A failed solve is
    /// reported in `error` with the cost [`NON_FINITE_COST`].
    pub fn full(&self, problem: &Problem, objective: &Objective, layout: &MountLayout) -> Figures {
        let mut p = problem.clone();
        p.layout = layout.clone();
        let cg = problem.powertrain.cg;
        let k = layout.stiffness_matrix(&cg);
        let (mut t, mut v) = (Terms::default(), Violations::default());
        objective.layout_terms(layout, &cg, &k, &mut t, &mut v);
        match run_stage(&p, &self.model, self.settings.stage, self.variant) {
            Ok(r) => {
                let sel = &r.selection;
                let mut f = [0.0; 6];
                let mut shapes = Matrix6::zeros();
                let mut share = [0.0; 6];
                let mut dominant = [""; 6];
                for (c, m) in sel.modes.iter().enumerate().take(6) {
                    f[c] = m.frequency_hz;
                    share[c] = m.powertrain_energy_percent;
                    dominant[c] = m.dominant;
                    for i in 0..6 {
                        shapes[(i, c)] = r.modes.shapes[(i, m.mode - 1)];
                    }
                }
                objective.shape_terms(&shapes, &mut t, &mut v);
                objective.frequency_terms(&f, &mut t, &mut v);
                objective.finish(&mut t, &mut v);
                Figures {
                    model: "full",
                    frequencies_hz: f,
                    powertrain_energy_percent: Some(share),
                    dominant: Some(dominant),
                    margin_percent: sel.margin_percent,
                    terms: t,
                    violations: v,
                    error: None,
                }
            }
            Err(e) => {
                t.total = NON_FINITE_COST;
                v.feasible = false;
                Figures {
                    model: "full",
                    frequencies_hz: [f64::NAN; 6],
                    powertrain_energy_percent: None,
                    dominant: None,
                    margin_percent: None,
                    terms: t,
                    violations: v,
                    error: Some(e.to_string()),
                }
            }
        }
    }
}

/// One design's figures on one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figures {
    /// `"rigid_base"` (the 6-DOF model), `"full"` (stage-4 vehicle, all DOFs) or
    /// `"reduced"` (the Craig–Bampton vehicle).
    pub model: &'static str,
    /// The six (powertrain) mode frequencies, Hz, ascending.
    pub frequencies_hz: [f64; 6],
    /// Share of each mode's kinetic energy in the powertrain DOFs, % (full model only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub powertrain_energy_percent: Option<[f64; 6]>,
    /// Dominant DOF of each mode (`"x"` … `"rz"`, full model only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dominant: Option<[&'static str; 6]>,
    /// Smallest selected powertrain share minus the largest unselected one, percentage
    /// points (full model only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin_percent: Option<f64>,
    /// Objective terms on this model.
    pub terms: Terms,
    /// Constraint violations on this model.
    pub violations: Violations,
    /// Why the model could not be solved (cost then 1e12).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl Figures {
    /// The rigid-base figures of an assessment.
    pub fn rigid_base(terms: Terms, violations: Violations, f: [f64; 6]) -> Self {
        Figures {
            model: "rigid_base",
            frequencies_hz: f,
            powertrain_energy_percent: None,
            dominant: None,
            margin_percent: None,
            terms,
            violations,
            error: None,
        }
    }
}
