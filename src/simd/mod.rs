//! The crate's one SIMD layer: lane-wise number types for kernels written once over
//! a generic number and instantiated both as plain `f64` (portable) and as AVX2 + FMA
//! registers, with the CPU feature proven by a token.
//!
//! # Soundness
//! An AVX2 instruction on a CPU without AVX2 is undefined behaviour. Here the AVX2
//! vector types ([`F64x4`], [`F64x8`], x86-64 only) have private fields and no
//! constructor that does not take an [`Avx2Fma`] token, and [`Avx2Fma`] itself can only
//! be obtained from [`Avx2Fma::detect`], which returns `Some` only after
//! `is_x86_feature_detected!` found both `avx2` and `fma`. A value of a vector type
//! therefore proves that the running CPU executes its instructions, so every operation
//! on it is safe to call (the intrinsics' `unsafe` blocks rest on that proof, not on a
//! calling convention). Kernels take the token (or the number type's
//! [`Real::Token`]) and pass it to the `#[target_feature(enable = "avx2,fma")]`
//! functions that instantiate them, so that LLVM compiles their bodies for AVX2.
//!
//! # Two abstractions
//! * [`Real`]: one number per lane (`f64`, [`Fused`], [`F64x8`]), with the branches of
//!   scalar code as lane-wise blends and "all lanes" tests; serves the 6×6 Jacobi
//!   kernel of [`crate::eigen6`] (one problem per lane).
//! * [`Chunk4`]: four consecutive `f64` of a slice (`[f64; 4]`, [`F64x4`]); serves the
//!   slice kernels of the vehicle's dense symmetric eigensolver
//!   (`vehicle::sym_tridiag`).
//!
//! Every operation is element-wise IEEE arithmetic, so an implementation on registers
//! and the portable one give the same bits wherever they do the same operations
//! (`mul_add` is fused in [`Fused`], [`F64x8`], [`Chunk4`]; unfused in plain `f64`).
//!
//! AVX-512 is not used: the Jacobi kernel is bound by `vsqrtpd`/`vdivpd` throughput,
//! which per element is the same for 256- and 512-bit registers on current Intel cores,
//! and AVX-512 target features and intrinsics need Rust ≥ 1.89 while the crate declares
//! `rust-version = 1.85`.
//!
//! Nothing here allocates.

mod chunk4;
mod real;
#[cfg(target_arch = "x86_64")]
mod x86;

pub(crate) use chunk4::Chunk4;
pub(crate) use real::{Fused, Real};
#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{F64x4, F64x8};

/// Proof that the running CPU supports AVX2 and FMA. Zero-sized; only
/// [`Avx2Fma::detect`] makes one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx2Fma {
    _private: (),
}

impl Avx2Fma {
    /// `Some` if this CPU has AVX2 and FMA (detected once, then cached).
    pub fn detect() -> Option<Self> {
        #[cfg(target_arch = "x86_64")]
        {
            use std::sync::OnceLock;
            static AVX2_FMA: OnceLock<bool> = OnceLock::new();
            let has = *AVX2_FMA.get_or_init(|| {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            });
            has.then_some(Avx2Fma { _private: () })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            None
        }
    }
}
