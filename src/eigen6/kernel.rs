//! The one generic implementation of the 6×6 Jacobi kernel, written over a number type
//! [`Real`] (of [`crate::simd`]) that is either a plain `f64` (the scalar path) or a
//! lane vector of [`super::lanes::LANES`] doubles (the batched path, see
//! [`super::lanes`]); every generic function takes the number type's token
//! ([`Real::Token`]: `()` for `f64`, the CPU-feature proof for registers). Both paths
//! therefore run the same operations in the same order; a lane vector only differs in
//! that a branch (series or exact rotation, convergence) is taken when **all** lanes
//! agree, and in the fused multiply-add of the FMA builds ([`Fused`], `simd::F64x8`).
//!
//! Storage: the symmetric iterate `A` is kept as its packed upper triangle `[T; 21]`
//! ([`packed_index`], defined here so that the kernel uses no sibling module:
//! `lanes` and `basis` use `kernel`, never the reverse); `vt[j]` is the `j`-th eigenvector (a row). The
//! plane indices are const generics, so every loop over them unrolls to straight-line
//! code with constant offsets (no bounds checks, no address arithmetic).

// Index loops mirror the subscripts of the equations and give LLVM fixed trip
// counts to unroll and vectorize; iterator rewrites would obscure both.
#![allow(clippy::needless_range_loop)]
// `unroll6!` turns index loops into constants: conditions such as `C >= 1 && C <= I`
// are then constant by design (folded away), not mistakes.
#![allow(clippy::absurd_extreme_comparisons)]

use self::packed_index as ix;
use super::{MAX_SWEEPS, ROUNDS, SMALL_ANGLE, SORT6};
use crate::simd::{Avx2Fma, Fused, Real};

/// Index of entry `(i, j)` of a symmetric 6×6 matrix in the packed upper triangle
/// stored row by row: `(0,0) (0,1) … (0,5) (1,1) … (5,5)`. Symmetric in `i, j`.
pub const fn packed_index(i: usize, j: usize) -> usize {
    let (r, c) = if i <= j { (i, j) } else { (j, i) };
    r * 6 - r * (r.saturating_sub(1)) / 2 + (c - r)
}

/// `for $i in 0..6 { $body }` written out six times with `$i` a constant, so the
/// code is straight-line before LLVM's loop passes run. Without it, the AVX-512 build
/// vectorized these short loops *across* the index (6 of 8 lanes masked, with
/// gathers), twice as slow as the AVX2 build.
macro_rules! unroll6 {
    ($i:ident => $body:block) => {{
        {
            const $i: usize = 0;
            $body
        }
        {
            const $i: usize = 1;
            $body
        }
        {
            const $i: usize = 2;
            $body
        }
        {
            const $i: usize = 3;
            $body
        }
        {
            const $i: usize = 4;
            $body
        }
        {
            const $i: usize = 5;
            $body
        }
    }};
}

/// Jacobi rotation `(c, s, t)` that annihilates `a_pq` of the 2×2 block
/// `[[a_pp, a_pq], [a_pq, a_qq]]`, with two square roots and one division: with
/// `d = a_qq − a_pp`, `h = √(d² + 4a_pq²)`, `g = |d| + h` one has `1 + t² = 2h/g`, so
/// `r = 1/√(2hg)` gives `c = g r`, `s = 2 sgn(d) a_pq r` and
/// `t = s/c = 4 sgn(d) a_pq h r²` (`t = tan φ`, `tan 2φ = 2a_pq/d`, `|φ| ≤ π/4`).
/// `d = 0` gives the 45° rotation, `d = a_pq = 0` the identity.
#[inline(always)]
pub(crate) fn jacobi_angle<T: Real>(tok: T::Token, app: T, aqq: T, apq: T) -> (T, T, T) {
    let zero = T::splat(tok, 0.0);
    let one = T::splat(tok, 1.0);
    let d = aqq - app;
    let sapq = T::if_lt(d, zero, -apq, apq);
    let h = T::mul_add(d, d, T::splat(tok, 4.0) * apq * apq).sqrt();
    let g = d.abs() + h;
    let q = T::splat(tok, 2.0) * h * g;
    // q = 0 only if d = 0 and a_pq = 0: then s = t = 0 and c must be 1.
    let r = one / T::if_gt(q, zero, q, one).sqrt();
    let c = T::if_gt(q, zero, g * r, one);
    let s = T::splat(tok, 2.0) * sapq * r;
    let t = T::splat(tok, 4.0) * sapq * h * (r * r);
    (c, s, t)
}

/// Whether `|x| < SMALL_ANGLE` for `x = a_pq/(a_qq − a_pp)` in every lane.
#[inline(always)]
pub(crate) fn is_small_angle<T: Real>(tok: T::Token, app: T, aqq: T, apq: T) -> bool {
    T::all_lt(apq.abs(), T::splat(tok, SMALL_ANGLE) * (aqq - app).abs())
}

/// The rotation of [`jacobi_angle`] for `|x| < SMALL_ANGLE`, `x = a_pq/(a_qq − a_pp)`,
/// from the series `t = x − x³ + 2x⁵ − 5x⁷ …` and `c = 1 − t²/2 + 3t⁴/8 − 5t⁶/16 …`
/// (truncation below 1e-18 relative): one division, no square root.
/// The late sweeps (quadratic convergence) almost always take it.
#[inline(always)]
pub(crate) fn jacobi_angle_series<T: Real>(tok: T::Token, app: T, aqq: T, apq: T) -> (T, T, T) {
    let one = T::splat(tok, 1.0);
    let x = apq / (aqq - app);
    let x2 = x * x;
    let t = x * T::neg_mul_add(x2, T::neg_mul_add(T::splat(tok, 2.0), x2, one), one);
    let u = t * t;
    let c = T::neg_mul_add(
        u,
        T::neg_mul_add(T::splat(tok, 0.375), u, T::splat(tok, 0.5)),
        one,
    );
    (c, t * c, t)
}

/// Working state: packed upper triangle of `A` and eigenvector rows.
pub(crate) struct Jacobi<T: Real> {
    pub a: [T; 21],
    pub vt: [[T; 6]; 6],
    /// The number type's token (zero-sized), for constants.
    tok: T::Token,
}

impl<T: Real> Jacobi<T> {
    #[inline(always)]
    pub fn new(tok: T::Token, a: [T; 21]) -> Self {
        let zero = T::splat(tok, 0.0);
        let mut vt = [[zero; 6]; 6];
        unroll6!(I => {
            vt[I][I] = T::splat(tok, 1.0);
        });
        Self { a, vt, tok }
    }

    /// `off(A)² ≤ ε² ‖diag A‖²` in every lane.
    #[inline(always)]
    fn converged(&self) -> bool {
        let mut off = T::splat(self.tok, 0.0);
        let mut diag = T::splat(self.tok, 0.0);
        unroll6!(P => {
            diag = T::mul_add(self.a[ix(P, P)], self.a[ix(P, P)], diag);
            unroll6!(Q => {
                if Q > P {
                    off = T::mul_add(self.a[ix(P, Q)], self.a[ix(P, Q)], off);
                }
            });
        });
        let tol2 = T::splat(self.tok, f64::EPSILON * f64::EPSILON);
        T::all_le(off, tol2 * diag)
    }

    #[inline(always)]
    fn angle<const P: usize, const Q: usize>(&self) -> (T, T, T) {
        let (app, aqq, apq) = (self.a[ix(P, P)], self.a[ix(Q, Q)], self.a[ix(P, Q)]);
        if is_small_angle(self.tok, app, aqq, apq) {
            jacobi_angle_series(self.tok, app, aqq, apq)
        } else {
            jacobi_angle(self.tok, app, aqq, apq)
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
        self.a[ix(P, Q)] = T::splat(self.tok, 0.0);
        unroll6!(K => {
            if K != P && K != Q {
                let akp = self.a[ix(K, P)];
                let akq = self.a[ix(K, Q)];
                self.a[ix(K, P)] = T::neg_mul_add(s, akq, c * akp);
                self.a[ix(K, Q)] = T::mul_add(s, akp, c * akq);
            }
        });
        if VECTORS {
            let vp = self.vt[P];
            let vq = self.vt[Q];
            unroll6!(I => {
                self.vt[P][I] = T::neg_mul_add(s, vq[I], c * vp[I]);
                self.vt[Q][I] = T::mul_add(s, vp[I], c * vq[I]);
            });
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
        let mut w = [T::splat(self.tok, 0.0); 6];
        unroll6!(I => {
            w[I] = self.a[ix(I, I)];
        });
        let mut vt = self.vt;
        macro_rules! compare_exchange {
            ($n:literal) => {{
                const I: usize = SORT6[$n].0;
                const J: usize = SORT6[$n].1;
                // Swap (I, J) where w[J] < w[I].
                let (wi, wj) = (w[I], w[J]);
                w[I] = T::if_lt(wj, wi, wj, wi);
                w[J] = T::if_lt(wj, wi, wi, wj);
                if VECTORS {
                    unroll6!(C => {
                        let (x, y) = (vt[I][C], vt[J][C]);
                        vt[I][C] = T::if_lt(wj, wi, y, x);
                        vt[J][C] = T::if_lt(wj, wi, x, y);
                    });
                }
            }};
        }
        compare_exchange!(0);
        compare_exchange!(1);
        compare_exchange!(2);
        compare_exchange!(3);
        compare_exchange!(4);
        compare_exchange!(5);
        compare_exchange!(6);
        compare_exchange!(7);
        compare_exchange!(8);
        compare_exchange!(9);
        compare_exchange!(10);
        compare_exchange!(11);
        (w, vt)
    }
}

/// Standard form `A = L⁻¹ K L⁻ᵀ`, packed. `li` is `L⁻¹` row-major (lower triangular,
/// the upper part is never read), `k` the packed upper triangle of `K`.
#[inline(always)]
pub(crate) fn reduce<T: Real>(tok: T::Token, li: &[[T; 6]; 6], k: &[T; 21]) -> [T; 21] {
    // W = L⁻¹ K: W[i][j] = Σ_{c ≤ i} L⁻¹[i][c] K[c][j].
    let mut w = [[T::splat(tok, 0.0); 6]; 6];
    unroll6!(I => {
        unroll6!(J => {
            let mut s = li[I][0] * k[ix(0, J)];
            unroll6!(C => {
                if C >= 1 && C <= I {
                    s = T::mul_add(li[I][C], k[ix(C, J)], s);
                }
            });
            w[I][J] = s;
        });
    });
    // A = W L⁻ᵀ: A[i][j] = Σ_{c ≤ j} W[i][c] L⁻¹[j][c], i ≤ j.
    let mut a = [T::splat(tok, 0.0); 21];
    unroll6!(I => {
        unroll6!(J => {
            if J >= I {
                let mut s = w[I][0] * li[J][0];
                unroll6!(C => {
                    if C >= 1 && C <= J {
                        s = T::mul_add(w[I][C], li[J][C], s);
                    }
                });
                a[ix(I, J)] = s;
            }
        });
    });
    a
}

/// Back-transform `φ_j = L⁻ᵀ y_j`, rows in, rows out, in "axpy" order:
/// `φ_j += y_jc · (row c of L⁻¹)ᵀ` for `c = 0…5`, i.e. `φ_j[i] = Σ_{c ≥ i} L⁻¹[c][i] y_jc`.
/// (Measured: the dot-product order cost about 200 ns more in the scalar kernel.)
#[inline(always)]
pub(crate) fn back_transform<T: Real>(
    tok: T::Token,
    li: &[[T; 6]; 6],
    y: &[[T; 6]; 6],
) -> [[T; 6]; 6] {
    let mut phi = [[T::splat(tok, 0.0); 6]; 6];
    unroll6!(J => {
        unroll6!(C => {
            let yc = y[J][C];
            unroll6!(I => {
                if I == C {
                    phi[J][I] = li[C][I] * yc;
                } else if I < C {
                    phi[J][I] = T::mul_add(li[C][I], yc, phi[J][I]);
                }
            });
        });
    });
    phi
}

/// Full generalized solve on one number type: `(eigenvalues, mode rows)`.
#[inline(always)]
pub(crate) fn solve<T: Real, const VECTORS: bool>(
    tok: T::Token,
    li: &[[T; 6]; 6],
    k: &[T; 21],
) -> ([T; 6], [[T; 6]; 6]) {
    let mut j = Jacobi::new(tok, reduce(tok, li, k));
    j.run::<VECTORS>();
    let (w, y) = j.sorted::<VECTORS>();
    if VECTORS {
        (w, back_transform(tok, li, &y))
    } else {
        (w, y)
    }
}

/// Scalar eigenvalues and vector rows, as plain `f64` arrays.
pub(crate) type Scalar6 = ([f64; 6], [[f64; 6]; 6]);

#[inline(always)]
fn to_f64<T: Into<f64> + Copy>((w, v): ([T; 6], [[T; 6]; 6])) -> Scalar6 {
    (w.map(Into::into), v.map(|r| r.map(Into::into)))
}

/// Symmetric eigen-decomposition of the packed `a` on number type `T`.
#[inline(always)]
pub(crate) fn sym_on<T: Real<Token = ()> + From<f64> + Into<f64>, const VECTORS: bool>(
    a: &[f64; 21],
) -> Scalar6 {
    let mut j = Jacobi::<T>::new((), a.map(T::from));
    j.run::<VECTORS>();
    to_f64(j.sorted::<VECTORS>())
}

/// Generalized solve on number type `T` (see [`solve`]).
#[inline(always)]
pub(crate) fn gen_on<T: Real<Token = ()> + From<f64> + Into<f64>, const VECTORS: bool>(
    li: &[[f64; 6]; 6],
    k: &[f64; 21],
) -> Scalar6 {
    let li: [[T; 6]; 6] = li.map(|r| r.map(T::from));
    to_f64(solve::<T, VECTORS>((), &li, &k.map(T::from)))
}

#[cfg(target_arch = "x86_64")]
// `unsafe fn` (not a safe `#[target_feature]` fn, Rust ≥ 1.86): the crate's MSRV is 1.85.
// Safety: none beyond the token's (it proves the CPU has avx2 and fma).
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
unsafe fn sym_fma<const VECTORS: bool>(_: Avx2Fma, a: &[f64; 21]) -> Scalar6 {
    sym_on::<Fused, VECTORS>(a)
}

#[cfg(target_arch = "x86_64")]
// `unsafe fn` (not a safe `#[target_feature]` fn, Rust ≥ 1.86): the crate's MSRV is 1.85.
// Safety: none beyond the token's (it proves the CPU has avx2 and fma).
#[target_feature(enable = "avx2,fma")]
unsafe fn gen_fma<const VECTORS: bool>(tok: Avx2Fma, li: &[[f64; 6]; 6], k: &[f64; 21]) -> Scalar6 {
    // Same steps as `solve`, with the Jacobi iteration in its own (not inlined)
    // function: inlined into one body with the reduction and back-transform, the
    // scalar solve measured ~200 ns slower (register allocation across the sweeps).
    let lif: [[Fused; 6]; 6] = li.map(|r| r.map(Fused));
    let a: [f64; 21] = reduce((), &lif, &k.map(Fused)).map(f64::from);
    let (w, y) = sym_fma::<VECTORS>(tok, &a);
    if VECTORS {
        let phi = back_transform((), &lif, &y.map(|r| r.map(Fused)));
        (w, phi.map(|r| r.map(f64::from)))
    } else {
        (w, y)
    }
}

/// Scalar symmetric solve, FMA build when the CPU has it.
#[inline]
pub(crate) fn sym_scalar<const VECTORS: bool>(a: &[f64; 21]) -> Scalar6 {
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = Avx2Fma::detect() {
        // SAFETY: `tok` proves avx2 and fma.
        return unsafe { sym_fma::<VECTORS>(tok, a) };
    }
    sym_on::<f64, VECTORS>(a)
}

/// Scalar generalized solve, FMA build when the CPU has it.
#[inline]
pub(crate) fn gen_scalar<const VECTORS: bool>(li: &[[f64; 6]; 6], k: &[f64; 21]) -> Scalar6 {
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = Avx2Fma::detect() {
        // SAFETY: `tok` proves avx2 and fma.
        return unsafe { gen_fma::<VECTORS>(tok, li, k) };
    }
    gen_on::<f64, VECTORS>(li, k)
}

/// Modes from eigenvectors in a basis: `φ_j = Σ_c y_jc w_c`, where `w[c]` is basis
/// vector `c` (a row) and `y[j]` eigenvector `j` of `A = Wᵀ K W` in that basis.
#[inline(always)]
pub(crate) fn basis_transform<T: Real>(
    tok: T::Token,
    w: &[[T; 6]; 6],
    y: &[[T; 6]; 6],
) -> [[T; 6]; 6] {
    let mut phi = [[T::splat(tok, 0.0); 6]; 6];
    unroll6!(J => {
        unroll6!(C => {
            let yc = y[J][C];
            unroll6!(I => {
                if C == 0 {
                    phi[J][I] = w[C][I] * yc;
                } else {
                    phi[J][I] = T::mul_add(w[C][I], yc, phi[J][I]);
                }
            });
        });
    });
    phi
}

/// Solve in a basis: Jacobi on the packed `a = Wᵀ K W` (already formed by the
/// caller), then `φ = W y`. With `W` the M-orthonormal modes of a nearby problem, `a`
/// is nearly diagonal and the sweeps start in the quadratically convergent regime.
#[inline(always)]
pub(crate) fn solve_in_basis<T: Real, const VECTORS: bool>(
    tok: T::Token,
    w: &[[T; 6]; 6],
    a: &[T; 21],
) -> ([T; 6], [[T; 6]; 6]) {
    let mut j = Jacobi::new(tok, *a);
    j.run::<VECTORS>();
    let (values, y) = j.sorted::<VECTORS>();
    if VECTORS {
        (values, basis_transform(tok, w, &y))
    } else {
        (values, y)
    }
}
