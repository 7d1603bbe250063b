//! Batched structure-of-arrays (SoA) kernel: [`LANES`] generalized problems
//! `K φ = λ M φ` solved at once, one problem per SIMD lane.
//!
//! The algorithm is the scalar one of [`super`] (Cholesky reduction
//! `A = L⁻¹ K L⁻ᵀ`, cyclic Jacobi in the round-robin order [`super::ROUNDS`],
//! back-transform `φ = L⁻ᵀ y`, sorting network [`super::SORT6`]) with every scalar
//! replaced by a `[f64; LANES]` and every branch by a lane-wise select, so LLVM emits
//! one vector instruction per scalar operation. Sweeps continue until **all** lanes
//! meet the scalar convergence test `off(A) ≤ ε‖diag A‖` (or [`super::MAX_SWEEPS`]);
//! a lane that converged early just receives rotations with `t ≈ 0`, so results agree
//! with [`super::MassFactor6::solve`] to rounding.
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
//! [`solve_lanes`] picks at run time (`is_x86_feature_detected!`) an AVX-512F, an
//! AVX2+FMA or the portable build of the same source. No `mul_add` is written and
//! Rust does not contract `a*b + c`, so all builds round identically.
//!
//! Nothing here allocates.

// Index loops mirror the subscripts of the equations and give LLVM fixed trip
// counts to unroll and vectorize; iterator rewrites would obscure both.
#![allow(clippy::needless_range_loop)]

use super::{jacobi_angle, GenEigen6, MassFactor6, MAX_SWEEPS, ROUNDS, SORT6};
use nalgebra::{Matrix6, Vector6};

/// Problems per batch (8 doubles = one AVX-512 register).
pub const LANES: usize = 8;

/// One value per lane.
pub type Lane = [f64; LANES];

/// Packed upper triangle of [`LANES`] symmetric 6×6 matrices, see [`packed_index`].
pub type KLanes = [Lane; 21];

/// Index of entry `(i, j)` of a symmetric 6×6 matrix in the packed upper triangle
/// stored row by row: `(0,0) (0,1) … (0,5) (1,1) … (5,5)`. Symmetric in `i, j`.
pub const fn packed_index(i: usize, j: usize) -> usize {
    let (r, c) = if i <= j { (i, j) } else { (j, i) };
    r * 6 - r * (r.saturating_sub(1)) / 2 + (c - r)
}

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
    /// Built with `avx2,fma` enabled.
    Avx2,
    /// Built with `avx512f,avx512dq,avx512vl` enabled.
    Avx512,
}

impl Backend {
    /// The fastest backend this CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
            {
                return Backend::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Backend::Avx2;
            }
        }
        Backend::Portable
    }

    /// Whether this CPU can run the backend.
    pub fn is_available(self) -> bool {
        match self {
            Backend::Portable => true,
            Backend::Avx2 => {
                #[cfg(target_arch = "x86_64")]
                {
                    std::arch::is_x86_feature_detected!("avx2")
                        && std::arch::is_x86_feature_detected!("fma")
                }
                #[cfg(not(target_arch = "x86_64"))]
                {
                    false
                }
            }
            Backend::Avx512 => {
                #[cfg(target_arch = "x86_64")]
                {
                    std::arch::is_x86_feature_detected!("avx512f")
                        && std::arch::is_x86_feature_detected!("avx512dq")
                        && std::arch::is_x86_feature_detected!("avx512vl")
                }
                #[cfg(not(target_arch = "x86_64"))]
                {
                    false
                }
            }
        }
    }
}

/// The lane kernel. `VECTORS = false` skips vector accumulation and back-transform
/// (`modes` is then left untouched).
#[inline(always)]
fn kernel<const VECTORS: bool>(
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    let li = &mass.linv;
    // W = L⁻¹ K (K symmetric, from the packed triangle).
    let mut w = [[[0.0; LANES]; 6]; 6];
    for i in 0..6 {
        for c in 0..=i {
            for j in 0..6 {
                let kcj = &k[packed_index(c, j)];
                for l in 0..LANES {
                    w[i][j][l] += li[i][c][l] * kcj[l];
                }
            }
        }
    }
    // A = W L⁻ᵀ, upper part computed, mirrored.
    let mut a = [[[0.0; LANES]; 6]; 6];
    for i in 0..6 {
        for j in i..6 {
            let mut s = [0.0; LANES];
            for c in 0..=j {
                for l in 0..LANES {
                    s[l] += w[i][c][l] * li[j][c][l];
                }
            }
            a[i][j] = s;
            a[j][i] = s;
        }
    }

    let mut vt = [[[0.0; LANES]; 6]; 6];
    if VECTORS {
        for (i, row) in vt.iter_mut().enumerate() {
            row[i] = [1.0; LANES];
        }
    }

    let tol2 = f64::EPSILON * f64::EPSILON;
    for _sweep in 0..MAX_SWEEPS {
        let mut off = [0.0; LANES];
        let mut diag = [0.0; LANES];
        for p in 0..6 {
            for l in 0..LANES {
                diag[l] += a[p][p][l] * a[p][p][l];
            }
            for q in (p + 1)..6 {
                for l in 0..LANES {
                    off[l] += a[p][q][l] * a[p][q][l];
                }
            }
        }
        let mut all = true;
        for l in 0..LANES {
            all &= off[l] <= tol2 * diag[l];
        }
        if all {
            break;
        }
        for round in &ROUNDS {
            let mut cc = [[0.0; LANES]; 3];
            let mut ss = [[0.0; LANES]; 3];
            let mut tt = [[0.0; LANES]; 3];
            for (r, &(p, q)) in round.iter().enumerate() {
                for l in 0..LANES {
                    let (c, s, t) = jacobi_angle(a[p][p][l], a[q][q][l], a[p][q][l]);
                    cc[r][l] = c;
                    ss[r][l] = s;
                    tt[r][l] = t;
                }
            }
            for (r, &(p, q)) in round.iter().enumerate() {
                let (c, s, t) = (&cc[r], &ss[r], &tt[r]);
                let apq = a[p][q];
                for l in 0..LANES {
                    a[p][p][l] -= t[l] * apq[l];
                    a[q][q][l] += t[l] * apq[l];
                }
                a[p][q] = [0.0; LANES];
                a[q][p] = [0.0; LANES];
                for kk in 0..6 {
                    if kk == p || kk == q {
                        continue;
                    }
                    let akp = a[kk][p];
                    let akq = a[kk][q];
                    let mut np = [0.0; LANES];
                    let mut nq = [0.0; LANES];
                    for l in 0..LANES {
                        np[l] = c[l] * akp[l] - s[l] * akq[l];
                        nq[l] = s[l] * akp[l] + c[l] * akq[l];
                    }
                    a[kk][p] = np;
                    a[p][kk] = np;
                    a[kk][q] = nq;
                    a[q][kk] = nq;
                }
                if VECTORS {
                    let vp = vt[p];
                    let vq = vt[q];
                    for i in 0..6 {
                        for l in 0..LANES {
                            vt[p][i][l] = c[l] * vp[i][l] - s[l] * vq[i][l];
                            vt[q][i][l] = s[l] * vp[i][l] + c[l] * vq[i][l];
                        }
                    }
                }
            }
        }
    }

    // Sort ascending with the same network (and tie rule) as the scalar path.
    let mut wv = [[0.0; LANES]; 6];
    for (i, wi) in wv.iter_mut().enumerate() {
        *wi = a[i][i];
    }
    for &(i, j) in &SORT6 {
        let mut swap = [false; LANES];
        for l in 0..LANES {
            swap[l] = wv[j][l] < wv[i][l];
        }
        for l in 0..LANES {
            let (x, y) = (wv[i][l], wv[j][l]);
            wv[i][l] = if swap[l] { y } else { x };
            wv[j][l] = if swap[l] { x } else { y };
        }
        if VECTORS {
            for comp in 0..6 {
                for l in 0..LANES {
                    let (x, y) = (vt[i][comp][l], vt[j][comp][l]);
                    vt[i][comp][l] = if swap[l] { y } else { x };
                    vt[j][comp][l] = if swap[l] { x } else { y };
                }
            }
        }
    }
    *values = wv;

    if VECTORS {
        // φ_j = L⁻ᵀ y_j: φ[i] = Σ_{c ≥ i} L⁻¹[c][i] y[c].
        for (mj, yj) in modes.iter_mut().zip(vt.iter()) {
            *mj = [[0.0; LANES]; 6];
            for c in 0..6 {
                for i in 0..=c {
                    for l in 0..LANES {
                        mj[i][l] += li[c][i][l] * yj[c][l];
                    }
                }
            }
        }
    }
}

fn kernel_portable<const VECTORS: bool>(
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    kernel::<VECTORS>(mass, k, values, modes)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn kernel_avx2<const VECTORS: bool>(
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    kernel::<VECTORS>(mass, k, values, modes)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
fn kernel_avx512<const VECTORS: bool>(
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    kernel::<VECTORS>(mass, k, values, modes)
}

#[inline]
fn dispatch<const VECTORS: bool>(
    backend: Backend,
    mass: &MassLanes,
    k: &KLanes,
    values: &mut [Lane; 6],
    modes: &mut [[Lane; 6]; 6],
) {
    assert!(
        backend.is_available(),
        "eigen6 backend {backend:?} not supported by this CPU"
    );
    match backend {
        Backend::Portable => kernel_portable::<VECTORS>(mass, k, values, modes),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU supports avx2 and fma (checked above).
        Backend::Avx2 => unsafe { kernel_avx2::<VECTORS>(mass, k, values, modes) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU supports avx512f/dq/vl (checked above).
        Backend::Avx512 => unsafe { kernel_avx512::<VECTORS>(mass, k, values, modes) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!(),
    }
}

fn cached_backend() -> Backend {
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
