//! The standard set of load cases (`load_cases = "standard"`), as `[[load_case]]` keys.
//!
//! Accelerations in g on top of gravity (every case has `gravity = true`), with `up` the
//! vertical, `fwd` the vehicle's forward direction (`axes.forward`) and
//! `left = up × fwd`:
//!
//! | case | acceleration | torque | start |
//! | --- | --- | --- | --- |
//! | `curb` | 0 (1 g down in all) | – | rest |
//! | `bump` | 2 g down (3 g down in all) | – | curb |
//! | `rebound` | 2 g up (1 g up in all) | – | curb |
//! | `cornering_left` | 1 g right (a left turn throws the powertrain outwards) | – | curb |
//! | `cornering_right` | 1 g left | – | curb |
//! | `braking` | 1 g forward | – | curb |
//! | `full_throttle` | 0.5 g rearward | drive, `engine.gear_ratio` | curb |
//! | `reverse` | 0 | reverse, `engine.gear_ratio` | curb |
//!
//! The torque cases need `engine.max_torque`; `gear_ratio` is the engine's (its overall
//! first-gear ratio), `final_drive` and `dynamic_factor` 1 unless overridden.

use crate::problem::raw_load::{LoadCaseSpec, TorqueSense};
use nalgebra::Vector3;

/// The standard cases' names, in order.
pub const NAMES: [&str; 8] = [
    "curb",
    "bump",
    "rebound",
    "cornering_left",
    "cornering_right",
    "braking",
    "full_throttle",
    "reverse",
];

/// Whether the standard case `name` needs the forward direction.
pub fn needs_forward(name: &str) -> bool {
    matches!(
        name,
        "cornering_left" | "cornering_right" | "braking" | "full_throttle"
    )
}

/// The standard cases' keys for `up` and `fwd` (unit vectors; `fwd` is only read by the
/// cases of [`needs_forward`]).
pub fn cases(up: &Vector3<f64>, fwd: &Vector3<f64>) -> Vec<LoadCaseSpec> {
    let left = up.cross(fwd);
    let case = |name: &str, a: Vector3<f64>, torque: Option<TorqueSense>| LoadCaseSpec {
        name: name.to_string(),
        acceleration_g: Some(a.into()),
        gravity: Some(true),
        torque,
        start_from: (name != "curb").then(|| "curb".to_string()),
        ..LoadCaseSpec::default()
    };
    vec![
        case(NAMES[0], Vector3::zeros(), None),
        case(NAMES[1], -2.0 * up, None),
        case(NAMES[2], 2.0 * up, None),
        case(NAMES[3], -left, None),
        case(NAMES[4], left, None),
        case(NAMES[5], *fwd, None),
        case(NAMES[6], -0.5 * fwd, Some(TorqueSense::Drive)),
        case(NAMES[7], Vector3::zeros(), Some(TorqueSense::Reverse)),
    ]
}
