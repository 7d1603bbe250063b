//! Rigid links and point springs: coupling a frame node (or a rigid body) to another
//! point. A point at offset `d` from a reference with translations `u` and small
//! rotations `θ` moves by `u + θ × d = T(d) q`, `T(d) = [I₃ | −[d]×]`; a 3×3 spring `K`
//! between points `a` and `b` adds `[T_aᵀ; −T_bᵀ] K [T_a, −T_b]` (N/m, global axes).

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};

/// 3×6 rigid-link matrix `T(d) = [I₃ | −[d]×]`: a point at offset `d` (m) from a
/// reference with translations `u` and small rotations `θ` moves by `u + θ × d = T q`.
pub fn rigid_link(d: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    let mut t = SMatrix::<f64, 3, 6>::zeros();
    t.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    // −[d]× : θ × d = −d × θ
    let skew = Matrix3::new(0.0, -d.z, d.y, d.z, 0.0, -d.x, -d.y, d.x, 0.0);
    t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew));
    t
}

/// The motion of one point as `u_p = T q` over (up to) six system DOFs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLink {
    /// System DOF index of each column of `t`; `None` for held (or ground) columns.
    pub dofs: [Option<usize>; 6],
    /// 3×6 matrix from those DOFs to the point's displacement (m per m or rad).
    pub t: SMatrix<f64, 3, 6>,
}

impl PointLink {
    /// A point fixed to ground (no DOFs).
    pub fn ground() -> Self {
        PointLink {
            dofs: [None; 6],
            t: SMatrix::zeros(),
        }
    }

    /// A point at offset `r` (m) from a rigid body's reference (CG) whose six
    /// coordinates `x, y, z, rx, ry, rz` are system DOFs `first .. first + 6`:
    /// `B(r) = [I | −[r]×]`.
    pub fn rigid_body(first: usize, r: &Vector3<f64>) -> Self {
        PointLink {
            dofs: std::array::from_fn(|i| Some(first + i)),
            t: rigid_link(r),
        }
    }

    /// The point's displacement `T q` (m) for the system displacement vector `v` (held
    /// columns contribute nothing).
    pub fn displacement(&self, v: &[f64]) -> Vector3<f64> {
        let q = nalgebra::Vector6::from_fn(|c, _| self.dofs[c].map_or(0.0, |g| v[g]));
        self.t * q
    }
}

/// Adds a 3×3 spring `k` (N/m, global axes, symmetric) between points `a` and `b` to the
/// system stiffness: `½ (T_a q_a − T_b q_b)ᵀ k (T_a q_a − T_b q_b)`, i.e. the blocks of
/// `[T_aᵀ; −T_bᵀ] k [T_a, −T_b]`. Held DOFs (`None`) are skipped.
pub fn add_point_spring(
    stiffness: &mut DMatrix<f64>,
    a: &PointLink,
    b: &PointLink,
    k: &Matrix3<f64>,
) {
    let sides = [(a, 1.0), (b, -1.0)];
    for (p, sp) in sides {
        for (q, sq) in sides {
            let block = p.t.transpose() * k * q.t * (sp * sq);
            for i in 0..6 {
                let Some(gi) = p.dofs[i] else { continue };
                for j in 0..6 {
                    let Some(gj) = q.dofs[j] else { continue };
                    stiffness[(gi, gj)] += block[(i, j)];
                }
            }
        }
    }
}
