//! Robustness engine: reproducible, shardable tolerance sweeps with streaming statistics.
//!
//! Physics-independent: a sweep samples scalar parameters around their nominal values
//! ([`sampling`]: normal, ±3σ band, uniform, truncated normal; absolute or relative;
//! Gaussian-copula correlation groups; Monte Carlo or Latin hypercube), hands each sample's
//! parameter vector to an evaluator closure, and accumulates each scalar output in memory
//! independent of the sample count ([`stats`]: Welford/Chan moments and exact extremes;
//! [`histogram`]: fixed-edge histogram and percentiles; [`limits`]: violation probability,
//! sigma level, Cpk). Sample `k` is a function of (seed, k) alone, so results are
//! independent of thread count, chunking and shard split; a sweep can be cut into shards
//! ([`shard`], `I/N`, 0-based), each writing a [`Partial`] JSON file ([`partial`]), and the
//! checked merge of all shards reproduces the single-process result (counts and
//! histograms exactly, moments to rounding). [`fn@sweep`] is the parallel driver.
//!
//! ```
//! use mountopt::robust::*;
//! let spec = SweepSpec {
//!     problem_name: "doc".into(),
//!     problem_hash: fnv1a64_hex(b"doc"),
//!     sampling: SamplingSpec {
//!         seed: 1,
//!         samples: 10_000,
//!         method: Method::MonteCarlo,
//!         parameters: vec![Parameter {
//!             name: "k".into(),
//!             nominal: 700.0,
//!             scale: Scale::Relative,
//!             distribution: Distribution::NormalBand { three_sigma: 0.15 },
//!         }],
//!         correlations: vec![],
//!     },
//!     outputs: vec![OutputSpec {
//!         name: "f".into(),
//!         limits: Limits { lower: None, upper: Some(12.0) },
//!         range: RangeRule::default(),
//!     }],
//!     bins: DEFAULT_BINS,
//!     pilot_samples: DEFAULT_PILOT_SAMPLES,
//! };
//! // f = √(k/m)/2π with m = 150 kg, k in N/mm → N/m.
//! let part = sweep(&spec, Shard::WHOLE, |p, out| {
//!     out[0] = (p[0] * 1e3 / 150.0).sqrt() / (2.0 * std::f64::consts::PI);
//! }, &SweepOptions::default()).unwrap();
//! let s = &part.summaries()[0];
//! assert!((s.mean - 10.9).abs() < 0.1 && s.p05 < s.p50 && s.p50 < s.p95);
//! ```

pub mod chunk;
pub mod error;
pub mod histogram;
pub mod lhs;
pub mod limits;
pub mod output;
pub mod partial;
pub mod sampling;
pub mod shard;
pub mod stats;
pub mod sweep;

pub use error::{Result, RobustError};
pub use histogram::{Histogram, DEFAULT_BINS};
pub use lhs::FeistelPermutation;
pub use limits::{Capability, Limits, ViolationCounter};
pub use output::{OutputAccumulator, OutputSummary};
pub use partial::{fnv1a64_hex, merge_partials, Partial, RunIdentity, PARTIAL_FORMAT};
pub use sampling::{
    normal_cdf, normal_pdf, normal_quantile, CorrelationGroup, Distribution, Method, Parameter,
    Sampler, SamplingSpec, Scale, Scratch,
};
pub use shard::Shard;
pub use stats::Moments;
pub use sweep::{
    sweep, sweep_blocks, sweep_with_state, OutputSpec, ProgressFn, RangeRule, SweepOptions,
    SweepSpec, DEFAULT_CHUNK_SIZE, DEFAULT_PILOT_MARGIN, DEFAULT_PILOT_SAMPLES,
};
