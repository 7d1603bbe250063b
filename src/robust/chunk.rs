//! Per-chunk accumulation of every output of a sweep, laid out for the hot loop.
//!
//! One [`ChunkStats`] collects a chunk of samples (one small record of sums per output,
//! and the outputs' bin counts in one array), then is folded into the run's [`OutputAccumulator`]s in chunk order. Per value it
//! costs a few additions and one multiplication, where pushing into each output's
//! accumulator cost a Welford division and a histogram division:
//!
//! * **Moments** from shifted sums: with `c` the centre of the output's histogram range
//!   (fixed before sampling, the same in every chunk and shard), `S₁ = Σ (x − c)`,
//!   `S₂ = Σ (x − c)²`, then `μ = c + S₁/n`, `M₂ = S₂ − S₁²/n` (the shifted-data
//!   algorithm, Chan, Golub & LeVeque, *Am. Stat.* 37 (1983) 242, §3). The relative
//!   error of `M₂` grows like `ε·(1 + (μ − c)²/σ²)`: the pilot range is about ±6σ around
//!   the mean, so `(μ − c)/σ` is of order one and the cost is about one digit. Chunks
//!   are then merged with Chan's pairwise update ([`super::stats::Moments::merge`]), as
//!   shards are.
//! * **Histogram** bin `⌊(x − lo)·B/(hi − lo)⌋` with the factor `B/(hi − lo)` formed
//!   once, by the same expression as [`super::histogram::Histogram::push`], so both
//!   bin every value identically.
//! * **Violations**: `x < lower`, `x > upper` (absent limits are ∓∞).
//!
//! Non-finite values are counted apart and kept out of everything else, as in
//! [`OutputAccumulator::push`].

use super::output::OutputAccumulator;
use super::stats::Moments;

/// One output in a chunk: its fixed edges and limits, and the running sums.
#[derive(Debug, Clone, Copy)]
struct OutputSums {
    lo: f64,
    hi: f64,
    scale: f64,
    lower: f64,
    upper: f64,
    shift: f64,
    run: Running,
}

/// The running part of [`OutputSums`] (see the module docs).
#[derive(Debug, Clone, Copy)]
struct Running {
    s1: f64,
    s2: f64,
    min: f64,
    max: f64,
    count: u64,
    non_finite: u64,
    below: u64,
    above: u64,
    underflow: u64,
    overflow: u64,
}

impl Running {
    const EMPTY: Running = Running {
        s1: 0.0,
        s2: 0.0,
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
        count: 0,
        non_finite: 0,
        below: 0,
        above: 0,
        underflow: 0,
        overflow: 0,
    };
}

impl OutputSums {
    /// Add one value; `counts` is this output's histogram row.
    #[inline(always)]
    fn push(&mut self, x: f64, counts: &mut [u32]) {
        let r = &mut self.run;
        if !x.is_finite() {
            r.non_finite += 1;
            return;
        }
        r.count += 1;
        let d = x - self.shift;
        r.s1 += d;
        r.s2 += d * d;
        // x is finite and min/max never NaN: a plain compare (one minsd/maxsd).
        r.min = if x < r.min { x } else { r.min };
        r.max = if x > r.max { x } else { r.max };
        r.below += u64::from(x < self.lower);
        r.above += u64::from(x > self.upper);
        if x < self.lo {
            r.underflow += 1;
        } else if x > self.hi {
            r.overflow += 1;
        } else {
            // In [0, B] (lo ≤ x ≤ hi): the signed conversion is the cheap one.
            let b = counts.len();
            let i = ((x - self.lo) * self.scale) as i64 as usize;
            counts[i.min(b - 1)] += 1;
        }
    }

    fn moments(&self) -> Moments {
        let r = &self.run;
        if r.count == 0 {
            return Moments::new();
        }
        let nf = r.count as f64;
        Moments {
            count: r.count,
            mean: self.shift + r.s1 / nf,
            m2: (r.s2 - r.s1 * r.s1 / nf).max(0.0),
            min: r.min,
            max: r.max,
        }
    }
}

/// Most samples one [`ChunkStats`] may take (its bin counts are `u32`).
pub const MAX_CHUNK: u64 = u32::MAX as u64;

/// Running statistics of one chunk for all outputs.
#[derive(Debug, Clone)]
pub struct ChunkStats {
    bins: usize,
    sums: Vec<OutputSums>,
    /// `counts[o·bins + b]`; `u32` halves the chunk's footprint in cache (a chunk holds at
    /// most [`MAX_CHUNK`] samples).
    counts: Vec<u32>,
}

impl ChunkStats {
    /// Empty statistics with the edges and limits of `template` (one per output; all
    /// histograms must have the same number of bins, as a sweep's do).
    pub fn new(template: &[OutputAccumulator]) -> Self {
        let bins = template.first().map_or(1, |t| t.histogram.bins());
        assert!(
            template.iter().all(|t| t.histogram.bins() == bins),
            "ChunkStats: all outputs need the same bin count"
        );
        let sums = template
            .iter()
            .map(|t| OutputSums {
                lo: t.histogram.lo,
                hi: t.histogram.hi,
                scale: t.histogram.scale(),
                lower: t.violations.limits.lower.unwrap_or(f64::NEG_INFINITY),
                upper: t.violations.limits.upper.unwrap_or(f64::INFINITY),
                shift: 0.5 * (t.histogram.lo + t.histogram.hi),
                run: Running::EMPTY,
            })
            .collect();
        Self {
            bins,
            sums,
            counts: vec![0; template.len() * bins],
        }
    }

    /// Empty again (same edges and limits), reusing the memory.
    pub fn reset(&mut self) {
        for st in &mut self.sums {
            st.run = Running::EMPTY;
        }
        self.counts.fill(0);
    }

    /// Add consecutive samples' outputs, row-major (`rows.len()` a multiple of the
    /// number of outputs), in sample order. (Going output by output instead, to keep
    /// each output's sums in registers, measured more instructions, not fewer.)
    pub fn push_rows(&mut self, rows: &[f64]) {
        let n_out = self.sums.len();
        debug_assert_eq!(rows.len() % n_out.max(1), 0);
        let b = self.bins;
        for row in rows.chunks_exact(n_out) {
            for ((st, &x), counts) in self
                .sums
                .iter_mut()
                .zip(row)
                .zip(self.counts.chunks_exact_mut(b))
            {
                st.push(x, counts);
            }
        }
    }

    /// Merge this chunk into `total` (the accumulators it was made from, or ones with the
    /// same edges and limits).
    pub fn fold_into(&self, total: &mut [OutputAccumulator]) {
        assert_eq!(
            total.len(),
            self.sums.len(),
            "ChunkStats: output count differs"
        );
        for ((t, st), counts) in total
            .iter_mut()
            .zip(&self.sums)
            .zip(self.counts.chunks_exact(self.bins))
        {
            t.moments.merge(&st.moments());
            t.non_finite += st.run.non_finite;
            t.violations.below += st.run.below;
            t.violations.above += st.run.above;
            t.histogram.underflow += st.run.underflow;
            t.histogram.overflow += st.run.overflow;
            for (c, &k) in t.histogram.counts.iter_mut().zip(counts) {
                *c += u64::from(k);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::histogram::Histogram;
    use crate::robust::limits::Limits;

    fn template() -> Vec<OutputAccumulator> {
        let lim = |lower, upper| Limits { lower, upper };
        vec![
            OutputAccumulator::new(
                "a",
                Histogram::new(-1.0, 3.0, 64).unwrap(),
                lim(Some(0.0), Some(2.0)),
            )
            .unwrap(),
            OutputAccumulator::new(
                "b",
                Histogram::new(1e6, 1e6 + 1.0, 64).unwrap(),
                lim(None, None),
            )
            .unwrap(),
        ]
    }

    #[test]
    fn chunks_equal_pushing_every_value() {
        // Values far from zero relative to their spread (b ≈ 1e6 ± 0.3) test the shift;
        // NaN and out-of-range values test the side counts.
        let mut rows = Vec::new();
        let mut x = 0.123_f64;
        for i in 0..5000 {
            x = (x * 3.7 + 0.31).fract();
            let a = if i % 997 == 0 {
                f64::NAN
            } else {
                4.4 * x - 1.2
            };
            rows.push([a, 1e6 + 0.5 + 0.3 * (x - 0.5)]);
        }
        let mut direct = template();
        for r in &rows {
            for (acc, &v) in direct.iter_mut().zip(r) {
                acc.push(v);
            }
        }
        let mut total = template();
        let mut c = ChunkStats::new(&total);
        for chunk in rows.chunks(777) {
            c.reset(); // reused across chunks, as the sweep does
            c.push_rows(&chunk.concat());
            c.fold_into(&mut total);
        }
        for (d, t) in direct.iter().zip(&total) {
            assert_eq!(d.histogram, t.histogram, "{}", d.name);
            assert_eq!(d.violations, t.violations);
            assert_eq!(d.non_finite, t.non_finite);
            assert_eq!(d.moments.count, t.moments.count);
            assert_eq!(
                (d.moments.min, d.moments.max),
                (t.moments.min, t.moments.max)
            );
            let (dm, tm) = (&d.moments, &t.moments);
            assert!(
                (dm.mean - tm.mean).abs() <= 1e-14 * dm.mean.abs().max(1.0),
                "{}",
                d.name
            );
        }
        // M₂ against a two-pass reference. At the 1e6 offset of `b` (σ ≈ 0.09) every
        // stored mean is rounded to ulp(1e6) ≈ 1.2e-10, which bounds what any merge of
        // chunk moments can reach (Chan's cross term uses the difference of two means:
        // ~2e-11 relative here); Welford's running mean is worse (~1.5e-10).
        for (o, t) in total.iter().enumerate() {
            let xs: Vec<f64> = rows
                .iter()
                .map(|r| r[o])
                .filter(|x| x.is_finite())
                .collect();
            let n = xs.len() as f64;
            let c = xs[0];
            let mean = c + xs.iter().map(|x| x - c).sum::<f64>() / n;
            let m2: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
            let tm = &t.moments;
            let tol = if o == 0 { 1e-13 } else { 1e-10 };
            assert!(
                (tm.m2 - m2).abs() <= tol * m2,
                "{}: {} vs two-pass {m2}",
                t.name,
                tm.m2
            );
            assert!((direct[o].moments.m2 - m2).abs() <= 1e-9 * m2);
        }
        assert!(total[0].histogram.underflow > 0 && total[0].histogram.overflow > 0);
        assert!(total[0].violations.below > 0 && total[0].violations.above > 0);
    }
}
