//! Coordinate frames in which kinetic-energy tables are written.
//!
//! A frame is a proper rotation `Q` whose columns are its axes in vehicle coordinates.
//! Coordinates transform as `q' = T q` with `T = blockdiag(Qᵀ, Qᵀ)`, so `M' = T M Tᵀ`
//! and `φ' = T φ` (same origin, the CG).
//!
//! - **vehicle**: `Q = I`; labels x, y, z, rx, ry, rz.
//! - **principal**: the principal axes of inertia `J = Q diag(I₁, I₂, I₃) Qᵀ`, each axis
//!   assigned to the vehicle axis it is closest to (so "x" in the principal frame is the
//!   principal axis nearest vehicle x), signs chosen to point the same way, right-handed.
//! - **tra**: the roll axis is the torque roll axis, taking the role of the vehicle axis
//!   closest to the crank; the vertical role goes to the vertical made orthogonal to the
//!   TRA; the third axis completes a right-handed set.

use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};
use serde::Serialize;

/// Names of the six coordinates, in order.
pub const COORDINATE_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// Which frame a table is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameKind {
    /// Vehicle (problem) axes.
    Vehicle,
    /// Principal axes of inertia.
    Principal,
    /// Roll axis along the torque roll axis.
    Tra,
}

/// A named orthonormal frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Which frame.
    pub kind: FrameKind,
    /// Axes as columns, vehicle coordinates (a proper rotation).
    pub axes: Matrix3<f64>,
}

impl Frame {
    /// The vehicle frame.
    pub fn vehicle() -> Frame {
        Frame {
            kind: FrameKind::Vehicle,
            axes: Matrix3::identity(),
        }
    }

    /// Principal axes of the inertia tensor `j`, matched to the vehicle axes.
    /// Also returns the principal moments in the matched order (kg·m²).
    pub fn principal(j: &Matrix3<f64>) -> (Frame, Vector3<f64>) {
        let eig = SymmetricEigen::new(*j);
        // Choose the permutation of eigenvectors maximising alignment with x, y, z.
        const PERMS: [[usize; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let v = &eig.eigenvectors;
        let score = |p: &[usize; 3]| -> f64 { (0..3).map(|a| v[(a, p[a])].abs()).sum() };
        let best = PERMS
            .iter()
            .copied()
            .max_by(|a, b| score(a).total_cmp(&score(b)))
            .unwrap_or([0, 1, 2]);
        let mut q = Matrix3::zeros();
        let mut moments = Vector3::zeros();
        for a in 0..3 {
            let mut col = v.column(best[a]).into_owned();
            if col[a] < 0.0 {
                col = -col;
            }
            q.set_column(a, &col);
            moments[a] = eig.eigenvalues[best[a]];
        }
        if q.determinant() < 0.0 {
            // Keep it right-handed: flip the least aligned axis.
            let worst = (0..3)
                .min_by(|&a, &b| q[(a, a)].abs().total_cmp(&q[(b, b)].abs()))
                .unwrap_or(2);
            let c = -q.column(worst).into_owned();
            q.set_column(worst, &c);
        }
        (
            Frame {
                kind: FrameKind::Principal,
                axes: q,
            },
            moments,
        )
    }

    /// A frame whose roll axis is `tra`, given the problem's crank and vertical directions.
    pub fn tra(
        tra: &Unit<Vector3<f64>>,
        crank: &Unit<Vector3<f64>>,
        vertical: &Unit<Vector3<f64>>,
    ) -> Frame {
        let c = crank.iamax();
        let mut v = vertical.iamax();
        if v == c {
            v = (c + 1) % 3;
        }
        let t = 3 - c - v;
        let roll = if tra.dot(crank) < 0.0 {
            -tra.into_inner()
        } else {
            tra.into_inner()
        };
        let mut up = vertical.into_inner() - roll * roll.dot(vertical);
        if up.norm() < 1e-9 {
            // Degenerate: TRA vertical. Use any orthogonal direction.
            up = roll.cross(&Vector3::ith(t, 1.0));
        }
        let up = up.normalize();
        // Orient so the roles sit where the vehicle axes do: role c = roll, v = up.
        let mut q = Matrix3::zeros();
        q.set_column(c, &roll);
        q.set_column(v, &up);
        let cyclic = (c + 1) % 3 == v;
        let third = if cyclic {
            roll.cross(&up)
        } else {
            up.cross(&roll)
        };
        q.set_column(t, &third);
        Frame {
            kind: FrameKind::Tra,
            axes: q,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn principal_frame_diagonalises_and_is_proper() {
        let j = Matrix3::new(40.0, -0.15, -0.7, -0.15, 13.0, -0.45, -0.7, -0.45, 8.0);
        let (f, mom) = Frame::principal(&j);
        let d = f.axes.transpose() * j * f.axes;
        assert_relative_eq!(d, Matrix3::from_diagonal(&mom), epsilon = 1e-12);
        assert_relative_eq!(f.axes.determinant(), 1.0, epsilon = 1e-12);
        // Nearly diagonal J: frame axes stay near the vehicle axes.
        for a in 0..3 {
            assert!(f.axes[(a, a)] > 0.99);
        }
    }

    #[test]
    fn tra_frame_roll_is_tra_and_right_handed() {
        let tra = Unit::new_normalize(Vector3::new(0.98, 0.1, -0.05));
        let f = Frame::tra(&tra, &Vector3::x_axis(), &Vector3::y_axis());
        assert_relative_eq!(
            f.axes.column(0).into_owned(),
            tra.into_inner(),
            epsilon = 1e-15
        );
        assert_relative_eq!(f.axes.determinant(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(
            f.axes.transpose() * f.axes,
            Matrix3::identity(),
            epsilon = 1e-12
        );
        assert!(f.axes[(1, 1)] > 0.99);
    }
}
