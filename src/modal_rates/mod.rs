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
//! evaluations, else [`ModalRateError::NotConverged`] naming the mode. That is the
//! general iteration (a modal solve per evaluation); each mode first tries the fast path
//! of [`rayleigh`] (Rayleigh functional iteration in the static modal basis, the same
//! fixed point and tolerance, the rank checked by Sylvester inertia), which costs a few
//! 6×6 factorisations instead of modal solves and hands over to the general iteration
//! whenever it cannot vouch for its answer (close modes, a wrong rank, no convergence). Each returned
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

pub mod rayleigh;

use crate::eigen6::basis::ModalBasis;
pub use crate::error::ModalRateError;
use crate::modal::{fix_signs, ModalResult, ModalSolver};
use crate::model::{ModalRates, MountLayout, Problem};
use nalgebra::{Vector3, Vector6};
use std::f64::consts::PI;

/// Relative convergence of `at_mode`: `|g_j(f) − f| ≤ 10⁻¹⁰ f`.
pub const AT_MODE_TOLERANCE: f64 = 1e-10;
/// `at_mode` gives up when a mode's iterate passes this frequency, Hz: no powertrain mode
/// lives there, and rates that push a mode so far have no sensible fixed point.
pub const AT_MODE_MAX_HZ: f64 = 1e4;
/// The most modal solves per mode in `at_mode`.
pub const AT_MODE_MAX_ITERATIONS: u32 = 60;

/// Modes with the chosen rates, and their damping.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicModes {
    /// Eigenvalues, frequencies (ascending) and M-normalised shapes.
    pub modal: ModalResult,
    /// The frequency each mode's storage rates were taken at, Hz (0 = static rates).
    pub rate_frequency_hz: [f64; 6],
    /// Iterations per mode: 1 for `static` and `at_frequency`; for `at_mode` the steps of
    /// the fast path ([`rayleigh`]) or the modal solves of the general iteration.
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
        let kl = layout.loss_stiffness_matrix_at(cg, modal.frequencies_hz[j]);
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
    let mut d = solve_modes(solver, layout, cg, rates)?;
    d.damping_ratio = damping_ratios(layout, cg, &d.modal);
    Ok(d)
}

/// [`solve`] without the damping ratios (left 0): what a search needs. Allocation-free.
pub fn solve_modes(
    solver: &ModalSolver,
    layout: &MountLayout,
    cg: &Vector3<f64>,
    rates: ModalRates,
) -> Result<DynamicModes, ModalRateError> {
    let one = |modal: ModalResult, f: f64| DynamicModes {
        damping_ratio: [0.0; 6],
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

/// `g_j(f)`: the `j`-th natural frequency with the storage rates at `f`, and `(λ_j, φ_j)`.
/// Solved in the static modal basis (`eigen6::basis`: exact for any `K` with the same
/// `M`; near the static `K` Jacobi starts nearly converged).
fn g(
    basis: &ModalBasis,
    layout: &MountLayout,
    cg: &Vector3<f64>,
    j: usize,
    f: f64,
) -> (f64, (f64, Vector6<f64>)) {
    let r = basis.solve(&layout.stiffness_matrix_at(cg, f));
    let lam = r.eigenvalues[j];
    (
        lam.max(0.0).sqrt() / (2.0 * PI),
        (lam, r.modes.column(j).into_owned()),
    )
}

/// The fixed point `f = g(f)` of one mode from `f_start` (module docs: a fixed-point
/// step, then secant steps kept inside a sign-change bracket): the frequency, what `g`
/// returned there, and the evaluations used. `g(f)` returns the mode's natural frequency
/// with the storage rates at `f`, and whatever the caller keeps of that solve; `mode`
/// (from 1) names the mode in errors. Used by the 6-DOF solve and the full vehicle.
pub fn own_frequency<T, E: From<ModalRateError>>(
    mode: usize,
    f_start: f64,
    mut g: impl FnMut(f64) -> Result<(f64, T), E>,
) -> Result<(f64, T, u32), E> {
    if !(f_start > 0.0 && f_start.is_finite()) {
        return Err(ModalRateError::NotPositive {
            mode,
            f_hz: f_start,
        }
        .into());
    }
    let (mut x0, mut n) = (f_start, 1);
    let (g0, r0) = g(x0)?;
    let mut h0 = g0 - x0;
    if h0.abs() <= AT_MODE_TOLERANCE * x0 {
        return Ok((x0, r0, n));
    }
    // The last points with h > 0 and h < 0: a bracket once both were seen.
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
        if !(x1 > 0.0 && x1 <= AT_MODE_MAX_HZ) {
            return Err(ModalRateError::RunAway {
                mode,
                iterations: n,
                f_hz: x1,
            }
            .into());
        }
        let (g1, r1) = g(x1)?;
        n += 1;
        let h1 = g1 - x1;
        if h1.abs() <= AT_MODE_TOLERANCE * x1 {
            return Ok((x1, r1, n));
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
        mode,
        iterations: n,
        f_hz: last.0,
        residual: (last.1 / last.0).abs(),
    }
    .into())
}

/// One mode's fixed point on the 6-DOF model: `(f, λ, φ, solves)`.
fn mode_at_own_frequency(
    basis: &ModalBasis,
    layout: &MountLayout,
    cg: &Vector3<f64>,
    j: usize,
    f_static: f64,
) -> Result<(f64, f64, Vector6<f64>, u32), ModalRateError> {
    let (f, r, n) = own_frequency(j + 1, f_static, |f| {
        Ok::<_, ModalRateError>(g(basis, layout, cg, j, f))
    })?;
    Ok((f, r.0, r.1, n))
}

pub(crate) fn at_mode(
    solver: &ModalSolver,
    layout: &MountLayout,
    cg: &Vector3<f64>,
) -> Result<DynamicModes, ModalRateError> {
    let start = solver.solve(&layout.stiffness_matrix(cg));
    let springs = rayleigh::Springs::new(layout, cg, &start.modes, &start.eigenvalues);
    let mut basis = None;
    let mut found = [(0.0, 0.0, Vector6::zeros(), 0u32); 6];
    for (j, slot) in found.iter_mut().enumerate() {
        let f0 = start.frequencies_hz[j];
        // The fast path, else the general iteration (`rayleigh`'s module docs).
        *slot = match springs.mode(j, f0) {
            Some((f, lam, y, n)) => (f, lam, start.modes * Vector6::from(y), n),
            None => {
                let b = basis.get_or_insert_with(|| ModalBasis::new(&start.modes));
                mode_at_own_frequency(b, layout, cg, j, f0)?
            }
        };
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
    fix_signs(solver.mass(), &mut modal.modes);
    Ok(DynamicModes {
        damping_ratio: [0.0; 6],
        modal,
        rate_frequency_hz,
        iterations,
        reordered,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::EulerSequence;
    use crate::model::{Mount, OrientationSource, Powertrain};
    use crate::mount_rate::{AxisRate, RateModel};
    use approx::assert_relative_eq;
    use nalgebra::Matrix3;

    fn powertrain() -> Powertrain {
        Powertrain {
            mass: 150.0,
            cg: Vector3::new(0.0, 0.0, 0.4),
            inertia: Matrix3::new(8.0, 0.3, -0.4, 0.3, 13.0, 0.2, -0.4, 0.2, 11.0),
        }
    }

    fn mount(
        name: &str,
        p: [f64; 3],
        k: [f64; 3],
        angles: [f64; 3],
        law: impl Fn(f64) -> AxisRate,
    ) -> Mount {
        Mount {
            name: name.into(),
            position: Vector3::from(p),
            rate: RateModel::from_laws(k.map(&law)),
            axes: EulerSequence::EulerZxz.matrix(angles),
            orientation_source: OrientationSource::Axes,
            body_point: None,
            note: None,
            part: None,
            rate_tolerance: None,
        }
    }

    /// A skewed four-mount layout whose every direction follows `law(k)`.
    fn layout(law: impl Fn(f64) -> AxisRate + Copy) -> MountLayout {
        MountLayout {
            mounts: vec![
                mount(
                    "a",
                    [0.3, 0.25, 0.2],
                    [1.5e5, 2.0e5, 6.0e5],
                    [0.1, 0.3, -0.2],
                    law,
                ),
                mount(
                    "b",
                    [0.35, -0.2, 0.25],
                    [1.6e5, 1.8e5, 5.0e5],
                    [-0.2, 0.1, 0.4],
                    law,
                ),
                mount(
                    "c",
                    [-0.3, 0.22, 0.3],
                    [0.9e5, 1.2e5, 3.0e5],
                    [0.5, -0.3, 0.1],
                    law,
                ),
                mount(
                    "d",
                    [-0.28, -0.25, 0.35],
                    [1.0e5, 1.1e5, 3.5e5],
                    [0.0, 0.2, 0.6],
                    law,
                ),
            ],
        }
    }

    fn solver(pt: &Powertrain) -> ModalSolver {
        ModalSolver::new(&pt.mass_matrix()).unwrap()
    }

    #[test]
    fn constant_storage_gives_the_static_modes_through_the_iteration_too() {
        let pt = powertrain();
        let kv = layout(|k| AxisRate::kelvin_voigt(k, 2e-3 * k));
        let s = solver(&pt);
        let stat = solve(&s, &kv, &pt.cg, ModalRates::Static).unwrap();
        // The public path short-cuts; the iteration itself must agree as well.
        let fast = solve(&s, &kv, &pt.cg, ModalRates::AtMode).unwrap();
        let iter = at_mode(&s, &kv, &pt.cg).unwrap();
        assert_eq!(fast.modal, stat.modal);
        for j in 0..6 {
            assert_relative_eq!(
                iter.modal.frequencies_hz[j],
                stat.modal.frequencies_hz[j],
                max_relative = 1e-14
            );
            assert!(iter.iterations[j] <= 2, "{:?}", iter.iterations);
        }
        assert!(!iter.reordered);
        // Kelvin–Voigt damping: ζ = ½ φᵀ(ωC)φ/ω² = ½ ω c/k here (c = 2e-3 k): ζ = 1e-3 ω.
        for j in 0..6 {
            let w = 2.0 * PI * stat.modal.frequencies_hz[j];
            assert_relative_eq!(stat.damping_ratio[j], 1e-3 * w, max_relative = 1e-12);
        }
    }

    #[test]
    fn at_mode_converges_and_every_mode_satisfies_its_own_eigenproblem() {
        let pt = powertrain();
        let frac = layout(|k| AxisRate::fractional(k, 0.127 * k, 0.2));
        let s = solver(&pt);
        let d = solve(&s, &frac, &pt.cg, ModalRates::AtMode).unwrap();
        let stat = solve(&s, &frac, &pt.cg, ModalRates::Static).unwrap();
        let m = pt.mass_matrix();
        for j in 0..6 {
            let f = d.rate_frequency_hz[j];
            assert_relative_eq!(d.modal.frequencies_hz[j], f, max_relative = 1e-10);
            // Residual of K′(f_j) φ_j = (2π f_j)² M φ_j with the rates at f_j.
            let k = frac.stiffness_matrix_at(&pt.cg, f);
            let phi: Vector6<f64> = d.modal.modes.column(j).into_owned();
            let w2 = (2.0 * PI * f).powi(2);
            let r = k * phi - w2 * (m * phi);
            assert!(
                r.norm() <= 1e-8 * (k * phi).norm(),
                "mode {j}: {}",
                r.norm() / (k * phi).norm()
            );
            assert!((phi.transpose() * m * phi)[0] - 1.0 < 1e-12);
            // Rising rates: every mode above its static frequency, by 15–35 % in rate.
            let ratio = (f / stat.modal.frequencies_hz[j]).powi(2);
            assert!(ratio > 1.15 && ratio < 1.45, "mode {j}: {ratio}");
            assert!(
                d.iterations[j] >= 1 && d.iterations[j] < 12,
                "{:?}",
                d.iterations
            );
        }
    }

    #[test]
    fn strain_energy_damping_matches_the_complex_eigenvalues() {
        // Hysteretic mounts with different loss factors: K* = Σ K′_m (1 + iη_m); the
        // exact complex eigenvalues λ* of M⁻¹K* give ζ_exact = Im λ* / (2 Re λ*) (the
        // equivalent viscous ratio of a hysteretic mode at resonance).
        let pt = powertrain();
        let mut lay = layout(|k| AxisRate::hysteretic(k, k, 0.0));
        for (m, eta) in lay.mounts.iter_mut().zip([0.05, 0.15, 0.10, 0.20]) {
            let k = m.rate.static_rates();
            m.rate = RateModel::from_laws([0, 1, 2].map(|a| AxisRate::hysteretic(k[a], k[a], eta)));
        }
        let s = solver(&pt);
        let d = solve(&s, &lay, &pt.cg, ModalRates::AtFrequency(10.0)).unwrap();
        let kr = lay.stiffness_matrix_at(&pt.cg, 10.0);
        let ki = lay.loss_stiffness_matrix_at(&pt.cg, 10.0);
        let minv = pt.mass_matrix().try_inverse().unwrap();
        let (ar, ai) = (minv * kr, minv * ki);
        let a =
            faer::Mat::<faer::c64>::from_fn(6, 6, |i, j| faer::c64::new(ar[(i, j)], ai[(i, j)]));
        let mut ev: Vec<faer::c64> = a.eigenvalues().unwrap();
        ev.sort_by(|x, y| x.re.total_cmp(&y.re));
        for (j, e) in ev.iter().enumerate() {
            let exact = e.im / (2.0 * e.re);
            assert_relative_eq!(e.re, d.modal.eigenvalues[j], max_relative = 2e-2);
            assert!(
                (d.damping_ratio[j] - exact).abs() < 0.02 * exact,
                "mode {j}: strain energy {} vs exact {exact}",
                d.damping_ratio[j]
            );
        }
        // Proportional damping (one η everywhere) is exact: ζ = η/2.
        for m in &mut lay.mounts {
            let k = m.rate.static_rates();
            m.rate =
                RateModel::from_laws([0, 1, 2].map(|a| AxisRate::hysteretic(k[a], k[a], 0.12)));
        }
        let d = solve(&s, &lay, &pt.cg, ModalRates::Static).unwrap();
        for z in d.damping_ratio {
            assert_relative_eq!(z, 0.06, max_relative = 1e-12);
        }
    }

    #[test]
    fn a_mode_without_a_fixed_point_is_an_error_naming_it() {
        // Rates rising like f² up to 10⁸ × static (a Maxwell term k₁ = 10⁸ k, τ = 1 ms):
        // the fixed point would lie some 10⁴ × above the static modes, beyond
        // AT_MODE_MAX_HZ: the iteration stops there and names the mode.
        let pt = powertrain();
        let runaway = layout(|k| AxisRate::maxwell(k, &[(1e8 * k, 1e-3)]));
        let s = solver(&pt);
        match solve(&s, &runaway, &pt.cg, ModalRates::AtMode) {
            Err(ModalRateError::RunAway { mode, f_hz, .. }) => {
                assert_eq!(mode, 1);
                assert!(f_hz > AT_MODE_MAX_HZ);
            }
            other => panic!("expected RunAway, got {other:?}"),
        }
    }

    /// Layouts for the fast path: fractional everywhere, Maxwell, a hydraulic vertical
    /// rate beside fractional and constant directions, hysteretic.
    fn dynamic_layouts() -> Vec<MountLayout> {
        let hyd = crate::mount_rate::hydraulic::tests_support::notes_mount();
        let mut mixed = layout(|k| AxisRate::fractional(k, 0.15 * k, 0.25));
        let k = mixed.mounts[0].rate.static_rates();
        mixed.mounts[0].rate = RateModel::from_laws([
            AxisRate::Constant(k[0]),
            AxisRate::kelvin_voigt(k[1], 1e-3 * k[1]),
            AxisRate::hydraulic(hyd, k[2] / hyd.static_rate()),
        ]);
        vec![
            layout(|k| AxisRate::fractional(k, 0.127 * k, 0.2)),
            layout(|k| AxisRate::maxwell(k, &[(0.3 * k, 0.01), (0.2 * k, 0.002)])),
            mixed,
            layout(|k| AxisRate::hysteretic(k, 1.4 * k, 0.1)),
        ]
    }

    #[test]
    fn the_fast_path_agrees_with_the_general_iteration() {
        let pt = powertrain();
        let s = solver(&pt);
        for (li, lay) in dynamic_layouts().iter().enumerate() {
            let start = s.solve(&lay.stiffness_matrix(&pt.cg));
            let basis = ModalBasis::new(&start.modes);
            let springs = rayleigh::Springs::new(lay, &pt.cg, &start.modes, &start.eigenvalues);
            for j in 0..6 {
                let f0 = start.frequencies_hz[j];
                let (f, lam, y, n) = springs
                    .mode(j, f0)
                    .unwrap_or_else(|| panic!("layout {li} mode {j}: no fast path"));
                let (f2, lam2, phi2, n2) =
                    mode_at_own_frequency(&basis, lay, &pt.cg, j, f0).unwrap();
                assert_relative_eq!(f, f2, max_relative = 1e-9);
                assert_relative_eq!(lam, lam2, max_relative = 1e-9);
                let phi = start.modes * Vector6::from(y);
                let same_sign = if phi.dot(&phi2) < 0.0 { -phi } else { phi };
                assert!(
                    (same_sign - phi2).norm() <= 1e-7 * phi2.norm(),
                    "layout {li} mode {j}: shapes differ by {}",
                    (same_sign - phi2).norm() / phi2.norm()
                );
                assert!(n <= n2, "layout {li} mode {j}: {n} steps vs {n2} solves");
            }
        }
    }

    #[test]
    fn the_fast_path_finds_its_mode_from_afar_and_checks_rank_and_close_modes() {
        let pt = powertrain();
        let s = solver(&pt);
        let lay = &dynamic_layouts()[0];
        let start = s.solve(&lay.stiffness_matrix(&pt.cg));
        let springs = rayleigh::Springs::new(lay, &pt.cg, &start.modes, &start.eigenvalues);
        // Started at mode 2's frequency but asked for mode 0 along e_0: the Rayleigh
        // quotient is mode 0's, the frequency iteration is pulled to it, and it converges
        // to mode 0 (the rank is checked against the quotient, not the start).
        let (f, ..) = springs.mode(0, start.frequencies_hz[2]).unwrap();
        let want = solve(&s, lay, &pt.cg, ModalRates::AtMode).unwrap();
        assert_relative_eq!(f, want.rate_frequency_hz[0], max_relative = 1e-9);
        // More single springs than the fast path has room for: it declines, and the
        // general iteration gives the same modes as a quarter of the rates on the four.
        let maxwell = |k| AxisRate::maxwell(k, &[(0.3 * k, 0.01)]);
        let small = layout(|k| maxwell(0.25 * k));
        let mut many = small.clone();
        for _ in 0..3 {
            many.mounts.extend(small.mounts.iter().cloned());
        }
        let start = s.solve(&many.stiffness_matrix(&pt.cg));
        let springs = rayleigh::Springs::new(&many, &pt.cg, &start.modes, &start.eigenvalues);
        assert!(springs.mode(0, start.frequencies_hz[0]).is_none());
        let got = solve(&s, &many, &pt.cg, ModalRates::AtMode).unwrap();
        let want = solve(&s, &layout(maxwell), &pt.cg, ModalRates::AtMode).unwrap();
        for j in 0..6 {
            assert_relative_eq!(
                got.rate_frequency_hz[j],
                want.rate_frequency_hz[j],
                max_relative = 1e-9
            );
        }
        // Two equal static modes (a diagonal problem with a repeated eigenvalue): the
        // pivot of the twin is zero, so the fast path declines.
        let d = [1.0, 1.0, 3.0, 4.0, 5.0, 6.0];
        let m: [[f64; 6]; 6] =
            std::array::from_fn(|i| std::array::from_fn(|k| if i == k { d[i] } else { 0.0 }));
        assert_eq!(rayleigh::rank(&m, 1.0, 0), None);
        assert_eq!(rayleigh::rank(&m, 3.0, 2), Some(2));
        // Asked for mode 4 (value 5) with σ = 3.5: the other pivots 1, 1, 3, 4, 6 − σ
        // have three negative, not four, so `mode` hands over to the general iteration.
        assert_eq!(rayleigh::rank(&m, 3.5, 4), Some(3));
    }
}
