//! The vehicle of an optimization run (`[optimize.vehicle]` with a `[vehicle]` section):
//! the validated settings, the vehicle model and, for `evaluate = "every"`, its reduction
//! built once; and one design's [`Figures`] on a model. What the step does with them
//! (the vehicle objective, `"final"` and `"every"`) is in [`super::vehicle`]. This module
//! knows nothing of the design evaluator, which holds a [`VehicleStep`].
//!
//! Units: frequencies Hz, energy shares %, objective terms as in [`crate::objective`].

use crate::model::{MountLayout, Problem};
use crate::objective::{Objective, Terms, Violations, NON_FINITE_COST};
use crate::problem::raw_optimize::VehicleEvaluate;
use crate::problem::raw_vehicle::FrameVariant;
use crate::vehicle::cb::ReducedVehicle;
use crate::vehicle::coupled::run_stage;
use crate::vehicle::spec::{VehicleError, VehicleModel};
use nalgebra::Matrix6;
use serde::Serialize;

pub use super::setup::{VehicleSettings, DEFAULT_CANDIDATES, VEHICLE_STAGE};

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

impl VehicleStep {
    /// The step of the validated `settings` on `model` (the problem's `[vehicle]`); builds
    /// the reduced vehicle (once, ~0.1 s in release) for `evaluate = "every"`.
    pub fn new(
        problem: &Problem,
        model: &VehicleModel,
        settings: VehicleSettings,
    ) -> Result<Self, VehicleError> {
        if crate::modal_rates::effective(problem) == crate::model::ModalRates::AtMode {
            return Err(VehicleError::AtModeInSearch);
        }
        let variant = model.variant;
        let reduced = match settings.evaluate {
            VehicleEvaluate::Every => Some(ReducedVehicle::new(problem, model)?),
            VehicleEvaluate::Final => None,
        };
        Ok(Self {
            settings,
            model: model.clone(),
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
