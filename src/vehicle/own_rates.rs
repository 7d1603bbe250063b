//! The full vehicle's powertrain modes at their own frequencies (`[criteria] modal_rates =
//! "at_mode"`).
//!
//! A stage's system has one real rate per mount spring; for each of the six powertrain
//! modes of the static rates ([`super::coupled`]) the fixed point `f = g(f)` is found as
//! on the 6-DOF model ([`crate::modal_rates::own_frequency`]): `g(f)` is the frequency of
//! that mode with every mount's rates frozen at their storage rates at `f`
//! ([`crate::model::MountLayout::frozen_at`]). The mode is **tracked by its shape**: at
//! each `f` it is the stage mode with the largest mass-weighted MAC against the static
//! mode's full shape (`(φ₀ᵀMφ)² / (φ₀ᵀMφ₀ · φᵀMφ)`), not the `j`-th of a fresh six-of-N
//! selection, which jumps when a frame or suspension mode competes (small margins). The frame and suspension modes, the list of
//! all modes and the transmissibility are those of the static rates (a frame mode has
//! no rate frequency of its own to speak of); the report says which is which.
//! Units: Hz.

use super::coupled::{
    assemble_stage, powertrain_mode, powertrain_shares, solve_stage_below, PowertrainMode,
    StageResult,
};
use super::spec::{VehicleError, VehicleModel};
use crate::modal_rates::own_frequency;
use crate::model::{ModalRates, Problem};
use nalgebra::Matrix6;

/// The six powertrain modes of `at_static` (a stage result with the static rates), each
/// at its own rates, and the stage solves each took. `s1` and `limit_hz` as for
/// [`solve_stage_below`].
pub fn powertrain_modes_at_own_rates(
    problem: &Problem,
    vehicle: &VehicleModel,
    at_static: &StageResult,
    s1: &Matrix6<f64>,
    limit_hz: f64,
) -> Result<(Vec<PowertrainMode>, Vec<u32>), VehicleError> {
    let (stage, variant) = (at_static.system.stage, at_static.system.variant);
    let mut frozen = problem.clone();
    frozen.criteria.modal_rates = ModalRates::Static;
    let m = &at_static.system.m;
    let mut modes = Vec::with_capacity(6);
    let mut solves = Vec::with_capacity(6);
    for (j, start) in at_static.selection.modes.iter().enumerate() {
        let reference = at_static.modes.shapes.column(start.mode - 1).into_owned();
        let m_ref = m * &reference;
        let (_, mode, n) = own_frequency(j + 1, start.frequency_hz, |f| {
            frozen.layout = problem.layout.frozen_at(f);
            let r = solve_stage_below(
                assemble_stage(&frozen, vehicle, stage, variant)?,
                s1,
                limit_hz,
            )?;
            let (mut best, mut mac) = (0, -1.0);
            for k in 0..r.modes.shapes.ncols() {
                let phi = r.modes.shapes.column(k);
                let num = m_ref.dot(&phi);
                // Both shapes are M-normalised: MAC = (φ₀ᵀ M φ)².
                if num * num > mac {
                    (best, mac) = (k, num * num);
                }
            }
            let share = powertrain_shares(
                &r.modes.shapes.columns(best, 1).into_owned(),
                &r.system.m_powertrain,
            )[0];
            let pm = powertrain_mode(&r.system, &r.modes, s1, share, best);
            Ok::<_, VehicleError>((pm.frequency_hz, pm))
        })?;
        modes.push(mode);
        solves.push(n);
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok((modes, solves))
}
