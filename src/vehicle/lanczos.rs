//! The modes of `K φ = λ M φ` up to a frequency limit, by shift-invert Lanczos on the
//! sparse `K` and `M` (a [`super::sparse_ldlt`] factorisation, faer's), with a Sturm-sequence check
//! that none is missing.
//!
//! A vehicle stage has about 600 DOF but only a few dozen modes below the frequencies
//! anyone reads (31 below 500 Hz on `problems/vehicle.toml`); the dense solve computes
//! all of them. This one computes those below `λ_c = (2π f_c)²` only:
//!
//! - **Operator** `S = (K − σM)⁻¹ M` (σ ≤ 0 as in [`super::eigen`]'s inverted form:
//!   σ = 0 unless `K` is numerically singular, then [`super::eigen::AUTO_SHIFT`]). `S` is
//!   self-adjoint in the `M` inner product; `S φ = μ φ` with `μ = 1/(λ − σ)`, so the low
//!   modes are the largest μ, found first, and their relative accuracy does not depend
//!   on the stiffness contrast of `K` (a "rigid" frame).
//! - **Lanczos** with full `M`-reorthogonalisation (classical Gram–Schmidt, twice):
//!   `S Q_m = Q_m T_m + β_{m+1} q_{m+1} e_mᵀ`, `Q_mᵀ M Q_m = I`, `P = M Q` kept so that
//!   each projection is a dot product. Ritz pairs `(θ_i, Q_m s_i)` from `T_m s = θ s`;
//!   the residual is `‖S x − θ x‖_M = β_{m+1} |e_mᵀ s_i|`. A Ritz pair counts as
//!   converged when that is below `tol · θ_i` (default 1e-10: the eigenvalue is then
//!   exact to about `tol² θ / gap`, the shape to `tol θ / gap`).
//! - **Sturm check**: the number `ν` of eigenvalues below `λ_c` is the number of negative
//!   pivots of `K − λ_c M = L D Lᵀ` (Sylvester). The iteration stops when the `ν`
//!   largest Ritz values are converged and all lie above `θ_c = 1/(λ_c − σ)`. By
//!   interlacing, the k-th largest Ritz value is at most the k-th largest μ, so these
//!   are exactly the ν wanted modes. In exact arithmetic a single-vector Lanczos sees
//!   one copy of a repeated eigenvalue per Krylov space; the second copy comes in after
//!   a breakdown (`β ≈ 0`, an invariant subspace: the run restarts from a fresh vector
//!   `M`-orthogonal to the basis) or through round-off (tested). If the check has not
//!   passed after `min(n, 3ν + 60)` steps, [`modes_below`] returns `None` rather than an
//!   incomplete set, and the caller falls back to the dense solver.
//!
//! Deterministic: the start vector comes from a fixed-seed ChaCha8 stream, and every sum
//! has a fixed order. Shapes are `M`-normalised, eigenvalues ascending, as from
//! [`super::eigen::GeneralizedEigen::solve`]; [`Modes::complete_below`] is `λ_c`.
//!
//! Cost on `problems/vehicle.toml`, stage 4 (584 DOF): measured in
//! `benches/vehicle_system.rs`, see the README's performance table.
//!
//! References: Ericsson & Ruhe, "The spectral transformation Lanczos method", Math.
//! Comp. 35 (1980); Grimes, Lewis & Simon, SIAM J. Matrix Anal. Appl. 15 (1994);
//! Parlett, *The Symmetric Eigenvalue Problem*, ch. 13.

use super::eigen::{all_finite, EigenError, Formulation, Modes, AUTO_SHIFT};
use super::sparse_ldlt::{dot, Ldl, Pattern, SparseSymmetric};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{
    self_adjoint_evd_scratch, tridiagonal_self_adjoint_evd, ComputeEigenvectors,
};
use faer::{Mat, Par};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Pivot ratio below which `K` counts as numerically singular (as in the dense solver).
const SINGULAR_PIVOT_RATIO: f64 = 1e-9;

/// Default relative residual for a converged Ritz pair.
pub const DEFAULT_TOLERANCE: f64 = 1e-10;

/// Seed of the start vector's stream.
const START_SEED: u64 = 0x4c61_6e63_7a6f_7321;

/// `w -= Σ_i c_i q_i` with `c_i = p_iᵀ w` over the first `m` basis vectors, twice
/// (classical Gram–Schmidt with reorthogonalisation, "twice is enough").
fn orthogonalize(q: &[f64], p: &[f64], n: usize, m: usize, w: &mut [f64], c: &mut [f64]) {
    for _ in 0..2 {
        for (i, ci) in c[..m].iter_mut().enumerate() {
            *ci = dot(&p[i * n..(i + 1) * n], w);
        }
        for (i, &ci) in c[..m].iter().enumerate() {
            for (wk, qk) in w.iter_mut().zip(&q[i * n..(i + 1) * n]) {
                *wk -= ci * qk;
            }
        }
    }
}

/// Every mode with `f < limit_hz` of `K φ = λ M φ` (dense symmetric storage, sparse
/// content), or `Ok(None)` when the Lanczos run cannot certify the set (a repeated
/// eigenvalue, an indefinite `K`, a vanishing Sturm pivot): use the dense solver then.
///
/// # Errors
/// [`EigenError::Shape`] for mismatched sizes, [`EigenError::NonFinite`] for NaN/∞.
pub fn modes_below(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    limit_hz: f64,
    tol: f64,
) -> Result<Option<Modes>, EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(EigenError::Shape {
            k_rows: k.nrows(),
            k_cols: k.ncols(),
            m_rows: m.nrows(),
            m_cols: m.ncols(),
        });
    }
    if !all_finite(k.as_slice()) {
        return Err(EigenError::NonFinite("K"));
    }
    if !all_finite(m.as_slice()) {
        return Err(EigenError::NonFinite("M"));
    }
    let pattern = Pattern::new(k, m);
    // the operator's factor: K, or K − σM if K is numerically singular
    let positive = |f: &Ldl| f.negative_pivots() == 0;
    let (shift, mut op) = match Ldl::factor(&pattern, k, None) {
        Some(f) if positive(&f) && f.min_pivot_ratio() >= SINGULAR_PIVOT_RATIO => (0.0, f),
        _ => match Ldl::factor(&pattern, k, Some((m, -AUTO_SHIFT))) {
            Some(f) if positive(&f) => (AUTO_SHIFT, f),
            _ => return Ok(None),
        },
    };
    // Sturm count at the cut (moved by a hair if a pivot nearly vanishes)
    let mut lam_c = (2.0 * std::f64::consts::PI * limit_hz).powi(2);
    let mut nu = None;
    for _ in 0..3 {
        if let Some(f) = Ldl::factor(&pattern, k, Some((m, -lam_c))) {
            if f.min_pivot_ratio() > 1e-12 {
                nu = Some(f.negative_pivots());
                break;
            }
        }
        lam_c *= 1.0 + 1e-7;
    }
    let Some(nu) = nu else {
        return Ok(None);
    };
    let theta_c = 1.0 / (lam_c - shift);
    if nu == 0 {
        return Ok(Some(Modes {
            eigenvalues: Vec::new(),
            shapes: DMatrix::zeros(n, 0),
            formulation: Formulation::Inverted,
            shift,
            complete_below: lam_c,
        }));
    }
    let ms = pattern.sparse(m);
    let max_steps = n.min(3 * nu + 60);
    let run = Lanczos::run(&pattern, &mut op, &ms, n, nu, theta_c, max_steps, tol);
    let Some((theta, vectors)) = run else {
        return Ok(None);
    };
    // shapes M-normalised, ascending λ (descending θ)
    let mut shapes = DMatrix::zeros(n, nu);
    let mut mx = vec![0.0; n];
    for c in 0..nu {
        let x = &vectors[c * n..(c + 1) * n];
        ms.mul_to(x, &mut mx);
        let scale = 1.0 / dot(x, &mx).sqrt();
        for (r, &xr) in x.iter().enumerate() {
            shapes[(r, c)] = xr * scale;
        }
    }
    Ok(Some(Modes {
        eigenvalues: theta.iter().map(|t| 1.0 / t + shift).collect(),
        shapes,
        formulation: Formulation::Inverted,
        shift,
        complete_below: lam_c,
    }))
}

/// The Lanczos recurrence's state.
struct Lanczos {
    n: usize,
    /// Basis `Q` and `P = M Q`, column-major, `max_steps + 1` columns.
    q: Vec<f64>,
    p: Vec<f64>,
    alpha: Vec<f64>,
    /// `beta[j]` couples `q_j` and `q_{j+1}`.
    beta: Vec<f64>,
}

impl Lanczos {
    /// Runs until the `nu` largest Ritz values are converged and above `theta_c`;
    /// returns them (descending) and their Ritz vectors (column-major, n × nu), or
    /// `None` after `max_steps`.
    #[allow(clippy::too_many_arguments)]
    fn run(
        pattern: &Pattern,
        op: &mut Ldl,
        ms: &SparseSymmetric,
        n: usize,
        nu: usize,
        theta_c: f64,
        max_steps: usize,
        tol: f64,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let cols = max_steps + 1;
        let mut lz = Lanczos {
            n,
            q: vec![0.0; n * cols],
            p: vec![0.0; n * cols],
            alpha: Vec::with_capacity(cols),
            beta: Vec::with_capacity(cols),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(START_SEED);
        let mut w = vec![0.0; n];
        let mut z = vec![0.0; n];
        let mut c = vec![0.0; cols];
        let mut mem = MemBuffer::new(self_adjoint_evd_scratch::<f64>(
            cols,
            ComputeEigenvectors::Yes,
            Par::Seq,
            Default::default(),
        ));
        // a start vector in the range of S (purges M's null space): w = S x
        let mut fresh =
            |lz: &mut Lanczos, op: &mut Ldl, j: usize, w: &mut [f64], z: &mut [f64]| -> bool {
                for _ in 0..3 {
                    for x in z.iter_mut() {
                        *x = rng.random_range(-1.0..1.0);
                    }
                    ms.mul_to(z, w);
                    op.solve_in_place(pattern, w);
                    orthogonalize(&lz.q, &lz.p, n, j, w, &mut c);
                    ms.mul_to(w, z);
                    let b = dot(w, z).sqrt();
                    if b > 0.0 && b.is_finite() {
                        lz.q[j * n..(j + 1) * n]
                            .iter_mut()
                            .zip(w.iter())
                            .for_each(|(q, x)| *q = x / b);
                        lz.p[j * n..(j + 1) * n]
                            .iter_mut()
                            .zip(z.iter())
                            .for_each(|(p, x)| *p = x / b);
                        return true;
                    }
                }
                false
            };
        if !fresh(&mut lz, op, 0, &mut w, &mut z) {
            return None;
        }
        let mut next_check = nu.max(8);
        let mut c2 = vec![0.0; cols];
        for j in 0..max_steps {
            // w = S q_j = (K − σM)⁻¹ p_j
            w.copy_from_slice(&lz.p[j * n..(j + 1) * n]);
            op.solve_in_place(pattern, &mut w);
            let a = dot(&lz.p[j * n..(j + 1) * n], &w);
            lz.alpha.push(a);
            orthogonalize(&lz.q, &lz.p, n, j + 1, &mut w, &mut c2);
            ms.mul_to(&w, &mut z);
            let b = dot(&w, &z).max(0.0).sqrt();
            let scale = a.abs().max(lz.beta.last().copied().unwrap_or(0.0));
            let steps = j + 1;
            if b <= 1e-12 * scale || !b.is_finite() {
                // invariant subspace: T splits (β = 0) and the run restarts (column
                // `steps` ≤ `max_steps` exists)
                lz.beta.push(0.0);
                if !fresh(&mut lz, op, steps, &mut w, &mut z) {
                    return None;
                }
            } else {
                lz.beta.push(b);
                for (qk, wk) in lz.q[steps * n..(steps + 1) * n].iter_mut().zip(&w) {
                    *qk = wk / b;
                }
                for (pk, zk) in lz.p[steps * n..(steps + 1) * n].iter_mut().zip(&z) {
                    *pk = zk / b;
                }
            }
            if steps >= next_check || steps == max_steps {
                next_check = steps + (nu / 4).max(6);
                if let Some(done) = lz.converged(steps, nu, theta_c, tol, &mut mem) {
                    return Some(done);
                }
            }
        }
        None
    }

    /// The Ritz pairs of `T_m` (m = `steps`); `Some` if the `nu` largest are converged
    /// and above `theta_c`.
    fn converged(
        &self,
        steps: usize,
        nu: usize,
        theta_c: f64,
        tol: f64,
        mem: &mut MemBuffer,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        if steps < nu {
            return None;
        }
        let mdim = steps;
        let diag = faer::Col::<f64>::from_fn(mdim, |i| self.alpha[i]);
        let sub =
            faer::Col::<f64>::from_fn(mdim, |i| if i + 1 < mdim { self.beta[i] } else { 0.0 });
        let mut s = faer::Col::<f64>::zeros(mdim);
        let mut u = Mat::<f64>::zeros(mdim, mdim);
        tridiagonal_self_adjoint_evd(
            diag.as_diagonal(),
            sub.as_diagonal(),
            s.as_diagonal_mut(),
            Some(u.as_mut()),
            Par::Seq,
            MemStack::new(mem),
            Default::default(),
        )
        .ok()?;
        let b_next = self.beta[mdim - 1];
        // ascending from faer: the nu largest are the last nu
        for r in 0..nu {
            let i = mdim - 1 - r;
            let theta = s[i];
            if theta.is_nan() || theta <= theta_c {
                return None;
            }
            if (b_next * u[(mdim - 1, i)]).abs() > tol * theta {
                return None;
            }
        }
        let n = self.n;
        let mut theta = Vec::with_capacity(nu);
        let mut vectors = vec![0.0; n * nu];
        for r in 0..nu {
            let i = mdim - 1 - r;
            theta.push(s[i]);
            let x = &mut vectors[r * n..(r + 1) * n];
            for kk in 0..mdim {
                let coef = u[(kk, i)];
                for (xv, qv) in x.iter_mut().zip(&self.q[kk * n..(kk + 1) * n]) {
                    *xv += coef * qv;
                }
            }
        }
        Some((theta, vectors))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::raw_vehicle::FrameVariant;
    use crate::vehicle::coupled::assemble_stage;
    use crate::vehicle::eigen::{lambda_to_hz, solve_generalized, EigenOptions};
    use std::path::Path;

    /// `(max relative eigenvalue difference, max 1 − |MAC|)` against the dense solver's
    /// modes below the same cut; also checks `Φᵀ M Φ = I` and the residuals.
    fn compare_with_dense(k: &DMatrix<f64>, m: &DMatrix<f64>, lz: &Modes) -> (f64, f64) {
        let dense = solve_generalized(k, m, &EigenOptions::default()).unwrap();
        let below = dense
            .eigenvalues
            .iter()
            .filter(|&&l| l < lz.complete_below)
            .count();
        assert_eq!(lz.len(), below, "the Sturm count and the dense count agree");
        let gram = lz.shapes.transpose() * m * &lz.shapes;
        assert!((gram - DMatrix::identity(below, below)).amax() < 1e-9);
        let (mut de, mut dv) = (0.0f64, 0.0f64);
        for j in 0..below {
            let (a, b) = (lz.eigenvalues[j], dense.eigenvalues[j]);
            // relative, or against the shift for a rigid-body mode (λ ≈ 0)
            de = de.max((a - b).abs() / (b.abs() + lz.shift.abs()));
            let c = (lz.shapes.column(j).transpose() * m * dense.shapes.column(j))[0];
            dv = dv.max(1.0 - c.abs());
            // residual of K φ = λ M φ: against |λ − σ| ‖M φ‖ (the operator's scale for
            // this mode), plus the backward error of an ε-accurate solve of K
            let phi = lz.shapes.column(j);
            let r = (k * phi - m * phi * a).norm();
            let bound = 1e-8 * (a - lz.shift).abs() * (m * phi).norm()
                + 1e3 * f64::EPSILON * k.amax() * phi.norm();
            assert!(r < bound, "mode {j}: residual {r:e} > {bound:e}");
        }
        (de, dv)
    }

    #[test]
    fn vehicle_stages_match_the_dense_solver() {
        let p = crate::problem::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml"),
        )
        .unwrap();
        let mut v = p.vehicle.clone().expect("[vehicle]");
        // a coarser mesh keeps the dense reference quick in debug builds
        v.frame.max_element_length = 0.2;
        for (stage, variant, tol) in [
            (4, FrameVariant::Flexible, 1e-9),
            (3, FrameVariant::Flexible, 1e-9),
            (2, FrameVariant::Rigid, 1e-9),
            // the floating stiff frame: both solvers see the round-off of the assembled K
            // in the frame's rigid-body null space (see `super::eigen`), ≈ 1e-6 here
            (4, FrameVariant::Rigid, 1e-5),
        ] {
            let sys = assemble_stage(&p, &v, stage, variant).unwrap();
            let lz = modes_below(&sys.k, &sys.m, 500.0, DEFAULT_TOLERANCE)
                .unwrap()
                .expect("certified");
            assert!(lz.len() >= 6);
            assert_eq!(lambda_to_hz(lz.complete_below).round(), 500.0);
            let (de, dv) = compare_with_dense(&sys.k, &sys.m, &lz);
            eprintln!(
                "stage {stage} {variant:?}: {} modes, eigenvalues {de:.1e}, shapes {dv:.1e}",
                lz.len()
            );
            assert!(
                de < tol && dv < 1e-6,
                "stage {stage} {variant:?}: {de:e} {dv:e}"
            );
        }
    }

    /// A chain of masses on springs: free–free (singular K, shifted) and with massless
    /// nodes (singular M).
    #[test]
    fn singular_stiffness_and_massless_dofs() {
        let n = 120;
        let mut k = DMatrix::zeros(n, n);
        for i in 0..n - 1 {
            let s = 1e4 * (1.0 + (i % 7) as f64);
            k[(i, i)] += s;
            k[(i + 1, i + 1)] += s;
            k[(i, i + 1)] -= s;
            k[(i + 1, i)] -= s;
        }
        let mut m = DMatrix::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = if i % 5 == 4 {
                0.0
            } else {
                1.0 + 0.1 * (i % 3) as f64
            };
        }
        let lz = modes_below(&k, &m, 3.0, DEFAULT_TOLERANCE)
            .unwrap()
            .unwrap();
        assert!(lz.shift < 0.0, "a free chain is shifted");
        assert!(
            lambda_to_hz(lz.eigenvalues[0]).abs() < 1e-4,
            "the rigid-body mode"
        );
        let (de, dv) = compare_with_dense(&k, &m, &lz);
        assert!(de < 1e-8 && dv < 1e-8, "{de:e} {dv:e}");
    }

    /// A repeated eigenvalue: single-vector Lanczos sees one copy per Krylov space in
    /// exact arithmetic; the restart after an invariant subspace (small n) or round-off
    /// (large n) brings in the other. Either way the Sturm check only lets a complete
    /// set through: both copies, as the dense solver has them.
    #[test]
    fn repeated_eigenvalue_is_found_both_times() {
        for n in [12, 200] {
            let mut k = DMatrix::zeros(n, n);
            for i in 0..n {
                k[(i, i)] = (2.0 * std::f64::consts::PI * (1.0 + i as f64)).powi(2);
            }
            k[(1, 1)] = k[(0, 0)]; // 1 Hz twice, no 2 Hz
            let m = DMatrix::identity(n, n);
            let lz = modes_below(&k, &m, 4.5, DEFAULT_TOLERANCE)
                .unwrap()
                .expect("certified");
            let f: Vec<f64> = lz.eigenvalues.iter().map(|&l| lambda_to_hz(l)).collect();
            assert_eq!(f.len(), 4, "n {n}: {f:?}");
            for (a, b) in f.iter().zip([1.0, 1.0, 3.0, 4.0]) {
                assert!((a - b).abs() < 1e-9, "n {n}: {f:?}");
            }
            compare_with_dense(&k, &m, &lz);
        }
    }

    /// An indefinite `K` (a negative-stiffness DOF) has no positive definite `K − σM`:
    /// the Lanczos path declines (`None`) and leaves it to the dense solver's fallback.
    #[test]
    fn indefinite_stiffness_is_declined() {
        let n = 90;
        let mut k = DMatrix::identity(n, n) * 1e4;
        k[(3, 3)] = -50.0;
        let m = DMatrix::identity(n, n);
        assert!(modes_below(&k, &m, 10.0, DEFAULT_TOLERANCE)
            .unwrap()
            .is_none());
    }
}
