//! Explicit AVX2 + FMA lane vector for the batched kernel: [`super::lanes::LANES`] = 8
//! doubles as two `__m256d`, every [`Real`] operation one or two instructions
//! (`vaddpd`, `vfmadd…pd`, `vsqrtpd`, `vdivpd`, `vcmppd` + `vblendvpd`, …), so the
//! kernel's speed does not depend on LLVM's auto-vectorizer.
//!
//! AVX-512 is deliberately not used: the kernel is bound by `vsqrtpd`/`vdivpd`
//! throughput, which per element is the same for 256- and 512-bit registers on current
//! Intel cores, and AVX-512 target features and intrinsics need Rust ≥ 1.89 while the
//! crate declares `rust-version = 1.85`.
//!
//! Safety: values of [`Avx2x2`] are created and operated on only inside functions
//! compiled with `#[target_feature(enable = "avx2,fma")]`, which are called only after
//! `is_x86_feature_detected!` confirmed both features.

use super::kernel::Real;
use super::lanes::Lane;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Eight doubles as two AVX registers (lanes 0–3, 4–7).
#[derive(Clone, Copy)]
pub(crate) struct Avx2x2(__m256d, __m256d);

impl Avx2x2 {
    #[inline(always)]
    pub fn load(l: &Lane) -> Self {
        // SAFETY: `l` holds 8 doubles; unaligned loads; AVX present (module docs).
        unsafe {
            Avx2x2(
                _mm256_loadu_pd(l.as_ptr()),
                _mm256_loadu_pd(l.as_ptr().add(4)),
            )
        }
    }
    #[inline(always)]
    pub fn store(self, l: &mut Lane) {
        // SAFETY: `l` holds 8 doubles; unaligned stores; AVX present (module docs).
        unsafe {
            _mm256_storeu_pd(l.as_mut_ptr(), self.0);
            _mm256_storeu_pd(l.as_mut_ptr().add(4), self.1);
        }
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for Avx2x2 {
            type Output = Avx2x2;
            #[inline(always)]
            fn $f(self, o: Avx2x2) -> Avx2x2 {
                // SAFETY: AVX present (module docs).
                unsafe { Avx2x2($intr(self.0, o.0), $intr(self.1, o.1)) }
            }
        }
    };
}
binop!(Add, add, _mm256_add_pd);
binop!(Sub, sub, _mm256_sub_pd);
binop!(Mul, mul, _mm256_mul_pd);
binop!(Div, div, _mm256_div_pd);

impl Neg for Avx2x2 {
    type Output = Avx2x2;
    #[inline(always)]
    fn neg(self) -> Avx2x2 {
        // SAFETY: AVX present (module docs). Flips the sign bit (−0 for +0, like `-x`).
        unsafe {
            let m = _mm256_set1_pd(-0.0);
            Avx2x2(_mm256_xor_pd(self.0, m), _mm256_xor_pd(self.1, m))
        }
    }
}

impl Real for Avx2x2 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Avx2x2(_mm256_set1_pd(x), _mm256_set1_pd(x)) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Avx2x2(_mm256_sqrt_pd(self.0), _mm256_sqrt_pd(self.1)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: AVX present (module docs). Clears the sign bit.
        unsafe {
            let m = _mm256_set1_pd(-0.0);
            Avx2x2(_mm256_andnot_pd(m, self.0), _mm256_andnot_pd(m, self.1))
        }
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        // SAFETY: FMA present (module docs).
        unsafe {
            Avx2x2(
                _mm256_fmadd_pd(a.0, b.0, c.0),
                _mm256_fmadd_pd(a.1, b.1, c.1),
            )
        }
    }
    #[inline(always)]
    fn neg_mul_add(a: Self, b: Self, c: Self) -> Self {
        // SAFETY: FMA present (module docs). fnmadd = −(a·b) + c.
        unsafe {
            Avx2x2(
                _mm256_fnmadd_pd(a.0, b.0, c.0),
                _mm256_fnmadd_pd(a.1, b.1, c.1),
            )
        }
    }
    #[inline(always)]
    fn if_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        // SAFETY: AVX present (module docs). Ordered compare: false for NaN, as `<`.
        unsafe {
            let m0 = _mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0);
            let m1 = _mm256_cmp_pd::<_CMP_LT_OQ>(a.1, b.1);
            Avx2x2(
                _mm256_blendv_pd(y.0, x.0, m0),
                _mm256_blendv_pd(y.1, x.1, m1),
            )
        }
    }
    #[inline(always)]
    fn if_gt(a: Self, b: Self, x: Self, y: Self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe {
            let m0 = _mm256_cmp_pd::<_CMP_GT_OQ>(a.0, b.0);
            let m1 = _mm256_cmp_pd::<_CMP_GT_OQ>(a.1, b.1);
            Avx2x2(
                _mm256_blendv_pd(y.0, x.0, m0),
                _mm256_blendv_pd(y.1, x.1, m1),
            )
        }
    }
    #[inline(always)]
    fn all_lt(a: Self, b: Self) -> bool {
        // SAFETY: AVX present (module docs).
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
        // SAFETY: AVX present (module docs).
        unsafe {
            let m = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_LE_OQ>(a.0, b.0),
                _mm256_cmp_pd::<_CMP_LE_OQ>(a.1, b.1),
            );
            _mm256_movemask_pd(m) == 0xf
        }
    }
}

impl From<Lane> for Avx2x2 {
    #[inline(always)]
    fn from(l: Lane) -> Self {
        Avx2x2::load(&l)
    }
}

impl From<Avx2x2> for Lane {
    #[inline(always)]
    fn from(v: Avx2x2) -> Self {
        let mut l = [0.0; 8];
        v.store(&mut l);
        l
    }
}
