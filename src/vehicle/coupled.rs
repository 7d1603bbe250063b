//! The coupled powertrain + mounts + frame + suspension system, stage by stage (thesis
//! chapter 6), its modes, and the selection of the six powertrain modes.
//!
//! **DOFs** `[powertrain x, y, z, rx, ry, rz (at the CG) | frame free DOFs | unsprung]`.
//! `M = blockdiag(M_p, M_frame)` (mounts are massless springs, so there is no coupling
//! mass); `K = K_frame + Σ_i [B_iᵀ; −T_iᵀ] k_i [B_i, −T_i]` with `B_i = [I | −[p_i − cg]×]`
//! (engine side of mount i, `pms-model.md`), `T_i = [I | −[p_i − x_n]×]` (rigid bracket
//! from the attachment node n) and `k_i = R_i diag(ku, kv, kw) R_iᵀ`.
//!
//! **Stages**: (1) frame side of every mount grounded (`T_i = 0`): the 6-DOF problem of
//! `mountopt analyze`; (2) + the frame, its corner nodes held in x, y, z; (3) + suspension
//! springs from the corner nodes to ground along the corner direction, corner nodes held
//! in their `restrained` directions; (4) the springs go to the unsprung masses (moving
//! along the corner direction only), tyres from them to ground.
//!
//! **Solve**: [`super::eigen`] in the inverted formulation `M φ = μ (K − σM) φ` (accurate
//! low modes whatever the stiffness contrast: the rigid variant's stage 2 reproduces
//! stage 1 to ≈1e-8). [`solve_stage_below`] (what `mountopt vehicle` and the optimizer
//! use) computes the modes up to [`VehicleModel::modal_limit_hz`] by shift-invert
//! Lanczos with a Sturm check ([`super::lanczos`]), [`solve_stage`] all modes densely;
//! those up to the listing limit are reported.
//!
//! **Powertrain modes**: the share of mode j's kinetic energy in the powertrain DOFs is
//! `e_j = 100 · φ_pjᵀ M_p φ_pj / φ_jᵀ M φ_j` (%); the six modes with the largest `e_j`
//! are the powertrain modes, listed ascending in frequency. Margin: `e_(6) − e_(7)` in
//! the descending order of shares. Dominant DOF: `argmax_k φ_k (M_p φ_p)_k`. MAC against
//! stage-1 mode ψ (mass-weighted with `M_p`): `(φ_pᵀ M_p ψ)² / ((φ_pᵀ M_p φ_p)(ψᵀ M_p ψ))`.

use super::eigen::{lambda_to_hz, EigenOptions, GeneralizedEigen, Modes};
use super::frame::{
    add_point_spring, Dof, FrameModel, FrameSpec, GroundSpring, PointLink, Support, WheelStation,
};
use super::lanczos::{self, modes_below as lanczos_modes_below};
use super::spec::{VehicleError, VehicleModel};
use crate::error::FieldError;
use crate::frames::COORDINATE_NAMES;
use crate::model::{MountLayout, Problem};
use crate::problem::raw_vehicle::FrameVariant;
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3};
use serde::Serialize;
use std::cell::RefCell;

/// Frequency (Hz) below which a mode counts as a free rigid-body motion.
pub const RIGID_BODY_HZ: f64 = 0.01;

/// Name of a frame variant in reports.
pub fn variant_name(v: FrameVariant) -> &'static str {
    match v {
        FrameVariant::Flexible => "flexible",
        FrameVariant::Rigid => "rigid",
    }
}

/// One mount's coupling: engine-side and frame-side point links and its global k (N/m).
#[derive(Debug, Clone, PartialEq)]
pub struct MountLink {
    /// Engine side, `B(p − cg)` on DOFs 0..6.
    pub engine: PointLink,
    /// Frame side (rigid bracket), or ground in stage 1.
    pub frame: PointLink,
    /// Global 3×3 stiffness, N/m.
    pub stiffness: Matrix3<f64>,
}

/// An assembled stage.
#[derive(Debug, Clone)]
pub struct StageSystem {
    /// Stage 1–4.
    pub stage: u8,
    /// Frame variant.
    pub variant: FrameVariant,
    /// Stiffness (SI).
    pub k: DMatrix<f64>,
    /// Mass (SI).
    pub m: DMatrix<f64>,
    /// Mount stiffness part of `k` alone (for the hysteretic loss factor).
    pub k_mounts: DMatrix<f64>,
    /// Viscous suspension dampers (N·s/m), stage 4 only (else zero).
    pub c_dampers: DMatrix<f64>,
    /// The frame model (stages 2–4).
    pub frame: Option<FrameModel>,
    /// Mount couplings, in layout order.
    pub mounts: Vec<MountLink>,
    /// Powertrain mass matrix.
    pub m_powertrain: Matrix6<f64>,
}

/// The frame of stage `stage` (2–4): supports and suspension added to the variant.
pub fn stage_frame(
    vehicle: &VehicleModel,
    stage: u8,
    variant: FrameVariant,
) -> Result<FrameSpec, VehicleError> {
    let mut f = vehicle.frame_variant(variant);
    for c in &vehicle.corners {
        match stage {
            2 => f.supports.push(Support {
                node: c.node.clone(),
                dofs: Dof::TRANSLATIONS.to_vec(),
            }),
            3 | 4 => {
                if !c.restrained.is_empty() {
                    f.supports.push(Support {
                        node: c.node.clone(),
                        dofs: c.restrained.clone(),
                    });
                }
                if stage == 3 {
                    f.ground_springs.push(GroundSpring {
                        node: c.node.clone(),
                        dof: c.direction,
                        stiffness: c.spring_rate,
                    });
                } else {
                    f.wheels.push(WheelStation {
                        name: c.name.clone(),
                        node: c.node.clone(),
                        dof: c.direction,
                        suspension_stiffness: c.spring_rate,
                        unsprung_mass: c.unsprung_mass,
                        tyre_stiffness: c.tyre_rate,
                    });
                }
            }
            _ => {}
        }
    }
    Ok(f)
}

/// Mount couplings for a layout: frame side on `frame` (offset 6), or ground if `None`.
pub fn mount_links(
    problem: &Problem,
    vehicle: &VehicleModel,
    layout: &MountLayout,
    frame: Option<&FrameModel>,
) -> Result<Vec<MountLink>, VehicleError> {
    let cg = problem.powertrain.cg;
    layout
        .mounts
        .iter()
        .zip(&vehicle.attachments)
        .map(|(mt, node)| {
            let frame_side = match frame {
                None => PointLink::ground(),
                Some(f) => f.point_link(node, &(mt.position - f.node_position(node)?), 6)?,
            };
            Ok(MountLink {
                engine: PointLink::rigid_body(0, &(mt.position - cg)),
                frame: frame_side,
                stiffness: mt.vehicle_stiffness(problem.criteria.modal_rates),
            })
        })
        .collect()
}

/// Assembles stage `stage` (1–4) of `variant` for the problem's own layout.
pub fn assemble_stage(
    problem: &Problem,
    vehicle: &VehicleModel,
    stage: u8,
    variant: FrameVariant,
) -> Result<StageSystem, VehicleError> {
    let frame = if stage >= 2 {
        Some(stage_frame(vehicle, stage, variant)?.build()?)
    } else {
        None
    };
    let n = 6 + frame.as_ref().map_or(0, |f| f.n_dofs());
    let mut k = DMatrix::zeros(n, n);
    let mut m = DMatrix::zeros(n, n);
    let mp = problem.mass_matrix();
    m.view_mut((0, 0), (6, 6)).copy_from(&mp);
    if let Some(f) = &frame {
        f.assemble_into(&mut k, &mut m, 6);
    }
    let mounts = mount_links(problem, vehicle, &problem.layout, frame.as_ref())?;
    let mut k_mounts = DMatrix::zeros(n, n);
    for l in &mounts {
        add_point_spring(&mut k_mounts, &l.engine, &l.frame, &l.stiffness);
    }
    k += &k_mounts;
    let mut c_dampers = DMatrix::zeros(n, n);
    if let (4, Some(f)) = (stage, &frame) {
        for c in &vehicle.corners {
            if c.damping == 0.0 {
                continue;
            }
            let a = f.node_dof(&c.node, c.direction)?.map(|g| g + 6);
            let b = f.wheel_dof(&c.name).map(|g| g + 6);
            for (p, sp) in [(a, 1.0), (b, -1.0)] {
                for (q, sq) in [(a, 1.0), (b, -1.0)] {
                    if let (Some(p), Some(q)) = (p, q) {
                        c_dampers[(p, q)] += sp * sq * c.damping;
                    }
                }
            }
        }
    }
    Ok(StageSystem {
        stage,
        variant,
        k,
        m,
        k_mounts,
        c_dampers,
        frame,
        mounts,
        m_powertrain: mp,
    })
}

/// One selected powertrain mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PowertrainMode {
    /// 1-based index of the mode among all modes of the stage (ascending frequency).
    pub mode: usize,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Share of the mode's kinetic energy in the six powertrain DOFs, %.
    pub powertrain_energy_percent: f64,
    /// Dominant powertrain DOF, `"x"` … `"rz"`.
    pub dominant: &'static str,
    /// KED over the powertrain DOFs, % of the mode's total kinetic energy.
    pub ked_percent: [f64; 6],
    /// Best-matching stage-1 mode (1-based).
    pub stage1_mode: usize,
    /// MAC against that stage-1 mode (mass-weighted with M_p), 0..1.
    pub mac: f64,
    /// Share of the mode's strain energy in the mounts, % (100 in stage 1): high for a
    /// mode in which the mounts work (an isolator mode), low for a vehicle mode in which
    /// the powertrain rides along on the frame.
    pub mount_strain_energy_percent: f64,
}

/// The six powertrain modes of a stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    /// Six modes, ascending in frequency.
    pub modes: Vec<PowertrainMode>,
    /// Smallest selected share minus the largest unselected share, percentage points
    /// (`null` when the stage has only six modes).
    pub margin_percent: Option<f64>,
}

/// Powertrain share (%) of each mode (columns of M-normalised `shapes`).
pub fn powertrain_shares(shapes: &DMatrix<f64>, mp: &Matrix6<f64>) -> Vec<f64> {
    (0..shapes.ncols())
        .map(|j| {
            let p = shapes.fixed_view::<6, 1>(0, j).into_owned();
            100.0 * (p.transpose() * mp * p)[0]
        })
        .collect()
}

/// Share (%) of the strain energy of mode `j` (M-normalised, `φᵀ K φ = λ`) in the mounts:
/// `100 Σ_i Δ_iᵀ k_i Δ_i / λ` with `Δ_i` the mount's relative displacement
/// (engine side − frame side).
pub fn mount_strain_energy_percent(sys: &StageSystem, modes: &Modes, j: usize) -> f64 {
    let phi = modes.shapes.column(j);
    let phi = phi.as_slice();
    let e: f64 = sys
        .mounts
        .iter()
        .map(|l| {
            let d = l.engine.displacement(phi) - l.frame.displacement(phi);
            (d.transpose() * l.stiffness * d)[0]
        })
        .sum();
    100.0 * e / modes.eigenvalues[j]
}

/// Selects the six powertrain modes of `sys` from its M-normalised `modes`; `stage1` are
/// the M_p-normalised stage-1 shapes (columns) for the MAC.
pub fn select_powertrain_modes(
    sys: &StageSystem,
    modes: &Modes,
    stage1: &Matrix6<f64>,
) -> Selection {
    let mp = &sys.m_powertrain;
    let shares = powertrain_shares(&modes.shapes, mp);
    let mut order: Vec<usize> = (0..shares.len()).collect();
    order.sort_by(|&a, &b| shares[b].total_cmp(&shares[a]));
    let margin_percent = (order.len() > 6).then(|| shares[order[5]] - shares[order[6]]);
    let mut chosen: Vec<usize> = order.into_iter().take(6).collect();
    chosen.sort_unstable();
    let modes = chosen
        .into_iter()
        .map(|j| powertrain_mode(sys, modes, stage1, shares[j], j))
        .collect();
    Selection {
        modes,
        margin_percent,
    }
}

/// Mode `j` of `modes` described as a powertrain mode: its powertrain share `share` (%),
/// KED over the powertrain DOFs, the best-matching stage-1 mode by MAC, and the mounts'
/// strain-energy share.
pub fn powertrain_mode(
    sys: &StageSystem,
    modes: &Modes,
    stage1: &Matrix6<f64>,
    share: f64,
    j: usize,
) -> PowertrainMode {
    let mp = &sys.m_powertrain;
    let p = modes.shapes.fixed_view::<6, 1>(0, j).into_owned();
    let mpp = mp * p;
    let ked: [f64; 6] = std::array::from_fn(|k| 100.0 * p[k] * mpp[k]);
    let dominant = (0..6)
        .max_by(|&a, &b| ked[a].total_cmp(&ked[b]))
        .unwrap_or(0);
    let pp = (p.transpose() * mpp)[0];
    let (mut best, mut mac) = (0, -1.0);
    for i in 0..6 {
        let psi = stage1.column(i);
        let num = (mpp.transpose() * psi)[0];
        let den = pp * (psi.transpose() * mp * psi)[0];
        let v = if den > 0.0 { num * num / den } else { 0.0 };
        if v > mac {
            (best, mac) = (i, v);
        }
    }
    PowertrainMode {
        mode: j + 1,
        frequency_hz: lambda_to_hz(modes.eigenvalues[j]),
        powertrain_energy_percent: share,
        dominant: COORDINATE_NAMES[dominant],
        ked_percent: ked,
        stage1_mode: best + 1,
        mac,
        mount_strain_energy_percent: mount_strain_energy_percent(sys, modes, j),
    }
}

/// Kinetic-energy partition of mode `j` (%): powertrain, frame nodes, unsprung masses.
pub fn energy_partition(sys: &StageSystem, modes: &Modes, j: usize) -> [f64; 3] {
    let phi = modes.shapes.column(j);
    let mphi = &sys.m * phi;
    let total = phi.dot(&mphi);
    let mut parts = [0.0; 3];
    for i in 0..phi.len() {
        let e = phi[i] * mphi[i];
        let part = if i < 6 {
            0
        } else {
            match sys.frame.as_ref().and_then(|f| f.dof_label(i - 6)) {
                Some((_, None)) => 2,
                _ => 1,
            }
        };
        parts[part] += e;
    }
    parts.map(|e| 100.0 * e / total)
}

/// Describes the motion of a (rigid-body) mode by its largest kinetic-energy entries.
fn describe_motion(sys: &StageSystem, modes: &Modes, j: usize) -> String {
    let phi = modes.shapes.column(j);
    let mphi = &sys.m * phi;
    let total = phi.dot(&mphi);
    let mut groups: Vec<(String, f64)> = Vec::new();
    for i in 0..phi.len() {
        let label = if i < 6 {
            format!("powertrain {}", COORDINATE_NAMES[i])
        } else {
            match sys.frame.as_ref().and_then(|f| f.dof_label(i - 6)) {
                Some((_, Some(d))) => format!("frame {d:?}").to_lowercase(),
                Some((w, None)) => format!("unsprung mass {w}"),
                None => "?".into(),
            }
        };
        let e = phi[i] * mphi[i] / total;
        match groups.iter_mut().find(|g| g.0 == label) {
            Some(g) => g.1 += e,
            None => groups.push((label, e)),
        }
    }
    groups.sort_by(|a, b| b.1.total_cmp(&a.1));
    groups
        .iter()
        .take(2)
        .map(|(l, e)| format!("{:.0} % of its kinetic energy in {l}", 100.0 * e))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The result of one stage.
#[derive(Debug, Clone)]
pub struct StageResult {
    /// The assembled system.
    pub system: StageSystem,
    /// All modes (M-normalised), ascending.
    pub modes: Modes,
    /// The six powertrain modes.
    pub selection: Selection,
}

thread_local! {
    /// The dense eigen workspace of the last [`solve_stage`] on this thread (its size):
    /// repeated solves of one model reuse its factor, reduced matrix and faer scratch
    /// instead of allocating and page-faulting ~6 n² f64 afresh (≈ 16 MB, several ms, at
    /// n = 584). Kept until the thread ends or a solve of another size replaces it.
    static STAGE_EIGEN: RefCell<Option<GeneralizedEigen>> = const { RefCell::new(None) };
}

/// `K φ = λ M φ` with the default options, in this thread's cached workspace.
fn solve_dense(k: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<Modes, super::eigen::EigenError> {
    let n = k.nrows();
    STAGE_EIGEN.with(|cell| {
        let mut slot = cell.borrow_mut();
        if slot.as_ref().is_none_or(|ws| ws.size() != n) {
            *slot = Some(GeneralizedEigen::new(n));
        }
        match slot.as_mut() {
            Some(ws) => ws.solve(k, m, &EigenOptions::default()),
            None => GeneralizedEigen::new(n).solve(k, m, &EigenOptions::default()),
        }
    })
}

/// Solves an assembled stage for **all** its modes (dense); errors on a mode below
/// [`RIGID_BODY_HZ`].
///
/// Sequential (faer `Par::Seq`), so it may run inside rayon loops; the dense workspace
/// is cached per thread (see `STAGE_EIGEN`). [`solve_stage_below`] is the fast form
/// for the modes up to a frequency limit.
pub fn solve_stage(sys: StageSystem, stage1: &Matrix6<f64>) -> Result<StageResult, VehicleError> {
    let modes = solve_dense(&sys.k, &sys.m)?;
    finish_stage(sys, modes, stage1)
}

/// Stages with at most this many DOFs are always solved densely (stage 1: 6).
const DENSE_UP_TO_DOF: usize = 64;

/// Solves an assembled stage for every mode below `limit_hz` (Hz) and the six
/// powertrain modes, by shift-invert Lanczos ([`super::lanczos`]) on the sparse `K`,
/// `M`; errors on a mode below [`RIGID_BODY_HZ`].
///
/// The powertrain modes are chosen from the computed modes only when that is provably
/// the same choice as from all modes: the shares of all modes sum to 600 % (`M` has no
/// powertrain–frame coupling, so `Σ_j φ_pjᵀ M_p φ_pj = tr(M_p (M⁻¹)_pp) = 6`), so every
/// mode not computed has at most `600 − Σ computed` %; if that is below the 7th
/// largest computed share, the six and their margin are exact. Otherwise the limit is
/// raised fourfold (up to three times), and if Lanczos cannot certify the set (a
/// repeated eigenvalue, an indefinite `K`) the stage falls back to
/// [`solve_stage`]. [`Modes::complete_below`] tells which modes the result holds.
pub fn solve_stage_below(
    sys: StageSystem,
    stage1: &Matrix6<f64>,
    limit_hz: f64,
) -> Result<StageResult, VehicleError> {
    if sys.k.nrows() <= DENSE_UP_TO_DOF {
        return solve_stage(sys, stage1);
    }
    let mut limit = limit_hz;
    for _ in 0..4 {
        let Some(modes) = lanczos_modes_below(&sys.k, &sys.m, limit, lanczos::DEFAULT_TOLERANCE)?
        else {
            break;
        };
        if selection_is_decided(&modes, &sys.m_powertrain) {
            return finish_stage(sys, modes, stage1);
        }
        limit *= 4.0;
    }
    solve_stage(sys, stage1)
}

/// True if the six largest powertrain shares among `modes` are the six largest of the
/// full spectrum and the 7th largest is among `modes` too (see [`solve_stage_below`]).
fn selection_is_decided(modes: &Modes, mp: &Matrix6<f64>) -> bool {
    if modes.complete_below == f64::INFINITY {
        return true;
    }
    let mut shares = powertrain_shares(&modes.shapes, mp);
    if shares.len() < 7 {
        return false;
    }
    let rest = 600.0 - shares.iter().sum::<f64>();
    shares.sort_by(|a, b| b.total_cmp(a));
    shares[6] > rest + 1e-9
}

/// The rigid-body check and the powertrain selection of a solved stage.
fn finish_stage(
    sys: StageSystem,
    modes: Modes,
    stage1: &Matrix6<f64>,
) -> Result<StageResult, VehicleError> {
    if let Some(&l0) = modes.eigenvalues.first() {
        let f0 = lambda_to_hz(l0);
        if f0 < RIGID_BODY_HZ {
            return Err(VehicleError::FreeRigidBodyMode {
                stage: sys.stage,
                frame: variant_name(sys.variant),
                frequency_hz: f0,
                motion: describe_motion(&sys, &modes, 0),
            });
        }
    }
    let selection = select_powertrain_modes(&sys, &modes, stage1);
    Ok(StageResult {
        system: sys,
        modes,
        selection,
    })
}

/// Stage-1 shapes (M_p-normalised 6×6) of the problem's layout, from the same assembly
/// and solver as the other stages.
pub fn stage1_shapes(
    problem: &Problem,
    vehicle: &VehicleModel,
) -> Result<Matrix6<f64>, VehicleError> {
    let sys = assemble_stage(problem, vehicle, 1, FrameVariant::Flexible)?;
    let mut modes = GeneralizedEigen::new(6).solve(&sys.k, &sys.m, &EigenOptions::default())?;
    if modes.shapes.ncols() < 6 {
        // The inverted formulation drops directions whose mass is at roundoff level
        // next to the others (a mass many orders below the inertia): the 6×6 mass
        // matrix is positive definite, so its Cholesky form keeps all six.
        let opts = EigenOptions {
            formulation: super::eigen::Formulation::MassCholesky,
            ..EigenOptions::default()
        };
        modes = GeneralizedEigen::new(6).solve(&sys.k, &sys.m, &opts)?;
    }
    if modes.shapes.ncols() < 6 {
        return Err(FieldError::new(
            "powertrain",
            format!(
                "only {} of the 6 rigid-body modes of the powertrain on its mounts can be resolved: \
                 the mass and the moments of inertia differ by too many orders of magnitude",
                modes.shapes.ncols()
            ),
        )
        .into());
    }
    Ok(Matrix6::from_fn(|i, j| modes.shapes[(i, j)]))
}

/// Assembles and solves one stage: the modes up to [`VehicleModel::modal_limit_hz`]
/// and the six powertrain modes ([`solve_stage_below`]).
pub fn run_stage(
    problem: &Problem,
    vehicle: &VehicleModel,
    stage: u8,
    variant: FrameVariant,
) -> Result<StageResult, VehicleError> {
    let s1 = stage1_shapes(problem, vehicle)?;
    solve_stage_below(
        assemble_stage(problem, vehicle, stage, variant)?,
        &s1,
        vehicle.modal_limit_hz(),
    )
}

/// The static response `K u = F` of a unit-free force vector helper: the powertrain
/// generalized force of a force `f` (N) at point `p` (m): `B(p − cg)ᵀ f`.
pub fn powertrain_load(cg: &Vector3<f64>, p: &Vector3<f64>, f: &Vector3<f64>) -> [f64; 6] {
    let r = p - cg;
    let m = r.cross(f);
    [f.x, f.y, f.z, m.x, m.y, m.z]
}
