//! The 6-DOF equilibrium of the powertrain on its nonlinear mounts under each load case.
//!
//! With `q = [u; θ]` at the CG and the small-rotation kinematics of `statics` (mount `i`
//! at `r_i = p_i − cg` deflects by `Δ_i = B_i q`, `B_i = [I₃ | −[r_i]×]`, locally
//! `d_i = R_iᵀ Δ_i`), each local spring carries `f_ia = k_ia g_ia(d_ia)` (`mount_curve`)
//! and the equilibrium under the case's load `F` is the root of the residual
//!
//! `R(q) = F − Σ_i B_iᵀ R_i f_i(R_iᵀ B_i q)`,
//!
//! the stationary point of the convex potential `Π(q) = Σ_ia k_ia e_ia(d_ia) − Fᵀq`.
//! Newton's method on the tangent stiffness `K_t(q) = Σ_i B_iᵀ R_i diag(k g′) R_iᵀ B_i`
//! (positive definite: every curve is increasing and the layout restrains the powertrain)
//! takes `Δq = K_t⁻¹ R`, with a backtracking line search `q + αΔq`, `α = 1, ½, ¼, …`,
//! accepting the first `α` that lowers `Π` by Armijo's rule (`c = 10⁻⁴`) or lowers `|R|`
//! (in the last digits, where `Π` no longer resolves the step). It stops when
//! `|R|_L ≤ 10⁻⁹ |F|_L`, `|[f; m]|_L = √(|f|² + |m/L|²)` with `L` the rms distance of the
//! mounts from the CG, and fails after [`MAX_ITERATIONS`] or a step no `α` accepts. An
//! equilibrium past the end of a table (the curve runs out) is an error.
//!
//! With linear curves the first step solves `K q = F`: the results of `statics`.
//! Results per case and mount: local deflection, reaction on the powertrain (`−f`),
//! tangent rates `k g′`, snubber engagement, the margins to the end of travel and to the
//! load limit; the CG's displacement and rotation; the limits' verdicts.
//!
//! Units: SI (m, rad, N, N·m, N/m). [`equilibrium`] allocates nothing.

use crate::error::LoadCaseError;
use crate::geometry::skew;
use crate::load_case::{LoadCase, LoadCases};
use crate::model::{MountLayout, Problem};
use crate::mount_curve::{MountCurves, Shape, NEGATIVE, POSITIVE};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use serde::Serialize;

/// Newton iterations before a case is declared not converged.
pub const MAX_ITERATIONS: u32 = 100;
/// The residual tolerance relative to the applied load.
pub const TOLERANCE: f64 = 1e-9;
/// Halvings of the line search.
const MAX_HALVINGS: u32 = 40;
/// The local axes' names.
const AXES: [&str; 3] = ["u", "v", "w"];

/// A converged equilibrium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// `q = [u; θ]`, m and rad.
    pub q: Vector6<f64>,
    /// Newton iterations used.
    pub iterations: u32,
    /// `|R|_L / |F|_L` at `q`.
    pub residual: f64,
}

/// The potential, residual and tangent stiffness at one `q`.
struct State {
    energy: f64,
    residual: Vector6<f64>,
    tangent: Matrix6<f64>,
}

/// The local shapes of mount `i` (with its `curves`) at `q` about `cg`, and its local
/// deflections (m). Allocation-free.
#[inline]
pub fn mount_state(
    layout: &MountLayout,
    curves: &MountCurves,
    i: usize,
    cg: &Vector3<f64>,
    q: &Vector6<f64>,
) -> ([Shape; 3], Vector3<f64>) {
    let m = &layout.mounts[i];
    let r = m.position - cg;
    let u = Vector3::new(q[0], q[1], q[2]);
    let th = Vector3::new(q[3], q[4], q[5]);
    let d = m.axes.transpose() * (u + th.cross(&r));
    ([0, 1, 2].map(|a| curves.axes[a].shape(d[a])), d)
}

fn state(
    layout: &MountLayout,
    curves: &[MountCurves],
    cg: &Vector3<f64>,
    load: &Vector6<f64>,
    q: &Vector6<f64>,
) -> State {
    let mut energy = -load.dot(q);
    let mut residual = *load;
    let (mut ktt, mut ktr, mut krr) = (Matrix3::zeros(), Matrix3::zeros(), Matrix3::zeros());
    for (i, c) in curves.iter().enumerate() {
        let m = &layout.mounts[i];
        let (shapes, _) = mount_state(layout, c, i, cg, q);
        let k = m.rate.static_rates();
        let mut local = Vector3::zeros();
        let mut slopes = Vector3::zeros();
        for a in 0..3 {
            energy += k[a] * shapes[a].energy;
            local[a] = k[a] * shapes[a].g;
            slopes[a] = k[a] * shapes[a].slope;
        }
        let r = m.position - cg;
        let f = m.axes * local;
        let mom = r.cross(&f);
        for j in 0..3 {
            residual[j] -= f[j];
            residual[j + 3] -= mom[j];
        }
        let kg = crate::mount_rate::to_vehicle_axes(&m.axes, &slopes);
        let s = skew(&r);
        let ks = kg * s;
        ktt += kg;
        ktr -= ks;
        krr -= s * ks;
    }
    let mut tangent = Matrix6::zeros();
    tangent.fixed_view_mut::<3, 3>(0, 0).copy_from(&ktt);
    tangent.fixed_view_mut::<3, 3>(0, 3).copy_from(&ktr);
    tangent
        .fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&ktr.transpose());
    tangent.fixed_view_mut::<3, 3>(3, 3).copy_from(&krr);
    State {
        energy,
        residual,
        tangent,
    }
}

/// The tangent stiffness `K_t(q)` about `cg` (see the module docs), N/m, N/rad, N·m/rad.
pub fn tangent_stiffness(
    layout: &MountLayout,
    curves: &[MountCurves],
    cg: &Vector3<f64>,
    q: &Vector6<f64>,
) -> Matrix6<f64> {
    state(layout, curves, cg, &Vector6::zeros(), q).tangent
}

/// The modes about one case's equilibrium with the tangent rates there (`modes_at`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModesAt {
    /// The case.
    pub case: String,
    /// The modes with the tangent rates, Hz, ascending.
    pub frequencies_hz: [f64; 6],
    /// The modes with the static rates, Hz, ascending.
    pub static_frequencies_hz: [f64; 6],
    /// `100 (f_tangent / f_static − 1)` per mode (by rank), %.
    pub change_percent: [f64; 6],
}

impl ModesAt {
    /// The modes of `problem` about `q` (the equilibrium of case `case`) with the tangent
    /// rates of `curves`, and with the static rates.
    pub fn new(
        problem: &Problem,
        curves: &[MountCurves],
        case: &str,
        q: &Vector6<f64>,
    ) -> Result<Self, crate::error::SolveError> {
        let solver = crate::modal::ModalSolver::new(&problem.mass_matrix())?;
        let cg = &problem.powertrain.cg;
        let kt = tangent_stiffness(&problem.layout, curves, cg, q);
        let f: [f64; 6] = solver.solve(&kt).frequencies_hz.into();
        let f0: [f64; 6] = solver
            .solve(&problem.stiffness_matrix())
            .frequencies_hz
            .into();
        Ok(ModesAt {
            case: case.to_string(),
            frequencies_hz: f,
            static_frequencies_hz: f0,
            change_percent: [0, 1, 2, 3, 4, 5].map(|j| {
                if f0[j] > 0.0 {
                    100.0 * (f[j] / f0[j] - 1.0)
                } else {
                    0.0
                }
            }),
        })
    }
}

/// The rms distance of the mounts from `cg` (at least 1 mm), m: the length that makes
/// moments comparable with forces in the residual norm.
pub fn characteristic_length(layout: &MountLayout, cg: &Vector3<f64>) -> f64 {
    let n = layout.mounts.len().max(1) as f64;
    let s: f64 = layout
        .mounts
        .iter()
        .map(|m| (m.position - cg).norm_squared())
        .sum();
    (s / n).sqrt().max(1e-3)
}

/// `|[f; m]|_L`.
#[inline]
fn scaled_norm(v: &Vector6<f64>, len: f64) -> f64 {
    let f = v.fixed_rows::<3>(0).norm_squared();
    let m = v.fixed_rows::<3>(3).norm_squared() / (len * len);
    (f + m).sqrt()
}

/// The equilibrium of `layout` with `curves` (layout order) about `cg` under `load`,
/// from `start`; `case` names the case in errors. Allocation-free (but for an error).
pub fn equilibrium(
    layout: &MountLayout,
    curves: &[MountCurves],
    cg: &Vector3<f64>,
    load: &Vector6<f64>,
    start: &Vector6<f64>,
    case: &str,
) -> Result<Equilibrium, LoadCaseError> {
    let len = characteristic_length(layout, cg);
    let reference = scaled_norm(load, len);
    if reference == 0.0 {
        return Ok(Equilibrium {
            q: Vector6::zeros(),
            iterations: 0,
            residual: 0.0,
        });
    }
    let mut q = *start;
    let mut s = state(layout, curves, cg, load, &q);
    let mut res = scaled_norm(&s.residual, len) / reference;
    let mut iterations = 0;
    if !res.is_finite() {
        return Err(not_converged(case, iterations, res));
    }
    while res > TOLERANCE {
        if iterations == MAX_ITERATIONS {
            return Err(not_converged(case, iterations, res));
        }
        iterations += 1;
        let Some(step) = s.tangent.cholesky().map(|c| c.solve(&s.residual)) else {
            return Err(LoadCaseError::Mechanism {
                case: case.to_string(),
            });
        };
        let slope = -step.dot(&s.residual);
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_HALVINGS {
            let trial = q + alpha * step;
            let t = state(layout, curves, cg, load, &trial);
            let t_res = scaled_norm(&t.residual, len) / reference;
            if t.energy <= s.energy + 1e-4 * alpha * slope || t_res < res {
                accepted = Some((trial, t, t_res));
                break;
            }
            alpha *= 0.5;
        }
        let Some((trial, t, t_res)) = accepted.filter(|a| a.2.is_finite()) else {
            return Err(not_converged(case, iterations, res));
        };
        (q, s, res) = (trial, t, t_res);
    }
    Ok(Equilibrium {
        q,
        iterations,
        residual: res,
    })
}

fn not_converged(case: &str, iterations: u32, residual: f64) -> LoadCaseError {
    LoadCaseError::NotConverged {
        case: case.to_string(),
        iterations,
        residual,
    }
}

/// One mount in one load case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountLoad {
    /// Mount name.
    pub name: String,
    /// The curves along u, v, w (`linear`, `progressive`, `table`).
    pub curves: [&'static str; 3],
    /// Deflection along local u, v, w, m.
    pub deflection_local_m: [f64; 3],
    /// Reaction of the mount on the powertrain along u, v, w (`−f`), N.
    pub reaction_local_n: [f64; 3],
    /// Reaction on the powertrain, vehicle axes, N.
    pub reaction_n: [f64; 3],
    /// Tangent rates `k g′` along u, v, w at this position, N/m.
    pub tangent_rate_n_per_m: [f64; 3],
    /// How far past the free travel (snubber engaged) along u, v, w, m (0: not engaged).
    pub snubber_engagement_m: [f64; 3],
    /// The end of travel minus the deflection on its side along u, v, w, m (negative:
    /// past it; `None` without an end: no table, no travel limit).
    pub travel_margin_m: [Option<f64>; 3],
    /// The load limit minus the force along u, v, w, N (`None` without a limit).
    pub force_margin_n: [Option<f64>; 3],
}

/// One load case's equilibrium.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// The applied load at the CG `[Fx, Fy, Fz, Mx, My, Mz]`, N and N·m.
    pub applied: [f64; 6],
    /// CG translation, m.
    pub cg_displacement_m: [f64; 3],
    /// Rotation about the CG, rad.
    pub rotation_rad: [f64; 3],
    /// Newton iterations.
    pub iterations: u32,
    /// Final residual relative to the applied load.
    pub residual: f64,
    /// The case the solve started from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_from: Option<String>,
    /// Per mount, in file order.
    pub mounts: Vec<MountLoad>,
    /// Mounts with a snubber engaged.
    pub snubbers_engaged: usize,
    /// The largest local deflection of any mount direction, m (in magnitude).
    pub largest_deflection_m: f64,
    /// Where: `"<mount> <axis>"` (`"-"` when nothing deflects).
    pub largest_deflection_at: String,
    /// No travel or load limit exceeded.
    pub pass: bool,
    /// The limits exceeded, with the amounts (empty when the case passes).
    pub reasons: Vec<String>,
}

/// Every load case of a problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadCaseResults {
    /// In the problem's case order.
    pub cases: Vec<CaseResult>,
    /// Every case passes.
    pub pass: bool,
    /// The modes about a case's equilibrium with the tangent rates (`modes_at`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes_at: Option<ModesAt>,
}

/// Mount `i`'s results at `q`, and the limits it exceeds (pushed to `reasons`).
fn mount_load(
    problem: &Problem,
    curves: &MountCurves,
    i: usize,
    q: &Vector6<f64>,
    reasons: &mut Vec<String>,
) -> MountLoad {
    let layout = &problem.layout;
    let m = &layout.mounts[i];
    let (shapes, d) = mount_state(layout, curves, i, &problem.powertrain.cg, q);
    let k = m.rate.static_rates();
    let force: [f64; 3] = [0, 1, 2].map(|a| k[a] * shapes[a].g);
    let reaction = m.axes * -Vector3::from(force);
    let mut travel = [None; 3];
    let mut load = [None; 3];
    for a in 0..3 {
        let side = if d[a] < 0.0 { NEGATIVE } else { POSITIVE };
        travel[a] = curves.end_of_travel_m(a, side).map(|e| e - d[a].abs());
        load[a] = curves.max_force_n[a].map(|l| l - force[a].abs());
        if let Some(l) = curves.max_deflection_m[a].filter(|l| d[a].abs() > *l) {
            reasons.push(format!(
                "mount {:?} deflects {:.2} mm along {}, beyond its limit of {:.2} mm",
                m.name,
                d[a].abs() * 1e3,
                AXES[a],
                l * 1e3
            ));
        }
        if let Some(l) = curves.max_force_n[a].filter(|l| force[a].abs() > *l) {
            reasons.push(format!(
                "mount {:?} carries {:.0} N along {}, beyond its limit of {:.0} N",
                m.name,
                force[a].abs(),
                AXES[a],
                l
            ));
        }
    }
    MountLoad {
        name: m.name.clone(),
        curves: [0, 1, 2].map(|a| curves.axes[a].name()),
        deflection_local_m: d.into(),
        reaction_local_n: force.map(|f| -f),
        reaction_n: reaction.into(),
        tangent_rate_n_per_m: [0, 1, 2].map(|a| k[a] * shapes[a].slope),
        snubber_engagement_m: shapes.map(|s| s.snubber_m),
        travel_margin_m: travel,
        force_margin_n: load,
    }
}

/// The first mount direction past the end of its table at `q`, as an error.
fn runs_out(
    problem: &Problem,
    curves: &[MountCurves],
    q: &Vector6<f64>,
    case: &str,
) -> Result<(), LoadCaseError> {
    let cg = &problem.powertrain.cg;
    for (i, c) in curves.iter().enumerate() {
        let (shapes, d) = mount_state(&problem.layout, c, i, cg, q);
        if let Some(a) = (0..3).find(|&a| shapes[a].beyond_end_m > 0.0) {
            let side = if d[a] < 0.0 { NEGATIVE } else { POSITIVE };
            let end = c.axes[a].end_m(side).unwrap_or(0.0);
            return Err(LoadCaseError::CurveRunsOut {
                case: case.to_string(),
                mount: problem.layout.mounts[i].name.clone(),
                axis: AXES[a],
                deflection_mm: d[a] * 1e3,
                end_mm: end.copysign(d[a]) * 1e3,
            });
        }
    }
    Ok(())
}

/// The largest local deflection of `mounts`, m, and where (`"<mount> <axis>"`).
fn largest_deflection(mounts: &[MountLoad]) -> (f64, String) {
    let mut best = (0.0, String::from("-"));
    for m in mounts {
        for (a, axis) in AXES.iter().enumerate() {
            let d = m.deflection_local_m[a].abs();
            if d > best.0 {
                best = (d, format!("{} {axis}", m.name));
            }
        }
    }
    best
}

/// Solve case `j` of `cases` from `start` and report it.
pub fn solve_case(
    problem: &Problem,
    cases: &LoadCases,
    j: usize,
    start: &Vector6<f64>,
) -> Result<(CaseResult, Vector6<f64>), LoadCaseError> {
    let case: &LoadCase = &cases.cases[j];
    let cg = &problem.powertrain.cg;
    let e = equilibrium(
        &problem.layout,
        &cases.mounts,
        cg,
        &case.load,
        start,
        &case.name,
    )?;
    runs_out(problem, &cases.mounts, &e.q, &case.name)?;
    let mut reasons = Vec::new();
    let mounts: Vec<MountLoad> = cases
        .mounts
        .iter()
        .enumerate()
        .map(|(i, c)| mount_load(problem, c, i, &e.q, &mut reasons))
        .collect();
    let l = case.load;
    let (largest_deflection_m, largest_deflection_at) = largest_deflection(&mounts);
    let result = CaseResult {
        name: case.name.clone(),
        applied: [l[0], l[1], l[2], l[3], l[4], l[5]],
        cg_displacement_m: [e.q[0], e.q[1], e.q[2]],
        rotation_rad: [e.q[3], e.q[4], e.q[5]],
        iterations: e.iterations,
        residual: e.residual,
        start_from: case.start_from.map(|s| cases.cases[s].name.clone()),
        snubbers_engaged: mounts
            .iter()
            .filter(|m| m.snubber_engagement_m.iter().any(|s| *s > 0.0))
            .count(),
        largest_deflection_m,
        largest_deflection_at,
        mounts,
        pass: reasons.is_empty(),
        reasons,
    };
    Ok((result, e.q))
}

/// Every case of `cases`: first those that start from rest, then those that start from
/// another case's equilibrium; reported in the problem's order.
pub fn solve_all(
    problem: &Problem,
    cases: &LoadCases,
) -> Result<LoadCaseResults, crate::error::SolveError> {
    let n = cases.cases.len();
    let mut out: Vec<Option<(CaseResult, Vector6<f64>)>> = vec![None; n];
    for pass in [false, true] {
        for j in (0..n).filter(|&j| cases.cases[j].start_from.is_some() == pass) {
            let start = match cases.cases[j].start_from {
                Some(s) => out[s].as_ref().map_or(Vector6::zeros(), |r| r.1),
                None => Vector6::zeros(),
            };
            out[j] = Some(solve_case(problem, cases, j, &start)?);
        }
    }
    let modes_at = match cases.modes_at {
        Some(j) => {
            let q = out[j].as_ref().map_or(Vector6::zeros(), |r| r.1);
            Some(ModesAt::new(
                problem,
                &cases.mounts,
                &cases.cases[j].name,
                &q,
            )?)
        }
        None => None,
    };
    let cases: Vec<CaseResult> = out.into_iter().flatten().map(|r| r.0).collect();
    Ok(LoadCaseResults {
        pass: cases.iter().all(|c| c.pass),
        cases,
        modes_at,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load_case::LoadCase;
    use crate::mount_curve::AxisCurve;
    use crate::problem::{from_str, Format, LoadedProblem};
    use crate::statics::{gravity_load, statics};
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::path::Path;

    const THESIS: &str = include_str!("../problems/thesis.toml");

    /// The thesis with a torque, a forward direction and `extra` after its mounts.
    fn thesis(head: &str, extra: &str) -> LoadedProblem {
        let text = THESIS
            .replacen(
                "idle_rpm = 1000",
                "idle_rpm = 1000\nmax_torque = 200\ngear_ratio = 14.4",
                1,
            )
            .replacen("crank = \"+x\"", "crank = \"+x\"\nforward = \"+z\"", 1)
            .replacen(
                "name = \"thesis\"",
                &format!("name = \"thesis\"\n{head}"),
                1,
            );
        let text = format!("{text}\n{extra}");
        from_str(&text, Format::Toml, Path::new("thesis.toml")).unwrap()
    }

    fn case(name: &str, load: Vector6<f64>) -> LoadCase {
        LoadCase {
            name: name.into(),
            description: None,
            acceleration_g: Vector3::zeros(),
            gravity: false,
            torque_n_m: 0.0,
            point_loads: vec![],
            start_from: None,
            load,
        }
    }

    fn progressive(t: f64, rho: f64) -> AxisCurve {
        AxisCurve::Progressive {
            free_travel_m: [t, t],
            snubber_ratio: [rho, rho],
        }
    }

    #[test]
    fn linear_curves_reproduce_the_linear_statics() {
        let p = thesis("", "");
        let st = statics(&p, &p.stiffness_matrix());
        let tq = p.engine.reaction_torque.unwrap() * p.axes.crank.into_inner();
        let cases = LoadCases {
            cases: vec![
                case("gravity", gravity_load(&p)),
                case("torque", Vector6::new(0.0, 0.0, 0.0, tq.x, tq.y, tq.z)),
            ],
            mounts: vec![MountCurves::default(); 4],
            modes_at: None,
        };
        let r = solve_all(&p, &cases).unwrap();
        for (c, s) in r
            .cases
            .iter()
            .zip([&st.gravity, st.torque_reaction.as_ref().unwrap()])
        {
            let scale = s
                .cg_displacement_m
                .iter()
                .map(|x| x.abs())
                .fold(0.0, f64::max);
            let scale_r = s.rotation_rad.iter().map(|x| x.abs()).fold(0.0, f64::max);
            for i in 0..3 {
                assert_relative_eq!(
                    c.cg_displacement_m[i],
                    s.cg_displacement_m[i],
                    epsilon = 1e-12 * scale
                );
                assert_relative_eq!(
                    c.rotation_rad[i],
                    s.rotation_rad[i],
                    epsilon = 1e-12 * scale_r
                );
            }
            for (m, sm) in c.mounts.iter().zip(&s.mounts) {
                let fmax = sm.reaction_magnitude_n;
                for a in 0..3 {
                    assert_relative_eq!(
                        m.deflection_local_m[a],
                        sm.deflection_local_m[a],
                        epsilon = 1e-12 * scale
                    );
                    assert_relative_eq!(
                        m.reaction_local_n[a],
                        sm.reaction_local_n[a],
                        epsilon = 1e-11 * fmax
                    );
                    assert_relative_eq!(m.reaction_n[a], sm.reaction_n[a], epsilon = 1e-11 * fmax);
                }
            }
            assert!(c.iterations <= 2, "{}", c.iterations);
        }
    }

    /// Mount 0 at the CG carries the vertical load alone (the others restrain the
    /// rotations and the horizontal translations only): its bilinear curve's closed form.
    #[test]
    fn a_single_bilinear_mount_against_its_closed_form() {
        let p = thesis("", "");
        let mut p = p.problem;
        let cg = p.powertrain.cg;
        let h = 0.3;
        let spots: [(Vector3<f64>, [f64; 3]); 4] = [
            (Vector3::zeros(), [0.0, 0.0, 2e5]),
            (Vector3::new(0.0, 0.0, h), [1e5, 1e5, 0.0]),
            (Vector3::new(0.0, 0.0, -h), [1e5, 1e5, 0.0]),
            (Vector3::new(h, 0.0, 0.0), [0.0, 1e5, 0.0]),
        ];
        for (m, (r, k)) in p.layout.mounts.iter_mut().zip(spots) {
            m.position = cg + r;
            m.axes = Matrix3::identity();
            m.rate = crate::mount_rate::RateModel::constant(Vector3::from(k));
        }
        let (t, rho, k) = (0.004, 6.0, 2e5);
        let mut curves = vec![MountCurves::default(); 4];
        curves[0].axes[2] = progressive(t, rho);
        for fz in [-300.0, 500.0, -2500.0, 4000.0] {
            let load = Vector6::new(0.0, 0.0, fz, 0.0, 0.0, 0.0);
            let e = equilibrium(&p.layout, &curves, &cg, &load, &Vector6::zeros(), "z").unwrap();
            let x = fz.abs() / k;
            let want = fz.signum() * if x <= t { x } else { t + (x - t) / rho };
            assert_relative_eq!(e.q[2], want, max_relative = 1e-12);
            for i in [0, 1, 3, 4, 5] {
                assert!(e.q[i].abs() < 1e-15, "{i}: {}", e.q[i]);
            }
        }
    }

    fn snubbed() -> (LoadedProblem, LoadCases) {
        let p = thesis("load_cases = \"standard\"", "");
        let mut cases = p.load_cases.clone().unwrap();
        for (i, c) in cases.mounts.iter_mut().enumerate() {
            c.axes =
                [0, 1, 2].map(|a| progressive(0.0005 + 0.00025 * (i + a) as f64, 4.0 + a as f64));
        }
        (p, cases)
    }

    /// For random virtual displacements δq: `F · δq = Σ f · δd` (the weak form).
    #[test]
    fn equilibrium_holds_in_the_weak_form() {
        let (p, cases) = snubbed();
        let r = solve_all(&p, &cases).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        for (c, case) in r.cases.iter().zip(&cases.cases) {
            let scale = case.load.norm();
            for _ in 0..20 {
                let dq = Vector6::from_fn(|i, _| {
                    rng.random_range(-1.0..1.0) * if i < 3 { 1e-3 } else { 1e-2 }
                });
                let external = case.load.dot(&dq);
                let mut internal = 0.0;
                for (m, res) in p.layout.mounts.iter().zip(&c.mounts) {
                    let b = MountLayout::point_matrix(&(m.position - p.powertrain.cg));
                    let dd = m.axes.transpose() * (b * dq);
                    internal -= Vector3::from(res.reaction_local_n).dot(&dd);
                }
                assert!(
                    (external - internal).abs() <= 1e-10 * scale * dq.norm(),
                    "{}: {external} vs {internal}",
                    c.name
                );
            }
        }
    }

    #[test]
    fn newton_converges_with_snubbers_on_two_mounts_at_once() {
        let (p, cases) = snubbed();
        let r = solve_all(&p, &cases).unwrap();
        let bump = r.cases.iter().find(|c| c.name == "bump").unwrap();
        assert!(bump.snubbers_engaged >= 2, "{}", bump.snubbers_engaged);
        assert!(bump.residual <= TOLERANCE);
        for c in &r.cases {
            assert!(
                c.residual <= TOLERANCE && c.iterations < 30,
                "{}: {}",
                c.name,
                c.iterations
            );
        }
        // The start (rest or curb) changes the iterations only.
        let j = cases.cases.iter().position(|c| c.name == "bump").unwrap();
        let (from_rest, _) = solve_case(&p, &cases, j, &Vector6::zeros()).unwrap();
        for i in 0..3 {
            assert_relative_eq!(
                from_rest.cg_displacement_m[i],
                bump.cg_displacement_m[i],
                epsilon = 1e-12
            );
            assert_relative_eq!(
                from_rest.rotation_rad[i],
                bump.rotation_rad[i],
                epsilon = 1e-11
            );
        }
    }

    #[test]
    fn a_table_that_runs_out_names_the_case() {
        let (p, mut cases) = snubbed();
        // ±0.1 mm: the front mount's v needs about 1 mm under gravity.
        cases.mounts[0].axes[1] = AxisCurve::Table(crate::mount_curve::CurveTable::new(
            vec![-1e-4, 0.0, 1e-4],
            vec![-1e-4, 0.0, 1e-4],
        ));
        match solve_all(&p, &cases) {
            Err(crate::error::SolveError::LoadCase(LoadCaseError::CurveRunsOut {
                case,
                mount,
                axis,
                ..
            })) => {
                assert_eq!(
                    (case.as_str(), mount.as_str(), axis),
                    ("curb", "front", "v")
                );
            }
            other => panic!("{other:?}"),
        }
    }
}
