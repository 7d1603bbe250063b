//! Profile (skyline) `L D Lᵀ` factorisation of a sparse symmetric matrix, with a
//! reverse Cuthill–McKee ordering; the triangular solves and the inertia (Sturm count)
//! that the [`super::lanczos`] partial eigensolver needs.
//!
//! **Storage.** After the symmetric permutation `Â = P A Pᵀ` (`perm[new] = old`), column
//! `j` of the upper triangle is kept from its first nonzero row `f_j` down to the
//! diagonal (the *profile*, Bathe & Wilson's active-column storage): rows `f_j ..= j`.
//! Fill-in of `L` stays inside the profile, so the factor needs no other storage.
//!
//! **Factorisation** (active-column Crout, Bathe, *Finite Element Procedures*, §8.2.2):
//! with `g_ij = d_i l_ji` (i < j),
//!
//! ```text
//! g_ij = â_ij − Σ_{k = max(f_i, f_j)}^{i−1} l_ik g_kj,     l_ji = g_ij / d_i,
//! d_j  = â_jj − Σ_{i = f_j}^{j−1} l_ji g_ij,
//! ```
//!
//! every sum a dot product of two contiguous column segments. No pivoting: for a
//! positive definite matrix (`K`, `K − σM` with `σ ≤ 0`) this is Cholesky in `L D Lᵀ`
//! form; for the indefinite `K − λ_c M` of a Sturm check it exists as long as no pivot
//! vanishes, and then, by Sylvester's law of inertia, the number of negative pivots
//! `d_j` is the number of eigenvalues of `K φ = λ M φ` below `λ_c`.
//!
//! **Ordering.** Reverse Cuthill–McKee (George & Liu, *Computer Solution of Large Sparse
//! Positive Definite Systems*, §4.3) on the graph of the union of the nonzero patterns,
//! from a pseudo-peripheral start node per connected component: it keeps the profile of
//! a beam mesh to a few element widths (stage 4 of `problems/vehicle.toml`, 584 DOF: a
//! profile of 13 799 entries, 8 % of the dense lower triangle).
//!
//! Deterministic: the ordering depends only on the pattern (ties broken by index).

use nalgebra::DMatrix;

/// A symmetric sparsity pattern's ordering and profile (the symbolic factorisation).
#[derive(Debug, Clone)]
pub struct Profile {
    n: usize,
    /// `perm[new] = old`.
    perm: Vec<usize>,
    /// First row of each column's profile (new numbering).
    first: Vec<usize>,
    /// Offset of each column in the packed storage (`n + 1` entries).
    start: Vec<usize>,
    /// The pattern in the new numbering, compressed by rows, full symmetric storage:
    /// row pointers and column indices (diagonal included).
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
}

/// Reverse Cuthill–McKee ordering of a graph given by adjacency lists (no self loops):
/// returns `perm` with `perm[new] = old`.
pub fn reverse_cuthill_mckee(adj: &[Vec<usize>]) -> Vec<usize> {
    let n = adj.len();
    let degree: Vec<usize> = adj.iter().map(Vec::len).collect();
    let mut visited = vec![false; n];
    let mut order = Vec::with_capacity(n);
    // BFS levels from `s` over unvisited nodes: returns (last level, number of levels)
    let levels = |s: usize, visited: &[bool]| -> (Vec<usize>, usize) {
        let mut seen = visited.to_vec();
        seen[s] = true;
        let mut level = vec![s];
        let mut depth = 1;
        loop {
            let mut next = Vec::new();
            for &v in &level {
                for &w in &adj[v] {
                    if !seen[w] {
                        seen[w] = true;
                        next.push(w);
                    }
                }
            }
            if next.is_empty() {
                return (level, depth);
            }
            level = next;
            depth += 1;
        }
    };
    while order.len() < n {
        // start: an unvisited node of least degree, moved to a pseudo-peripheral node
        let mut s = (0..n)
            .filter(|&v| !visited[v])
            .min_by_key(|&v| (degree[v], v))
            .unwrap_or(0);
        let (mut last, mut depth) = levels(s, &visited);
        for _ in 0..8 {
            let cand = last
                .iter()
                .copied()
                .min_by_key(|&v| (degree[v], v))
                .unwrap_or(s);
            let (l2, d2) = levels(cand, &visited);
            if d2 <= depth {
                break;
            }
            (s, last, depth) = (cand, l2, d2);
        }
        // Cuthill–McKee from s: neighbours in increasing degree
        let begin = order.len();
        visited[s] = true;
        order.push(s);
        let mut head = begin;
        while head < order.len() {
            let v = order[head];
            head += 1;
            let mut nb: Vec<usize> = adj[v].iter().copied().filter(|&w| !visited[w]).collect();
            nb.sort_by_key(|&w| (degree[w], w));
            for w in nb {
                visited[w] = true;
                order.push(w);
            }
        }
    }
    order.reverse();
    order
}

impl Profile {
    /// The RCM ordering and profile of the union of the nonzero patterns of the
    /// symmetric `a` and `b` (dense storage; only the lower triangle is read).
    ///
    /// # Panics
    /// If `a` and `b` are not square of the same size.
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Self {
        let n = a.nrows();
        assert!(a.ncols() == n && b.nrows() == n && b.ncols() == n);
        let mut adj = vec![Vec::new(); n];
        let (sa, sb) = (a.as_slice(), b.as_slice());
        for j in 0..n {
            for i in j + 1..n {
                if sa[j * n + i] != 0.0 || sb[j * n + i] != 0.0 {
                    adj[i].push(j);
                    adj[j].push(i);
                }
            }
        }
        let perm = reverse_cuthill_mckee(&adj);
        let mut inv = vec![0; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old] = new;
        }
        let mut first: Vec<usize> = (0..n).collect();
        let mut rows: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
        for (old, nb) in adj.iter().enumerate() {
            let j = inv[old];
            for &o in nb {
                let i = inv[o];
                first[j] = first[j].min(i);
                rows[j].push(i);
            }
        }
        let mut start = Vec::with_capacity(n + 1);
        let mut off = 0;
        for (j, &fj) in first.iter().enumerate() {
            start.push(off);
            off += j - fj + 1;
        }
        start.push(off);
        let mut row_ptr = Vec::with_capacity(n + 1);
        let mut cols = Vec::new();
        for r in &mut rows {
            r.sort_unstable();
            row_ptr.push(cols.len());
            cols.extend_from_slice(r);
        }
        row_ptr.push(cols.len());
        Profile {
            n,
            perm,
            first,
            start,
            row_ptr,
            cols,
        }
    }

    /// Matrix size.
    pub fn size(&self) -> usize {
        self.n
    }

    /// `perm[new] = old`.
    pub fn permutation(&self) -> &[usize] {
        &self.perm
    }

    /// Number of stored entries of the profile (lower triangle with the diagonal).
    pub fn stored(&self) -> usize {
        self.start[self.n]
    }

    /// The permuted `P a Pᵀ` in compressed rows (values in the order of the pattern).
    pub fn sparse(&self, a: &DMatrix<f64>) -> SparseSymmetric {
        let vals = (0..self.n)
            .flat_map(|i| {
                self.cols[self.row_ptr[i]..self.row_ptr[i + 1]]
                    .iter()
                    .map(move |&j| (i, j))
            })
            .map(|(i, j)| a[(self.perm[i], self.perm[j])])
            .collect();
        SparseSymmetric {
            row_ptr: self.row_ptr.clone(),
            cols: self.cols.clone(),
            vals,
        }
    }
}

/// A symmetric matrix in compressed rows (full storage), in a [`Profile`]'s numbering.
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

/// `P (a + c·b) Pᵀ = L D Lᵀ` in a [`Profile`]'s storage.
#[derive(Debug, Clone)]
pub struct ProfileLdl {
    /// Column j: `l_ji` for rows `f_j ..< j`, then `d_j`.
    data: Vec<f64>,
    /// `d_j`.
    diag: Vec<f64>,
    /// `â_jj`, for the pivot ratios.
    a_diag: Vec<f64>,
}

impl ProfileLdl {
    /// Factors `P (a + c·b) Pᵀ` (`b` optional; dense symmetric storage, the upper
    /// triangle read). `None` if a pivot is zero or not finite (the factorisation does
    /// not exist without pivoting).
    pub fn factor(
        profile: &Profile,
        a: &DMatrix<f64>,
        b: Option<(&DMatrix<f64>, f64)>,
    ) -> Option<Self> {
        let n = profile.n;
        let (p, first, start) = (&profile.perm, &profile.first, &profile.start);
        let mut data = vec![0.0; profile.stored()];
        let mut a_diag = vec![0.0; n];
        let (sa, sb) = (a.as_slice(), b.map(|(b, c)| (b.as_slice(), c)));
        for j in 0..n {
            let oj = p[j];
            for i in first[j]..=j {
                let idx = oj * n + p[i];
                let mut v = sa[idx];
                if let Some((sb, c)) = sb {
                    v += c * sb[idx];
                }
                data[start[j] + i - first[j]] = v;
            }
            a_diag[j] = data[start[j] + j - first[j]];
        }
        let mut diag = vec![0.0; n];
        for j in 0..n {
            let (fj, cj) = (first[j], start[j]);
            let (done, rest) = data.split_at_mut(cj);
            let col = &mut rest[..j - fj + 1];
            // g_ij = â_ij − Σ_k l_ik g_kj
            for i in fj + 1..j {
                let fi = first[i];
                let lo = fi.max(fj);
                if lo < i {
                    let li = &done[start[i] + lo - fi..start[i] + i - fi];
                    let s = dot(li, &col[lo - fj..i - fj]);
                    col[i - fj] -= s;
                }
            }
            // l_ji = g_ij / d_i, d_j = â_jj − Σ l_ji g_ij
            let mut dj = col[j - fj];
            for (g, d) in col[..j - fj].iter_mut().zip(&diag[fj..j]) {
                let l = *g / d;
                dj -= l * *g;
                *g = l;
            }
            if dj == 0.0 || !dj.is_finite() {
                return None;
            }
            col[j - fj] = dj;
            diag[j] = dj;
        }
        Some(ProfileLdl { data, diag, a_diag })
    }

    /// Number of negative pivots: the number of negative eigenvalues of the factored
    /// matrix (Sylvester's law of inertia).
    pub fn negative_pivots(&self) -> usize {
        self.diag.iter().filter(|&&d| d < 0.0).count()
    }

    /// Smallest `|d_j| / |â_jj|` (1 for a diagonal matrix; tiny for a numerically
    /// singular one).
    pub fn min_pivot_ratio(&self) -> f64 {
        self.diag
            .iter()
            .zip(&self.a_diag)
            .map(|(d, a)| (d / a).abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// Solves `L D Lᵀ x = b` in place (`x` in the profile's numbering).
    pub fn solve_in_place(&self, profile: &Profile, x: &mut [f64]) {
        let n = profile.n;
        let (first, start) = (&profile.first, &profile.start);
        for j in 0..n {
            let fj = first[j];
            let col = &self.data[start[j]..start[j] + j - fj];
            x[j] -= dot(col, &x[fj..j]);
        }
        for (xi, d) in x.iter_mut().zip(&self.diag) {
            *xi /= d;
        }
        for j in (0..n).rev() {
            let fj = first[j];
            let xj = x[j];
            let col = &self.data[start[j]..start[j] + j - fj];
            for (xi, l) in x[fj..j].iter_mut().zip(col) {
                *xi -= l * xj;
            }
        }
    }
}

/// Dot product with four partial sums (a fixed order: deterministic; inlined so that it
/// takes the caller's target features, e.g. the AVX2 kernels of [`super::cb`]).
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

    /// Reassembles `P A Pᵀ = L D Lᵀ` from the factor and solves against a dense solve.
    #[test]
    fn factor_recomposes_and_solves() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for &(n, extra) in &[(1, 0), (7, 3), (60, 20), (150, 40)] {
            let mut a = random_sparse(n, &mut rng, extra);
            // make it positive definite: diagonal dominance
            for i in 0..n {
                let s: f64 = (0..n).map(|j| a[(i, j)].abs()).sum();
                a[(i, i)] = s + 1.0;
            }
            let zero = DMatrix::zeros(n, n);
            let pr = Profile::new(&a, &zero);
            let mut sorted = pr.permutation().to_vec();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "a permutation");
            let f = ProfileLdl::factor(&pr, &a, None).unwrap();
            assert_eq!(f.negative_pivots(), 0);
            // L and D dense, new numbering
            let mut l = DMatrix::identity(n, n);
            for j in 0..n {
                for i in pr.first[j]..j {
                    l[(j, i)] = f.data[pr.start[j] + i - pr.first[j]];
                }
            }
            let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(f.diag.clone()));
            let rec = &l * d * l.transpose();
            let p = pr.permutation();
            let pap = DMatrix::from_fn(n, n, |i, j| a[(p[i], p[j])]);
            assert!((&rec - &pap).amax() < 1e-12 * pap.amax(), "n {n}");
            // solve
            let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let mut x: Vec<f64> = (0..n).map(|i| b[p[i]]).collect();
            f.solve_in_place(&pr, &mut x);
            let reference = a
                .clone()
                .lu()
                .solve(&nalgebra::DVector::from_vec(b))
                .unwrap();
            for i in 0..n {
                assert!((x[i] - reference[p[i]]).abs() < 1e-12, "n {n}");
            }
            // the sparse product
            let sp = pr.sparse(&a);
            let xs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).cos()).collect();
            let mut y = vec![0.0; n];
            sp.mul_to(&xs, &mut y);
            let xd =
                nalgebra::DVector::from_fn(n, |o, _| xs[p.iter().position(|&q| q == o).unwrap()]);
            let yd = &a * xd;
            for i in 0..n {
                assert!((y[i] - yd[p[i]]).abs() < 1e-12);
            }
        }
    }

    /// The negative pivots of `K − c M` count the eigenvalues below c (against a dense
    /// generalized solve).
    #[test]
    fn inertia_counts_eigenvalues_below_the_shift() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let n = 40;
        let mut k = random_sparse(n, &mut rng, 15);
        for i in 0..n {
            let s: f64 = (0..n).map(|j| k[(i, j)].abs()).sum();
            k[(i, i)] = s + rng.random_range(0.1..3.0);
        }
        let mut m = DMatrix::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = rng.random_range(0.5..2.0);
        }
        let pr = Profile::new(&k, &m);
        let minv = m.map(|x| if x != 0.0 { 1.0 / x.sqrt() } else { 0.0 });
        let c = &minv * &k * &minv;
        let mut lam = c.symmetric_eigenvalues().as_slice().to_vec();
        lam.sort_by(f64::total_cmp);
        for w in lam.windows(2).step_by(5) {
            let cut = 0.5 * (w[0] + w[1]);
            let f = ProfileLdl::factor(&pr, &k, Some((&m, -cut))).unwrap();
            let below = lam.iter().filter(|&&l| l < cut).count();
            assert_eq!(f.negative_pivots(), below, "cut {cut}");
        }
    }

    /// RCM keeps a shuffled chain (a path graph) at bandwidth 1.
    #[test]
    fn rcm_recovers_a_path() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 50;
        let a = random_sparse(n, &mut rng, 0);
        let pr = Profile::new(&a, &DMatrix::zeros(n, n));
        assert!((1..n).all(|j| pr.first[j] + 1 >= j), "bandwidth 1");
        assert_eq!(pr.stored(), 2 * n - 1);
    }
}
