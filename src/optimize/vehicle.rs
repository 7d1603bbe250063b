//! The full-vehicle step of `mountopt optimize` (`[optimize.vehicle]`, with a `[vehicle]`
//! section in the same file): the mounts tuned on a rigid base are judged on the complete
//! vehicle of stage 4 (powertrain on its mounts on the frame, suspension, unsprung masses
//! and tyres; [`crate::vehicle::coupled`]), in the `[vehicle]` section's `frame` variant.
//!
//! **The vehicle objective.** The same terms as on the rigid base ([`crate::objective`]),
//! with the six *powertrain modes* of the vehicle (the modes with the largest share of
//! kinetic energy in the powertrain's six DOFs, ascending in frequency) in place of the six
//! rigid-body modes:
//! - band and separation from their frequencies `f_j` (Hz);
//! - decoupling and targets from the KED of their powertrain part: with `φ_p` the
//!   powertrain rows (at the CG, vehicle axes) of mode j,
//!   `E_kj = φ_kj (M_p φ_pj)_k / (φ_pjᵀ M_p φ_pj)`, i.e. shares of the *powertrain's*
//!   kinetic energy in that mode (each column sums to 1), in the objective's frame;
//! - static limits and rate ratios unchanged (rigid-base statics under gravity and torque
//!   reaction: the frame's own static deflection is not part of the mount limits).
//!
//! **`evaluate = "final"`.** The search runs on the rigid base as without the option (the
//! same evaluations, bit for bit). Afterwards the best `candidates` (default
//! [`DEFAULT_CANDIDATES`]) mutually distinct points the search kept (the overall best and
//! each phase's best, at least the search's `polish_distinct` apart in the L∞ norm of the
//! normalised coordinates) are evaluated on the full stage-4 model (every mode up to the
//! modal limit, [`crate::vehicle::coupled::run_stage`], ≈ 5 ms per design) and re-ranked
//! by their vehicle objective; the vehicle-best candidate is the design written to
//! `best.toml`.
//!
//! **`evaluate = "every"`.** Every candidate of the search is scored with the band and
//! separation terms of the reduced (Craig–Bampton) vehicle's powertrain frequencies
//! ([`ReducedVehicle::powertrain_modes`]); decoupling and targets stay on the rigid-base
//! shapes (the reduced evaluation gives frequencies only). The reduction is built once per
//! run. Afterwards, as with `"final"`, the best `candidates` distinct points are judged
//! on the full model and the full-vehicle best is written to `best.toml`. The reduced
//! and full frequencies of one set of modes agree to ~5e-5 on the shipped frame
//! (`tests/vehicle_stages.rs`), but on a vehicle whose body modes carry nearly as much
//! powertrain energy as the 6th powertrain mode, the two models can pick different
//! modes for the six (the selection is by energy share, and the 6th/7th margin is then
//! ~0), and a search left to itself drifts to exactly such designs; judging the final
//! candidates on the full model keeps that from deciding `best.toml`, and the run warns
//! whenever the two models disagree by more than [`REDUCED_FULL_TOLERANCE`].
//!
//! Units: frequencies Hz, energy shares % (in reports), objective terms as in
//! [`crate::objective`].

use super::evaluator::{Assessment, DesignEvaluator};
pub use super::vehicle_step::{
    Figures, VehicleSettings, VehicleStep, DEFAULT_CANDIDATES, VEHICLE_STAGE,
};
use crate::problem::raw_optimize::VehicleEvaluate;
use crate::search::SearchResult;
use rayon::prelude::*;
use serde::Serialize;

/// A design judged on the rigid base and on the vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// Rank by the search's own cost (1 = the search's best; 0 for the nominal design):
    /// the rigid-base objective with `"final"`, the reduced-vehicle one with `"every"`.
    pub search_rank: usize,
    /// Rank by the full-vehicle objective (1 = written to `best.toml`).
    pub vehicle_rank: usize,
    /// Normalised coordinates.
    pub point: Vec<f64>,
    /// Design variables, file units, by label.
    pub variables: Vec<(String, f64)>,
    /// On the rigid base (the 6-DOF model of `mountopt analyze`).
    pub rigid_base: Figures,
    /// On the full stage-4 vehicle.
    pub vehicle: Figures,
    /// On the reduced vehicle, as the search saw it (`"every"` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduced: Option<Figures>,
}

/// The full-vehicle part of a run's outcome (`summary.json`'s `vehicle`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleOutcome {
    /// Settings.
    pub settings: VehicleSettings,
    /// The nominal design.
    pub nominal: Candidate,
    /// The candidates in vehicle-rank order: the first is the design in `best.toml`.
    pub candidates: Vec<Candidate>,
    /// Which candidate was written to `best.toml`, and why.
    pub chosen: String,
    /// Suspicious figures, one sentence each (e.g. the reduced and the full model
    /// selecting different powertrain modes).
    pub warnings: Vec<String>,
}

/// Largest relative difference between a design's reduced and full-model powertrain
/// frequencies above which the run warns (the reduction itself is ~1e-4 on the shipped
/// frame; a larger gap means the two models selected different modes).
pub const REDUCED_FULL_TOLERANCE: f64 = 5e-3;

/// A candidate's rigid-base, reduced and full figures.
fn judge(
    ev: &DesignEvaluator,
    step: &VehicleStep,
    a: &Assessment,
    search_rank: usize,
) -> Candidate {
    let rigid = ev.assess_rigid(&a.u);
    let reduced = a.vehicle_frequencies_hz.map(|f| Figures {
        model: "reduced",
        frequencies_hz: f,
        powertrain_energy_percent: None,
        dominant: None,
        margin_percent: None,
        terms: a.terms,
        violations: a.violations,
        error: None,
    });
    Candidate {
        search_rank,
        vehicle_rank: 0,
        point: a.u.clone(),
        variables: ev.variable_values(&a.u),
        rigid_base: Figures::rigid_base(
            rigid.terms,
            rigid.violations,
            rigid.modal.frequencies_hz.into(),
        ),
        vehicle: step.full(&ev.problem, &ev.objective, &a.layout),
        reduced,
    }
}

/// The search's best distinct points, best first: the overall best, then each phase's
/// best, skipping points within `distinct` (L∞, normalised coordinates) of one already
/// taken, at most `count`.
pub fn distinct_candidates(result: &SearchResult, count: usize, distinct: f64) -> Vec<Vec<f64>> {
    let mut pool: Vec<(f64, &[f64])> = vec![(result.best_cost, &result.best_point[..])];
    pool.extend(
        result
            .phases
            .iter()
            .map(|p| (p.best_cost, &p.best_point[..])),
    );
    // Stable: equal costs keep the engine's order (overall best first).
    pool.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<Vec<f64>> = Vec::new();
    for (_, p) in pool {
        if out.len() == count {
            break;
        }
        if p.is_empty() || !p.iter().all(|x| x.is_finite()) {
            continue;
        }
        let far = out.iter().all(|q| {
            q.iter()
                .zip(p)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                >= distinct
        });
        if far {
            out.push(p.to_vec());
        }
    }
    out
}

/// The vehicle step after the search: judge the nominal design and the search's best
/// distinct candidates on the full model, re-rank them by the full-vehicle objective,
/// and return them with the design for `best.toml` first. `best` is the search's best
/// assessment (the only candidate if the search kept no other).
pub fn after_search(
    ev: &DesignEvaluator,
    step: &VehicleStep,
    result: &SearchResult,
    before: &Assessment,
    best: &Assessment,
    distinct: f64,
) -> (VehicleOutcome, Assessment) {
    // The search's best distinct points, ranked by the search's own cost (the scalar
    // re-assessment the report shows: rigid-base J with "final", reduced-vehicle J with
    // "every").
    let mut assessed: Vec<Assessment> =
        distinct_candidates(result, step.settings.candidates, distinct)
            .iter()
            .map(|u| ev.assess(u))
            .collect();
    if assessed.is_empty() {
        assessed.push(best.clone());
    }
    assessed.sort_by(|a, b| a.terms.total.total_cmp(&b.terms.total));
    // The full-model solves are independent: run them side by side (each result depends
    // only on its design, so the order and the figures do not depend on the threads).
    let (nominal, mut cands) = rayon::join(
        || judge(ev, step, before, 0),
        || {
            assessed
                .into_par_iter()
                .enumerate()
                .map(|(i, a)| (judge(ev, step, &a, i + 1), a))
                .collect::<Vec<(Candidate, Assessment)>>()
        },
    );
    // Stable: a tie on the vehicle keeps the search's order.
    cands.sort_by(|a, b| a.0.vehicle.terms.total.total_cmp(&b.0.vehicle.terms.total));
    for (r, (c, _)) in cands.iter_mut().enumerate() {
        c.vehicle_rank = r + 1;
    }
    let first = &cands[0].0;
    let chosen = match step.settings.evaluate {
        VehicleEvaluate::Final if first.search_rank == 1 => format!(
            "candidate 1 of {}: the search's best on the rigid base (J {:.6}) is also the best on the stage-{} vehicle (J {:.6})",
            cands.len(), first.rigid_base.terms.total, step.settings.stage, first.vehicle.terms.total
        ),
        VehicleEvaluate::Final => {
            let top = cands.iter().find(|c| c.0.search_rank == 1).map(|c| &c.0);
            format!(
                "candidate {} of {} by the rigid-base objective: the lowest objective on the stage-{} vehicle (J {:.6}; rigid base J {:.6}); the search's best on the rigid base has vehicle J {:.6} (rigid base J {:.6})",
                first.search_rank,
                cands.len(),
                step.settings.stage,
                first.vehicle.terms.total,
                first.rigid_base.terms.total,
                top.map_or(f64::NAN, |c| c.vehicle.terms.total),
                top.map_or(f64::NAN, |c| c.rigid_base.terms.total),
            )
        }
        VehicleEvaluate::Every if first.search_rank == 1 => format!(
            "candidate 1 of {}: the search's best on the reduced stage-{} vehicle (J {:.6}) is also the best on the full model (J {:.6}; rigid base J {:.6})",
            cands.len(),
            step.settings.stage,
            first.reduced.as_ref().map_or(f64::NAN, |r| r.terms.total),
            first.vehicle.terms.total,
            first.rigid_base.terms.total
        ),
        VehicleEvaluate::Every => {
            let top = cands.iter().find(|c| c.0.search_rank == 1).map(|c| &c.0);
            let reduced = |c: &Candidate| c.reduced.as_ref().map_or(f64::NAN, |r| r.terms.total);
            format!(
                "candidate {} of {} by the reduced-vehicle objective: the lowest objective on the full stage-{} vehicle (J {:.6}; reduced J {:.6}; rigid base J {:.6}); the search's best on the reduced vehicle has full-model J {:.6} (reduced J {:.6})",
                first.search_rank,
                cands.len(),
                step.settings.stage,
                first.vehicle.terms.total,
                reduced(first),
                first.rigid_base.terms.total,
                top.map_or(f64::NAN, |c| c.vehicle.terms.total),
                top.map_or(f64::NAN, reduced),
            )
        }
    };
    let best_assessment = cands[0].1.clone();
    let candidates: Vec<Candidate> = cands.into_iter().map(|(c, _)| c).collect();
    let mut warnings = Vec::new();
    for (name, c) in std::iter::once(("the nominal design".to_string(), &nominal)).chain(
        candidates
            .iter()
            .map(|c| (format!("candidate #{}", c.vehicle_rank), c)),
    ) {
        let Some(r) = &c.reduced else { continue };
        let gap = r
            .frequencies_hz
            .iter()
            .zip(&c.vehicle.frequencies_hz)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1e-300))
            .fold(0.0, f64::max);
        if gap > REDUCED_FULL_TOLERANCE || gap.is_nan() {
            warnings.push(format!(
                "{name}: the reduced and the full vehicle model differ by {:.1} % in a powertrain frequency: they selected different modes (full-model margin between the 6th and 7th powertrain shares {:.3} points); the full-model figures are the ones to trust",
                100.0 * gap,
                c.vehicle.margin_percent.unwrap_or(f64::NAN)
            ));
        }
    }
    if let Some(e) = candidates.iter().find_map(|c| c.vehicle.error.as_ref()) {
        warnings.push(format!(
            "a candidate could not be solved on the full vehicle: {e}"
        ));
    }
    let outcome = VehicleOutcome {
        settings: step.settings,
        nominal,
        candidates,
        chosen,
        warnings,
    };
    (outcome, best_assessment)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::{PhaseEnd, PhaseInfo, PhaseKind};

    fn phase(cost: f64, p: [f64; 2]) -> PhaseInfo {
        PhaseInfo {
            kind: PhaseKind::Polish { candidate: 0 },
            evaluations: 1,
            iterations: 1,
            best_cost: cost,
            best_point: p.to_vec(),
            end: PhaseEnd::Converged,
        }
    }

    #[test]
    fn candidates_are_the_best_distinct_points_best_first() {
        let result = SearchResult {
            best_point: vec![0.5, 0.5],
            best_cost: 1.0,
            evaluations: 10,
            iterations: 5,
            interrupted: false,
            phases: vec![
                phase(3.0, [0.1, 0.9]),
                phase(1.0, [0.5, 0.5]),   // the overall best again
                phase(1.5, [0.52, 0.49]), // within 0.05 of it (L∞ 0.02)
                phase(2.0, [0.5, 0.6]),   // 0.1 away in y
                phase(f64::NAN, [f64::NAN, 0.0]),
                phase(4.0, [0.0, 0.0]),
            ],
            history: vec![],
        };
        let c = distinct_candidates(&result, 3, 0.05);
        assert_eq!(c, vec![vec![0.5, 0.5], vec![0.5, 0.6], vec![0.1, 0.9]]);
        // All distinct finite points when the count allows it; NaN points never.
        let all = distinct_candidates(&result, 10, 0.05);
        assert_eq!(all.len(), 4);
        assert!(all.iter().flatten().all(|x| x.is_finite()));
        // With no distance requirement the near-duplicate is kept, duplicates are not.
        assert_eq!(distinct_candidates(&result, 10, 1e-12).len(), 5);
    }
}
