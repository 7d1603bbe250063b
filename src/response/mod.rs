//! Forced harmonic response of the 6-DOF powertrain on its mounts: the reference solve
//! at one frequency (here), the prepared solver for many frequencies ([`solver`]), the
//! sweep over engine speed and the excitation's components ([`sweep`]), and its files,
//! plot and idle table ([`output`], [`plot`]).
//!
//! At frequency `f` (Hz, `ω = 2πf`) a harmonic generalised load `F(t) = Re(F̂ e^{iωt})`
//! at the CG (`[F; M]`, N and N·m, vehicle axes, the order of `shared/pms-model.md`)
//! drives the response `x(t) = Re(x̂ e^{iωt})` (m, rad):
//!
//! ```text
//! (K*(f) − ω² M) x̂ = F̂,   K*(f) = Σ_i B_iᵀ R_i diag(K*_i(f)) R_iᵀ B_i = K′(f) + i K″(f)
//! ```
//!
//! with each mount's complex rates from its rate model (`mount_rate`; a constant rate is
//! undamped). Per mount `i` (`B_i = [I  −[d_i]×]`, `d_i` the mount's position from the CG):
//! deflection `û_i = B_i x̂` (engine side relative to the body, vehicle axes), the force the
//! mount exerts **on the body** `F̂_T,i = k*_i û_i` (`k*_i = R diag(K*) Rᵀ`; on the
//! powertrain it is `−F̂_T,i`), and the engine-side acceleration `−ω² û_i`.
//!
//! A load at a point `P` (force `F̂`, moment `M̂`) acts at the CG as
//! `[F̂; M̂ + (P − cg) × F̂]` ([`point_load`]).
//!
//! Energy per cycle ([`input_power`], [`dissipated_power`]): the mean power the load puts
//! in, `½ Re(F̂ᴴ iω x̂)`, equals the mean power the mounts dissipate,
//! `½ ω Σ_i û_iᴴ k″_i û_i` (the mass and the storage parts exchange energy without loss).
//!
//! Units SI. Allocation-free. References: `shared/pms-model.md`; `shared/notes/
//! mount-dynamics.md` (single-DOF transmissibility `|1 + iη| / |1 − r² + iη|`).

use crate::error::ResponseError;
use crate::model::MountLayout;
use nalgebra::{Complex, Matrix3, Matrix6, Vector3, Vector6};
use std::f64::consts::PI;

pub mod objective;
pub mod output;
pub mod plot;
pub mod solver;
pub mod split;
pub mod sweep;

pub use solver::{HarmonicPoint, HarmonicSolver};
pub use sweep::{ResponseSweep, SweepPoint};

/// Complex 6-vector (phasor).
pub type Phasor6 = Vector6<Complex<f64>>;

/// One mount's response at one frequency (vehicle axes, phasors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountResponse {
    /// Deflection `û = B x̂`, m.
    pub deflection: Vector3<Complex<f64>>,
    /// The force the mount exerts on the body, `k* û`, N.
    pub force_on_body: Vector3<Complex<f64>>,
    /// The engine-side acceleration `−ω² û`, m/s².
    pub acceleration: Vector3<Complex<f64>>,
}

fn complex3(m: &Matrix3<f64>) -> Matrix3<Complex<f64>> {
    m.map(|x| Complex::new(x, 0.0))
}

/// `K*(f) = K′(f) + i K″(f)` about `cg` (N/m, N·m/rad).
pub fn dynamic_stiffness(
    layout: &MountLayout,
    cg: &Vector3<f64>,
    f_hz: f64,
) -> Matrix6<Complex<f64>> {
    let re = layout.stiffness_matrix_at(cg, f_hz);
    let im = layout.loss_stiffness_matrix_at(cg, f_hz);
    re.zip_map(&im, Complex::new)
}

/// Solve `(K*(f) − ω² M) x̂ = F̂` for the CG response `x̂` (m, rad) at `f_hz`.
pub fn solve(
    layout: &MountLayout,
    mass: &Matrix6<f64>,
    cg: &Vector3<f64>,
    f_hz: f64,
    load: &Phasor6,
) -> Result<Phasor6, ResponseError> {
    let w2 = (2.0 * PI * f_hz).powi(2);
    let a = dynamic_stiffness(layout, cg, f_hz) - mass.map(|m| Complex::new(w2 * m, 0.0));
    let x = a.lu().solve(load).ok_or(ResponseError::Singular { f_hz })?;
    if x.iter().all(|c| c.re.is_finite() && c.im.is_finite()) {
        Ok(x)
    } else {
        Err(ResponseError::Singular { f_hz })
    }
}

/// Mount `i`'s response to the CG response `x` at `f_hz`.
pub fn mount_response(
    layout: &MountLayout,
    cg: &Vector3<f64>,
    f_hz: f64,
    i: usize,
    x: &Phasor6,
) -> MountResponse {
    let m = &layout.mounts[i];
    let b = MountLayout::point_matrix(&(m.position - cg)).map(|v| Complex::new(v, 0.0));
    let u = b * x;
    let k = m.dynamic_stiffness(f_hz);
    let w2 = (2.0 * PI * f_hz).powi(2);
    MountResponse {
        deflection: u,
        force_on_body: k * u,
        acceleration: u * Complex::new(-w2, 0.0),
    }
}

/// A force `force` (N) and moment `moment` (N·m) at `point` (m), as the generalised load
/// at `cg`: `[F; M + (P − cg) × F]`.
pub fn point_load(
    cg: &Vector3<f64>,
    point: &Vector3<f64>,
    force: &Vector3<Complex<f64>>,
    moment: &Vector3<Complex<f64>>,
) -> Phasor6 {
    let arm = complex3(&crate::geometry::skew(&(point - cg)));
    let m = moment + arm * force;
    Phasor6::new(force[0], force[1], force[2], m[0], m[1], m[2])
}

/// Mean input power of the load, `½ Re(F̂ᴴ iω x̂)`, W.
pub fn input_power(f_hz: f64, load: &Phasor6, x: &Phasor6) -> f64 {
    let w = 2.0 * PI * f_hz;
    0.5 * load
        .iter()
        .zip(x.iter())
        .map(|(f, x)| (f.conj() * Complex::new(0.0, w) * x).re)
        .sum::<f64>()
}

/// Mean power dissipated in the mounts, `½ ω Σ_i û_iᴴ k″_i û_i`, W.
pub fn dissipated_power(layout: &MountLayout, cg: &Vector3<f64>, f_hz: f64, x: &Phasor6) -> f64 {
    let w = 2.0 * PI * f_hz;
    let k2 = layout
        .loss_stiffness_matrix_at(cg, f_hz)
        .map(|v| Complex::new(v, 0.0));
    0.5 * w * (x.adjoint() * k2 * x)[0].re
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::EulerSequence;
    use crate::model::{Mount, OrientationSource, Powertrain};
    use crate::mount_rate::{AxisRate, RateModel};
    use approx::assert_relative_eq;
    use nalgebra::Matrix3;

    fn c(x: f64) -> Complex<f64> {
        Complex::new(x, 0.0)
    }

    fn mount(p: [f64; 3], k: [f64; 3], angles: [f64; 3], law: impl Fn(f64) -> AxisRate) -> Mount {
        Mount {
            name: "m".into(),
            position: Vector3::from(p),
            rate: RateModel::from_laws(k.map(law)),
            axes: EulerSequence::EulerZxz.matrix(angles),
            orientation_source: OrientationSource::Axes,
            body_point: None,
            note: None,
            part: None,
            rate_tolerance: None,
        }
    }

    pub(crate) fn powertrain() -> Powertrain {
        Powertrain {
            mass: 150.0,
            cg: Vector3::new(0.1, -0.05, 0.4),
            inertia: Matrix3::new(8.0, 0.3, -0.4, 0.3, 13.0, 0.2, -0.4, 0.2, 11.0),
        }
    }

    /// Four mounts placed symmetrically about the CG in x and y, aligned with the vehicle
    /// axes, all with the law `law(k)`.
    fn symmetric(pt: &Powertrain, law: impl Fn(f64) -> AxisRate + Copy) -> MountLayout {
        let k = [1.2e5, 1.5e5, 2.5e5];
        let mounts = [(0.3, 0.25), (0.3, -0.25), (-0.3, 0.25), (-0.3, -0.25)]
            .map(|(x, y)| mount([pt.cg.x + x, pt.cg.y + y, pt.cg.z - 0.1], k, [0.0; 3], law));
        MountLayout {
            mounts: mounts.to_vec(),
        }
    }

    pub(crate) fn skewed(law: impl Fn(f64) -> AxisRate + Copy) -> MountLayout {
        MountLayout {
            mounts: vec![
                mount(
                    [0.3, 0.25, 0.2],
                    [1.5e5, 2.0e5, 6.0e5],
                    [0.1, 0.3, -0.2],
                    law,
                ),
                mount(
                    [0.35, -0.2, 0.25],
                    [1.2e5, 1.8e5, 5.0e5],
                    [-0.2, 0.5, 0.4],
                    law,
                ),
                mount(
                    [-0.3, 0.1, 0.3],
                    [2.0e5, 1.0e5, 4.0e5],
                    [0.7, -0.3, 0.1],
                    law,
                ),
                mount(
                    [-0.25, -0.3, 0.15],
                    [1.0e5, 1.4e5, 3.0e5],
                    [0.0, 0.2, 1.1],
                    law,
                ),
            ],
        }
    }

    #[test]
    fn bounce_of_a_symmetric_layout_is_the_single_dof_transmissibility() {
        let pt = powertrain();
        let eta = 0.15;
        let lay = symmetric(&pt, |k| AxisRate::hysteretic(k, k, eta));
        // Mass only (no rotary coupling enters a pure bounce of this layout).
        let m = pt.mass_matrix();
        let kz: f64 = lay.mounts.iter().map(|m| m.rate.static_rate(2)).sum();
        let fn_hz = (kz / pt.mass).sqrt() / (2.0 * PI);
        let load = Phasor6::new(c(0.0), c(0.0), c(100.0), c(0.0), c(0.0), c(0.0));
        for r in [0.3, 0.9, 1.0, 1.4, 3.0] {
            let f = r * fn_hz;
            let x = solve(&lay, &m, &pt.cg, f, &load).unwrap();
            // Bounce only: the symmetric layout under a vertical force at the CG.
            for i in [0, 1, 3, 4, 5] {
                assert!(x[i].norm() < 1e-12 * x[2].norm(), "dof {i} at r = {r}");
            }
            let ft: Vector3<Complex<f64>> = (0..lay.mounts.len())
                .map(|i| mount_response(&lay, &pt.cg, f, i, &x).force_on_body)
                .sum();
            let closed = Complex::new(1.0, eta).norm() / Complex::new(1.0 - r * r, eta).norm();
            assert_relative_eq!(ft[2].norm() / 100.0, closed, max_relative = 1e-10);
            assert!(ft[0].norm() + ft[1].norm() < 1e-9);
        }
    }

    #[test]
    fn the_quasi_static_limit_is_the_static_solve() {
        let pt = powertrain();
        let lay = skewed(|k| AxisRate::fractional(k, 0.127 * k, 0.2));
        let m = pt.mass_matrix();
        let load = point_load(
            &pt.cg,
            &Vector3::new(0.2, 0.1, 0.5),
            &Vector3::new(c(30.0), c(-80.0), c(500.0)),
            &Vector3::new(c(0.0), c(40.0), c(0.0)),
        );
        let k0 = lay.stiffness_matrix(&pt.cg);
        let real: Vector6<f64> = load.map(|z| z.re);
        let statics = crate::statics::solve_case(&lay, &pt.cg, &k0, "test", real);
        let x = solve(&lay, &m, &pt.cg, 0.0, &load).unwrap();
        for i in 0..3 {
            assert_relative_eq!(x[i].re, statics.cg_displacement_m[i], max_relative = 1e-12);
            assert_relative_eq!(x[i + 3].re, statics.rotation_rad[i], max_relative = 1e-12);
        }
        // And continuously so, as f → 0 (Kelvin–Voigt: the loss vanishes like ωc/k, and
        // the inertia like ω²; a fractional law's rise ~ f^α is too slow to show it).
        let kv = skewed(|k| AxisRate::kelvin_voigt(k, 2e-3 * k));
        let x0 = solve(&kv, &m, &pt.cg, 0.0, &load).unwrap();
        for f in [1e-2, 1e-3] {
            let slow = solve(&kv, &m, &pt.cg, f, &load).unwrap();
            assert!((slow - x0).norm() < 20.0 * f * 2e-3 * x0.norm(), "{f} Hz");
        }
    }

    #[test]
    fn input_power_is_the_power_the_mounts_dissipate() {
        let pt = powertrain();
        let m = pt.mass_matrix();
        let laws: [fn(f64) -> AxisRate; 3] = [
            |k| AxisRate::hysteretic(k, 1.3 * k, 0.12),
            |k| AxisRate::kelvin_voigt(k, 2e-3 * k),
            |k| AxisRate::fractional(k, 0.127 * k, 0.2),
        ];
        let load = point_load(
            &pt.cg,
            &Vector3::new(-0.3, 0.2, 0.6),
            &Vector3::new(Complex::new(10.0, 5.0), c(-20.0), c(60.0)),
            &Vector3::new(c(3.0), Complex::new(0.0, 8.0), c(-2.0)),
        );
        for law in laws {
            let lay = skewed(law);
            for f in [2.0, 8.7, 14.0, 33.3] {
                let x = solve(&lay, &m, &pt.cg, f, &load).unwrap();
                let pin = input_power(f, &load, &x);
                let pd = dissipated_power(&lay, &pt.cg, f, &x);
                assert!(pin > 0.0);
                assert_relative_eq!(pin, pd, max_relative = 1e-9);
                // The per-mount forces on the body balance the load's own dynamics:
                // Σ F_T = F − (−ω² M x) for the force part (Newton on the powertrain).
                let w2 = (2.0 * PI * f).powi(2);
                let inertia = m.map(|v| c(-w2 * v)) * x;
                let ft: Vector3<Complex<f64>> = (0..lay.mounts.len())
                    .map(|i| mount_response(&lay, &pt.cg, f, i, &x).force_on_body)
                    .sum();
                for a in 0..3 {
                    let want = load[a] - inertia[a];
                    assert!(
                        (ft[a] - want).norm() < 1e-9 * load.norm(),
                        "{f} Hz axis {a}"
                    );
                }
            }
        }
    }

    #[test]
    fn an_undamped_resonance_hit_exactly_is_an_error() {
        let pt = powertrain();
        let lay = symmetric(&pt, AxisRate::Constant);
        let m = pt.mass_matrix();
        let kz: f64 = lay.mounts.iter().map(|m| m.rate.static_rate(2)).sum();
        let fn_hz = (kz / pt.mass).sqrt() / (2.0 * PI);
        let load = Phasor6::new(c(0.0), c(0.0), c(1.0), c(0.0), c(0.0), c(0.0));
        match solve(&lay, &m, &pt.cg, fn_hz, &load) {
            Err(ResponseError::Singular { .. }) => {}
            Err(e) => panic!("{e}"),
            Ok(x) => assert!(x.norm() > 1e6, "near-singular: {}", x.norm()),
        }
    }
}
