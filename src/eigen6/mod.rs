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
//! 3. Cyclic Jacobi on `A` ([`sym_eigen6`]): each rotation in the plane `(p, q)` with
//!    `θ = (a_qq − a_pp) / (2 a_pq)`, `t = sgn θ / (|θ| + √(θ² + 1))`,
//!    `c = 1/√(1 + t²)`, `s = t c` annihilates `a_pq` (Golub & Van Loan, *Matrix
//!    Computations*, 4th ed., §8.5.2; Rutishauser's formulation as in Numerical Recipes
//!    §11.1). It is evaluated as `t = sgn(d)·2a_pq / (|d| + √(d² + 4a_pq²))`,
//!    `d = a_qq − a_pp`, which needs no branch on `a_pq = 0` (then `t = 0`) and gives
//!    the 45° rotation for exactly repeated diagonals (`d = 0`), so repeated
//!    eigenvalues and zero eigenvalues need no special case.
//!    The 15 planes of a sweep are visited in 5 rounds of 3 disjoint pairs (a
//!    round-robin ordering, [`ROUNDS`]): the three angles of a round depend on disjoint
//!    entries, so they are computed independently (instruction-level parallelism in the
//!    scalar kernel) and the result equals the sequential cyclic-by-rounds Jacobi.
//!    Sweeps stop when `off(A) = (Σ_{p<q} a_pq²)^{1/2} ≤ ε·(Σ_i a_ii²)^{1/2}` with
//!    `ε` = [`f64::EPSILON`] (quadratic convergence: typically 4–6 sweeps), or after
//!    [`MAX_SWEEPS`].
//! 4. Modes `φ = L⁻ᵀ y`; since `Y` is orthogonal, `Φᵀ M Φ = Yᵀ L⁻¹ L Lᵀ L⁻ᵀ Y = I`.
//! 5. Eigenpairs are sorted ascending by a fixed 12-comparator sorting network
//!    ([`SORT6`]) shared with the batched path, so ties are ordered identically.
//!
//! Jacobi is chosen over Householder + QL because it is branch-free per rotation,
//! yields orthonormal vectors to working accuracy even for clustered eigenvalues, and
//! maps one-to-one onto the structure-of-arrays batched kernel in [`lanes`], whose
//! results then agree with the scalar ones to rounding.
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

/// Jacobi rotation `(c, s, t)` that annihilates `a_pq` of the 2×2 block
/// `[[a_pp, a_pq], [a_pq, a_qq]]`; see the module docs for the formula.
/// Shared verbatim by the scalar and the batched kernels.
#[inline(always)]
pub(crate) fn jacobi_angle(app: f64, aqq: f64, apq: f64) -> (f64, f64, f64) {
    let d = aqq - app;
    let h = (d * d + 4.0 * apq * apq).sqrt();
    let den = d.abs() + h;
    // den = 0 only if d = 0 and a_pq = 0; then t = 0 (identity rotation).
    let t0 = (2.0 * apq) / if den > 0.0 { den } else { 1.0 };
    let t = if d < 0.0 { -t0 } else { t0 };
    let c = 1.0 / (1.0 + t * t).sqrt();
    (c, t * c, t)
}

/// Working state of the scalar Jacobi kernel: `a` full symmetric, `vt[j]` the `j`-th
/// eigenvector (a row, so the vector update is one contiguous 6-vector operation).
struct Jacobi {
    a: [[f64; 6]; 6],
    vt: [[f64; 6]; 6],
}

impl Jacobi {
    /// Load the lower triangle of `m` (column-major storage `m[(i, j)] = cols[j][i]`).
    #[inline(always)]
    fn from_lower(cols: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
        let mut a = [[0.0; 6]; 6];
        for j in 0..6 {
            for i in j..6 {
                a[i][j] = cols[j][i];
                a[j][i] = cols[j][i];
            }
        }
        a
    }

    #[inline(always)]
    fn off_and_diag(&self) -> (f64, f64) {
        let mut off = 0.0;
        let mut diag = 0.0;
        for p in 0..6 {
            diag += self.a[p][p] * self.a[p][p];
            for q in (p + 1)..6 {
                off += self.a[p][q] * self.a[p][q];
            }
        }
        (off, diag)
    }

    /// Apply the rotation `(c, s, t)` in plane `(p, q)` to `a` (and to `vt` if
    /// `VECTORS`); the angle was computed from the current `a_pp, a_qq, a_pq`.
    #[inline(always)]
    fn rotate<const VECTORS: bool>(&mut self, p: usize, q: usize, (c, s, t): (f64, f64, f64)) {
        let apq = self.a[p][q];
        self.a[p][p] -= t * apq;
        self.a[q][q] += t * apq;
        self.a[p][q] = 0.0;
        self.a[q][p] = 0.0;
        for k in 0..6 {
            if k == p || k == q {
                continue;
            }
            let akp = self.a[k][p];
            let akq = self.a[k][q];
            let np = c * akp - s * akq;
            let nq = s * akp + c * akq;
            self.a[k][p] = np;
            self.a[p][k] = np;
            self.a[k][q] = nq;
            self.a[q][k] = nq;
        }
        if VECTORS {
            let vp = self.vt[p];
            let vq = self.vt[q];
            for i in 0..6 {
                self.vt[p][i] = c * vp[i] - s * vq[i];
                self.vt[q][i] = s * vp[i] + c * vq[i];
            }
        }
    }

    /// Run sweeps until `off(A) ≤ ε‖diag A‖` (or [`MAX_SWEEPS`]); returns the sweeps done.
    #[inline(always)]
    fn run<const VECTORS: bool>(&mut self) -> usize {
        let tol2 = f64::EPSILON * f64::EPSILON;
        for sweep in 0..MAX_SWEEPS {
            let (off, diag) = self.off_and_diag();
            if off <= tol2 * diag {
                return sweep;
            }
            for round in &ROUNDS {
                // Three independent angles first (disjoint entries), then the updates.
                let mut rot = [(1.0, 0.0, 0.0); 3];
                for (r, &(p, q)) in rot.iter_mut().zip(round.iter()) {
                    *r = jacobi_angle(self.a[p][p], self.a[q][q], self.a[p][q]);
                }
                for (r, &(p, q)) in rot.iter().zip(round.iter()) {
                    self.rotate::<VECTORS>(p, q, *r);
                }
            }
        }
        MAX_SWEEPS
    }

    /// Sort ascending with [`SORT6`]; returns `(values, vt)`.
    #[inline(always)]
    fn sorted<const VECTORS: bool>(&self) -> ([f64; 6], [[f64; 6]; 6]) {
        let mut w = [0.0; 6];
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = self.a[i][i];
        }
        let mut vt = self.vt;
        for &(i, j) in &SORT6 {
            if w[j] < w[i] {
                w.swap(i, j);
                if VECTORS {
                    vt.swap(i, j);
                }
            }
        }
        (w, vt)
    }
}

const IDENTITY6: [[f64; 6]; 6] = {
    let mut m = [[0.0; 6]; 6];
    let mut i = 0;
    while i < 6 {
        m[i][i] = 1.0;
        i += 1;
    }
    m
};

/// Eigenvalues and orthonormal eigenvectors of a symmetric 6×6 matrix (lower
/// triangle read), eigenvalues ascending. Cyclic Jacobi, see the module docs.
pub fn sym_eigen6(a: &Matrix6<f64>) -> SymEigen6 {
    let mut j = Jacobi {
        a: Jacobi::from_lower(&a.data.0),
        vt: IDENTITY6,
    };
    j.run::<true>();
    let (w, vt) = j.sorted::<true>();
    SymEigen6 {
        values: Vector6::from_column_slice(&w),
        vectors: Matrix6::from_data(ArrayStorage(vt)),
    }
}

/// Eigenvalues only (ascending) of a symmetric 6×6 matrix (lower triangle read).
/// Same rotations as [`sym_eigen6`] without accumulating vectors.
pub fn sym_eigenvalues6(a: &Matrix6<f64>) -> Vector6<f64> {
    let mut j = Jacobi {
        a: Jacobi::from_lower(&a.data.0),
        vt: IDENTITY6,
    };
    j.run::<false>();
    let (w, _) = j.sorted::<false>();
    Vector6::from_column_slice(&w)
}

/// Number of Jacobi sweeps [`sym_eigen6`] needs for `a` (diagnostics and benches).
pub fn jacobi_sweeps(a: &Matrix6<f64>) -> usize {
    let mut j = Jacobi {
        a: Jacobi::from_lower(&a.data.0),
        vt: IDENTITY6,
    };
    j.run::<false>()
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

    /// Standard form `A = L⁻¹ K L⁻ᵀ` (lower triangle of `K` read), full symmetric,
    /// row-major.
    #[inline(always)]
    fn reduce_rows(&self, k: &Matrix6<f64>) -> [[f64; 6]; 6] {
        let kk = Jacobi::from_lower(&k.data.0);
        let li = &self.linv;
        // W = L⁻¹ K: W[i][j] = Σ_{c ≤ i} L⁻¹[i][c] K[c][j].
        let mut w = [[0.0; 6]; 6];
        for i in 0..6 {
            for c in 0..=i {
                for j in 0..6 {
                    w[i][j] += li[i][c] * kk[c][j];
                }
            }
        }
        // A = W L⁻ᵀ: A[i][j] = Σ_{c ≤ j} W[i][c] L⁻¹[j][c], j ≥ i, mirrored.
        let mut a = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in i..6 {
                let mut s = 0.0;
                for c in 0..=j {
                    s += w[i][c] * li[j][c];
                }
                a[i][j] = s;
                a[j][i] = s;
            }
        }
        a
    }

    /// Standard form `A = L⁻¹ K L⁻ᵀ` of `K φ = λ M φ` (lower triangle of `K` read).
    pub fn reduce(&self, k: &Matrix6<f64>) -> Matrix6<f64> {
        let a = self.reduce_rows(k);
        Matrix6::from_data(ArrayStorage(a))
    }

    /// Solve `K φ = λ M φ`: eigenvalues ascending (rad²/s²) and mass-normalized modes.
    pub fn solve(&self, k: &Matrix6<f64>) -> GenEigen6 {
        let mut j = Jacobi {
            a: self.reduce_rows(k),
            vt: IDENTITY6,
        };
        j.run::<true>();
        let (w, y) = j.sorted::<true>();
        // φ_j = L⁻ᵀ y_j: φ[i] = Σ_{c ≥ i} L⁻¹[c][i] y[c].
        let li = &self.linv;
        let mut phi = [[0.0; 6]; 6];
        for (pj, yj) in phi.iter_mut().zip(y.iter()) {
            for c in 0..6 {
                for i in 0..=c {
                    pj[i] += li[c][i] * yj[c];
                }
            }
        }
        GenEigen6 {
            eigenvalues: Vector6::from_column_slice(&w),
            modes: Matrix6::from_data(ArrayStorage(phi)),
        }
    }

    /// Eigenvalues only (rad²/s², ascending) of `K φ = λ M φ`.
    pub fn solve_values(&self, k: &Matrix6<f64>) -> Vector6<f64> {
        let mut j = Jacobi {
            a: self.reduce_rows(k),
            vt: IDENTITY6,
        };
        j.run::<false>();
        let (w, _) = j.sorted::<false>();
        Vector6::from_column_slice(&w)
    }
}
