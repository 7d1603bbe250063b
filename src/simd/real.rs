//! [`Real`]: a number per lane, and its scalar implementations (`f64`, [`Fused`]).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number type of a lane-wise kernel: `f64` or a lane vector. All operations are
/// lane-wise.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// What it takes to make a value: `()` for plain numbers, the CPU-feature token for
    /// registers (see the module docs of [`crate::simd`]).
    type Token: Copy;
    /// `x` in every lane.
    fn splat(tok: Self::Token, x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `a·b + c` (fused in the FMA builds, two roundings otherwise).
    fn mul_add(a: Self, b: Self, c: Self) -> Self;
    /// `c − a·b`.
    fn neg_mul_add(a: Self, b: Self, c: Self) -> Self;
    /// `a < b ? x : y`, lane-wise (no mask is materialized: that keeps LLVM's
    /// vectorizer on one full-width compare and blend).
    fn if_lt(a: Self, b: Self, x: Self, y: Self) -> Self;
    /// `a > b ? x : y`, lane-wise.
    fn if_gt(a: Self, b: Self, x: Self, y: Self) -> Self;
    /// `a < b` in every lane.
    fn all_lt(a: Self, b: Self) -> bool;
    /// `a ≤ b` in every lane.
    fn all_le(a: Self, b: Self) -> bool;
}

impl Real for f64 {
    type Token = ();
    #[inline(always)]
    fn splat((): (), x: f64) -> Self {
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
    fn if_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a < b {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn if_gt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a > b {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn all_lt(a: Self, b: Self) -> bool {
        a < b
    }
    #[inline(always)]
    fn all_le(a: Self, b: Self) -> bool {
        a <= b
    }
}

/// `f64` whose `mul_add` is fused; instantiated only inside `fma`-enabled functions
/// (elsewhere `f64::mul_add` would be a slow library call; correct, not unsound).
#[derive(Clone, Copy)]
pub(crate) struct Fused(pub f64);

impl From<f64> for Fused {
    #[inline(always)]
    fn from(x: f64) -> Self {
        Fused(x)
    }
}
impl From<Fused> for f64 {
    #[inline(always)]
    fn from(x: Fused) -> Self {
        x.0
    }
}
macro_rules! fused_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Fused {
            type Output = Fused;
            #[inline(always)]
            fn $f(self, o: Fused) -> Fused {
                Fused(self.0 $op o.0)
            }
        }
    };
}
fused_binop!(Add, add, +);
fused_binop!(Sub, sub, -);
fused_binop!(Mul, mul, *);
fused_binop!(Div, div, /);
impl Neg for Fused {
    type Output = Fused;
    #[inline(always)]
    fn neg(self) -> Fused {
        Fused(-self.0)
    }
}
impl Real for Fused {
    type Token = ();
    #[inline(always)]
    fn splat((): (), x: f64) -> Self {
        Fused(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Fused(self.0.sqrt())
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Fused(self.0.abs())
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        Fused(a.0.mul_add(b.0, c.0))
    }
    #[inline(always)]
    fn neg_mul_add(a: Self, b: Self, c: Self) -> Self {
        Fused((-a.0).mul_add(b.0, c.0))
    }
    #[inline(always)]
    fn if_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a.0 < b.0 {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn if_gt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a.0 > b.0 {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn all_lt(a: Self, b: Self) -> bool {
        a.0 < b.0
    }
    #[inline(always)]
    fn all_le(a: Self, b: Self) -> bool {
        a.0 <= b.0
    }
}
