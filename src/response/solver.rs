//! The forced response at many frequencies, prepared once: what a sweep over engine speed
//! and orders calls thousands of times.
//!
//! The same equations as [`super::solve`] and [`super::mount_response`] (module docs of
//! [`super`]), with an optional viscous modal damping `C`:
//!
//! ```text
//! (K*(f) + iω C − ω² M) x̂ = F̂,   C = M Φ diag(2 ζ ω_j) Φᵀ M   (Φ the static modes, Φᵀ M Φ = I)
//! ```
//!
//! The mount rates are split once by their dependence on frequency and the complex
//! symmetric system is factored `L D Lᵀ` ([`super::split`]). Allocation-free per frequency
//! (`tests/no_alloc.rs`). Units SI: m, rad, N, N·m, Hz.

use super::split::Split;
use super::Phasor6;
use crate::error::ResponseError;
use crate::modal;
use crate::model::{MountLayout, Powertrain};
use nalgebra::{Complex, Matrix6, Vector3, Vector6};

type C64 = Complex<f64>;

/// The response at one frequency (phasors, vehicle axes).
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicPoint {
    /// The frequency, Hz.
    pub f_hz: f64,
    /// The CG's response `x̂`, m and rad.
    pub x: Phasor6,
    /// Per mount, the deflection `B_i x̂`, m.
    pub deflection: Vec<Vector3<C64>>,
    /// Per mount, the force it exerts on the body, N.
    pub force: Vec<Vector3<C64>>,
}

/// The viscous modal damping `C = M Φ diag(2ζω_j) Φᵀ M` of `layout`'s static modes
/// (zero for `zeta = 0`).
pub fn modal_damping(
    layout: &MountLayout,
    mass: &Matrix6<f64>,
    cg: &Vector3<f64>,
    zeta: f64,
) -> Result<Matrix6<f64>, ResponseError> {
    if zeta <= 0.0 {
        return Ok(Matrix6::zeros());
    }
    let k = layout.stiffness_matrix(cg);
    let modes = modal::solve(mass, &k).map_err(|_| ResponseError::Singular { f_hz: 0.0 })?;
    let w: Vector6<f64> = modes.eigenvalues.map(|l| 2.0 * zeta * l.max(0.0).sqrt());
    let mphi = mass * modes.modes;
    Ok(mphi * Matrix6::from_diagonal(&w) * mphi.transpose())
}

/// A mount layout prepared for the forced response at many frequencies.
#[derive(Debug, Clone)]
pub struct HarmonicSolver {
    mass: Matrix6<f64>,
    damping: Matrix6<f64>,
    split: Box<Split>,
    layout: MountLayout,
    cg: Vector3<f64>,
}

impl HarmonicSolver {
    /// Prepare `layout` on `powertrain` with viscous modal damping ratio `zeta` on every
    /// static mode (0: none; the modes are solved only when `zeta > 0`). A layout of more
    /// than [`super::split::MAX_SPRINGS`] springs is refused as singular at 0 Hz.
    pub fn new(
        layout: &MountLayout,
        powertrain: &Powertrain,
        zeta: f64,
    ) -> Result<Self, ResponseError> {
        let split = Split::build(layout, &powertrain.cg).ok_or(ResponseError::TooManySprings {
            max: super::split::MAX_SPRINGS,
        })?;
        Ok(HarmonicSolver {
            mass: powertrain.mass_matrix(),
            damping: modal_damping(layout, &powertrain.mass_matrix(), &powertrain.cg, zeta)?,
            split,
            layout: layout.clone(),
            cg: powertrain.cg,
        })
    }

    /// The number of mounts.
    pub fn mount_count(&self) -> usize {
        self.layout.mounts.len()
    }

    /// A result buffer for [`Self::solve_into`].
    pub fn point(&self) -> HarmonicPoint {
        let n = self.mount_count();
        HarmonicPoint {
            f_hz: 0.0,
            x: Phasor6::zeros(),
            deflection: vec![Vector3::zeros(); n],
            force: vec![Vector3::zeros(); n],
        }
    }

    /// The response to `load` (`[F; M]` at the CG, N and N·m) at `f_hz`, into `out`.
    /// Allocation-free.
    pub fn solve_into(
        &self,
        f_hz: f64,
        load: &Phasor6,
        out: &mut HarmonicPoint,
    ) -> Result<(), ResponseError> {
        let z = self.split.factors(f_hz);
        out.x = self
            .split
            .solve(&self.layout, f_hz, &z, &self.mass, &self.damping, load)?;
        out.f_hz = f_hz;
        self.split.mounts(
            &self.layout,
            &self.cg,
            f_hz,
            &z,
            &out.x,
            &mut out.deflection,
            &mut out.force,
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mount_rate::{AxisRate, RateModel};
    use crate::response::tests::{powertrain, skewed};
    use crate::response::{mount_response, solve};

    /// The skewed four-mount layout with a constant mount, a hysteretic one and two
    /// fractional ones (both the constant and the per-frequency springs).
    fn four_mounts() -> (MountLayout, Powertrain) {
        let mut l = skewed(|k| AxisRate::fractional(k, 0.4 * k, 0.35));
        l.mounts[0].rate = RateModel::constant(l.mounts[0].rate.static_rates());
        let k = l.mounts[1].rate.static_rates();
        l.mounts[1].rate =
            RateModel::from_laws([k.x, k.y, k.z].map(|k| AxisRate::hysteretic(k, 1.3 * k, 0.2)));
        (l, powertrain())
    }

    #[test]
    fn agrees_with_the_reference_solve_at_every_frequency() {
        let (layout, pt) = four_mounts();
        let s = HarmonicSolver::new(&layout, &pt, 0.0).unwrap();
        let mut out = s.point();
        let mut load = Phasor6::zeros();
        load[1] = C64::new(100.0, 20.0);
        load[3] = C64::new(-5.0, 3.0);
        load[5] = C64::new(0.0, 40.0);
        for f in [0.5, 7.0, 11.3, 25.0, 80.0, 200.0] {
            s.solve_into(f, &load, &mut out).unwrap();
            let x = solve(&layout, &pt.mass_matrix(), &pt.cg, f, &load).unwrap();
            let scale = x.norm();
            assert!(
                (out.x - x).norm() <= 1e-10 * scale,
                "f {f}: {} vs {}",
                out.x,
                x
            );
            for i in 0..layout.mounts.len() {
                let m = mount_response(&layout, &pt.cg, f, i, &x);
                let fs = m.force_on_body.norm();
                assert!(
                    (out.force[i] - m.force_on_body).norm() <= 1e-9 * fs,
                    "force {i} at {f}"
                );
                assert!((out.deflection[i] - m.deflection).norm() <= 1e-10 * m.deflection.norm());
            }
        }
    }

    #[test]
    fn modal_damping_caps_an_undamped_resonance() {
        let (layout, pt) = four_mounts();
        let frozen = layout.frozen_at(0.0);
        let k = frozen.stiffness_matrix(&pt.cg);
        let modes = modal::solve(&pt.mass_matrix(), &k).unwrap();
        let zeta = 0.05;
        let s = HarmonicSolver::new(&frozen, &pt, zeta).unwrap();
        // At mode j's frequency, a load along M φ_j drives that mode alone: the modal
        // coordinate is q = p / (i 2ζ ω²), so x̂ = φ_j p / (i 2 ζ ω_j²) exactly.
        for j in [0, 3, 5] {
            let phi = modes.modes.column(j).into_owned();
            let f = modes.frequencies_hz[j];
            let lam = modes.eigenvalues[j];
            let load = (pt.mass_matrix() * phi).map(|v| C64::new(v, 0.0));
            let mut out = s.point();
            s.solve_into(f, &load, &mut out).unwrap();
            let expect = phi.map(|v| C64::new(v, 0.0)) / C64::new(0.0, 2.0 * zeta * lam);
            assert!((out.x - expect).norm() <= 1e-8 * expect.norm(), "mode {j}");
        }
    }

    #[test]
    fn an_undamped_resonance_is_singular_not_a_wrong_number() {
        let (layout, pt) = four_mounts();
        let frozen = layout.frozen_at(0.0);
        let modes = modal::solve(&pt.mass_matrix(), &frozen.stiffness_matrix(&pt.cg)).unwrap();
        let s = HarmonicSolver::new(&frozen, &pt, 0.0).unwrap();
        let mut out = s.point();
        let mut load = Phasor6::zeros();
        load[2] = C64::new(1.0, 0.0);
        // Exactly at a mode the matrix is singular up to round-off: either a refusal or a
        // response far above the neighbours' (never a silent ordinary number).
        let f = modes.frequencies_hz[2];
        match s.solve_into(f, &load, &mut out) {
            Err(ResponseError::Singular { .. }) => {}
            Err(e) => panic!("{e}"),
            Ok(()) => {
                let at = out.x.norm();
                s.solve_into(f * 1.05, &load, &mut out).unwrap();
                assert!(at > 1e6 * out.x.norm(), "{at} vs {}", out.x.norm());
            }
        }
    }
}
