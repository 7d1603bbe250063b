//! Rotations, cross-product matrices and signed axes.
//!
//! Conventions (see `shared/pms-model.md`):
//! - A mount's orientation is a rotation matrix `R` whose **columns are the mount's local
//!   axes u, v, w written in vehicle (global) coordinates**.
//! - Euler sequences are intrinsic and compose left to right: `euler_zxz = [a, b, c]` gives
//!   `R = Rz(a)·Rx(b)·Rz(c)` (the thesis's Table 5 convention); the Tait–Bryan sequences
//!   `euler_zyx = [a, b, c]` give `R = Rz(a)·Ry(b)·Rx(c)` (yaw–pitch–roll) and
//!   `euler_xyz = [a, b, c]` give `R = Rx(a)·Ry(b)·Rz(c)`.
//! - `Rx(t) = [[1,0,0],[0,cos t,−sin t],[0,sin t,cos t]]` (right-handed, active).
//! - `[r]×` is the cross-product matrix: `[r]× a = r × a`.

use nalgebra::{Matrix3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// The cross-product matrix `[r]×`, with `[r]× a = r × a`.
#[inline]
pub fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// Rotation about x by `t` radians.
pub fn rot_x(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `t` radians.
pub fn rot_y(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `t` radians.
pub fn rot_z(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// An Euler-angle sequence (intrinsic, composed left to right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EulerSequence {
    /// Proper Euler Z-X-Z: `R = Rz(a)·Rx(b)·Rz(c)` (thesis Table 5).
    EulerZxz,
    /// Tait–Bryan Z-Y-X (yaw, pitch, roll): `R = Rz(a)·Ry(b)·Rx(c)`.
    EulerZyx,
    /// Tait–Bryan X-Y-Z: `R = Rx(a)·Ry(b)·Rz(c)`.
    EulerXyz,
}

impl EulerSequence {
    /// Key name used in problem files.
    pub fn key(self) -> &'static str {
        match self {
            EulerSequence::EulerZxz => "euler_zxz",
            EulerSequence::EulerZyx => "euler_zyx",
            EulerSequence::EulerXyz => "euler_xyz",
        }
    }

    /// The rotation matrix for angles `[a, b, c]` in radians.
    ///
    /// Written out in closed form (the products expanded), since the optimizer
    /// evaluates it for every free mount of every design.
    #[inline]
    pub fn matrix(self, a: [f64; 3]) -> Matrix3<f64> {
        let (s1, c1) = a[0].sin_cos();
        let (s2, c2) = a[1].sin_cos();
        let (s3, c3) = a[2].sin_cos();
        match self {
            // Rz(a)·Rx(b)·Rz(c)
            EulerSequence::EulerZxz => Matrix3::new(
                c1 * c3 - s1 * c2 * s3,
                -c1 * s3 - s1 * c2 * c3,
                s1 * s2,
                s1 * c3 + c1 * c2 * s3,
                -s1 * s3 + c1 * c2 * c3,
                -c1 * s2,
                s2 * s3,
                s2 * c3,
                c2,
            ),
            // Rz(a)·Ry(b)·Rx(c)
            EulerSequence::EulerZyx => Matrix3::new(
                c1 * c2,
                c1 * s2 * s3 - s1 * c3,
                c1 * s2 * c3 + s1 * s3,
                s1 * c2,
                s1 * s2 * s3 + c1 * c3,
                s1 * s2 * c3 - c1 * s3,
                -s2,
                c2 * s3,
                c2 * c3,
            ),
            // Rx(a)·Ry(b)·Rz(c)
            EulerSequence::EulerXyz => Matrix3::new(
                c2 * c3,
                -c2 * s3,
                s2,
                c1 * s3 + s1 * s2 * c3,
                c1 * c3 - s1 * s2 * s3,
                -s1 * c2,
                s1 * s3 - c1 * s2 * c3,
                s1 * c3 + c1 * s2 * s3,
                c1 * c2,
            ),
        }
    }

    /// Angles `[a, b, c]` (radians) reproducing the rotation `r` in this sequence.
    ///
    /// At gimbal lock (`sin b = 0` for Z-X-Z, `cos b = 0` for Tait–Bryan) the first angle
    /// is set to 0 and the whole remaining rotation goes to the third.
    pub fn angles(self, r: &Matrix3<f64>) -> [f64; 3] {
        const EPS: f64 = 1e-12;
        match self {
            EulerSequence::EulerZxz => {
                // R = [[c1c3 − s1c2s3, −c1s3 − s1c2c3, s1s2],
                //      [s1c3 + c1c2s3, −s1s3 + c1c2c3, −c1s2],
                //      [s2s3, s2c3, c2]]
                let b = r[(2, 2)].clamp(-1.0, 1.0).acos();
                if b.sin().abs() > EPS {
                    let a = r[(0, 2)].atan2(-r[(1, 2)]);
                    let c = r[(2, 0)].atan2(r[(2, 1)]);
                    [a, b, c]
                } else {
                    // Pure rotation about z by a + c (or a − c for b = π).
                    let c = r[(1, 0)].atan2(r[(0, 0)]);
                    if r[(2, 2)] > 0.0 {
                        [0.0, b, c]
                    } else {
                        [0.0, b, -c]
                    }
                }
            }
            EulerSequence::EulerZyx => {
                // R = Rz(a) Ry(b) Rx(c): R20 = −sin b.
                let b = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
                if b.cos().abs() > EPS {
                    let a = r[(1, 0)].atan2(r[(0, 0)]);
                    let c = r[(2, 1)].atan2(r[(2, 2)]);
                    [a, b, c]
                } else {
                    let c = (-r[(1, 2)]).atan2(r[(1, 1)]);
                    [0.0, b, c]
                }
            }
            EulerSequence::EulerXyz => {
                // R = Rx(a) Ry(b) Rz(c): R02 = sin b.
                let b = r[(0, 2)].clamp(-1.0, 1.0).asin();
                if b.cos().abs() > EPS {
                    let a = (-r[(1, 2)]).atan2(r[(2, 2)]);
                    let c = (-r[(0, 1)]).atan2(r[(0, 0)]);
                    [a, b, c]
                } else {
                    let c = r[(1, 0)].atan2(r[(1, 1)]);
                    [0.0, b, c]
                }
            }
        }
    }
}

/// Largest deviation of `rᵀr` from the identity (0 for an exact rotation).
pub fn orthonormality_error(r: &Matrix3<f64>) -> f64 {
    (r.transpose() * r - Matrix3::identity()).abs().max()
}

/// A signed coordinate axis or an arbitrary direction, as written in a problem file:
/// `"+y"`, `"-z"`, `"x"` or a vector `[0.0, 1.0, 0.0]`.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisSpec {
    /// A signed coordinate axis: index 0, 1, 2 for x, y, z and a sign of ±1.
    Named {
        /// 0, 1 or 2 for x, y or z.
        index: usize,
        /// +1.0 or −1.0.
        sign: f64,
    },
    /// A direction vector (normalised on validation; must not be zero).
    Vector([f64; 3]),
}

impl AxisSpec {
    /// The direction in global coordinates, normalised; `None` if the vector is zero or
    /// not finite.
    pub fn direction(&self) -> Option<Unit<Vector3<f64>>> {
        match *self {
            AxisSpec::Named { index, sign } => {
                let mut v = Vector3::zeros();
                v[index] = sign;
                Some(Unit::new_unchecked(v))
            }
            AxisSpec::Vector(a) => {
                let v = Vector3::from(a);
                if !v.iter().all(|x| x.is_finite()) || v.norm() < 1e-12 {
                    None
                } else {
                    Some(Unit::new_normalize(v))
                }
            }
        }
    }

    fn parse_name(s: &str) -> Option<AxisSpec> {
        let t = s.trim();
        let (sign, rest) = match t.as_bytes().first()? {
            b'+' => (1.0, &t[1..]),
            b'-' => (-1.0, &t[1..]),
            _ => (1.0, t),
        };
        let index = match rest.to_ascii_lowercase().as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return None,
        };
        Some(AxisSpec::Named { index, sign })
    }
}

impl Serialize for AxisSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            AxisSpec::Named { index, sign } => {
                let name = ["x", "y", "z"][index];
                let text = if sign > 0.0 {
                    format!("+{name}")
                } else {
                    format!("-{name}")
                };
                s.serialize_str(&text)
            }
            AxisSpec::Vector(v) => v.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for AxisSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = AxisSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a signed axis such as \"+y\" or \"-z\", or a 3-vector [x, y, z]")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<AxisSpec, E> {
                AxisSpec::parse_name(s).ok_or_else(|| {
                    E::custom(format!(
                        "invalid axis {s:?}: expected \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\" or a 3-vector"
                    ))
                })
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<AxisSpec, A::Error> {
                let mut v = [0.0; 3];
                for (i, slot) in v.iter_mut().enumerate() {
                    *slot = a
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                if a.next_element::<f64>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(4, &self));
                }
                Ok(AxisSpec::Vector(v))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn skew_is_cross_product() {
        let r = Vector3::new(0.3, -1.2, 2.5);
        let a = Vector3::new(-0.7, 0.4, 1.1);
        assert_relative_eq!(skew(&r) * a, r.cross(&a), epsilon = 1e-15);
    }

    #[test]
    fn euler_angles_round_trip() {
        let seqs = [
            EulerSequence::EulerZxz,
            EulerSequence::EulerZyx,
            EulerSequence::EulerXyz,
        ];
        for seq in seqs {
            for a in [[0.3, 0.7, -1.1], [-2.0, 1.2, 0.4], [0.0, -0.35, 0.0]] {
                let r = seq.matrix(a);
                assert!(orthonormality_error(&r) < 1e-14);
                assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-14);
                let back = seq.matrix(seq.angles(&r));
                assert_relative_eq!(back, r, epsilon = 1e-12);
            }
            // Gimbal lock still reproduces the matrix.
            let lock = match seq {
                EulerSequence::EulerZxz => [0.4, 0.0, 0.3],
                _ => [0.4, std::f64::consts::FRAC_PI_2, 0.3],
            };
            let r = seq.matrix(lock);
            assert_relative_eq!(seq.matrix(seq.angles(&r)), r, epsilon = 1e-9);
        }
    }

    #[test]
    fn closed_forms_equal_the_products_of_elementary_rotations() {
        for a in [
            [0.3, 0.7, -1.1],
            [-2.0, 1.2, 0.4],
            [0.0, -0.35, 0.0],
            [3.0, -2.5, 1.7],
        ] {
            let zxz = rot_z(a[0]) * rot_x(a[1]) * rot_z(a[2]);
            let zyx = rot_z(a[0]) * rot_y(a[1]) * rot_x(a[2]);
            let xyz = rot_x(a[0]) * rot_y(a[1]) * rot_z(a[2]);
            assert_relative_eq!(EulerSequence::EulerZxz.matrix(a), zxz, epsilon = 1e-15);
            assert_relative_eq!(EulerSequence::EulerZyx.matrix(a), zyx, epsilon = 1e-15);
            assert_relative_eq!(EulerSequence::EulerXyz.matrix(a), xyz, epsilon = 1e-15);
        }
    }

    #[test]
    fn zxz_thesis_front_mount_tilts_v_about_x() {
        // Front mount (0, −20, 0) deg: v = (0, cos20, −sin20).
        let r = EulerSequence::EulerZxz.matrix([0.0, (-20f64).to_radians(), 0.0]);
        let v = r.column(1);
        assert_relative_eq!(v[1], 20f64.to_radians().cos(), epsilon = 1e-15);
        assert_relative_eq!(v[2], -(20f64.to_radians().sin()), epsilon = 1e-15);
    }

    #[test]
    fn axis_spec_parses_names_and_vectors() {
        let a: AxisSpec = serde_json::from_str("\"-z\"").unwrap();
        assert_eq!(
            a.direction().unwrap().into_inner(),
            Vector3::new(0.0, 0.0, -1.0)
        );
        let b: AxisSpec = serde_json::from_str("[0, 2, 0]").unwrap();
        assert_eq!(
            b.direction().unwrap().into_inner(),
            Vector3::new(0.0, 1.0, 0.0)
        );
        assert!(serde_json::from_str::<AxisSpec>("\"+w\"").is_err());
        assert!(serde_json::from_str::<AxisSpec>("[1, 2]").is_err());
        assert!(AxisSpec::Vector([0.0; 3]).direction().is_none());
        assert_eq!(serde_json::to_string(&a).unwrap(), "\"-z\"");
    }
}
