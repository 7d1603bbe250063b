//! The modal solve: `K φ = λ M φ` for the 6-DOF rigid body.
//!
//! Method: Cholesky `M = L Lᵀ` (once per mass matrix), reduce to the standard symmetric
//! problem `A y = λ y` with `A = L⁻¹ K L⁻ᵀ`, solve it by cyclic Jacobi
//! ([`crate::eigen6`], allocation-free, ~0.8 µs), and recover `φ = L⁻ᵀ y`, so that
//! `Φᵀ M Φ = I` (M-normalised shapes) and `Φᵀ K Φ = diag(λ)`.
//! Frequencies `f = √λ / 2π` Hz; modes are sorted ascending. Each shape's sign is fixed so
//! that its component with the largest kinetic-energy share is positive (reproducible
//! output whatever the solver's sign choice).

use crate::eigen6::MassFactor6;
use crate::error::SolveError;
use nalgebra::{Matrix6, Vector6};

/// Six modes of the mounted powertrain, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalResult {
    /// Eigenvalues `λ = ω²`, rad²/s², ascending.
    pub eigenvalues: Vector6<f64>,
    /// Natural frequencies `√λ / 2π`, Hz, ascending (negative round-off clamps to 0).
    pub frequencies_hz: Vector6<f64>,
    /// Mode shapes as columns, coordinates `[x, y, z, rx, ry, rz]` (m, rad) at the CG,
    /// vehicle axes, normalised so that `Φᵀ M Φ = I`.
    pub modes: Matrix6<f64>,
}

/// A mass matrix prepared for repeated modal solves (its Cholesky factor is computed once).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalSolver {
    mass: Matrix6<f64>,
    factor: MassFactor6,
}

impl ModalSolver {
    /// Prepare for mass matrix `m` (kg, kg·m²); fails if `m` is not positive definite.
    pub fn new(m: &Matrix6<f64>) -> Result<Self, SolveError> {
        let factor = MassFactor6::new(m).ok_or(SolveError::MassNotPositiveDefinite)?;
        Ok(Self { mass: *m, factor })
    }

    /// The mass matrix.
    pub fn mass(&self) -> &Matrix6<f64> {
        &self.mass
    }

    /// Solve `K φ = λ M φ` for a symmetric stiffness `k` (N/m, N·m/rad). Allocation-free.
    pub fn solve(&self, k: &Matrix6<f64>) -> ModalResult {
        let g = self.factor.solve(k);
        let mut modes = g.modes;
        fix_signs(&self.mass, &mut modes);
        ModalResult {
            eigenvalues: g.eigenvalues,
            frequencies_hz: g.frequencies_hz(),
            modes,
        }
    }
}

/// Flip each column so its largest kinetic-energy component is positive (the sign rule of
/// every reported shape).
pub fn fix_signs(m: &Matrix6<f64>, modes: &mut Matrix6<f64>) {
    for j in 0..6 {
        let phi = modes.column(j).into_owned();
        let mphi = m * phi;
        let mut best = 0;
        let mut best_e = f64::NEG_INFINITY;
        for k in 0..6 {
            let e = phi[k] * mphi[k];
            if e > best_e {
                best_e = e;
                best = k;
            }
        }
        if phi[best] < 0.0 {
            modes.set_column(j, &(-phi));
        }
    }
}

/// One-shot solve of `K φ = λ M φ`.
pub fn solve(m: &Matrix6<f64>, k: &Matrix6<f64>) -> Result<ModalResult, SolveError> {
    Ok(ModalSolver::new(m)?.solve(k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn spd(seed: u64) -> Matrix6<f64> {
        // Deterministic pseudo-random SPD matrix.
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let a = Matrix6::from_fn(|_, _| next());
        a * a.transpose() + Matrix6::identity() * 0.1
    }

    #[test]
    fn generalised_problem_is_solved() {
        let m = spd(1);
        let k = spd(2) * 1e5;
        let r = solve(&m, &k).unwrap();
        let phi = r.modes;
        assert_relative_eq!(
            phi.transpose() * m * phi,
            Matrix6::identity(),
            epsilon = 1e-10
        );
        for j in 0..6 {
            let res = k * phi.column(j) - m * phi.column(j) * r.eigenvalues[j];
            assert!(res.norm() <= 1e-9 * k.norm() * phi.column(j).norm());
        }
        for j in 1..6 {
            assert!(r.eigenvalues[j] >= r.eigenvalues[j - 1]);
        }
    }

    #[test]
    fn diagonal_case_matches_closed_form() {
        let m = Matrix6::from_diagonal(&Vector6::new(2.0, 2.0, 2.0, 0.5, 0.25, 1.0));
        let k = Matrix6::from_diagonal(&Vector6::new(8.0, 18.0, 32.0, 2.0, 4.0, 9.0));
        let r = solve(&m, &k).unwrap();
        let mut expected = [4.0, 9.0, 16.0, 4.0, 16.0, 9.0];
        expected.sort_by(f64::total_cmp);
        for j in 0..6 {
            assert_relative_eq!(r.eigenvalues[j], expected[j], epsilon = 1e-12);
        }
    }

    #[test]
    fn non_positive_mass_is_rejected() {
        let m = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, -1.0, 1.0, 1.0, 1.0));
        assert_eq!(
            ModalSolver::new(&m).unwrap_err(),
            SolveError::MassNotPositiveDefinite
        );
    }
}
