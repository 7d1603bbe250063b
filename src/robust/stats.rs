//! Streaming moments of one scalar output: count, mean, M2, exact min and max.
//!
//! Welford's update for one value `x` (count `n` after the update):
//! `δ = x − μ;  μ ← μ + δ/n;  M2 ← M2 + δ·(x − μ)`.
//! Exact pairwise merge of two accumulators `a`, `b` (Chan, Golub & LeVeque 1979,
//! "Updating formulae and a pairwise algorithm for computing sample variances"):
//! `n = nₐ + n_b;  δ = μ_b − μₐ;  μ = μₐ + δ·n_b/n;  M2 = M2ₐ + M2_b + δ²·nₐ·n_b/n`.
//! Both are numerically stable; merge order changes the result only by rounding, and a
//! fixed merge order (see `sweep`) makes it bit-reproducible.
//!
//! Units are those of the output. Memory is constant in the number of samples.

use serde::{Deserialize, Serialize};

/// Count, mean, second central moment sum `M2 = Σ (x − μ)²`, exact min and max.
///
/// An empty accumulator has `min = +∞`, `max = −∞` (written as `null` in JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    /// Number of values pushed.
    pub count: u64,
    /// Running mean μ.
    pub mean: f64,
    /// `Σ (x − μ)²`.
    pub m2: f64,
    /// Smallest value (`+∞` when empty).
    #[serde(with = "extreme_min")]
    pub min: f64,
    /// Largest value (`−∞` when empty).
    #[serde(with = "extreme_max")]
    pub max: f64,
}

impl Default for Moments {
    fn default() -> Self {
        Self::new()
    }
}

impl Moments {
    /// Empty accumulator.
    pub fn new() -> Self {
        Self {
            count: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    /// Welford update with one finite value.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        let delta = x - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Chan et al. pairwise merge: `self` becomes the moments of both sets.
    pub fn merge(&mut self, other: &Moments) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = other.clone();
            return;
        }
        let na = self.count as f64;
        let nb = other.count as f64;
        let n = na + nb;
        let delta = other.mean - self.mean;
        self.mean += delta * (nb / n);
        self.m2 += other.m2 + delta * delta * (na * nb / n);
        self.count += other.count;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Unbiased sample variance `M2/(n − 1)`; NaN for fewer than two values.
    pub fn variance(&self) -> f64 {
        if self.count < 2 {
            f64::NAN
        } else {
            self.m2 / (self.count - 1) as f64
        }
    }

    /// Sample standard deviation `√(M2/(n − 1))`; NaN for fewer than two values.
    pub fn std_dev(&self) -> f64 {
        self.variance().sqrt()
    }

    /// Standard error of the mean, `s/√n`.
    pub fn std_error_of_mean(&self) -> f64 {
        self.std_dev() / (self.count as f64).sqrt()
    }
}

/// JSON has no infinities: an empty accumulator's `min` (+∞) is written as `null`.
mod extreme_min {
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_some(v)
        } else {
            s.serialize_none()
        }
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

/// An empty accumulator's `max` (−∞) is written as `null`.
mod extreme_max {
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_some(v)
        } else {
            s.serialize_none()
        }
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_pass(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
        (mean, var)
    }

    fn data() -> Vec<f64> {
        // Deterministic, badly conditioned for the naive Σx² formula (large offset).
        (0..1000)
            .map(|i| 1.0e9 + ((i * 7919) % 1013) as f64 * 0.37 - 150.0)
            .collect()
    }

    #[test]
    fn welford_matches_two_pass() {
        let xs = data();
        let mut m = Moments::new();
        xs.iter().for_each(|&x| m.push(x));
        let (mean, var) = two_pass(&xs);
        assert_eq!(m.count, 1000);
        assert!((m.mean - mean).abs() <= 1e-15 * mean.abs());
        assert!(
            (m.variance() - var).abs() <= 1e-9 * var,
            "{} {}",
            m.variance(),
            var
        );
        assert_eq!(m.min, xs.iter().cloned().fold(f64::INFINITY, f64::min));
        assert_eq!(m.max, xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
    }

    #[test]
    fn merge_equals_single_stream() {
        let xs = data();
        let mut all = Moments::new();
        xs.iter().for_each(|&x| all.push(x));
        for split in [0, 1, 333, 999, 1000] {
            let (a, b) = xs.split_at(split);
            let mut ma = Moments::new();
            let mut mb = Moments::new();
            a.iter().for_each(|&x| ma.push(x));
            b.iter().for_each(|&x| mb.push(x));
            ma.merge(&mb);
            assert_eq!(ma.count, all.count);
            assert_eq!(ma.min, all.min);
            assert_eq!(ma.max, all.max);
            assert!((ma.mean - all.mean).abs() <= 1e-15 * all.mean.abs());
            assert!((ma.m2 - all.m2).abs() <= 1e-9 * all.m2);
        }
    }

    #[test]
    fn empty_round_trips_through_json() {
        let m = Moments::new();
        let s = serde_json::to_string(&m).unwrap();
        assert!(s.contains("\"min\":null"));
        let back: Moments = serde_json::from_str(&s).unwrap();
        assert_eq!(back, m);
        assert!(m.variance().is_nan());
    }
}
