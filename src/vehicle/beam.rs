//! Two-node 3-D beam element (12 DOF) with consistent mass: Euler–Bernoulli (default)
//! or Timoshenko (shear deformation and rotary inertia of the bending rotations).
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
//! the convention of OpenSees' `elasticBeamColumn -cMass`). The Euler–Bernoulli element
//! has no rotary inertia of the bending rotations and no shear deformation.
//!
//! **Timoshenko** ([`BeamTheory::Timoshenko`]; Przemieniecki §5.6 and §11.7, the
//! element that is exact for end loads): per bending plane the shear parameter
//! `Φ = 12 E I / (G A_s L²)` with the plane's second moment and effective shear area
//! ([`SectionProperties::shear_area_y`] for the x–y plane with `Iz`,
//! [`SectionProperties::shear_area_z`] for the x–z plane with `Iy`);
//!
//! ```text
//! k = E I / ((1 + Φ) L³) [12, 6L, −12, 6L; 6L, (4 + Φ)L², −6L, (2 − Φ)L²; …]
//! m = ρ A L / (1 + Φ)² [13/35 + 7Φ/10 + Φ²/3, (11/210 + 11Φ/120 + Φ²/24)L, …]
//!   + ρ I / ((1 + Φ)² L) [6/5, (1/10 − Φ/2)L, −6/5, …]      (rotary inertia)
//! ```
//!
//! (all sixteen entries in [`local_stiffness`] and [`local_mass`]). `Φ = 0` gives the
//! Euler–Bernoulli stiffness and mass plus the rotary-inertia term. Axial and torsion
//! terms are the same in both theories.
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

/// Beam theory of the bending terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeamTheory {
    /// Euler–Bernoulli: no shear deformation, no rotary inertia (default).
    #[default]
    EulerBernoulli,
    /// Timoshenko: shear deformation (effective shear areas) and rotary inertia.
    Timoshenko,
}

/// Shear parameters `(Φ_xy, Φ_xz) = 12 E I / (G A_s L²)` of the two bending planes (0
/// for Euler–Bernoulli).
fn shear_parameters(
    e: f64,
    g: f64,
    p: &SectionProperties,
    l: f64,
    theory: BeamTheory,
) -> (f64, f64) {
    match theory {
        BeamTheory::EulerBernoulli => (0.0, 0.0),
        BeamTheory::Timoshenko => (
            12.0 * e * p.iz / (g * p.shear_area_y * l * l),
            12.0 * e * p.iy / (g * p.shear_area_z * l * l),
        ),
    }
}

/// The 4 × 4 bending stiffness per `E I / L³` in the order `(v₁, θ₁, v₂, θ₂)`
/// (`θ = dv/dx`), shear parameter `phi`.
fn bending_stiffness(l: f64, phi: f64) -> [[f64; 4]; 4] {
    let (l2, c) = (l * l, 1.0 / (1.0 + phi));
    [
        [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
        [
            6.0 * l * c,
            (4.0 + phi) * l2 * c,
            -6.0 * l * c,
            (2.0 - phi) * l2 * c,
        ],
        [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
        [
            6.0 * l * c,
            (2.0 - phi) * l2 * c,
            -6.0 * l * c,
            (4.0 + phi) * l2 * c,
        ],
    ]
}

/// The 4 × 4 consistent bending mass, order `(v₁, θ₁, v₂, θ₂)`: translational inertia
/// `ρ A L` and rotary inertia `ρ I` (0 for Euler–Bernoulli), shear parameter `phi`
/// (Przemieniecki eqs. 11.41–11.42).
fn bending_mass(rho_a_l: f64, rho_i: f64, l: f64, phi: f64) -> [[f64; 4]; 4] {
    let (l2, f2) = (l * l, phi * phi);
    let ct = rho_a_l / ((1.0 + phi) * (1.0 + phi));
    let a = ct * (13.0 / 35.0 + 7.0 * phi / 10.0 + f2 / 3.0);
    let b = ct * (11.0 / 210.0 + 11.0 * phi / 120.0 + f2 / 24.0) * l;
    let c = ct * (9.0 / 70.0 + 3.0 * phi / 10.0 + f2 / 6.0);
    let d = ct * (13.0 / 420.0 + 3.0 * phi / 40.0 + f2 / 24.0) * l;
    let e = ct * (1.0 / 105.0 + phi / 60.0 + f2 / 120.0) * l2;
    let f = ct * (1.0 / 140.0 + phi / 60.0 + f2 / 120.0) * l2;
    let cr = rho_i / ((1.0 + phi) * (1.0 + phi) * l);
    let ra = cr * 6.0 / 5.0;
    let rb = cr * (1.0 / 10.0 - phi / 2.0) * l;
    let re = cr * (2.0 / 15.0 + phi / 6.0 + f2 / 3.0) * l2;
    let rf = cr * (1.0 / 30.0 + phi / 6.0 - f2 / 6.0) * l2;
    [
        [a + ra, b + rb, c - ra, -d + rb],
        [b + rb, e + re, d - rb, -f - rf],
        [c - ra, d - rb, a + ra, -b - rb],
        [-d + rb, -f - rf, -b - rb, e + re],
    ]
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
/// modulus `g` (Pa), section `p`, length `l` (m), beam `theory`.
pub fn local_stiffness(
    e: f64,
    g: f64,
    p: &SectionProperties,
    l: f64,
    theory: BeamTheory,
) -> Matrix12 {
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
    let (phi_xy, phi_xz) = shear_parameters(e, g, p, l, theory);
    let l3 = l * l * l;
    // x–y plane: DOFs (v1, θz1, v2, θz2) = (1, 5, 7, 11)
    let c = e * p.iz / l3;
    let dofs = [1, 5, 7, 11];
    let kb = bending_stiffness(l, phi_xy);
    for a in 0..4 {
        for b in 0..4 {
            k[(dofs[a], dofs[b])] += c * kb[a][b];
        }
    }
    // x–z plane: DOFs (w1, θy1, w2, θy2) = (2, 4, 8, 10), θy = −dw/dx flips the
    // signs of the rotation–translation couplings.
    let c = e * p.iy / l3;
    let dofs = [2, 4, 8, 10];
    let s = [1.0, -1.0, 1.0, -1.0];
    let kb = bending_stiffness(l, phi_xz);
    for a in 0..4 {
        for b in 0..4 {
            k[(dofs[a], dofs[b])] += c * kb[a][b] * s[a] * s[b];
        }
    }
    k
}

/// Local consistent mass matrix (kg, kg·m, kg·m²) for density `rho` (kg/m³); `e`, `g`
/// (Pa) enter only the Timoshenko shear parameters.
#[allow(clippy::too_many_arguments)]
pub fn local_mass(
    rho: f64,
    p: &SectionProperties,
    l: f64,
    torsion: TorsionalMass,
    theory: BeamTheory,
    e: f64,
    g: f64,
) -> Matrix12 {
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
    let (phi_xy, phi_xz) = shear_parameters(e, g, p, l, theory);
    // rotary inertia of the bending rotations: Timoshenko only
    let (ri_xy, ri_xz) = match theory {
        BeamTheory::EulerBernoulli => (0.0, 0.0),
        BeamTheory::Timoshenko => (rho * p.iz, rho * p.iy),
    };
    let xy = [1, 5, 7, 11];
    let xz = [2, 4, 8, 10];
    let s = [1.0, -1.0, 1.0, -1.0];
    let mb_xy = bending_mass(mt, ri_xy, l, phi_xy);
    let mb_xz = bending_mass(mt, ri_xz, l, phi_xz);
    for a in 0..4 {
        for b in 0..4 {
            m[(xy[a], xy[b])] += mb_xy[a][b];
            m[(xz[a], xz[b])] += mb_xz[a][b] * s[a] * s[b];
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
    /// Beam theory of the bending terms.
    pub theory: BeamTheory,
}

impl BeamElement {
    /// Global stiffness `Tᵀ k T`.
    pub fn global_stiffness(&self) -> Matrix12 {
        let t = transformation(&self.frame.rotation);
        let k = local_stiffness(
            self.e,
            self.g,
            &self.section,
            self.frame.length,
            self.theory,
        );
        t.transpose() * k * t
    }

    /// Global consistent mass `Tᵀ m T`.
    pub fn global_mass(&self) -> Matrix12 {
        let t = transformation(&self.frame.rotation);
        let m = local_mass(
            self.rho,
            &self.section,
            self.frame.length,
            self.torsion,
            self.theory,
            self.e,
            self.g,
        );
        t.transpose() * m * t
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
            shear_area_y: 6e-4,
            shear_area_z: 3e-4,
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
        for theory in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let el = BeamElement {
                frame: local_frame(&xi, &xj, &up).unwrap(),
                section: props(),
                e: 2e11,
                g: 8e10,
                rho: 7850.0,
                torsion: TorsionalMass::PolarMoment,
                theory,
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
        let eb = BeamTheory::EulerBernoulli;
        let a = local_mass(7850.0, &p, 0.5, TorsionalMass::PolarMoment, eb, 2e11, 8e10);
        let b = local_mass(
            7850.0,
            &p,
            0.5,
            TorsionalMass::TorsionConstant,
            eb,
            2e11,
            8e10,
        );
        assert!((a[(3, 3)] / b[(3, 3)] - p.ip / p.j).abs() < 1e-14);
        assert!((a[(1, 1)] - b[(1, 1)]).abs() == 0.0);
    }

    /// A planar chain of `n` elements along x (DOFs `v, θz` per node, the x–y plane of
    /// the 12 × 12 local matrices): `(K, M)` of size 2(n + 1).
    fn planar_chain(
        n: usize,
        len: f64,
        p: &SectionProperties,
        theory: BeamTheory,
        (e, g, rho): (f64, f64, f64),
    ) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        let l = len / n as f64;
        let ke = local_stiffness(e, g, p, l, theory);
        let me = local_mass(rho, p, l, TorsionalMass::PolarMoment, theory, e, g);
        let nd = 2 * (n + 1);
        let (mut k, mut m) = (
            nalgebra::DMatrix::zeros(nd, nd),
            nalgebra::DMatrix::zeros(nd, nd),
        );
        let local = [1, 5, 7, 11];
        for el in 0..n {
            for a in 0..4 {
                for b in 0..4 {
                    let (ga, gb) = (2 * el + a, 2 * el + b);
                    k[(ga, gb)] += ke[(local[a], local[b])];
                    m[(ga, gb)] += me[(local[a], local[b])];
                }
            }
        }
        (k, m)
    }

    /// A thick rectangular steel bar, 0.2 m deep, 0.1 m wide (κ = 5/6).
    fn thick_bar() -> (SectionProperties, (f64, f64, f64)) {
        let (h, b) = (0.2, 0.1);
        let area = h * b;
        let p = SectionProperties {
            area,
            iy: h * b.powi(3) / 12.0,
            iz: b * h.powi(3) / 12.0,
            j: 1e-6,
            ip: area * (h * h + b * b) / 12.0,
            shear_area_y: 5.0 / 6.0 * area,
            shear_area_z: 5.0 / 6.0 * area,
        };
        (p, (2e11, 2e11 / 2.6, 7850.0))
    }

    /// Cantilever with a tip load: `δ = P L³ / (3 E I) + P L / (G A_s)`, which the
    /// Timoshenko element reproduces exactly (it is exact for end loads).
    #[test]
    fn timoshenko_cantilever_tip_deflection_is_exact() {
        let (p, (e, g, rho)) = thick_bar();
        let len = 1.0;
        for n in [1, 7] {
            let (k, _) = planar_chain(n, len, &p, BeamTheory::Timoshenko, (e, g, rho));
            // clamp node 0 (rows/cols 0, 1)
            let kf = k.view((2, 2), (2 * n, 2 * n)).into_owned();
            let mut f = nalgebra::DVector::zeros(2 * n);
            f[2 * n - 2] = 1e4;
            let u = kf.lu().solve(&f).unwrap();
            let exact = 1e4 * len.powi(3) / (3.0 * e * p.iz) + 1e4 * len / (g * p.shear_area_y);
            assert!(
                (u[2 * n - 2] - exact).abs() < 1e-10 * exact,
                "n {n}: {} vs {exact}",
                u[2 * n - 2]
            );
        }
    }

    /// Simply supported thick bar (L/h = 5): the FE frequencies against the roots of
    /// the Timoshenko frequency equation for `w = W sin kx`, `ψ = Ψ cos kx`, `k = jπ/L`:
    /// `(G A_s k² − ρA ω²)(E I k² + G A_s − ρI ω²) = (G A_s k)²`. Euler–Bernoulli
    /// (`ω² = E I k⁴ / ρA`) is several per cent higher here, so the test tells them apart.
    /// The error falls as h² (measured 2.0e-5, 5.1e-6 for mode 1 at 60, 120 elements:
    /// the element's mass comes from its interdependent shape functions, exact for
    /// statics; in the Rayleigh limit, huge `G A_s`, the same code converges as h⁴).
    #[test]
    fn timoshenko_simply_supported_frequencies_match_closed_form() {
        let (p, (e, g, rho)) = thick_bar();
        let len = 1.0;
        let mut errors = Vec::new();
        for n in [40usize, 80] {
            let (k, m) = planar_chain(n, len, &p, BeamTheory::Timoshenko, (e, g, rho));
            // pinned ends: v = 0 at nodes 0 and n
            let keep: Vec<usize> = (0..2 * (n + 1)).filter(|&d| d != 0 && d != 2 * n).collect();
            let sub = |a: &nalgebra::DMatrix<f64>| {
                nalgebra::DMatrix::from_fn(keep.len(), keep.len(), |i, j| a[(keep[i], keep[j])])
            };
            let (k, m) = (sub(&k), sub(&m));
            let l = m.clone().cholesky().unwrap().l();
            let li = l.clone().try_inverse().unwrap();
            let mut lam = (&li * k * li.transpose())
                .symmetric_eigenvalues()
                .as_slice()
                .to_vec();
            lam.sort_by(f64::total_cmp);
            let (ga, ra, ri) = (g * p.shear_area_y, rho * p.area, rho * p.iz);
            let mut err = [0.0; 3];
            for (j, fe) in lam.iter().take(3).enumerate() {
                let kw = (j + 1) as f64 * std::f64::consts::PI / len;
                // a x² + b x + c = 0 in x = ω² (the ω⁰ term simplified)
                let a = ra * ri;
                let b = -(ra * (e * p.iz * kw * kw + ga) + ri * ga * kw * kw);
                let c = ga * e * p.iz * kw.powi(4);
                // the lower root, in the form without cancellation
                let exact = 2.0 * c / (-b + (b * b - 4.0 * a * c).sqrt());
                let euler = e * p.iz * kw.powi(4) / ra;
                err[j] = (fe - exact).abs() / exact;
                assert!(euler > 1.05 * exact, "mode {}: shear matters", j + 1);
            }
            errors.push(err);
        }
        for (j, (&coarse, &fine)) in errors[0].iter().zip(&errors[1]).enumerate() {
            assert!(fine < 6e-4, "mode {}: {fine:e}", j + 1);
            assert!(
                coarse / fine > 3.5,
                "mode {}: h² convergence, {coarse:e} → {fine:e}",
                j + 1
            );
        }
    }

    /// With a huge shear area (Φ → 0) the Timoshenko stiffness is Euler–Bernoulli's and
    /// the mass Euler–Bernoulli's plus the rotary inertia `ρ I / (30 L) [36, 3L, …]`.
    #[test]
    fn timoshenko_tends_to_euler_bernoulli() {
        let mut p = props();
        p.shear_area_y = 1e12;
        p.shear_area_z = 1e12;
        let (e, g, rho, l) = (2e11, 8e10, 7850.0, 0.3);
        let tk = local_stiffness(e, g, &p, l, BeamTheory::Timoshenko);
        let ek = local_stiffness(e, g, &p, l, BeamTheory::EulerBernoulli);
        assert!((tk - ek).abs().max() < 1e-9 * ek.abs().max());
        let tm = local_mass(
            rho,
            &p,
            l,
            TorsionalMass::PolarMoment,
            BeamTheory::Timoshenko,
            e,
            g,
        );
        let em = local_mass(
            rho,
            &p,
            l,
            TorsionalMass::PolarMoment,
            BeamTheory::EulerBernoulli,
            e,
            g,
        );
        let d = tm - em;
        let c = rho * p.iz / (30.0 * l);
        assert!((d[(1, 1)] - 36.0 * c).abs() < 1e-9 * c);
        assert!((d[(1, 5)] - 3.0 * l * c).abs() < 1e-9 * c);
        assert!((d[(5, 11)] + l * l * c).abs() < 1e-9 * c);
        assert!((d[(5, 5)] - 4.0 * l * l * c).abs() < 1e-9 * c);
        // axial and torsion untouched
        for i in [0, 3, 6, 9] {
            assert_eq!(d[(i, i)], 0.0);
        }
    }
}
