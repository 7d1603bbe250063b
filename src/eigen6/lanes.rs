//! Batched structure-of-arrays (SoA) kernel: [`LANES`] generalized problems
//! `K φ = λ M φ` solved at once, one problem per SIMD lane.
//!
//! The algorithm is the scalar one of [`super`] (Cholesky reduction
//! `A = L⁻¹ K L⁻ᵀ`, cyclic Jacobi in the round-robin order [`super::ROUNDS`],
//! back-transform `φ = L⁻ᵀ y`, sorting network [`super::SORT6`]) — the same generic
//! source (`kernel`), instantiated with a lane vector instead of `f64`, every branch
//! of the scalar code turned into a lane-wise blend. Two data-dependent choices are
//! taken for all lanes together: the small-angle series is used for a plane only if
//! every lane allows it, and sweeps continue until **all** lanes meet the scalar
//! convergence test `off(A) ≤ ε‖diag A‖` (or [`super::MAX_SWEEPS`]); a lane that
//! converged early just receives rotations with `t ≈ 0`. Results therefore agree with
//! [`super::MassFactor6::solve`] to rounding.
//!
//! # Layout
//! * Stiffness input [`KLanes`]: the packed upper triangle, row by row,
//!   `k[packed_index(i, j)][lane] = K_ij` (21 entries, see [`packed_index`]).
//! * Mass: [`MassLanes`] holds one `L⁻¹` per lane. Build it with
//!   [`MassLanes::splat`] when all lanes share `M` (the optimizer: one `M` per run) or
//!   lane by lane with [`MassLanes::set_lane`] when `M` varies per sample (robustness
//!   sweeps). One kernel serves both: a per-lane `L⁻¹` costs the same vector loads as
//!   a broadcast one, so there is no reason for a second kernel.
//! * Output [`GenEigenLanes`]: `eigenvalues[j][lane] = λ_j` (rad²/s², ascending) and
//!   `modes[j][i][lane]` = component `i` of mass-normalized mode `j`.
//!
//! # Instruction sets
//! [`solve_lanes`] picks at run time (`is_x86_feature_detected!`, checked once):
//! * [`Backend::Avx2`]: explicit AVX2 + FMA vectors (`crate::simd::F64x8`, two
//!   `__m256d` per lane vector; every operation of the generic kernel is one or two
//!   instructions), run with the `crate::simd::Avx2Fma` token that proves the CPU
//!   features;
//! * [`Backend::Portable`]: the lanes one after another through the scalar `f64`
//!   kernel (no FMA). It was measured faster than the generic kernel on
//!   `[f64; LANES]` arrays left to LLVM's auto-vectorizer (SSE2 baseline), whose code
//!   quality also changed from build to build.
//!
//! AVX-512 is not used: see [`crate::simd`] (divider-bound kernel, and AVX-512 needs
//! Rust ≥ 1.89 while the crate declares 1.85).
//!
//! Nothing here allocates.

// Index loops mirror the subscripts of the equations and give LLVM fixed trip
// counts to unroll and vectorize; iterator rewrites would obscure both.
#![allow(clippy::needless_range_loop)]

pub use super::kernel::packed_index;
use super::{GenEigen6, MassFactor6};
use crate::simd::Avx2Fma;
#[cfg(target_arch = "x86_64")]
use crate::simd::F64x8;
use nalgebra::{Matrix6, Vector6};

/// Problems per batch (8 doubles: two AVX registers, one AVX-512 register).
pub const LANES: usize = 8;

/// One value per lane.
pub type Lane = [f64; LANES];

/// Packed upper triangle of [`LANES`] symmetric 6×6 matrices, see [`packed_index`].
pub type KLanes = [Lane; 21];

/// Write `k` (lower triangle read) into lane `lane` of the packed SoA `out`.
pub fn pack_lane(k: &Matrix6<f64>, lane: usize, out: &mut KLanes) {
    for i in 0..6 {
        for j in i..6 {
            out[packed_index(i, j)][lane] = k[(j, i)];
        }
    }
}

/// Per-lane `L⁻¹` (lower triangular, row-major, kg^{-1/2}…) of the mass matrices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassLanes {
    linv: [[Lane; 6]; 6],
}

impl MassLanes {
    /// All lanes share one mass matrix.
    pub fn splat(f: &MassFactor6) -> Self {
        let mut m = Self {
            linv: [[[0.0; LANES]; 6]; 6],
        };
        for lane in 0..LANES {
            m.set_lane(lane, f);
        }
        m
    }

    /// Set lane `lane` to the mass matrix factored in `f`.
    pub fn set_lane(&mut self, lane: usize, f: &MassFactor6) {
        let li = f.linv_rows();
        for i in 0..6 {
            for j in 0..6 {
                self.linv[i][j][lane] = li[i][j];
            }
        }
    }
}

/// Results of [`LANES`] generalized problems in SoA layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenEigenLanes {
    /// `eigenvalues[j][lane]` = `λ_j` in rad²/s², ascending in `j`.
    pub eigenvalues: [Lane; 6],
    /// `modes[j][i][lane]` = component `i` of mode `j`, `Φᵀ M Φ = I` per lane.
    pub modes: [[Lane; 6]; 6],
}

impl Default for GenEigenLanes {
    fn default() -> Self {
        Self {
            eigenvalues: [[0.0; LANES]; 6],
            modes: [[[0.0; LANES]; 6]; 6],
        }
    }
}

impl GenEigenLanes {
    /// Lane `lane` as a [`GenEigen6`].
    pub fn lane(&self, lane: usize) -> GenEigen6 {
        GenEigen6 {
            eigenvalues: Vector6::from_fn(|j, _| self.eigenvalues[j][lane]),
            modes: Matrix6::from_fn(|i, j| self.modes[j][i][lane]),
        }
    }
}

/// Code path of the batched kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// Plain Rust, whatever the compile target allows (SSE2 on default x86-64).
    Portable,
    /// Explicit AVX2 + FMA vectors (two `__m256d` per lane vector).
    Avx2,
}

impl Backend {
    /// The fastest backend this CPU supports.
    pub fn detect() -> Self {
        match Avx2Fma::detect() {
            Some(_) => Backend::Avx2,
            None => Backend::Portable,
        }
    }

    /// Whether this CPU can run the backend.
    pub fn is_available(self) -> bool {
        match self {
            Backend::Portable => true,
            Backend::Avx2 => Avx2Fma::detect().is_some(),
        }
    }

    /// The token of [`Backend::Avx2`]; panics if this CPU does not support it.
    pub(crate) fn avx2_token(self) -> Avx2Fma {
        Avx2Fma::detect()
            .unwrap_or_else(|| panic!("eigen6 backend {self:?} not supported by this CPU"))
    }
}

/// The lane kernel on AVX2 registers ([`F64x8`]): loads the SoA input, runs the generic
/// solve of `super::kernel`, stores the SoA output (`modes` untouched if `!VECTORS`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn kernel_f64x8<const VECTORS: bool>(
    tok: Avx2Fma,
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    let li: [[F64x8; 6]; 6] =
        std::array::from_fn(|i| std::array::from_fn(|j| F64x8::load(tok, &mass.linv[i][j])));
    let kk: [F64x8; 21] = std::array::from_fn(|i| F64x8::load(tok, &k[i]));
    let (w, phi) = super::kernel::solve::<F64x8, VECTORS>(tok, &li, &kk);
    for j in 0..6 {
        w[j].store(&mut values[j]);
    }
    if VECTORS {
        for j in 0..6 {
            for i in 0..6 {
                phi[j][i].store(&mut modes[j][i]);
            }
        }
    }
}

/// Portable build: the lanes one after another through the scalar `f64` kernel
/// (measured faster than SSE2 lane vectors of the generic kernel: per-lane
/// convergence and no spilled 8-wide state).
fn kernel_portable<const VECTORS: bool>(
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    for lane in 0..LANES {
        let li: [[f64; 6]; 6] =
            std::array::from_fn(|i| std::array::from_fn(|j| mass.linv[i][j][lane]));
        let kk: [f64; 21] = std::array::from_fn(|i| k[i][lane]);
        let (w, phi) = super::kernel::gen_on::<f64, VECTORS>(&li, &kk);
        for j in 0..6 {
            values[j][lane] = w[j];
            if VECTORS {
                for i in 0..6 {
                    modes[j][i][lane] = phi[j][i];
                }
            }
        }
    }
}

/// [`kernel_f64x8`] compiled for AVX2 + FMA.
///
/// # Safety
/// None beyond the token's: `tok` proves the CPU has avx2 and fma. (`unsafe fn`, not
/// a safe `#[target_feature]` fn, Rust ≥ 1.86: the crate's MSRV is 1.85.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn kernel_avx2<const VECTORS: bool>(
    tok: Avx2Fma,
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    kernel_f64x8::<VECTORS>(tok, mass, k, values, modes)
}

#[inline]
fn dispatch<const VECTORS: bool>(
    backend: Backend,
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    match backend {
        Backend::Portable => kernel_portable::<VECTORS>(mass, k, values, modes),
        Backend::Avx2 => {
            let tok = backend.avx2_token();
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `tok` proves the CPU supports avx2 and fma.
            unsafe {
                kernel_avx2::<VECTORS>(tok, mass, k, values, modes)
            }
            #[cfg(not(target_arch = "x86_64"))]
            {
                let _ = tok; // never made: no AVX2 outside x86-64
                unreachable!()
            }
        }
    }
}

pub(crate) fn cached_backend() -> Backend {
    use std::sync::OnceLock;
    static BACKEND: OnceLock<Backend> = OnceLock::new();
    *BACKEND.get_or_init(Backend::detect)
}

/// Solve [`LANES`] problems `K φ = λ M φ` at once (fastest backend of this CPU).
pub fn solve_lanes(mass: &MassLanes, k: &KLanes, out: &mut GenEigenLanes) {
    solve_lanes_with(cached_backend(), mass, k, out)
}

/// [`solve_lanes`] on a chosen backend. Panics if the CPU does not support it.
pub fn solve_lanes_with(backend: Backend, mass: &MassLanes, k: &KLanes, out: &mut GenEigenLanes) {
    dispatch::<true>(backend, mass, k, &mut out.eigenvalues, &mut out.modes)
}

/// Eigenvalues only (rad²/s², ascending) of [`LANES`] problems; `values[j][lane]`.
pub fn solve_lanes_values(mass: &MassLanes, k: &KLanes, values: &mut [Lane; 6]) {
    solve_lanes_values_with(cached_backend(), mass, k, values)
}

/// [`solve_lanes_values`] on a chosen backend. Panics if the CPU does not support it.
pub fn solve_lanes_values_with(
    backend: Backend,
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
) {
    let mut unused = [[[0.0; LANES]; 6]; 6];
    dispatch::<false>(backend, mass, k, values, &mut unused)
}

/// Solve `K_i φ = λ M φ` for every `K_i` in `ks` with one shared mass matrix,
/// [`LANES`] at a time; a last partial batch is padded with copies of its first
/// problem. Panics if `out.len() != ks.len()`.
pub fn solve_many(mass: &MassFactor6, ks: &[Matrix6<f64>], out: &mut [GenEigen6]) {
    assert_eq!(ks.len(), out.len(), "solve_many: ks and out lengths differ");
    let ml = MassLanes::splat(mass);
    let mut kl: KLanes = [[0.0; LANES]; 21];
    let mut res = GenEigenLanes::default();
    for (kc, oc) in ks.chunks(LANES).zip(out.chunks_mut(LANES)) {
        for lane in 0..LANES {
            pack_lane(&kc[if lane < kc.len() { lane } else { 0 }], lane, &mut kl);
        }
        solve_lanes(&ml, &kl, &mut res);
        for (lane, o) in oc.iter_mut().enumerate() {
            *o = res.lane(lane);
        }
    }
}

/// Like [`solve_many`] with one mass matrix per problem (`masses[i]` for `ks[i]`).
/// Panics if the three lengths differ.
pub fn solve_many_per_sample(masses: &[MassFactor6], ks: &[Matrix6<f64>], out: &mut [GenEigen6]) {
    assert_eq!(
        ks.len(),
        out.len(),
        "solve_many_per_sample: ks and out lengths differ"
    );
    assert_eq!(
        ks.len(),
        masses.len(),
        "solve_many_per_sample: ks and masses lengths differ"
    );
    let mut ml = MassLanes::splat(masses.first().map_or(&IDENTITY_FACTOR, |m| m));
    let mut kl: KLanes = [[0.0; LANES]; 21];
    let mut res = GenEigenLanes::default();
    for ((kc, mc), oc) in ks
        .chunks(LANES)
        .zip(masses.chunks(LANES))
        .zip(out.chunks_mut(LANES))
    {
        for lane in 0..LANES {
            let src = if lane < kc.len() { lane } else { 0 };
            pack_lane(&kc[src], lane, &mut kl);
            ml.set_lane(lane, &mc[src]);
        }
        solve_lanes(&ml, &kl, &mut res);
        for (lane, o) in oc.iter_mut().enumerate() {
            *o = res.lane(lane);
        }
    }
}

/// Eigenvalues only of every `K_i` in `ks` with a shared mass matrix
/// (rad²/s², ascending). Panics if `out.len() != ks.len()`.
pub fn solve_many_values(mass: &MassFactor6, ks: &[Matrix6<f64>], out: &mut [Vector6<f64>]) {
    assert_eq!(
        ks.len(),
        out.len(),
        "solve_many_values: ks and out lengths differ"
    );
    let ml = MassLanes::splat(mass);
    let mut kl: KLanes = [[0.0; LANES]; 21];
    let mut vals = [[0.0; LANES]; 6];
    for (kc, oc) in ks.chunks(LANES).zip(out.chunks_mut(LANES)) {
        for lane in 0..LANES {
            pack_lane(&kc[if lane < kc.len() { lane } else { 0 }], lane, &mut kl);
        }
        solve_lanes_values(&ml, &kl, &mut vals);
        for (lane, o) in oc.iter_mut().enumerate() {
            *o = Vector6::from_fn(|j, _| vals[j][lane]);
        }
    }
}

const IDENTITY_FACTOR: MassFactor6 = MassFactor6::identity();
