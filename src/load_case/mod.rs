//! Load cases: the quasi-static loads on the powertrain that the nonlinear statics
//! (`load_solve`) balance with the mounts' force–deflection curves (`mount_curve`).
//!
//! A case's generalised load at the CG, vehicle axes, `F = [f; m]` (N, N·m), is
//!
//! - `f = m_pt g₀ (a + γ (−vertical)) + Σ_p f_p`: the acceleration field `a` on the
//!   powertrain in g (`acceleration_g`; 1 g braking is `a` = 1 g **forward**, where the
//!   powertrain is thrown), gravity added when `γ = 1` (`gravity = true`, the default),
//!   `g₀ = criteria.gravity` (m/s² per g), and the point loads' forces;
//! - `m = s T crank + Σ_p (m_p + (p − cg) × f_p)`: the engine torque
//!   `T = max_torque × gear_ratio × final_drive × dynamic_factor` about the crank axis,
//!   `s = +1` for `drive` (the sense of `statics`' torque-reaction case), `−1` for
//!   `reverse`, `0` without torque; the point loads' moments about the CG.
//!
//! So a case `curb` (gravity only) is `statics`' gravity case and a drive case without
//! gravity at `engine.gear_ratio` its torque-reaction case.
//!
//! `load_cases = "standard"` takes the set of [`standard`] (its accelerations need
//! `axes.forward`); a `[[load_case]]` of a standard name overrides that case's keys one
//! by one, any other name adds a case. Validation: [`setup`]. A case may name another
//! (`start_from`, e.g. the curb) whose equilibrium Newton's method starts from: the
//! preloaded position. With convex mount energies the equilibrium is unique, so the
//! start changes the iterations, not the result. `modes_at = "curb"` (any case's name)
//! also solves the modes about that case's equilibrium with the mounts' tangent rates
//! `k g′(d)` (the preloaded position: a snubber in contact stiffens the modes).
//!
//! Units: SI (m, N, N·m, rad); g in `criteria.gravity`. References:
//! `shared/pms-model.md`; Yu, Naganathan & Dukkipati, Mech. Mach. Theory 36 (2001).

pub mod setup;
pub mod standard;

use crate::mount_curve::MountCurves;
use nalgebra::{Vector3, Vector6};

/// A force and a moment applied at a point, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLoad {
    /// The point, vehicle axes, m.
    pub point: Vector3<f64>,
    /// Force, N.
    pub force_n: Vector3<f64>,
    /// Moment, N·m.
    pub moment_n_m: Vector3<f64>,
}

/// One validated load case.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCase {
    /// Unique name.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The acceleration field besides gravity, g, vehicle axes.
    pub acceleration_g: Vector3<f64>,
    /// Whether gravity is added.
    pub gravity: bool,
    /// The signed engine torque about the crank axis, N·m (`s T`; 0 without torque).
    pub torque_n_m: f64,
    /// Point loads.
    pub point_loads: Vec<PointLoad>,
    /// The case (index in [`LoadCases::cases`]) whose equilibrium the solve starts from.
    pub start_from: Option<usize>,
    /// The generalised load at the CG `[f; m]`, N and N·m (see the module docs).
    pub load: Vector6<f64>,
}

/// A problem's load cases and its mounts' curves (in layout order), validated.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCases {
    /// The cases in file order: the standard set first (in its order), then the others.
    pub cases: Vec<LoadCase>,
    /// Each mount's curves and limits, in the layout's order.
    pub mounts: Vec<MountCurves>,
    /// The case (index in `cases`) about whose equilibrium the modes are also solved with
    /// the tangent rates (`modes_at`).
    pub modes_at: Option<usize>,
}

/// The generalised load at `cg` of a case's parts (see the module docs).
pub fn case_load(
    weight_n: f64,
    vertical: &Vector3<f64>,
    crank: &Vector3<f64>,
    cg: &Vector3<f64>,
    case: &LoadCase,
) -> Vector6<f64> {
    let gravity = if case.gravity {
        -vertical
    } else {
        Vector3::zeros()
    };
    let mut f = weight_n * (case.acceleration_g + gravity);
    let mut m = crank * case.torque_n_m;
    for p in &case.point_loads {
        f += p.force_n;
        m += p.moment_n_m + (p.point - cg).cross(&p.force_n);
    }
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}
