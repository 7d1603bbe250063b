//! The sweep driver: evaluates samples `range` of a [`SweepSpec`] in parallel and
//! accumulates every output, reproducibly.
//!
//! # Determinism
//! Sample `k` depends on (seed, k) only (see `sampling`). Samples are grouped in fixed
//! chunks `[c·C, (c+1)·C)` aligned to absolute sample indices (`C` =
//! [`SweepOptions::chunk_size`]); each chunk is accumulated sequentially into its own
//! accumulators, chunks run in parallel on rayon in waves, and the chunk results are
//! folded into the running total strictly in chunk order (a chunk's statistics are
//! collected by [`ChunkStats`]: shifted sums, then Chan's merge). So the floating-point
//! operations, and hence every bit of the result, are the same for any thread count.
//! Counts, histograms and extremes are also independent of the chunk size; the moments
//! change with it only by rounding. Memory: one wave (4 chunks per thread) of
//! accumulators, independent of the number of samples.
//!
//! # Histogram range
//! Bin edges must be fixed before sampling and equal in every shard. For
//! [`RangeRule::Pilot`] they come from a pilot run over samples `0..P`
//! (`P = min(pilot_samples, N)`), which are a function of the seed alone and so identical
//! in every shard: with the pilot's finite min `a` and max `b`,
//! `[a − m·(b − a), b + m·(b − a)]` (margin `m`, default 0.5; for a normal output a
//! 1024-sample pilot spans about ±3.2σ, so the range is about ±6.4σ and 4096 bins resolve
//! 0.003σ). A constant pilot gets a span of `10⁻⁶·max(|a|, 1)`. [`RangeRule::Fixed`] gives
//! the edges directly (e.g. nominal ± a multiple of the tolerance). Values outside land in
//! under/overflow; min and max stay exact. The pilot samples are evaluated again in the
//! sweep proper (the pilot only sets edges).
//!
//! # Evaluator
//! `eval(params, outputs)` gets the sampled parameter vector (spec order, parameter
//! units) and writes the outputs (spec order, output units). `outputs` is pre-filled with
//! NaN; a NaN or infinite output counts as a failed sample (`non_finite`).

use super::chunk::{ChunkStats, MAX_CHUNK};
use super::error::{Result, RobustError};
use super::histogram::{Histogram, DEFAULT_BINS};
use super::limits::Limits;
use super::output::OutputAccumulator;
use super::partial::{fnv1a64_hex, Partial, RunIdentity, PARTIAL_FORMAT};
use super::sampling::{Sampler, SamplingSpec};
use super::shard::Shard;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

/// Default chunk size C (samples per sequential accumulation unit).
pub const DEFAULT_CHUNK_SIZE: u64 = 1024;
/// Default pilot size P.
pub const DEFAULT_PILOT_SAMPLES: u64 = 1024;
/// Default pilot margin m.
pub const DEFAULT_PILOT_MARGIN: f64 = 0.5;

/// How an output's histogram edges are fixed (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RangeRule {
    /// Pilot min/max widened by `margin` times the pilot span on each side.
    Pilot {
        /// Margin as a fraction of the pilot span.
        margin: f64,
    },
    /// Fixed edges `[lo, hi]`, output units.
    Fixed {
        /// Lower edge.
        lo: f64,
        /// Upper edge.
        hi: f64,
    },
}

impl Default for RangeRule {
    fn default() -> Self {
        RangeRule::Pilot {
            margin: DEFAULT_PILOT_MARGIN,
        }
    }
}

/// One scalar output of the evaluator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputSpec {
    /// Name (unique), e.g. `"mode1.frequency_hz"`.
    pub name: String,
    /// Specification limits.
    #[serde(default)]
    pub limits: Limits,
    /// Histogram range rule.
    #[serde(default)]
    pub range: RangeRule,
}

fn default_bins() -> usize {
    DEFAULT_BINS
}
fn default_pilot() -> u64 {
    DEFAULT_PILOT_SAMPLES
}

/// Everything that defines a sweep's result (and its identity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// Problem name.
    pub problem_name: String,
    /// Problem hash (caller's choice, e.g. [`fnv1a64_hex`] of the problem file).
    pub problem_hash: String,
    /// Tolerances, seed, samples, method.
    pub sampling: SamplingSpec,
    /// Outputs of the evaluator, in order.
    pub outputs: Vec<OutputSpec>,
    /// Histogram bins per output (default 4096).
    #[serde(default = "default_bins")]
    pub bins: usize,
    /// Pilot size P for [`RangeRule::Pilot`] (default 1024).
    #[serde(default = "default_pilot")]
    pub pilot_samples: u64,
}

impl SweepSpec {
    /// FNV-1a hash of the spec's JSON: any change of tolerances, outputs, limits or
    /// histogram settings changes it.
    pub fn spec_hash(&self) -> String {
        fnv1a64_hex(
            serde_json::to_string(self)
                .expect("spec serialises")
                .as_bytes(),
        )
    }

    /// The run identity recorded in every partial of this spec.
    pub fn identity(&self) -> RunIdentity {
        RunIdentity {
            problem_name: self.problem_name.clone(),
            problem_hash: self.problem_hash.clone(),
            seed: self.sampling.seed,
            method: self.sampling.method,
            total_samples: self.sampling.samples,
            spec_hash: self.spec_hash(),
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }
}

/// Progress callback: `(samples done, samples in range)`, called from the calling thread
/// after each wave.
pub type ProgressFn<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// Run-time options that do not change counts or histograms.
#[derive(Clone, Copy)]
pub struct SweepOptions<'a> {
    /// Chunk size C (≥ 1). Keep it fixed for bit-identical moments across runs.
    pub chunk_size: u64,
    /// Progress callback.
    pub progress: Option<ProgressFn<'a>>,
    /// Stop flag, checked before each wave; a stopped sweep returns an incomplete partial.
    pub stop: Option<&'a AtomicBool>,
}

impl Default for SweepOptions<'_> {
    fn default() -> Self {
        Self {
            chunk_size: DEFAULT_CHUNK_SIZE,
            progress: None,
            stop: None,
        }
    }
}

fn validate_outputs(spec: &SweepSpec) -> Result<()> {
    let bad = |name: &str, reason: String| RobustError::InvalidOutput {
        output: name.to_string(),
        reason,
    };
    if spec.outputs.is_empty() {
        return Err(bad("", "no outputs".into()));
    }
    if spec.bins == 0 {
        return Err(bad("", "bins must be >= 1".into()));
    }
    let needs_pilot = spec
        .outputs
        .iter()
        .any(|o| matches!(o.range, RangeRule::Pilot { .. }));
    if needs_pilot && spec.pilot_samples.min(spec.sampling.samples) < 2 {
        return Err(bad(
            "",
            "a pilot range needs at least 2 pilot samples (pilot_samples and samples >= 2)".into(),
        ));
    }
    for (i, o) in spec.outputs.iter().enumerate() {
        if spec.outputs[..i].iter().any(|p| p.name == o.name) {
            return Err(bad(&o.name, "name used twice".into()));
        }
        match o.range {
            RangeRule::Pilot { margin } if !(margin.is_finite() && margin >= 0.0) => {
                return Err(bad(&o.name, format!("pilot margin {margin} must be >= 0")))
            }
            RangeRule::Fixed { lo, hi } if !(lo.is_finite() && hi.is_finite() && lo < hi) => {
                return Err(bad(&o.name, format!("fixed range [{lo}, {hi}] is empty")))
            }
            _ => {}
        }
    }
    Ok(())
}

/// Chunk `c` of `range` under chunk size `size`: `[c·size, (c+1)·size) ∩ range`.
fn chunk_bounds(c: u64, size: u64, range: &Range<u64>) -> Range<u64> {
    let start = (c * size).max(range.start);
    let end = c.saturating_add(1).saturating_mul(size).min(range.end);
    start..end
}

/// Evaluate shard `shard` of `spec` with a stateless evaluator. See [`sweep_with_state`].
pub fn sweep<F>(spec: &SweepSpec, shard: Shard, eval: F, options: &SweepOptions) -> Result<Partial>
where
    F: Fn(&[f64], &mut [f64]) + Sync,
{
    sweep_with_state(
        spec,
        shard,
        || (),
        |_: &mut (), p: &[f64], o: &mut [f64]| eval(p, o),
        options,
    )
}

/// Evaluate samples `shard.range(N)` of `spec`; `init` makes one evaluator state per chunk
/// (e.g. a model copy and solver workspace), `eval(state, params, outputs)` evaluates one
/// sample. Returns the shard's [`Partial`] (incomplete if stopped).
pub fn sweep_with_state<S, I, F>(
    spec: &SweepSpec,
    shard: Shard,
    init: I,
    eval: F,
    options: &SweepOptions,
) -> Result<Partial>
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, &[f64], &mut [f64]) + Sync,
{
    // Blocks of one sample: exactly the per-sample semantics.
    sweep_blocks(
        spec,
        shard,
        init,
        |s: &mut S, p: &[f64], o: &mut [f64], _n: usize| eval(s, p, o),
        1,
        options,
    )
}

/// Like [`sweep_with_state`], for an evaluator that takes blocks of up to `block` samples
/// at once (e.g. one SIMD batch of modal solves): `eval_block(state, params, outputs, n)`
/// gets `n` samples' parameters row-major (`n·dim`) and writes `n·outputs` values
/// (pre-filled with NaN).
///
/// Blocks are aligned to absolute sample indices, `[b·B, (b+1)·B) ∩ [0, N)`, and are
/// always evaluated whole: samples of a block outside the shard (or the pilot) are
/// computed but not accumulated. A sample's outputs therefore never depend on the shard
/// split or the thread count, even when the evaluator's lanes interact (a shared
/// convergence test of a batched eigensolver changes results in the last bits). The
/// chunk size is rounded up to a multiple of `block`.
pub fn sweep_blocks<S, I, F>(
    spec: &SweepSpec,
    shard: Shard,
    init: I,
    eval_block: F,
    block: usize,
    options: &SweepOptions,
) -> Result<Partial>
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, &[f64], &mut [f64], usize) + Sync,
{
    let sampler = Sampler::new(&spec.sampling)?;
    validate_outputs(spec)?;
    let b = block.max(1) as u64;
    let runner = BlockRunner {
        sampler: &sampler,
        eval_block: &eval_block,
        block: b,
        n_total: spec.sampling.samples,
        n_out: spec.outputs.len(),
    };
    let chunk = options.chunk_size.clamp(1, MAX_CHUNK / 2).div_ceil(b) * b;
    let (lo, hi) = pilot_extremes(spec, &runner, &init, chunk);
    let template = accumulators(spec, &lo, &hi)?;
    let range = shard.range(spec.sampling.samples);
    let (outputs, done_end) = accumulate(&runner, &init, &template, range.clone(), chunk, options);
    Ok(Partial {
        format: PARTIAL_FORMAT,
        identity: spec.identity(),
        shard,
        range: range.start..done_end,
        complete: done_end == range.end,
        outputs,
    })
}

/// Evaluates the aligned blocks covering a sample range (one chunk's work).
struct BlockRunner<'a, F> {
    sampler: &'a Sampler,
    eval_block: &'a F,
    /// Samples per block `B`.
    block: u64,
    /// Samples of the whole run `N`.
    n_total: u64,
    /// Outputs per sample.
    n_out: usize,
}

impl<F> BlockRunner<'_, F> {
    /// Evaluate the aligned blocks covering `r` and hand each sample in `r` to `sink`
    /// (consecutive samples' outputs, row-major).
    fn run<S>(&self, r: Range<u64>, state: &mut S, sink: &mut dyn FnMut(&[f64]))
    where
        F: Fn(&mut S, &[f64], &mut [f64], usize),
    {
        if r.is_empty() {
            return;
        }
        let (b, n_out) = (self.block, self.n_out);
        let dim = self.sampler.dimension();
        let mut scratch = self.sampler.scratch();
        let mut params = vec![0.0; dim * b as usize];
        let mut out = vec![f64::NAN; n_out * b as usize];
        let mut bs = r.start / b * b;
        while bs < r.end {
            let be = (bs + b).min(self.n_total);
            let n = (be - bs) as usize;
            for (i, k) in (bs..be).enumerate() {
                self.sampler
                    .sample(k, &mut scratch, &mut params[i * dim..(i + 1) * dim]);
            }
            out.fill(f64::NAN);
            (self.eval_block)(state, &params[..n * dim], &mut out[..n * n_out], n);
            // The block's samples inside `r` (a contiguous run).
            let (lo, hi) = (bs.max(r.start) - bs, be.min(r.end) - bs);
            sink(&out[lo as usize * n_out..hi as usize * n_out]);
            bs = be;
        }
    }
}

/// Finite min and max of every output over the pilot `[0, min(P, N))` (infinite when no
/// output needs a pilot, or none was finite).
fn pilot_extremes<S, I, F>(
    spec: &SweepSpec,
    runner: &BlockRunner<'_, F>,
    init: &I,
    chunk: u64,
) -> (Vec<f64>, Vec<f64>)
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, &[f64], &mut [f64], usize) + Sync,
{
    let n_out = runner.n_out;
    let mut lo = vec![f64::INFINITY; n_out];
    let mut hi = vec![f64::NEG_INFINITY; n_out];
    let needs_pilot = spec
        .outputs
        .iter()
        .any(|o| matches!(o.range, RangeRule::Pilot { .. }));
    if !needs_pilot {
        return (lo, hi);
    }
    let pilot = 0..spec.pilot_samples.min(runner.n_total);
    let chunks = pilot.end.div_ceil(chunk);
    let extremes: Vec<(Vec<f64>, Vec<f64>)> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut state = init();
            let mut mn = vec![f64::INFINITY; n_out];
            let mut mx = vec![f64::NEG_INFINITY; n_out];
            runner.run(
                chunk_bounds(c, chunk, &pilot),
                &mut state,
                &mut |rows: &[f64]| {
                    for row in rows.chunks_exact(n_out) {
                        for (i, &y) in row.iter().enumerate() {
                            if y.is_finite() {
                                mn[i] = mn[i].min(y);
                                mx[i] = mx[i].max(y);
                            }
                        }
                    }
                },
            );
            (mn, mx)
        })
        .collect();
    for (mn, mx) in extremes {
        for i in 0..n_out {
            lo[i] = lo[i].min(mn[i]);
            hi[i] = hi[i].max(mx[i]);
        }
    }
    (lo, hi)
}

/// One empty accumulator per output, its histogram edges fixed (from the pilot's
/// extremes `lo`, `hi`, or the output's fixed range).
fn accumulators(spec: &SweepSpec, lo: &[f64], hi: &[f64]) -> Result<Vec<OutputAccumulator>> {
    let mut template = Vec::with_capacity(spec.outputs.len());
    for (i, o) in spec.outputs.iter().enumerate() {
        let (l, h) = match o.range {
            RangeRule::Fixed { lo, hi } => (lo, hi),
            RangeRule::Pilot { margin } => {
                if !(lo[i].is_finite() && hi[i].is_finite()) {
                    return Err(RobustError::InvalidOutput {
                        output: o.name.clone(),
                        reason: "the pilot produced no finite value; give a fixed range".into(),
                    });
                }
                let mut span = hi[i] - lo[i];
                if span <= 0.0 {
                    span = 1e-6 * lo[i].abs().max(1.0);
                }
                (lo[i] - margin * span, hi[i] + margin * span)
            }
        };
        let h = Histogram::new(l, h, spec.bins).map_err(|e| match e {
            RobustError::InvalidOutput { reason, .. } => RobustError::InvalidOutput {
                output: o.name.clone(),
                reason,
            },
            e => e,
        })?;
        template.push(OutputAccumulator::new(&o.name, h, o.limits)?);
    }
    Ok(template)
}

/// Accumulate the samples of `range`: chunks in waves across threads, folded strictly in
/// chunk order. Returns the totals and the end of the samples done (less than
/// `range.end` when stopped).
fn accumulate<S, I, F>(
    runner: &BlockRunner<'_, F>,
    init: &I,
    template: &[OutputAccumulator],
    range: Range<u64>,
    chunk: u64,
    options: &SweepOptions,
) -> (Vec<OutputAccumulator>, u64)
where
    I: Fn() -> S + Sync,
    F: Fn(&mut S, &[f64], &mut [f64], usize) + Sync,
{
    let mut total: Vec<OutputAccumulator> = template.iter().map(|o| o.empty_like()).collect();
    let mut done_end = range.start;
    if range.is_empty() {
        return (total, done_end);
    }
    let first = range.start / chunk;
    let last = range.end.div_ceil(chunk);
    let wave = (rayon::current_num_threads() * 4).max(1) as u64;
    let mut pool: Vec<ChunkStats> = Vec::new();
    let mut c0 = first;
    while c0 < last {
        if options.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            break;
        }
        let c1 = (c0 + wave).min(last);
        // One ChunkStats per chunk of the wave, reused from wave to wave (reset, not
        // reallocated: fresh pages cost more than zeroing).
        let n_wave = (c1 - c0) as usize;
        pool.resize_with(n_wave.max(pool.len()), || ChunkStats::new(template));
        pool[..n_wave]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, acc)| {
                let c = c0 + i as u64;
                acc.reset();
                let mut state = init();
                runner.run(
                    chunk_bounds(c, chunk, &range),
                    &mut state,
                    &mut |rows: &[f64]| acc.push_rows(rows),
                );
            });
        for acc in &pool[..n_wave] {
            acc.fold_into(&mut total);
        }
        done_end = chunk_bounds(c1 - 1, chunk, &range).end;
        if let Some(p) = options.progress {
            p(done_end - range.start, range.end - range.start);
        }
        c0 = c1;
    }
    (total, done_end)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::sampling::{Distribution, Method, Parameter, Scale};

    fn spec(outputs: Vec<OutputSpec>) -> SweepSpec {
        SweepSpec {
            problem_name: "unit".into(),
            problem_hash: "0".into(),
            sampling: SamplingSpec {
                seed: 2,
                samples: 3000,
                method: Method::MonteCarlo,
                parameters: vec![Parameter {
                    name: "x".into(),
                    nominal: 1.0,
                    scale: Scale::Absolute,
                    distribution: Distribution::Normal { sigma: 0.1 },
                }],
                correlations: vec![],
            },
            outputs,
            bins: 64,
            pilot_samples: 100,
        }
    }

    fn out(name: &str, range: RangeRule) -> OutputSpec {
        OutputSpec {
            name: name.into(),
            limits: Limits::default(),
            range,
        }
    }

    #[test]
    fn constant_output_gets_a_nonempty_range() {
        let s = spec(vec![out("c", RangeRule::default())]);
        let p = sweep(
            &s,
            Shard::WHOLE,
            |_, o| o[0] = 5.0,
            &SweepOptions::default(),
        )
        .unwrap();
        let sum = &p.summaries()[0];
        assert_eq!((sum.min, sum.max, sum.p50), (5.0, 5.0, 5.0));
        assert_eq!(sum.std, 0.0);
        assert!(sum.capability.sigma_level.is_none());
    }

    #[test]
    fn pilot_range_brackets_the_pilot_and_is_shard_independent() {
        let s = spec(vec![out("y", RangeRule::Pilot { margin: 0.5 })]);
        let a = sweep(
            &s,
            Shard::new(0, 3).unwrap(),
            |p, o| o[0] = p[0],
            &SweepOptions::default(),
        )
        .unwrap();
        let b = sweep(
            &s,
            Shard::new(2, 3).unwrap(),
            |p, o| o[0] = p[0],
            &SweepOptions::default(),
        )
        .unwrap();
        assert_eq!(
            a.outputs[0].histogram.lo.to_bits(),
            b.outputs[0].histogram.lo.to_bits()
        );
        assert_eq!(
            a.outputs[0].histogram.hi.to_bits(),
            b.outputs[0].histogram.hi.to_bits()
        );
        // 100 normal pilot values span ≈ ±2.5σ; with the margin the range is ≈ ±5σ.
        let (lo, hi) = (a.outputs[0].histogram.lo, a.outputs[0].histogram.hi);
        assert!(
            lo < 1.0 - 0.3 && hi > 1.0 + 0.3 && lo > 1.0 - 1.0 && hi < 1.0 + 1.0,
            "[{lo}, {hi}]"
        );
    }

    #[test]
    fn invalid_output_specs_are_refused() {
        let ok = |_: &[f64], o: &mut [f64]| o[0] = 1.0;
        let opts = SweepOptions::default();
        let mut s = spec(vec![out("y", RangeRule::default())]);
        s.pilot_samples = 1;
        assert!(matches!(
            sweep(&s, Shard::WHOLE, ok, &opts),
            Err(RobustError::InvalidOutput { .. })
        ));
        let s = spec(vec![out("y", RangeRule::Fixed { lo: 1.0, hi: 1.0 })]);
        assert!(matches!(
            sweep(&s, Shard::WHOLE, ok, &opts),
            Err(RobustError::InvalidOutput { .. })
        ));
        let s = spec(vec![
            out("y", RangeRule::default()),
            out("y", RangeRule::default()),
        ]);
        assert!(matches!(
            sweep(&s, Shard::WHOLE, ok, &opts),
            Err(RobustError::InvalidOutput { .. })
        ));
        let s = spec(vec![]);
        assert!(matches!(
            sweep(&s, Shard::WHOLE, ok, &opts),
            Err(RobustError::InvalidOutput { .. })
        ));
        // An evaluator that always fails leaves the pilot without a finite value.
        let s = spec(vec![out("y", RangeRule::default())]);
        let nan = |_: &[f64], o: &mut [f64]| o[0] = f64::NAN;
        assert!(matches!(
            sweep(&s, Shard::WHOLE, nan, &opts),
            Err(RobustError::InvalidOutput { .. })
        ));
    }
}
