//! [`Chunk4`]: four consecutive `f64` of a slice, and the portable `[f64; 4]`.

/// Four f64 lanes: element-wise IEEE operations only (the fused multiply–add rounded
/// once), so that every implementation gives the same bits.
pub(crate) trait Chunk4: Copy {
    /// What it takes to make a value: `()` for arrays, the CPU-feature token for
    /// registers (see the module docs of [`crate::simd`]).
    type Token: Copy;
    /// Lanes `x[0..4]`.
    fn load(tok: Self::Token, x: &[f64]) -> Self;
    /// Writes the lanes to `x[0..4]`.
    fn store(self, x: &mut [f64]);
    fn splat(tok: Self::Token, v: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// `self · a + b`, rounded once (fused multiply–add; `f64::mul_add` in the portable
    /// lanes, the same bits).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `(l0 + l1) + (l2 + l3)`.
    fn sum(self) -> f64;
    /// Lanes `*x.add(0..4)`.
    ///
    /// # Safety
    /// `x` valid for reading four f64.
    unsafe fn load_ptr(tok: Self::Token, x: *const f64) -> Self;
    /// Writes the lanes to `*x.add(0..4)`.
    ///
    /// # Safety
    /// `x` valid for writing four f64.
    unsafe fn store_ptr(self, x: *mut f64);
}

impl Chunk4 for [f64; 4] {
    type Token = ();
    #[inline(always)]
    fn load((): (), x: &[f64]) -> Self {
        [x[0], x[1], x[2], x[3]]
    }
    #[inline(always)]
    fn store(self, x: &mut [f64]) {
        x[..4].copy_from_slice(&self);
    }
    #[inline(always)]
    fn splat((): (), v: f64) -> Self {
        [v; 4]
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] + o[l])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] - o[l])
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] * o[l])
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        std::array::from_fn(|l| self[l].mul_add(a[l], b[l]))
    }
    #[inline(always)]
    fn sum(self) -> f64 {
        (self[0] + self[1]) + (self[2] + self[3])
    }
    #[inline(always)]
    unsafe fn load_ptr((): (), x: *const f64) -> Self {
        // SAFETY: the caller's contract.
        unsafe { [*x, *x.add(1), *x.add(2), *x.add(3)] }
    }
    #[inline(always)]
    unsafe fn store_ptr(self, x: *mut f64) {
        for (l, v) in self.into_iter().enumerate() {
            // SAFETY: the caller's contract.
            unsafe { *x.add(l) = v };
        }
    }
}
