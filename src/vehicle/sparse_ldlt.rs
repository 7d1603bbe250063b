//! Sparse `L D Lᵀ` of a symmetric matrix given in dense storage with sparse content (the
//! vehicle's `K`, `K − σM`, `K − λ_c M`): the solves and the inertia (Sturm count) that
//! the [`super::lanczos`] partial eigensolver needs, by faer's sparse Cholesky module.
//!
//! **Why faer.** This replaces a hand-written profile (skyline) `L D Lᵀ` with a reverse
//! Cuthill–McKee ordering. `benches/numerics.rs` measured both on stage 4 of
//! `problems/vehicle.toml` (flexible frame, 584 DOF; medians, criterion): factor of `K`
//! 0.16 ms (faer) against 1.21 ms (skyline); factor of `K − λ_c M` plus the Sturm count
//! 0.29 against 1.19 ms; one solve 34 against 70 µs; the symbolic analysis (faer's AMD
//! ordering and elimination tree) 0.87 ms against 1.83 ms for RCM and the profile. The
//! maintained crate is faster at every step, so ours went (issue 11, item 6).
//!
//! **Use.** [`Pattern::new`] does the symbolic analysis once per nonzero pattern (the
//! union of two matrices' patterns, so that `a + c·b` factors on it for any `c`);
//! [`Ldl::factor`] the numeric factorisation (faer chooses a simplicial or supernodal
//! factor from the symbolic's flop estimate); [`Ldl::solve_in_place`] solves in the
//! original numbering (faer applies its permutation) and allocates nothing: its
//! workspace is held by the factor.
//!
//! **No pivoting, no regularisation**, as before: faer's `L D Lᵀ` fails (here `None`)
//! exactly where the old profile factor did, on a pivot that is zero or not finite. For
//! a positive definite matrix it is Cholesky in `L D Lᵀ` form; for the indefinite
//! `K − λ_c M` of a Sturm check it exists as long as no pivot vanishes, and then, by
//! Sylvester's law of inertia, the number of negative `d_j` is the number of
//! eigenvalues of `K φ = λ M φ` below `λ_c` ([`Ldl::negative_pivots`]).
//!
//! Deterministic: the ordering depends only on the pattern; the factor and solves run
//! sequentially (`Par::Seq`).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};
use nalgebra::DMatrix;

/// A symmetric sparsity pattern and its symbolic `L D Lᵀ` (AMD ordering).
#[derive(Debug)]
pub struct Pattern {
    n: usize,
    symbolic: SymbolicCholesky<usize>,
    /// The lower triangle (diagonal included) in compressed columns, original numbering.
    lower: SymbolicSparseColMat<usize>,
    /// Dense column-major index of each entry of `lower`.
    src: Vec<usize>,
    /// Per factor column `j` (faer's numbering): the dense index of `A[p_j, p_j]` and the
    /// position of `d_j` in the factor's values.
    diag_src: Vec<usize>,
    d_pos: Vec<usize>,
    /// The full symmetric pattern in compressed rows, original numbering.
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
}

impl Pattern {
    /// The symbolic factorisation of the union of the nonzero patterns of the symmetric
    /// `a` and `b` (dense storage; only the lower triangle is read), diagonal included.
    ///
    /// # Panics
    /// If `a` and `b` are not square of the same size.
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Self {
        let n = a.nrows();
        assert!(a.ncols() == n && b.nrows() == n && b.ncols() == n);
        let (sa, sb) = (a.as_slice(), b.as_slice());
        let (mut col_ptr, mut row_idx, mut src) = (Vec::with_capacity(n + 1), vec![], vec![]);
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); n];
        col_ptr.push(0);
        for j in 0..n {
            for i in j..n {
                let s = j * n + i;
                if i == j || sa[s] != 0.0 || sb[s] != 0.0 {
                    row_idx.push(i);
                    src.push(s);
                    rows[i].push(j);
                    if i != j {
                        rows[j].push(i);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
        let lower = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let symbolic = factorize_symbolic_cholesky(
            lower.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .expect("the symbolic factorisation of a valid square pattern");
        let old = |j: usize| symbolic.perm().map_or(j, |p| p.arrays().0[j]);
        let diag_src = (0..n).map(|j| old(j) * (n + 1)).collect();
        let d_pos = diagonal_positions(&symbolic, n);
        let mut row_ptr = Vec::with_capacity(n + 1);
        let mut cols = Vec::new();
        for r in &mut rows {
            r.sort_unstable();
            row_ptr.push(cols.len());
            cols.extend_from_slice(r);
        }
        row_ptr.push(cols.len());
        Pattern {
            n,
            symbolic,
            lower,
            src,
            diag_src,
            d_pos,
            row_ptr,
            cols,
        }
    }

    /// Matrix size.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Number of stored entries of the factor `L` (faer's values, `D` included).
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Whether faer chose a supernodal (rather than simplicial) factor.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }

    /// `a` on the pattern, compressed rows (full symmetric storage, original numbering).
    pub fn sparse(&self, a: &DMatrix<f64>) -> SparseSymmetric {
        let vals = (0..self.n)
            .flat_map(|i| {
                self.cols[self.row_ptr[i]..self.row_ptr[i + 1]]
                    .iter()
                    .map(move |&j| (i, j))
            })
            .map(|(i, j)| a[(i, j)])
            .collect();
        SparseSymmetric {
            row_ptr: self.row_ptr.clone(),
            cols: self.cols.clone(),
            vals,
        }
    }
}

/// Position of each `d_j` in faer's factor values (`j` in faer's numbering).
fn diagonal_positions(symbolic: &SymbolicCholesky<usize>, n: usize) -> Vec<usize> {
    let mut pos = vec![usize::MAX; n];
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = s.factor();
            let (cp, ri) = (f.col_ptr(), f.row_idx());
            for (j, p) in pos.iter_mut().enumerate() {
                *p = (cp[j]..cp[j + 1])
                    .find(|&q| ri[q] == j)
                    .expect("a simplicial factor column holds its diagonal");
            }
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            for k in 0..s.n_supernodes() {
                let (start, end) = (s.supernode_begin()[k], s.supernode_end()[k]);
                let ncols = end - start;
                let nrows = s.supernode(k).pattern().len() + ncols;
                let base = s.col_ptr_for_val()[k];
                for jj in 0..ncols {
                    pos[start + jj] = base + jj * nrows + jj;
                }
            }
        }
    }
    assert!(pos.iter().all(|&p| p < symbolic.len_val()));
    pos
}

/// A symmetric matrix in compressed rows (full storage), on a [`Pattern`].
#[derive(Debug, Clone)]
pub struct SparseSymmetric {
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl SparseSymmetric {
    /// `y = A x`.
    pub fn mul_to(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let (lo, hi) = (self.row_ptr[i], self.row_ptr[i + 1]);
            *yi = self.cols[lo..hi]
                .iter()
                .zip(&self.vals[lo..hi])
                .map(|(&j, v)| v * x[j])
                .sum();
        }
    }
}

/// faer's `P (a + c·b) Pᵀ = L D Lᵀ` on a [`Pattern`] (`P` its AMD ordering), with the
/// solve's workspace.
pub struct Ldl {
    values: Vec<f64>,
    negative: usize,
    min_ratio: f64,
    solve_mem: MemBuffer,
}

impl Ldl {
    /// Factors `a + c·b` (`b` optional; dense symmetric storage, the lower triangle
    /// read, on `pattern`'s entries). `None` if a pivot is zero or not finite (the
    /// factorisation does not exist without pivoting).
    pub fn factor(
        pattern: &Pattern,
        a: &DMatrix<f64>,
        b: Option<(&DMatrix<f64>, f64)>,
    ) -> Option<Self> {
        let sa = a.as_slice();
        let vals: Vec<f64> = match b.map(|(b, c)| (b.as_slice(), c)) {
            None => pattern.src.iter().map(|&s| sa[s]).collect(),
            Some((sb, c)) => pattern.src.iter().map(|&s| sa[s] + c * sb[s]).collect(),
        };
        let sym = &pattern.symbolic;
        let mut values = vec![0.0; sym.len_val()];
        let mut mem =
            MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()));
        sym.factorize_numeric_ldlt(
            &mut values,
            SparseColMatRef::new(pattern.lower.as_ref(), &vals),
            Side::Lower,
            LdltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .ok()?;
        let (mut negative, mut min_ratio) = (0, f64::INFINITY);
        for (&p, &s) in pattern.d_pos.iter().zip(&pattern.diag_src) {
            let d = values[p];
            negative += usize::from(d < 0.0);
            let mut ajj = sa[s];
            if let Some((b, c)) = b {
                ajj += c * b.as_slice()[s];
            }
            min_ratio = min_ratio.min((d / ajj).abs());
        }
        let solve_mem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
        Some(Ldl {
            values,
            negative,
            min_ratio,
            solve_mem,
        })
    }

    /// Number of negative pivots: the number of negative eigenvalues of the factored
    /// matrix (Sylvester's law of inertia).
    pub fn negative_pivots(&self) -> usize {
        self.negative
    }

    /// Smallest `|d_j| / |â_jj|` over the pivots (`â` the permuted matrix: 1 for a
    /// diagonal matrix; tiny for a numerically singular one).
    pub fn min_pivot_ratio(&self) -> f64 {
        self.min_ratio
    }

    /// Solves `(a + c·b) x = rhs` in place (`x` holds `rhs` on entry; original
    /// numbering). Allocates nothing.
    pub fn solve_in_place(&mut self, pattern: &Pattern, x: &mut [f64]) {
        let n = pattern.n;
        LdltRef::new(&pattern.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_mem),
        );
    }
}

/// Dot product with four partial sums (a fixed order: deterministic; inlined so that it
/// takes the caller's target features).
#[inline(always)]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let tail: f64 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A random sparse symmetric matrix: a shuffled chain plus random long edges.
    fn random_sparse(n: usize, rng: &mut ChaCha8Rng, extra: usize) -> DMatrix<f64> {
        let mut idx: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            idx.swap(i, rng.random_range(0..=i));
        }
        let mut a = DMatrix::zeros(n, n);
        let link = |a: &mut DMatrix<f64>, i: usize, j: usize, v: f64| {
            a[(i, j)] += v;
            a[(j, i)] += v;
        };
        for w in idx.windows(2) {
            link(&mut a, w[0], w[1], rng.random_range(-1.0..1.0));
        }
        for _ in 0..extra {
            let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
            if i != j {
                link(&mut a, i, j, rng.random_range(-1.0..1.0));
            }
        }
        a
    }

    /// Solves against a dense solve; the sparse product against the dense one.
    #[test]
    fn factor_solves() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for &(n, extra) in &[(1, 0), (7, 3), (60, 20), (150, 40), (400, 300)] {
            let mut a = random_sparse(n, &mut rng, extra);
            // make it positive definite: diagonal dominance
            for i in 0..n {
                let s: f64 = (0..n).map(|j| a[(i, j)].abs()).sum();
                a[(i, i)] = s + 1.0;
            }
            let pattern = Pattern::new(&a, &DMatrix::zeros(n, n));
            assert_eq!(pattern.size(), n);
            let mut f = Ldl::factor(&pattern, &a, None).unwrap();
            assert_eq!(f.negative_pivots(), 0);
            assert!(f.min_pivot_ratio() > 0.0 && f.min_pivot_ratio() <= 1.0 + 1e-12);
            let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let mut x = b.clone();
            f.solve_in_place(&pattern, &mut x);
            let reference = a
                .clone()
                .lu()
                .solve(&nalgebra::DVector::from_vec(b))
                .unwrap();
            for i in 0..n {
                assert!((x[i] - reference[i]).abs() < 1e-12, "n {n}");
            }
            let sp = pattern.sparse(&a);
            let xs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).cos()).collect();
            let mut y = vec![0.0; n];
            sp.mul_to(&xs, &mut y);
            let yd = &a * nalgebra::DVector::from_vec(xs);
            for i in 0..n {
                assert!((y[i] - yd[i]).abs() < 1e-12);
            }
        }
    }

    /// The negative pivots of `K − c M` count the eigenvalues below c (against a dense
    /// generalized solve); both the simplicial and the supernodal factor.
    #[test]
    fn inertia_counts_eigenvalues_below_the_shift() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut kinds = Vec::new();
        for (n, extra) in [(40, 15), (300, 1500)] {
            let mut k = random_sparse(n, &mut rng, extra);
            for i in 0..n {
                let s: f64 = (0..n).map(|j| k[(i, j)].abs()).sum();
                k[(i, i)] = s + rng.random_range(0.1..3.0);
            }
            let mut m = DMatrix::zeros(n, n);
            for i in 0..n {
                m[(i, i)] = rng.random_range(0.5..2.0);
            }
            let pattern = Pattern::new(&k, &m);
            kinds.push(pattern.is_supernodal());
            let minv = m.map(|x| if x != 0.0 { 1.0 / x.sqrt() } else { 0.0 });
            let c = &minv * &k * &minv;
            let mut lam = c.symmetric_eigenvalues().as_slice().to_vec();
            lam.sort_by(f64::total_cmp);
            for w in lam.windows(2).step_by(n / 8) {
                let cut = 0.5 * (w[0] + w[1]);
                let f = Ldl::factor(&pattern, &k, Some((&m, -cut))).unwrap();
                let below = lam.iter().filter(|&&l| l < cut).count();
                assert_eq!(f.negative_pivots(), below, "n {n} cut {cut}");
            }
        }
        assert_eq!(kinds, [false, true], "both kinds of factor were tested");
    }

    /// An exactly vanishing pivot: no factor (as without pivoting it does not exist).
    #[test]
    fn zero_pivot_is_none() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let pattern = Pattern::new(&a, &DMatrix::zeros(2, 2));
        assert!(Ldl::factor(&pattern, &a, None).is_none());
        let z = DMatrix::zeros(3, 3);
        assert!(Ldl::factor(&Pattern::new(&z, &z), &z, None).is_none());
    }
}
