//! Static deflection and mount loads.
//!
//! Solve `K u = F` (6×6, `K` positive definite after validation) at the CG for:
//! - gravity: `F = [−m g · vertical; 0]`;
//! - torque reaction (when `engine.max_torque` is given): `F = [0; T · crank]` with
//!   `T = max_torque × gear_ratio` (the opposite sense gives the negated results).
//!
//! Mount deflection `Δ_i = B_i u` (vehicle axes) and, in the mount's local axes, `R_iᵀ Δ_i`.
//! The **reaction** of a mount on the powertrain is `−k_i Δ_i` (vehicle axes); reactions and
//! the applied load balance: `Σ_i f_i + F = 0` (forces) and the same for moments about the CG.

use crate::model::{MountLayout, Problem};
use nalgebra::{Matrix6, Vector3, Vector6};
use serde::Serialize;

/// One mount's static state in one load case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountStatic {
    /// Mount name.
    pub name: String,
    /// Deflection of the mount point in vehicle axes, m.
    pub deflection_m: [f64; 3],
    /// Deflection along the mount's local u, v, w, m.
    pub deflection_local_m: [f64; 3],
    /// Reaction force of the mount on the powertrain, vehicle axes, N.
    pub reaction_n: [f64; 3],
    /// Reaction force along the mount's local u, v, w, N.
    pub reaction_local_n: [f64; 3],
    /// Magnitude of the deflection, m.
    pub deflection_magnitude_m: f64,
    /// Magnitude of the reaction, N.
    pub reaction_magnitude_n: f64,
}

/// One static load case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticCase {
    /// `"gravity"` or `"torque_reaction"`.
    pub load: &'static str,
    /// Applied generalised force at the CG `[Fx, Fy, Fz, Mx, My, Mz]`, N and N·m.
    pub applied: [f64; 6],
    /// CG translation, m.
    pub cg_displacement_m: [f64; 3],
    /// Rotation about the CG, rad.
    pub rotation_rad: [f64; 3],
    /// Per mount, in file order.
    pub mounts: Vec<MountStatic>,
}

/// Both static load cases.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Statics {
    /// Gravity.
    pub gravity: StaticCase,
    /// Torque reaction about the crank axis, if the engine's torque is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_reaction: Option<StaticCase>,
}

fn to3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Solve one load case. `k` must be positive definite (validated problems guarantee it).
pub fn solve_case(
    layout: &MountLayout,
    cg: &Vector3<f64>,
    k: &Matrix6<f64>,
    load: &'static str,
    f: Vector6<f64>,
) -> StaticCase {
    let u = k
        .cholesky()
        .map(|c| c.solve(&f))
        .or_else(|| k.lu().solve(&f))
        .unwrap_or_else(Vector6::zeros);
    let mounts = layout
        .mounts
        .iter()
        .map(|m| {
            let b = MountLayout::point_matrix(&(m.position - cg));
            let d = b * u;
            let r = -(m.static_stiffness() * d);
            MountStatic {
                name: m.name.clone(),
                deflection_m: to3(&d),
                deflection_local_m: to3(&(m.axes.transpose() * d)),
                reaction_n: to3(&r),
                reaction_local_n: to3(&(m.axes.transpose() * r)),
                deflection_magnitude_m: d.norm(),
                reaction_magnitude_n: r.norm(),
            }
        })
        .collect();
    StaticCase {
        load,
        applied: [f[0], f[1], f[2], f[3], f[4], f[5]],
        cg_displacement_m: [u[0], u[1], u[2]],
        rotation_rad: [u[3], u[4], u[5]],
        mounts,
    }
}

/// The gravity load at the CG, `[−m g · vertical; 0]` (N, N·m).
pub fn gravity_load(problem: &Problem) -> Vector6<f64> {
    let g =
        -problem.axes.vertical.into_inner() * problem.powertrain.mass * problem.criteria.gravity;
    Vector6::new(g.x, g.y, g.z, 0.0, 0.0, 0.0)
}

/// Gravity and (if given) torque-reaction statics of a problem.
pub fn statics(problem: &Problem, k: &Matrix6<f64>) -> Statics {
    let cg = &problem.powertrain.cg;
    let gravity = solve_case(&problem.layout, cg, k, "gravity", gravity_load(problem));
    let torque_reaction = problem.engine.reaction_torque.map(|t| {
        let m = problem.axes.crank.into_inner() * t;
        solve_case(
            &problem.layout,
            cg,
            k,
            "torque_reaction",
            Vector6::new(0.0, 0.0, 0.0, m.x, m.y, m.z),
        )
    });
    Statics {
        gravity,
        torque_reaction,
    }
}
