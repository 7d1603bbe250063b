//! The rate laws of one local direction: closed forms of `K*(f) = K′ + iK″` (N/m).
//!
//! With `ω = 2πf`:
//!
//! | law | `K*(ω)` | static rate |
//! | --- | --- | --- |
//! | constant | `k` | `k` |
//! | hysteretic | `k_dyn (1 + iη)` for `f > 0` | `k` (given; `k_dyn` = `dynamic_ratio · k` or given) |
//! | Kelvin–Voigt | `k + iωc` | `k` |
//! | fractional (Bagley–Torvik) | `k₀ + k₁ (iω)^α`, `(iω)^α = ω^α (cos απ/2 + i sin απ/2)` | `k₀` |
//! | Maxwell / Prony | `k∞ + Σ kᵢ iωτᵢ / (1 + iωτᵢ)` = `k∞ + Σ kᵢ (ω²τᵢ² + iωτᵢ)/(1 + ω²τᵢ²)` | `k∞` |
//! | table | measured `K′(f) (1 + iη(f))`, [`super::table`] | `K′` at the lowest frequency |
//! | hydraulic | [`super::hydraulic`] | `k_r + A_p²/(C₁ + C₂)` |
//!
//! Scaling by `s` multiplies the whole curve (`K* → s K*`; loss factors unchanged).
//!
//! References: Bagley & Torvik, J. Rheol. 27, 1983 (fractional); `shared/notes/
//! mount-dynamics.md`; issue 12.

use super::hydraulic::Hydraulic;
use super::table::RateTable;
use nalgebra::Complex;
use std::f64::consts::PI;
use std::sync::Arc;

/// The most terms of a Prony series.
pub const MAX_PRONY_TERMS: usize = 8;

/// A frequency-dependent law of one local direction as the problem file gives it, before
/// any scaling (N/m, N·s/m, s, Hz). Shared (behind an `Arc`) by every copy of a layout:
/// the optimizer's and the sweeps' per-design layouts only change an [`AxisRate`]'s scale.
#[derive(Debug, Clone, PartialEq)]
pub enum RateLaw {
    /// `K* = k_dyn (1 + iη)` for `f > 0`; static rate `k_static`.
    Hysteretic {
        /// Static rate, N/m.
        k_static: f64,
        /// Dynamic storage rate, N/m.
        k_dyn: f64,
        /// Loss factor η.
        eta: f64,
    },
    /// `K* = k + iωc`.
    KelvinVoigt {
        /// Rate, N/m.
        k: f64,
        /// Viscous damping, N·s/m.
        c: f64,
    },
    /// `K* = k₀ + k₁ (iω)^α`.
    Fractional {
        /// Static rate `k₀`, N/m.
        k0: f64,
        /// `k₁`, N·s^α/m.
        k1: f64,
        /// Order α, 0 < α < 1.
        alpha: f64,
        /// `cos(απ/2)`, `sin(απ/2)`, kept with α.
        cos_sin: (f64, f64),
    },
    /// `K* = k∞ + Σ kᵢ iωτᵢ/(1 + iωτᵢ)` over the terms `(kᵢ N/m, τᵢ s)`.
    Maxwell {
        /// Static (relaxed) rate `k∞`, N/m.
        k_inf: f64,
        /// Terms `(kᵢ, τᵢ)` (validation allows at most [`MAX_PRONY_TERMS`]).
        terms: Vec<(f64, f64)>,
    },
    /// A measured curve (N/m).
    Table(RateTable),
    /// The lumped hydraulic model.
    Hydraulic(Hydraulic),
}

impl RateLaw {
    /// The static rate `K′(f → 0)` of the law times `s` (hysteretic: the given static
    /// rate), N/m. Each parameter is scaled before the formula, so a law scaled once is
    /// bit for bit the law with scaled parameters.
    #[inline]
    fn static_rate(&self, s: f64) -> f64 {
        match self {
            RateLaw::Hysteretic { k_static, .. } => k_static * s,
            RateLaw::KelvinVoigt { k, .. } => k * s,
            RateLaw::Fractional { k0, .. } => k0 * s,
            RateLaw::Maxwell { k_inf, .. } => k_inf * s,
            RateLaw::Table(table) => s * table.static_rate(),
            RateLaw::Hydraulic(model) => s * model.static_rate(),
        }
    }

    /// `s K*(f)` for `f > 0`, N/m, with `ω = 2πf` (the closed forms of the module docs).
    fn dynamic(&self, s: f64, f_hz: f64) -> Complex<f64> {
        let w = 2.0 * PI * f_hz;
        match self {
            RateLaw::Hysteretic { k_dyn, eta, .. } => {
                let k = k_dyn * s;
                Complex::new(k, k * eta)
            }
            RateLaw::KelvinVoigt { k, c } => Complex::new(k * s, w * (c * s)),
            RateLaw::Fractional {
                k0,
                k1,
                alpha,
                cos_sin: (c, si),
            } => {
                let m = (k1 * s) * w.powf(*alpha);
                Complex::new(k0 * s + m * c, m * si)
            }
            RateLaw::Maxwell { k_inf, terms } => {
                let mut out = Complex::new(k_inf * s, 0.0);
                for &(k, tau) in terms {
                    let (k, wt) = (k * s, w * tau);
                    let d = 1.0 + wt * wt;
                    out += Complex::new(k * wt * wt / d, k * wt / d);
                }
                out
            }
            RateLaw::Table(table) => table.dynamic(f_hz) * s,
            RateLaw::Hydraulic(model) => model.dynamic(f_hz) * s,
        }
    }
}

/// The rate law of one local direction, SI (N/m, s, Hz): a constant rate, or a shared
/// [`RateLaw`] times a scale (the optimizer's rate variables and the tolerance factors
/// scale the whole curve). Small (24 bytes) so that the per-design copies of a layout
/// stay cheap.
#[derive(Debug, PartialEq)]
pub enum AxisRate {
    /// `K* = k` at every frequency.
    Constant(f64),
    /// `scale · K*_law(f)`.
    Curve {
        /// The law as given.
        law: Arc<RateLaw>,
        /// Factor on the whole curve.
        scale: f64,
    },
}

impl Clone for AxisRate {
    fn clone(&self) -> Self {
        match self {
            AxisRate::Constant(k) => AxisRate::Constant(*k),
            AxisRate::Curve { law, scale } => AxisRate::Curve {
                law: Arc::clone(law),
                scale: *scale,
            },
        }
    }

    /// The per-design reset of the search and the sweeps: the same law only copies its
    /// scale (no reference counting).
    #[inline]
    fn clone_from(&mut self, source: &Self) {
        match (self, source) {
            (AxisRate::Constant(k), AxisRate::Constant(k0)) => *k = *k0,
            (AxisRate::Curve { law, scale }, AxisRate::Curve { law: l0, scale: s0 })
                if Arc::ptr_eq(law, l0) =>
            {
                *scale = *s0
            }
            (this, _) => *this = source.clone(),
        }
    }
}

impl AxisRate {
    /// An unscaled law.
    fn curve(law: RateLaw) -> Self {
        AxisRate::Curve {
            law: Arc::new(law),
            scale: 1.0,
        }
    }

    /// The hysteretic law: static rate `k_static`, dynamic storage rate `k_dyn` (N/m) and
    /// loss factor `eta`.
    pub fn hysteretic(k_static: f64, k_dyn: f64, eta: f64) -> Self {
        Self::curve(RateLaw::Hysteretic {
            k_static,
            k_dyn,
            eta,
        })
    }

    /// The Kelvin–Voigt law: rate `k` (N/m) and damping `c` (N·s/m).
    pub fn kelvin_voigt(k: f64, c: f64) -> Self {
        Self::curve(RateLaw::KelvinVoigt { k, c })
    }

    /// The fractional law with its trigonometric factors.
    pub fn fractional(k0: f64, k1: f64, alpha: f64) -> Self {
        let a = alpha * PI / 2.0;
        Self::curve(RateLaw::Fractional {
            k0,
            k1,
            alpha,
            cos_sin: (a.cos(), a.sin()),
        })
    }

    /// A Prony series from its terms `(kᵢ N/m, τᵢ s)`.
    pub fn maxwell(k_inf: f64, terms: &[(f64, f64)]) -> Self {
        Self::curve(RateLaw::Maxwell {
            k_inf,
            terms: terms.to_vec(),
        })
    }

    /// A measured curve times `scale`.
    pub fn table(table: RateTable, scale: f64) -> Self {
        AxisRate::Curve {
            law: Arc::new(RateLaw::Table(table)),
            scale,
        }
    }

    /// The lumped hydraulic model times `scale`.
    pub fn hydraulic(model: Hydraulic, scale: f64) -> Self {
        AxisRate::Curve {
            law: Arc::new(RateLaw::Hydraulic(model)),
            scale,
        }
    }

    /// The static rate `K′(f → 0)` (hysteretic: the given static rate), N/m.
    #[inline]
    pub fn static_rate(&self) -> f64 {
        match self {
            AxisRate::Constant(k) => *k,
            AxisRate::Curve { law, scale } => law.static_rate(*scale),
        }
    }

    /// `K*(f)`, N/m (`f ≤ 0`: the static rate, real).
    pub fn dynamic(&self, f_hz: f64) -> Complex<f64> {
        match self {
            AxisRate::Constant(k) => Complex::new(*k, 0.0),
            _ if f_hz <= 0.0 => Complex::new(self.static_rate(), 0.0),
            AxisRate::Curve { law, scale } => law.dynamic(*scale, f_hz),
        }
    }

    /// The storage rate `K′(f)`, N/m.
    #[inline]
    pub fn storage(&self, f_hz: f64) -> f64 {
        match self {
            AxisRate::Constant(k) => *k,
            AxisRate::Curve { law, scale } => match **law {
                RateLaw::KelvinVoigt { k, .. } => k * scale,
                _ => self.dynamic(f_hz).re,
            },
        }
    }

    /// The storage rate's rise above the static rate, `K′(f) − K′(0)`, when it is
    /// `c ω^α` for every `f > 0` (fractional: `c = k₁ cos(απ/2)`; hysteretic: α = 0,
    /// `c = k_dyn − k_static`), as `(c N/m, α)`; `None` for the other laws. Lets a solver
    /// sum the springs of one α once (`modal_rates::rayleigh`).
    pub fn storage_rise_power(&self) -> Option<(f64, f64)> {
        let AxisRate::Curve { law, scale } = self else {
            return None;
        };
        match **law {
            RateLaw::Fractional {
                k1,
                alpha,
                cos_sin: (c, _),
                ..
            } => Some((k1 * scale * c, alpha)),
            RateLaw::Hysteretic {
                k_static, k_dyn, ..
            } => Some(((k_dyn - k_static) * scale, 0.0)),
            _ => None,
        }
    }

    /// Whether `K*(f)` is one real rate at every frequency.
    #[inline]
    pub fn is_frequency_independent(&self) -> bool {
        matches!(self, AxisRate::Constant(_))
    }

    /// Whether the storage rate `K′(f)` is the static rate at every frequency (constant,
    /// Kelvin–Voigt): modes at any frequency are then the static modes.
    #[inline]
    pub fn has_constant_storage(&self) -> bool {
        match self {
            AxisRate::Constant(_) => true,
            AxisRate::Curve { law, .. } => matches!(**law, RateLaw::KelvinVoigt { .. }),
        }
    }

    /// `K*(f) → s K*(f)`.
    #[inline]
    pub fn scale(&mut self, s: f64) {
        match self {
            AxisRate::Constant(k) => *k *= s,
            AxisRate::Curve { scale, .. } => *scale *= s,
        }
    }

    /// Scale the curve so the static rate becomes `value` (N/m); the constant law is set
    /// exactly (bit for bit). A curve with a zero static rate is set to the constant
    /// `value` (validation allows a zero static rate only for the constant law).
    #[inline]
    pub fn set_static_rate(&mut self, value: f64) {
        match self {
            AxisRate::Constant(k) => *k = value,
            _ => {
                let k0 = self.static_rate();
                if k0 > 0.0 {
                    self.scale(value / k0);
                } else {
                    *self = AxisRate::Constant(value);
                }
            }
        }
    }

    /// The law's name as the problem file spells it.
    pub fn name(&self) -> &'static str {
        match self {
            AxisRate::Constant(_) => "static",
            AxisRate::Curve { law, .. } => match **law {
                RateLaw::Hysteretic { .. } => "hysteretic",
                RateLaw::KelvinVoigt { .. } => "kelvin_voigt",
                RateLaw::Fractional { .. } => "fractional",
                RateLaw::Maxwell { .. } => "maxwell",
                RateLaw::Table(_) => "table",
                RateLaw::Hydraulic(_) => "hydraulic",
            },
        }
    }

    /// The measured range of a table law, Hz.
    pub fn table_range_hz(&self) -> Option<(f64, f64)> {
        match self {
            AxisRate::Curve { law, .. } => match &**law {
                RateLaw::Table(table) => Some(table.range_hz()),
                _ => None,
            },
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const FREQS: [f64; 6] = [0.5, 1.0, 8.0, 25.0, 100.0, 400.0];

    #[test]
    fn hysteretic_is_its_closed_form() {
        let l = AxisRate::hysteretic(1e5, 1.4e5, 0.12);
        assert_eq!(l.static_rate(), 1e5);
        for f in FREQS {
            let k = l.dynamic(f);
            assert_eq!((k.re, k.im), (1.4e5, 1.4e5 * 0.12));
            assert_eq!(l.storage(f), 1.4e5);
        }
    }

    #[test]
    fn kelvin_voigt_loss_grows_with_frequency() {
        let l = AxisRate::kelvin_voigt(2e5, 300.0);
        for f in FREQS {
            let k = l.dynamic(f);
            assert_eq!(k.re, 2e5);
            assert_relative_eq!(k.im, 2.0 * PI * f * 300.0, max_relative = 1e-15);
            assert_eq!(l.storage(f), 2e5);
        }
        assert!(l.has_constant_storage() && !l.is_frequency_independent());
    }

    #[test]
    fn fractional_matches_the_complex_power_and_the_notes() {
        let k0 = 1e5;
        let l = AxisRate::fractional(k0, 0.127 * k0, 0.2);
        for f in FREQS {
            let w = 2.0 * PI * f;
            // (iω)^α straight from the complex power, independent of the cos/sin split.
            let want = Complex::new(k0, 0.0) + Complex::new(0.0, w).powf(0.2) * (0.127 * k0);
            let k = l.dynamic(f);
            assert_relative_eq!(k.re, want.re, max_relative = 1e-13);
            assert_relative_eq!(k.im, want.im, max_relative = 1e-13);
        }
        // shared/notes/mount-dynamics.md: |K|/k0 = 1.18, 1.34, 1.45 and η = 0.05, 0.08,
        // 0.10 at 1, 25, 100 Hz.
        for (f, mag, eta) in [(1.0, 1.18, 0.05), (25.0, 1.34, 0.08), (100.0, 1.45, 0.10)] {
            let k = l.dynamic(f);
            assert!(
                (k.norm() / k0 - mag).abs() < 0.006,
                "{f}: {}",
                k.norm() / k0
            );
            assert!((k.im / k.re - eta).abs() < 0.006, "{f}: {}", k.im / k.re);
        }
        assert_eq!(l.dynamic(0.0).re, k0);
    }

    #[test]
    fn maxwell_terms_are_debye_peaks() {
        let l = AxisRate::maxwell(1e5, &[(3e4, 0.01), (2e4, 0.001)]);
        for f in FREQS {
            let w = 2.0 * PI * f;
            let mut want = Complex::new(1e5, 0.0);
            for (k, tau) in [(3e4, 0.01), (2e4, 0.001)] {
                let iwt = Complex::new(0.0, w * tau);
                want += iwt / (iwt + 1.0) * k;
            }
            let k = l.dynamic(f);
            assert_relative_eq!(k.re, want.re, max_relative = 1e-14);
            assert_relative_eq!(k.im, want.im, max_relative = 1e-14);
        }
        // A single term's loss peaks at ωτ = 1 with K″ = k/2.
        let one = AxisRate::maxwell(1e5, &[(3e4, 0.01)]);
        let f = 1.0 / (2.0 * PI * 0.01);
        assert_relative_eq!(one.dynamic(f).im, 1.5e4, max_relative = 1e-14);
        assert_relative_eq!(one.dynamic(f).re, 1.15e5, max_relative = 1e-14);
        // High frequency: k∞ + Σ kᵢ.
        assert_relative_eq!(l.dynamic(1e7).re, 1.5e5, max_relative = 1e-6);
    }

    #[test]
    fn scaling_keeps_the_loss_factor_and_sets_the_static_rate() {
        let laws = [
            AxisRate::hysteretic(1e5, 1.3e5, 0.1),
            AxisRate::kelvin_voigt(1e5, 200.0),
            AxisRate::fractional(1e5, 1.2e4, 0.3),
            AxisRate::maxwell(1e5, &[(3e4, 0.01)]),
            AxisRate::hydraulic(super::super::hydraulic::tests_support::notes_mount(), 1.0),
        ];
        for l in laws {
            let mut s = l.clone();
            s.set_static_rate(2.5e5);
            assert_relative_eq!(s.static_rate(), 2.5e5, max_relative = 1e-15);
            let r = 2.5e5 / l.static_rate();
            for f in FREQS {
                let (a, b) = (l.dynamic(f), s.dynamic(f));
                assert_relative_eq!(b.re, r * a.re, max_relative = 1e-14);
                assert_relative_eq!(b.im, r * a.im, max_relative = 1e-14);
            }
        }
    }

    #[test]
    fn a_law_scaled_once_is_the_law_of_scaled_parameters_bit_for_bit() {
        // The optimizer scales the nominal law once per design; before the laws were shared
        // the parameters themselves were scaled. Both must give the same numbers.
        let s = 1.37;
        let pairs = [
            (
                AxisRate::hysteretic(1e5, 1.3e5, 0.1),
                AxisRate::hysteretic(1e5 * s, 1.3e5 * s, 0.1),
            ),
            (
                AxisRate::kelvin_voigt(1e5, 200.0),
                AxisRate::kelvin_voigt(1e5 * s, 200.0 * s),
            ),
            (
                AxisRate::fractional(1e5, 1.2e4, 0.3),
                AxisRate::fractional(1e5 * s, 1.2e4 * s, 0.3),
            ),
            (
                AxisRate::maxwell(1e5, &[(3e4, 0.01), (2e4, 0.001)]),
                AxisRate::maxwell(1e5 * s, &[(3e4 * s, 0.01), (2e4 * s, 0.001)]),
            ),
        ];
        for (mut scaled, direct) in pairs {
            scaled.scale(s);
            assert_eq!(
                scaled.static_rate(),
                direct.static_rate(),
                "{}",
                direct.name()
            );
            for f in FREQS {
                assert_eq!(
                    scaled.dynamic(f),
                    direct.dynamic(f),
                    "{} {f}",
                    direct.name()
                );
                assert_eq!(scaled.storage(f), direct.storage(f));
            }
        }
    }

    #[test]
    fn a_per_design_reset_shares_the_law_and_copies_the_scale() {
        assert!(std::mem::size_of::<AxisRate>() <= 24);
        let nominal = AxisRate::fractional(1e5, 1.2e4, 0.3);
        let mut design = nominal.clone();
        design.set_static_rate(3e5);
        assert_relative_eq!(design.static_rate(), 3e5, max_relative = 1e-15);
        design.clone_from(&nominal);
        assert_eq!(design, nominal);
        let (AxisRate::Curve { law: a, .. }, AxisRate::Curve { law: b, .. }) = (&design, &nominal)
        else {
            panic!("a fractional law is a curve");
        };
        assert!(Arc::ptr_eq(a, b));
        // A reset across kinds replaces the law.
        let mut c = AxisRate::Constant(5.0);
        c.clone_from(&nominal);
        assert_eq!(c, nominal);
        design.clone_from(&AxisRate::Constant(7.0));
        assert_eq!(design.static_rate(), 7.0);
    }

    #[test]
    fn the_power_rise_is_the_storage_rate_above_the_static_rate() {
        let laws = [
            AxisRate::hysteretic(1e5, 1.3e5, 0.1),
            AxisRate::fractional(1e5, 1.2e4, 0.3),
            AxisRate::fractional(2e5, 3.2e4, 0.45),
        ];
        for mut l in laws {
            l.scale(1.7);
            let (c, alpha) = l.storage_rise_power().unwrap();
            for f in FREQS {
                let want = l.storage(f) - l.static_rate();
                let got = c * (2.0 * PI * f).powf(alpha);
                assert_relative_eq!(got, want, max_relative = 1e-12);
            }
        }
        let others = [
            AxisRate::Constant(3e5),
            AxisRate::kelvin_voigt(1e5, 200.0),
            AxisRate::maxwell(1e5, &[(3e4, 0.01)]),
        ];
        assert!(others.iter().all(|l| l.storage_rise_power().is_none()));
    }
}
