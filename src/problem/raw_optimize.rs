//! The `[optimize]` section as plain data (file units): design space, objective, solver.
//!
//! Validated by [`crate::design::DesignSpace::new`] and [`crate::objective::Objective::new`].

use serde::{Deserialize, Serialize};

/// One number for all three components, or three numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum OneOrThree {
    /// The same value for x, y, z (or u, v, w, or the three angles).
    One(f64),
    /// One value per component.
    Three([f64; 3]),
}

/// A number, or an array of exactly three numbers (anything else is an error saying
/// so, not serde's "did not match any variant of untagged enum").
impl<'de> Deserialize<'de> for OneOrThree {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = OneOrThree;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a number (the same for all three components) or an array of exactly 3 numbers",
                )
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<OneOrThree, E> {
                Ok(OneOrThree::One(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<OneOrThree, E> {
                Ok(OneOrThree::One(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<OneOrThree, E> {
                Ok(OneOrThree::One(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<OneOrThree, A::Error> {
                super::exact::array(serde::de::value::SeqAccessDeserializer::new(seq))
                    .map(OneOrThree::Three)
            }
        }
        d.deserialize_any(V)
    }
}

impl OneOrThree {
    /// The three components.
    pub fn get(&self) -> [f64; 3] {
        match *self {
            OneOrThree::One(v) => [v; 3],
            OneOrThree::Three(v) => v,
        }
    }
}

/// Bounds of a 3-vector of parameters: absolute `min`/`max`, `factor = [lo, hi]` of
/// nominal (rates), or `delta` (± around nominal). A component whose bounds coincide is
/// fixed (no design variable).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BoundsSpec {
    /// Absolute lower bounds (file units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<OneOrThree>,
    /// Absolute upper bounds (file units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<OneOrThree>,
    /// `[lo, hi]` factors of the nominal value (rates only).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub factor: Option<[f64; 2]>,
    /// ± around nominal (file units), per component or one for all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta: Option<OneOrThree>,
    /// How the unit interval maps to the range: `"linear"` or `"log"` (rates default to
    /// log, positions and angles are always linear).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<Scale>,
}

/// Mapping of a normalised coordinate `u ∈ [0, 1]` to a parameter range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// `lo + u (hi − lo)`.
    Linear,
    /// `lo (hi/lo)^u` (needs `lo > 0`).
    Log,
}

/// `[[optimize.mount]]`: which parameters of one mount are free.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountDesignSpec {
    /// The mount's name (must exist in `[[mount]]`).
    pub name: String,
    /// Bounds of `[ku, kv, kw]` (stiffness unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<BoundsSpec>,
    /// Bounds of the orientation's three Euler angles (angle unit), in the mount's own
    /// sequence (`euler_zxz` if it was given as axes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angles: Option<BoundsSpec>,
    /// Bounds of the position (length unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<BoundsSpec>,
    /// Limits `[lo, hi]` on ku/kv.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub ratio_uv: Option<[f64; 2]>,
    /// Limits on ku/kw.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub ratio_uw: Option<[f64; 2]>,
    /// Limits on kv/kw.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub ratio_vw: Option<[f64; 2]>,
    /// A supplier catalogue (CSV, path relative to the problem file): the mount picks one
    /// part; replaces `stiffness`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<String>,
}

/// `[[optimize.mirror]]`: `mount` mirrors `source` about a plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorSpec {
    /// The mirrored mount (its own values in `[[mount]]` are replaced).
    pub mount: String,
    /// The mount it mirrors.
    pub source: String,
    /// Normal of the mirror plane: `"x"`, `"y"`, `"z"` or a vector.
    pub normal: crate::geometry::AxisSpec,
    /// Signed distance of the plane from the origin along the normal (length unit; default 0).
    #[serde(default)]
    pub offset: f64,
}

/// `[optimize.objective]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// Frame of the KED used by the decoupling terms: `"vehicle"` (default), `"principal"`, `"tra"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<FrameName>,
    /// Decoupling weights `w_j` per mode (default all 1).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub weights: Option<[f64; 6]>,
    /// Decoupling form: `"max"` (`Σ w_j (1 − max_k KE_kj)`, default), `"threshold"`
    /// (`Σ w_j max(0, t − max_k KE_kj)`), or `"none"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decoupling: Option<DecouplingForm>,
    /// Threshold `t` of the threshold form, % (default 90).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold_percent: Option<f64>,
    /// Lower edge of the frequency band, Hz (default 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_lo: Option<f64>,
    /// Upper edge, Hz (default 0.707 × idle firing frequency).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_hi: Option<f64>,
    /// Band penalty weight ρ_f (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho_band: Option<f64>,
    /// Required gap between adjacent modes, Hz (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub separation_hz: Option<f64>,
    /// Alternatively, a required gap as a fraction of the lower mode's frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub separation_ratio: Option<f64>,
    /// Separation penalty weight ρ_s (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho_separation: Option<f64>,
    /// "Target DOF per mode" terms.
    #[serde(default, rename = "target", skip_serializing_if = "Vec::is_empty")]
    pub targets: Vec<TargetSpec>,
    /// Static limits.
    #[serde(default, rename = "static", skip_serializing_if = "Option::is_none")]
    pub statics: Option<StaticLimitSpec>,
    /// Weight of the rate-ratio penalty (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho_ratio: Option<f64>,
    /// Terms on the forced response to `[excitation]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response: Option<ResponseObjectiveSpec>,
}

/// `[optimize.objective.response]`: the forces the mounts transmit to the body under the
/// problem's `[excitation]` (per mount, the resultant RMS over the excitation's
/// components).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ResponseObjectiveSpec {
    /// The force that scales the terms, N (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_force_n: Option<f64>,
    /// Weight of the largest mount force at idle / reference (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub idle_weight: Option<f64>,
    /// Weight of the RMS over the speed range of the largest mount force / reference
    /// (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_weight: Option<f64>,
    /// Speeds of the range in the optimizer, evenly over `[excitation]`'s (default 12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpm_points: Option<usize>,
    /// A limit on every mount's force at idle and over the range, N: one number, or one per
    /// mount in file order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_force_n: Option<ForceLimitSpec>,
    /// Penalty weight on the squared relative excess over `max_force_n` (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
}

/// One force limit for every mount, or one per mount.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ForceLimitSpec {
    /// The same limit on every mount, N.
    All(f64),
    /// One limit per mount in file order, N.
    PerMount(Vec<f64>),
}

/// KED frame names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameName {
    /// Vehicle axes.
    Vehicle,
    /// Principal inertia axes.
    Principal,
    /// Roll axis = TRA.
    Tra,
}

/// Decoupling forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DecouplingForm {
    /// `Σ_j w_j (1 − max_k KE_kj)`.
    Max,
    /// `Σ_j w_j max(0, t − max_k KE_kj)`.
    Threshold,
    /// No decoupling term.
    None,
}

/// `[[optimize.objective.target]]`: the mode dominated by `dof` (in `frame`) must have at
/// least `min_percent` of its energy there; penalty `rho · max(0, t − KE)²` (fractions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Coordinate: `"x"`, `"y"`, `"z"`, `"rx"`, `"ry"`, `"rz"` (in the TRA frame the roll
    /// about the TRA is the rotation about the crank's axis, e.g. `"rx"` for crank = x).
    pub dof: String,
    /// Frame (default `"vehicle"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<FrameName>,
    /// Mode number (1-based); omitted = the mode with the largest share in `dof`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<usize>,
    /// Required share, %.
    pub min_percent: f64,
    /// Penalty weight (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
}

/// `[optimize.objective.static]`: limits under gravity (and torque reaction when given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticLimitSpec {
    /// Largest mount deflection magnitude (length unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deflection: Option<f64>,
    /// Largest mount reaction magnitude, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_load_n: Option<f64>,
    /// Penalty weight on squared relative excess (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
    /// Include the load cases: every mount direction's deflection relative to its
    /// `max_deflection_mm` and force relative to its `max_force_n`, in every case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_cases: Option<bool>,
    /// Load cases in which no snubber may be in contact (the engagement relative to the
    /// free travel is the excess).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_snubber: Option<Vec<String>>,
}

/// `[optimize.solver]`: search settings (all optional).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Evaluation budget (default 20000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget: Option<u64>,
    /// Default seed (the CLI's `--seed` overrides).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Particles per swarm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles: Option<usize>,
    /// Independent swarm starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restarts: Option<usize>,
    /// Best distinct candidates polished by Nelder–Mead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polish: Option<usize>,
    /// Fraction of the budget given to the swarm phase (rest: polish).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swarm_fraction: Option<f64>,
    /// Checkpoint interval, seconds (default 30).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_seconds: Option<f64>,
}

/// `[optimize.robust]`: optimize a statistic of the objective over the `[tolerance]`
/// distribution, evaluated on a fixed set of samples (common random numbers).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSpec {
    /// Samples per design (default 32).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Seed of the fixed sample set (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The cost is `mean(J) + k·std(J)` (default k = 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
    /// Optional constraint `P(infeasible) ≤ p`, penalised by `rho · max(0, P − p)²`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_violation_probability: Option<f64>,
    /// Weight of that penalty (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
}

/// When the full vehicle (the file's `[vehicle]` section) enters the optimization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehicleEvaluate {
    /// Search on the rigid base, then re-rank the best few distinct candidates on the
    /// full stage-4 vehicle model.
    Final,
    /// Every candidate's frequency terms from the reduced (Craig–Bampton) vehicle; the
    /// best few distinct candidates are then re-ranked on the full model as with `Final`.
    Every,
}

impl VehicleEvaluate {
    /// The key's value as written in the file: `"final"` or `"every"`.
    pub fn name(&self) -> &'static str {
        match self {
            VehicleEvaluate::Final => "final",
            VehicleEvaluate::Every => "every",
        }
    }
}

/// `[optimize.vehicle]`: the full-vehicle step of the optimization (needs `[vehicle]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleOptionSpec {
    /// `"final"` or `"every"`.
    pub evaluate: VehicleEvaluate,
    /// How many distinct best candidates of the search are re-ranked on the full
    /// vehicle (default 5; both modes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidates: Option<usize>,
}

/// The whole `[optimize]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OptimizeSpec {
    /// Objective terms.
    #[serde(default)]
    pub objective: ObjectiveSpec,
    /// Search settings.
    #[serde(default)]
    pub solver: SolverSpec,
    /// Free parameters per mount.
    #[serde(default, rename = "mount", skip_serializing_if = "Vec::is_empty")]
    pub mounts: Vec<MountDesignSpec>,
    /// Mirror pairs.
    #[serde(default, rename = "mirror", skip_serializing_if = "Vec::is_empty")]
    pub mirrors: Vec<MirrorSpec>,
    /// Robust optimization over the `[tolerance]` distribution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustSpec>,
    /// The full-vehicle step (with a `[vehicle]` section).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleOptionSpec>,
}
