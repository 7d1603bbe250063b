//! Dense symmetric generalized eigenproblem `K φ = λ M φ` (λ = ω², rad²/s²).
//!
//! Two reductions to a standard symmetric problem are implemented; both use faer's
//! Cholesky factorization, triangular solves and self-adjoint eigensolver (faer has no
//! symmetric-definite generalized solver, so the reduction is done here):
//!
//! - **Inverted** ([`Formulation::Inverted`], the default): with a shift `σ ≤ 0`,
//!   `K − σM = L Lᵀ`, `C = L⁻¹ M L⁻ᵀ`, `C y = μ y`, `μ = 1/(λ − σ)`, `φ = L⁻ᵀ y / √μ`.
//!   The lowest modes are the *largest* `μ`, whose absolute error is `≈ ε·μ_max`; their
//!   relative error is therefore `≈ ε` whatever the stiffness contrast of `K`. This is
//!   what keeps low modes accurate when part of the structure is very stiff (a "rigid"
//!   frame, a mount 10⁸ times stiffer than another). High modes lose relative accuracy
//!   (`≈ ε·λ/λ₁`), which is harmless for dynamics below a frequency limit. It also
//!   tolerates a singular (semi-definite) `M`: massless DOFs give `μ ≈ 0` (infinite
//!   frequency) and are dropped.
//! - **Mass Cholesky** ([`Formulation::MassCholesky`]): `M = L Lᵀ`, `C = L⁻¹ K L⁻ᵀ`,
//!   `C y = λ y`, `φ = L⁻ᵀ y`. All eigenvalues carry an absolute error `≈ ε·λ_max`, so
//!   the lowest ones lose `ε·λ_max/λ₁` relative accuracy (measured with E × 10⁴ on the
//!   example frame: 1e-8 for a 5 Hz oscillator on the held frame, where the inverted
//!   form gives 2e-16; 6e-5 for the floating frame's suspension modes). Needs `M`
//!   positive definite; accepts an indefinite `K`.
//!
//! The mass-Cholesky path runs faer's eigensolver with implicit QR only (no
//! divide-and-conquer, which lost up to 4e-4 in low eigenvalues of such graded reduced
//! matrices, see `evd`), so it is about 2× slower than the inverted path.
//!
//! [`Formulation::Auto`] uses the inverted form and falls back to the mass Cholesky only
//! if `K − σM` is not positive definite (an indefinite `K`).
//!
//! **Singular `K`** (free–free structures, a frame on vertical springs only): with
//! [`Shift::Auto`] the solver first factors `K` unshifted; if that fails, or a Cholesky
//! pivot falls below `1e-9` of its diagonal entry (a numerically singular `K`), it uses
//! `σ = −(2π · 1 Hz)²`. The low-mode relative error of the shifted form is
//! `≈ ε (λ − σ)² / (|σ| λ)`, i.e. at most 1e-11 for modes from 0.05 Hz to 200 Hz.
//! Rigid-body modes come out as `λ ≈ 0` (measured: |f| ≲ 1e-4 Hz on the example frame).
//! Pass [`Shift::Value`] to choose `σ` yourself (e.g. near the band of interest).
//!
//! **Floating stiff structures.** For a free-floating, very stiff frame on soft springs
//! the limit is no longer the reduction but the round-off of the assembled `K` in the
//! frame's rigid-body null space (≈ 10 ε ‖K_frame‖ / k_spring relative: ~3e-6 for the
//! example frame at E × 10⁴, growing ∝ E).
//!
//! Eigenvectors are mass-normalised (`Φᵀ M Φ = I`) and sorted by ascending λ.
//!
//! This dense solver computes the whole spectrum (≈ 57 ms at n = 584). The vehicle
//! stages need only the modes below a frequency limit and use [`super::lanczos`]
//! (shift-invert Lanczos on the sparse matrices, ≈ 5 ms), which falls back to this one
//! when it cannot certify its result; [`Modes::complete_below`] says which is which.
//! Units: whatever `K` and `M` are in; for SI, λ in rad²/s² and f = √λ / 2π in Hz.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{
    cholesky_in_place, cholesky_in_place_scratch, LltRegularization,
};
use faer::linalg::evd::{
    self_adjoint_evd, self_adjoint_evd_scratch, ComputeEigenvectors, SelfAdjointEvdParams,
};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{MatMut, MatRef, Par};
use nalgebra::DMatrix;
use thiserror::Error;

/// Default automatic shift for a singular `K`: `σ = −(2π · 1 Hz)²` (rad²/s²).
pub const AUTO_SHIFT: f64 = -(2.0 * std::f64::consts::PI) * (2.0 * std::f64::consts::PI);

/// Pivot ratio `L_ii² / A_ii` below which an unshifted `K` counts as numerically singular.
const SINGULAR_PIVOT_RATIO: f64 = 1e-9;

/// Reduction used to solve `K φ = λ M φ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Inverted, falling back to mass Cholesky if `K − σM` is not positive definite.
    #[default]
    Auto,
    /// `M φ = μ (K − σM) φ` with the Cholesky factor of `K − σM`; accurate low modes.
    Inverted,
    /// Cholesky factor of `M`; uniform absolute accuracy, needs `M` positive definite.
    MassCholesky,
}

/// Shift `σ` (rad²/s², `σ ≤ 0`) for the inverted formulation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Shift {
    /// Unshifted if `K` is numerically positive definite, else [`AUTO_SHIFT`].
    #[default]
    Auto,
    /// This shift (must be ≤ 0 and finite; 0 means none).
    Value(f64),
}

/// Options of [`GeneralizedEigen::solve`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EigenOptions {
    /// Reduction to a standard problem.
    pub formulation: Formulation,
    /// Shift for the inverted formulation.
    pub shift: Shift,
    /// Keep only modes with `f ≤ max_frequency_hz` (Hz), if given.
    pub max_frequency_hz: Option<f64>,
    /// Keep at most this many (lowest) modes, if given.
    pub max_modes: Option<usize>,
    /// Use faer's rayon parallelism (`false`: sequential, for use inside rayon loops).
    pub parallel: bool,
}

/// Why the eigen solve failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EigenError {
    /// `K` and `M` are not square of the same size.
    #[error("K is {k_rows}×{k_cols} and M is {m_rows}×{m_cols}: need equal square matrices")]
    Shape {
        /// rows of K
        k_rows: usize,
        /// columns of K
        k_cols: usize,
        /// rows of M
        m_rows: usize,
        /// columns of M
        m_cols: usize,
    },
    /// A matrix entry is NaN or infinite.
    #[error("{0} has a non-finite entry")]
    NonFinite(&'static str),
    /// The given shift is positive or not finite.
    #[error("shift σ = {0} must be finite and ≤ 0")]
    BadShift(f64),
    /// The matrix to be factored is not positive definite.
    #[error("{0} is not positive definite")]
    NotPositiveDefinite(&'static str),
    /// The symmetric eigensolver did not converge.
    #[error("symmetric eigensolver did not converge")]
    NoConvergence,
    /// A computation needs every mode up to a frequency that the given modes do not
    /// cover ([`Modes::complete_below`]).
    #[error("the modes are complete up to {have_hz} Hz only; {need_hz} Hz are needed")]
    IncompleteModes {
        /// Frequency up to which the modes are complete, Hz.
        have_hz: f64,
        /// Frequency needed, Hz.
        need_hz: f64,
    },
}

/// Modes of `K φ = λ M φ`, ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Eigenvalues `λ = ω²` (rad²/s² in SI), ascending; rigid-body modes ≈ 0.
    pub eigenvalues: Vec<f64>,
    /// Mass-normalised mode shapes, one column per eigenvalue (`Φᵀ M Φ = I`).
    pub shapes: DMatrix<f64>,
    /// Reduction actually used.
    pub formulation: Formulation,
    /// Shift actually used (rad²/s²; 0 for none or for mass Cholesky).
    pub shift: f64,
    /// Every eigenvalue below this (rad²/s²) is in the list: `f64::INFINITY` for the
    /// full spectrum, the cut of a frequency limit or the first dropped eigenvalue of a
    /// mode-count cap otherwise.
    pub complete_below: f64,
}

impl Modes {
    /// Natural frequencies `f = sign(λ) √|λ| / 2π` (Hz): a tiny negative λ of a
    /// rigid-body mode gives a tiny negative f rather than NaN.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues.iter().map(|&l| lambda_to_hz(l)).collect()
    }

    /// Number of modes.
    pub fn len(&self) -> usize {
        self.eigenvalues.len()
    }

    /// True if no mode was kept.
    pub fn is_empty(&self) -> bool {
        self.eigenvalues.is_empty()
    }
}

/// `f = sign(λ) √|λ| / 2π` (Hz) from `λ` (rad²/s²).
pub fn lambda_to_hz(lambda: f64) -> f64 {
    lambda.signum() * lambda.abs().sqrt() / (2.0 * std::f64::consts::PI)
}

/// `λ = (2π f)²` (rad²/s²) from `f` (Hz).
pub fn hz_to_lambda(f: f64) -> f64 {
    (2.0 * std::f64::consts::PI * f).powi(2)
}

/// Reusable workspace for dense generalized eigen solves of one size `n`.
///
/// Holds the factor, the reduced matrix, the eigenvectors and faer's scratch memory,
/// so repeated solves allocate only their output ([`Modes`]).
pub struct GeneralizedEigen {
    n: usize,
    factor: DMatrix<f64>,
    reduced: DMatrix<f64>,
    vectors: DMatrix<f64>,
    values: Vec<f64>,
    diag: Vec<f64>,
    picked: Vec<(usize, f64)>,
    mem: MemBuffer,
}

/// True if every entry is finite (a branch-free fold the compiler vectorises).
pub(crate) fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(true, |ok, v| ok & v.is_finite())
}

fn par_of(parallel: bool) -> Par {
    if parallel {
        Par::rayon(0)
    } else {
        Par::Seq
    }
}

fn view(a: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(a.as_slice(), a.nrows(), a.ncols())
}

fn view_mut(a: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = (a.nrows(), a.ncols());
    MatMut::from_column_major_slice_mut(a.as_mut_slice(), r, c)
}

impl GeneralizedEigen {
    /// Workspace for `n × n` problems.
    pub fn new(n: usize) -> Self {
        let par = Par::rayon(0);
        let req = StackReq::any_of(&[
            cholesky_in_place_scratch::<f64>(n, par, Default::default()),
            self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, par, Default::default()),
        ]);
        GeneralizedEigen {
            n,
            factor: DMatrix::zeros(n, n),
            reduced: DMatrix::zeros(n, n),
            vectors: DMatrix::zeros(n, n),
            values: vec![0.0; n],
            diag: vec![0.0; n],
            picked: Vec::with_capacity(n),
            mem: MemBuffer::new(req),
        }
    }

    /// Problem size.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Factors `a + c·b` (copied into `self.factor`, column-major slices) as `L Lᵀ`;
    /// returns the smallest pivot ratio `L_ii² / (a + c b)_ii`, or `None` if not
    /// positive definite.
    fn factor(
        &mut self,
        a: &DMatrix<f64>,
        b: Option<(&DMatrix<f64>, f64)>,
        par: Par,
    ) -> Option<f64> {
        let n = self.n;
        let dst = self.factor.as_mut_slice();
        match b {
            None => dst.copy_from_slice(a.as_slice()),
            Some((b, c)) => {
                for ((d, x), y) in dst.iter_mut().zip(a.as_slice()).zip(b.as_slice()) {
                    *d = x + c * y;
                }
            }
        }
        for i in 0..n {
            self.diag[i] = self.factor[(i, i)];
        }
        if self.diag.iter().any(|&d| d.is_nan() || d <= 0.0) {
            return None;
        }
        let stack = MemStack::new(&mut self.mem);
        let ok = cholesky_in_place(
            view_mut(&mut self.factor),
            LltRegularization {
                dynamic_regularization_delta: 0.0,
                dynamic_regularization_epsilon: 0.0,
            },
            par,
            stack,
            Default::default(),
        );
        if ok.is_err() {
            return None;
        }
        let mut ratio = f64::INFINITY;
        for (i, d) in self.diag.iter().enumerate() {
            let l = self.factor[(i, i)];
            if l.is_nan() || l <= 0.0 || !l.is_finite() {
                return None;
            }
            ratio = ratio.min(l * l / d);
        }
        Some(ratio)
    }

    /// Forms `reduced = L⁻¹ B L⁻ᵀ` from `self.factor` and symmetric `b`.
    fn reduce(&mut self, b: &DMatrix<f64>, par: Par) {
        self.reduced.copy_from(b);
        // X = L⁻¹ B
        solve_lower_triangular_in_place(view(&self.factor), view_mut(&mut self.reduced), par);
        // C = L⁻¹ Xᵀ = L⁻¹ B L⁻ᵀ (B symmetric), solved in place on the transposed view:
        // the storage then holds Cᵀ = C. Only its lower triangle is read by the EVD.
        solve_lower_triangular_in_place(
            view(&self.factor),
            view_mut(&mut self.reduced).transpose_mut(),
            par,
        );
    }

    /// Symmetric EVD of `reduced`. `qr_only` disables faer's divide-and-conquer
    /// (used above 128 × 128 by default): on the graded matrices of the mass-Cholesky
    /// reduction (eigenvalues spanning 1e5 … 1e15) divide-and-conquer was measured to
    /// lose up to 4e-4 relative accuracy in low eigenvalues of the example frame, while
    /// the implicit-QR path matches nalgebra to 1e-11; the inverted reduction's low modes
    /// (largest μ) are unaffected, so it keeps the ~2× faster divide-and-conquer.
    fn evd(&mut self, par: Par, qr_only: bool) -> Result<(), EigenError> {
        let n = self.n;
        if self.vectors.nrows() != n || self.vectors.ncols() != n {
            // handed out as the previous solve's shapes
            self.vectors = DMatrix::zeros(n, n);
        }
        let stack = MemStack::new(&mut self.mem);
        let mut params: faer::Spec<SelfAdjointEvdParams, f64> = Default::default();
        if qr_only {
            params.config.recursion_threshold = usize::MAX;
        }
        self_adjoint_evd(
            view(&self.reduced),
            faer::ColMut::from_slice_mut(&mut self.values).as_diagonal_mut(),
            Some(view_mut(&mut self.vectors)),
            par,
            stack,
            params,
        )
        .map_err(|_| EigenError::NoConvergence)?;
        debug_assert_eq!(self.values.len(), n);
        Ok(())
    }

    /// Solves `K φ = λ M φ` for symmetric `K`, `M` (only their full storage is read).
    ///
    /// Returns the modes ascending in λ, filtered by `opts.max_frequency_hz` and
    /// `opts.max_modes`, mass-normalised.
    pub fn solve(
        &mut self,
        k: &DMatrix<f64>,
        m: &DMatrix<f64>,
        opts: &EigenOptions,
    ) -> Result<Modes, EigenError> {
        let n = self.n;
        if k.nrows() != n || k.ncols() != n || m.nrows() != n || m.ncols() != n {
            return Err(EigenError::Shape {
                k_rows: k.nrows(),
                k_cols: k.ncols(),
                m_rows: m.nrows(),
                m_cols: m.ncols(),
            });
        }
        // over the contiguous storage (vectorisable), not nalgebra's element iterator
        if !all_finite(k.as_slice()) {
            return Err(EigenError::NonFinite("K"));
        }
        if !all_finite(m.as_slice()) {
            return Err(EigenError::NonFinite("M"));
        }
        let par = par_of(opts.parallel);
        match opts.formulation {
            Formulation::MassCholesky => self.solve_mass(k, m, opts, par),
            Formulation::Inverted => self.solve_inverted(k, m, opts, par),
            Formulation::Auto => match self.solve_inverted(k, m, opts, par) {
                Err(EigenError::NotPositiveDefinite(_)) => self.solve_mass(k, m, opts, par),
                r => r,
            },
        }
    }

    fn solve_inverted(
        &mut self,
        k: &DMatrix<f64>,
        m: &DMatrix<f64>,
        opts: &EigenOptions,
        par: Par,
    ) -> Result<Modes, EigenError> {
        let n = self.n;
        let shift = match opts.shift {
            Shift::Value(s) => {
                if !(s.is_finite() && s <= 0.0) {
                    return Err(EigenError::BadShift(s));
                }
                if self.factor(k, Some((m, -s)), par).is_none() {
                    return Err(EigenError::NotPositiveDefinite("K − σM"));
                }
                s
            }
            Shift::Auto => match self.factor(k, None, par) {
                Some(r) if r >= SINGULAR_PIVOT_RATIO => 0.0,
                _ => {
                    let s = AUTO_SHIFT;
                    if self.factor(k, Some((m, -s)), par).is_none() {
                        return Err(EigenError::NotPositiveDefinite("K − σM"));
                    }
                    s
                }
            },
        };
        self.reduce(m, par);
        self.evd(par, false)?;
        // μ ascending from faer: walk from the largest μ (lowest λ) down.
        let mu_max = self.values.iter().cloned().fold(0.0f64, f64::max);
        let cap = opts.max_modes.unwrap_or(n);
        let mut picked = std::mem::take(&mut self.picked);
        picked.clear();
        let mut complete_below = f64::INFINITY;
        for idx in (0..n).rev() {
            let mu = self.values[idx];
            // massless directions: μ at roundoff level means infinite frequency.
            if mu.is_nan() || mu <= 1e-14 * mu_max {
                break;
            }
            let lambda = 1.0 / mu + shift;
            if picked.len() >= cap {
                complete_below = lambda;
                break;
            }
            if let Some(fmax) = opts.max_frequency_hz {
                if lambda_to_hz(lambda) > fmax {
                    complete_below = hz_to_lambda(fmax);
                    break;
                }
            }
            picked.push((idx, lambda));
        }
        // The picked columns are the last `picked.len()` ones, in reverse order: reverse
        // them in place and hand the buffer out as the shapes (no n × n copy; a reused
        // workspace reallocates it on its next solve).
        let np = picked.len();
        let mut shapes = std::mem::replace(&mut self.vectors, DMatrix::zeros(0, 0));
        {
            let data = shapes.as_mut_slice();
            for c in 0..np / 2 {
                let (lo, hi) = data.split_at_mut((n - 1 - c) * n);
                lo[(n - np + c) * n..(n - np + c + 1) * n].swap_with_slice(&mut hi[..n]);
            }
        }
        let mut shapes = shapes.remove_columns(0, n - np);
        // φ = L⁻ᵀ y, then scale to φᵀ M φ = 1 (φᵀ M φ = μ after the solve).
        solve_upper_triangular_in_place(view(&self.factor).transpose(), view_mut(&mut shapes), par);
        for (c, &(idx, _)) in picked.iter().enumerate() {
            let scale = 1.0 / self.values[idx].sqrt();
            shapes.column_mut(c).scale_mut(scale);
        }
        let eigenvalues = picked.iter().map(|p| p.1).collect();
        self.picked = picked;
        Ok(Modes {
            eigenvalues,
            shapes,
            formulation: Formulation::Inverted,
            shift,
            complete_below,
        })
    }

    fn solve_mass(
        &mut self,
        k: &DMatrix<f64>,
        m: &DMatrix<f64>,
        opts: &EigenOptions,
        par: Par,
    ) -> Result<Modes, EigenError> {
        let n = self.n;
        if self.factor(m, None, par).is_none() {
            return Err(EigenError::NotPositiveDefinite("M"));
        }
        self.reduce(k, par);
        self.evd(par, true)?;
        let cap = opts.max_modes.unwrap_or(n);
        let mut count = 0;
        let mut complete_below = f64::INFINITY;
        while count < n {
            if count >= cap {
                complete_below = self.values[count];
                break;
            }
            if let Some(fmax) = opts.max_frequency_hz {
                if lambda_to_hz(self.values[count]) > fmax {
                    complete_below = hz_to_lambda(fmax);
                    break;
                }
            }
            count += 1;
        }
        let shapes = std::mem::replace(&mut self.vectors, DMatrix::zeros(0, 0));
        let mut shapes = shapes.remove_columns(count, n - count);
        solve_upper_triangular_in_place(view(&self.factor).transpose(), view_mut(&mut shapes), par);
        Ok(Modes {
            eigenvalues: self.values[..count].to_vec(),
            shapes,
            formulation: Formulation::MassCholesky,
            shift: 0.0,
            complete_below,
        })
    }
}

/// One-off solve of `K φ = λ M φ` (allocates a [`GeneralizedEigen`] workspace).
pub fn solve_generalized(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    opts: &EigenOptions,
) -> Result<Modes, EigenError> {
    GeneralizedEigen::new(k.nrows()).solve(k, m, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_spd(n: usize, rng: &mut ChaCha8Rng, shift: f64) -> DMatrix<f64> {
        let a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        &a * a.transpose() + DMatrix::identity(n, n) * shift
    }

    fn check_modes(k: &DMatrix<f64>, m: &DMatrix<f64>, modes: &Modes, tol: f64) {
        let phi = &modes.shapes;
        let orth = phi.transpose() * m * phi;
        let nm = modes.len();
        assert!(
            (orth - DMatrix::identity(nm, nm)).abs().max() < tol,
            "not M-orthonormal"
        );
        for (c, &l) in modes.eigenvalues.iter().enumerate() {
            let p = phi.column(c);
            let r = k * p - m * p * l;
            let scale = (k.norm() + m.norm() * l.abs()) * p.norm();
            assert!(r.norm() < tol * scale, "residual of mode {c}");
        }
    }

    #[test]
    fn random_pencil_matches_nalgebra_both_formulations() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 12;
        let k = random_spd(n, &mut rng, 0.5);
        let m = random_spd(n, &mut rng, 1.0);
        // Reference: nalgebra, via M^{-1/2} K M^{-1/2} from M's Cholesky.
        let l = m.clone().cholesky().unwrap().l();
        let li = l.clone().try_inverse().unwrap();
        let c = &li * &k * li.transpose();
        let mut reference: Vec<f64> = nalgebra::SymmetricEigen::new((&c + c.transpose()) * 0.5)
            .eigenvalues
            .iter()
            .cloned()
            .collect();
        reference.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for f in [Formulation::Inverted, Formulation::MassCholesky] {
            let opts = EigenOptions {
                formulation: f,
                ..Default::default()
            };
            let modes = solve_generalized(&k, &m, &opts).unwrap();
            assert_eq!(modes.len(), n);
            for (a, b) in modes.eigenvalues.iter().zip(&reference) {
                assert!((a - b).abs() < 1e-10 * b.abs(), "{f:?}: {a} vs {b}");
            }
            check_modes(&k, &m, &modes, 1e-9);
        }
    }

    /// Closed-form eigenvalues of the chain ground —k1— m1 —k2— m2:
    /// λ = [b ∓ √(b² − 4c)]/2 with b = (k1+k2)/m1 + k2/m2, c = k1 k2/(m1 m2);
    /// the lower root as c/λ₊ to avoid cancellation.
    fn chain(k1: f64, k2: f64, m1: f64, m2: f64) -> (DMatrix<f64>, DMatrix<f64>, f64, f64) {
        let k = DMatrix::from_row_slice(2, 2, &[k1 + k2, -k2, -k2, k2]);
        let m = DMatrix::from_row_slice(2, 2, &[m1, 0.0, 0.0, m2]);
        let b = (k1 + k2) / m1 + k2 / m2;
        let c = k1 * k2 / (m1 * m2);
        let hi = 0.5 * (b + (b * b - 4.0 * c).sqrt());
        (k, m, c / hi, hi)
    }

    /// Stiff spring to ground (k1 = 1e8 k2): the inverted form keeps the soft mode to
    /// ~ε; the mass-Cholesky form carries an absolute error ≈ ε λ_max.
    #[test]
    fn stiffness_contrast_keeps_low_mode_accurate() {
        let (k, m, lo, hi) = chain(1e8, 1.0, 1.0, 2.0);
        let inv = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        assert_eq!(inv.formulation, Formulation::Inverted);
        let err_inv = (inv.eigenvalues[0] - lo).abs() / lo;
        assert!(err_inv < 1e-13, "inverted low-mode error {err_inv}");
        // the high mode carries ≈ ε·λ_max/λ_min relative error in the inverted form
        assert!((inv.eigenvalues[1] - hi).abs() / hi < 1e-6);
        check_modes(&k, &m, &inv, 1e-6);
        let direct = solve_generalized(
            &k,
            &m,
            &EigenOptions {
                formulation: Formulation::MassCholesky,
                ..Default::default()
            },
        )
        .unwrap();
        let err_dir = (direct.eigenvalues[0] - lo).abs() / lo;
        // within its own error bound ε·λ_max/λ_min (≈ 4e-8 here), no better promised
        assert!(err_dir < 1e-6, "direct error {err_dir} beyond ε·contrast");
    }

    /// Stiff spring *between* the masses (k2 = 1e8 k1): the soft mode is fixed by
    /// 1 part in 1e8 of the assembled K entries (k1 + k2 − k2²/(k1+k2) cancels), so
    /// no reduction of the assembled K can beat ≈ ε·k2/k1; the inverted one reaches it.
    #[test]
    fn internal_stiff_spring_is_limited_by_assembly_cancellation() {
        let (k, m, lo, _) = chain(1.0, 1e8, 1.0, 2.0);
        let inv = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        let err = (inv.eigenvalues[0] - lo).abs() / lo;
        assert!(err < 10.0 * f64::EPSILON * 1e8, "error {err}");
    }

    /// Free–free spring chain (singular K): the automatic shift finds the zero mode
    /// and the elastic ones. Three unit masses, two unit springs: λ = 0, 1, 3.
    #[test]
    fn singular_stiffness_is_shifted() {
        let k = DMatrix::from_row_slice(3, 3, &[1.0, -1.0, 0.0, -1.0, 2.0, -1.0, 0.0, -1.0, 1.0]);
        let m = DMatrix::identity(3, 3);
        let modes = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        assert!(modes.shift < 0.0);
        assert!(modes.eigenvalues[0].abs() < 1e-12);
        assert!((modes.eigenvalues[1] - 1.0).abs() < 1e-13);
        assert!((modes.eigenvalues[2] - 3.0).abs() < 1e-13);
        check_modes(&k, &m, &modes, 1e-12);
        // an explicit positive shift is refused
        let e = solve_generalized(
            &k,
            &m,
            &EigenOptions {
                shift: Shift::Value(1.0),
                ..Default::default()
            },
        );
        assert_eq!(e.unwrap_err(), EigenError::BadShift(1.0));
    }

    #[test]
    fn frequency_limit_and_massless_dofs() {
        // second DOF massless: only one finite mode, λ = k_eff/m with series springs 1,1.
        let k = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.0]);
        let m = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let modes = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        assert_eq!(modes.len(), 1);
        assert!((modes.eigenvalues[0] - 0.5).abs() < 1e-14);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let k = random_spd(20, &mut rng, 1.0);
        let m = DMatrix::identity(20, 20);
        let all = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        let fmax = 0.5 * (all.frequencies_hz()[5] + all.frequencies_hz()[6]);
        let some = solve_generalized(
            &k,
            &m,
            &EigenOptions {
                max_frequency_hz: Some(fmax),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(some.len(), 6);
        let capped = solve_generalized(
            &k,
            &m,
            &EigenOptions {
                max_modes: Some(3),
                parallel: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(capped.len(), 3);
        assert!((capped.eigenvalues[2] - all.eigenvalues[2]).abs() < 1e-12 * all.eigenvalues[2]);
    }

    #[test]
    fn indefinite_k_is_shifted_or_falls_back_to_mass_cholesky() {
        let m = DMatrix::identity(2, 2);
        // mildly indefinite: the automatic shift makes K − σM definite
        let k = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 4.0]);
        let modes = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        assert!((modes.eigenvalues[0] + 1.0).abs() < 1e-13);
        // strongly indefinite: Auto falls back to the mass Cholesky
        let k = DMatrix::from_row_slice(2, 2, &[-100.0, 0.0, 0.0, 4.0]);
        let modes = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        assert_eq!(modes.formulation, Formulation::MassCholesky);
        assert!((modes.eigenvalues[0] + 100.0).abs() < 1e-12);
        let e = solve_generalized(
            &k,
            &m,
            &EigenOptions {
                formulation: Formulation::Inverted,
                ..Default::default()
            },
        );
        assert!(matches!(e, Err(EigenError::NotPositiveDefinite(_))));
    }
}
