//! Bounded Nelder–Mead: argmin's [`NelderMead`] on an unbounded image of the box.
//!
//! argmin's Nelder–Mead has no bounds, and it misbehaves on non-finite costs (it loops
//! on ∞ and errors on NaN: argmin issues #600/#601). We therefore let it move freely in
//! `t ∈ ℝⁿ` and evaluate the objective at
//!
//! ```text
//!     u_d = (1 − cos(π t_d)) / 2          (component-wise, u ∈ [0,1]ⁿ)
//! ```
//!
//! a smooth, even, 2-periodic map of ℝ onto \[0,1\]: every point ever evaluated is inside
//! the box, and a minimiser on a face (`u_d = 0` at `t_d = 0`, `u_d = 1` at `t_d = 1`) is
//! an ordinary interior minimum in `t` (`du/dt = 0` there), so it stays reachable.
//! The inverse used to start from a box point is `t_d = arccos(1 − 2u_d)/π ∈ [0,1]`.
//! The cost given to Nelder–Mead is the sanitised one ([`Evaluator`]), hence always
//! finite; a non-finite `t` (which cannot arise from finite vertices) is given the
//! penalty without calling the objective.
//!
//! The initial simplex is `t₀` and `t₀ + h·e_d`, `d = 1..n` (`h` in t units; around
//! `u = 1/2`, `h` moves `u` by about `π h/2`).

use std::cell::RefCell;
use std::f64::consts::PI;

use argmin::core::{CostFunction, Executor, IterState, State};
use argmin::solver::neldermead::NelderMead;

use super::objective::{BatchObjective, Evaluator};
use super::SearchError;

/// argmin's Nelder–Mead on `Vec<f64>` parameters (t coordinates).
pub type BoxNelderMead = NelderMead<Vec<f64>, f64>;

/// argmin state used by [`BoxNelderMead`].
pub type NmState = IterState<Vec<f64>, (), (), (), (), f64>;

/// Map from the unbounded coordinate `t` to the box coordinate `u = (1 − cos πt)/2`.
#[inline]
pub fn to_box(t: f64) -> f64 {
    (0.5 * (1.0 - (PI * t).cos())).clamp(0.0, 1.0)
}

/// A preimage of `u` under [`to_box`]: `t = arccos(1 − 2u)/π ∈ [0,1]` (`u` is clamped to \[0,1\]).
#[inline]
pub fn from_box(u: f64) -> f64 {
    (1.0 - 2.0 * u.clamp(0.0, 1.0)).acos() / PI
}

/// Maps a whole point `t → u` into `out`.
pub fn to_box_point(t: &[f64], out: &mut [f64]) {
    for (o, &x) in out.iter_mut().zip(t) {
        *o = to_box(x);
    }
}

/// The objective seen by Nelder–Mead: `t ↦ f(u(t))`, sanitised, one point at a time.
#[derive(Debug)]
pub struct BoxCost<'a, B: ?Sized> {
    evaluator: Evaluator<'a, B>,
    scratch: RefCell<Vec<f64>>,
}

impl<'a, B: BatchObjective + ?Sized> BoxCost<'a, B> {
    /// Wraps an evaluator.
    pub fn new(evaluator: Evaluator<'a, B>) -> Self {
        Self {
            scratch: RefCell::new(vec![0.0; evaluator.dim()]),
            evaluator,
        }
    }
}

impl<B: BatchObjective + ?Sized> CostFunction for BoxCost<'_, B> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, t: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        if t.len() != self.evaluator.dim() {
            return Err(argmin::argmin_error!(
                InvalidParameter,
                format!(
                    "Nelder–Mead point has {} coordinates, objective {}",
                    t.len(),
                    self.evaluator.dim()
                )
            ));
        }
        if t.iter().any(|x| !x.is_finite()) {
            return Ok(self.evaluator.penalty());
        }
        let mut u = self.scratch.borrow_mut();
        to_box_point(t, &mut u);
        Ok(self.evaluator.eval_one(&u))
    }
}

/// Initial simplex in t coordinates around the box point `u0`, edge `step` (t units).
pub fn initial_simplex(u0: &[f64], step: f64) -> Vec<Vec<f64>> {
    let t0: Vec<f64> = u0.iter().map(|&u| from_box(u)).collect();
    let mut simplex = Vec::with_capacity(u0.len() + 1);
    simplex.push(t0.clone());
    for d in 0..u0.len() {
        let mut t = t0.clone();
        t[d] += step;
        simplex.push(t);
    }
    simplex
}

/// A Nelder–Mead solver started at the box point `u0`, with simplex edge `step`
/// (t units, finite, positive), stopping when the standard deviation of the simplex
/// costs falls below `sd_tolerance` (finite, non-negative).
pub fn box_nelder_mead(
    u0: &[f64],
    step: f64,
    sd_tolerance: f64,
) -> Result<BoxNelderMead, SearchError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(SearchError::InvalidConfig {
            field: "nm_step",
            reason: format!("must be finite and > 0, got {step}"),
        });
    }
    if !(sd_tolerance.is_finite() && sd_tolerance >= 0.0) {
        return Err(SearchError::InvalidConfig {
            field: "nm_sd_tolerance",
            reason: format!("must be finite and >= 0, got {sd_tolerance}"),
        });
    }
    NelderMead::new(initial_simplex(u0, step))
        .with_sd_tolerance(sd_tolerance)
        .map_err(|e| SearchError::Solver(e.to_string()))
}

/// Result of a stand-alone [`polish`].
#[derive(Clone, Debug, PartialEq)]
pub struct PolishResult {
    /// Best point found, box coordinates.
    pub point: Vec<f64>,
    /// Its sanitised cost.
    pub cost: f64,
    /// Objective evaluations used.
    pub evaluations: u64,
    /// Nelder–Mead iterations.
    pub iterations: u64,
}

/// Stand-alone bounded Nelder–Mead from `u0` through argmin's [`Executor`], at most
/// `max_iters` iterations (each costs 1 to n+2 evaluations, the start n+1).
pub fn polish<B: BatchObjective + ?Sized>(
    evaluator: Evaluator<'_, B>,
    u0: &[f64],
    step: f64,
    sd_tolerance: f64,
    max_iters: u64,
) -> Result<PolishResult, SearchError> {
    if u0.len() != evaluator.dim() {
        return Err(SearchError::DimensionMismatch {
            expected: evaluator.dim(),
            got: u0.len(),
        });
    }
    let solver = box_nelder_mead(u0, step, sd_tolerance)?;
    let res = Executor::new(BoxCost::new(evaluator), solver)
        .configure(|s| s.max_iters(max_iters))
        .ctrlc(false)
        .run()
        .map_err(|e| SearchError::Solver(e.to_string()))?;
    let evaluations = res.problem().counts.get("cost_count").copied().unwrap_or(0);
    let state = res.state();
    let t = state
        .get_best_param()
        .ok_or_else(|| SearchError::Solver("Nelder–Mead returned no point".into()))?;
    let mut point = vec![0.0; t.len()];
    to_box_point(t, &mut point);
    Ok(PolishResult {
        point,
        cost: state.get_best_cost(),
        evaluations,
        iterations: state.get_iter(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::objective::PointwiseObjective;

    #[test]
    fn transform_round_trips_and_covers_the_box() {
        for k in 0..=100 {
            let u = k as f64 / 100.0;
            let t = from_box(u);
            assert!((0.0..=1.0).contains(&t));
            assert!((to_box(t) - u).abs() < 1e-12, "u {u}");
        }
        for k in -300..300 {
            let u = to_box(k as f64 * 0.0137);
            assert!((0.0..=1.0).contains(&u));
        }
        assert_eq!(to_box(0.0), 0.0);
        assert_eq!(to_box(1.0), 1.0);
        // Even and 2-periodic.
        assert!((to_box(0.3) - to_box(-0.3)).abs() < 1e-15);
        assert!((to_box(0.3) - to_box(2.3)).abs() < 1e-14);
    }

    #[test]
    fn reaches_a_corner_optimum() {
        // f = Σ (u_d − c_d)² with c outside the box in two coordinates: minimiser
        // clamp(c) = (0, 1, 0.4).
        let c = [-0.3, 1.2, 0.4];
        let f = PointwiseObjective::new(3, move |u: &[f64]| {
            u.iter().zip(c).map(|(x, c)| (x - c) * (x - c)).sum::<f64>()
        });
        let ev = Evaluator::with_defaults(&f).unwrap();
        let r = polish(ev, &[0.5, 0.5, 0.5], 0.1, 1e-14, 2000).unwrap();
        assert!(r.point[0] < 1e-6, "{:?}", r.point);
        assert!(r.point[1] > 1.0 - 1e-6, "{:?}", r.point);
        assert!((r.point[2] - 0.4).abs() < 1e-5, "{:?}", r.point);
        assert!((r.cost - 0.13).abs() < 1e-9);
    }

    #[test]
    fn only_box_points_and_finite_costs() {
        // The objective panics outside the box and returns NaN / ∞ in some regions.
        let f = PointwiseObjective::new(2, |u: &[f64]| {
            assert!(u.iter().all(|x| (0.0..=1.0).contains(x)), "outside: {u:?}");
            if u[0] > 0.8 {
                f64::NAN
            } else if u[1] > 0.8 {
                f64::INFINITY
            } else {
                (u[0] - 0.7).powi(2) + (u[1] - 0.75).powi(2)
            }
        });
        let ev = Evaluator::with_defaults(&f).unwrap();
        let r = polish(ev, &[0.75, 0.75], 0.2, 1e-16, 500).unwrap();
        assert!(r.cost.is_finite());
        assert!((r.point[0] - 0.7).abs() < 1e-4, "{:?}", r.point);
        assert!((r.point[1] - 0.75).abs() < 1e-4, "{:?}", r.point);
    }

    #[test]
    fn rejects_bad_settings() {
        assert!(box_nelder_mead(&[0.5], 0.0, 1e-8).is_err());
        assert!(box_nelder_mead(&[0.5], 0.1, f64::NAN).is_err());
        let f = PointwiseObjective::new(2, |_: &[f64]| 0.0);
        let ev = Evaluator::with_defaults(&f).unwrap();
        assert!(polish(ev, &[0.5], 0.1, 1e-8, 10).is_err());
    }
}
