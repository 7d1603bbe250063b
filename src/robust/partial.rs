//! Partial results of a sharded sweep, their JSON files, and the checked merge.
//!
//! A [`Partial`] carries the run identity (problem name and hash, seed, method, total
//! samples, hash of the full sweep specification, crate version), its shard and sample
//! range, and one [`OutputAccumulator`] per output. [`merge_partials`] accepts a set of
//! partials only if they are the complete, distinct shards `0..N` of one run — same
//! identity, same shard count, each covering exactly its own slice, no duplicate, none
//! missing, identical histogram edges and limits — and otherwise returns a typed error:
//! a merge never silently mixes runs. The merged counts, histograms, violation counts and
//! extremes equal the single-process run's exactly; the moments equal them to rounding
//! (Chan's merge in a different order; see `stats`).
//!
//! A partial read from a file is only as good as the file: [`Partial::check_consistency`]
//! verifies what its numbers imply about each other (every output saw every sample of the
//! range; each histogram holds its output's count; extremes, under/overflow, first and
//! last filled bin, and violation counts agree), and [`Partial::checksum`] fingerprints
//! its content for the run's `meta.json`, so that an edited mean is caught too.

use super::error::{Result, RobustError};
use super::output::{OutputAccumulator, OutputSummary};
use super::sampling::Method;
use super::shard::Shard;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::Path;

/// Version of the partial-result JSON layout.
pub const PARTIAL_FORMAT: u32 = 1;

/// What identifies a run: partials merge only if all of this is equal.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunIdentity {
    /// Problem name (free text from the problem file).
    pub problem_name: String,
    /// Hash of the problem definition, supplied by the caller (e.g. [`fnv1a64_hex`] of
    /// the problem file's bytes).
    pub problem_hash: String,
    /// Seed.
    pub seed: u64,
    /// Sampling method.
    pub method: Method,
    /// Total samples of the whole run.
    pub total_samples: u64,
    /// Hash of the whole sweep specification (tolerances, correlations, outputs, limits,
    /// histogram settings): [`super::SweepSpec::spec_hash`].
    pub spec_hash: String,
    /// `mountopt` version that produced the partial.
    pub crate_version: String,
}

/// Statistics of one shard (or, after merging, of the whole run: shard `0/1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// [`PARTIAL_FORMAT`].
    pub format: u32,
    /// Run identity.
    pub identity: RunIdentity,
    /// Which shard this is.
    pub shard: Shard,
    /// Samples actually evaluated, `[start, end)`.
    pub range: Range<u64>,
    /// `false` if the sweep was stopped before the end of its shard.
    pub complete: bool,
    /// One accumulator per output, in the spec's order.
    pub outputs: Vec<OutputAccumulator>,
}

/// 64-bit FNV-1a hash as 16 hex digits: a stable fingerprint for run identities (not
/// cryptographic; it only has to tell different inputs apart).
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl Partial {
    /// Number of samples evaluated (finite or not).
    pub fn samples(&self) -> u64 {
        self.range.end - self.range.start
    }

    /// `true` for a complete single-shard run or a merged result.
    pub fn is_whole_run(&self) -> bool {
        self.complete
            && self.shard == Shard::WHOLE
            && self.range == (0..self.identity.total_samples)
    }

    /// Summaries (percentiles, capability) of every output.
    pub fn summaries(&self) -> Vec<OutputSummary> {
        self.outputs.iter().map(|o| o.summary()).collect()
    }

    /// FNV-1a fingerprint ([`fnv1a64_hex`]) of the content: of [`Partial::to_json`], so
    /// the same numbers give the same checksum however the file was laid out.
    pub fn checksum(&self) -> String {
        fnv1a64_hex(self.to_json().as_bytes())
    }

    /// Check that the numbers agree with each other (see the module docs); the error
    /// names the output and what does not agree.
    pub fn check_consistency(&self) -> Result<()> {
        let bad = |m: String| Err(RobustError::InconsistentPartial(m));
        let (r, total) = (&self.range, self.identity.total_samples);
        if r.start > r.end || r.end > total {
            return bad(format!(
                "range {}..{} is not inside 0..{total}",
                r.start, r.end
            ));
        }
        let n = self.samples();
        for o in &self.outputs {
            if let Err(m) = check_output(o, n) {
                return bad(format!("output `{}`: {m}", o.name));
            }
        }
        Ok(())
    }

    /// Compact JSON text (floats round-trip exactly: serde_json's `float_roundtrip`).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a Partial always serialises")
    }

    /// Parse JSON text.
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| RobustError::Io {
            path: "<json>".into(),
            message: e.to_string(),
        })
    }

    /// Write as JSON to `path`.
    pub fn write_json(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_json()).map_err(|e| RobustError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Read a partial written by [`Partial::write_json`].
    pub fn read_json(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| RobustError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&text).map_err(|e| match e {
            RobustError::Io { message, .. } => RobustError::Io {
                path: path.display().to_string(),
                message,
            },
            e => e,
        })
    }
}

/// The bin of a value in `[lo, hi]`, as [`super::histogram::Histogram::push`] finds it.
fn bin_of(h: &super::histogram::Histogram, x: f64) -> usize {
    (((x - h.lo) * h.scale()) as usize).min(h.bins() - 1)
}

/// What one output's numbers imply about each other, for a shard of `n` samples.
fn check_output(o: &OutputAccumulator, n: u64) -> std::result::Result<(), String> {
    let m = &o.moments;
    let h = &o.histogram;
    let seen = u128::from(m.count) + u128::from(o.non_finite);
    if seen != u128::from(n) {
        return Err(format!(
            "{} finite + {} non-finite values, but the shard has {n} samples",
            m.count, o.non_finite
        ));
    }
    let binned = h.counts.iter().map(|&c| u128::from(c)).sum::<u128>()
        + u128::from(h.underflow)
        + u128::from(h.overflow);
    if binned != u128::from(m.count) {
        return Err(format!(
            "the histogram holds {binned} values, the count is {}",
            m.count
        ));
    }
    if h.counts.is_empty() || h.lo.partial_cmp(&h.hi) != Some(std::cmp::Ordering::Less) {
        return Err(format!(
            "histogram [{}, {}] with {} bins",
            h.lo,
            h.hi,
            h.bins()
        ));
    }
    let v = &o.violations;
    if m.count == 0 {
        return if v.below + v.above == 0 && m.m2 == 0.0 {
            Ok(())
        } else {
            Err("no values, but violations or a spread".into())
        };
    }
    if !(m.min.is_finite() && m.max.is_finite() && m.min <= m.max) {
        return Err(format!("extremes min {} max {}", m.min, m.max));
    }
    if !(m.mean.is_finite() && m.m2.is_finite() && m.m2 >= 0.0) {
        return Err(format!("mean {} and m2 {}", m.mean, m.m2));
    }
    if (h.underflow > 0) != (m.min < h.lo) || (h.overflow > 0) != (m.max > h.hi) {
        return Err(format!(
            "underflow {} / overflow {} do not agree with min {} / max {} and the histogram range [{}, {}]",
            h.underflow, h.overflow, m.min, m.max, h.lo, h.hi
        ));
    }
    let first = h.counts.iter().position(|&c| c > 0);
    let last = h.counts.iter().rposition(|&c| c > 0);
    if m.min >= h.lo && m.min <= h.hi && first != Some(bin_of(h, m.min)) {
        return Err(format!(
            "the first filled bin is {first:?}, the minimum {} is in bin {}",
            m.min,
            bin_of(h, m.min)
        ));
    }
    if m.max >= h.lo && m.max <= h.hi && last != Some(bin_of(h, m.max)) {
        return Err(format!(
            "the last filled bin is {last:?}, the maximum {} is in bin {}",
            m.max,
            bin_of(h, m.max)
        ));
    }
    let below = v.limits.lower.is_some_and(|l| m.min < l);
    let above = v.limits.upper.is_some_and(|u| m.max > u);
    if (v.below > 0) != below
        || (v.above > 0) != above
        || u128::from(v.below) + u128::from(v.above) > u128::from(m.count)
    {
        return Err(format!(
            "violations below {} / above {} do not agree with min {} / max {}, the limits and the count {}",
            v.below, v.above, m.min, m.max, m.count
        ));
    }
    Ok(())
}

fn same<T: PartialEq + std::fmt::Display>(field: &'static str, a: T, b: T) -> Result<()> {
    if a == b {
        Ok(())
    } else {
        Err(RobustError::MergeMismatch {
            field,
            left: a.to_string(),
            right: b.to_string(),
        })
    }
}

fn check_compatible(a: &Partial, b: &Partial) -> Result<()> {
    let (x, y) = (&a.identity, &b.identity);
    same("format", a.format, b.format)?;
    same("problem_name", &x.problem_name, &y.problem_name)?;
    same("problem_hash", &x.problem_hash, &y.problem_hash)?;
    same("seed", x.seed, y.seed)?;
    same("method", x.method, y.method)?;
    same("total_samples", x.total_samples, y.total_samples)?;
    same("spec_hash", &x.spec_hash, &y.spec_hash)?;
    same("crate_version", &x.crate_version, &y.crate_version)?;
    same("shard count", a.shard.count, b.shard.count)?;
    same("number of outputs", a.outputs.len(), b.outputs.len())?;
    for (oa, ob) in a.outputs.iter().zip(&b.outputs) {
        same("output name", &oa.name, &ob.name)?;
    }
    Ok(())
}

/// Merge the complete shards `0..N` of one run into the whole run's result (shard `0/1`,
/// range `0..total`). Order of `parts` does not matter; they are folded in shard order.
pub fn merge_partials(parts: &[Partial]) -> Result<Partial> {
    let first = parts.first().ok_or(RobustError::MergeEmpty)?;
    let count = first.shard.count;
    let total = first.identity.total_samples;
    let mut by_index: Vec<Option<&Partial>> = vec![None; count as usize];
    for p in parts {
        check_compatible(first, p)?;
        let expected = p.shard.range(total);
        if !p.complete || p.range != expected || p.shard.index >= count {
            return Err(RobustError::IncompleteShard {
                index: p.shard.index,
                covered: format!("{:?}", p.range),
                expected: format!("{expected:?}"),
            });
        }
        let slot = &mut by_index[p.shard.index as usize];
        if slot.is_some() {
            return Err(RobustError::DuplicateShard {
                index: p.shard.index,
            });
        }
        *slot = Some(p);
    }
    let mut outputs: Vec<OutputAccumulator> =
        first.outputs.iter().map(|o| o.empty_like()).collect();
    for (i, p) in by_index.iter().enumerate() {
        let p = p.ok_or(RobustError::MissingShard {
            index: i as u32,
            count,
        })?;
        for (acc, o) in outputs.iter_mut().zip(&p.outputs) {
            acc.merge(o)?;
        }
    }
    Ok(Partial {
        format: PARTIAL_FORMAT,
        identity: first.identity.clone(),
        shard: Shard::WHOLE,
        range: 0..total,
        complete: true,
        outputs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn partial() -> Partial {
        use crate::robust::{Histogram, Limits};
        let mut o = OutputAccumulator::new(
            "f",
            Histogram::new(0.0, 10.0, 10).unwrap(),
            Limits {
                lower: Some(1.0),
                upper: Some(9.0),
            },
        )
        .unwrap();
        for x in [0.5, 2.0, 2.5, 8.0, 12.0, f64::NAN] {
            o.push(x);
        }
        Partial {
            format: PARTIAL_FORMAT,
            identity: RunIdentity {
                problem_name: "p".into(),
                problem_hash: "h".into(),
                seed: 1,
                method: Method::MonteCarlo,
                total_samples: 10,
                spec_hash: "s".into(),
                crate_version: "0".into(),
            },
            shard: Shard { index: 0, count: 2 },
            range: 0..6,
            complete: true,
            outputs: vec![o.clone(), o],
        }
    }

    #[test]
    fn consistency_catches_edited_counts_bins_and_extremes() {
        let p = partial();
        p.check_consistency().unwrap();
        type Edit = fn(&mut Partial);
        let edits: [(&str, Edit); 7] = [
            ("count", |p| p.outputs[1].moments.count += 1),
            ("bin", |p| p.outputs[0].histogram.counts[5] += 1),
            ("range", |p| p.range = 0..7),
            ("min", |p| p.outputs[0].moments.min = 1.5),
            ("max", |p| p.outputs[0].moments.max = 9.5),
            ("violations", |p| p.outputs[0].violations.below = 0),
            ("moved count", |p| {
                let c = &mut p.outputs[0].histogram.counts;
                c[0] -= 1;
                c[1] += 1;
            }),
        ];
        for (what, edit) in edits {
            let mut q = p.clone();
            edit(&mut q);
            let e = q.check_consistency().unwrap_err();
            assert!(
                matches!(e, RobustError::InconsistentPartial(_)),
                "{what}: {e}"
            );
        }
        // A mean inside the extremes is consistent: only the checksum tells.
        let mut q = p.clone();
        q.outputs[0].moments.mean += 0.25;
        q.check_consistency().unwrap();
        assert_ne!(q.checksum(), p.checksum());
        assert_eq!(
            Partial::from_json(&p.to_json()).unwrap().checksum(),
            p.checksum()
        );
    }

    #[test]
    fn fnv_reference_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv1a64_hex(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fnv1a64_hex(b"foobar"), "85944171f73967e8");
    }
}
