//! AVX2 + FMA vector types. Every constructor takes an [`Avx2Fma`] token, so a value
//! proves that the CPU runs these instructions: that proof is the `SAFETY` of every
//! intrinsic below. The methods are `#[inline(always)]` and meant to be inlined into
//! `#[target_feature(enable = "avx2,fma")]` functions (elsewhere each would be a call).

use super::{Avx2Fma, Chunk4, Real};
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four doubles in one AVX register ([`Chunk4`]).
#[derive(Clone, Copy)]
pub(crate) struct F64x4(__m256d);

impl Chunk4 for F64x4 {
    type Token = Avx2Fma;
    #[inline(always)]
    fn load(_: Avx2Fma, x: &[f64]) -> Self {
        let x = &x[..4];
        // SAFETY: 4 readable f64 (checked above); AVX2 present (the token).
        F64x4(unsafe { _mm256_loadu_pd(x.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, x: &mut [f64]) {
        let x = &mut x[..4];
        // SAFETY: 4 writable f64 (checked above); AVX2 present (a value exists).
        unsafe { _mm256_storeu_pd(x.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn splat(_: Avx2Fma, v: f64) -> Self {
        // SAFETY: AVX2 present (the token).
        F64x4(unsafe { _mm256_set1_pd(v) })
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        // SAFETY: AVX2 present (a value exists).
        F64x4(unsafe { _mm256_add_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        // SAFETY: as above.
        F64x4(unsafe { _mm256_sub_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        // SAFETY: as above.
        F64x4(unsafe { _mm256_mul_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: FMA present (a value exists).
        F64x4(unsafe { _mm256_fmadd_pd(self.0, a.0, b.0) })
    }
    #[inline(always)]
    fn sum(self) -> f64 {
        let mut l = [0.0; 4];
        self.store(&mut l);
        (l[0] + l[1]) + (l[2] + l[3])
    }
    #[inline(always)]
    unsafe fn load_ptr(_: Avx2Fma, x: *const f64) -> Self {
        // SAFETY: the caller's contract; AVX2 present (the token).
        F64x4(unsafe { _mm256_loadu_pd(x) })
    }
    #[inline(always)]
    unsafe fn store_ptr(self, x: *mut f64) {
        // SAFETY: the caller's contract; AVX2 present (a value exists).
        unsafe { _mm256_storeu_pd(x, self.0) }
    }
}

/// Eight doubles as two AVX registers (lanes 0–3, 4–7), a [`Real`] whose operations
/// are one or two instructions each (`vaddpd`, `vfmadd…pd`, `vsqrtpd`, `vdivpd`,
/// `vcmppd` + `vblendvpd`, …).
#[derive(Clone, Copy)]
pub(crate) struct F64x8(__m256d, __m256d);

impl F64x8 {
    /// The eight lanes of `l`.
    #[inline(always)]
    pub fn load(_: Avx2Fma, l: &[f64; 8]) -> Self {
        // SAFETY: `l` holds 8 doubles; unaligned loads; AVX present (the token).
        unsafe {
            F64x8(
                _mm256_loadu_pd(l.as_ptr()),
                _mm256_loadu_pd(l.as_ptr().add(4)),
            )
        }
    }
    /// Writes the eight lanes to `l`.
    #[inline(always)]
    pub fn store(self, l: &mut [f64; 8]) {
        // SAFETY: `l` holds 8 doubles; unaligned stores; AVX present (a value exists).
        unsafe {
            _mm256_storeu_pd(l.as_mut_ptr(), self.0);
            _mm256_storeu_pd(l.as_mut_ptr().add(4), self.1);
        }
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F64x8 {
            type Output = F64x8;
            #[inline(always)]
            fn $f(self, o: F64x8) -> F64x8 {
                // SAFETY: AVX present (a value exists).
                unsafe { F64x8($intr(self.0, o.0), $intr(self.1, o.1)) }
            }
        }
    };
}
binop!(Add, add, _mm256_add_pd);
binop!(Sub, sub, _mm256_sub_pd);
binop!(Mul, mul, _mm256_mul_pd);
binop!(Div, div, _mm256_div_pd);

impl Neg for F64x8 {
    type Output = F64x8;
    #[inline(always)]
    fn neg(self) -> F64x8 {
        // SAFETY: AVX present (a value exists). Flips the sign bit (−0 for +0, like `-x`).
        unsafe {
            let m = _mm256_set1_pd(-0.0);
            F64x8(_mm256_xor_pd(self.0, m), _mm256_xor_pd(self.1, m))
        }
    }
}

impl Real for F64x8 {
    type Token = Avx2Fma;
    #[inline(always)]
    fn splat(_: Avx2Fma, x: f64) -> Self {
        // SAFETY: AVX present (the token).
        unsafe { F64x8(_mm256_set1_pd(x), _mm256_set1_pd(x)) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX present (a value exists; likewise below).
        unsafe { F64x8(_mm256_sqrt_pd(self.0), _mm256_sqrt_pd(self.1)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: AVX present. Clears the sign bit.
        unsafe {
            let m = _mm256_set1_pd(-0.0);
            F64x8(_mm256_andnot_pd(m, self.0), _mm256_andnot_pd(m, self.1))
        }
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        // SAFETY: FMA present.
        unsafe {
            F64x8(
                _mm256_fmadd_pd(a.0, b.0, c.0),
                _mm256_fmadd_pd(a.1, b.1, c.1),
            )
        }
    }
    #[inline(always)]
    fn neg_mul_add(a: Self, b: Self, c: Self) -> Self {
        // SAFETY: FMA present. fnmadd = −(a·b) + c.
        unsafe {
            F64x8(
                _mm256_fnmadd_pd(a.0, b.0, c.0),
                _mm256_fnmadd_pd(a.1, b.1, c.1),
            )
        }
    }
    #[inline(always)]
    fn if_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        // SAFETY: AVX present. Ordered compare: false for NaN, as `<`.
        unsafe {
            let m0 = _mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0);
            let m1 = _mm256_cmp_pd::<_CMP_LT_OQ>(a.1, b.1);
            F64x8(
                _mm256_blendv_pd(y.0, x.0, m0),
                _mm256_blendv_pd(y.1, x.1, m1),
            )
        }
    }
    #[inline(always)]
    fn if_gt(a: Self, b: Self, x: Self, y: Self) -> Self {
        // SAFETY: AVX present.
        unsafe {
            let m0 = _mm256_cmp_pd::<_CMP_GT_OQ>(a.0, b.0);
            let m1 = _mm256_cmp_pd::<_CMP_GT_OQ>(a.1, b.1);
            F64x8(
                _mm256_blendv_pd(y.0, x.0, m0),
                _mm256_blendv_pd(y.1, x.1, m1),
            )
        }
    }
    #[inline(always)]
    fn all_lt(a: Self, b: Self) -> bool {
        // SAFETY: AVX present.
        unsafe {
            let m = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0),
                _mm256_cmp_pd::<_CMP_LT_OQ>(a.1, b.1),
            );
            _mm256_movemask_pd(m) == 0xf
        }
    }
    #[inline(always)]
    fn all_le(a: Self, b: Self) -> bool {
        // SAFETY: AVX present.
        unsafe {
            let m = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_LE_OQ>(a.0, b.0),
                _mm256_cmp_pd::<_CMP_LE_OQ>(a.1, b.1),
            );
            _mm256_movemask_pd(m) == 0xf
        }
    }
}
