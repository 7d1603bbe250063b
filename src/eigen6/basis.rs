//! Solve perturbed problems in the modal basis of a nominal one (tolerance sweeps).
//!
//! # Method
//! Let `W = [w_1 … w_6]` be the modes of a nominal problem `K₀ W = M W Λ₀` with
//! `Wᵀ M W = I`. For a stiffness `K` with the **same** mass matrix `M`, substituting
//! `φ = W y` into `K φ = λ M φ` and multiplying by `Wᵀ` gives the standard symmetric
//! problem
//!
//! ```text
//! A y = λ y,   A = Wᵀ K W,   φ = W y,   Φᵀ M Φ = Yᵀ (Wᵀ M W) Y = I,
//! ```
//!
//! exact for any `K` (no perturbation series): `W` only changes the starting point of
//! the Jacobi iteration of [`super`]. When `K` is near `K₀` (a ±15 % rate tolerance),
//! `A` is nearly diagonal, so cyclic Jacobi starts in its quadratically convergent
//! regime: on the thesis layout with 5 % rate scatter it takes 3 sweeps for every
//! sample, against 4–5 from the Cholesky form `L⁻¹ K L⁻ᵀ`, and the triangular
//! reduction is replaced by whatever the caller uses to form `A` (for mount-rate
//! tolerances, `A = Σ_s k_s h_s h_sᵀ` with `h_s = Wᵀ g_s` precomputed per spring, see
//! `tolerance::sweep`).
//!
//! The mass matrix must be the nominal one: with a different `M`, `Wᵀ M W ≠ I` and the
//! result is wrong. Callers whose samples change mass properties use
//! [`super::lanes::solve_lanes`] with a per-lane [`super::lanes::MassLanes`] instead.
//!
//! # Layout and units
//! As in [`super::lanes`]: `A` packed upper triangle per lane ([`KLanes`]), results in
//! [`GenEigenLanes`] (`λ` rad²/s² ascending, modes `M`-normalised, vehicle
//! coordinates). The eigenvalue order and sorting network are those of the other
//! kernels. Nothing here allocates.

// Index loops mirror the subscripts of the equations.
#![allow(clippy::needless_range_loop)]

use super::kernel::{self, packed_index};
use super::lanes::{Backend, GenEigenLanes, KLanes, Lane, LANES};
use super::GenEigen6;
use crate::simd::Avx2Fma;
#[cfg(target_arch = "x86_64")]
use crate::simd::F64x8;
use nalgebra::{ArrayStorage, Matrix6, Vector6};

/// An `M`-orthonormal basis `W` (the nominal modes), broadcast to every lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalBasis {
    /// `w[c][i]`: component `i` (vehicle coordinates) of basis vector `c`.
    w: [[f64; 6]; 6],
    /// The same, one copy per lane.
    lanes: [[Lane; 6]; 6],
}

impl ModalBasis {
    /// Basis from mode shapes as columns (`Φᵀ M Φ = I` for the mass matrix every later
    /// solve uses), e.g. [`GenEigen6::modes`] of the nominal design.
    pub fn new(modes: &Matrix6<f64>) -> Self {
        let w: [[f64; 6]; 6] = std::array::from_fn(|c| std::array::from_fn(|i| modes[(i, c)]));
        let lanes = std::array::from_fn(|c| std::array::from_fn(|i| [w[c][i]; LANES]));
        Self { w, lanes }
    }

    /// `h = Wᵀ g` (participation of a load or spring direction `g` in each basis mode).
    pub fn project_vector(&self, g: &Vector6<f64>) -> [f64; 6] {
        std::array::from_fn(|c| (0..6).map(|i| self.w[c][i] * g[i]).sum())
    }

    /// Packed upper triangle of `A = Wᵀ K W` (all of `K` read; `K` symmetric).
    pub fn project(&self, k: &Matrix6<f64>) -> [f64; 21] {
        // KW columns: (K w_c)
        let mut kw = [[0.0; 6]; 6];
        for c in 0..6 {
            for i in 0..6 {
                let mut s = 0.0;
                for l in 0..6 {
                    s += k[(i, l)] * self.w[c][l];
                }
                kw[c][i] = s;
            }
        }
        let mut a = [0.0; 21];
        for p in 0..6 {
            for q in p..6 {
                a[packed_index(p, q)] = (0..6).map(|i| self.w[p][i] * kw[q][i]).sum();
            }
        }
        a
    }

    /// Scalar solve of `K φ = λ M φ` through the basis (see the module docs).
    pub fn solve(&self, k: &Matrix6<f64>) -> GenEigen6 {
        let a = self.project(k);
        let (values, phi) = kernel::solve_in_basis::<f64, true>((), &self.w, &a);
        GenEigen6 {
            eigenvalues: Vector6::from_column_slice(&values),
            modes: Matrix6::from_data(ArrayStorage(phi)),
        }
    }
}

#[cfg(target_arch = "x86_64")]
// `unsafe fn` (not a safe `#[target_feature]` fn): the crate's MSRV is 1.85.
// Safety: none beyond the token's (it proves the CPU has avx2 and fma).
#[target_feature(enable = "avx2,fma")]
unsafe fn kernel_avx2(tok: Avx2Fma, basis: &ModalBasis, a: &KLanes, out: &mut GenEigenLanes) {
    type V = F64x8;
    let w: [[V; 6]; 6] =
        std::array::from_fn(|c| std::array::from_fn(|i| V::load(tok, &basis.lanes[c][i])));
    let aa: [V; 21] = std::array::from_fn(|p| V::load(tok, &a[p]));
    let (values, phi) = kernel::solve_in_basis::<V, true>(tok, &w, &aa);
    for j in 0..6 {
        values[j].store(&mut out.eigenvalues[j]);
        for i in 0..6 {
            phi[j][i].store(&mut out.modes[j][i]);
        }
    }
}

/// Portable build: lane by lane through the scalar kernel.
fn kernel_portable(basis: &ModalBasis, a: &KLanes, out: &mut GenEigenLanes) {
    for lane in 0..LANES {
        let aa: [f64; 21] = std::array::from_fn(|p| a[p][lane]);
        let (values, phi) = kernel::solve_in_basis::<f64, true>((), &basis.w, &aa);
        for j in 0..6 {
            out.eigenvalues[j][lane] = values[j];
            for i in 0..6 {
                out.modes[j][i][lane] = phi[j][i];
            }
        }
    }
}

/// Solve [`LANES`] problems `A y = λ y`, `φ = W y` at once, `a` packed `Wᵀ K W` per lane
/// (fastest backend of this CPU). All lanes must share the basis's mass matrix.
pub fn solve_lanes_in_basis(basis: &ModalBasis, a: &KLanes, out: &mut GenEigenLanes) {
    solve_lanes_in_basis_with(super::lanes::cached_backend(), basis, a, out)
}

/// [`solve_lanes_in_basis`] on a chosen backend. Panics if the CPU does not support it.
pub fn solve_lanes_in_basis_with(
    backend: Backend,
    basis: &ModalBasis,
    a: &KLanes,
    out: &mut GenEigenLanes,
) {
    match backend {
        Backend::Portable => kernel_portable(basis, a, out),
        Backend::Avx2 => {
            let tok = backend.avx2_token();
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `tok` proves the CPU supports avx2 and fma.
            unsafe {
                kernel_avx2(tok, basis, a, out)
            }
            #[cfg(not(target_arch = "x86_64"))]
            {
                let _ = tok; // never made: no AVX2 outside x86-64
                unreachable!()
            }
        }
    }
}

/// `a[p][lane] += Σ_s weights[s][lane] · terms[s][p]`: the per-lane sum of fixed
/// packed matrices with per-lane weights (in a tolerance sweep, `A = Σ_s k_s h_s h_sᵀ`
/// with each lane's spring rates `k_s`). AVX2 + FMA when the CPU has them.
/// Panics if `weights` and `terms` differ in length.
pub fn accumulate_terms(a: &mut KLanes, weights: &[Lane], terms: &[[f64; 21]]) {
    assert_eq!(
        weights.len(),
        terms.len(),
        "accumulate_terms: lengths differ"
    );
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = Avx2Fma::detect() {
        // SAFETY: `tok` proves the CPU supports avx2 and fma.
        unsafe { accumulate_terms_avx2(tok, a, weights, terms) };
        return;
    }
    accumulate_terms_portable(a, weights, terms);
}

#[inline(always)]
fn accumulate_terms_portable(a: &mut KLanes, weights: &[Lane], terms: &[[f64; 21]]) {
    for (w, t) in weights.iter().zip(terms) {
        for (ap, &tp) in a.iter_mut().zip(t) {
            for (x, &wl) in ap.iter_mut().zip(w) {
                *x += wl * tp;
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
// Safety: none beyond the token's (it proves avx2 and fma). The same loop as the
// portable one, compiled for AVX2 (LLVM vectorizes the lane loop to 256-bit FMAs).
#[target_feature(enable = "avx2,fma")]
unsafe fn accumulate_terms_avx2(_: Avx2Fma, a: &mut KLanes, weights: &[Lane], terms: &[[f64; 21]]) {
    for (w, t) in weights.iter().zip(terms) {
        for (ap, &tp) in a.iter_mut().zip(t) {
            for (x, &wl) in ap.iter_mut().zip(w) {
                *x = wl.mul_add(tp, *x);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen6::lanes::{pack_lane, solve_lanes, MassLanes};
    use crate::eigen6::MassFactor6;

    /// A thesis-like pencil: the thesis mass matrix and its layout's K.
    fn nominal() -> (Matrix6<f64>, Matrix6<f64>) {
        let p = crate::problem::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/thesis.toml"
        )))
        .unwrap();
        (p.mass_matrix(), p.stiffness_matrix())
    }

    /// `K` scaled entry-wise by a deterministic symmetric perturbation of size `eps`.
    fn perturbed(k: &Matrix6<f64>, eps: f64, seed: usize) -> Matrix6<f64> {
        let mut p = *k;
        for i in 0..6 {
            for j in 0..=i {
                let x = (((i * 7 + j * 13 + seed * 31) % 17) as f64 / 8.0 - 1.0) * eps;
                p[(i, j)] *= 1.0 + x;
                p[(j, i)] = p[(i, j)];
            }
        }
        // keep it positive definite: add a small multiple of the diagonal
        for i in 0..6 {
            p[(i, i)] *= 1.0 + 2.0 * eps;
        }
        p
    }

    #[test]
    fn basis_solve_recomposes_the_pencil_and_matches_the_cholesky_path() {
        let (m, k0) = nominal();
        let f = MassFactor6::new(&m).unwrap();
        let basis = ModalBasis::new(&f.solve(&k0).modes);
        for (seed, eps) in [(0, 0.0), (1, 0.05), (2, 0.15), (3, 0.6)] {
            let k = perturbed(&k0, eps, seed);
            let g = basis.solve(&k);
            let r = f.solve(&k);
            let scale = r.eigenvalues.amax();
            for j in 0..6 {
                assert!(
                    (g.eigenvalues[j] - r.eigenvalues[j]).abs() < 1e-12 * scale,
                    "eps {eps} mode {j}: {} vs {}",
                    g.eigenvalues[j],
                    r.eigenvalues[j]
                );
            }
            // ΦᵀMΦ = I and ΦᵀKΦ = Λ recompose the input pencil.
            let phi = g.modes;
            let ortho = phi.transpose() * m * phi - Matrix6::identity();
            assert!(
                ortho.amax() < 1e-12,
                "eps {eps}: |ΦᵀMΦ − I| = {}",
                ortho.amax()
            );
            let diag = phi.transpose() * k * phi - Matrix6::from_diagonal(&g.eigenvalues);
            assert!(diag.amax() < 1e-11 * scale, "eps {eps}: {}", diag.amax());
        }
    }

    #[test]
    fn accumulated_terms_equal_the_weighted_sum() {
        let terms: Vec<[f64; 21]> = (0..5)
            .map(|s| std::array::from_fn(|p| (s * 21 + p) as f64 * 0.37 - 3.0))
            .collect();
        let weights: Vec<Lane> = (0..5)
            .map(|s| std::array::from_fn(|l| 1.0 + (s * LANES + l) as f64 * 0.01))
            .collect();
        let mut a: KLanes = [[1.5; LANES]; 21];
        accumulate_terms(&mut a, &weights, &terms);
        for p in 0..21 {
            for l in 0..LANES {
                let want = 1.5 + (0..5).map(|s| weights[s][l] * terms[s][p]).sum::<f64>();
                assert!((a[p][l] - want).abs() < 1e-12 * want.abs().max(1.0));
            }
        }
    }

    #[test]
    fn lanes_equal_the_scalar_basis_solve_on_every_backend() {
        let (m, k0) = nominal();
        let f = MassFactor6::new(&m).unwrap();
        let basis = ModalBasis::new(&f.solve(&k0).modes);
        let mut a: KLanes = [[0.0; LANES]; 21];
        let mut kl: KLanes = [[0.0; LANES]; 21];
        let ks: Vec<Matrix6<f64>> = (0..LANES).map(|l| perturbed(&k0, 0.1, l)).collect();
        for (lane, k) in ks.iter().enumerate() {
            let p = basis.project(k);
            for i in 0..21 {
                a[i][lane] = p[i];
            }
            pack_lane(k, lane, &mut kl);
        }
        let mut reference = GenEigenLanes::default();
        solve_lanes(&MassLanes::splat(&f), &kl, &mut reference);
        for backend in [Backend::Portable, Backend::detect()] {
            let mut out = GenEigenLanes::default();
            solve_lanes_in_basis_with(backend, &basis, &a, &mut out);
            for (lane, k) in ks.iter().enumerate() {
                let s = basis.solve(k);
                let scale = s.eigenvalues.amax();
                for j in 0..6 {
                    let lam = out.eigenvalues[j][lane];
                    assert!((lam - s.eigenvalues[j]).abs() < 1e-12 * scale);
                    assert!((lam - reference.eigenvalues[j][lane]).abs() < 1e-12 * scale);
                    // same mode up to sign (sign follows the basis, not the sign rule)
                    let dot: f64 = (0..6)
                        .map(|i| out.modes[j][i][lane] * s.modes[(i, j)])
                        .sum();
                    let n: f64 = (0..6).map(|i| s.modes[(i, j)].powi(2)).sum();
                    assert!(
                        (dot.abs() / n - 1.0).abs() < 1e-9,
                        "{backend:?} lane {lane} mode {j}"
                    );
                }
            }
        }
    }
}
