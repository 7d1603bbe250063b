//! The schema of a mount's rate models (`[mount.rate_model]`) and of a torque rod, as
//! plain data in the file's units. Validation: `problem::rate_spec`.
//!
//! ```toml
//! [[mount]]
//! name = "front"
//! position = [0.30, 0.0, 0.10]
//! stiffness = [150, 150, 300]            # the static rates, units.stiffness
//! rate_model.all = { model = "fractional", alpha = 0.2, k1_ratio = 0.127 }
//! rate_model.w = { model = "hydraulic", rubber_rate = 200, ... }
//!
//! [[mount]]
//! name = "roll restrictor"
//! kind = "rod"
//! position = [-0.20, 0.0, -0.10]         # the powertrain end
//! body_point = [-0.45, 0.0, -0.10]       # the body end; the axis runs between them
//! axial_stiffness = 120                  # units.stiffness
//! rate_model.u = { model = "hysteretic", dynamic_ratio = 1.3, loss_factor = 0.1 }
//! ```
//!
//! Rates are in `units.stiffness` (e.g. N/mm), dampings in `units.stiffness`·s, `k1` in
//! `units.stiffness`·s^α; the fluid parameters of the hydraulic model are SI, their unit
//! in the key.

use serde::{Deserialize, Serialize};

/// What a `[[mount]]` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MountKind {
    /// Three orthogonal springs at a point (the default).
    #[default]
    Mount,
    /// A torque rod / roll restrictor: one axial spring between a powertrain point and a
    /// body point.
    Rod,
}

/// `[mount.rate_model]`: a law per local direction; `all` applies to every direction not
/// given by its own key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RateModelSpec {
    /// The law of every direction without its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub all: Option<AxisRateSpec>,
    /// The law of local u (a rod's axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u: Option<AxisRateSpec>,
    /// The law of local v.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<AxisRateSpec>,
    /// The law of local w.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w: Option<AxisRateSpec>,
}

/// One direction's law: `model` and that model's keys (the others must be absent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AxisRateSpec {
    /// `static`, `hysteretic`, `kelvin_voigt`, `fractional`, `maxwell`, `table` or
    /// `hydraulic`.
    pub model: String,
    /// hysteretic: η.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
    /// hysteretic: dynamic rate / static rate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_ratio: Option<f64>,
    /// hysteretic: the dynamic rate, units.stiffness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_rate: Option<f64>,
    /// kelvin_voigt: damping `c`, units.stiffness·s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// fractional: order α, 0 < α < 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// fractional: `k1`, units.stiffness·s^α.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    /// fractional: `k1 / k0`, s^α.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k1_ratio: Option<f64>,
    /// maxwell: the Prony terms.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terms: Option<Vec<PronyTermSpec>>,
    /// table: the CSV file (relative to the problem file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// table: a factor on the measured curve (default 1; `best.toml` writes it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// table, hydraulic: the excitation amplitude the model is evaluated at, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_mm: Option<f64>,
    /// hydraulic: rubber rate `k_r`, units.stiffness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rubber_rate: Option<f64>,
    /// hydraulic: rubber damping `b_r`, units.stiffness·s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rubber_damping: Option<f64>,
    /// hydraulic: piston area `A_p`, m².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston_area_m2: Option<f64>,
    /// hydraulic: upper-chamber compliance `C₁`, m⁵/N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compliance_upper_m5_per_n: Option<f64>,
    /// hydraulic: lower-chamber compliance `C₂`, m⁵/N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compliance_lower_m5_per_n: Option<f64>,
    /// hydraulic: track inertance `I`, kg/m⁴.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track_inertance_kg_per_m4: Option<f64>,
    /// hydraulic: track resistance `R`, N·s/m⁵.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track_resistance_n_s_per_m5: Option<f64>,
    /// hydraulic: an optional decoupler.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decoupler: Option<DecouplerSpec>,
}

/// One Prony term: exactly one of `rate` (units.stiffness) or `ratio` (of the static
/// rate), and the relaxation time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PronyTermSpec {
    /// `kᵢ`, units.stiffness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
    /// `kᵢ / k∞`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio: Option<f64>,
    /// `τᵢ`, s.
    pub tau_s: f64,
}

/// A hydraulic mount's decoupler path, open while the amplitude is within its gap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecouplerSpec {
    /// Inertance `I_d`, kg/m⁴.
    pub inertance_kg_per_m4: f64,
    /// Resistance `R_d`, N·s/m⁵.
    pub resistance_n_s_per_m5: f64,
    /// Free gap (half travel), mm.
    pub gap_mm: f64,
}
