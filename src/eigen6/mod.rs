//! Fixed-size 6×6 symmetric and generalized symmetric eigen kernels for the
//! 6-DOF rigid-body modal solve (the hot path of optimization and robustness sweeps).
//!
//! # Problem
//! The mounted powertrain has `K φ = λ M φ` with `M = blockdiag(m·I3, J)` (SPD,
//! units kg and kg·m²) and `K` symmetric positive semi-definite (N/m, N·m/rad, N/rad).
//! The eigenvalues are `λ = ω²` in rad²/s²; `f = √λ / 2π`.
//!
//! # Method
//! 1. Cholesky `M = L Lᵀ` once per mass matrix ([`MassFactor6`]), keeping `L⁻¹`
//!    (lower triangular) so the reduction is two triangular products and no solve.
//! 2. Standard form `A = L⁻¹ K L⁻ᵀ` (symmetric, same eigenvalues as the pencil).
//! 3. Cyclic Jacobi on `A` ([`sym_eigen6`]): each rotation in the plane `(p, q)`,
//!    `t = tan φ` with `tan 2φ = 2a_pq / (a_qq − a_pp)`, `|φ| ≤ π/4`, `c = 1/√(1 + t²)`,
//!    `s = t c`, annihilates `a_pq`; then `a_pp −= t a_pq`, `a_qq += t a_pq` (Golub &
//!    Van Loan, *Matrix Computations*, 4th ed., §8.5.2; Rutishauser's formulation as in
//!    Numerical Recipes §11.1). It is evaluated without a branch on `a_pq = 0` and with
//!    two square roots and one division (`kernel::jacobi_angle`:
//!    `h = √(d² + 4a_pq²)`, `g = |d| + h`, `r = 1/√(2hg)`, `c = g r`,
//!    `s = 2 sgn(d) a_pq r`, `d = a_qq − a_pp`); `d = 0` gives the 45° rotation, so
//!    exactly repeated and zero eigenvalues need no special case. When
//!    `|a_pq| < 10⁻³ |d|` (nearly every rotation of the late sweeps) the series
//!    `t = x − x³ + 2x⁵`, `c = 1 − t²/2 + 3t⁴/8`, `x = a_pq/d`, exact to < 1e-18
//!    relative, replaces the square roots (`kernel::jacobi_angle_series`).
//!    The 15 planes of a sweep are visited in 5 rounds of 3 disjoint pairs (a
//!    round-robin ordering, [`ROUNDS`]): the three angles of a round depend on disjoint
//!    entries, so they are computed independently (instruction-level parallelism) and
//!    the result equals the sequential cyclic-by-rounds Jacobi.
//!    Sweeps stop when `off(A) = (Σ_{p<q} a_pq²)^{1/2} ≤ ε·(Σ_i a_ii²)^{1/2}` with
//!    `ε` = [`f64::EPSILON`] (quadratic convergence: 4–5 sweeps on the thesis-like
//!    designs of the bench), or after [`MAX_SWEEPS`].
//! 4. Modes `φ = L⁻ᵀ y`; since `Y` is orthogonal, `Φᵀ M Φ = Yᵀ L⁻¹ L Lᵀ L⁻ᵀ Y = I`.
//! 5. Eigenpairs are sorted ascending by a fixed 12-comparator sorting network
//!    ([`SORT6`]) shared with the batched path, so ties are ordered identically.
//!
//! Jacobi is chosen over Householder + QL because it is branch-free per rotation,
//! yields orthonormal vectors to working accuracy even for clustered eigenvalues, and
//! maps one-to-one onto the structure-of-arrays batched kernel in [`lanes`]: both run
//! the same generic source (`kernel`), so their results agree to rounding.
//!
//! # Batches
//! [`lanes`] solves [`lanes::LANES`] problems at once (structure of arrays);
//! [`batch::Batch`] owns one such batch for the callers (fill with up to `LANES`
//! designs' `K`, pad a short batch with lane 0, solve with their mass data or in a
//! modal basis ([`basis`]), read back per design). Module order, one way:
//! `kernel` ← `lanes` ← `basis` ← `batch`, all on [`crate::simd`].
//!
//! # Instruction sets
//! The scalar entry points run an `avx2,fma` build (fused multiply-adds, shorter
//! dependency chains) when [`crate::simd::Avx2Fma::detect`] finds both (checked once),
//! else the plain build. The two differ by rounding only.
//!
//! # Input conventions
//! [`sym_eigen6`] and [`MassFactor6::solve`] read only the **lower triangle** of their
//! symmetric argument (as `nalgebra::SymmetricEigen` does). [`MassFactor6::new`] reads
//! the lower triangle of `M`. Entries are assumed finite with magnitudes well inside
//! `1e±150` (squares are formed without scaling).
//!
//! Nothing here allocates.

// Index loops mirror the subscripts of the equations and give LLVM fixed trip
// counts to unroll and vectorize; iterator rewrites would obscure both.
#![allow(clippy::needless_range_loop)]

pub mod basis;
pub mod batch;
mod kernel;
pub mod lanes;

#[cfg(test)]
mod tests;

use nalgebra::{ArrayStorage, Matrix6, Vector6};

/// Maximum number of Jacobi sweeps; reached only for pathological input
/// (convergence is quadratic, 4–6 sweeps suffice in practice).
pub const MAX_SWEEPS: usize = 20;

/// Round-robin ordering of the 15 Jacobi planes `(p, q)`, `p < q`: 5 rounds of 3
/// disjoint pairs each.
pub const ROUNDS: [[(usize, usize); 3]; 5] = [
    [(0, 1), (2, 3), (4, 5)],
    [(0, 2), (1, 4), (3, 5)],
    [(0, 3), (1, 5), (2, 4)],
    [(0, 4), (1, 3), (2, 5)],
    [(0, 5), (1, 2), (3, 4)],
];

/// Optimal 6-input sorting network (12 compare-exchanges, Knuth TAOCP vol. 3,
/// §5.3.4); each pair `(i, j)`, `i < j`, puts the smaller eigenvalue at `i`.
pub const SORT6: [(usize, usize); 12] = [
    (1, 2),
    (4, 5),
    (0, 2),
    (3, 5),
    (0, 1),
    (3, 4),
    (1, 4),
    (0, 3),
    (2, 5),
    (1, 3),
    (2, 4),
    (2, 3),
];

/// Eigen-decomposition `A = V diag(values) Vᵀ` of a symmetric 6×6 matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymEigen6 {
    /// Eigenvalues, ascending (units of `A`).
    pub values: Vector6<f64>,
    /// Orthonormal eigenvectors as columns, column `j` belongs to `values[j]`.
    pub vectors: Matrix6<f64>,
}

/// Solution of the generalized problem `K φ = λ M φ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenEigen6 {
    /// `λ = ω²` in rad²/s², ascending.
    pub eigenvalues: Vector6<f64>,
    /// Mode shapes as columns `φ_j`, mass-normalized: `Φᵀ M Φ = I`
    /// (units: m·kg^{-1/2} for translations, rad·kg^{-1/2}·m^{-1} for rotations).
    pub modes: Matrix6<f64>,
}

impl GenEigen6 {
    /// Natural frequencies `f_j = √λ_j / 2π` in Hz, ascending; `λ_j < 0` (round-off
    /// of a singular `K`, of order 1e-12·max λ) gives 0.
    pub fn frequencies_hz(&self) -> Vector6<f64> {
        self.eigenvalues
            .map(|l| l.max(0.0).sqrt() / std::f64::consts::TAU)
    }
}

/// Below this `|x| = |a_pq / (a_qq − a_pp)|` the rotation is taken from its series
/// (`kernel::jacobi_angle_series`): truncation errors `5x⁷` in `t` and `5t⁶/16` in
/// `c` are then below 1e-18 relative, far under one ulp.
pub(crate) const SMALL_ANGLE: f64 = 1e-3;

#[cfg(test)]
pub(crate) use kernel::{is_small_angle, jacobi_angle, jacobi_angle_series};

const IDENTITY6: [[f64; 6]; 6] = {
    let mut m = [[0.0; 6]; 6];
    let mut i = 0;
    while i < 6 {
        m[i][i] = 1.0;
        i += 1;
    }
    m
};

/// Packed upper triangle ([`lanes::packed_index`]) of the lower triangle of `m`.
#[inline(always)]
fn pack_lower(m: &Matrix6<f64>) -> [f64; 21] {
    let cols = &m.data.0; // column-major: m[(i, j)] = cols[j][i]
    let mut a = [0.0; 21];
    for i in 0..6 {
        for j in i..6 {
            a[kernel::packed_index(i, j)] = cols[i][j];
        }
    }
    a
}

/// Eigenvalues and orthonormal eigenvectors of a symmetric 6×6 matrix (lower
/// triangle read), eigenvalues ascending. Cyclic Jacobi, see the module docs.
pub fn sym_eigen6(a: &Matrix6<f64>) -> SymEigen6 {
    let (w, vt) = kernel::sym_scalar::<true>(&pack_lower(a));
    SymEigen6 {
        values: Vector6::from_column_slice(&w),
        vectors: Matrix6::from_data(ArrayStorage(vt)),
    }
}

/// Eigenvalues only (ascending) of a symmetric 6×6 matrix (lower triangle read).
/// Same rotations as [`sym_eigen6`] without accumulating vectors.
pub fn sym_eigenvalues6(a: &Matrix6<f64>) -> Vector6<f64> {
    let (w, _) = kernel::sym_scalar::<false>(&pack_lower(a));
    Vector6::from_column_slice(&w)
}

/// Number of Jacobi sweeps [`sym_eigen6`] needs for `a` (diagnostics and benches;
/// counted with the non-fused build, the fused one may differ by rounding).
pub fn jacobi_sweeps(a: &Matrix6<f64>) -> usize {
    kernel::Jacobi::<f64>::new((), pack_lower(a)).run::<false>()
}

/// Cholesky factor of a 6×6 SPD mass matrix, `M = L Lᵀ`, with `L⁻¹`, computed once
/// per mass matrix and reused for every stiffness matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassFactor6 {
    /// `L`, lower triangular, `l[i][j]` = row `i`, column `j` (kg^{1/2}, kg^{1/2}·m).
    l: [[f64; 6]; 6],
    /// `L⁻¹`, lower triangular, row-major like `l`.
    linv: [[f64; 6]; 6],
}

impl MassFactor6 {
    /// The factor of `M = I` (then [`MassFactor6::solve`] is a plain symmetric solve).
    pub const fn identity() -> Self {
        Self {
            l: IDENTITY6,
            linv: IDENTITY6,
        }
    }

    /// Factor `M` (lower triangle read). `None` if `M` is not (numerically) SPD:
    /// a pivot `≤ 0` or a non-finite entry.
    pub fn new(m: &Matrix6<f64>) -> Option<Self> {
        let mut l = [[0.0; 6]; 6];
        for j in 0..6 {
            let mut d = m[(j, j)];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if d.is_nan() || d <= 0.0 || !d.is_finite() {
                return None;
            }
            let ljj = d.sqrt();
            l[j][j] = ljj;
            for i in (j + 1)..6 {
                let mut s = m[(i, j)];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                if !s.is_finite() {
                    return None;
                }
                l[i][j] = s / ljj;
            }
        }
        // L⁻¹ by forward substitution on the identity, column by column.
        let mut linv = [[0.0; 6]; 6];
        for j in 0..6 {
            linv[j][j] = 1.0 / l[j][j];
            for i in (j + 1)..6 {
                let mut s = 0.0;
                for k in j..i {
                    s += l[i][k] * linv[k][j];
                }
                linv[i][j] = -s / l[i][i];
            }
        }
        Some(Self { l, linv })
    }

    /// The Cholesky factor `L` (lower triangular).
    pub fn l(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|i, j| self.l[i][j])
    }

    /// `L⁻¹` (lower triangular).
    pub fn l_inv(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|i, j| self.linv[i][j])
    }

    /// `L⁻¹` as a row-major array (used by the batched path).
    pub(crate) fn linv_rows(&self) -> &[[f64; 6]; 6] {
        &self.linv
    }

    /// Standard form `A = L⁻¹ K L⁻ᵀ` of `K φ = λ M φ` (lower triangle of `K` read).
    pub fn reduce(&self, k: &Matrix6<f64>) -> Matrix6<f64> {
        let a = kernel::reduce((), &self.linv, &pack_lower(k));
        Matrix6::from_fn(|i, j| a[kernel::packed_index(i, j)])
    }

    /// Solve `K φ = λ M φ` (lower triangle of `K` read): eigenvalues ascending
    /// (rad²/s²) and mass-normalized modes.
    pub fn solve(&self, k: &Matrix6<f64>) -> GenEigen6 {
        let (w, phi) = kernel::gen_scalar::<true>(&self.linv, &pack_lower(k));
        GenEigen6 {
            eigenvalues: Vector6::from_column_slice(&w),
            modes: Matrix6::from_data(ArrayStorage(phi)),
        }
    }

    /// Eigenvalues only (rad²/s², ascending) of `K φ = λ M φ`.
    pub fn solve_values(&self, k: &Matrix6<f64>) -> Vector6<f64> {
        let (w, _) = kernel::gen_scalar::<false>(&self.linv, &pack_lower(k));
        Vector6::from_column_slice(&w)
    }
}
