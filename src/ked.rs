//! Kinetic-energy distribution (KED) of the modes.
//!
//! For mode `j` and coordinate `k` (pms-model.md, "Derived quantities"):
//! `E_kj = 100 · φ_kj · (M φ_j)_k / (φ_jᵀ M φ_j)` percent. Each column sums to exactly 100;
//! with products of inertia an entry can be slightly negative. The table depends on the
//! frame the coordinates are written in ([`crate::frames`]): with `T = blockdiag(Qᵀ, Qᵀ)`,
//! `φ' = T φ` and `M' = T M Tᵀ`. Rows are coordinates, columns are modes.

use crate::frames::{Frame, FrameKind, COORDINATE_NAMES};
use nalgebra::{Matrix3, Matrix6};
use serde::Serialize;

/// A KED table in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KineticEnergy {
    /// The frame.
    pub frame: Frame,
    /// `percent[(k, j)]`: share of mode `j`'s kinetic energy in coordinate `k`, %.
    pub percent: Matrix6<f64>,
}

/// Apply `T = blockdiag(Qᵀ, Qᵀ)` to the rows of a 6-row matrix.
#[inline]
fn rotate_rows(q: &Matrix3<f64>, a: &Matrix6<f64>) -> Matrix6<f64> {
    let qt = q.transpose();
    let mut out = Matrix6::zeros();
    for blk in [0, 3] {
        let rows = qt * a.fixed_view::<3, 6>(blk, 0);
        out.fixed_view_mut::<3, 6>(blk, 0).copy_from(&rows);
    }
    out
}

/// The KED table, percent, of M-orthogonal `modes` in vehicle coordinates. Allocation-free.
#[inline]
pub fn ked_percent(m: &Matrix6<f64>, modes: &Matrix6<f64>) -> Matrix6<f64> {
    ked_fractions(m, modes) * 100.0
}

/// The KED table as fractions (columns sum to 1): `E_ij = φ_ij (M φ_j)_i / φ_jᵀ M φ_j`.
/// Written over the column arrays (fixed trip counts, no bounds checks): it runs once
/// per sample in tolerance sweeps. Allocation-free.
#[inline]
pub fn ked_fractions(m: &Matrix6<f64>, modes: &Matrix6<f64>) -> Matrix6<f64> {
    let mc = &m.data.0; // column-major: m[(i, k)] = mc[k][i]
    let phi = &modes.data.0;
    // About the CG, M = blockdiag(M_tt, J) in any axes: then M φ needs half the products.
    let coupled = (0..3).any(|i| (3..6).any(|k| mc[k][i] != 0.0 || mc[i][k] != 0.0));
    let mut e = [[0.0; 6]; 6];
    for j in 0..6 {
        let mut mp = [0.0; 6];
        if coupled {
            for k in 0..6 {
                for i in 0..6 {
                    mp[i] += mc[k][i] * phi[j][k];
                }
            }
        } else {
            for blk in [0, 3] {
                for k in blk..blk + 3 {
                    for i in blk..blk + 3 {
                        mp[i] += mc[k][i] * phi[j][k];
                    }
                }
            }
        }
        let mut total = 0.0;
        for i in 0..6 {
            e[j][i] = phi[j][i] * mp[i];
            total += e[j][i];
        }
        let scale = 1.0 / total;
        for v in &mut e[j] {
            *v *= scale;
        }
    }
    Matrix6::from_data(nalgebra::ArrayStorage(e))
}

impl KineticEnergy {
    /// The KED of `modes` (vehicle coordinates, at the CG) in `frame`.
    pub fn new(m: &Matrix6<f64>, modes: &Matrix6<f64>, frame: Frame) -> KineticEnergy {
        let percent = if frame.kind == FrameKind::Vehicle {
            ked_percent(m, modes)
        } else {
            // M' = T M Tᵀ: rotate rows, then columns (via transpose of the row rotation).
            let tm = rotate_rows(&frame.axes, m);
            let m_rot = rotate_rows(&frame.axes, &tm.transpose());
            let phi_rot = rotate_rows(&frame.axes, modes);
            ked_percent(&m_rot, &phi_rot)
        };
        KineticEnergy { frame, percent }
    }

    /// Index of the coordinate with the largest share in mode `j`.
    pub fn dominant(&self, j: usize) -> usize {
        let c = self.percent.column(j);
        (0..6).max_by(|&a, &b| c[a].total_cmp(&c[b])).unwrap_or(0)
    }

    /// Largest share in mode `j`, %.
    pub fn max_percent(&self, j: usize) -> f64 {
        self.percent[(self.dominant(j), j)]
    }

    /// Serializable form.
    pub fn table(&self) -> KedTable {
        KedTable {
            frame: self.frame.kind,
            axes: [0, 1, 2].map(|a| {
                let c = self.frame.axes.column(a);
                [c[0], c[1], c[2]]
            }),
            coordinates: COORDINATE_NAMES,
            percent_by_mode: (0..6)
                .map(|j| [0, 1, 2, 3, 4, 5].map(|k| self.percent[(k, j)]))
                .collect(),
            dominant_by_mode: (0..6).map(|j| COORDINATE_NAMES[self.dominant(j)]).collect(),
        }
    }
}

/// JSON form of a KED table.
#[derive(Debug, Clone, Serialize)]
pub struct KedTable {
    /// Frame of the table.
    pub frame: FrameKind,
    /// The frame's x, y, z axes as unit vectors in vehicle coordinates.
    pub axes: [[f64; 3]; 3],
    /// Coordinate names in row order.
    pub coordinates: [&'static str; 6],
    /// For each mode (ascending frequency), the six shares in coordinate order, %.
    pub percent_by_mode: Vec<[f64; 6]>,
    /// For each mode, its dominant coordinate in this frame.
    pub dominant_by_mode: Vec<&'static str>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::EulerSequence;
    use approx::assert_relative_eq;
    use nalgebra::Vector6;

    #[test]
    fn columns_sum_to_100_in_every_frame() {
        let m = Matrix6::from_diagonal(&Vector6::new(150.0, 150.0, 150.0, 40.0, 13.0, 8.0));
        let modes = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 1.7 + 0.1 * j as f64);
        let q = EulerSequence::EulerZxz.matrix([0.3, 0.2, -0.5]);
        for frame in [
            Frame::vehicle(),
            Frame {
                kind: FrameKind::Principal,
                axes: q,
            },
        ] {
            let ke = KineticEnergy::new(&m, &modes, frame);
            for j in 0..6 {
                assert_relative_eq!(ke.percent.column(j).sum(), 100.0, epsilon = 1e-10);
            }
        }
    }

    #[test]
    fn block_diagonal_shortcut_equals_the_full_product() {
        // A mass matrix about the CG (blockdiag) and one about another point (coupled):
        // both paths against E_ij = φ_ij (Mφ_j)_i / φ_jᵀMφ_j by nalgebra products.
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).fill_diagonal(150.0);
        let j = nalgebra::Matrix3::new(40.0, 0.15, 0.7, 0.15, 13.0, 0.45, 0.7, 0.45, 8.0);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&j);
        let modes = Matrix6::from_fn(|i, k| ((i * 7 + k * 3) % 11) as f64 - 4.5);
        let mut coupled = m;
        coupled[(0, 4)] = 12.0;
        coupled[(4, 0)] = 12.0;
        for mm in [m, coupled] {
            let mp = mm * modes;
            let e = ked_fractions(&mm, &modes);
            for c in 0..6 {
                let total: f64 = (0..6).map(|i| modes[(i, c)] * mp[(i, c)]).sum();
                for i in 0..6 {
                    let want = modes[(i, c)] * mp[(i, c)] / total;
                    assert!((e[(i, c)] - want).abs() < 1e-13, "{i},{c}");
                }
            }
        }
    }

    #[test]
    fn pure_modes_give_100_percent() {
        let m = Matrix6::from_diagonal(&Vector6::new(2.0, 2.0, 2.0, 1.0, 1.0, 1.0));
        let ke = KineticEnergy::new(&m, &Matrix6::identity(), Frame::vehicle());
        assert_relative_eq!(ke.percent, Matrix6::identity() * 100.0, epsilon = 1e-12);
        assert_eq!(ke.dominant(4), 4);
    }
}
