//! Fixed-edge histogram with under/overflow counts, and percentiles read from it.
//!
//! Bin edges are `lo + i·(hi − lo)/B`, `i = 0..=B`, fixed before sampling starts, so that
//! histograms of shards merge exactly by adding counts. A value `x` goes to bin
//! `⌊(x − lo)/(hi − lo)·B⌋` (the top edge `hi` itself into the last bin), to `underflow`
//! if `x < lo` and to `overflow` if `x > hi`. Nothing is lost: with the exact `min`/`max`
//! of the data the under/overflow regions are the extra "bins" `[min, lo)` and `(hi, max]`.
//!
//! Percentile `p` (fraction in [0, 1]) of `n` values: the rank `r = p·n` is located in the
//! cumulative counts; inside the bin holding it, values are taken as uniformly spread, so
//! `x_p = left + (r − N_before)/c · width`, then clamped to `[min, max]`.
//! **Resolution:** the exact empirical quantile lies in the same bin, so the error of
//! `x_p` is at most one bin width `(hi − lo)/B` (for a smooth density much less, since
//! the within-bin uniform assumption is first-order exact). A percentile that falls into
//! the under- or overflow region is only bounded by `[min, lo]` or `[hi, max]`;
//! [`Histogram::resolution`] and the under/overflow counts tell when that happened.

use super::error::{Result, RobustError};
use serde::{Deserialize, Serialize};

/// Default number of bins: 4096 (bin width = range/4096).
pub const DEFAULT_BINS: usize = 4096;

/// Histogram on `[lo, hi]` with `counts.len()` equal bins and under/overflow counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Lower edge of the first bin (output units).
    pub lo: f64,
    /// Upper edge of the last bin (output units).
    pub hi: f64,
    /// Counts per bin.
    pub counts: Vec<u64>,
    /// Number of values `< lo`.
    pub underflow: u64,
    /// Number of values `> hi`.
    pub overflow: u64,
}

impl Histogram {
    /// Empty histogram; `lo < hi` finite, `bins ≥ 1`.
    pub fn new(lo: f64, hi: f64, bins: usize) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) || bins == 0 {
            return Err(RobustError::InvalidOutput {
                output: String::new(),
                reason: format!("histogram needs finite lo < hi and bins >= 1, got [{lo}, {hi}] with {bins} bins"),
            });
        }
        Ok(Self {
            lo,
            hi,
            counts: vec![0; bins],
            underflow: 0,
            overflow: 0,
        })
    }

    /// Number of bins `B`.
    pub fn bins(&self) -> usize {
        self.counts.len()
    }

    /// Bin width `(hi − lo)/B`: the percentile resolution inside `[lo, hi]`.
    pub fn resolution(&self) -> f64 {
        (self.hi - self.lo) / self.bins() as f64
    }

    /// Bins per unit, `B/(hi − lo)`: a value `x` in range goes to bin
    /// `⌊(x − lo)·scale⌋` (clamped to the last bin).
    #[inline]
    pub fn scale(&self) -> f64 {
        self.bins() as f64 / (self.hi - self.lo)
    }

    /// Total count including under/overflow.
    pub fn total(&self) -> u64 {
        self.underflow + self.overflow + self.counts.iter().sum::<u64>()
    }

    /// Count one finite value.
    #[inline]
    pub fn push(&mut self, x: f64) {
        if x < self.lo {
            self.underflow += 1;
        } else if x > self.hi {
            self.overflow += 1;
        } else {
            let b = self.bins();
            let i = ((x - self.lo) * self.scale()) as usize;
            self.counts[i.min(b - 1)] += 1;
        }
    }

    /// `true` if both have bit-identical edges and the same bin count.
    pub fn same_edges(&self, other: &Histogram) -> bool {
        self.lo.to_bits() == other.lo.to_bits()
            && self.hi.to_bits() == other.hi.to_bits()
            && self.bins() == other.bins()
    }

    /// Add the counts of `other` (exact); the edges must be identical.
    pub fn merge(&mut self, other: &Histogram) -> Result<()> {
        if !self.same_edges(other) {
            return Err(RobustError::MergeMismatch {
                field: "histogram edges",
                left: format!("[{}, {}]/{}", self.lo, self.hi, self.bins()),
                right: format!("[{}, {}]/{}", other.lo, other.hi, other.bins()),
            });
        }
        self.underflow += other.underflow;
        self.overflow += other.overflow;
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        Ok(())
    }

    /// Percentile `p ∈ [0, 1]` interpolated in the bins (see the module docs), given the
    /// exact `min` and `max` of the data. NaN when empty.
    pub fn quantile(&self, p: f64, min: f64, max: f64) -> f64 {
        let n = self.total();
        if n == 0 {
            return f64::NAN;
        }
        let p = p.clamp(0.0, 1.0);
        if p == 0.0 {
            return min;
        }
        if p == 1.0 {
            return max;
        }
        let r = p * n as f64;
        let w = self.resolution();
        // Walk (left edge, right edge, count) over underflow, the bins, overflow.
        let mut before = 0.0;
        let mut locate = |left: f64, right: f64, c: u64| -> Option<f64> {
            if c == 0 {
                return None;
            }
            let c = c as f64;
            if r <= before + c {
                return Some(left + (r - before) / c * (right - left));
            }
            before += c;
            None
        };
        let x = locate(min.min(self.lo), self.lo, self.underflow)
            .or_else(|| {
                self.counts.iter().enumerate().find_map(|(i, &c)| {
                    let left = self.lo + i as f64 * w;
                    locate(left, left + w, c)
                })
            })
            .or_else(|| locate(self.hi, max.max(self.hi), self.overflow))
            .unwrap_or(max);
        x.clamp(min, max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_edges() {
        let mut h = Histogram::new(0.0, 10.0, 10).unwrap();
        for x in [-1.0, 0.0, 0.5, 9.99, 10.0, 10.5, 3.0] {
            h.push(x);
        }
        assert_eq!(h.underflow, 1);
        assert_eq!(h.overflow, 1);
        assert_eq!(h.counts[0], 2);
        assert_eq!(h.counts[3], 1);
        assert_eq!(h.counts[9], 2);
        assert_eq!(h.total(), 7);
        assert!(Histogram::new(1.0, 1.0, 10).is_err());
        assert!(Histogram::new(0.0, 1.0, 0).is_err());
    }

    #[test]
    fn quantiles_of_uniform_grid_within_one_bin() {
        // 10 001 equally spaced values on [0, 1]: the empirical p-quantile is p.
        let mut h = Histogram::new(-0.5, 1.5, 2048).unwrap();
        let xs: Vec<f64> = (0..=10_000).map(|i| i as f64 / 10_000.0).collect();
        xs.iter().for_each(|&x| h.push(x));
        for p in [0.01, 0.05, 0.5, 0.95, 0.99] {
            let q = h.quantile(p, 0.0, 1.0);
            assert!((q - p).abs() <= h.resolution(), "p{p}: {q}");
        }
        assert_eq!(h.quantile(0.0, 0.0, 1.0), 0.0);
        assert_eq!(h.quantile(1.0, 0.0, 1.0), 1.0);
    }

    #[test]
    fn quantile_in_overflow_stays_within_exact_extremes() {
        let mut h = Histogram::new(0.0, 1.0, 16).unwrap();
        for x in [0.5, 2.0, 3.0, 4.0] {
            h.push(x);
        }
        let q = h.quantile(0.99, 0.5, 4.0);
        assert!((1.0..=4.0).contains(&q), "{q}");
    }

    #[test]
    fn merge_adds_counts_and_refuses_other_edges() {
        let mut a = Histogram::new(0.0, 1.0, 4).unwrap();
        let mut b = a.clone();
        a.push(0.1);
        b.push(0.9);
        b.push(7.0);
        a.merge(&b).unwrap();
        assert_eq!(a.counts, vec![1, 0, 0, 1]);
        assert_eq!(a.overflow, 1);
        let c = Histogram::new(0.0, 1.0 + 1e-15, 4).unwrap();
        assert!(matches!(
            a.merge(&c),
            Err(RobustError::MergeMismatch { .. })
        ));
    }
}
