//! The mount-design objective as seen by the search engine: normalised coordinates in,
//! a finite cost out, many designs at once.
//!
//! Batched path ([`BatchObjective::eval_batch`]): designs are decoded and their stiffness
//! matrices assembled one by one into an [`crate::eigen6::batch::Batch`] of
//! [`crate::eigen6::lanes::LANES`] problems, the block's generalised eigenproblems
//! are solved together by the SIMD Jacobi kernel of [`crate::eigen6`], then each lane's
//! objective terms are added. Scratch memory is per thread and reused, so the hot path
//! allocates nothing after its first call on a thread. A point's value depends only on
//! the point and its fixed position in the batch, so results are reproducible whatever
//! the thread count (the engine chunks batches deterministically).
//!
//! With `[optimize.vehicle] evaluate = "every"` ([`super::vehicle`]) each point instead
//! takes the scalar rigid-base solve for its mode shapes (decoupling, targets) and the
//! reduced vehicle's six powertrain frequencies for the band and separation terms; the
//! rigid-base path above is unchanged (one branch per batch).
//!
//! Dynamic rates (`[criteria] modal_rates`, [`crate::modal_rates`]): with `at_frequency`
//! the batched path assembles the spectral `K` from the storage rates at that frequency
//! (the layout terms keep the static `K`); with `at_mode` every design takes the scalar
//! iterative solve. Where every mount's storage rate is constant (static and
//! Kelvin–Voigt laws) both are the static modes, and the static path is used.

use super::setup::RobustSettings;
use super::vehicle_step::VehicleStep;
use crate::design::{DesignSpace, Param};
use crate::eigen6::batch::Batch;
use crate::eigen6::lanes::{MassLanes, LANES};
use crate::eigen6::MassFactor6;
use crate::error::FieldError;
use crate::modal::{ModalResult, ModalSolver};
use crate::modal_rates;
use crate::model::{ModalRates, MountLayout, Problem};
use crate::objective::{Objective, Terms, Violations, NON_FINITE_COST};
use crate::problem::raw_optimize::SolverSpec;
use crate::problem::{LoadedProblem, ProblemSource};
use crate::search::BatchObjective;
use crate::tolerance::Tolerances;
use crate::vehicle::cb::{ReducedVehicle, ReducedWorkspace};
use nalgebra::{Matrix6, Vector3};
use std::cell::RefCell;
use std::f64::consts::PI;
use std::sync::Arc;

/// Everything needed to score a design vector.
#[derive(Debug, Clone)]
pub struct DesignEvaluator {
    /// The validated problem (nominal design).
    pub problem: Problem,
    /// The file as parsed: for `best.toml` and the run identity only.
    pub source: ProblemSource,
    /// `[optimize.solver]` (validated; [`super::setup::search_config`]).
    pub search: SolverSpec,
    /// `[optimize.robust]`, if any.
    pub robust: Option<RobustSettings>,
    /// The validated `[tolerance]` section's tolerances (robust optimization samples them).
    pub tolerances: Option<Tolerances>,
    /// Design variables.
    pub space: DesignSpace,
    /// Objective terms.
    pub objective: Objective,
    solver: ModalSolver,
    factor: MassFactor6,
    mass_lanes: MassLanes,
    cg: Vector3<f64>,
    vehicle: Option<Arc<VehicleStep>>,
    /// The modal rates in effect (`Static` when every storage rate is constant).
    rates: ModalRates,
}

/// A design's full assessment (for reports; allocates).
#[derive(Debug, Clone)]
pub struct Assessment {
    /// Normalised coordinates.
    pub u: Vec<f64>,
    /// Decoded layout, SI.
    pub layout: MountLayout,
    /// Modes.
    pub modal: ModalResult,
    /// Objective terms.
    pub terms: Terms,
    /// Constraint violations.
    pub violations: Violations,
    /// The reduced vehicle's six powertrain frequencies (Hz) that the band and separation
    /// terms used (`[optimize.vehicle] evaluate = "every"` only; else the terms use
    /// `modal`'s).
    pub vehicle_frequencies_hz: Option<[f64; 6]>,
}

/// Blocks of at most this many designs use the scalar kernel.
const SCALAR_BELOW: usize = 2;

thread_local! {
    static SCRATCH: RefCell<Option<MountLayout>> = const { RefCell::new(None) };
}

impl DesignEvaluator {
    /// Build from a problem with an `[optimize]` section (validated at load).
    pub fn new(problem: &LoadedProblem) -> Result<Self, FieldError> {
        let setup = problem.optimize.as_ref().ok_or_else(|| {
            FieldError::new(
                "optimize",
                "the problem has no [optimize] section: nothing to optimize",
            )
        })?;
        // Not a load error: an `[optimize]` with only an objective is how a file sets the
        // objective that `robust` reports.
        if setup.space.variables.is_empty() {
            return Err(FieldError::new(
                "optimize.mount",
                "the design space is empty: give at least one free stiffness, angle, position or catalogue in [[optimize.mount]]",
            ));
        }
        let m = problem.mass_matrix();
        let solver = ModalSolver::new(&m)
            .map_err(|e| FieldError::new("powertrain.inertia", e.to_string()))?;
        let factor = MassFactor6::new(&m).ok_or_else(|| {
            FieldError::new("powertrain.inertia", "mass matrix not positive definite")
        })?;
        let vehicle = match (setup.vehicle, &problem.vehicle) {
            (Some(settings), Some(model)) => Some(Arc::new(
                VehicleStep::new(problem, model, settings)
                    .map_err(|e| FieldError::new("vehicle", e.to_string()))?,
            )),
            _ => None,
        };
        Ok(Self {
            problem: problem.problem.clone(),
            source: problem.source.clone(),
            search: setup.solver,
            robust: setup.robust,
            tolerances: problem.tolerance.as_ref().map(|t| t.tolerances.clone()),
            space: setup.space.clone(),
            objective: setup.objective.clone(),
            solver,
            mass_lanes: MassLanes::splat(&factor),
            factor,
            cg: problem.powertrain.cg,
            vehicle,
            rates: modal_rates::effective(&problem.problem),
        })
    }

    /// Labels and values of the design variables at `u`, in file units.
    pub fn variable_values(&self, u: &[f64]) -> Vec<(String, f64)> {
        let units = &self.problem.units;
        self.space
            .variables
            .iter()
            .zip(u)
            .map(|(v, &x)| {
                let val = v.value(x);
                let shown = match v.param {
                    Param::Rate(_) => val / units.stiffness_to_si(),
                    Param::Angle(_) => val / units.angle_to_si(),
                    Param::Position(_) => val / units.length_to_si(),
                    Param::Part => (x.clamp(0.0, 1.0) * v.hi).floor().min(v.hi - 1.0),
                };
                (v.label.clone(), shown)
            })
            .collect()
    }

    /// The full-vehicle step (`[optimize.vehicle]`), if any.
    pub fn vehicle(&self) -> Option<&VehicleStep> {
        self.vehicle.as_deref()
    }

    /// The reduced vehicle used inside the loop (`evaluate = "every"`), if any.
    fn in_loop(&self) -> Option<&ReducedVehicle> {
        self.vehicle.as_ref().and_then(|v| v.reduced())
    }

    /// The CG, m.
    pub fn cg(&self) -> &Vector3<f64> {
        &self.cg
    }

    /// Full assessment of design `u` with the scalar modal solver, on the objective the
    /// search minimises (with `evaluate = "every"`, the reduced vehicle's frequencies).
    pub fn assess(&self, u: &[f64]) -> Assessment {
        let mut a = self.assess_rigid(u);
        if let Some(rv) = self.in_loop() {
            let f = reduced_frequencies(rv, &a.layout);
            let k = a.layout.stiffness_matrix(&self.cg);
            let (mut t, mut v) = (Terms::default(), Violations::default());
            self.objective
                .layout_terms(&a.layout, &self.cg, &k, &mut t, &mut v);
            self.objective.shape_terms(&a.modal.modes, &mut t, &mut v);
            self.objective.frequency_terms(&f, &mut t, &mut v);
            self.objective.finish(&mut t, &mut v);
            a.terms = t;
            a.violations = v;
            a.vehicle_frequencies_hz = Some(f);
        }
        a
    }

    /// The modes of `layout` with the modal rates in effect (an `at_mode` solve that does
    /// not converge gives NaN frequencies: the design costs [`NON_FINITE_COST`]).
    /// Allocation-free.
    pub fn modes(&self, layout: &MountLayout) -> ModalResult {
        match self.rates {
            ModalRates::Static => self.solver.solve(&layout.stiffness_matrix(&self.cg)),
            rates => match modal_rates::solve_modes(&self.solver, layout, &self.cg, rates) {
                Ok(d) => d.modal,
                Err(_) => {
                    let mut m = self.solver.solve(&layout.stiffness_matrix(&self.cg));
                    m.frequencies_hz.fill(f64::NAN);
                    m
                }
            },
        }
    }

    /// The stiffness the batched modal solve uses: static, or the storage rates at
    /// `at_frequency`'s frequency.
    #[inline]
    fn spectral_k(&self, layout: &MountLayout, k_static: &Matrix6<f64>) -> Matrix6<f64> {
        match self.rates {
            ModalRates::AtFrequency(f) => layout.stiffness_matrix_at(&self.cg, f),
            _ => *k_static,
        }
    }

    /// One design with `at_mode` rates (scalar, iterative).
    fn eval_at_mode(&self, u: &[f64], layout: &mut MountLayout) -> f64 {
        self.space.decode_into(u, layout);
        let k = layout.stiffness_matrix(&self.cg);
        let modal = self.modes(layout);
        let f: [f64; 6] = modal.frequencies_hz.into();
        let total = self
            .objective
            .evaluate(&f, &modal.modes, layout, &self.cg, &k)
            .0
            .total;
        if total.is_finite() {
            total
        } else {
            NON_FINITE_COST
        }
    }

    /// Full assessment of design `u` on the rigid base (the 6-DOF model of `mountopt
    /// analyze`), whatever `[optimize.vehicle]` says.
    pub fn assess_rigid(&self, u: &[f64]) -> Assessment {
        let layout = self.space.decode(u);
        let k = layout.stiffness_matrix(&self.cg);
        let modal = self.modes(&layout);
        let f: [f64; 6] = modal.frequencies_hz.into();
        let (terms, violations) = self
            .objective
            .evaluate(&f, &modal.modes, &layout, &self.cg, &k);
        Assessment {
            u: u.to_vec(),
            layout,
            modal,
            terms,
            violations,
            vehicle_frequencies_hz: None,
        }
    }

    /// Cost of one design with the scalar solver, decoding into `layout` (a clone of the
    /// nominal layout). Allocation-free on the rigid base.
    pub fn cost_scalar(&self, u: &[f64], layout: &mut MountLayout) -> f64 {
        if let Some(rv) = self.in_loop() {
            return self.eval_vehicle(u, layout, rv);
        }
        if self.rates == ModalRates::AtMode {
            return self.eval_at_mode(u, layout);
        }
        self.space.decode_into(u, layout);
        let k = layout.stiffness_matrix(&self.cg);
        let modal = self.solver.solve(&self.spectral_k(layout, &k));
        let f: [f64; 6] = modal.frequencies_hz.into();
        self.objective
            .evaluate(&f, &modal.modes, layout, &self.cg, &k)
            .0
            .total
    }

    /// One design through the scalar Jacobi kernel (Nelder–Mead's single points: a SIMD
    /// block of one would do eight problems' work).
    fn eval_single(&self, u: &[f64], layout: &mut MountLayout) -> f64 {
        self.space.decode_into(u, layout);
        let k = layout.stiffness_matrix(&self.cg);
        let (mut t, mut v) = (Terms::default(), Violations::default());
        self.objective
            .layout_terms(layout, &self.cg, &k, &mut t, &mut v);
        let g = self.factor.solve(&self.spectral_k(layout, &k));
        let f: [f64; 6] = g.eigenvalues.map(|l| l.max(0.0).sqrt() / (2.0 * PI)).into();
        self.objective.spectral_terms(&f, &g.modes, &mut t, &mut v);
        self.objective.finish(&mut t, &mut v);
        t.total
    }

    /// One design with the reduced vehicle's frequency terms (`evaluate = "every"`).
    /// Allocation-free after a thread's first call (see [`reduced_frequencies`]).
    fn eval_vehicle(&self, u: &[f64], layout: &mut MountLayout, rv: &ReducedVehicle) -> f64 {
        self.space.decode_into(u, layout);
        let k = layout.stiffness_matrix(&self.cg);
        let (mut t, mut v) = (Terms::default(), Violations::default());
        self.objective
            .layout_terms(layout, &self.cg, &k, &mut t, &mut v);
        let g = self.factor.solve(&self.spectral_k(layout, &k));
        self.objective.shape_terms(&g.modes, &mut t, &mut v);
        let f = reduced_frequencies(rv, layout);
        self.objective.frequency_terms(&f, &mut t, &mut v);
        self.objective.finish(&mut t, &mut v);
        t.total
    }

    fn eval_block(&self, points: &[f64], out: &mut [f64], layout: &mut MountLayout) {
        let n = self.space.dim();
        let count = out.len();
        debug_assert!(count <= LANES);
        let mut batch = Batch::new();
        let mut terms = [Terms::default(); LANES];
        let mut viol = [Violations::default(); LANES];
        for lane in 0..count {
            let u = &points[lane * n..(lane + 1) * n];
            self.space.decode_into(u, layout);
            let k = layout.stiffness_matrix(&self.cg);
            self.objective
                .layout_terms(layout, &self.cg, &k, &mut terms[lane], &mut viol[lane]);
            batch.set(lane, &self.spectral_k(layout, &k));
        }
        batch.solve(count, &self.mass_lanes);
        for lane in 0..count {
            let f = batch.frequencies_hz(lane);
            let modes = batch.modes(lane);
            let (t, v) = (&mut terms[lane], &mut viol[lane]);
            self.objective.spectral_terms(&f, &modes, t, v);
            self.objective.finish(t, v);
            out[lane] = if t.total.is_finite() {
                t.total
            } else {
                NON_FINITE_COST
            };
        }
    }
}

impl BatchObjective for DesignEvaluator {
    fn dim(&self) -> usize {
        self.space.dim()
    }

    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        let n = self.space.dim();
        SCRATCH.with(|cell| {
            let mut slot = cell.borrow_mut();
            let fits = slot
                .as_ref()
                .is_some_and(|l| l.mounts.len() == self.space.nominal.mounts.len());
            if !fits {
                *slot = Some(self.space.nominal.clone());
            }
            let layout = slot.as_mut().expect("scratch layout");
            if let Some(rv) = self.in_loop() {
                for (p, o) in points.chunks_exact(n).zip(out.iter_mut()) {
                    *o = self.eval_vehicle(p, layout, rv);
                }
                return;
            }
            if self.rates == ModalRates::AtMode {
                for (p, o) in points.chunks_exact(n).zip(out.iter_mut()) {
                    *o = self.eval_at_mode(p, layout);
                }
                return;
            }
            for (pc, oc) in points.chunks(n * LANES).zip(out.chunks_mut(LANES)) {
                if oc.len() <= SCALAR_BELOW {
                    for (p, o) in pc.chunks_exact(n).zip(oc.iter_mut()) {
                        *o = self.eval_single(p, layout);
                    }
                } else {
                    self.eval_block(pc, oc, layout);
                }
            }
        });
    }
}

/// The reduced vehicle's six powertrain frequencies (Hz) of `layout`, solved in this
/// thread's workspace (created on a thread's first call and resized by the solver if a
/// different vehicle needs it), so the search loop allocates nothing per design.
fn reduced_frequencies(rv: &ReducedVehicle, layout: &MountLayout) -> [f64; 6] {
    thread_local! {
        static WORKSPACE: std::cell::RefCell<ReducedWorkspace> =
            std::cell::RefCell::new(ReducedWorkspace::new(0));
    }
    WORKSPACE.with(|ws| rv.powertrain_modes_with(layout, &mut ws.borrow_mut()))
}
