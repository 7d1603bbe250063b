//! The problem file as plain data, exactly as written (file units, no checks).
//!
//! Every table denies unknown keys so a typo never passes silently. [`super::validate`]
//! turns this into the typed, SI-unit [`crate::model::Problem`].

use super::raw_inertia::inertia_table;
pub use super::raw_inertia::InertiaSpec;
pub use super::raw_load::{
    AxisCurveSpec, LoadCaseSet, LoadCaseSpec, MountCurveSpec, PointLoadSpec, Sides, TorqueSense,
};
pub use super::raw_rate::{AxisRateSpec, DecouplerSpec, MountKind, PronyTermSpec, RateModelSpec};
use crate::geometry::AxisSpec;
use crate::units::Units;
use serde::{Deserialize, Serialize};

/// A whole problem file (`*.toml` or `*.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    /// Short identifier of the problem (used for output directories).
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// A named set of load cases (`"standard"`), besides (and overridden by) `[[load_case]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_cases: Option<LoadCaseSet>,
    /// A load case (e.g. `"curb"`) about whose equilibrium the modes are also solved, with
    /// the mounts' tangent rates there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes_at: Option<String>,
    /// Units of every quantity in the file.
    pub units: Units,
    /// Which way is up and where the crankshaft points.
    pub axes: AxesSpec,
    /// Mass properties.
    pub powertrain: PowertrainSpec,
    /// Engine data for the firing frequency and the torque-reaction load case.
    pub engine: EngineSpec,
    /// Pass/fail criteria (all optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub criteria: Option<CriteriaSpec>,
    /// The mounts, as an array of tables `[[mount]]`.
    #[serde(rename = "mount")]
    pub mounts: Vec<MountSpec>,
    /// Manufacturing tolerances for `mountopt robust`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<super::raw_tolerance::ToleranceSpec>,
    /// Design space, objective and solver settings for `mountopt optimize`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimize: Option<super::raw_optimize::OptimizeSpec>,
    /// Frame, suspension and transmissibility for `mountopt vehicle`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<super::raw_vehicle::VehicleSpec>,
    /// Load cases for the nonlinear statics, as an array of tables `[[load_case]]`.
    #[serde(default, rename = "load_case", skip_serializing_if = "Option::is_none")]
    pub load_case: Option<Vec<LoadCaseSpec>>,
    /// The engine's excitation for `mountopt response`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excitation: Option<super::raw_excitation::ExcitationSpec>,
}

/// `[axes]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxesSpec {
    /// 'Up'; gravity acts along −vertical.
    pub vertical: AxisSpec,
    /// The crankshaft axis (the torque roll axis is computed for a torque about it).
    pub crank: AxisSpec,
    /// The vehicle's forward direction (needed by the standard load cases).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward: Option<AxisSpec>,
}

/// How the file's products of inertia are to be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProductsOfInertia {
    /// `Ixy = ∫ x·y dm`; the tensor's off-diagonal entries are `−Ixy` (thesis Table 1).
    Integral,
    /// The numbers are the tensor's off-diagonal entries themselves.
    Tensor,
}

/// `[powertrain]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowertrainSpec {
    /// Mass.
    pub mass: f64,
    /// Centre of gravity in vehicle axes.
    #[serde(deserialize_with = "super::exact::array")]
    pub cg: [f64; 3],
    /// Inertia about the CG, in vehicle axes (a table only: no positional form).
    #[serde(deserialize_with = "inertia_table")]
    pub inertia: InertiaSpec,
    /// Convention of the products of inertia (required: data sheets differ).
    pub products_of_inertia: ProductsOfInertia,
}

/// `[engine]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// Number of cylinders.
    pub cylinders: u32,
    /// 2 or 4.
    pub strokes: u32,
    /// Idle speed, rpm.
    pub idle_rpm: f64,
    /// Maximum engine torque (in `units.torque`, default N·m), for the torque-reaction case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_torque: Option<f64>,
    /// Overall ratio multiplying `max_torque` to give the reaction torque (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_ratio: Option<f64>,
}

/// `[criteria]`: thresholds for the verdicts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CriteriaSpec {
    /// Every mode must be at or below this factor × the idle firing frequency (default 0.707).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper_limit_factor: Option<f64>,
    /// Optional lower bound on the first mode, Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_limit_hz: Option<f64>,
    /// Minimum gap between adjacent modes, Hz (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_separation_hz: Option<f64>,
    /// Which rates the modes use: `static` (default), `at_frequency` (with
    /// `modal_frequency_hz`) or `at_mode` (each mode at its own frequency).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_rates: Option<ModalRatesSpec>,
    /// The frequency of `modal_rates = "at_frequency"`, Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_frequency_hz: Option<f64>,
    /// Gravitational acceleration, m/s² (default 9.80665).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
}

/// A mount's orientation: exactly one of the Euler sequences, or the local axes `u` and `v`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OrientationSpec {
    /// Z-X-Z Euler angles, `R = Rz(a)·Rx(b)·Rz(c)`.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub euler_zxz: Option<[f64; 3]>,
    /// Z-Y-X Tait–Bryan angles, `R = Rz(a)·Ry(b)·Rx(c)`.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub euler_zyx: Option<[f64; 3]>,
    /// X-Y-Z Tait–Bryan angles, `R = Rx(a)·Ry(b)·Rz(c)`.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub euler_xyz: Option<[f64; 3]>,
    /// Local u axis in vehicle coordinates (with `v`; `w = u × v`).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub u: Option<[f64; 3]>,
    /// Local v axis in vehicle coordinates.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub v: Option<[f64; 3]>,
}

/// One `[[mount]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountSpec {
    /// Unique name.
    pub name: String,
    /// Elastic centre of the mount in vehicle axes (same frame as the CG).
    #[serde(deserialize_with = "super::exact::array")]
    pub position: [f64; 3],
    /// `mount` (three springs, the default) or `rod` (one axial spring to `body_point`).
    #[serde(default, skip_serializing_if = "is_default_kind")]
    pub kind: MountKind,
    /// Static rates `[ku, kv, kw]` along the local axes (a mount; not for a rod).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub stiffness: Option<[f64; 3]>,
    /// A rod's static axial rate (its local u).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_stiffness: Option<f64>,
    /// A rod's body end in vehicle axes; its axis runs from `position` to here.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub body_point: Option<[f64; 3]>,
    /// Local axes; omitted means aligned with the vehicle axes (not for a rod).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationSpec>,
    /// Frequency-dependent rate laws per local direction (default: static rates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_model: Option<RateModelSpec>,
    /// Free text (e.g. an assumption about the data).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Supplier part number (e.g. the catalogue part `optimize` picked).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<String>,
    /// The part's rate tolerances along u, v, w as fractions (`0.1` = ±10 %), e.g. a
    /// catalogue's `tol_ku, tol_kv, tol_kw`; the supplier specification's windows.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "super::exact::opt_array"
    )]
    pub rate_tolerance: Option<[f64; 3]>,
    /// Nonlinear force–deflection curves per local direction (default: linear at the
    /// static rates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<MountCurveSpec>,
    /// Travel limits along u, v, w, mm (either sense).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "super::exact::opt_array"
    )]
    pub max_deflection_mm: Option<[f64; 3]>,
    /// Load limits along u, v, w, N (either sense).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "super::exact::opt_array"
    )]
    pub max_force_n: Option<[f64; 3]>,
}

fn is_default_kind(k: &MountKind) -> bool {
    *k == MountKind::Mount
}

/// `[criteria] modal_rates`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModalRatesSpec {
    /// The static rates.
    Static,
    /// The storage rates at `modal_frequency_hz`.
    AtFrequency,
    /// Each mode with the storage rates at its own frequency.
    AtMode,
}
