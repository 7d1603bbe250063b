//! A mount's rate model: the stiffness of its three local springs u, v, w, statically and
//! at a frequency.
//!
//! Every consumer of mount rates (assembly of `K`, statics, the objective's rate ratios,
//! the design space, tolerances, the modal-basis sweep, the full vehicle) reads them
//! through [`RateModel`]; nothing else knows how a rate is represented.
//!
//! Per local direction `a ∈ {u, v, w}` the model gives the complex dynamic stiffness
//!
//! - `K*_a(f) = K′_a(f) + i K″_a(f)` (N/m) at frequency `f` (Hz), `ω = 2πf`;
//! - the storage rate `K′_a(f)` and the loss factor `η_a(f) = K″_a / K′_a` (0 where
//!   `K′_a = 0`);
//! - the static rate `k_a = K′_a(f → 0)`: the rate of the statics, and the rate today's
//!   modes use (`modal_rates = "static"`).
//!
//! In vehicle axes a mount is `k = R diag(k_a) Rᵀ` ([`to_vehicle_axes`]), `R`'s columns
//! the local axes; with complex rates `K* = R diag(K′) Rᵀ + i R diag(K″) Rᵀ`, since `R`
//! is real.
//!
//! Each direction has its own law ([`AxisRate`], closed forms in [`law`]): constant (the
//! default, `K* = k`), hysteretic, Kelvin–Voigt, fractional (Bagley–Torvik), Maxwell /
//! Prony, a measured table ([`table`]) or the lumped hydraulic model ([`hydraulic`]).
//! Their validation from the problem file is `problem::rate_spec`. Which rates the modes
//! use (`static`, at one frequency, or at each mode's own frequency) is `modal_rates`.
//! The fast paths that assume frequency-independent rates ask
//! [`RateModel::is_frequency_independent`] or use [`RateModel::static_rates`] and say
//! so in their docs:
//!
//! - `MountLayout::stiffness_matrix` and the batched evaluators (`design`, `optimize`):
//!   the modes are solved with the static rates;
//! - the tolerance sweep's modal-basis form `A = Σ_s k_s h_s h_sᵀ` (`tolerance::sweep`):
//!   linear in one scalar rate per spring, exact at one fixed frequency (static today);
//!   rates at each mode's own frequency make it a fixed-point iteration per mode;
//! - the Craig–Bampton rank-3 mount update (`vehicle::cb`): the same, one real rate
//!   per local axis.
//!
//! Scaling (the optimizer's rate variables, tolerance factors) scales a direction's whole
//! curve: `K*_a(f) → s K*_a(f)`, so the loss factor is unchanged.
//! [`RateModel::set_static_rate`] scales a direction so its static rate becomes the given
//! value (for the constant model: sets it exactly, bit for bit).
//!
//! Units: N/m, Hz. Reference: `shared/pms-model.md`; `shared/notes/mount-dynamics.md`.

pub mod hydraulic;
pub mod law;
pub mod table;

pub use hydraulic::Hydraulic;
pub use law::{AxisRate, RateLaw, MAX_PRONY_TERMS};
pub use table::RateTable;

use nalgebra::{Complex, Matrix3, Vector3};

/// A mount's rates along its local axes u, v, w: static, storage and complex dynamic
/// stiffness (N/m) at a frequency (Hz). See the module docs.
#[derive(Debug, PartialEq)]
pub struct RateModel {
    axes: [AxisRate; 3],
    /// `axes[a].static_rate()`, kept by every mutator: the static rates are what the hot
    /// paths read (assembly of `K` per design), so they cost a load, not a branch per law.
    statics: Vector3<f64>,
}

impl Clone for RateModel {
    fn clone(&self) -> Self {
        RateModel {
            axes: self.axes.clone(),
            statics: self.statics,
        }
    }

    /// Direction by direction ([`AxisRate`]'s `clone_from`: a shared law copies only its
    /// scale), so that resetting a design's layout to the nominal one is a few copies.
    #[inline]
    fn clone_from(&mut self, source: &Self) {
        for (a, s) in self.axes.iter_mut().zip(&source.axes) {
            a.clone_from(s);
        }
        self.statics = source.statics;
    }
}

impl RateModel {
    /// Constant rates `[ku, kv, kw]`, N/m: `K*(f) = k` at every frequency.
    #[inline]
    pub fn constant(rates: Vector3<f64>) -> Self {
        RateModel {
            axes: [0, 1, 2].map(|a| AxisRate::Constant(rates[a])),
            statics: rates,
        }
    }

    /// One law per local direction u, v, w.
    pub fn from_laws(axes: [AxisRate; 3]) -> Self {
        let statics = Vector3::new(
            axes[0].static_rate(),
            axes[1].static_rate(),
            axes[2].static_rate(),
        );
        RateModel { axes, statics }
    }

    /// The law of local direction `axis` (0 = u, 1 = v, 2 = w).
    pub fn law(&self, axis: usize) -> &AxisRate {
        &self.axes[axis]
    }

    /// Whether every direction's storage rate is its static rate at every frequency
    /// (constant and Kelvin–Voigt laws): modes with storage rates are the static modes.
    #[inline]
    pub fn has_constant_storage(&self) -> bool {
        self.axes.iter().all(AxisRate::has_constant_storage)
    }

    /// The static rates `[ku, kv, kw]` (`K′` as `f → 0`), N/m: the rates of the statics
    /// and of today's modes. Allocation-free.
    #[inline]
    pub fn static_rates(&self) -> Vector3<f64> {
        self.statics
    }

    /// The static rate along local axis `axis` (0 = u, 1 = v, 2 = w), N/m.
    #[inline]
    pub fn static_rate(&self, axis: usize) -> f64 {
        self.statics[axis]
    }

    /// The storage rates `K′(f)` along u, v, w at `f_hz`, N/m.
    #[inline]
    pub fn storage_rates(&self, f_hz: f64) -> Vector3<f64> {
        Vector3::new(
            self.axes[0].storage(f_hz),
            self.axes[1].storage(f_hz),
            self.axes[2].storage(f_hz),
        )
    }

    /// The complex dynamic stiffness `K*(f) = K′ + iK″` along u, v, w at `f_hz`, N/m.
    #[inline]
    pub fn dynamic_stiffness(&self, f_hz: f64) -> Vector3<Complex<f64>> {
        Vector3::new(
            self.axes[0].dynamic(f_hz),
            self.axes[1].dynamic(f_hz),
            self.axes[2].dynamic(f_hz),
        )
    }

    /// The loss factors `η = K″/K′` along u, v, w at `f_hz` (0 where `K′ = 0`).
    pub fn loss_factors(&self, f_hz: f64) -> Vector3<f64> {
        self.dynamic_stiffness(f_hz)
            .map(|k| if k.re == 0.0 { 0.0 } else { k.im / k.re })
    }

    /// Whether `K*(f)` is the same real rate at every frequency in every direction (then
    /// the static rates are the rates at any frequency, and modes need no iteration).
    #[inline]
    pub fn is_frequency_independent(&self) -> bool {
        self.axes.iter().all(AxisRate::is_frequency_independent)
    }

    /// Scale every direction's whole curve by `factor`: `K*(f) → factor · K*(f)`.
    #[inline]
    pub fn scale(&mut self, factor: f64) {
        for (a, k) in self.axes.iter_mut().zip(self.statics.iter_mut()) {
            a.scale(factor);
            *k = a.static_rate();
        }
    }

    /// Scale direction `axis`'s whole curve by `factor`.
    #[inline]
    pub fn scale_axis(&mut self, axis: usize, factor: f64) {
        self.axes[axis].scale(factor);
        self.statics[axis] = self.axes[axis].static_rate();
    }

    /// Scale direction `axis`'s curve so that its static rate becomes `rate` (N/m); for
    /// the constant model the rate is set exactly.
    #[inline]
    pub fn set_static_rate(&mut self, axis: usize, rate: f64) {
        self.axes[axis].set_static_rate(rate);
        self.statics[axis] = self.axes[axis].static_rate();
    }
}

/// A mount's 3×3 stiffness in vehicle axes, `R diag(k) Rᵀ = Σ_a k_a r_a r_aᵀ` (N/m), the
/// columns `r_a` of `axes` being the local axes. Allocation-free.
#[inline]
pub fn to_vehicle_axes(axes: &Matrix3<f64>, rates: &Vector3<f64>) -> Matrix3<f64> {
    let mut k = Matrix3::zeros();
    for a in 0..3 {
        let c = axes.column(a);
        k += rates[a] * c * c.transpose();
    }
    k
}

/// The complex stiffness in vehicle axes, `R diag(K′) Rᵀ + i R diag(K″) Rᵀ` (N/m).
pub fn dynamic_to_vehicle_axes(
    axes: &Matrix3<f64>,
    rates: &Vector3<Complex<f64>>,
) -> Matrix3<Complex<f64>> {
    let re = to_vehicle_axes(axes, &rates.map(|k| k.re));
    let im = to_vehicle_axes(axes, &rates.map(|k| k.im));
    re.zip_map(&im, Complex::new)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::EulerSequence;
    use approx::assert_relative_eq;

    fn model() -> RateModel {
        RateModel::constant(Vector3::new(1.5e5, 4.0e5, 9.0e4))
    }

    #[test]
    fn constant_k_star_is_real_and_equal_at_every_frequency() {
        let m = model();
        let k = m.static_rates();
        assert!(m.is_frequency_independent());
        for f in [0.0, 1e-3, 8.0, 33.3, 150.0, 1e4] {
            let ks = m.dynamic_stiffness(f);
            for a in 0..3 {
                assert_eq!(ks[a].re, k[a]);
                assert_eq!(ks[a].im, 0.0);
            }
            assert_eq!(m.storage_rates(f), k);
            assert_eq!(m.loss_factors(f), Vector3::zeros());
        }
        assert_eq!(m.static_rate(1), 4.0e5);
    }

    #[test]
    fn scaling_scales_the_whole_curve_and_keeps_the_loss() {
        let mut m = model();
        let k0 = m.static_rates();
        m.scale(2.0);
        assert_eq!(m.static_rates(), 2.0 * k0);
        m.scale_axis(2, 0.25);
        assert_eq!(m.static_rate(2), 0.5 * k0[2]);
        assert_eq!(m.static_rate(0), 2.0 * k0[0]);
        for f in [0.0, 12.0, 100.0] {
            assert_eq!(m.dynamic_stiffness(f)[2].re, 0.5 * k0[2]);
            assert_eq!(m.loss_factors(f), Vector3::zeros());
        }
        m.set_static_rate(1, 7.0e4);
        assert_eq!(m.static_rate(1), 7.0e4);
        assert_eq!(m.storage_rates(40.0)[1], 7.0e4);
        // The kept static rates are the laws' own, after every kind of change.
        let mut f = RateModel::from_laws([
            AxisRate::fractional(1e5, 1.2e4, 0.3),
            AxisRate::Constant(2e5),
            AxisRate::hysteretic(3e5, 3.6e5, 0.1),
        ]);
        let nominal = f.clone();
        f.scale(1.3);
        f.scale_axis(0, 0.7);
        f.set_static_rate(2, 4e5);
        let check = |m: &RateModel| {
            for a in 0..3 {
                assert_eq!(m.static_rate(a), m.law(a).static_rate());
            }
        };
        check(&f);
        f.clone_from(&nominal);
        check(&f);
        assert_eq!(f, nominal);
        // Bit-identical to the plain vector operations it replaces.
        let mut v = k0;
        v *= 1.1;
        let mut m = model();
        m.scale(1.1);
        assert_eq!(m.static_rates(), v);
    }

    #[test]
    fn vehicle_axes_stiffness_has_the_rates_as_eigenvalues() {
        let r = EulerSequence::EulerZyx.matrix([0.2, 0.5, -0.4]);
        let m = model();
        let rates = m.static_rates();
        let k = to_vehicle_axes(&r, &rates);
        assert_relative_eq!(k, k.transpose(), epsilon = 1e-9);
        for a in 0..3 {
            assert_relative_eq!(
                k * r.column(a),
                rates[a] * r.column(a),
                max_relative = 1e-13,
                epsilon = 1e-8
            );
        }
        let mut ev: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
        ev.sort_by(f64::total_cmp);
        let mut want: Vec<f64> = rates.iter().copied().collect();
        want.sort_by(f64::total_cmp);
        for (e, w) in ev.iter().zip(&want) {
            assert_relative_eq!(e, w, max_relative = 1e-12);
        }
        assert_relative_eq!(k.trace(), rates.sum(), max_relative = 1e-14);
    }

    #[test]
    fn complex_vehicle_axes_stiffness_splits_into_storage_and_loss() {
        let r = EulerSequence::EulerZxz.matrix([0.3, -0.8, 1.9]);
        let ks = Vector3::new(
            Complex::new(1e5, 2e4),
            Complex::new(3e5, 0.0),
            Complex::new(5e4, 1e4),
        );
        let k = dynamic_to_vehicle_axes(&r, &ks);
        for a in 0..3 {
            let c = r.column(a).map(|x| Complex::new(x, 0.0));
            let kc = k * c;
            for i in 0..3 {
                assert_relative_eq!(kc[i].re, (ks[a] * c[i]).re, epsilon = 1e-8);
                assert_relative_eq!(kc[i].im, (ks[a] * c[i]).im, epsilon = 1e-8);
            }
        }
        // The constant model's complex stiffness is the real one.
        let m = model();
        let kd = dynamic_to_vehicle_axes(&r, &m.dynamic_stiffness(25.0));
        let kr = to_vehicle_axes(&r, &m.static_rates());
        assert_eq!(kd.map(|c| c.re), kr);
        assert_eq!(kd.map(|c| c.im), Matrix3::zeros());
    }
}
