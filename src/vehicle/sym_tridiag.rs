//! The dense symmetric eigensolver of the reduced vehicle ([`super::cb`]): Householder
//! tridiagonalisation `C = Q T Qᵀ` (LAPACK `dsytd2` order, padded storage, the rank-2
//! update fused with the next matrix–vector product) accumulating only the six leading
//! rows of `Q`, then implicit QL with Wilkinson shifts on `T` in the root-free form of
//! Pal, Walker and Kahan (LAPACK `dsterf`; EISPACK `tql2` as the fallback and the tests'
//! reference), with an early stop once the six modes of largest powertrain share are
//! decided. The equations, storage and measured costs are in the docs of [`super::cb`]
//! and of each function below.
//!
//! The slice kernels run on [`Chunk4`] (four lanes, [`crate::simd`]): AVX2 + FMA
//! registers ([`F64x4`], with the [`Avx2Fma`] token) when the CPU has them, portable
//! arrays with `f64::mul_add` otherwise, the same operations in the same order, the same
//! bits (unit test). Nothing here allocates after [`TridiagWorkspace::new`].

use super::sparse_ldlt::dot;
#[cfg(target_arch = "x86_64")]
use crate::simd::F64x4;
use crate::simd::{Avx2Fma, Chunk4};

/// `n` rounded up to a multiple of 4.
pub(super) fn padded(n: usize) -> usize {
    n.div_ceil(4) * 4
}

/// Scratch of the dense symmetric eigensolver for one size `n` (allocated once, reused).
#[derive(Debug, Clone)]
pub(super) struct TridiagWorkspace {
    pub(super) n: usize,
    /// Leading dimension of `a` (n rounded up to a multiple of 4).
    pub(super) ld: usize,
    /// `C` (ld × ld, column-major, both triangles, zero padding), then the Householder
    /// vectors (v_k in column k); followed, in the same allocation, by the
    /// tridiagonalisation's vectors, each of length ld, indexed by row of `C`, zero
    /// outside the active rows: the current Householder vector `v`, `u` of the rank-2
    /// update, the next Householder vector `vₙ`, `pₙ = τ A₂₂ vₙ`, the columns' own terms
    /// of `pₙ`, then the leading six rows of `Q` (6 × ld, row-major). One allocation
    /// keeps their relative offsets fixed (no chance 4 KiB aliasing between them).
    /// Used from its first 64-byte boundary on ([`aligned_block`]).
    pub(super) a: Vec<f64>,
    /// Tridiagonal: diagonal, subdiagonal; Householder scalars.
    pub(super) d: Vec<f64>,
    pub(super) e: Vec<f64>,
    pub(super) tau: Vec<f64>,
    /// Leading six rows of the eigenvectors (6 × n, column-major).
    pub(super) w: Vec<f64>,
    /// `‖w_j‖²` per eigenvalue (the powertrain share).
    pub(super) share: Vec<f64>,
    /// `(d, e, w)` as the tridiagonalisation left them, for the fallback QL.
    pub(super) t_copy: (Vec<f64>, Vec<f64>, Vec<f64>),
}

impl TridiagWorkspace {
    /// Workspace for an `n × n` matrix.
    pub(super) fn new(n: usize) -> Self {
        let ld = padded(n);
        TridiagWorkspace {
            n,
            ld,
            a: vec![0.0; ld * ld + 11 * ld + 7],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![0.0; n],
            w: vec![0.0; 6 * n],
            share: vec![0.0; n],
            t_copy: (vec![0.0; n], vec![0.0; n], vec![0.0; 6 * n]),
        }
    }

    /// The matrix `C` (ld × ld, column-major) to fill before [`tridiagonalize`].
    pub(super) fn matrix_mut(&mut self) -> &mut [f64] {
        let ld = self.ld;
        &mut aligned_block(&mut self.a, ld)[..ld * ld]
    }
}

/// The part of `a` (the workspace's `a`) from its first 64-byte boundary on, of length
/// `ld² + 11 ld` (`a` has 7 more elements). With `ld` a multiple of 4 every 4-lane
/// chunk of the tridiagonalisation is then 32-byte aligned and never straddles a cache
/// line: with the allocator's 16-byte alignment, half of the runs had every other load
/// split, and the same n = 38 tridiagonalisation took 9–12 µs instead of 7.5 µs.
pub(super) fn aligned_block(a: &mut [f64], ld: usize) -> &mut [f64] {
    let off = match a.as_ptr().align_offset(64) {
        o if o < 8 => o,
        _ => 0,
    };
    &mut a[off..off + ld * ld + 11 * ld]
}

/// The reflector `H = I − τ v vᵀ` with `H x = β e₀` (LAPACK `dlarfg`): writes
/// `v = [1, x₁.. / (x₀ − β)]` into `v` and returns `(τ, β)`; `τ = 0`, `v = 0` if
/// `x₁.. = 0` (no reflection; `v = 0` makes the fused update below a no-op).
#[inline(always)]
fn reflector(x: &[f64], v: &mut [f64]) -> (f64, f64) {
    let alpha = x[0];
    let xnorm2 = dot(&x[1..], &x[1..]);
    if xnorm2 == 0.0 {
        v.fill(0.0);
        return (0.0, alpha);
    }
    let beta = -alpha.signum() * (alpha * alpha + xnorm2).sqrt();
    let scale = 1.0 / (alpha - beta);
    v[0] = 1.0;
    for (vi, xi) in v[1..].iter_mut().zip(&x[1..]) {
        *vi = xi * scale;
    }
    ((beta - alpha) / beta, beta)
}

/// Householder tridiagonalisation of the symmetric `ws.a` (n × n in a column-major
/// ld × ld array, both triangles given, zero padding): `A = Q T Qᵀ`,
/// `Q = H_0 ⋯ H_{n−3}`, `H_k = I − τ_k v_k v_kᵀ` acting on indices `k+1 ..` (LAPACK
/// `dsytd2` lower, unblocked), with the rank-2 update of step k and the matrix–vector
/// product `A₂₂ v_{k+1}` of step k+1 fused into one pass over the trailing lower
/// triangle. On return `ws.d`, `ws.e` hold `T` (`e[n−1] = 0`), `v_k` is in
/// `a[k+1.., k]`, `τ_k` in `ws.tau`, and `ws.w` holds the leading six rows of `Q`
/// (6 × n).
///
/// The inner loops run on whole 4-lane chunks ([`Chunk4`]: AVX2 + FMA registers when the
/// CPU has them, plain arrays otherwise, the same operations in the same order, fused
/// multiply–adds as `f64::mul_add`, so both give the same numbers). FMA serves the
/// accumulations only: the update `x − (v_i u_j + u_i v_j)` keeps its two rounded
/// products, which are the same for `(i, j)` and `(j, i)`. Column `j` is processed from
/// row `j` rounded down to a multiple of 4 to `ld`: its first chunk holds up to three
/// entries above the diagonal, which are updated along (they stay equal to their
/// mirror images below the diagonal);
/// rows above the active part carry `v = u = 0`, so `x −= v_i u_j + u_i v_j` leaves
/// them unchanged, exactly.
pub(super) fn tridiagonalize(ws: &mut TridiagWorkspace) {
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = Avx2Fma::detect() {
        // SAFETY: `tok` proves AVX2 and FMA on this CPU.
        unsafe { tridiagonalize_avx2(tok, ws) };
        return;
    }
    tridiagonalize_impl::<[f64; 4]>((), ws);
}

/// [`tridiagonalize_impl`] on AVX2 registers with FMA.
///
/// # Safety
/// None beyond the token's (it proves AVX2 and FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tridiagonalize_avx2(tok: Avx2Fma, ws: &mut TridiagWorkspace) {
    tridiagonalize_impl::<F64x4>(tok, ws);
}

/// `Σ x_i y_i` over whole chunks (lengths a multiple of 4), eight partial sums (two
/// registers, the even and the odd chunks: half the serial chain of fused adds).
#[inline(always)]
fn dot4<L: Chunk4>(tok: L::Token, x: &[f64], y: &[f64]) -> f64 {
    let (mut even, mut odd) = (L::splat(tok, 0.0), L::splat(tok, 0.0));
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    if let (Some(a), Some(b)) = (xc.remainder().get(..4), yc.remainder().get(..4)) {
        even = L::load(tok, a).mul(L::load(tok, b));
    }
    for (a, b) in xc.zip(yc) {
        even = L::load(tok, a).mul_add(L::load(tok, b), even);
        odd = L::load(tok, &a[4..]).mul_add(L::load(tok, &b[4..]), odd);
    }
    even.add(odd).sum()
}

/// `y += α x` over whole chunks.
#[inline(always)]
fn axpy4<L: Chunk4>(tok: L::Token, y: &mut [f64], alpha: f64, x: &[f64]) {
    let al = L::splat(tok, alpha);
    for (a, b) in y.chunks_exact_mut(4).zip(x.chunks_exact(4)) {
        L::load(tok, b).mul_add(al, L::load(tok, a)).store(a);
    }
}

#[inline(always)]
fn tridiagonalize_impl<L: Chunk4>(tok: L::Token, ws: &mut TridiagWorkspace) {
    let (n, ld) = (ws.n, ws.ld);
    // the matrix and the vectors in one allocation (fixed relative offsets: no
    // chance 4 KiB aliasing between a vector and another, see TridiagWorkspace::a)
    let (a, vecs) = aligned_block(&mut ws.a, ld).split_at_mut(ld * ld);
    let (mut vb, vecs) = vecs.split_at_mut(ld);
    let (ub, vecs) = vecs.split_at_mut(ld);
    let (mut vnb, vecs) = vecs.split_at_mut(ld);
    let (pb, vecs) = vecs.split_at_mut(ld);
    let (ptb, wrb) = vecs.split_at_mut(ld);
    ws.tau.fill(0.0);
    vb.fill(0.0);
    pb.fill(0.0);
    ub.fill(0.0);
    vnb.fill(0.0);
    if n >= 3 {
        let (t, beta) = first_reflector::<L>(tok, a, (n, ld), vb, pb);
        ws.tau[0] = t;
        ws.e[0] = beta;
    }
    wrb.fill(0.0);
    for r in 0..6.min(n) {
        wrb[r * ld + r] = 1.0;
    }
    for k in 0..n.saturating_sub(2) {
        let o = k + 1;
        let s0 = o & !3;
        let t = ws.tau[k];
        // the six leading rows of Q: W ← W H_k (six independent chains that fill the
        // gaps of this step's serial part)
        if t != 0.0 {
            apply_reflector_to_rows::<L>(tok, wrb, ld, s0, t, &vb[s0..ld]);
        }
        rank2_vector::<L>(tok, t, &vb[s0..ld], &pb[s0..ld], &mut ub[s0..ld]);
        // d_k, then v_k into column k (rows s0..o of it are no longer needed)
        ws.d[k] = a[k * ld + k];
        a[k * ld + s0..k * ld + ld].copy_from_slice(&vb[s0..ld]);
        let (v, u) = (&vb[s0..ld], &ub[s0..ld]);
        update_first_column::<L>(tok, &mut a[o * ld + s0..o * ld + ld], v, u, o - s0);
        let last = k + 2 == n - 1; // no next reflector (only T's last 2 × 2 remains)
        vnb[s0..o + 1].fill(0.0); // (it held v_{k−1})
        let (tn, beta) = if last {
            vnb.fill(0.0);
            (0.0, 0.0)
        } else {
            reflector(&a[o * ld + o + 1..o * ld + n], &mut vnb[o + 1..n])
        };
        let pn = &mut pb[s0..ld];
        let vn = &vnb[s0..ld];
        fused_trailing_update::<L>(tok, a, (n, ld, o), [v, u, vn], pn, &mut ptb[s0..ld]);
        if !last {
            for pi in pn.iter_mut() {
                *pi *= tn;
            }
            ws.tau[o] = tn;
            ws.e[o] = beta;
            std::mem::swap(&mut vb, &mut vnb);
        }
    }
    store_tridiagonal(a, (n, ld), &mut ws.d, &mut ws.e);
    for j in 0..n {
        for r in 0..6 {
            ws.w[6 * j + r] = wrb[r * ld + j];
        }
    }
}

/// Step 0's reflector of column 0 into `v` and `p = τ A₂₂ v` (full columns; row 0 of it
/// discarded). Returns `(τ, β)`.
#[inline(always)]
fn first_reflector<L: Chunk4>(
    tok: L::Token,
    a: &[f64],
    (n, ld): (usize, usize),
    v: &mut [f64],
    p: &mut [f64],
) -> (f64, f64) {
    let (t, beta) = reflector(&a[1..n], &mut v[1..n]);
    for j in 1..n {
        axpy4::<L>(tok, p, v[j], &a[j * ld..j * ld + ld]);
    }
    p[0] = 0.0;
    for pi in p.iter_mut() {
        *pi *= t;
    }
    (t, beta)
}

/// `W ← W H_k` on the six rows of `w` (row-major, length `ld` each), from column `s0`
/// on: `row −= τ (row·v) v`.
#[inline(always)]
fn apply_reflector_to_rows<L: Chunk4>(
    tok: L::Token,
    w: &mut [f64],
    ld: usize,
    s0: usize,
    t: f64,
    v: &[f64],
) {
    for row in w.chunks_exact_mut(ld) {
        let row = &mut row[s0..];
        let s = t * dot4::<L>(tok, row, v);
        axpy4::<L>(tok, row, -s, v);
    }
}

/// `u = p − (τ/2)(pᵀv) v`, so that `A₂₂ ← A₂₂ − v uᵀ − u vᵀ` (whole chunks).
#[inline(always)]
fn rank2_vector<L: Chunk4>(tok: L::Token, t: f64, v: &[f64], p: &[f64], u: &mut [f64]) {
    let c = L::splat(tok, -0.5 * t * dot4::<L>(tok, p, v));
    for ((ui, pi), vi) in u
        .chunks_exact_mut(4)
        .zip(p.chunks_exact(4))
        .zip(v.chunks_exact(4))
    {
        c.mul_add(L::load(tok, vi), L::load(tok, pi)).store(ui);
    }
}

/// The rank-2 update of column `o` (the first of `A₂₂`, rows from `s0`; `i0 = o − s0`
/// its own row in `v`, `u`): `x −= v u_o + u v_o`.
#[inline(always)]
fn update_first_column<L: Chunk4>(tok: L::Token, col: &mut [f64], v: &[f64], u: &[f64], i0: usize) {
    let (u0, v0) = (L::splat(tok, u[i0]), L::splat(tok, v[i0]));
    for ((x, vi), ui) in col
        .chunks_exact_mut(4)
        .zip(v.chunks_exact(4))
        .zip(u.chunks_exact(4))
    {
        let upd = L::load(tok, vi).mul(u0).add(L::load(tok, ui).mul(v0));
        L::load(tok, x).sub(upd).store(x);
    }
}

/// The remaining columns `o+1..n` of step k: rank-2 update fused with `pₙ = A₂₂' vₙ`
/// (`p` is consumed, `u` holds what is needed: `p`'s storage, here `pn`, takes `pₙ`,
/// unscaled), on the lower triangle (column j from its first chunk, see
/// [`tridiagonalize`]). Each stored entry serves the product twice: `pₙ[i] += x_ij vₙ_j`
/// over all the column's rows, and `pₙ[j] += x_ij vₙ_i` over the rows from its second
/// chunk on (below every row of the first), so that each pair (i, j) is counted once.
/// `vuw = [v, u, vₙ]`, `pn` and `pt` all start at row `s0 = o & !3`.
#[inline(always)]
fn fused_trailing_update<L: Chunk4>(
    tok: L::Token,
    a: &mut [f64],
    (n, ld, o): (usize, usize, usize),
    vuw: [&[f64]; 3],
    pn: &mut [f64],
    pt: &mut [f64],
) {
    let [v, u, vn] = vuw;
    let s0 = o & !3;
    pn.fill(0.0);
    // the columns' own terms Σ_i x_ij vₙ_i go to a separate array (pt), added at the
    // end of the step: a 4-wide load cannot be forwarded from a scalar store into the
    // same chunk (here the difference was within the measurement noise)
    pt.fill(0.0);
    let (vp, up, vnp, pnp) = (v.as_ptr(), u.as_ptr(), vn.as_ptr(), pn.as_mut_ptr());
    // columns two at a time when they start at the same chunk (one pass over v, u,
    // vₙ, pₙ for both; the same operations in the same order as one at a time)
    let mut j = o + 1;
    while j < n {
        let cj = (j & !3) - s0;
        let pair = j + 1 < n && (j + 1) & 3 != 0;
        let width = if pair { 2 } else { 1 };
        let cols = &mut a[j * ld..(j + width) * ld];
        let (c1, c2) = cols.split_at_mut(ld);
        let x1 = &mut c1[s0 + cj..];
        let len = x1.len();
        // v, u, vₙ, pₙ (length ld − s0) from cj on have the column's length
        assert!(cj + len == v.len() && len >= 4 && (!pair || c2.len() == ld));
        let coef = |j: usize| {
            (
                L::splat(tok, u[j - s0]),
                L::splat(tok, v[j - s0]),
                L::splat(tok, vn[j - s0]),
            )
        };
        // SAFETY: every pointer is valid for len f64 from offset cj (checked above;
        // the vectors have length ld − s0, the second column is ld long), and the
        // written buffers (the columns, pₙ) do not overlap the others.
        unsafe {
            if pair {
                let (a1, a2) = fused_columns2::<L>(
                    tok,
                    [x1.as_mut_ptr(), c2[s0 + cj..].as_mut_ptr()],
                    [vp.add(cj), up.add(cj), vnp.add(cj)],
                    pnp.add(cj),
                    len / 4,
                    [coef(j), coef(j + 1)],
                );
                pt[j - s0] = a1;
                pt[j + 1 - s0] = a2;
            } else {
                let (uj, vj, vnj) = coef(j);
                pt[j - s0] = fused_column::<L>(
                    tok,
                    x1.as_mut_ptr(),
                    vp.add(cj),
                    up.add(cj),
                    vnp.add(cj),
                    pnp.add(cj),
                    len / 4,
                    uj,
                    vj,
                    vnj,
                );
            }
        }
        j += width;
    }
    for (a, b) in pn.chunks_exact_mut(4).zip(pt.chunks_exact(4)) {
        L::load(tok, a).add(L::load(tok, b)).store(a);
    }
    // rows above A₂₂' (up to o) are not part of the product
    pn[..o + 1 - s0].fill(0.0);
}

/// `T`'s last 2 × 2 block into `d`, `e` (`e[n−1] = 0`).
#[inline(always)]
fn store_tridiagonal(a: &[f64], (n, ld): (usize, usize), d: &mut [f64], e: &mut [f64]) {
    if n >= 2 {
        d[n - 2] = a[(n - 2) * ld + n - 2];
        e[n - 2] = a[(n - 2) * ld + n - 1];
    }
    if n >= 1 {
        d[n - 1] = a[(n - 1) * ld + n - 1];
        e[n - 1] = 0.0;
    }
}

/// One column of the fused pass of [`tridiagonalize_impl`] over `nc` chunks:
/// `x ← x − (v u_j + u v_j)`, `p += x vₙ_j` on all of them, and returns `Σ x_i vₙ_i`
/// over the chunks after the first.
///
/// # Safety
/// `x`, `v`, `u`, `vn`, `p` valid for `4 nc` f64 (`nc ≥ 1`); `x` and `p` do not overlap
/// each other or the rest.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn fused_column<L: Chunk4>(
    tok: L::Token,
    x: *mut f64,
    v: *const f64,
    u: *const f64,
    vn: *const f64,
    p: *mut f64,
    nc: usize,
    uj: L,
    vj: L,
    vnj: L,
) -> f64 {
    // SAFETY (all blocks): offsets below 4 nc, the caller's contract.
    let x0 = unsafe { L::load_ptr(tok, x) }.sub(
        unsafe { L::load_ptr(tok, v) }
            .mul(uj)
            .add(unsafe { L::load_ptr(tok, u) }.mul(vj)),
    );
    unsafe { x0.store_ptr(x) };
    unsafe { x0.mul_add(vnj, L::load_ptr(tok, p)).store_ptr(p) };
    let mut acc = L::splat(tok, 0.0);
    for c in 1..nc {
        let o = 4 * c;
        unsafe {
            let xc = L::load_ptr(tok, x.add(o)).sub(
                L::load_ptr(tok, v.add(o))
                    .mul(uj)
                    .add(L::load_ptr(tok, u.add(o)).mul(vj)),
            );
            xc.store_ptr(x.add(o));
            xc.mul_add(vnj, L::load_ptr(tok, p.add(o)))
                .store_ptr(p.add(o));
            acc = xc.mul_add(L::load_ptr(tok, vn.add(o)), acc);
        }
    }
    acc.sum()
}

/// [`fused_column`] on two adjacent columns `x[0]`, `x[1]` with the same rows, sharing
/// the loads of `vuw = [v, u, vₙ]` and `p`; `p` receives column 1's term, then column
/// 2's, as two single passes would do. `c[i] = (u_j, v_j, vₙ_j)` of column i.
///
/// # Safety
/// As [`fused_column`], for both columns.
#[inline(always)]
unsafe fn fused_columns2<L: Chunk4>(
    tok: L::Token,
    x: [*mut f64; 2],
    vuw: [*const f64; 3],
    p: *mut f64,
    nc: usize,
    c: [(L, L, L); 2],
) -> (f64, f64) {
    let [v, u, vn] = vuw;
    let [(u1, v1, w1), (u2, v2, w2)] = c;
    // SAFETY (all blocks): offsets below 4 nc, the caller's contract.
    unsafe {
        let (vc, uc) = (L::load_ptr(tok, v), L::load_ptr(tok, u));
        let y1 = L::load_ptr(tok, x[0]).sub(vc.mul(u1).add(uc.mul(v1)));
        let y2 = L::load_ptr(tok, x[1]).sub(vc.mul(u2).add(uc.mul(v2)));
        y1.store_ptr(x[0]);
        y2.store_ptr(x[1]);
        y2.mul_add(w2, y1.mul_add(w1, L::load_ptr(tok, p)))
            .store_ptr(p);
    }
    let (mut acc1, mut acc2) = (L::splat(tok, 0.0), L::splat(tok, 0.0));
    for k in 1..nc {
        let o = 4 * k;
        unsafe {
            let (vc, uc, wc) = (
                L::load_ptr(tok, v.add(o)),
                L::load_ptr(tok, u.add(o)),
                L::load_ptr(tok, vn.add(o)),
            );
            let y1 = L::load_ptr(tok, x[0].add(o)).sub(vc.mul(u1).add(uc.mul(v1)));
            let y2 = L::load_ptr(tok, x[1].add(o)).sub(vc.mul(u2).add(uc.mul(v2)));
            y1.store_ptr(x[0].add(o));
            y2.store_ptr(x[1].add(o));
            y2.mul_add(w2, y1.mul_add(w1, L::load_ptr(tok, p.add(o))))
                .store_ptr(p.add(o));
            acc1 = y1.mul_add(wc, acc1);
            acc2 = y2.mul_add(wc, acc2);
        }
    }
    (acc1.sum(), acc2.sum())
}

/// Why the tridiagonal QL iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct NoConvergence;

/// The early stop shared by both QL variants: the shares of all n modes sum to 6
/// (`Σ_j ‖y_pj‖² = ‖I₆‖²_F` for the orthonormal eigenvectors), so every unconverged mode
/// has a share below `6 − Σ converged`; once that is below the sixth largest converged
/// share (by a 1e-9 margin for round-off), no unconverged mode can be among the six.
struct SixLargest {
    /// The six largest converged shares, descending.
    top6: [f64; 6],
    converged: f64,
}

impl SixLargest {
    fn new() -> Self {
        SixLargest {
            top6: [f64::NEG_INFINITY; 6],
            converged: 0.0,
        }
    }

    /// Records the share of the `count`-th converged mode; true once the six modes of
    /// largest share are decided.
    fn decided(&mut self, count: usize, share: f64) -> bool {
        self.converged += share;
        let top6 = &mut self.top6;
        if share > top6[5] {
            let mut i = 5;
            while i > 0 && top6[i - 1] < share {
                top6[i] = top6[i - 1];
                i -= 1;
            }
            top6[i] = share;
        }
        count >= 6 && top6[5] > 6.0 - self.converged + 1e-9
    }
}

/// Implicit QL with Wilkinson shifts on the symmetric tridiagonal `(d, e)` (`e[i]` joins
/// `i` and `i+1`), in the root-free form of Pal, Walker and Kahan (LAPACK `dsterf`),
/// with the rotations recovered for the six rows of `w` (6 × n): column j of `w`
/// becomes `W z_j` for the eigenvector `z_j` of the tridiagonal, `share[j] = ‖w_j‖²`.
/// Eigenvalues converge from the top, index `l` at a time; after `l` has converged,
/// `d[l]` and column `l` of `w` are never touched again. `e` is overwritten (with the
/// squares of the scaled off-diagonals).
///
/// Why root-free: the rotation form ([`tridiagonal_ql_rotations`], EISPACK `tql2`) has a
/// square root and a division on the serial chain from one rotation to the next
/// (≈ 55 cycles); here the chain is `N = P(α − σ) − e²γ`, `γ' = N / R`,
/// `P' = N² / (R P)` with `R = P + e²` (one division deep, ≈ 22 cycles), which is
/// `dsterf`'s `γ' = C(α − σ) − Sγ`, `P' = γ'²/C` with `C = P/R`, `S = e²/R` multiplied
/// out. The rotation of each step has `c² = C`, `s² = S` (the same rotations as
/// `tql2`'s, in exact arithmetic); their square roots are off the chain. Signs: with
/// every `e_i ≥ 0` (made so at the start by the similarity `S T S`, `S = diag(±1)`,
/// which changes the sign of columns of `w`), `s_i ≥ 0` except at the sweep's last
/// step, where it takes the sign of `e_l` (the only off-diagonal a sweep can leave
/// negative, tracked), and `sign c_i = sign γ_i · sign c_{i+1}` (`c = 1` before the
/// first step); the new `e_l` has sign `sign γ · sign c_l · sign e_l`. `(d, e)` are
/// scaled by a power of two (exact) so that `max |d|, |e| < 1`, which keeps the
/// products (up to the sixth power of an eigenvalue) in range.
///
/// With `early_stop`, stops as soon as the six largest converged shares are decided
/// ([`SixLargest`]). Returns the number of converged leading indices (n without early
/// stop), or `NoConvergence` after 60 sweeps on one index or on a zero or non-finite
/// intermediate (`γ = 0` makes the sign of the rotations undefined): the caller then
/// runs [`tridiagonal_ql_rotations`] on the original `(d, e, w)`.
fn tridiagonal_ql(
    d: &mut [f64],
    e: &mut [f64],
    w: &mut [f64],
    share: &mut [f64],
    early_stop: bool,
) -> Result<usize, NoConvergence> {
    let n = d.len();
    if n == 0 {
        return Ok(0);
    }
    let amax = d
        .iter()
        .chain(&e[..n - 1])
        .fold(0.0f64, |a, x| a.max(x.abs()));
    if !amax.is_finite() {
        return Err(NoConvergence);
    }
    // 2^-k with 2^(k-1) ≤ amax < 2^k (no scaling for zero or subnormal amax)
    let k = ((amax.to_bits() >> 52) & 0x7ff) as i64 - 1022;
    let scale = if amax > 0.0 && (-1020..=1020).contains(&k) {
        f64::from_bits(((1023 - k) as u64) << 52)
    } else {
        1.0
    };
    let mut negative = false;
    for k in 0..n - 1 {
        negative ^= e[k] < 0.0;
        if negative {
            for x in &mut w[6 * (k + 1)..6 * (k + 1) + 6] {
                *x = -*x;
            }
        }
    }
    for x in d.iter_mut() {
        *x *= scale;
    }
    for x in e.iter_mut() {
        let y = *x * scale;
        *x = y * y;
    }
    e[n - 1] = 0.0;
    let mut six = SixLargest::new();
    let mut done = n;
    for l in 0..n {
        let mut iter = 0;
        let mut el_sign = 1.0f64;
        loop {
            let m = split_below(d, e, l, true);
            if m == l {
                break;
            }
            iter += 1;
            if iter > 60 {
                return Err(NoConvergence);
            }
            // Wilkinson shift from the leading 2 × 2 (independent of the sign of e_l)
            let rte = e[l].sqrt();
            let g = (d[l + 1] - d[l]) / (2.0 * rte);
            let r = (g * g + 1.0).sqrt();
            let sigma = d[l] - rte / (g + r.copysign(g));
            let mut gamma = d[m] - sigma;
            let mut p = gamma * gamma;
            let mut s2 = 0.0f64;
            let mut c_sign = 1.0f64;
            for i in (l..m).rev() {
                let bb = e[i];
                let r = p + bb;
                // e_{i+1}² = S_{i+1} R_i (writes e_m² = 0 on the first step, as tql2)
                e[i + 1] = s2 * r;
                let alpha = d[i];
                let num = p * (alpha - sigma) - bb * gamma;
                let gamma_next = num / r;
                let p_next = num * num / (r * p);
                d[i + 1] = gamma + (alpha - gamma_next);
                // the rotation (off the chain)
                let ir = 1.0 / r;
                s2 = bb * ir;
                c_sign = if gamma < 0.0 { -c_sign } else { c_sign };
                let c = (p * ir).sqrt() * c_sign;
                let s = if i == l {
                    s2.sqrt() * el_sign
                } else {
                    s2.sqrt()
                };
                rotate_rows(w, i, c, s);
                p = p_next;
                gamma = gamma_next;
            }
            if !(p.is_finite() && gamma.is_finite()) {
                return Err(NoConvergence);
            }
            e[l] = s2 * p;
            d[l] = sigma + gamma;
            el_sign *= if gamma < 0.0 { -c_sign } else { c_sign };
        }
        let sl: f64 = w[6 * l..6 * l + 6].iter().map(|x| x * x).sum();
        share[l] = sl;
        if early_stop && six.decided(l + 1, sl) {
            done = l + 1;
            break;
        }
    }
    let unscale = 1.0 / scale;
    for x in &mut d[..done] {
        *x *= unscale;
    }
    Ok(done)
}

/// The first `m ≥ l` where the tridiagonal splits: `|e_m| ≤ ε (|d_m| + |d_{m+1}|)`
/// (`e` holding the off-diagonals, or with `squared` their squares), `n − 1` if nowhere.
#[inline(always)]
fn split_below(d: &[f64], e: &[f64], l: usize, squared: bool) -> usize {
    let mut m = l;
    while m + 1 < d.len() {
        let t = f64::EPSILON * (d[m].abs() + d[m + 1].abs());
        if (squared && e[m] <= t * t) || (!squared && e[m].abs() <= t) {
            break;
        }
        m += 1;
    }
    m
}

/// Applies the QL step's rotation of indices `i`, `i + 1` to the six rows of `w`
/// (6 × n, column-major): `(z_i, z_{i+1}) ← (c z_i − s z_{i+1}, s z_i + c z_{i+1})`.
#[inline(always)]
fn rotate_rows(w: &mut [f64], i: usize, c: f64, s: f64) {
    let (lo, hi) = w.split_at_mut(6 * (i + 1));
    let (zi, zi1) = (&mut lo[6 * i..], &mut hi[..6]);
    for k in 0..6 {
        let f = zi1[k];
        zi1[k] = s * zi[k] + c * f;
        zi[k] = c * zi[k] - s * f;
    }
}

/// [`tridiagonal_ql`] on `t = (d, e, w)`, and if it refuses (a zero `γ`),
/// [`tridiagonal_ql_rotations`] on the same input, kept in `copy` (same lengths).
pub(super) fn tridiagonal_ql_or_rotations(
    t: (&mut [f64], &mut [f64], &mut [f64]),
    share: &mut [f64],
    copy: &mut (Vec<f64>, Vec<f64>, Vec<f64>),
    early_stop: bool,
) -> Result<usize, NoConvergence> {
    let (d, e, w) = t;
    copy.0.copy_from_slice(d);
    copy.1.copy_from_slice(e);
    copy.2.copy_from_slice(w);
    tridiagonal_ql(d, e, w, share, early_stop).or_else(|NoConvergence| {
        d.copy_from_slice(&copy.0);
        e.copy_from_slice(&copy.1);
        w.copy_from_slice(&copy.2);
        tridiagonal_ql_rotations(d, e, w, share, early_stop)
    })
}

/// The rotation form of [`tridiagonal_ql`] (EISPACK `tql2`, implicit QL with Wilkinson
/// shifts, `c` and `s` from a square root per rotation): the same iteration, the
/// fallback when the root-free form meets a zero `γ`, and its reference in the tests.
fn tridiagonal_ql_rotations(
    d: &mut [f64],
    e: &mut [f64],
    w: &mut [f64],
    share: &mut [f64],
    early_stop: bool,
) -> Result<usize, NoConvergence> {
    let n = d.len();
    let mut six = SixLargest::new();
    for l in 0..n {
        let mut iter = 0;
        loop {
            let m = split_below(d, e, l, false);
            if m == l {
                break;
            }
            iter += 1;
            if iter > 60 {
                return Err(NoConvergence);
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = (g * g + 1.0).sqrt();
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0f64, 1.0f64, 0.0f64);
            let mut i = m;
            let mut underflow = false;
            while i > l {
                i -= 1;
                let f = s * e[i];
                let b = c * e[i];
                r = (f * f + g * g).sqrt();
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                // c (2b) = (2c) b exactly, one multiplication less on the serial chain
                r = (d[i] - g) * s + c * (2.0 * b);
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                rotate_rows(w, i, c, s);
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
        let sl: f64 = w[6 * l..6 * l + 6].iter().map(|x| x * x).sum();
        share[l] = sl;
        if early_stop && six.decided(l + 1, sl) {
            return Ok(l + 1);
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A workspace holding the symmetric `a` for [`tridiagonalize`].
    fn workspace_with(a: &DMatrix<f64>) -> TridiagWorkspace {
        let n = a.nrows();
        let mut ws = TridiagWorkspace::new(n);
        let ld = ws.ld;
        let block = aligned_block(&mut ws.a, ld);
        for j in 0..n {
            block[j * ld..j * ld + n].copy_from_slice(a.column(j).as_slice());
        }
        ws
    }

    /// The AVX2 + FMA and the portable tridiagonalisation give the same bits (the same
    /// operations in the same order, FMA rounded once in both), on a size that is not a
    /// multiple of 4 and on the model's.
    #[test]
    fn tridiagonalize_portable_equals_dispatched() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [23, 38] {
            let g = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let a = &g + g.transpose();
            let mut ws = workspace_with(&a);
            // (not a clone: a clone's buffer can start at another offset from its
            // 64-byte boundary, and the matrix must be written through aligned_block)
            let mut portable = workspace_with(&a);
            tridiagonalize(&mut ws);
            tridiagonalize_impl::<[f64; 4]>((), &mut portable);
            assert_eq!(ws.d, portable.d);
            assert_eq!(ws.e, portable.e);
            assert_eq!(ws.w, portable.w);
        }
    }

    type Ql =
        fn(&mut [f64], &mut [f64], &mut [f64], &mut [f64], bool) -> Result<usize, NoConvergence>;

    /// Both tridiagonal QL forms against faer on random symmetric matrices (one scaled
    /// by 1e±100, where the root-free form's products, up to λ⁶, need its power-of-two
    /// scaling; the Householder step squares entries, so not beyond), and
    /// the six leading eigenvector rows: ‖row-block‖² per eigenvalue and their sum (= 6).
    #[test]
    fn tridiagonal_ql_matches_faer() {
        let forms: [(&str, Ql); 2] = [
            ("root-free", tridiagonal_ql),
            ("rotations", tridiagonal_ql_rotations),
        ];
        for (seed, scale) in [(5, 1.0), (6, 1e100), (8, 1e-100)] {
            for (name, ql) in forms {
                ql_against_faer(seed, scale, ql, name);
            }
        }
    }

    fn ql_against_faer(seed: u64, scale: f64, ql: Ql, name: &str) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = 23;
        let g = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let a = (&g + g.transpose()) * scale;
        let mut ws = workspace_with(&a);
        tridiagonalize(&mut ws);
        assert_eq!(
            ql(&mut ws.d, &mut ws.e, &mut ws.w, &mut ws.share, false),
            Ok(n),
            "{name} at scale {scale:e}"
        );
        let fa = faer::MatRef::from_column_major_slice(a.as_slice(), n, n);
        let evd = fa.self_adjoint_eigen(faer::Side::Lower).unwrap();
        let (s, u) = (evd.S().column_vector(), evd.U());
        let mut total = 0.0;
        for j in 0..n {
            let share = ws.share[j];
            total += share;
            // the same eigenvalue in faer's ascending list (distinct here)
            let i = (0..n)
                .min_by(|&x, &y| (s[x] - ws.d[j]).abs().total_cmp(&(s[y] - ws.d[j]).abs()))
                .unwrap();
            assert!(
                (s[i] - ws.d[j]).abs() < 1e-13 * 8.0 * scale,
                "{name}: {} vs {}",
                s[i],
                ws.d[j]
            );
            let reference: f64 = (0..6).map(|r| u[(r, i)].powi(2)).sum();
            assert!(
                (share - reference).abs() < 1e-12,
                "{name}: {share} vs {reference}"
            );
        }
        assert!((total - 6.0).abs() < 1e-12, "{name}");
    }

    /// The root-free QL against the rotation form on random tridiagonals of every sign
    /// pattern (the signs of the rotations are recovered, not computed), with a leading
    /// 6-row block of a random orthogonal matrix. Without the early stop: the same
    /// eigenvalues (to 1e-13 of the largest) with the same shares (1e-12 plus the
    /// eigenvector perturbation bound 100 ε ‖T‖ / gap), matched by value (rounding can
    /// change the order in which they converge); with it: the same six modes of largest
    /// share.
    #[test]
    fn root_free_ql_equals_rotation_form() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let forms: [Ql; 2] = [tridiagonal_ql, tridiagonal_ql_rotations];
        for trial in 0..300 {
            let n = rng.random_range(2..40usize);
            let mut d: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut e: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            if trial % 3 == 0 {
                // a wide spread, as in the stiff frames
                for (i, x) in d.iter_mut().enumerate() {
                    *x = x.abs() * 10f64.powi(i as i32 % 9);
                }
            }
            if trial % 5 == 0 {
                e[n / 2] = 0.0; // a split
            }
            e[n - 1] = 0.0;
            let q = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0))
                .qr()
                .q();
            let w0: Vec<f64> = (0..n)
                .flat_map(|j| (0..6).map(move |r| (r, j)))
                .map(|(r, j)| if r < n { q[(r, j)] } else { 0.0 })
                .collect();
            let dmax = d.iter().chain(&e).fold(0.0f64, |a, x| a.max(x.abs()));
            let run = |ql: Ql, early: bool| {
                let (mut d, mut e, mut w, mut s) = (d.clone(), e.clone(), w0.clone(), vec![0.0; n]);
                let nc = ql(&mut d, &mut e, &mut w, &mut s, early).unwrap();
                let mut modes: Vec<(f64, f64)> = d.into_iter().zip(s).take(nc).collect();
                modes.sort_by(|a, b| a.0.total_cmp(&b.0));
                modes
            };
            let [all1, all2] = forms.map(|ql| run(ql, false));
            for (j, ((l1, s1), (l2, s2))) in all1.iter().zip(&all2).enumerate() {
                // eigenvector perturbation ≈ ε ‖T‖ / gap (both forms carry it)
                let gap = (0..n)
                    .filter(|&i| i != j)
                    .map(|i| (all2[i].0 - l2).abs())
                    .fold(f64::INFINITY, f64::min);
                let share_tol = 1e-12 + 100.0 * f64::EPSILON * dmax / gap;
                assert!(
                    (l1 - l2).abs() < 1e-13 * dmax,
                    "trial {trial}: {l1} vs {l2}"
                );
                assert!((s1 - s2).abs() < share_tol, "trial {trial}: {s1} vs {s2}");
            }
            if n >= 6 {
                let six = |modes: Vec<(f64, f64)>| {
                    let mut m = modes;
                    m.sort_by(|a, b| b.1.total_cmp(&a.1));
                    let mut l: Vec<f64> = m[..6].iter().map(|x| x.0).collect();
                    l.sort_by(f64::total_cmp);
                    l
                };
                let [six1, six2] = forms.map(|ql| six(run(ql, true)));
                let reference = six(all2);
                for got in [six1, six2] {
                    for (a, b) in got.iter().zip(&reference) {
                        assert!((a - b).abs() < 1e-13 * dmax, "trial {trial}: {a} vs {b}");
                    }
                }
            }
        }
    }

    /// A zero `γ` (here `d₂` equal to the first shift, −1) is refused by the root-free
    /// form, and the fallback's rotation form solves it: the eigenvalues of
    /// `[[0, 1, 0], [1, 0, 1], [0, 1, −1]]` (the characteristic polynomial
    /// `−λ³ − λ² + 2λ + 1`, checked by its residual) and their shares (the six rows are
    /// the identity's three, so the shares are 1 each).
    #[test]
    fn zero_gamma_falls_back_to_the_rotation_form() {
        let t = || (vec![0.0, 0.0, -1.0], vec![1.0, 1.0, 0.0]);
        let w0: Vec<f64> = (0..3)
            .flat_map(|j| (0..6).map(move |r| if r == j { 1.0 } else { 0.0 }))
            .collect();
        let (mut d, mut e) = t();
        let (mut w, mut share) = (w0.clone(), vec![0.0; 3]);
        assert_eq!(
            tridiagonal_ql(&mut d, &mut e, &mut w, &mut share, false),
            Err(NoConvergence)
        );
        let (mut d, mut e) = t();
        let mut w = w0.clone();
        let mut copy = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 18]);
        let nc =
            tridiagonal_ql_or_rotations((&mut d, &mut e, &mut w), &mut share, &mut copy, false);
        assert_eq!(nc, Ok(3));
        let mut sum = 0.0;
        for (l, s) in d.iter().zip(&share) {
            let residual = -l * l * l - l * l + 2.0 * l + 1.0;
            assert!(residual.abs() < 1e-14, "λ = {l}: {residual:e}");
            assert!((s - 1.0).abs() < 1e-14, "{s}");
            sum += l;
        }
        assert!((sum - (-1.0)).abs() < 1e-14, "trace {sum}"); // three distinct roots
    }

    /// A non-finite tridiagonal is refused (the caller then falls back or reports NaN).
    #[test]
    fn root_free_ql_refuses_non_finite_input() {
        let mut d = vec![1.0, f64::NAN, 2.0];
        let mut e = vec![0.5, 0.5, 0.0];
        let mut w = vec![1.0; 18];
        let mut share = vec![0.0; 3];
        assert_eq!(
            tridiagonal_ql(&mut d, &mut e, &mut w, &mut share, false),
            Err(NoConvergence)
        );
    }
}
