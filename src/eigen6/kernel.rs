//! The one generic implementation of the 6×6 Jacobi kernel, written over a number type
//! [`Real`] that is either a plain `f64` (the scalar path) or a SIMD-friendly lane
//! vector `[f64; LANES]` (the batched path, see [`super::lanes`]). Both paths
//! therefore run the same operations in the same order; a lane vector only differs in
//! that a branch (series or exact rotation, convergence) is taken when **all** lanes
//! agree, and in the optional fused multiply-add of the `*Fma` number types.
//!
//! Storage: the symmetric iterate `A` is kept as its packed upper triangle `[T; 21]`
//! ([`super::lanes::packed_index`]); `vt[j]` is the `j`-th eigenvector (a row). The
//! plane indices are const generics, so every loop over them unrolls to straight-line
//! code with constant offsets (no bounds checks, no address arithmetic).

// Index loops mirror the subscripts of the equations and give LLVM fixed trip
// counts to unroll and vectorize; iterator rewrites would obscure both.
#![allow(clippy::needless_range_loop)]

use super::lanes::packed_index as ix;
use super::{MAX_SWEEPS, ROUNDS, SMALL_ANGLE, SORT6};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number type of the kernel: `f64` or a lane vector. All operations are lane-wise.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Lane-wise boolean.
    type Mask: Copy;
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `a·b + c` (fused in the `*Fma` types, two roundings otherwise).
    fn mul_add(a: Self, b: Self, c: Self) -> Self;
    /// `c − a·b`.
    fn neg_mul_add(a: Self, b: Self, c: Self) -> Self;
    fn lt(a: Self, b: Self) -> Self::Mask;
    fn le(a: Self, b: Self) -> Self::Mask;
    fn gt(a: Self, b: Self) -> Self::Mask;
    /// `m ? x : y`, lane-wise.
    fn select(m: Self::Mask, x: Self, y: Self) -> Self;
    /// Whether the mask holds in every lane.
    fn all(m: Self::Mask) -> bool;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        a * b + c
    }
    #[inline(always)]
    fn neg_mul_add(a: Self, b: Self, c: Self) -> Self {
        c - a * b
    }
    #[inline(always)]
    fn lt(a: Self, b: Self) -> bool {
        a < b
    }
    #[inline(always)]
    fn le(a: Self, b: Self) -> bool {
        a <= b
    }
    #[inline(always)]
    fn gt(a: Self, b: Self) -> bool {
        a > b
    }
    #[inline(always)]
    fn select(m: bool, x: Self, y: Self) -> Self {
        if m {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
}

/// Jacobi rotation `(c, s, t)` that annihilates `a_pq` of the 2×2 block
/// `[[a_pp, a_pq], [a_pq, a_qq]]`, with two square roots and one division: with
/// `d = a_qq − a_pp`, `h = √(d² + 4a_pq²)`, `g = |d| + h` one has `1 + t² = 2h/g`, so
/// `r = 1/√(2hg)` gives `c = g r`, `s = 2 sgn(d) a_pq r` and
/// `t = s/c = 4 sgn(d) a_pq h r²` (`t = tan φ`, `tan 2φ = 2a_pq/d`, `|φ| ≤ π/4`).
/// `d = 0` gives the 45° rotation, `d = a_pq = 0` the identity.
#[inline(always)]
pub(crate) fn jacobi_angle<T: Real>(app: T, aqq: T, apq: T) -> (T, T, T) {
    let zero = T::splat(0.0);
    let one = T::splat(1.0);
    let d = aqq - app;
    let sapq = T::select(T::lt(d, zero), -apq, apq);
    let h = T::mul_add(d, d, T::splat(4.0) * apq * apq).sqrt();
    let g = d.abs() + h;
    let q = T::splat(2.0) * h * g;
    // q = 0 only if d = 0 and a_pq = 0: then s = t = 0 and c must be 1.
    let pos = T::gt(q, zero);
    let r = one / T::select(pos, q, one).sqrt();
    let c = T::select(pos, g * r, one);
    let s = T::splat(2.0) * sapq * r;
    let t = T::splat(4.0) * sapq * h * (r * r);
    (c, s, t)
}

/// Whether `|x| < SMALL_ANGLE` for `x = a_pq/(a_qq − a_pp)` in every lane.
#[inline(always)]
pub(crate) fn is_small_angle<T: Real>(app: T, aqq: T, apq: T) -> bool {
    T::all(T::lt(apq.abs(), T::splat(SMALL_ANGLE) * (aqq - app).abs()))
}

/// The rotation of [`jacobi_angle`] for `|x| < SMALL_ANGLE`, `x = a_pq/(a_qq − a_pp)`,
/// from the series `t = x − x³ + 2x⁵ − 5x⁷ …` and `c = 1 − t²/2 + 3t⁴/8 − 5t⁶/16 …`
/// (truncation below 1e-18 relative): one division, no square root.
/// The late sweeps (quadratic convergence) almost always take it.
#[inline(always)]
pub(crate) fn jacobi_angle_series<T: Real>(app: T, aqq: T, apq: T) -> (T, T, T) {
    let one = T::splat(1.0);
    let x = apq / (aqq - app);
    let x2 = x * x;
    let t = x * T::neg_mul_add(x2, T::neg_mul_add(T::splat(2.0), x2, one), one);
    let u = t * t;
    let c = T::neg_mul_add(u, T::neg_mul_add(T::splat(0.375), u, T::splat(0.5)), one);
    (c, t * c, t)
}

/// Working state: packed upper triangle of `A` and eigenvector rows.
pub(crate) struct Jacobi<T> {
    pub a: [T; 21],
    pub vt: [[T; 6]; 6],
}

impl<T: Real> Jacobi<T> {
    #[inline(always)]
    pub fn new(a: [T; 21]) -> Self {
        let zero = T::splat(0.0);
        let mut vt = [[zero; 6]; 6];
        for (i, row) in vt.iter_mut().enumerate() {
            row[i] = T::splat(1.0);
        }
        Self { a, vt }
    }

    /// `off(A)² ≤ ε² ‖diag A‖²` in every lane.
    #[inline(always)]
    fn converged(&self) -> bool {
        let mut off = T::splat(0.0);
        let mut diag = T::splat(0.0);
        for p in 0..6 {
            diag = T::mul_add(self.a[ix(p, p)], self.a[ix(p, p)], diag);
            for q in (p + 1)..6 {
                off = T::mul_add(self.a[ix(p, q)], self.a[ix(p, q)], off);
            }
        }
        let tol2 = T::splat(f64::EPSILON * f64::EPSILON);
        T::all(T::le(off, tol2 * diag))
    }

    #[inline(always)]
    fn angle<const P: usize, const Q: usize>(&self) -> (T, T, T) {
        let (app, aqq, apq) = (self.a[ix(P, P)], self.a[ix(Q, Q)], self.a[ix(P, Q)]);
        if is_small_angle(app, aqq, apq) {
            jacobi_angle_series(app, aqq, apq)
        } else {
            jacobi_angle(app, aqq, apq)
        }
    }

    /// `A ← Jᵀ A J`, `V ← V J` for the rotation `(c, s, t)` in plane `(P, Q)`:
    /// `a_pp −= t a_pq`, `a_qq += t a_pq`, `a_pq = 0`,
    /// `a_kp ← c a_kp − s a_kq`, `a_kq ← s a_kp + c a_kq` (k ≠ p, q), likewise `V`.
    #[inline(always)]
    fn rotate<const P: usize, const Q: usize, const VECTORS: bool>(
        &mut self,
        (c, s, t): (T, T, T),
    ) {
        let apq = self.a[ix(P, Q)];
        self.a[ix(P, P)] = T::neg_mul_add(t, apq, self.a[ix(P, P)]);
        self.a[ix(Q, Q)] = T::mul_add(t, apq, self.a[ix(Q, Q)]);
        self.a[ix(P, Q)] = T::splat(0.0);
        for k in 0..6 {
            if k == P || k == Q {
                continue;
            }
            let akp = self.a[ix(k, P)];
            let akq = self.a[ix(k, Q)];
            self.a[ix(k, P)] = T::neg_mul_add(s, akq, c * akp);
            self.a[ix(k, Q)] = T::mul_add(s, akp, c * akq);
        }
        if VECTORS {
            let vp = self.vt[P];
            let vq = self.vt[Q];
            for i in 0..6 {
                self.vt[P][i] = T::neg_mul_add(s, vq[i], c * vp[i]);
                self.vt[Q][i] = T::mul_add(s, vp[i], c * vq[i]);
            }
        }
    }

    /// One round of three disjoint planes: the three angles depend on disjoint entries,
    /// so they are computed first (independent work), then applied.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn round<
        const P0: usize,
        const Q0: usize,
        const P1: usize,
        const Q1: usize,
        const P2: usize,
        const Q2: usize,
        const VECTORS: bool,
    >(
        &mut self,
    ) {
        let r0 = self.angle::<P0, Q0>();
        let r1 = self.angle::<P1, Q1>();
        let r2 = self.angle::<P2, Q2>();
        self.rotate::<P0, Q0, VECTORS>(r0);
        self.rotate::<P1, Q1, VECTORS>(r1);
        self.rotate::<P2, Q2, VECTORS>(r2);
    }

    #[inline(always)]
    fn sweep<const VECTORS: bool>(&mut self) {
        macro_rules! round {
            ($r:literal) => {
                self.round::<
                                                    { ROUNDS[$r][0].0 },
                                                    { ROUNDS[$r][0].1 },
                                                    { ROUNDS[$r][1].0 },
                                                    { ROUNDS[$r][1].1 },
                                                    { ROUNDS[$r][2].0 },
                                                    { ROUNDS[$r][2].1 },
                                                    VECTORS,
                                                >()
            };
        }
        round!(0);
        round!(1);
        round!(2);
        round!(3);
        round!(4);
    }

    /// Sweep until converged (every lane) or [`MAX_SWEEPS`]; returns the sweeps done.
    #[inline(always)]
    pub fn run<const VECTORS: bool>(&mut self) -> usize {
        for sweep in 0..MAX_SWEEPS {
            if self.converged() {
                return sweep;
            }
            self.sweep::<VECTORS>();
        }
        MAX_SWEEPS
    }

    /// Eigenvalues ascending and the matching eigenvector rows ([`SORT6`] network).
    #[inline(always)]
    pub fn sorted<const VECTORS: bool>(&self) -> ([T; 6], [[T; 6]; 6]) {
        let mut w = [T::splat(0.0); 6];
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = self.a[ix(i, i)];
        }
        let mut vt = self.vt;
        for &(i, j) in &SORT6 {
            let m = T::lt(w[j], w[i]);
            let (wi, wj) = (w[i], w[j]);
            w[i] = T::select(m, wj, wi);
            w[j] = T::select(m, wi, wj);
            if VECTORS {
                for comp in 0..6 {
                    let (x, y) = (vt[i][comp], vt[j][comp]);
                    vt[i][comp] = T::select(m, y, x);
                    vt[j][comp] = T::select(m, x, y);
                }
            }
        }
        (w, vt)
    }
}

/// Standard form `A = L⁻¹ K L⁻ᵀ`, packed. `li` is `L⁻¹` row-major (lower triangular,
/// the upper part is never read), `k` the packed upper triangle of `K`.
#[inline(always)]
pub(crate) fn reduce<T: Real>(li: &[[T; 6]; 6], k: &[T; 21]) -> [T; 21] {
    // W = L⁻¹ K: W[i][j] = Σ_{c ≤ i} L⁻¹[i][c] K[c][j].
    let mut w = [[T::splat(0.0); 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let mut s = li[i][0] * k[ix(0, j)];
            for c in 1..=i {
                s = T::mul_add(li[i][c], k[ix(c, j)], s);
            }
            w[i][j] = s;
        }
    }
    // A = W L⁻ᵀ: A[i][j] = Σ_{c ≤ j} W[i][c] L⁻¹[j][c], i ≤ j.
    let mut a = [T::splat(0.0); 21];
    for i in 0..6 {
        for j in i..6 {
            let mut s = w[i][0] * li[j][0];
            for c in 1..=j {
                s = T::mul_add(w[i][c], li[j][c], s);
            }
            a[ix(i, j)] = s;
        }
    }
    a
}

/// Back-transform `φ_j = L⁻ᵀ y_j`: `φ[i] = Σ_{c ≥ i} L⁻¹[c][i] y[c]`; rows in, rows out.
#[inline(always)]
pub(crate) fn back_transform<T: Real>(li: &[[T; 6]; 6], y: &[[T; 6]; 6]) -> [[T; 6]; 6] {
    let mut phi = [[T::splat(0.0); 6]; 6];
    for j in 0..6 {
        for i in 0..6 {
            let mut s = li[5][i] * y[j][5];
            for c in (i..5).rev() {
                s = T::mul_add(li[c][i], y[j][c], s);
            }
            phi[j][i] = s;
        }
    }
    phi
}

/// Full generalized solve on one number type: `(eigenvalues, mode rows)`.
#[inline(always)]
pub(crate) fn solve<T: Real, const VECTORS: bool>(
    li: &[[T; 6]; 6],
    k: &[T; 21],
) -> ([T; 6], [[T; 6]; 6]) {
    let mut j = Jacobi::new(reduce(li, k));
    j.run::<VECTORS>();
    let (w, y) = j.sorted::<VECTORS>();
    if VECTORS {
        (w, back_transform(li, &y))
    } else {
        (w, y)
    }
}
