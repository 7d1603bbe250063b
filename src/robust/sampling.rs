//! Tolerance distributions and the reproducible sampler: sample `k` is a function of
//! (seed, k) alone (and of N for Latin hypercube).
//!
//! # Streams
//! Sample `k` reads its uniforms from `ChaCha8Rng::seed_from_u64(seed)` switched to stream
//! `k` (`set_stream(k)`, word position 0): ChaCha's 64-bit stream id selects an independent
//! keystream, so sample `k` never depends on thread count, chunking or shard split. Each
//! sample draws exactly one uniform per parameter, in parameter order:
//! `u = (w >> 11 + ½)·2⁻⁵³ ∈ (0, 1)` from a 64-bit word `w` (never 0 or 1, so inverse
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
//! `Φ⁻¹(p) = −√2·erfc⁻¹(2p)` uses `statrs::function::erf::erfc_inv` (Boost's rational
//! approximations; `Φ⁻¹(0.975)` is within 1 ulp of 1.959963984540054). statrs's own `erfc`
//! is not used: it is off by ~5·10⁻¹¹ relative at |z| = 1.96 (measured), libm's is exact
//! to rounding. `rand_distr` samples distributions but has no quantile functions, which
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
use statrs::function::erf::erfc_inv;
use std::f64::consts::SQRT_2;

/// Standard normal CDF `Φ(z) = ½·erfc(−z/√2)`.
#[inline]
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / SQRT_2)
}

/// Standard normal quantile `Φ⁻¹(p) = −√2·erfc⁻¹(2p)`, `p ∈ (0, 1)`.
#[inline]
pub fn normal_quantile(p: f64) -> f64 {
    -SQRT_2 * erfc_inv(2.0 * p)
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
        rng.set_stream(k);
        rng.set_word_pos(0);
        for x in u.iter_mut() {
            *x = open01(rng.next_u64());
        }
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
        let u = &mut scratch.u;
        self.uniforms(k, u);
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
