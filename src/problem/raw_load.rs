//! The schema of load cases (`load_cases`, `[[load_case]]`) and of a mount's nonlinear
//! force–deflection curves (`[mount.curve]`, `max_deflection_mm`, `max_force_n`), as
//! plain data in the file's units. Validation: `problem::curve_spec` (curves) and
//! `load_case::setup` (cases).
//!
//! ```toml
//! load_cases = "standard"                # curb, bump, rebound, cornering_left/right,
//!                                        # braking, full_throttle, reverse
//! [axes]
//! forward = "-z"                         # the standard set needs the vehicle's forward
//!
//! [[mount]]
//! name = "front"
//! stiffness = [150, 700, 150]            # the static rates: each curve's slope at zero
//! curve.all = { free_travel_mm = 6, snubber_rate = 1500 }          # units.stiffness
//! curve.v = { free_travel_mm = [4, 8], snubber_rate = [3000, 2000] } # [negative, positive]
//! curve.w = { deflection_mm = [-10, -5, 0, 5, 10], force_n = [-4500, -750, 0, 750, 4500] }
//! max_deflection_mm = [10, 8, 10]        # travel limits along u, v, w
//! max_force_n = [3000, 6000, 3000]       # load limits along u, v, w
//!
//! [[load_case]]
//! name = "full_throttle"                 # a standard name: overrides the keys given
//! dynamic_factor = 1.8                   # clutch drop
//!
//! [[load_case]]
//! name = "pothole"
//! acceleration_g = [0, -4, 0.5]          # vehicle axes, on top of gravity
//! point_load = [{ point = [0, 400, -1500], force_n = [0, 0, 500] }]
//! ```
//!
//! Units: a curve's deflections and travels in mm and forces in N (the unit is in the
//! key), snubber rates in `units.stiffness`; accelerations in g (`criteria.gravity`);
//! a point load's point in `units.length`, its force in N and moment in N·m.

use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

/// One `[[load_case]]`: every key but `name` is optional (a standard case's keys, or the
/// defaults: no acceleration, gravity on, no torque, no point loads, a start from rest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LoadCaseSpec {
    /// Unique name (a standard case's name overrides that case's keys).
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The acceleration field on the powertrain besides gravity, in g, vehicle axes: the
    /// load at the CG is `m g a` (1 g braking is `a` = 1 g forward).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub acceleration_g: Option<[f64; 3]>,
    /// Whether gravity's 1 g along −vertical is added (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<bool>,
    /// Engine torque: `drive`, `reverse` or `none` (the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque: Option<TorqueSense>,
    /// The gear ratio multiplying `engine.max_torque` (default `engine.gear_ratio`, else 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gear_ratio: Option<f64>,
    /// The final-drive ratio (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_drive: Option<f64>,
    /// A factor on the torque, e.g. for a clutch drop (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_factor: Option<f64>,
    /// Extra forces and moments at points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_load: Option<Vec<PointLoadSpec>>,
    /// The case whose equilibrium Newton's method starts from (e.g. `curb`, the
    /// preloaded position); default: the unloaded position.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_from: Option<String>,
}

/// The sense of a load case's engine torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TorqueSense {
    /// The torque-reaction sense of `engine` (`+crank`).
    Drive,
    /// The opposite sense.
    Reverse,
    /// No engine torque.
    None,
}

/// A force and a moment at a point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLoadSpec {
    /// Where the force acts, vehicle axes, `units.length`.
    #[serde(deserialize_with = "super::exact::array")]
    pub point: [f64; 3],
    /// The force on the powertrain, vehicle axes, N.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub force_n: Option<[f64; 3]>,
    /// A moment on the powertrain, vehicle axes, N·m.
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub moment_n_m: Option<[f64; 3]>,
}

/// `[mount.curve]`: a force–deflection curve per local direction; `all` applies to every
/// direction (with a static rate) not given by its own key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MountCurveSpec {
    /// The curve of every direction without its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub all: Option<AxisCurveSpec>,
    /// Local u (a rod's axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u: Option<AxisCurveSpec>,
    /// Local v.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<AxisCurveSpec>,
    /// Local w.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w: Option<AxisCurveSpec>,
}

/// One direction's curve: the progressive form (`free_travel_mm`, `snubber_rate`) or a
/// table (`deflection_mm`, `force_n`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AxisCurveSpec {
    /// Progressive: the free travel before the snubber, mm (one number or
    /// `[negative side, positive side]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_travel_mm: Option<Sides>,
    /// Progressive: the rate once the snubber is engaged, `units.stiffness`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snubber_rate: Option<Sides>,
    /// Table: deflections, mm, strictly increasing, through 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deflection_mm: Option<Vec<f64>>,
    /// Table: the spring's force at each deflection, N (0 at 0, strictly increasing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_n: Option<Vec<f64>>,
}

/// A value per side of a direction: one number for both, or `[negative, positive]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sides {
    /// The same on both sides.
    Both(f64),
    /// `[negative side, positive side]`.
    Each([f64; 2]),
}

impl Sides {
    /// `[negative side, positive side]`.
    pub fn pair(&self) -> [f64; 2] {
        match *self {
            Sides::Both(x) => [x, x],
            Sides::Each(p) => p,
        }
    }
}

impl Serialize for Sides {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Sides::Both(x) => s.serialize_f64(*x),
            Sides::Each(p) => p.serialize(s),
        }
    }
}

struct SidesVisitor;

impl<'de> Visitor<'de> for SidesVisitor {
    type Value = Sides;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number (both sides) or an array [negative side, positive side]")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Sides, E> {
        Ok(Sides::Both(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Sides, E> {
        Ok(Sides::Both(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Sides, E> {
        Ok(Sides::Both(v as f64))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Sides, A::Error> {
        let mut out = [0.0; 2];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        let mut len = 2;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            len += 1;
        }
        if len != 2 {
            return Err(de::Error::invalid_length(len, &self));
        }
        Ok(Sides::Each(out))
    }
}

impl<'de> Deserialize<'de> for Sides {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Sides, D::Error> {
        d.deserialize_any(SidesVisitor)
    }
}

/// `load_cases`: a named set of load cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadCaseSet {
    /// curb, bump, rebound, cornering_left, cornering_right, braking, full_throttle,
    /// reverse (`load_case::standard`).
    Standard,
}
