//! The linear lumped model of an inertia-track hydraulic mount.
//!
//! Piston (rubber spring) area `A_p` (m²) pumping fluid from the upper chamber (volume
//! compliance `C₁`, m⁵/N) through the inertia track (inertance `I`, kg/m⁴; resistance `R`,
//! N·s/m⁵) into the lower chamber (compliance `C₂`), in parallel with the rubber rate `k_r`
//! (N/m) and its damping `b_r` (N·s/m). Chamber continuity and the track's momentum give,
//! with the track impedance `Z = iωI + R` and `N = Z + 1/(iωC₂)`,
//!
//! ```text
//! K*(ω) = k_r + iω b_r + (A_p²/C₁) · N / (N + 1/(iωC₁))
//! ```
//!
//! (derivation: `p₁ = (A_p x − V)/C₁`, `p₂ = V/C₂`, `(−ω²I + iωR) V = p₁ − p₂`, force
//! `A_p p₁`; `V` the volume through the track). Limits: `K*(0) = k_r + A_p²/(C₁ + C₂)`,
//! `K*(ω → ∞) → k_r + iωb_r + A_p²/C₁`; the track resonance
//! `f_p = √((1/C₁ + 1/C₂)/I) / 2π`, with a notch of `|K*|` below it and a peak above.
//!
//! A **decoupler** (a free plate) is a second fluid path between the chambers, open while
//! the excitation amplitude is within its gap: its impedance `Z_d = iωI_d + R_d` is in
//! parallel with the track's, `Z = Z_t Z_d / (Z_t + Z_d)`. Whether it is open is decided
//! once, from the amplitude the model is evaluated at (`amplitude ≤ gap`): the model stays
//! linear. With the short, wide decoupler path the track is bypassed up to the decoupler's
//! own resonance (≈ 100–300 Hz).
//!
//! References: Singh, Kim & Flower, J. Sound Vib. 1992; Colgan et al., J. Sound Vib.
//! 184(3), 1995; Christopherson & Jazar, J. Sound Vib. 290, 2006; issue 12.

use nalgebra::Complex;
use std::f64::consts::PI;

/// The parameters of a hydraulic mount, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydraulic {
    /// Rubber (main spring) rate `k_r`, N/m.
    pub rubber_rate: f64,
    /// Rubber damping `b_r`, N·s/m.
    pub rubber_damping: f64,
    /// Effective piston area `A_p`, m².
    pub piston_area: f64,
    /// Upper-chamber volume compliance `C₁`, m⁵/N.
    pub compliance_upper: f64,
    /// Lower-chamber volume compliance `C₂`, m⁵/N.
    pub compliance_lower: f64,
    /// Inertia-track inertance `I`, kg/m⁴.
    pub track_inertance: f64,
    /// Inertia-track resistance `R`, N·s/m⁵.
    pub track_resistance: f64,
    /// The decoupler path `(I_d, R_d)` when it is open at the evaluation amplitude.
    pub open_decoupler: Option<(f64, f64)>,
}

impl Hydraulic {
    /// `K*(0) = k_r + A_p²/(C₁ + C₂)`, N/m (with an open decoupler too: at `ω → 0` the
    /// chambers' compliances are in series whatever the path).
    pub fn static_rate(&self) -> f64 {
        self.rubber_rate
            + self.piston_area * self.piston_area / (self.compliance_upper + self.compliance_lower)
    }

    /// The track resonance `√((1/C₁ + 1/C₂)/I) / 2π`, Hz.
    pub fn track_resonance_hz(&self) -> f64 {
        ((1.0 / self.compliance_upper + 1.0 / self.compliance_lower) / self.track_inertance).sqrt()
            / (2.0 * PI)
    }

    /// `K*(f)`, N/m; `f ≤ 0` gives the static rate.
    pub fn dynamic(&self, f_hz: f64) -> Complex<f64> {
        if f_hz <= 0.0 {
            return Complex::new(self.static_rate(), 0.0);
        }
        let w = 2.0 * PI * f_hz;
        let iw = Complex::new(0.0, w);
        let track = iw * self.track_inertance + self.track_resistance;
        let z = match self.open_decoupler {
            None => track,
            Some((i_d, r_d)) => {
                let dec = iw * i_d + r_d;
                track * dec / (track + dec)
            }
        };
        let n = z + (iw * self.compliance_lower).inv();
        let fluid = self.piston_area * self.piston_area / self.compliance_upper
            * (n / (n + (iw * self.compliance_upper).inv()));
        Complex::new(self.rubber_rate, w * self.rubber_damping) + fluid
    }
}

#[cfg(test)]
pub(crate) mod tests_support {
    use super::Hydraulic;

    /// The plausible set of `shared/notes/mount-dynamics.md`.
    pub fn notes_mount() -> Hydraulic {
        Hydraulic {
            rubber_rate: 2e5,
            rubber_damping: 50.0,
            piston_area: 4e-3,
            compliance_upper: 6.4e-11,
            compliance_lower: 5e-9,
            track_inertance: 4e6,
            track_resistance: 1.5e8,
            open_decoupler: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::notes_mount;
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn limits_at_zero_and_infinity() {
        let h = notes_mount();
        let k0 = h.static_rate();
        assert_relative_eq!(k0, 2e5 + 16e-6 / (6.4e-11 + 5e-9), max_relative = 1e-15);
        // Low frequency: tends to the static rate.
        let lo = h.dynamic(1e-4);
        assert_relative_eq!(lo.re, k0, max_relative = 1e-6);
        assert!(lo.im.abs() / k0 < 1e-3);
        // High frequency: k_r + iωb_r + A²/C₁ (the track blocked by its inertance).
        let f = 1e5;
        let hi = h.dynamic(f);
        let want = 2e5 + 16e-6 / 6.4e-11;
        assert_relative_eq!(hi.re, want, max_relative = 1e-4);
        assert_relative_eq!(hi.im, 2.0 * PI * f * 50.0, max_relative = 1e-3);
    }

    #[test]
    fn notch_peak_and_resonance_where_the_notes_put_them() {
        let h = notes_mount();
        assert_relative_eq!(
            h.track_resonance_hz(),
            ((1.0 / 6.4e-11 + 1.0 / 5e-9) / 4e6_f64).sqrt() / (2.0 * PI),
            max_relative = 1e-15
        );
        assert!((h.track_resonance_hz() - 10.0).abs() < 0.2);
        // Scan |K*| from 0.5 to 30 Hz in 0.01 Hz steps: the minimum (notch) lies below
        // the track resonance, the maximum (peak) above it.
        let mut notch = (f64::INFINITY, 0.0);
        let mut peak = (0.0, 0.0);
        let mut phase = (0.0, 0.0);
        for i in 50..3000 {
            let f = i as f64 * 0.01;
            let k = h.dynamic(f);
            let m = k.norm();
            if m < notch.0 {
                notch = (m, f);
            }
            if m > peak.0 {
                peak = (m, f);
            }
            let a = k.im.atan2(k.re).to_degrees();
            if a > phase.0 {
                phase = (a, f);
            }
        }
        let fp = h.track_resonance_hz();
        assert!(notch.1 < fp && peak.1 > fp && phase.1 > notch.1 && phase.1 < peak.1);
        // The notes' figures (≈ 195 N/mm at 3.8 Hz, ≈ 660 N/mm at 11.4 Hz, ≈ 59° near 8 Hz).
        assert!((notch.0 / 1e3 - 195.0).abs() < 3.0, "{notch:?}");
        assert!((notch.1 - 3.8).abs() < 0.4, "{notch:?}");
        assert!((peak.0 / 1e3 - 660.0).abs() < 10.0, "{peak:?}");
        assert!((peak.1 - 11.4).abs() < 0.3, "{peak:?}");
        assert!((phase.0 - 59.0).abs() < 2.0, "{phase:?}");
        assert!((h.dynamic(100.0).norm() / 1e3 - 454.0).abs() < 5.0);
    }

    #[test]
    fn an_open_decoupler_bypasses_the_track() {
        let closed = notes_mount();
        let open = Hydraulic {
            open_decoupler: Some((2e4, 1e6)),
            ..closed
        };
        // Same static rate; at the track resonance the open decoupler removes the peak:
        // the mount is close to the rubber path plus the chambers in series.
        assert_eq!(open.static_rate(), closed.static_rate());
        let f = 11.4;
        assert!(open.dynamic(f).norm() < 0.5 * closed.dynamic(f).norm());
        assert_relative_eq!(
            open.dynamic(f).re,
            closed.static_rate(),
            max_relative = 0.05
        );
    }
}
