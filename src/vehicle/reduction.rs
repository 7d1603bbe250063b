//! Rigid-body / flexible coordinate split for a floating stiff substructure.
//!
//! A free-floating frame has a stiffness `K_f` whose null space is its six rigid-body
//! motions `R` (n × 6). Assembled in floating point, `K_f R` is not exactly zero: its
//! round-off, ≈ ε‖K_f‖, acts like spurious springs on the rigid motions. When the frame
//! is very stiff compared to what holds it (suspension, mounts: `k_s`), the soft modes
//! then carry a relative error ≈ c·ε‖K_f‖/k_s, whatever the eigen reduction (measured on
//! the example frame on its suspension: ≈ 2.5e-4 at E × 10⁶).
//!
//! The split removes that round-off by construction. With the six DOFs of one node of
//! the substructure as reference (`r`, a statically determinate support) and `S` the
//! selection of all other DOFs, the coordinates `u = R a + S w` (`T = [R | S]`) give
//!
//! ```text
//! Tᵀ K_f T = [0 0; 0 K_f[s, s]]      (exact zeros: R spans the null space of K_f;
//!                                       K_f[s, s] is a plain sub-matrix)
//! K' = Tᵀ K_f T + Tᵀ K_rest T,  M' = Tᵀ M T,   K' x = λ M' x,   u = T x,
//! ```
//!
//! where `K_rest` holds everything that is not the floating substructure's own
//! stiffness (springs, mounts, tyres, other bodies). `T` is a congruence, so the
//! eigenvalues are unchanged and `x` M'-normalised gives `u` M-normalised.
//! Use with the inverted formulation of [`super::eigen`].

use nalgebra::DMatrix;
use thiserror::Error;

/// Why a split cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReductionError {
    /// The rigid basis is not n × 6 or a reference DOF is out of range or repeated.
    #[error("rigid basis must be {n}×6 with six distinct reference DOFs below {n}")]
    Shape {
        /// System size.
        n: usize,
    },
    /// The rigid basis restricted to the reference DOFs is singular.
    #[error("the reference DOFs do not fix the rigid-body motions (singular 6×6 block)")]
    SingularReference,
}

/// Coordinates `u = R a + S w` separating a floating substructure's rigid motions.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodySplit {
    basis: DMatrix<f64>,
    keep: Vec<usize>,
}

impl RigidBodySplit {
    /// `basis`: n × 6 rigid-body motions of the substructure (zero on other DOFs);
    /// `reference`: six system DOFs (e.g. all six of one substructure node) on which
    /// the basis is non-singular.
    pub fn new(basis: DMatrix<f64>, reference: [usize; 6]) -> Result<Self, ReductionError> {
        let n = basis.nrows();
        let mut sorted = reference;
        sorted.sort_unstable();
        if basis.ncols() != 6
            || sorted.iter().any(|&r| r >= n)
            || sorted.windows(2).any(|w| w[0] == w[1])
        {
            return Err(ReductionError::Shape { n });
        }
        let block = DMatrix::from_fn(6, 6, |i, j| basis[(reference[i], j)]);
        let svd = block.svd(false, false);
        let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
        if smin.is_nan() || smin <= 1e-12 * smax {
            return Err(ReductionError::SingularReference);
        }
        let keep = (0..n).filter(|i| !reference.contains(i)).collect();
        Ok(RigidBodySplit { basis, keep })
    }

    /// System size n.
    pub fn size(&self) -> usize {
        self.basis.nrows()
    }

    /// `Tᵀ A T` for a full symmetric `A` (n × n), written into `out`.
    fn congruence(&self, a: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        let r = &self.basis;
        let ar = a * r; // n × 6
        let rar = r.transpose() * &ar; // 6 × 6
        for i in 0..6 {
            for j in 0..6 {
                out[(i, j)] += rar[(i, j)];
            }
            for (c, &kc) in self.keep.iter().enumerate() {
                out[(i, 6 + c)] += ar[(kc, i)];
                out[(6 + c, i)] += ar[(kc, i)];
            }
        }
        for (c, &kc) in self.keep.iter().enumerate() {
            for (rr, &kr) in self.keep.iter().enumerate() {
                out[(6 + rr, 6 + c)] += a[(kr, kc)];
            }
        }
    }

    /// Transformed pencil: `K' = [0 0; 0 K_f[s,s]] + Tᵀ K_rest T`, `M' = Tᵀ M T`.
    pub fn transform(
        &self,
        k_floating: &DMatrix<f64>,
        k_rest: &DMatrix<f64>,
        m: &DMatrix<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.size();
        let mut k = DMatrix::zeros(n, n);
        for (c, &kc) in self.keep.iter().enumerate() {
            for (r, &kr) in self.keep.iter().enumerate() {
                k[(6 + r, 6 + c)] = k_floating[(kr, kc)];
            }
        }
        self.congruence(k_rest, &mut k);
        let mut mm = DMatrix::zeros(n, n);
        self.congruence(m, &mut mm);
        (k, mm)
    }

    /// Back to system DOFs: `u = T x` for each column of `x`.
    pub fn expand(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let mut u = &self.basis * x.rows(0, 6);
        for (r, &kr) in self.keep.iter().enumerate() {
            for c in 0..x.ncols() {
                u[(kr, c)] += x[(6 + r, c)];
            }
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three masses on a line, joined by a very stiff pair of springs (the floating
    /// substructure, rigid motion = common translation) and held by a soft spring to
    /// ground at mass 0: the soft mode is k_s / Σm up to O(k_s/k_f).
    #[test]
    fn floating_chain_soft_mode() {
        let (kf, ks) = (1e12, 1.0);
        let mut k_f = DMatrix::zeros(3, 3);
        for (a, b) in [(0, 1), (1, 2)] {
            k_f[(a, a)] += kf;
            k_f[(b, b)] += kf;
            k_f[(a, b)] -= kf;
            k_f[(b, a)] -= kf;
        }
        let mut k_rest = DMatrix::zeros(3, 3);
        k_rest[(0, 0)] = ks;
        let m = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 2.0, 3.0]));
        // The split wants six rigid columns: the chain has one (common translation);
        // five extra independent DOFs (unit mass, grounded springs) supply the others.
        let n = 8;
        let mut basis = DMatrix::zeros(n, 6);
        for i in 0..3 {
            basis[(i, 0)] = 1.0;
        }
        // reference DOFs 0, 3..8: the basis block there is the identity
        for c in 1..6 {
            basis[(2 + c, c)] = 1.0;
        }
        let mut kfb = DMatrix::zeros(n, n);
        kfb.view_mut((0, 0), (3, 3)).copy_from(&k_f);
        let mut krb = DMatrix::zeros(n, n);
        krb.view_mut((0, 0), (3, 3)).copy_from(&k_rest);
        let mut mb = DMatrix::identity(n, n);
        mb.view_mut((0, 0), (3, 3)).copy_from(&m);
        for i in 3..n {
            krb[(i, i)] = 10.0 * i as f64;
        }
        let split = RigidBodySplit::new(basis, [0, 3, 4, 5, 6, 7]).unwrap();
        let (k2, m2) = split.transform(&kfb, &krb, &mb);
        let modes = super::super::eigen::solve_generalized(&k2, &m2, &Default::default()).unwrap();
        // closed form of the soft mode to first order in ks/kf is ks/6; exact value
        // from the 3×3 problem solved with the split is within ks/kf of it
        let soft = modes.eigenvalues[0];
        assert!((soft - ks / 6.0).abs() < 1e-9 * ks, "{soft}");
        let u = split.expand(&modes.shapes);
        let g = u.transpose() * &mb * &u;
        assert!((g - DMatrix::identity(n, n)).abs().max() < 1e-6);
        let e = RigidBodySplit::new(DMatrix::zeros(n, 6), [0, 1, 2, 3, 4, 5]);
        assert_eq!(e.unwrap_err(), ReductionError::SingularReference);
    }
}
