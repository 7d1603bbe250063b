//! The schema of the engine's excitation (`[excitation]`) for `mountopt response`, as
//! plain data in the file's units. Validation: `excitation::setup`.
//!
//! ```toml
//! [excitation]
//! max_rpm = 6000                          # the sweep runs from engine.idle_rpm (or min_rpm)
//! rpm_points = 200                        # default 100
//! damping_ratio = 0.02                    # optional viscous ζ on the six modes
//!
//! [excitation.firing]                     # the firing torque about the crank axis
//! mean_multiple = 2.5                     # amplitude = 2.5 × the mean torque at that speed
//! torque_curve = { rpm = [800, 2000, 4000, 6000], torque = [70, 95, 100, 85] }
//! # or: bmep_bar = 10, displacement_l = 1.0 (a constant mean torque)
//! # or: amplitude = { rpm = [...], torque = [...] } (the amplitude itself)
//!
//! [excitation.crank_train]                # unbalanced inertia forces and couples
//! layout = "inline"                       # inline (2–6), v6-60, v6-90, v8-cross-plane
//! reciprocating_mass = 0.42               # per cylinder, units.mass
//! crank_radius = 40.0                     # units.length
//! conrod_length = 132.0
//! cylinder_pitch = 84.0
//! centre = [0, 0, 0]                      # the crank axis's mid-point (default the CG)
//! cylinder_axis = "+y"                    # default axes.vertical
//! counterweight_fraction = 0.5            # extra counterweight, fraction of m r (default 0)
//! orders = [1, 2]                         # default [1, 2]
//!
//! [[excitation.load]]                     # a user harmonic load
//! name = "alternator"
//! point = [150, 300, 0]                   # units.length
//! force_n = [0, 40, 0]
//! order = 2.5                             # or frequency_hz = 120
//! phase_deg = 0
//! ```
//!
//! Torques in `units.torque`; `bmep_bar` in bar and `displacement_l` in litres (the unit is
//! in the key); forces in N and moments in N·m; rpm in revolutions per minute.

use crate::geometry::AxisSpec;
use serde::{Deserialize, Serialize};

/// `[excitation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcitationSpec {
    /// Lowest speed of the sweep, rpm (default `engine.idle_rpm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_rpm: Option<f64>,
    /// Highest speed of the sweep, rpm.
    pub max_rpm: f64,
    /// Speeds of the sweep, evenly spaced (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpm_points: Option<usize>,
    /// Viscous modal damping ratio added to every mode (default 0: the mounts' own loss).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// The firing torque.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub firing: Option<FiringSpec>,
    /// The crank train's inertia forces and couples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crank_train: Option<CrankTrainSpec>,
    /// User harmonic loads, `[[excitation.load]]`.
    #[serde(default, rename = "load", skip_serializing_if = "Option::is_none")]
    pub loads: Option<Vec<HarmonicLoadSpec>>,
}

/// A torque against engine speed: `rpm` increasing, `torque` in `units.torque`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RpmTableSpec {
    /// Engine speeds, rpm, strictly increasing.
    pub rpm: Vec<f64>,
    /// Torque at each speed, `units.torque`.
    pub torque: Vec<f64>,
}

/// `[excitation.firing]`: exactly one of `amplitude` and `mean_multiple`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FiringSpec {
    /// The firing order per crank revolution (default `cylinders · 2 / strokes`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<f64>,
    /// The torque amplitude itself against speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<RpmTableSpec>,
    /// The amplitude as a multiple of the mean torque at that speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_multiple: Option<f64>,
    /// The mean torque against speed (for `mean_multiple`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_curve: Option<RpmTableSpec>,
    /// Brake mean effective pressure, bar (with `displacement_l`: a constant mean torque).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bmep_bar: Option<f64>,
    /// Displacement, litres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub displacement_l: Option<f64>,
    /// Phase of the torque at `t = 0` (cylinder 1 at its top dead centre), degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_deg: Option<f64>,
}

/// `[excitation.crank_train]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrankTrainSpec {
    /// `inline`, `v6-60`, `v6-90` or `v8-cross-plane` (with `engine.cylinders`).
    pub layout: String,
    /// Reciprocating mass per cylinder, `units.mass`.
    pub reciprocating_mass: f64,
    /// Crank radius (half the stroke), `units.length`.
    pub crank_radius: f64,
    /// Conrod length, centre to centre, `units.length`.
    pub conrod_length: f64,
    /// Distance between neighbouring cylinders (of a bank) along the crank, `units.length`.
    pub cylinder_pitch: f64,
    /// The mid-point of the cylinders on the crank axis, vehicle axes, `units.length`
    /// (default the CG).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub centre: Option<[f64; 3]>,
    /// Cylinder 1's axis, pointing to its head (default `axes.vertical`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cylinder_axis: Option<AxisSpec>,
    /// Extra counterweight per pin, as a fraction of `reciprocating_mass × crank_radius`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub counterweight_fraction: Option<f64>,
    /// The orders computed (default `[1, 2]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orders: Option<Vec<i64>>,
}

/// One `[[excitation.load]]`: a harmonic force and moment at a point, at an order of the
/// engine speed or at a fixed frequency (exactly one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicLoadSpec {
    /// Unique, non-empty name.
    pub name: String,
    /// Where the load acts, vehicle axes, `units.length`.
    #[serde(deserialize_with = "super::exact::array")]
    pub point: [f64; 3],
    /// Force amplitude on the powertrain, vehicle axes, N.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub force_n: Option<[f64; 3]>,
    /// Moment amplitude on the powertrain, vehicle axes, N·m.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub moment_n_m: Option<[f64; 3]>,
    /// The order per crank revolution (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<f64>,
    /// A fixed frequency, Hz (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// Phase at `t = 0`, degrees (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_deg: Option<f64>,
}
