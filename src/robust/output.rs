//! All statistics of one scalar output: moments, fixed-edge histogram, violation counts,
//! count of non-finite values; and the summary derived from them.
//!
//! Non-finite outputs (an evaluator reports a failed sample as NaN) are counted in
//! `non_finite` and kept out of every other statistic: the summary's `count` is the
//! number of finite values, and violation probabilities are relative to it.

use super::error::Result;
use super::histogram::Histogram;
use super::limits::{Capability, Limits, ViolationCounter};
use super::stats::Moments;
use serde::{Deserialize, Serialize};

/// Accumulated statistics of one output. Merging is exact for counts, histogram and
/// extremes, and equal to rounding for the moments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputAccumulator {
    /// Output name.
    pub name: String,
    /// Moments of the finite values.
    pub moments: Moments,
    /// Histogram of the finite values.
    pub histogram: Histogram,
    /// Counts outside the limits.
    pub violations: ViolationCounter,
    /// Number of NaN/±∞ values.
    pub non_finite: u64,
}

/// Percentiles and capability of one output, for reports (`robust.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputSummary {
    /// Output name.
    pub name: String,
    /// Finite values.
    pub count: u64,
    /// Non-finite values (excluded from everything else).
    pub non_finite: u64,
    /// Sample mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub std: f64,
    /// Exact minimum.
    pub min: f64,
    /// Exact maximum.
    pub max: f64,
    /// 1st percentile (histogram-interpolated, error ≤ `resolution`).
    pub p01: f64,
    /// 5th percentile.
    pub p05: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Histogram bin width: bound of the percentile error inside the histogram range.
    pub resolution: f64,
    /// Values below the histogram range.
    pub underflow: u64,
    /// Values above the histogram range.
    pub overflow: u64,
    /// Limits and capability.
    pub limits: Limits,
    /// Violation probability, its errors, sigma level, Cpk.
    pub capability: Capability,
}

impl OutputAccumulator {
    /// Empty accumulator with the given histogram edges and limits.
    pub fn new(name: &str, histogram: Histogram, limits: Limits) -> Result<Self> {
        let violations = ViolationCounter::new(limits).map_err(|e| match e {
            super::RobustError::InvalidOutput { reason, .. } => super::RobustError::InvalidOutput {
                output: name.to_string(),
                reason,
            },
            e => e,
        })?;
        Ok(Self {
            name: name.to_string(),
            moments: Moments::new(),
            histogram,
            violations,
            non_finite: 0,
        })
    }

    /// Same edges, limits and name, zero counts.
    pub fn empty_like(&self) -> Self {
        let mut h = self.histogram.clone();
        h.counts.iter_mut().for_each(|c| *c = 0);
        h.underflow = 0;
        h.overflow = 0;
        Self {
            name: self.name.clone(),
            moments: Moments::new(),
            histogram: h,
            violations: ViolationCounter {
                limits: self.violations.limits,
                below: 0,
                above: 0,
            },
            non_finite: 0,
        }
    }

    /// Add one value.
    #[inline]
    pub fn push(&mut self, x: f64) {
        if x.is_finite() {
            self.moments.push(x);
            self.histogram.push(x);
            self.violations.push(x);
        } else {
            self.non_finite += 1;
        }
    }

    /// Merge `other` into `self` (histogram edges and limits must agree).
    pub fn merge(&mut self, other: &OutputAccumulator) -> Result<()> {
        self.histogram.merge(&other.histogram)?;
        self.violations.merge(&other.violations)?;
        self.moments.merge(&other.moments);
        self.non_finite += other.non_finite;
        Ok(())
    }

    /// Percentiles p01…p99, moments and capability.
    pub fn summary(&self) -> OutputSummary {
        let m = &self.moments;
        let q = |p| self.histogram.quantile(p, m.min, m.max);
        OutputSummary {
            name: self.name.clone(),
            count: m.count,
            non_finite: self.non_finite,
            mean: if m.count == 0 { f64::NAN } else { m.mean },
            std: m.std_dev(),
            min: m.min,
            max: m.max,
            p01: q(0.01),
            p05: q(0.05),
            p50: q(0.50),
            p95: q(0.95),
            p99: q(0.99),
            resolution: self.histogram.resolution(),
            underflow: self.histogram.underflow,
            overflow: self.histogram.overflow,
            limits: self.violations.limits,
            capability: self.violations.capability(m),
        }
    }
}
