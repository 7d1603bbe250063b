//! Specification limits of one output: violation counts, probability of violation,
//! sigma level and process capability.
//!
//! With `n` finite samples of which `v` are below the lower specification limit (LSL) or
//! above the upper one (USL):
//! - probability of violation `p̂ = v/n`, binomial standard error `√(p̂(1 − p̂)/n)`, and the
//!   Wilson 95 % score interval (meaningful also when `v = 0`, where the SE is 0);
//! - sigma level `min(USL − μ, μ − LSL)/σ`: the distance from the mean to the nearest
//!   limit in standard deviations (one-sided if only one limit is given);
//! - `Cpk = min(USL − μ, μ − LSL)/(3σ)` (the sigma level divided by 3).
//!
//! μ and σ are the sample mean and sample standard deviation of the output. Both
//! capability figures assume the output is roughly normal; `p̂` does not.

use super::error::{Result, RobustError};
use super::stats::Moments;
use serde::{Deserialize, Serialize};

/// Lower/upper specification limits in output units (`None`: no limit on that side).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Limits {
    /// Lower specification limit (LSL).
    pub lower: Option<f64>,
    /// Upper specification limit (USL).
    pub upper: Option<f64>,
}

/// Counts of samples outside each limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViolationCounter {
    /// The limits counted against.
    pub limits: Limits,
    /// Samples with `x < lower`.
    pub below: u64,
    /// Samples with `x > upper`.
    pub above: u64,
}

/// Capability figures of one output (see the module docs). `None` where undefined.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Capability {
    /// Samples below LSL.
    pub below: u64,
    /// Samples above USL.
    pub above: u64,
    /// `(below + above)/n`.
    pub p_violation: f64,
    /// Binomial standard error of `p_violation`.
    pub p_violation_std_error: f64,
    /// Wilson 95 % interval `[low, high]` of the violation probability.
    pub p_violation_wilson95: [f64; 2],
    /// `min(USL − μ, μ − LSL)/σ`.
    pub sigma_level: Option<f64>,
    /// `min(USL − μ, μ − LSL)/(3σ)`.
    pub cpk: Option<f64>,
}

/// The Wilson 95 % score interval `[low, high]` of a probability estimated as `p` from
/// `n` samples (z = 1.96; informative also at `p = 0`).
pub fn wilson95(p: f64, n: f64) -> [f64; 2] {
    let z = 1.959_963_984_540_054_f64;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

impl ViolationCounter {
    /// Zero counts against `limits`; a lower limit above the upper one is an error.
    pub fn new(limits: Limits) -> Result<Self> {
        if let (Some(l), Some(u)) = (limits.lower, limits.upper) {
            if l.is_nan() || u.is_nan() || l >= u {
                return Err(RobustError::InvalidOutput {
                    output: String::new(),
                    reason: format!("lower limit {l} is not below upper limit {u}"),
                });
            }
        }
        Ok(Self {
            limits,
            below: 0,
            above: 0,
        })
    }

    /// Count one finite value.
    #[inline]
    pub fn push(&mut self, x: f64) {
        if let Some(l) = self.limits.lower {
            if x < l {
                self.below += 1;
            }
        }
        if let Some(u) = self.limits.upper {
            if x > u {
                self.above += 1;
            }
        }
    }

    /// Add counts; the limits must be identical.
    pub fn merge(&mut self, other: &ViolationCounter) -> Result<()> {
        if self.limits != other.limits {
            return Err(RobustError::MergeMismatch {
                field: "limits",
                left: format!("{:?}", self.limits),
                right: format!("{:?}", other.limits),
            });
        }
        self.below += other.below;
        self.above += other.above;
        Ok(())
    }

    /// Capability figures from these counts and the output's moments.
    pub fn capability(&self, m: &Moments) -> Capability {
        let n = m.count as f64;
        let v = (self.below + self.above) as f64;
        let p = if m.count == 0 { f64::NAN } else { v / n };
        let se = (p * (1.0 - p) / n).sqrt();
        let sigma = m.std_dev();
        let distance = [
            self.limits.upper.map(|u| u - m.mean),
            self.limits.lower.map(|l| m.mean - l),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min);
        // An output constant to rounding (σ within 1e-12 of its magnitude, e.g. a
        // frequency no toleranced parameter moves) has no meaningful sigma level: d/σ
        // would be ~1e12 of pure round-off. Report it as undefined.
        let sigma_level = distance
            .filter(|d| {
                let scale = m.mean.abs().max(d.abs());
                sigma.is_finite() && sigma > 1e-12 * scale
            })
            .map(|d| d / sigma);
        Capability {
            below: self.below,
            above: self.above,
            p_violation: p,
            p_violation_std_error: se,
            p_violation_wilson95: wilson95(p, n),
            sigma_level,
            cpk: sigma_level.map(|s| s / 3.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_off_spread_has_no_sigma_level() {
        let limits = Limits {
            lower: None,
            upper: Some(10.0),
        };
        let c = ViolationCounter::new(limits).unwrap();
        let mut m = Moments::new();
        for i in 0..100 {
            // 5 Hz with ulp-level scatter
            m.push(5.0 + f64::from(i % 3) * 4.0 * f64::EPSILON);
        }
        assert!(m.std_dev() > 0.0);
        let cap = c.capability(&m);
        assert_eq!(cap.sigma_level, None);
        assert_eq!(cap.cpk, None);
        // a real spread keeps its sigma level
        let mut m2 = Moments::new();
        for i in 0..100 {
            m2.push(5.0 + f64::from(i % 3) * 1e-3);
        }
        assert!(c.capability(&m2).sigma_level.unwrap() > 1000.0);
    }

    #[test]
    fn counts_and_closed_form_capability() {
        let limits = Limits {
            lower: Some(-1.0),
            upper: Some(3.0),
        };
        let mut c = ViolationCounter::new(limits).unwrap();
        let mut m = Moments::new();
        // Values -2, 0, 1, 2, 4: mean 1, sample variance (9+1+0+1+9)/4 = 5.
        for x in [-2.0, 0.0, 1.0, 2.0, 4.0] {
            c.push(x);
            m.push(x);
        }
        let cap = c.capability(&m);
        assert_eq!((cap.below, cap.above), (1, 1));
        assert!((cap.p_violation - 0.4).abs() < 1e-15);
        assert!((cap.p_violation_std_error - (0.4f64 * 0.6 / 5.0).sqrt()).abs() < 1e-15);
        // Nearest limit: both at distance 2 from μ = 1; σ = √5.
        let s = 2.0 / 5f64.sqrt();
        assert!((cap.sigma_level.unwrap() - s).abs() < 1e-15);
        assert!((cap.cpk.unwrap() - s / 3.0).abs() < 1e-15);
        let [lo, hi] = cap.p_violation_wilson95;
        assert!(lo < 0.4 && 0.4 < hi && lo >= 0.0 && hi <= 1.0);
    }

    #[test]
    fn one_sided_and_zero_violations() {
        let mut c = ViolationCounter::new(Limits {
            lower: None,
            upper: Some(10.0),
        })
        .unwrap();
        let mut m = Moments::new();
        for x in [1.0, 2.0, 3.0] {
            c.push(x);
            m.push(x);
        }
        let cap = c.capability(&m);
        assert_eq!(cap.p_violation, 0.0);
        assert!(cap.p_violation_wilson95[1] > 0.0); // Wilson bound is informative at v = 0
        assert!((cap.sigma_level.unwrap() - 8.0).abs() < 1e-12); // (10 − 2)/1
        assert!(ViolationCounter::new(Limits {
            lower: Some(2.0),
            upper: Some(1.0)
        })
        .is_err());
    }
}
