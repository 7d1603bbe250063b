//! Reading a command's output directory for the report: which command wrote it, and its
//! files as plain data.
//!
//! The readers are tolerant by design: every struct here takes only the fields the
//! report draws, ignores any other (newer versions add fields, e.g. frequency-dependent
//! mount data), and gives optional parts a default, so an output of a later version
//! still renders. A file that is missing where the command always writes it, or that
//! does not parse, is an [`HtmlError`] naming the file and (for JSON) the key path.
//!
//! Units are those of the files: analysis.json, robust.json and vehicle.json are SI
//! (frequencies in Hz, KE shares in %, lengths in m, forces in N); summary.json's
//! `variables` are in the problem file's units; `history.csv` is evaluations against
//! the best objective (dimensionless).

use super::HtmlError;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// What wrote a directory, recognised by its main file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `mountopt analyze --out`: `analysis.json`.
    Analyze,
    /// `mountopt optimize`: `summary.json` (with `history.csv`).
    Optimize,
    /// `mountopt robust` / `merge`: `robust.json` (with `partial.json`).
    Robust,
    /// `mountopt vehicle --out`: `vehicle.json`.
    Vehicle,
}

impl Kind {
    /// Every kind, in report order.
    pub const ALL: [Kind; 4] = [Kind::Analyze, Kind::Optimize, Kind::Robust, Kind::Vehicle];

    /// The file that marks a directory as this command's output.
    pub fn marker(self) -> &'static str {
        match self {
            Kind::Analyze => "analysis.json",
            Kind::Optimize => "summary.json",
            Kind::Robust => "robust.json",
            Kind::Vehicle => "vehicle.json",
        }
    }

    /// The command's name.
    pub fn command(self) -> &'static str {
        match self {
            Kind::Analyze => "analyze",
            Kind::Optimize => "optimize",
            Kind::Robust => "robust",
            Kind::Vehicle => "vehicle",
        }
    }
}

/// The kinds of output in `dir` (a directory may hold more than one).
pub fn detect(dir: &Path) -> Result<Vec<Kind>, HtmlError> {
    if !dir.is_dir() {
        return Err(HtmlError::NotADirectory(dir.to_path_buf()));
    }
    let kinds: Vec<Kind> = Kind::ALL
        .into_iter()
        .filter(|k| dir.join(k.marker()).is_file())
        .collect();
    if kinds.is_empty() {
        return Err(HtmlError::NotAnOutput(dir.to_path_buf()));
    }
    Ok(kinds)
}

fn read_text(path: &Path) -> Result<String, HtmlError> {
    std::fs::read_to_string(path).map_err(|source| HtmlError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parse a JSON file into `T`; an error names the file and the key path.
pub fn json<T: DeserializeOwned>(path: &Path) -> Result<T, HtmlError> {
    let text = read_text(path)?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| HtmlError::Parse {
        path: path.to_path_buf(),
        message: format!("`{}`: {}", e.path(), e.inner()),
    })
}

/// A numeric CSV table: its header and rows (every cell a number).
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Columns of numbers, `columns[j][i]` = row `i` of column `j`.
    pub columns: Vec<Vec<f64>>,
}

/// Read a CSV file of numbers (first row the header); an error names file, row and column.
pub fn numeric_csv(path: &Path) -> Result<Table, HtmlError> {
    let text = read_text(path)?;
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let bad = |message: String| HtmlError::Parse {
        path: path.to_path_buf(),
        message,
    };
    let header: Vec<String> = r
        .headers()
        .map_err(|e| bad(format!("header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut columns = vec![Vec::new(); header.len()];
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| bad(format!("row {}: {e}", i + 2)))?;
        for (j, cell) in rec.iter().enumerate().take(header.len()) {
            let v: f64 = cell.trim().parse().map_err(|_| {
                bad(format!(
                    "row {}, column `{}`: expected a number, found {cell:?}",
                    i + 2,
                    header[j]
                ))
            })?;
            columns[j].push(v);
        }
    }
    Ok(Table { header, columns })
}

// ---------------------------------------------------------------- analysis.json

/// One mode of analysis.json.
#[derive(Debug, Clone, Deserialize)]
pub struct Mode {
    /// 1-based number.
    pub mode: usize,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Dominant coordinate in vehicle axes.
    #[serde(default)]
    pub dominant: String,
    /// Its share, %.
    #[serde(default)]
    pub ked_max_percent: f64,
    /// M-normalised shape `[x, y, z, rx, ry, rz]` at the CG.
    #[serde(default)]
    pub shape: Vec<f64>,
}

/// A KED table in one frame.
#[derive(Debug, Clone, Deserialize)]
pub struct KedTable {
    /// `"vehicle"`, `"principal"` or `"tra"`.
    pub frame: String,
    /// Coordinate names (rows).
    pub coordinates: Vec<String>,
    /// `percent_by_mode[j][k]`: mode `j`, coordinate `k`, %.
    pub percent_by_mode: Vec<Vec<f64>>,
}

/// The KED tables.
#[derive(Debug, Clone, Deserialize)]
pub struct KedTables {
    /// Vehicle axes.
    pub vehicle: KedTable,
    /// Principal inertia axes.
    pub principal: Option<KedTable>,
    /// TRA frame.
    pub tra: Option<KedTable>,
}

/// The torque roll axis.
#[derive(Debug, Clone, Deserialize)]
pub struct Tra {
    /// Unit direction, vehicle axes.
    pub direction: [f64; 3],
    /// Crank axis, unit, vehicle axes.
    pub crank: [f64; 3],
    /// Angle TRA–crank, degrees.
    pub angle_to_crank_deg: f64,
    /// Mode closest to a roll about the TRA (1-based).
    pub closest_mode: usize,
    /// Its frequency, Hz.
    #[serde(default)]
    pub closest_mode_frequency_hz: f64,
    /// Its roll share about the TRA, %.
    #[serde(default)]
    pub closest_mode_roll_percent: f64,
    /// Angle between the TRA and that mode's rotation axis, degrees.
    #[serde(default)]
    pub angle_to_mode_axis_deg: f64,
}

/// One mount of a static load case.
#[derive(Debug, Clone, Deserialize)]
pub struct StaticMount {
    /// Mount name.
    pub name: String,
    /// Deflection in the mount's local u, v, w axes, m.
    pub deflection_local_m: [f64; 3],
    /// Reaction on the powertrain in local axes, N.
    #[serde(default)]
    pub reaction_local_n: [f64; 3],
    /// |deflection|, m.
    #[serde(default)]
    pub deflection_magnitude_m: f64,
    /// |reaction|, N.
    #[serde(default)]
    pub reaction_magnitude_n: f64,
}

/// One static load case.
#[derive(Debug, Clone, Deserialize)]
pub struct StaticCase {
    /// `"gravity"` or `"torque_reaction"`.
    pub load: String,
    /// CG displacement, m.
    #[serde(default)]
    pub cg_displacement_m: [f64; 3],
    /// Rotation, rad.
    #[serde(default)]
    pub rotation_rad: [f64; 3],
    /// Per mount.
    pub mounts: Vec<StaticMount>,
}

/// The static cases.
#[derive(Debug, Clone, Deserialize)]
pub struct Statics {
    /// Gravity.
    pub gravity: StaticCase,
    /// Torque reaction, when the engine has `max_torque`.
    #[serde(default)]
    pub torque_reaction: Option<StaticCase>,
}

/// One load case on the nonlinear mounts.
#[derive(Debug, Clone, Deserialize)]
pub struct LoadCase {
    /// Case name.
    pub name: String,
    /// Newton iterations.
    #[serde(default)]
    pub iterations: u32,
    /// Mounts with a snubber engaged.
    #[serde(default)]
    pub snubbers_engaged: usize,
    /// The largest local deflection, m.
    #[serde(default)]
    pub largest_deflection_m: f64,
    /// Where (`"<mount> <axis>"`).
    #[serde(default)]
    pub largest_deflection_at: String,
    /// No limit exceeded.
    pub pass: bool,
    /// The limits exceeded.
    #[serde(default)]
    pub reasons: Vec<String>,
}

/// The load cases on the nonlinear mounts (absent without any).
#[derive(Debug, Clone, Deserialize)]
pub struct LoadCases {
    /// In the problem's order.
    pub cases: Vec<LoadCase>,
}

/// The verdicts.
#[derive(Debug, Clone, Deserialize)]
pub struct Verdicts {
    /// Every mode at or below the upper limit.
    pub all_below_upper_limit: bool,
    /// First mode at or above the lower limit, if one is set.
    #[serde(default)]
    pub above_lower_limit: Option<bool>,
    /// Adjacent modes far enough apart.
    pub separation_ok: bool,
    /// Required gap, Hz.
    pub required_separation_hz: f64,
    /// Smallest gap, Hz.
    pub min_gap_hz: f64,
    /// All pass.
    pub pass: bool,
    /// The lower limit, Hz, if the file states one (newer versions).
    #[serde(default)]
    pub lower_limit_hz: Option<f64>,
    /// The limits the verdicts used (newer versions: `lower_hz`, `source`, …).
    #[serde(default)]
    pub limits: Option<VerdictLimits>,
    /// Why the design fails, one sentence each with the amount (newer versions).
    #[serde(default)]
    pub reasons: Vec<String>,
}

/// `verdicts.limits` of analysis.json (the parts the report shows).
#[derive(Debug, Clone, Deserialize, Default)]
pub struct VerdictLimits {
    /// Lower band limit, Hz.
    #[serde(default)]
    pub lower_hz: Option<f64>,
    /// Where the limits come from (`criteria` or `optimize.objective`).
    #[serde(default)]
    pub source: Option<String>,
}

/// analysis.json, the parts the report draws.
#[derive(Debug, Clone, Deserialize)]
pub struct Analysis {
    /// Problem name.
    pub name: String,
    /// Idle firing frequency, Hz.
    pub firing_frequency_hz: f64,
    /// Upper limit, Hz.
    pub upper_limit_hz: f64,
    /// Its factor.
    #[serde(default = "default_factor")]
    pub upper_limit_factor: f64,
    /// Lower limit, Hz, if the file states one (newer versions).
    #[serde(default)]
    pub lower_limit_hz: Option<f64>,
    /// Modes, ascending.
    pub modes: Vec<Mode>,
    /// KED tables.
    pub ked: KedTables,
    /// Torque roll axis.
    pub tra: Tra,
    /// Statics.
    pub statics: Statics,
    /// The load cases on the nonlinear mounts, if the problem has any.
    #[serde(default)]
    pub load_cases: Option<LoadCases>,
    /// Verdicts.
    pub verdicts: Verdicts,
    /// Warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

fn default_factor() -> f64 {
    0.707
}

// ---------------------------------------------------------------- summary.json

/// Objective terms (dimensionless).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Terms {
    /// Decoupling.
    pub decoupling: f64,
    /// Band.
    pub band: f64,
    /// Separation.
    pub separation: f64,
    /// Targets.
    pub targets: f64,
    /// Static limits.
    pub statics: f64,
    /// Rate ratios.
    pub ratio: f64,
    /// Total J.
    pub total: f64,
}

/// Constraint violations (amounts; 0 = satisfied).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Violations {
    /// Band, Hz (summed distance outside the band).
    pub band_hz: f64,
    /// Separation shortfall, Hz.
    pub separation_hz: f64,
    /// Target shortfall, percentage points.
    pub target_percent: f64,
    /// Static limits, relative excess.
    pub statics_relative: f64,
    /// Rate ratios, relative excess.
    pub ratio_relative: f64,
    /// No violation.
    pub feasible: bool,
}

/// summary.json, the parts the report draws.
#[derive(Debug, Clone, Deserialize)]
pub struct Summary {
    /// Problem name.
    pub problem: String,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
    /// Objective of the written design.
    pub objective: f64,
    /// Its terms.
    pub terms: Terms,
    /// Its violations.
    #[serde(default)]
    pub violations: Violations,
    /// Nominal design's terms.
    pub nominal: Terms,
    /// Frequencies of the written design, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Nominal frequencies, Hz.
    pub nominal_frequencies_hz: Vec<f64>,
    /// Evaluations.
    #[serde(default)]
    pub evaluations: u64,
    /// Budget.
    #[serde(default)]
    pub budget: u64,
    /// Interrupted run.
    #[serde(default)]
    pub interrupted: bool,
    /// Design variables `(name, value in file units)`.
    #[serde(default)]
    pub variables: Vec<(String, f64)>,
    /// Normalised point `u ∈ [0, 1]ⁿ` (0 = lower bound, 1 = upper bound).
    #[serde(default)]
    pub best_point: Vec<f64>,
    /// Robust figures, if a robust run.
    #[serde(default)]
    pub robust: Option<serde_json::Value>,
    /// Vehicle re-ranking, if any.
    #[serde(default)]
    pub vehicle: Option<serde_json::Value>,
}

// ---------------------------------------------------------------- robust.json

/// Limits of an output.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Limits {
    /// Lower limit.
    pub lower: Option<f64>,
    /// Upper limit.
    pub upper: Option<f64>,
}

/// Capability against the limits.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Capability {
    /// Probability of violation.
    pub p_violation: f64,
    /// Distance mean → nearest limit, σ.
    pub sigma_level: Option<f64>,
    /// Cpk.
    pub cpk: Option<f64>,
}

/// Statistics of one output.
#[derive(Debug, Clone, Deserialize)]
pub struct Stat {
    /// Output name (e.g. `f1_hz`).
    pub name: String,
    /// Samples.
    #[serde(default)]
    pub count: u64,
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
    /// Limits.
    #[serde(default)]
    pub limits: Limits,
    /// Capability.
    #[serde(default)]
    pub capability: Capability,
}

/// One mode of robust.json.
#[derive(Debug, Clone, Deserialize)]
pub struct RobustMode {
    /// 1-based.
    pub mode: usize,
    /// Nominal frequency, Hz.
    #[serde(default)]
    pub nominal_frequency_hz: f64,
    /// Nominal dominant DOF.
    #[serde(default)]
    pub nominal_dominant: String,
    /// Frequency statistics, Hz.
    pub frequency_hz: Stat,
    /// Largest KE share statistics, %.
    pub ke_max_percent: Stat,
    /// Probability that the dominant DOF switches.
    #[serde(default)]
    pub dominant_switch_probability: f64,
}

/// robust.json, the parts the report draws.
#[derive(Debug, Clone, Deserialize)]
pub struct Robust {
    /// Problem name.
    pub problem: String,
    /// Samples.
    pub samples: u64,
    /// Failed samples.
    #[serde(default)]
    pub failed_samples: u64,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
    /// `"mc"` or `"lhs"`.
    #[serde(default)]
    pub method: String,
    /// Toleranced parameters.
    #[serde(default)]
    pub parameters: Vec<String>,
    /// Modes.
    pub modes: Vec<RobustMode>,
    /// Adjacent gaps, Hz.
    #[serde(default)]
    pub separations: Vec<Stat>,
    /// Objective and terms.
    #[serde(default)]
    pub objective: Vec<Stat>,
    /// Largest static deflection, m.
    #[serde(default)]
    pub max_static_deflection_m: Option<Stat>,
    /// Probability that the mode order (by dominant DOF) switches.
    #[serde(default)]
    pub mode_order_switch_probability: f64,
}

/// A fixed-edge histogram of partial.json.
#[derive(Debug, Clone, Deserialize)]
pub struct Histogram {
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Counts of equal bins.
    pub counts: Vec<u64>,
}

/// One output of partial.json.
#[derive(Debug, Clone, Deserialize)]
pub struct PartialOutput {
    /// Output name.
    pub name: String,
    /// Its histogram.
    pub histogram: Histogram,
}

/// partial.json, the histograms.
#[derive(Debug, Clone, Deserialize)]
pub struct Partial {
    /// Outputs.
    pub outputs: Vec<PartialOutput>,
}

// ---------------------------------------------------------------- vehicle.json

/// One powertrain mode of a stage.
#[derive(Debug, Clone, Deserialize)]
pub struct StageMode {
    /// Mode number in the stage.
    pub mode: usize,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Powertrain share of the kinetic energy, %.
    pub powertrain_energy_percent: f64,
    /// Dominant powertrain DOF.
    pub dominant: String,
    /// Best-matching stage-1 mode.
    #[serde(default)]
    pub stage1_mode: Option<usize>,
    /// Its MAC.
    #[serde(default)]
    pub mac: Option<f64>,
    /// Mount share of the strain energy, %.
    #[serde(default)]
    pub mount_strain_energy_percent: Option<f64>,
}

/// One stage.
#[derive(Debug, Clone, Deserialize)]
pub struct Stage {
    /// 1–4.
    pub stage: u8,
    /// `"flexible"` or `"rigid"`.
    pub frame: String,
    /// The six powertrain modes.
    pub powertrain_modes: Vec<StageMode>,
    /// 6th minus 7th share, points.
    #[serde(default)]
    pub margin_percent: Option<f64>,
    /// DOFs.
    #[serde(default)]
    pub dofs: usize,
}

/// A transmissibility peak.
#[derive(Debug, Clone, Deserialize)]
pub struct Peak {
    /// Mount.
    pub mount: String,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Ratio.
    pub ratio: f64,
    /// Transmitted force, N.
    #[serde(default)]
    pub force_n: f64,
}

/// The transmissibility summary of one frame variant.
#[derive(Debug, Clone, Deserialize)]
pub struct Transmissibility {
    /// `"flexible"` or `"rigid"`.
    pub frame: String,
    /// Modes kept.
    #[serde(default)]
    pub kept_modes: usize,
    /// Peaks.
    #[serde(default)]
    pub peaks: Vec<Peak>,
    /// Mounts.
    #[serde(default)]
    pub mounts: Vec<String>,
}

/// vehicle.json, the parts the report draws.
#[derive(Debug, Clone, Deserialize)]
pub struct Vehicle {
    /// Problem name.
    pub problem: String,
    /// Frame mass, kg.
    #[serde(default)]
    pub frame_mass_kg: f64,
    /// Idle firing, Hz.
    pub idle_firing_hz: f64,
    /// Isolation limit, Hz.
    pub isolation_limit_hz: f64,
    /// Stages.
    pub stages: Vec<Stage>,
    /// Transmissibility per variant.
    #[serde(default)]
    pub transmissibility: Vec<Transmissibility>,
}

/// A path in `dir`.
pub fn file(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}
