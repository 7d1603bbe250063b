//! Modes with dynamic rates: which storage rates `K′(f)` the modal solve uses, the
//! nonlinear eigenproblem of `modal_rates = "at_mode"`, and modal damping.
//!
//! `[criteria] modal_rates` ([`ModalRates`]):
//! - `static`: `K(0) φ = λ M φ`, the static rates (the default, and the rates of the
//!   statics);
//! - `at_frequency`: `K′(f_m) φ = λ M φ` at one stated frequency `f_m`;
//! - `at_mode`: each mode `j` at its own frequency, `K′(f_j) φ_j = (2π f_j)² M φ_j`.
//!
//! **at_mode** is solved mode by mode as the scalar fixed point `f = g_j(f)`, where
//! `g_j(f) = √λ_j(K′(f), M) / 2π` is the `j`-th lowest natural frequency of the system
//! with every storage rate taken at `f`. Sorted eigenvalues are continuous in `f`, so
//! `g_j` is continuous, and a mode is identified by its **rank**: if two modes would swap
//! order on the way (a mode whose rates rise faster overtakes its neighbour), mode `j` is
//! whichever is `j`-th at its own frequency, and the six results are returned in
//! ascending order with [`DynamicModes::reordered`] set. Iteration: one fixed-point step
//! from the static frequency, then secant steps on `h(f) = g_j(f) − f`, kept inside a
//! sign-change bracket once one is known (bisection when a step leaves it); converged when
//! `|h(f)| ≤ 10⁻¹⁰ f` ([`AT_MODE_TOLERANCE`]), at most [`AT_MODE_MAX_ITERATIONS`]
//! evaluations, else [`ModalRateError::NotConverged`] naming the mode. Each returned
//! `(f_j, φ_j)` is an exact eigenpair of `K′(f_j)` (each `φ_j` M-normalised; shapes of
//! different modes come from different `K′` and are M-orthogonal only approximately).
//!
//! **Modal damping** by the modal strain-energy method: with `K″(f)` the loss stiffness
//! assembled like `K` (`Σ Bᵀ R diag(K″) Rᵀ B`),
//! `ζ_j ≈ ½ φ_jᵀ K″(f_j) φ_j / λ_j` (`= ½ Σ_m η_m U_mj / U_j`, the strain-energy-weighted
//! loss factor), the losses taken at each mode's own frequency whatever the modal rates.
//! Exact for proportional hysteretic damping (every `η` equal: `ζ = η/2`); first order in
//! the differences otherwise.
//!
//! Units: Hz, rad²/s², N/m. References: issue 12; Johnson & Kienholz, AIAA J. 20(9), 1982
//! (modal strain energy).

pub use crate::error::ModalRateError;
use crate::modal::{ModalResult, ModalSolver};
use crate::model::{ModalRates, MountLayout, Problem};
use nalgebra::{Matrix6, Vector3, Vector6};
use std::f64::consts::PI;

/// Relative convergence of `at_mode`: `|g_j(f) − f| ≤ 10⁻¹⁰ f`.
pub const AT_MODE_TOLERANCE: f64 = 1e-10;
/// The most modal solves per mode in `at_mode`.
pub const AT_MODE_MAX_ITERATIONS: u32 = 60;

/// Modes with the chosen rates, and their damping.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicModes {
    /// Eigenvalues, frequencies (ascending) and M-normalised shapes.
    pub modal: ModalResult,
    /// The frequency each mode's storage rates were taken at, Hz (0 = static rates).
    pub rate_frequency_hz: [f64; 6],
    /// Modal solves per mode (1 for `static` and `at_frequency`).
    pub iterations: [u32; 6],
    /// Modal damping ratios `ζ_j` (strain-energy method).
    pub damping_ratio: [f64; 6],
    /// `at_mode` only: the modes at their own frequencies are not in the rank order they
    /// were found in (two modes swapped on the way); results are sorted ascending.
    pub reordered: bool,
}

/// The modal rates in effect for a problem: its choice, or `Static` when every mount's
/// storage rate is constant (static and Kelvin–Voigt laws: the modes are then the static
/// ones whatever the choice; design variables and tolerances only scale the curves, so
/// this holds for every design and sample). The fast paths branch on it.
pub fn effective(p: &Problem) -> ModalRates {
    if p.layout
        .mounts
        .iter()
        .all(|m| m.rate.has_constant_storage())
    {
        ModalRates::Static
    } else {
        p.criteria.modal_rates
    }
}

/// The loss stiffness `K″(f)` about `cg` (N/m, N·m/rad).
pub fn loss_stiffness(layout: &MountLayout, cg: &Vector3<f64>, f_hz: f64) -> Matrix6<f64> {
    layout.loss_stiffness_matrix_at(cg, f_hz)
}

/// `ζ_j = ½ φ_jᵀ K″(f_j) φ_j / λ_j` for each mode of `modal`.
pub fn damping_ratios(layout: &MountLayout, cg: &Vector3<f64>, modal: &ModalResult) -> [f64; 6] {
    let mut z = [0.0; 6];
    if layout
        .mounts
        .iter()
        .all(|m| m.rate.is_frequency_independent())
    {
        return z;
    }
    for (j, zj) in z.iter_mut().enumerate() {
        let lam = modal.eigenvalues[j];
        if lam <= 0.0 {
            continue;
        }
        let phi: Vector6<f64> = modal.modes.column(j).into_owned();
        let kl = loss_stiffness(layout, cg, modal.frequencies_hz[j]);
        *zj = 0.5 * (phi.transpose() * kl * phi)[0] / lam;
    }
    z
}

/// Solve the modes with the chosen rates. `static` and `at_frequency` are one modal solve;
/// `at_mode` iterates per mode (module docs). Allocation-free.
pub fn solve(
    solver: &ModalSolver,
    layout: &MountLayout,
    cg: &Vector3<f64>,
    rates: ModalRates,
) -> Result<DynamicModes, ModalRateError> {
    let one = |modal: ModalResult, f: f64| DynamicModes {
        damping_ratio: damping_ratios(layout, cg, &modal),
        modal,
        rate_frequency_hz: [f; 6],
        iterations: [1; 6],
        reordered: false,
    };
    let static_only = layout.mounts.iter().all(|m| m.rate.has_constant_storage());
    match rates {
        ModalRates::Static => Ok(one(solver.solve(&layout.stiffness_matrix(cg)), 0.0)),
        ModalRates::AtFrequency(f) => Ok(one(solver.solve(&layout.stiffness_matrix_at(cg, f)), f)),
        ModalRates::AtMode if static_only => {
            let modal = solver.solve(&layout.stiffness_matrix(cg));
            let f: [f64; 6] = modal.frequencies_hz.into();
            let mut out = one(modal, 0.0);
            out.rate_frequency_hz = f;
            Ok(out)
        }
        ModalRates::AtMode => at_mode(solver, layout, cg),
    }
}

/// `g_j(f)`: the `j`-th natural frequency with the storage rates at `f`, and the solve.
fn g(
    solver: &ModalSolver,
    layout: &MountLayout,
    cg: &Vector3<f64>,
    j: usize,
    f: f64,
) -> (f64, ModalResult) {
    let r = solver.solve(&layout.stiffness_matrix_at(cg, f));
    (r.frequencies_hz[j], r)
}

/// One mode's fixed point `f = g_j(f)`: `(f, λ, φ, solves)`.
fn mode_at_own_frequency(
    solver: &ModalSolver,
    layout: &MountLayout,
    cg: &Vector3<f64>,
    j: usize,
    f_static: f64,
) -> Result<(f64, f64, Vector6<f64>, u32), ModalRateError> {
    if !(f_static > 0.0 && f_static.is_finite()) {
        return Err(ModalRateError::NotPositive {
            mode: j + 1,
            f_hz: f_static,
        });
    }
    let done =
        |x: f64, r: &ModalResult, n| (x, r.eigenvalues[j], r.modes.column(j).into_owned(), n);
    let (mut x0, mut n) = (f_static, 1);
    let (g0, r0) = g(solver, layout, cg, j, x0);
    let mut h0 = g0 - x0;
    if h0.abs() <= AT_MODE_TOLERANCE * x0 {
        return Ok(done(x0, &r0, n));
    }
    // The bracket [lo, hi] with h(lo) > 0 > h(hi) once both signs were seen.
    let (mut pos, mut neg) = (None::<f64>, None::<f64>);
    let note = |x: f64, h: f64, pos: &mut Option<f64>, neg: &mut Option<f64>| {
        if h > 0.0 {
            *pos = Some(x);
        } else {
            *neg = Some(x);
        }
    };
    note(x0, h0, &mut pos, &mut neg);
    let mut x1 = g0;
    let mut last = (x0, h0);
    while n < AT_MODE_MAX_ITERATIONS {
        if !(x1 > 0.0 && x1.is_finite()) {
            break;
        }
        let (g1, r1) = g(solver, layout, cg, j, x1);
        n += 1;
        let h1 = g1 - x1;
        if h1.abs() <= AT_MODE_TOLERANCE * x1 {
            return Ok(done(x1, &r1, n));
        }
        note(x1, h1, &mut pos, &mut neg);
        let d = h1 - h0;
        let mut x2 = if d != 0.0 {
            x1 - h1 * (x1 - x0) / d
        } else {
            g1
        };
        if let (Some(p), Some(q)) = (pos, neg) {
            let (lo, hi) = (p.min(q), p.max(q));
            if !(x2 > lo && x2 < hi) {
                x2 = 0.5 * (lo + hi);
            }
        } else if !(x2 > 0.0 && x2.is_finite()) {
            x2 = g1;
        }
        (x0, h0) = (x1, h1);
        last = (x1, h1);
        x1 = x2;
    }
    Err(ModalRateError::NotConverged {
        mode: j + 1,
        iterations: n,
        f_hz: last.0,
        residual: (last.1 / last.0).abs(),
    })
}

fn at_mode(
    solver: &ModalSolver,
    layout: &MountLayout,
    cg: &Vector3<f64>,
) -> Result<DynamicModes, ModalRateError> {
    let start = solver.solve(&layout.stiffness_matrix(cg));
    let mut found = [(0.0, 0.0, Vector6::zeros(), 0u32); 6];
    for (j, slot) in found.iter_mut().enumerate() {
        *slot = mode_at_own_frequency(solver, layout, cg, j, start.frequencies_hz[j])?;
    }
    let mut order = [0usize, 1, 2, 3, 4, 5];
    order.sort_by(|&a, &b| found[a].0.total_cmp(&found[b].0));
    let reordered = order != [0, 1, 2, 3, 4, 5];
    let mut modal = start;
    let mut rate_frequency_hz = [0.0; 6];
    let mut iterations = [0; 6];
    for (k, &j) in order.iter().enumerate() {
        let (f, lam, phi, n) = found[j];
        modal.eigenvalues[k] = lam;
        modal.frequencies_hz[k] = lam.max(0.0).sqrt() / (2.0 * PI);
        modal.modes.set_column(k, &phi);
        rate_frequency_hz[k] = f;
        iterations[k] = n;
    }
    Ok(DynamicModes {
        damping_ratio: damping_ratios(layout, cg, &modal),
        modal,
        rate_frequency_hz,
        iterations,
        reordered,
    })
}
