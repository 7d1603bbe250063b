//! The `[tolerance]` section as plain data (file units): manufacturing tolerances of
//! mounts and powertrain for `mountopt robust`. Validated by
//! [`crate::tolerance::Tolerances::new`].

use super::raw_optimize::OneOrThree;
use serde::{Deserialize, Serialize};

/// A deviation distribution: exactly one of the six forms. `*_percent` forms are relative
/// to nominal; the others are absolute in the file's unit of the quantity. With `sigma`
/// or `three_sigma`, `truncate_sigma = k` truncates the normal at ±k σ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DistributionSpec {
    /// Normal, standard deviation (absolute).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<OneOrThree>,
    /// Normal, standard deviation in % of nominal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_percent: Option<OneOrThree>,
    /// Normal given by its ±3σ band (absolute).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub three_sigma: Option<OneOrThree>,
    /// Normal given by its ±3σ band in % of nominal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub three_sigma_percent: Option<OneOrThree>,
    /// Uniform ± half-width (absolute).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniform: Option<OneOrThree>,
    /// Uniform ± half-width in % of nominal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniform_percent: Option<OneOrThree>,
    /// Truncate a normal at ± this many σ (truncated normal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truncate_sigma: Option<f64>,
}

/// `[[tolerance.mount]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountToleranceSpec {
    /// Mount name, or `"*"` for every mount.
    pub name: String,
    /// Each rate ku, kv, kw independently (stiffness unit for absolute forms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<DistributionSpec>,
    /// One factor for all three rates (relative forms only): a softer batch is softer in
    /// every direction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_factor: Option<DistributionSpec>,
    /// Correlation between the mount's three rates (with `stiffness`), in [−1, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_correlation: Option<f64>,
    /// Position x, y, z (length unit; relative forms are not meaningful here).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<DistributionSpec>,
    /// The three Euler angles of the mount's sequence (angle unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angles: Option<DistributionSpec>,
}

/// `[tolerance.powertrain]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PowertrainToleranceSpec {
    /// Mass (mass unit for absolute forms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<DistributionSpec>,
    /// CG x, y, z (length unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cg: Option<DistributionSpec>,
    /// Moments of inertia Ixx, Iyy, Izz (inertia unit for absolute forms); products
    /// of inertia are kept at nominal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<DistributionSpec>,
}

/// The whole `[tolerance]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ToleranceSpec {
    /// Default sample count (CLI `--samples` overrides; default 100000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<u64>,
    /// Default seed (CLI `--seed` overrides; default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Default method, `"mc"` or `"lhs"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<crate::robust::Method>,
    /// Lower limit on each mode's largest KE share, % (a decoupling target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ked_min_percent: Option<f64>,
    /// Upper limit on the largest static mount deflection under gravity (length unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deflection: Option<f64>,
    /// Mount tolerances.
    #[serde(default, rename = "mount", skip_serializing_if = "Vec::is_empty")]
    pub mounts: Vec<MountToleranceSpec>,
    /// Powertrain tolerances.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub powertrain: Option<PowertrainToleranceSpec>,
}
