//! Two-node 3-D Euler–Bernoulli beam element (12 DOF) with consistent mass.
//!
//! DOF order per node: `ux, uy, uz, θx, θy, θz` (m, rad); element vector
//! `[node i (6) | node j (6)]`.
//!
//! **Local axes.** `e1 = (x_j − x_i)/L` along the member; the orientation vector `up`
//! (the section's depth direction) is made orthogonal to `e1`:
//! `e2 = (up − (up·e1) e1)/|…|`, `e3 = e1 × e2`. The rotation `R` has rows `e1, e2, e3`
//! (`v_local = R v_global`) and the 12×12 transformation is `T = blockdiag(R, R, R, R)`;
//! `K = Tᵀ k T`, `M = Tᵀ m T`.
//!
//! **Stiffness** (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968, §5.6):
//! axial `EA/L`, torsion `GJ/L`, bending in the x–y plane (DOFs `v, θz`) with `E·Iz`,
//! bending in the x–z plane (DOFs `w, θy`) with `E·Iy`; `θz = +dv/dx`, `θy = −dw/dx`,
//! hence the sign pattern of the x–z block.
//!
//! **Consistent mass** (cubic Hermite bending, linear axial/torsion; same reference):
//! `m = ρ A L`; axial `m/6 [2 1; 1 2]`; bending `m/420 [156, 22L, 54, −13L; …]`;
//! torsion `ρ I_t L/6 [2 1; 1 2]`, where the torsional mass moment per length is
//! `ρ·Ip` (polar moment, the physical rotary inertia of the section about its axis;
//! the default, [`TorsionalMass::PolarMoment`]) or `ρ·J` ([`TorsionalMass::TorsionConstant`],
//! the convention of OpenSees' `elasticBeamColumn -cMass`). Rotary inertia of the
//! bending rotations and shear deformation (Timoshenko) are not included.
//!
//! Units: SI (N, m, kg, Pa).

use nalgebra::{Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::section::SectionProperties;

/// 12×12 element matrix.
pub type Matrix12 = SMatrix<f64, 12, 12>;

/// Which second moment sets the torsional mass moment per unit length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TorsionalMass {
    /// `ρ·Ip = ρ (Iy + Iz)`: the section's true rotary inertia (default).
    #[default]
    PolarMoment,
    /// `ρ·J`: the convention of OpenSees' `elasticBeamColumn -cMass`.
    TorsionConstant,
}

/// Why element geometry is invalid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BeamError {
    /// The two end nodes coincide (length below 1e-12 m).
    #[error("beam element has zero length")]
    ZeroLength,
    /// The orientation vector is zero or parallel to the member axis.
    #[error("orientation vector {up:?} is parallel to the member axis {axis:?}")]
    OrientationParallel {
        /// The orientation vector given.
        up: [f64; 3],
        /// Unit member axis.
        axis: [f64; 3],
    },
}

/// Local frame of an element: length (m) and rotation `R` (rows `e1, e2, e3`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Element length (m).
    pub length: f64,
    /// Rotation global → local (`v_local = R v_global`), rows `e1, e2, e3`.
    pub rotation: Matrix3<f64>,
}

/// Builds the local frame from end positions and the orientation ("up") vector.
pub fn local_frame(
    xi: &Vector3<f64>,
    xj: &Vector3<f64>,
    up: &Vector3<f64>,
) -> Result<LocalFrame, BeamError> {
    let d = xj - xi;
    let length = d.norm();
    if length.is_nan() || length <= 1e-12 {
        return Err(BeamError::ZeroLength);
    }
    let e1 = d / length;
    let upn = up.norm();
    let perp = up - e1 * up.dot(&e1);
    // Parallel (or zero) up: the component orthogonal to the axis vanishes.
    if upn.is_nan() || upn <= 0.0 || perp.norm() < 1e-8 * upn {
        return Err(BeamError::OrientationParallel {
            up: [up.x, up.y, up.z],
            axis: [e1.x, e1.y, e1.z],
        });
    }
    let e2 = perp.normalize();
    let e3 = e1.cross(&e2);
    let rotation = Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()]);
    Ok(LocalFrame { length, rotation })
}

/// 12×12 transformation `T = blockdiag(R, R, R, R)` (`u_local = T u_global`).
pub fn transformation(rotation: &Matrix3<f64>) -> Matrix12 {
    let mut t = Matrix12::zeros();
    for b in 0..4 {
        t.fixed_view_mut::<3, 3>(3 * b, 3 * b).copy_from(rotation);
    }
    t
}

/// Local stiffness matrix (N/m, N/rad, N·m/rad) for Young's modulus `e` and shear
/// modulus `g` (Pa), section `p`, length `l` (m).
pub fn local_stiffness(e: f64, g: f64, p: &SectionProperties, l: f64) -> Matrix12 {
    let mut k = Matrix12::zeros();
    let ea = e * p.area / l;
    let gj = g * p.j / l;
    let set = |k: &mut Matrix12, i: usize, j: usize, v: f64| {
        k[(i, j)] += v;
        if i != j {
            k[(j, i)] += v;
        }
    };
    set(&mut k, 0, 0, ea);
    set(&mut k, 6, 6, ea);
    set(&mut k, 0, 6, -ea);
    set(&mut k, 3, 3, gj);
    set(&mut k, 9, 9, gj);
    set(&mut k, 3, 9, -gj);
    let l2 = l * l;
    // x–y plane: DOFs (v1, θz1, v2, θz2) = (1, 5, 7, 11)
    let c = e * p.iz / (l2 * l);
    let dofs = [1, 5, 7, 11];
    let kb = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l2, -6.0 * l, 2.0 * l2],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l2, -6.0 * l, 4.0 * l2],
    ];
    for a in 0..4 {
        for b in 0..4 {
            k[(dofs[a], dofs[b])] += c * kb[a][b];
        }
    }
    // x–z plane: DOFs (w1, θy1, w2, θy2) = (2, 4, 8, 10), θy = −dw/dx flips the
    // signs of the rotation–translation couplings.
    let c = e * p.iy / (l2 * l);
    let dofs = [2, 4, 8, 10];
    let s = [1.0, -1.0, 1.0, -1.0];
    for a in 0..4 {
        for b in 0..4 {
            k[(dofs[a], dofs[b])] += c * kb[a][b] * s[a] * s[b];
        }
    }
    k
}

/// Local consistent mass matrix (kg, kg·m, kg·m²) for density `rho` (kg/m³).
pub fn local_mass(rho: f64, p: &SectionProperties, l: f64, torsion: TorsionalMass) -> Matrix12 {
    let mut m = Matrix12::zeros();
    let mt = rho * p.area * l;
    // axial
    m[(0, 0)] = mt / 3.0;
    m[(6, 6)] = mt / 3.0;
    m[(0, 6)] = mt / 6.0;
    m[(6, 0)] = mt / 6.0;
    // torsion
    let it = match torsion {
        TorsionalMass::PolarMoment => p.ip,
        TorsionalMass::TorsionConstant => p.j,
    };
    let mr = rho * it * l;
    m[(3, 3)] = mr / 3.0;
    m[(9, 9)] = mr / 3.0;
    m[(3, 9)] = mr / 6.0;
    m[(9, 3)] = mr / 6.0;
    let l2 = l * l;
    let mb = [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l2, 13.0 * l, -3.0 * l2],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l2, -22.0 * l, 4.0 * l2],
    ];
    let c = mt / 420.0;
    let xy = [1, 5, 7, 11];
    let xz = [2, 4, 8, 10];
    let s = [1.0, -1.0, 1.0, -1.0];
    for a in 0..4 {
        for b in 0..4 {
            m[(xy[a], xy[b])] += c * mb[a][b];
            m[(xz[a], xz[b])] += c * mb[a][b] * s[a] * s[b];
        }
    }
    m
}

/// A beam element ready for assembly: its frame and material/section data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamElement {
    /// Local frame (length, rotation).
    pub frame: LocalFrame,
    /// Section properties.
    pub section: SectionProperties,
    /// Young's modulus (Pa).
    pub e: f64,
    /// Shear modulus (Pa).
    pub g: f64,
    /// Density (kg/m³).
    pub rho: f64,
    /// Torsional mass convention.
    pub torsion: TorsionalMass,
}

impl BeamElement {
    /// Global stiffness `Tᵀ k T`.
    pub fn global_stiffness(&self) -> Matrix12 {
        let t = transformation(&self.frame.rotation);
        t.transpose() * local_stiffness(self.e, self.g, &self.section, self.frame.length) * t
    }

    /// Global consistent mass `Tᵀ m T`.
    pub fn global_mass(&self) -> Matrix12 {
        let t = transformation(&self.frame.rotation);
        t.transpose() * local_mass(self.rho, &self.section, self.frame.length, self.torsion) * t
    }

    /// Element mass `ρ A L` (kg).
    pub fn mass(&self) -> f64 {
        self.rho * self.section.area * self.frame.length
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn props() -> SectionProperties {
        SectionProperties {
            area: 1e-3,
            iy: 2e-7,
            iz: 5e-7,
            j: 3e-7,
            ip: 7e-7,
        }
    }

    fn rigid_modes(xi: &Vector3<f64>, xj: &Vector3<f64>) -> Vec<SMatrix<f64, 12, 1>> {
        // three translations and three small rotations about the origin
        let mut out = Vec::new();
        for a in 0..3 {
            let mut v = SMatrix::<f64, 12, 1>::zeros();
            v[a] = 1.0;
            v[6 + a] = 1.0;
            out.push(v);
        }
        for a in 0..3 {
            let mut th = Vector3::zeros();
            th[a] = 1.0;
            let mut v = SMatrix::<f64, 12, 1>::zeros();
            for (n, x) in [xi, xj].iter().enumerate() {
                let u = th.cross(x);
                for c in 0..3 {
                    v[6 * n + c] = u[c];
                    v[6 * n + 3 + c] = th[c];
                }
            }
            out.push(v);
        }
        out
    }

    #[test]
    fn rigid_body_motion_is_strain_free_and_mass_is_conserved() {
        let xi = Vector3::new(0.3, -0.2, 1.0);
        let xj = Vector3::new(1.1, 0.4, 0.2);
        let up = Vector3::new(0.0, 1.0, 0.3);
        let el = BeamElement {
            frame: local_frame(&xi, &xj, &up).unwrap(),
            section: props(),
            e: 2e11,
            g: 8e10,
            rho: 7850.0,
            torsion: TorsionalMass::PolarMoment,
        };
        let k = el.global_stiffness();
        let m = el.global_mass();
        let scale = k.abs().max();
        for (i, r) in rigid_modes(&xi, &xj).iter().enumerate() {
            let f = k * r;
            assert!(
                f.abs().max() < 1e-9 * scale,
                "rigid mode {i} strains the beam"
            );
        }
        // translational rigid mode: rᵀ M r = ρ A L for each direction
        for r in rigid_modes(&xi, &xj).iter().take(3) {
            let mr = (r.transpose() * m * r)[0];
            assert!((mr - el.mass()).abs() < 1e-12 * el.mass());
        }
        assert!((k - k.transpose()).abs().max() < 1e-6 * scale);
        assert!((m - m.transpose()).abs().max() < 1e-15 * m.abs().max());
    }

    #[test]
    fn local_axes_are_orthonormal_and_right_handed() {
        let f = local_frame(
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, -2.0),
            &Vector3::new(0.0, 1.0, 0.0),
        )
        .unwrap();
        let r = f.rotation;
        assert!((r * r.transpose() - Matrix3::identity()).abs().max() < 1e-15);
        assert!((r.determinant() - 1.0).abs() < 1e-15);
        assert!((f.length - 2.0).abs() < 1e-15);
        // e2 = up = global y
        assert!((r.row(1) - Vector3::new(0.0, 1.0, 0.0).transpose()).norm() < 1e-15);
    }

    #[test]
    fn bad_geometry_is_a_typed_error() {
        let x = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(
            local_frame(&x, &x, &Vector3::y()).unwrap_err(),
            BeamError::ZeroLength
        );
        let e = local_frame(&x, &(x + Vector3::y()), &Vector3::new(0.0, -3.0, 0.0));
        assert!(matches!(e, Err(BeamError::OrientationParallel { .. })));
    }

    #[test]
    fn torsional_mass_convention_switches_the_rotary_term() {
        let p = props();
        let a = local_mass(7850.0, &p, 0.5, TorsionalMass::PolarMoment);
        let b = local_mass(7850.0, &p, 0.5, TorsionalMass::TorsionConstant);
        assert!((a[(3, 3)] / b[(3, 3)] - p.ip / p.j).abs() < 1e-14);
        assert!((a[(1, 1)] - b[(1, 1)]).abs() == 0.0);
    }
}
