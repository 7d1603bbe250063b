//! Tolerance distributions and the reproducible sampler: sample `k` is a function of
//! (seed, k) alone (and of N for Latin hypercube).
//!
//! # Streams
//! Uniforms come from `ChaCha8Rng::seed_from_u64(seed)`; ChaCha's 64-bit stream id
//! selects an independent keystream. Samples go in pairs: samples `2m` and `2m + 1` share
//! stream `m` (`set_stream(m)`, word position 0), interleaved: parameter `j` of sample `k`
//! is the 64-bit word `2j + (k mod 2)` of stream `⌊k/2⌋`. So sample `k` is a function of
//! (seed, k) alone and never depends on thread count, chunking or shard split; a
//! parameter appended to the problem leaves the draws of the others unchanged; and one
//! 256-byte keystream refill serves both samples of a pair (up to 16 parameters;
//! [`Scratch`] keeps the pair's words). Each sample draws exactly one uniform per
//! parameter: `u = (w >> 11 + ½)·2⁻⁵³ ∈ (0, 1)` from a word `w` (never 0 or 1, so inverse
//! CDFs stay finite).
//!
//! # Marginals (inverse CDF)
//! With `Φ` the standard normal CDF and deviation unit `s` (absolute, or the stated
//! fraction times `|nominal|` for [`Scale::Relative`]):
//! - `Normal{sigma}`: `x = x₀ + s·σ·Φ⁻¹(u)`; `NormalBand{three_sigma}` is the same with
//!   `σ = three_sigma/3` (a "±3σ" tolerance band);
//! - `Uniform{half_width}`: `x = x₀ + s·h·(2u − 1)`;
//! - `TruncatedNormal{sigma, lower, upper}` (bounds are deviations from nominal, same
//!   scale): with `α = lower/σ`, `β = upper/σ`,
//!   `x = x₀ + s·σ·Φ⁻¹(Φ(α) + u·(Φ(β) − Φ(α)))`; evaluated on the mirrored interval when
//!   `α > 0` so that the tail probabilities keep full relative precision.
//!
//! `Φ(z) = ½·erfc(−z/√2)` uses `libm::erfc` (the musl/FreeBSD msun port, < 1 ulp);
//! `Φ⁻¹(p)` is Wichura's AS 241 ([`normal_quantile`], ~1e-16 relative; tested against
//! `−√2·erfc⁻¹(2p)` of statrs, which it replaced in the hot path at a fifth of the cost).
//! statrs's own `erfc` is not used: it is off by ~5·10⁻¹¹ relative at |z| = 1.96
//! (measured), libm's is exact to rounding. `rand_distr` samples distributions but has no quantile functions, which
//! Latin hypercube sampling and the copula below need.
//!
//! # Latin hypercube
//! With `N` = total samples, parameter `j` of sample `k` uses
//! `u = (π_j(k) + v)/N`, `π_j` a keyed permutation of `[0, N)` ([`FeistelPermutation`],
//! key from (seed, j)), `v` the uniform of stream `k`. Each of the N equal-probability
//! strata of every independent parameter is hit exactly once, and through the inverse
//! CDF above this holds for any marginal.
//!
//! # Correlation (Gaussian copula)
//! A [`CorrelationGroup`] with correlation matrix `C = L·Lᵀ` (Cholesky) turns the group's
//! independent normals `zᵢ = Φ⁻¹(uᵢ)` into `z' = L·z`, which has correlation `C`. Normal
//! members use `z'` directly (`x = x₀ + s·σ·z'`), so their Pearson correlation is `C`
//! exactly; uniform and truncated members use `u' = Φ(z')` in their inverse CDF (their rank
//! correlation follows `C`; for two uniforms Pearson's ρ is `(6/π)·asin(C/2)`). Under
//! Latin hypercube sampling the stratification holds for the independent `zᵢ`; after the
//! mixing by `L` correlated members are no longer exactly stratified.

use super::error::{Result, RobustError};
use super::lhs::{mix64, FeistelPermutation};
use nalgebra::DMatrix;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::SQRT_2;

/// Standard normal CDF `Φ(z) = ½·erfc(−z/√2)`.
#[inline]
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / SQRT_2)
}

/// Standard normal quantile `Φ⁻¹(p)`, `p ∈ (0, 1)`: Wichura's AS 241 (`PPND16`,
/// Applied Statistics 37 (1988) 477–484), rational approximations of degree 7/7 in
/// three regions, about 1e-16 relative. `|p − ½| ≤ 0.425`:
/// `z = q·A(r)/B(r)`, `r = 0.180625 − q²`, `q = p − ½`; else with `r = √(−ln min(p, 1−p))`:
/// `C(r − 1.6)/D(r − 1.6)` for `r ≤ 5`, `E(r − 5)/F(r − 5)` beyond (`|z|` ≳ 6.9), signed
/// like `q`. About a fifth of the cost of `−√2·erfc⁻¹(2p)` in statrs (which the tests
/// compare it with), and the sampler calls it once per normal parameter per sample.
/// Returns ±∞ at `p` = 0 or 1 and NaN outside `[0, 1]`.
#[inline]
#[allow(clippy::excessive_precision)] // coefficients as published (checked by hash sums)
pub fn normal_quantile(p: f64) -> f64 {
    #[inline(always)]
    fn poly(c: &[f64; 8], x: f64) -> f64 {
        let mut s = c[7];
        for k in (0..7).rev() {
            s = s * x + c[k];
        }
        s
    }
    const A: [f64; 8] = [
        3.387_132_872_796_366_608_0e0,
        1.331_416_678_917_843_774_5e2,
        1.971_590_950_306_551_442_7e3,
        1.373_169_376_550_946_112_5e4,
        4.592_195_393_154_987_145_7e4,
        6.726_577_092_700_870_085_3e4,
        3.343_057_558_358_812_810_5e4,
        2.509_080_928_730_122_672_7e3,
    ];
    const B: [f64; 8] = [
        1.0,
        4.231_333_070_160_091_125_2e1,
        6.871_870_074_920_579_083_0e2,
        5.394_196_021_424_751_107_7e3,
        2.121_379_430_158_659_586_7e4,
        3.930_789_580_009_271_061_0e4,
        2.872_908_573_572_194_267_4e4,
        5.226_495_278_852_854_561_0e3,
    ];
    const C: [f64; 8] = [
        1.423_437_110_749_683_577_34e0,
        4.630_337_846_156_545_295_90e0,
        5.769_497_221_460_691_405_50e0,
        3.647_848_324_763_204_605_04e0,
        1.270_458_252_452_368_382_58e0,
        2.417_807_251_774_506_117_70e-1,
        2.272_384_498_926_918_458_33e-2,
        7.745_450_142_783_414_076_40e-4,
    ];
    const D: [f64; 8] = [
        1.0,
        2.053_191_626_637_758_821_87e0,
        1.676_384_830_183_803_849_40e0,
        6.897_673_349_851_000_045_50e-1,
        1.481_039_764_274_800_745_90e-1,
        1.519_866_656_361_645_719_66e-2,
        5.475_938_084_995_344_946_00e-4,
        1.050_750_071_644_416_843_24e-9,
    ];
    const E: [f64; 8] = [
        6.657_904_643_501_103_777_20e0,
        5.463_784_911_164_114_369_90e0,
        1.784_826_539_917_291_335_80e0,
        2.965_605_718_285_048_912_30e-1,
        2.653_218_952_657_612_309_30e-2,
        1.242_660_947_388_078_438_60e-3,
        2.711_555_568_743_487_578_15e-5,
        2.010_334_399_292_288_132_65e-7,
    ];
    const F: [f64; 8] = [
        1.0,
        5.998_322_065_558_879_376_90e-1,
        1.369_298_809_227_358_053_10e-1,
        1.487_536_129_085_061_485_25e-2,
        7.868_691_311_456_132_591_00e-4,
        1.846_318_317_510_054_681_80e-5,
        1.421_511_758_316_445_888_70e-7,
        2.044_263_103_389_939_785_64e-15,
    ];
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180_625 - q * q;
        return q * poly(&A, r) / poly(&B, r);
    }
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let tail = if q < 0.0 { p } else { 1.0 - p };
    if tail <= 0.0 {
        return if q < 0.0 {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
    }
    let r = (-tail.ln()).sqrt();
    let z = if r <= 5.0 {
        let x = r - 1.6;
        poly(&C, x) / poly(&D, x)
    } else {
        let x = r - 5.0;
        poly(&E, x) / poly(&F, x)
    };
    if q < 0.0 {
        -z
    } else {
        z
    }
}

/// Standard normal density `φ(z)`.
#[inline]
pub fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// How a tolerance is stated: in the parameter's units, or as a fraction of `|nominal|`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Values in the parameter's own units.
    #[default]
    Absolute,
    /// Values are fractions of `|nominal|` (±15 % is `0.15`).
    Relative,
}

/// Distribution of a parameter's deviation from nominal (units: see [`Scale`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Distribution {
    /// Normal with standard deviation `sigma ≥ 0`.
    Normal {
        /// Standard deviation.
        sigma: f64,
    },
    /// Normal whose ±3σ band is `±three_sigma` (σ = three_sigma/3).
    NormalBand {
        /// Half-width of the ±3σ band.
        three_sigma: f64,
    },
    /// Uniform on `[−half_width, +half_width]`.
    Uniform {
        /// Half-width `≥ 0`.
        half_width: f64,
    },
    /// Normal of standard deviation `sigma > 0` truncated to `[lower, upper]` (deviations).
    TruncatedNormal {
        /// Standard deviation of the untruncated normal.
        sigma: f64,
        /// Lower bound of the deviation (may be `−∞`).
        lower: f64,
        /// Upper bound of the deviation (may be `+∞`).
        upper: f64,
    },
}

/// One scalar uncertain parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Name, unique within a spec (e.g. `"front.ku"`).
    pub name: String,
    /// Nominal value, parameter units.
    pub nominal: f64,
    /// How the distribution's numbers are stated.
    #[serde(default)]
    pub scale: Scale,
    /// Deviation distribution.
    pub distribution: Distribution,
}

/// Parameters sampled with a joint correlation matrix (e.g. one mount's three rates).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CorrelationGroup {
    /// Member parameter names, in the order of the matrix rows.
    pub members: Vec<String>,
    /// Correlation matrix (rows), symmetric, unit diagonal, positive definite.
    pub matrix: Vec<Vec<f64>>,
}

/// Plain Monte Carlo or Latin hypercube.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Method {
    /// Independent samples.
    #[default]
    #[serde(rename = "mc")]
    MonteCarlo,
    /// Latin hypercube over the whole sweep's N samples.
    #[serde(rename = "lhs")]
    LatinHypercube,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::MonteCarlo => "mc",
            Method::LatinHypercube => "lhs",
        })
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "mc" => Ok(Method::MonteCarlo),
            "lhs" => Ok(Method::LatinHypercube),
            _ => Err(format!("unknown sampling method `{s}` (mc or lhs)")),
        }
    }
}

/// What to sample: seed, number of samples, method, parameters, correlation groups.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SamplingSpec {
    /// Seed of every random stream.
    pub seed: u64,
    /// Total samples N of the sweep (all shards together).
    pub samples: u64,
    /// Sampling method.
    #[serde(default)]
    pub method: Method,
    /// Parameters, in the order of the vector handed to the evaluator.
    pub parameters: Vec<Parameter>,
    /// Correlation groups (disjoint); parameters in no group are independent.
    #[serde(default)]
    pub correlations: Vec<CorrelationGroup>,
}

/// A validated marginal: `x = nominal + scale·(standardised deviation)`.
#[derive(Debug, Clone, Copy)]
enum Marginal {
    /// `x = nominal + s·Φ⁻¹(u)`, `s` absolute σ.
    Normal { s: f64 },
    /// `x = nominal + h·(2u − 1)`.
    Uniform { h: f64 },
    /// Truncated normal on `[α, β]` (standardised), σ absolute.
    Truncated {
        s: f64,
        p_lo: f64,
        p_width: f64,
        mirror: bool,
    },
}

impl Marginal {
    #[inline]
    fn at_uniform(&self, u: f64) -> f64 {
        match *self {
            Marginal::Normal { s } => s * normal_quantile(u),
            Marginal::Uniform { h } => h * (2.0 * u - 1.0),
            Marginal::Truncated {
                s,
                p_lo,
                p_width,
                mirror,
            } => {
                if mirror {
                    -s * normal_quantile(p_lo + (1.0 - u) * p_width)
                } else {
                    s * normal_quantile(p_lo + u * p_width)
                }
            }
        }
    }

    /// Deviation from a standard normal `z` (the copula path).
    #[inline]
    fn at_normal(&self, z: f64) -> f64 {
        match *self {
            Marginal::Normal { s } => s * z,
            _ => self.at_uniform(normal_cdf(z).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0)),
        }
    }
}

/// A group ready to sample: member parameter indices and the Cholesky factor `L`
/// (row-major lower triangle, `m × m`).
#[derive(Debug, Clone)]
struct CompiledGroup {
    members: Vec<usize>,
    chol: Vec<f64>,
}

/// Reusable per-thread buffers for [`Sampler::sample`] (no allocation per sample).
#[derive(Debug, Clone)]
pub struct Scratch {
    u: Vec<f64>,
    z: Vec<f64>,
    /// The `2d` keystream words of the pair `pair` (see the module docs), if any.
    words: Vec<u64>,
    pair: Option<u64>,
}

/// Validated sampling specification; draws sample `k` into a parameter vector.
#[derive(Debug, Clone)]
pub struct Sampler {
    spec: SamplingSpec,
    nominal: Vec<f64>,
    marginals: Vec<Marginal>,
    /// `true` for parameters in a correlation group (drawn by their group).
    grouped: Vec<bool>,
    groups: Vec<CompiledGroup>,
    base: ChaCha8Rng,
    lhs: Vec<FeistelPermutation>,
}

fn bad(p: &Parameter, reason: impl Into<String>) -> RobustError {
    RobustError::InvalidDistribution {
        parameter: p.name.clone(),
        reason: reason.into(),
    }
}

fn compile_marginal(p: &Parameter) -> Result<Marginal> {
    if !p.nominal.is_finite() {
        return Err(bad(p, format!("nominal {} is not finite", p.nominal)));
    }
    let unit = match p.scale {
        Scale::Absolute => 1.0,
        Scale::Relative => {
            if p.nominal == 0.0 {
                return Err(bad(p, "relative tolerance of a zero nominal"));
            }
            p.nominal.abs()
        }
    };
    let nonneg = |v: f64, what: &str| -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(bad(p, format!("{what} = {v} must be finite and >= 0")))
        }
    };
    Ok(match p.distribution {
        Distribution::Normal { sigma } => {
            nonneg(sigma, "sigma")?;
            Marginal::Normal { s: sigma * unit }
        }
        Distribution::NormalBand { three_sigma } => {
            nonneg(three_sigma, "three_sigma")?;
            Marginal::Normal {
                s: three_sigma / 3.0 * unit,
            }
        }
        Distribution::Uniform { half_width } => {
            nonneg(half_width, "half_width")?;
            Marginal::Uniform {
                h: half_width * unit,
            }
        }
        Distribution::TruncatedNormal {
            sigma,
            lower,
            upper,
        } => {
            if !(sigma.is_finite() && sigma > 0.0) {
                return Err(bad(p, format!("sigma = {sigma} must be finite and > 0")));
            }
            if lower.is_nan() || upper.is_nan() || lower >= upper {
                return Err(bad(
                    p,
                    format!("truncation bounds [{lower}, {upper}] are empty"),
                ));
            }
            let (alpha, beta) = (lower / sigma, upper / sigma);
            let mirror = alpha > 0.0;
            let (p_lo, p_hi) = if mirror {
                (normal_cdf(-beta), normal_cdf(-alpha))
            } else {
                (normal_cdf(alpha), normal_cdf(beta))
            };
            let p_width = p_hi - p_lo;
            if p_width.is_nan() || p_width <= 0.0 {
                return Err(bad(
                    p,
                    format!(
                        "truncation [{lower}, {upper}] has no probability under N(0, {sigma}²)"
                    ),
                ));
            }
            Marginal::Truncated {
                s: sigma * unit,
                p_lo,
                p_width,
                mirror,
            }
        }
    })
}

fn compile_group(
    gi: usize,
    g: &CorrelationGroup,
    index_of: &dyn Fn(&str) -> Option<usize>,
    used: &mut [bool],
) -> Result<CompiledGroup> {
    let m = g.members.len();
    let mut members = Vec::with_capacity(m);
    for name in &g.members {
        let i = index_of(name).ok_or_else(|| RobustError::CorrelationMember {
            group: gi,
            member: name.clone(),
            reason: "no such parameter",
        })?;
        if used[i] {
            return Err(RobustError::CorrelationMember {
                group: gi,
                member: name.clone(),
                reason: "already in a correlation group (or listed twice)",
            });
        }
        used[i] = true;
        members.push(i);
    }
    if g.matrix.len() != m || g.matrix.iter().any(|r| r.len() != m) {
        return Err(RobustError::CorrelationShape {
            group: gi,
            members: m,
        });
    }
    for (r, row) in g.matrix.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            if !(v.is_finite() && (-1.0..=1.0).contains(&v)) {
                return Err(RobustError::CorrelationOutOfRange {
                    group: gi,
                    row: r,
                    col: c,
                    value: v,
                });
            }
            if v != g.matrix[c][r] {
                return Err(RobustError::CorrelationNotSymmetric {
                    group: gi,
                    row: r,
                    col: c,
                });
            }
        }
        if row[r] != 1.0 {
            return Err(RobustError::CorrelationDiagonal {
                group: gi,
                index: r,
                value: row[r],
            });
        }
    }
    let c = DMatrix::from_fn(m, m, |r, col| g.matrix[r][col]);
    let l = c
        .cholesky()
        .ok_or(RobustError::CorrelationNotPositiveDefinite { group: gi })?
        .l();
    // nalgebra's Cholesky accepts semi-definite matrices up to rounding; demand a
    // strictly positive pivot so that degenerate groups are refused, not sampled.
    if (0..m).any(|i| l[(i, i)].is_nan() || l[(i, i)] <= 1e-12) {
        return Err(RobustError::CorrelationNotPositiveDefinite { group: gi });
    }
    let chol = (0..m)
        .flat_map(|r| (0..m).map(move |c| (r, c)))
        .map(|(r, c)| l[(r, c)])
        .collect();
    Ok(CompiledGroup { members, chol })
}

/// `(w >> 11 + ½)·2⁻⁵³`: a uniform in the open interval (0, 1).
#[inline]
fn open01(w: u64) -> f64 {
    ((w >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

impl Sampler {
    /// Validate `spec` (distributions, names, correlation matrices) and prepare sampling.
    pub fn new(spec: &SamplingSpec) -> Result<Self> {
        if spec.samples == 0 {
            return Err(RobustError::NoSamples);
        }
        let n = spec.parameters.len();
        for (i, p) in spec.parameters.iter().enumerate() {
            if spec.parameters[..i].iter().any(|q| q.name == p.name) {
                return Err(RobustError::DuplicateParameter(p.name.clone()));
            }
        }
        let marginals = spec
            .parameters
            .iter()
            .map(compile_marginal)
            .collect::<Result<Vec<_>>>()?;
        let index_of = |name: &str| spec.parameters.iter().position(|p| p.name == name);
        let mut grouped = vec![false; n];
        let groups = spec
            .correlations
            .iter()
            .enumerate()
            .map(|(gi, g)| compile_group(gi, g, &index_of, &mut grouped))
            .collect::<Result<Vec<_>>>()?;
        let lhs = match spec.method {
            Method::MonteCarlo => Vec::new(),
            Method::LatinHypercube => (0..n as u64)
                .map(|j| {
                    let key = mix64(spec.seed ^ mix64(j.wrapping_add(0x4c48_535f_6b65_7973)));
                    FeistelPermutation::new(spec.samples, key)
                })
                .collect(),
        };
        Ok(Self {
            spec: spec.clone(),
            nominal: spec.parameters.iter().map(|p| p.nominal).collect(),
            marginals,
            grouped,
            groups,
            base: ChaCha8Rng::seed_from_u64(spec.seed),
            lhs,
        })
    }

    /// The validated specification.
    pub fn spec(&self) -> &SamplingSpec {
        &self.spec
    }

    /// Number of parameters (length of the sampled vector).
    pub fn dimension(&self) -> usize {
        self.nominal.len()
    }

    /// Buffers for [`Sampler::sample`]; make one per thread or chunk and reuse it.
    pub fn scratch(&self) -> Scratch {
        Scratch {
            u: vec![0.0; self.dimension()],
            z: vec![0.0; self.dimension()],
            words: vec![0; 2 * self.dimension()],
            pair: None,
        }
    }

    /// Latin hypercube stratum `π_j(k) ∈ [0, N)` of parameter `j` in sample `k`
    /// (`None` for Monte Carlo).
    pub fn lhs_stratum(&self, j: usize, k: u64) -> Option<u64> {
        self.lhs.get(j).map(|p| p.apply(k))
    }

    /// The uniforms `u_j ∈ (0, 1)` of sample `k` (after stratification for LHS), before
    /// the marginals and the copula. Panics if `k ≥ N` under LHS.
    pub fn uniforms(&self, k: u64, u: &mut [f64]) {
        let mut rng = self.base.clone();
        rng.set_stream(k / 2);
        rng.set_word_pos(0);
        let odd = (k % 2) as usize;
        for i in 0..2 * u.len() {
            let w = rng.next_u64();
            if i % 2 == odd {
                u[i / 2] = open01(w);
            }
        }
        self.stratify(k, u);
    }

    /// [`Self::uniforms`] through the scratch's cached pair (same values; one keystream
    /// generation per pair of consecutive samples).
    fn uniforms_cached(&self, k: u64, scratch: &mut Scratch) {
        let pair = k / 2;
        if scratch.pair != Some(pair) {
            let mut rng = self.base.clone();
            rng.set_stream(pair);
            rng.set_word_pos(0);
            for w in scratch.words.iter_mut() {
                *w = rng.next_u64();
            }
            scratch.pair = Some(pair);
        }
        let odd = (k % 2) as usize;
        for (x, w) in scratch.u.iter_mut().zip(scratch.words.chunks_exact(2)) {
            *x = open01(w[odd]);
        }
        self.stratify(k, &mut scratch.u);
    }

    /// Latin hypercube: map `u` into sample `k`'s strata (no-op for Monte Carlo).
    fn stratify(&self, k: u64, u: &mut [f64]) {
        if !self.lhs.is_empty() {
            let n = self.spec.samples as f64;
            for (j, x) in u.iter_mut().enumerate() {
                *x = ((self.lhs[j].apply(k) as f64 + *x) / n).min(1.0 - f64::EPSILON / 2.0);
            }
        }
    }

    /// Parameter values of sample `k` into `out` (length [`Sampler::dimension`]).
    /// Allocation-free; `scratch` from [`Sampler::scratch`].
    pub fn sample(&self, k: u64, scratch: &mut Scratch, out: &mut [f64]) {
        self.uniforms_cached(k, scratch);
        let u = &scratch.u;
        for j in 0..out.len() {
            if !self.grouped[j] {
                out[j] = self.nominal[j] + self.marginals[j].at_uniform(u[j]);
            }
        }
        let z = &mut scratch.z;
        for g in &self.groups {
            let m = g.members.len();
            for (i, &j) in g.members.iter().enumerate() {
                z[i] = normal_quantile(u[j]);
            }
            // z' = L z, row by row (L lower triangular).
            for (r, &j) in g.members.iter().enumerate() {
                let row = &g.chol[r * m..r * m + r + 1];
                let zc: f64 = row.iter().zip(&z[..=r]).map(|(l, z)| l * z).sum();
                out[j] = self.nominal[j] + self.marginals[j].at_normal(zc);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn param(name: &str, d: Distribution) -> Parameter {
        Parameter {
            name: name.into(),
            nominal: 100.0,
            scale: Scale::Absolute,
            distribution: d,
        }
    }

    #[test]
    fn as241_quantile_matches_statrs_erfc_inv() {
        // Dense grid in the centre, geometric in both tails down to 1e-300.
        let mut ps: Vec<f64> = (1..2000).map(|i| i as f64 / 2000.0).collect();
        for e in 1..=300 {
            let t = 10f64.powi(-e);
            ps.extend([t, 3.7 * t, 1.0 - t.max(1e-16)]);
        }
        for p in ps {
            let z = normal_quantile(p);
            let r = -SQRT_2 * statrs::function::erf::erfc_inv(2.0 * p);
            assert!(
                (z - r).abs() <= 4e-15 * r.abs().max(1e-300) + 1e-300,
                "p {p:e}: {z} vs statrs {r}"
            );
        }
        assert_eq!(normal_quantile(0.5), 0.0);
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
        assert!(normal_quantile(1.5).is_nan() && normal_quantile(-0.1).is_nan());
        // Odd symmetry holds exactly where 1 − p is exact (the tails use min(p, 1 − p)).
        for p in [2f64.powi(-30), 2f64.powi(-7), 0.125, 0.25] {
            assert_eq!(normal_quantile(p), -normal_quantile(1.0 - p));
        }
    }

    #[test]
    fn quantile_inverts_cdf_in_both_tails() {
        // Upper tail only to z = 3: above it 1 − Φ(z) itself has lost digits in f64
        // (the sampler draws from the mirrored side there, see `Marginal::Truncated`).
        for z in [-8.0, -5.0, -2.0, -0.3, 0.0, 0.7, 3.0] {
            let p = normal_cdf(z);
            assert!(
                (normal_quantile(p) - z).abs() < 1e-9 * (1.0 + z.abs()),
                "{z}"
            );
        }
        assert!((normal_cdf(1.959_963_984_540_054) - 0.975).abs() < 1e-15);
    }

    #[test]
    fn cached_refills_give_the_uncached_uniforms_in_any_order() {
        for d in [1usize, 5, 12, 16, 17, 40] {
            let spec = SamplingSpec {
                seed: 3,
                samples: 1000,
                method: Method::MonteCarlo,
                parameters: (0..d)
                    .map(|i| param(&format!("p{i}"), Distribution::Normal { sigma: 1.0 }))
                    .collect(),
                correlations: vec![],
            };
            let s = Sampler::new(&spec).unwrap();
            let mut scratch = s.scratch();
            let mut direct = vec![0.0; d];
            // forwards, backwards and jumping: every cache hit and miss pattern
            let ks: Vec<u64> = (0..40)
                .chain((0..40).rev())
                .chain([7, 999, 3, 500, 501])
                .collect();
            let mut seen = std::collections::HashSet::new();
            for k in ks {
                s.uniforms(k, &mut direct);
                s.uniforms_cached(k, &mut scratch);
                assert_eq!(direct, scratch.u, "d {d} k {k}");
                seen.insert(direct[0].to_bits());
            }
            assert_eq!(seen.len(), 43, "d {d}: samples must differ");
        }
        // An appended parameter leaves the draws of the others unchanged.
        let make = |d: usize| {
            Sampler::new(&SamplingSpec {
                seed: 3,
                samples: 100,
                method: Method::MonteCarlo,
                parameters: (0..d)
                    .map(|i| param(&format!("p{i}"), Distribution::Normal { sigma: 1.0 }))
                    .collect(),
                correlations: vec![],
            })
            .unwrap()
        };
        let (a, b) = (make(12), make(13));
        let (mut ua, mut ub) = (vec![0.0; 12], vec![0.0; 13]);
        for k in 0..100 {
            a.uniforms(k, &mut ua);
            b.uniforms(k, &mut ub);
            assert_eq!(ua[..], ub[..12], "k {k}");
        }
    }

    #[test]
    fn sample_depends_on_seed_and_index_only() {
        let spec = SamplingSpec {
            seed: 9,
            samples: 100,
            method: Method::MonteCarlo,
            parameters: vec![param("a", Distribution::Normal { sigma: 1.0 })],
            correlations: vec![],
        };
        let s = Sampler::new(&spec).unwrap();
        let mut sc = s.scratch();
        let (mut x, mut y) = ([0.0], [0.0]);
        s.sample(42, &mut sc, &mut x);
        s.sample(3, &mut sc, &mut y); // different sample in between
        let mut x2 = [0.0];
        Sampler::new(&spec).unwrap().sample(42, &mut sc, &mut x2);
        assert_eq!(x[0].to_bits(), x2[0].to_bits());
        assert_ne!(x[0], y[0]);
    }

    #[test]
    fn relative_scale_uses_abs_nominal() {
        let mut p = param("a", Distribution::Uniform { half_width: 0.1 });
        p.scale = Scale::Relative;
        p.nominal = -50.0;
        let spec = SamplingSpec {
            seed: 1,
            samples: 1000,
            method: Method::MonteCarlo,
            parameters: vec![p],
            correlations: vec![],
        };
        let s = Sampler::new(&spec).unwrap();
        let mut sc = s.scratch();
        let mut x = [0.0];
        for k in 0..1000 {
            s.sample(k, &mut sc, &mut x);
            assert!((-55.0..=-45.0).contains(&x[0]));
        }
    }

    #[test]
    fn truncated_stays_in_bounds_including_mirrored_tail() {
        for (lo, hi) in [(-1.0, 2.0), (2.5, 4.0), (-4.0, -2.5)] {
            let spec = SamplingSpec {
                seed: 3,
                samples: 2000,
                method: Method::LatinHypercube,
                parameters: vec![param(
                    "t",
                    Distribution::TruncatedNormal {
                        sigma: 1.0,
                        lower: lo,
                        upper: hi,
                    },
                )],
                correlations: vec![],
            };
            let s = Sampler::new(&spec).unwrap();
            let mut sc = s.scratch();
            let mut x = [0.0];
            for k in 0..2000 {
                s.sample(k, &mut sc, &mut x);
                let d = x[0] - 100.0;
                assert!(d >= lo - 1e-9 && d <= hi + 1e-9, "{d} not in [{lo}, {hi}]");
            }
        }
    }
}
