//! The one set of frequency limits of a layout: the band `[f_lo, f_hi]` every rigid-body
//! mode must lie in and the gap adjacent modes must keep. `analyze`'s verdicts and the
//! optimizer's band and separation terms (and so its feasibility) read the same
//! [`FrequencyLimits`], so a design `optimize` calls infeasible for its frequencies never
//! passes `analyze`.
//!
//! Where the numbers come from ([`LimitsSource`]):
//!
//! - `[criteria]`: `lower_limit_hz` (default [`DEFAULT_LOWER_LIMIT_HZ`] = 5 Hz, the floor
//!   the optimizer always had: mount modes stay clear of the body and suspension modes,
//!   1–3 Hz), `upper_limit_factor × f_idle` (default 0.707: isolation starts above √2·fₙ),
//!   `min_separation_hz` (default 1 Hz);
//! - `[optimize.objective]` may override them (`f_lo`, `f_hi`, `separation_hz` or
//!   `separation_ratio`); a file with an `[optimize]` section is then judged by those
//!   numbers in every command.
//!
//! Verdicts: lowest mode `f₁ ≥ f_lo`, highest `f₆ ≤ f_hi`, and every adjacent gap
//! `f_{j+1} − f_j ≥ Δ_j`, `Δ_j` a fixed gap (Hz) or `ratio · f_j`. Frequencies in Hz.

use serde::Serialize;

pub use crate::model::DEFAULT_LOWER_LIMIT_HZ;

/// Required gap between adjacent modes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Separation {
    /// A fixed gap, Hz.
    Hz(f64),
    /// A fraction of the lower mode's frequency.
    Ratio(f64),
}

impl Separation {
    /// The gap required above a mode at `f_lower` Hz, Hz.
    #[inline]
    pub fn required_gap_hz(self, f_lower: f64) -> f64 {
        match self {
            Separation::Hz(d) => d,
            Separation::Ratio(r) => r * f_lower,
        }
    }
}

/// Which table the limits were taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitsSource {
    /// `[criteria]` (with its defaults).
    Criteria,
    /// `[optimize.objective]` (its `f_lo`, `f_hi`, separation, each defaulting to
    /// `[criteria]`).
    OptimizeObjective,
}

impl LimitsSource {
    /// The table's name as the outputs print it.
    pub fn table(self) -> &'static str {
        match self {
            LimitsSource::Criteria => "[criteria]",
            LimitsSource::OptimizeObjective => "[optimize.objective]",
        }
    }
}

/// The frequency limits of a layout (Hz).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrequencyLimits {
    /// Lowest allowed frequency of mode 1, Hz.
    pub lower_hz: f64,
    /// Highest allowed frequency of mode 6, Hz.
    pub upper_hz: f64,
    /// Required gap between adjacent modes.
    pub separation: Separation,
    /// Where the numbers come from.
    pub source: LimitsSource,
}

impl FrequencyLimits {
    /// The limits of `[criteria]`.
    pub fn from_criteria(problem: &crate::model::Problem) -> Self {
        FrequencyLimits {
            lower_hz: problem.criteria.lower_limit_hz,
            upper_hz: problem.upper_limit_hz(),
            separation: Separation::Hz(problem.criteria.min_separation_hz),
            source: LimitsSource::Criteria,
        }
    }

    /// One line stating the limits and their source, e.g. `band 5.00 to 23.57 Hz,
    /// adjacent modes >= 1.00 Hz apart (from [criteria])`.
    pub fn describe(&self) -> String {
        let sep = match self.separation {
            Separation::Hz(d) => format!("adjacent modes >= {d:.2} Hz apart"),
            Separation::Ratio(r) => {
                format!(
                    "adjacent modes >= {:.1} % of the lower one apart",
                    r * 100.0
                )
            }
        };
        format!(
            "band {:.2} to {:.2} Hz, {sep} (from {})",
            self.lower_hz,
            self.upper_hz,
            self.source.table()
        )
    }

    /// Each mode outside the band: `(mode index 0-based, frequency, amount outside)`, Hz.
    pub fn band_excursions(&self, f: &[f64; 6]) -> Vec<(usize, f64, f64)> {
        f.iter()
            .enumerate()
            .filter_map(|(j, &fj)| {
                let out = (self.lower_hz - fj).max(fj - self.upper_hz);
                (out > 0.0).then_some((j, fj, out))
            })
            .collect()
    }

    /// Each adjacent pair closer than required: `(lower mode index 0-based, gap,
    /// required gap)`, Hz.
    pub fn close_pairs(&self, f: &[f64; 6]) -> Vec<(usize, f64, f64)> {
        (0..5)
            .filter_map(|j| {
                let gap = f[j + 1] - f[j];
                let need = self.separation.required_gap_hz(f[j]);
                (gap < need).then_some((j, gap, need))
            })
            .collect()
    }

    /// Plain-language reasons why `f` breaks the limits (empty when it keeps them), each
    /// with the amount, e.g. `mode 1 at 3.408 Hz is 1.592 Hz below the lower limit
    /// 5.00 Hz`.
    pub fn reasons(&self, f: &[f64; 6]) -> Vec<String> {
        let mut out: Vec<String> = self
            .band_excursions(f)
            .into_iter()
            .map(|(j, fj, by)| {
                if fj < self.lower_hz {
                    format!(
                        "mode {} at {fj:.3} Hz is {} Hz below the lower limit {:.2} Hz",
                        j + 1,
                        amount(by),
                        self.lower_hz
                    )
                } else {
                    format!(
                        "mode {} at {fj:.3} Hz is {} Hz above the upper limit {:.2} Hz",
                        j + 1,
                        amount(by),
                        self.upper_hz
                    )
                }
            })
            .collect();
        out.extend(self.close_pairs(f).into_iter().map(|(j, gap, need)| {
            format!(
                "modes {} and {} are {gap:.3} Hz apart, {} Hz short of the required {need:.3} Hz",
                j + 1,
                j + 2,
                amount(need - gap)
            )
        }));
        out
    }
}

/// An amount (> 0) as the reasons print it: three decimals, or three significant figures
/// when it is below 0.001 (so a violation never reads as `0.000`).
pub fn amount(x: f64) -> String {
    if x >= 1e-3 {
        format!("{x:.3}")
    } else {
        format!("{x:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(separation: Separation) -> FrequencyLimits {
        FrequencyLimits {
            lower_hz: 5.0,
            upper_hz: 20.0,
            separation,
            source: LimitsSource::Criteria,
        }
    }

    #[test]
    fn band_and_gaps_are_judged_with_their_amounts() {
        let l = limits(Separation::Hz(1.0));
        let f = [4.0, 6.0, 6.5, 10.0, 15.0, 21.5];
        assert_eq!(l.band_excursions(&f), vec![(0, 4.0, 1.0), (5, 21.5, 1.5)]);
        assert_eq!(l.close_pairs(&f), vec![(1, 0.5, 1.0)]);
        let r = l.reasons(&f);
        assert_eq!(r.len(), 3);
        assert!(
            r[0].contains("mode 1 at 4.000 Hz is 1.000 Hz below"),
            "{r:?}"
        );
        assert!(
            r[1].contains("mode 6 at 21.500 Hz is 1.500 Hz above"),
            "{r:?}"
        );
        assert!(r[2].contains("modes 2 and 3 are 0.500 Hz apart, 0.500 Hz short"));
        // On the limits exactly is inside.
        let ok = [5.0, 6.0, 7.0, 8.0, 9.0, 20.0];
        assert!(l.reasons(&ok).is_empty());
    }

    #[test]
    fn a_ratio_separation_scales_with_the_lower_mode() {
        let l = limits(Separation::Ratio(0.1));
        // Gaps 0.7 (need 0.6: kept), 0.6 (need 0.67: short), then wide.
        let f = [6.0, 6.7, 7.3, 10.0, 15.0, 19.0];
        let pairs = l.close_pairs(&f);
        assert_eq!(pairs.len(), 1);
        assert_eq!(pairs[0].0, 1);
        assert!((pairs[0].2 - 0.67).abs() < 1e-12);
        assert!(l.describe().contains("10.0 % of the lower one"));
        // A tiny violation is not printed as 0.000.
        let r = l.reasons(&[4.99999, 6.0, 7.0, 8.0, 9.0, 10.0]);
        assert!(r[0].contains("is 1.00e-5 Hz below"), "{r:?}");
    }
}
