//! The torque roll axis (TRA).
//!
//! A free rigid body under a torque `T e` about the crank axis `e` starts to rotate with
//! angular acceleration `J⁻¹ T e` (Euler's equations linearised about rest), so the TRA
//! direction is `J⁻¹ e / |J⁻¹ e|` through the CG (Jeong & Singh 2000, eq. 4). TRA
//! decoupling asks that this direction be (the rotation axis of) one mode of the mounted
//! system. Here the mode "most like" the TRA is the one with the largest kinetic-energy
//! share in roll about the TRA (the TRA frame's roll coordinate), and the angle reported
//! is between the TRA and that mode's rotation vector `(rx, ry, rz)`.

use crate::frames::Frame;
use crate::ked::KineticEnergy;
use nalgebra::{Matrix3, Matrix6, Unit, Vector3};
use serde::Serialize;

/// The torque roll axis and how well a mode follows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorqueRollAxis {
    /// Unit direction in vehicle axes (pointing the same way as the crank axis).
    pub direction: [f64; 3],
    /// The crank axis used, unit vector.
    pub crank: [f64; 3],
    /// Angle between the TRA and the crank axis, degrees.
    pub angle_to_crank_deg: f64,
    /// Mode number (1-based, as `modes[].mode`) with the largest roll-about-TRA share.
    pub closest_mode: usize,
    /// That mode's frequency, Hz.
    pub closest_mode_frequency_hz: f64,
    /// Its kinetic-energy share in roll about the TRA, %.
    pub closest_mode_roll_percent: f64,
    /// Angle between the TRA and that mode's rotation vector, degrees (0–90).
    pub angle_to_mode_axis_deg: f64,
}

/// The TRA direction `J⁻¹ e`, normalised, with the sign of `e`.
pub fn tra_direction(j: &Matrix3<f64>, crank: &Unit<Vector3<f64>>) -> Unit<Vector3<f64>> {
    let d = j
        .cholesky()
        .map(|c| c.solve(&crank.into_inner()))
        .unwrap_or_else(|| crank.into_inner());
    Unit::new_normalize(if d.dot(crank) < 0.0 { -d } else { d })
}

/// Angle between two directions, ignoring sign, degrees in [0, 90].
pub fn axis_angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let c = (a.dot(b).abs() / (a.norm() * b.norm())).clamp(0.0, 1.0);
    c.acos().to_degrees()
}

impl TorqueRollAxis {
    /// Compute the TRA and match it to the modes.
    pub fn new(
        m: &Matrix6<f64>,
        modes: &Matrix6<f64>,
        frequencies_hz: &[f64; 6],
        crank: &Unit<Vector3<f64>>,
        vertical: &Unit<Vector3<f64>>,
    ) -> (TorqueRollAxis, Frame) {
        let j = m.fixed_view::<3, 3>(3, 3).into_owned();
        let dir = tra_direction(&j, crank);
        let frame = Frame::tra(&dir, crank, vertical);
        let ke = KineticEnergy::new(m, modes, frame);
        // The roll coordinate is the rotation about the frame axis that holds the TRA.
        let roll_row = 3 + crank.iamax();
        let closest = (0..6)
            .max_by(|&a, &b| ke.percent[(roll_row, a)].total_cmp(&ke.percent[(roll_row, b)]))
            .unwrap_or(0);
        let w = modes.fixed_view::<3, 1>(3, closest).into_owned();
        let tra = TorqueRollAxis {
            direction: [dir.x, dir.y, dir.z],
            crank: [crank.x, crank.y, crank.z],
            angle_to_crank_deg: axis_angle_deg(&dir, crank),
            closest_mode: closest + 1,
            closest_mode_frequency_hz: frequencies_hz[closest],
            closest_mode_roll_percent: ke.percent[(roll_row, closest)],
            angle_to_mode_axis_deg: axis_angle_deg(&dir, &w),
        };
        (tra, frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn principal_crank_gives_tra_along_crank() {
        let j = Matrix3::from_diagonal(&Vector3::new(10.0, 20.0, 30.0));
        let d = tra_direction(&j, &Vector3::x_axis());
        assert_relative_eq!(d.into_inner(), Vector3::x(), epsilon = 1e-15);
    }

    #[test]
    fn tra_is_j_inverse_e() {
        let j = Matrix3::new(4.0, -0.5, 0.2, -0.5, 3.0, 0.1, 0.2, 0.1, 2.0);
        let e = Unit::new_normalize(Vector3::new(1.0, 0.2, 0.0));
        let d = tra_direction(&j, &e);
        // J d must be parallel to e: the torque that produces rotation d is along e.
        let jd = j * d.into_inner();
        assert!(jd.cross(&e).norm() < 1e-12 * jd.norm());
        assert!(d.dot(&e) > 0.0);
    }
}
