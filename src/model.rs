//! The validated, SI-unit powertrain mounting system and its mass and stiffness matrices.
//!
//! Coordinates `q = [x, y, z, rx, ry, rz]` at the powertrain CG, vehicle axes, SI units
//! (m, rad). With `r_i = p_i − cg` the position of mount `i` relative to the CG,
//!
//! - mount point motion `u_p = u + θ × r = B_i q`, `B_i = [ I₃ | −[r_i]× ]`;
//! - mount stiffness in vehicle axes `k_i = R_i · diag(ku, kv, kw) · R_iᵀ` (N/m), the
//!   columns of `R_i` being the local axes u, v, w, the rates those of the mount's rate
//!   model (`mount_rate`): static for `K` (statics and today's modes), or the storage
//!   rates at a frequency ([`MountLayout::stiffness_matrix_at`]);
//! - `K = Σ_i B_iᵀ k_i B_i`, which in blocks is
//!   `K_tt = Σ k_i`, `K_tr = −Σ k_i [r_i]×`, `K_rr = −Σ [r_i]× k_i [r_i]×`;
//! - `M = blockdiag(m·I₃, J)`, `J` the inertia tensor about the CG (kg·m²).
//!
//! References: `shared/pms-model.md`; Jeong & Singh, J. Sound Vib. 2000.

use crate::geometry::{skew, AxisSpec, EulerSequence};
use crate::mount_rate::{dynamic_to_vehicle_axes, to_vehicle_axes, RateModel};
use crate::units::Units;
use nalgebra::{Complex, Matrix3, Matrix3x6, Matrix6, Unit, Vector3};

/// Rigid powertrain mass properties, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Powertrain {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of gravity in vehicle axes, m.
    pub cg: Vector3<f64>,
    /// Inertia tensor about the CG in vehicle axes, kg·m² (symmetric positive definite).
    pub inertia: Matrix3<f64>,
}

impl Powertrain {
    /// The 6×6 mass matrix `M = blockdiag(m·I₃, J)` (kg, kg·m²).
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        for i in 0..3 {
            m[(i, i)] = self.mass;
        }
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia);
        m
    }
}

/// How a mount's orientation was specified (kept so outputs can echo it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OrientationSource {
    /// Euler angles of a sequence, radians.
    Euler(EulerSequence, [f64; 3]),
    /// Explicit local axes.
    Axes,
    /// Not given: aligned with the vehicle axes.
    Default,
}

/// One mount: three orthogonal springs at a point, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Mount {
    /// Unique name.
    pub name: String,
    /// Elastic centre in vehicle axes, m.
    pub position: Vector3<f64>,
    /// Rates along the local axes u, v, w (N/m, non-negative static rates): read them
    /// only through the model's methods.
    pub rate: RateModel,
    /// Local axes u, v, w as columns, in vehicle coordinates (a proper rotation).
    pub axes: Matrix3<f64>,
    /// How the orientation was given.
    pub orientation_source: OrientationSource,
    /// A torque rod's body end in vehicle axes, m (`None` for a three-spring mount): the
    /// rod's one rate is along local u, from `position` towards this point.
    pub body_point: Option<Vector3<f64>>,
    /// Free text from the problem file.
    pub note: Option<String>,
    /// Supplier part number, if the file names one (`[[mount]] part`).
    pub part: Option<String>,
    /// Rate tolerances of the part along u, v, w as fractions (±), if given
    /// (`[[mount]] rate_tolerance`).
    pub rate_tolerance: Option<[f64; 3]>,
}

impl Mount {
    /// The mount's 3×3 stiffness in vehicle axes with its static rates, `R diag(k) Rᵀ`
    /// (N/m): what the statics and today's modes use. Allocation-free.
    #[inline]
    pub fn static_stiffness(&self) -> Matrix3<f64> {
        to_vehicle_axes(&self.axes, &self.rate.static_rates())
    }

    /// The 3×3 storage stiffness in vehicle axes at `f_hz`, `R diag(K′(f)) Rᵀ` (N/m).
    #[inline]
    pub fn storage_stiffness(&self, f_hz: f64) -> Matrix3<f64> {
        to_vehicle_axes(&self.axes, &self.rate.storage_rates(f_hz))
    }

    /// The 3×3 complex dynamic stiffness in vehicle axes at `f_hz`, `R diag(K*(f)) Rᵀ`
    /// (N/m).
    pub fn dynamic_stiffness(&self, f_hz: f64) -> Matrix3<Complex<f64>> {
        dynamic_to_vehicle_axes(&self.axes, &self.rate.dynamic_stiffness(f_hz))
    }
}

impl Mount {
    /// The rate of local axis `axis` the full vehicle uses under `rates`: static, or the
    /// storage rate at `at_frequency`'s frequency (the vehicle does not take `at_mode`;
    /// `vehicle::spec` refuses it), N/m.
    #[inline]
    pub fn vehicle_rate(&self, axis: usize, rates: ModalRates) -> f64 {
        match rates {
            ModalRates::AtFrequency(f) => self.rate.storage_rates(f)[axis],
            _ => self.rate.static_rate(axis),
        }
    }

    /// The 3×3 stiffness in vehicle axes the full vehicle uses under `rates` (N/m).
    #[inline]
    pub fn vehicle_stiffness(&self, rates: ModalRates) -> Matrix3<f64> {
        match rates {
            ModalRates::AtFrequency(f) => self.storage_stiffness(f),
            _ => self.static_stiffness(),
        }
    }

    /// The mount's orientation as Euler angles of its own sequence (radians), or Z-X-Z
    /// angles of its axes when it was given by axes or not at all.
    pub fn euler_angles(&self) -> (EulerSequence, [f64; 3]) {
        match self.orientation_source {
            OrientationSource::Euler(seq, a) => (seq, a),
            _ => (
                EulerSequence::EulerZxz,
                EulerSequence::EulerZxz.angles(&self.axes),
            ),
        }
    }
}

/// The mounts of a layout, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct MountLayout {
    /// The mounts.
    pub mounts: Vec<Mount>,
}

impl MountLayout {
    /// The rigid-body relation `B = [I₃ | −[r]×]` for a point at `r` from the CG.
    #[inline]
    pub fn point_matrix(r: &Vector3<f64>) -> Matrix3x6<f64> {
        let mut b = Matrix3x6::zeros();
        b.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        b.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(r)));
        b
    }

    /// The layout with every mount's rates frozen at their storage rates at `f_hz`
    /// (constant laws): what a model that takes one real rate per spring sees at `f_hz`.
    pub fn frozen_at(&self, f_hz: f64) -> MountLayout {
        let mut out = self.clone();
        for m in &mut out.mounts {
            m.rate = RateModel::constant(m.rate.storage_rates(f_hz));
        }
        out
    }

    /// Assemble the 6×6 stiffness matrix about `cg` (N/m, N/rad, N·m/rad) with the
    /// mounts' static rates. Allocation-free.
    #[inline]
    pub fn stiffness_matrix(&self, cg: &Vector3<f64>) -> Matrix6<f64> {
        self.assemble(cg, Mount::static_stiffness)
    }

    /// The 6×6 stiffness matrix about `cg` with the mounts' storage rates at `f_hz`.
    /// Allocation-free.
    pub fn stiffness_matrix_at(&self, cg: &Vector3<f64>, f_hz: f64) -> Matrix6<f64> {
        self.assemble(cg, |m| m.storage_stiffness(f_hz))
    }

    /// The 6×6 loss stiffness `K″(f)` about `cg`: `K` assembled from the imaginary parts
    /// of the mounts' complex rates at `f_hz` (N/m, N·m/rad). Allocation-free.
    pub fn loss_stiffness_matrix_at(&self, cg: &Vector3<f64>, f_hz: f64) -> Matrix6<f64> {
        self.assemble(cg, |m| {
            to_vehicle_axes(&m.axes, &m.rate.dynamic_stiffness(f_hz).map(|c| c.im))
        })
    }

    /// `K = Σ Bᵀ k_i B` in blocks, `k_i = mount_k(mount i)` in vehicle axes.
    #[inline]
    fn assemble(
        &self,
        cg: &Vector3<f64>,
        mount_k: impl Fn(&Mount) -> Matrix3<f64>,
    ) -> Matrix6<f64> {
        let mut ktt = Matrix3::zeros();
        let mut ktr = Matrix3::zeros();
        let mut krr = Matrix3::zeros();
        for m in &self.mounts {
            let k = mount_k(m);
            let s = skew(&(m.position - cg));
            let ks = k * s;
            ktt += k;
            ktr -= ks;
            krr -= s * ks;
        }
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&ktt);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&ktr);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&ktr.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&krr);
        out
    }
}

/// Engine data, SI where it has units.
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    /// Number of cylinders.
    pub cylinders: u32,
    /// Strokes per cycle (2 or 4).
    pub strokes: u32,
    /// Idle speed, rpm.
    pub idle_rpm: f64,
    /// Torque-reaction magnitude about the crank axis, N·m (max torque × gear ratio).
    pub reaction_torque: Option<f64>,
}

impl Engine {
    /// Firing frequency at idle, Hz: `rpm/60 · cylinders · 2/strokes`.
    pub fn idle_firing_frequency_hz(&self) -> f64 {
        self.idle_rpm / 60.0 * self.cylinders as f64 * 2.0 / self.strokes as f64
    }
}

/// The vertical and crank directions, unit vectors in vehicle axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    /// 'Up'; gravity acts along −vertical.
    pub vertical: Unit<Vector3<f64>>,
    /// Crankshaft axis.
    pub crank: Unit<Vector3<f64>>,
    /// The vehicle's forward direction (horizontal), if given (`axes.forward`; the
    /// standard load cases need it).
    pub forward: Option<Unit<Vector3<f64>>>,
    /// The vertical as written in the file.
    pub vertical_spec: AxisSpec,
    /// The crank as written in the file.
    pub crank_spec: AxisSpec,
}

/// Which storage rates the modal solve uses (`[criteria] modal_rates`; `modal_rates`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ModalRates {
    /// The static rates `K′(0)` (the default).
    #[default]
    Static,
    /// The storage rates at one frequency, Hz.
    AtFrequency(f64),
    /// Each mode with the storage rates at its own frequency.
    AtMode,
}

impl ModalRates {
    /// The name as the problem file spells it.
    pub fn name(&self) -> &'static str {
        match self {
            ModalRates::Static => "static",
            ModalRates::AtFrequency(_) => "at_frequency",
            ModalRates::AtMode => "at_mode",
        }
    }
}

/// Default lower limit on the first mode, Hz (`[criteria] lower_limit_hz`, and the
/// optimizer's `f_lo`): mount modes stay clear of the body and suspension modes (1–3 Hz).
pub const DEFAULT_LOWER_LIMIT_HZ: f64 = 5.0;

/// Pass/fail thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Upper limit as a fraction of the idle firing frequency (default 0.707).
    pub upper_limit_factor: f64,
    /// Lower limit on the first mode, Hz (default [`DEFAULT_LOWER_LIMIT_HZ`], 5 Hz: the
    /// floor the optimizer uses too).
    pub lower_limit_hz: f64,
    /// Minimum gap between adjacent modes, Hz (default 1).
    pub min_separation_hz: f64,
    /// Gravitational acceleration, m/s².
    pub gravity: f64,
    /// Which rates the modes use.
    pub modal_rates: ModalRates,
}

impl Default for Criteria {
    fn default() -> Self {
        Self {
            upper_limit_factor: 0.707,
            lower_limit_hz: DEFAULT_LOWER_LIMIT_HZ,
            min_separation_hz: 1.0,
            gravity: 9.80665,
            modal_rates: ModalRates::Static,
        }
    }
}

/// A validated problem: everything in SI, ready for the core.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Problem name.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The file's units, kept so writers can give values back in them.
    pub units: Units,
    /// Directions.
    pub axes: Axes,
    /// Mass properties.
    pub powertrain: Powertrain,
    /// Engine.
    pub engine: Engine,
    /// The mounts.
    pub layout: MountLayout,
    /// Thresholds.
    pub criteria: Criteria,
    /// Suspicious but accepted input, one sentence each.
    pub warnings: Vec<String>,
}

impl Problem {
    /// `M` (kg, kg·m²).
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        self.powertrain.mass_matrix()
    }
    /// `K` about the CG.
    pub fn stiffness_matrix(&self) -> Matrix6<f64> {
        self.layout.stiffness_matrix(&self.powertrain.cg)
    }
    /// Idle firing frequency, Hz.
    pub fn firing_frequency_hz(&self) -> f64 {
        self.engine.idle_firing_frequency_hz()
    }
    /// `upper_limit_factor × firing frequency`, Hz.
    pub fn upper_limit_hz(&self) -> f64 {
        self.criteria.upper_limit_factor * self.firing_frequency_hz()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn mount(p: [f64; 3], k: [f64; 3], axes: Matrix3<f64>) -> Mount {
        Mount {
            name: "m".into(),
            position: Vector3::from(p),
            rate: RateModel::constant(Vector3::from(k)),
            axes,
            orientation_source: OrientationSource::Default,
            body_point: None,
            note: None,
            part: None,
            rate_tolerance: None,
        }
    }

    #[test]
    fn block_assembly_equals_bt_k_b() {
        let r = EulerSequence::EulerZxz.matrix([0.3, -0.8, 1.9]);
        let layout = MountLayout {
            mounts: vec![
                mount([0.1, -0.2, 0.35], [1e5, 7e5, 2e5], r),
                mount([-0.4, 0.05, -0.3], [3e5, 1e5, 5e4], Matrix3::identity()),
            ],
        };
        let cg = Vector3::new(0.02, 0.01, -0.03);
        let k = layout.stiffness_matrix(&cg);
        let mut reference = Matrix6::zeros();
        for m in &layout.mounts {
            let b = MountLayout::point_matrix(&(m.position - cg));
            reference += b.transpose() * m.static_stiffness() * b;
        }
        assert_relative_eq!(k, reference, max_relative = 1e-14, epsilon = 1e-9);
        assert_relative_eq!(k, k.transpose(), epsilon = 1e-9);
    }

    #[test]
    fn static_stiffness_has_rates_as_eigenvalues() {
        let r = EulerSequence::EulerZyx.matrix([0.2, 0.5, -0.4]);
        let m = mount([0.0; 3], [1.0, 2.0, 3.0], r);
        let k = m.static_stiffness();
        assert_relative_eq!(k * r.column(1), 2.0 * r.column(1), epsilon = 1e-14);
        assert_relative_eq!(k.trace(), 6.0, epsilon = 1e-14);
        // Constant rates: the same at every frequency, and real.
        assert_eq!(m.storage_stiffness(30.0), k);
        assert_eq!(m.dynamic_stiffness(30.0).map(|c| c.re), k);
        let layout = MountLayout {
            mounts: vec![m.clone(), mount([0.3, -0.1, 0.2], [4.0, 5.0, 6.0], r)],
        };
        let cg = Vector3::new(0.01, 0.0, -0.02);
        assert_eq!(
            layout.stiffness_matrix_at(&cg, 80.0),
            layout.stiffness_matrix(&cg)
        );
    }

    #[test]
    fn firing_frequency_of_thesis_engine() {
        let e = Engine {
            cylinders: 4,
            strokes: 4,
            idle_rpm: 1000.0,
            reaction_torque: None,
        };
        assert_relative_eq!(e.idle_firing_frequency_hz(), 100.0 / 3.0, epsilon = 1e-12);
    }
}
