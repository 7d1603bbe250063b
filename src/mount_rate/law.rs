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

/// The rate law of one local direction, SI (N/m, s, Hz).
#[derive(Debug, Clone, PartialEq)]
pub enum AxisRate {
    /// `K* = k` at every frequency.
    Constant(f64),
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
    /// `K* = k∞ + Σ kᵢ iωτᵢ/(1 + iωτᵢ)` over the first `n` terms `(kᵢ N/m, τᵢ s)`.
    Maxwell {
        /// Static (relaxed) rate `k∞`, N/m.
        k_inf: f64,
        /// Number of terms used.
        n: usize,
        /// Terms `(kᵢ, τᵢ)`.
        terms: [(f64, f64); MAX_PRONY_TERMS],
    },
    /// A measured curve times `scale`.
    Table {
        /// The curve as measured (N/m).
        table: Arc<RateTable>,
        /// Factor on the whole curve.
        scale: f64,
    },
    /// The lumped hydraulic model times `scale`.
    Hydraulic {
        /// The parameters as given.
        model: Hydraulic,
        /// Factor on the whole curve.
        scale: f64,
    },
}

impl AxisRate {
    /// The fractional law with its trigonometric factors.
    pub fn fractional(k0: f64, k1: f64, alpha: f64) -> Self {
        let a = alpha * PI / 2.0;
        AxisRate::Fractional {
            k0,
            k1,
            alpha,
            cos_sin: (a.cos(), a.sin()),
        }
    }

    /// A Prony series from its terms (at most [`MAX_PRONY_TERMS`]; more are ignored, which
    /// validation prevents).
    pub fn maxwell(k_inf: f64, terms: &[(f64, f64)]) -> Self {
        let mut t = [(0.0, 0.0); MAX_PRONY_TERMS];
        let n = terms.len().min(MAX_PRONY_TERMS);
        t[..n].copy_from_slice(&terms[..n]);
        AxisRate::Maxwell { k_inf, n, terms: t }
    }

    /// The static rate `K′(f → 0)` (hysteretic: the given static rate), N/m.
    #[inline]
    pub fn static_rate(&self) -> f64 {
        match self {
            AxisRate::Constant(k) => *k,
            AxisRate::Hysteretic { k_static, .. } => *k_static,
            AxisRate::KelvinVoigt { k, .. } => *k,
            AxisRate::Fractional { k0, .. } => *k0,
            AxisRate::Maxwell { k_inf, .. } => *k_inf,
            AxisRate::Table { table, scale } => scale * table.static_rate(),
            AxisRate::Hydraulic { model, scale } => scale * model.static_rate(),
        }
    }

    /// `K*(f)`, N/m (`f ≤ 0`: the static rate, real).
    pub fn dynamic(&self, f_hz: f64) -> Complex<f64> {
        if f_hz <= 0.0 {
            return Complex::new(self.static_rate(), 0.0);
        }
        let w = 2.0 * PI * f_hz;
        match self {
            AxisRate::Constant(k) => Complex::new(*k, 0.0),
            AxisRate::Hysteretic { k_dyn, eta, .. } => Complex::new(*k_dyn, k_dyn * eta),
            AxisRate::KelvinVoigt { k, c } => Complex::new(*k, w * c),
            AxisRate::Fractional {
                k0,
                k1,
                alpha,
                cos_sin: (c, s),
            } => {
                let m = k1 * w.powf(*alpha);
                Complex::new(k0 + m * c, m * s)
            }
            AxisRate::Maxwell { k_inf, n, terms } => {
                let mut out = Complex::new(*k_inf, 0.0);
                for &(k, tau) in &terms[..*n] {
                    let wt = w * tau;
                    let d = 1.0 + wt * wt;
                    out += Complex::new(k * wt * wt / d, k * wt / d);
                }
                out
            }
            AxisRate::Table { table, scale } => table.dynamic(f_hz) * *scale,
            AxisRate::Hydraulic { model, scale } => model.dynamic(f_hz) * *scale,
        }
    }

    /// The storage rate `K′(f)`, N/m.
    #[inline]
    pub fn storage(&self, f_hz: f64) -> f64 {
        match self {
            AxisRate::Constant(k) => *k,
            AxisRate::KelvinVoigt { k, .. } => *k,
            _ => self.dynamic(f_hz).re,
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
        matches!(self, AxisRate::Constant(_) | AxisRate::KelvinVoigt { .. })
    }

    /// `K*(f) → s K*(f)`.
    pub fn scale(&mut self, s: f64) {
        match self {
            AxisRate::Constant(k) => *k *= s,
            AxisRate::Hysteretic {
                k_static, k_dyn, ..
            } => {
                *k_static *= s;
                *k_dyn *= s;
            }
            AxisRate::KelvinVoigt { k, c } => {
                *k *= s;
                *c *= s;
            }
            AxisRate::Fractional { k0, k1, .. } => {
                *k0 *= s;
                *k1 *= s;
            }
            AxisRate::Maxwell { k_inf, n, terms } => {
                *k_inf *= s;
                for t in &mut terms[..*n] {
                    t.0 *= s;
                }
            }
            AxisRate::Table { scale, .. } | AxisRate::Hydraulic { scale, .. } => *scale *= s,
        }
    }

    /// Scale the curve so the static rate becomes `value` (N/m); the constant law is set
    /// exactly (bit for bit). A curve with a zero static rate is set to the constant
    /// `value` (validation allows a zero static rate only for the constant law).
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
            AxisRate::Hysteretic { .. } => "hysteretic",
            AxisRate::KelvinVoigt { .. } => "kelvin_voigt",
            AxisRate::Fractional { .. } => "fractional",
            AxisRate::Maxwell { .. } => "maxwell",
            AxisRate::Table { .. } => "table",
            AxisRate::Hydraulic { .. } => "hydraulic",
        }
    }

    /// The measured range of a table law, Hz.
    pub fn table_range_hz(&self) -> Option<(f64, f64)> {
        match self {
            AxisRate::Table { table, .. } => Some(table.range_hz()),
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
        let l = AxisRate::Hysteretic {
            k_static: 1e5,
            k_dyn: 1.4e5,
            eta: 0.12,
        };
        assert_eq!(l.static_rate(), 1e5);
        for f in FREQS {
            let k = l.dynamic(f);
            assert_eq!((k.re, k.im), (1.4e5, 1.4e5 * 0.12));
            assert_eq!(l.storage(f), 1.4e5);
        }
    }

    #[test]
    fn kelvin_voigt_loss_grows_with_frequency() {
        let l = AxisRate::KelvinVoigt { k: 2e5, c: 300.0 };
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
            AxisRate::Hysteretic {
                k_static: 1e5,
                k_dyn: 1.3e5,
                eta: 0.1,
            },
            AxisRate::KelvinVoigt { k: 1e5, c: 200.0 },
            AxisRate::fractional(1e5, 1.2e4, 0.3),
            AxisRate::maxwell(1e5, &[(3e4, 0.01)]),
            AxisRate::Hydraulic {
                model: super::super::hydraulic::tests_support::notes_mount(),
                scale: 1.0,
            },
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
}
