//! The elastic centre of a mount layout.
//!
//! Moving the reference point from the CG to a point `c` (relative to the CG) changes the
//! coordinates by `q = T q_c`, `T = [[I, [c]×], [0, I]]`, and the coupling block to
//! `K_tr(c) = K_tr + K_tt [c]×`. The elastic centre is the point where the coupling
//! vanishes: `[c]× = −K_tt⁻¹ K_tr`. It exists only when `C = −K_tt⁻¹ K_tr` is
//! skew-symmetric; in general we report the least-squares point (the skew part of `C`)
//! and the relative size of the symmetric residual.

use nalgebra::{Matrix3, Matrix6, Vector3};
use serde::Serialize;

/// Relative residual below which the elastic centre is said to exist.
pub const EXISTS_TOLERANCE: f64 = 1e-6;

/// Elastic centre, or its least-squares approximation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElasticCentre {
    /// Whether translation and rotation decouple exactly at some point.
    pub exists: bool,
    /// The (least-squares) point in vehicle axes, m (absolute, not relative to the CG).
    pub position_m: [f64; 3],
    /// `‖sym(C)‖ / ‖C‖`: 0 when the centre exists.
    pub residual: f64,
}

/// Compute the elastic centre of `k` (assembled about `cg`).
pub fn elastic_centre(k: &Matrix6<f64>, cg: &Vector3<f64>) -> Option<ElasticCentre> {
    let ktt = k.fixed_view::<3, 3>(0, 0).into_owned();
    let ktr = k.fixed_view::<3, 3>(0, 3).into_owned();
    let c: Matrix3<f64> = -(ktt.cholesky()?.solve(&ktr));
    let skew = (c - c.transpose()) * 0.5;
    let sym = (c + c.transpose()) * 0.5;
    let norm = c.norm();
    let residual = if norm > 0.0 { sym.norm() / norm } else { 0.0 };
    // [c]× = [[0, −cz, cy], [cz, 0, −cx], [−cy, cx, 0]].
    let r = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
    let p = cg + r;
    Some(ElasticCentre {
        exists: residual <= EXISTS_TOLERANCE,
        position_m: [p.x, p.y, p.z],
        residual,
    })
}
