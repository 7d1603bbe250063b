//! Forced harmonic response of the complete vehicle (stage 4: powertrain, mounts, frame,
//! lumped masses, suspension, unsprung masses, tyres) to a general complex load at the
//! powertrain CG (issue 13, item 3): per mount the engine-side and frame-side
//! accelerations, the deflection and the force on the frame, the acceleration at each
//! `[[vehicle.response_point]]`, and the isolation in dB.
//!
//! **Equation.** At `f` (Hz, `ω = 2πf`) the load `F(t) = Re(F̂ e^{iωt})`, `F̂ = [F; M]` at
//! the CG (N, N·m, vehicle axes, `shared/pms-model.md` order), drives `u(t) = Re(û e^{iωt})`
//! (m, rad) on the stage-4 DOFs ([`super::coupled`]):
//!
//! ```text
//! (K₀ + ΔK(f) + iω (C_ζ + C_d) − ω² M) û = E F̂,      ΔK(f) = Σ_i G_i (k*_i(f) − k_i) G_iᵀ
//! ```
//!
//! `K₀` the stage's stiffness with the mount rates `k_i` the vehicle's modes use
//! (`criteria.modal_rates`: the static rates, or the storage rates at `at_frequency`'s
//! frequency); `k*_i(f) = R_i diag(K*(f)) R_iᵀ` the mount's complex rate in vehicle axes
//! ([`crate::mount_rate::RateModel::dynamic_stiffness`]); `G_iᵀ = [B_i | −T_i]` its
//! relative displacement (engine side minus frame side); `C_d` the corner dampers;
//! `C_ζ` a modal damping `2ζω_j` on every kept mode ([`ForcedOptions::modal_damping`]);
//! `E` puts `F̂` on the six powertrain DOFs.
//!
//! **Method: the kept modes with the frequency-dependent part exact in their span, and
//! the static residual of the rest.** With the stage's M-normalised modes `φ_j`
//! (`λ_j = ω_j²`, the `J` of them up to [`ForcedOptions::cutoff_hz`]), `û = Φ q + r`:
//!
//! ```text
//! (D(ω) + U W(ω) Uᵀ) q = p,   D = diag(λ_j − ω² + iω 2ζω_j),  p = Φᵀ E F̂,
//! U = Φᵀ [G_1 … G_n | g_1 … g_d]   (J × r, r = 3 n_mounts + n_dampers),
//! W = blockdiag(k*_1(f) − k_1, …, iω c_1, …)
//! ```
//!
//! the exact Galerkin (Ritz) projection of the full equation on the kept modes, as the
//! loss-factor path of [`super::transmissibility`] treats `iη K_mounts`. `W` has rank
//! `r` (12 for four mounts), so it is solved by the push-through identity rather than
//! as a `J × J` system: with `s = W Uᵀ q` (the channels' forces),
//!
//! ```text
//! (I + W S) s = W Uᵀ D⁻¹ p,   S = Uᵀ D⁻¹ U = Σ_j u_j u_jᵀ / D_j,   q = D⁻¹ (p − U s),
//! ```
//!
//! an `r × r` complex solve per frequency (faer's partial-pivoting LU, held in the
//! workspace) and `O(r² J)` for `S` from the products `u_ja u_jb` stored once. No
//! inverse of `W` is needed (a constant-rate mount has `W_i = 0`). The truncated modes
//! answer quasi-statically (mode acceleration) to the load and to the channel forces,
//! `r = R_flex (E F̂ − G s)`, `R_flex = K₀⁻¹ − Φ Λ⁻¹ Φᵀ`, and that answer feeds back into
//! the channels exactly: with `s = W Gᵀ û` (all of `û`, not the kept part alone) the
//! channel equation becomes
//!
//! ```text
//! (I + W (S + Gᵀ R_flex G)) s = W (Uᵀ D⁻¹ p + Gᵀ R_flex E F̂),
//! ```
//!
//! the same size, the two `R_flex` products constant (built once). This matters: a mount
//! is stiff next to the frame's local flexibility at its bracket (2–3 % on the example's
//! cross members), and the first-order form (`s` from the kept modes only, as
//! [`super::transmissibility`] treats `iη K_mounts`) was 1 % off a direct solve at 3 Hz
//! with a hysteretic law 40 % stiffer than static; this form is 1e-7 off.
//!
//! **Approximations** (all the modal truncation): the truncated modes' inertia (they are
//! massless springs here, error `O(ω²/ω²_{J+1})`, exact at `ω = 0`) and their modal
//! damping (`ζ` damps the kept modes only). Measured against a direct dense complex solve
//! of the full stage-4 system (`tests/vehicle_forced.rs`, 0.4 m mesh, 250 DOF, the
//! example's transmissibility cutoff of 500 Hz, 34 modes; largest relative difference of
//! any reported vector): 1e-7 at 3 Hz, 1e-6 at 9 Hz, 4e-5 at 21–48 Hz, 1.7e-3 at 96 Hz;
//! 3.6e-5 at 96 Hz with the cutoff at 2000 Hz (71 modes).
//!
//! **Outputs** (phasors, vehicle axes): accelerations `−ω² û` (m/s²) of each mount's
//! engine-side and frame-side points and of each response point (rigidly linked to its
//! node, `u_p = u_n + θ_n × d`); the mount's deflection `û_e − û_f` (m) and the force it
//! exerts on the frame, `k*_i(f) (û_e − û_f)` (N; on the powertrain it is the negative);
//! the CG's displacement and rotation (m, rad). Isolation of mount `i`:
//! `20 log₁₀(|a_e| / |a_f|)` dB (vector norms of the complex 3-vectors).
//!
//! **Cost.** [`VehicleForced::new`] solves stage 4 once (Lanczos below the cutoff) and
//! factors `K₀` once; [`VehicleForced::solve_into`] allocates nothing and costs
//! `O(r² J + r³ + w J)` (`w` output rows). References: `shared/pms-model.md`;
//! Craig, *Structural Dynamics* (1981), ch. 13 (mode-acceleration method); Hager,
//! "Updating the inverse of a matrix", SIAM Review 31 (1989) (the push-through form of
//! the Woodbury identity).

use super::coupled::{assemble_stage, solve_stage_below, stage1_shapes, MountLink, StageSystem};
use super::eigen::{lambda_to_hz, EigenError};
use super::frame::PointLink;
use super::spec::{VehicleError, VehicleModel};
use super::transmissibility::DenseSolve;
use crate::model::{Mount, Problem};
use crate::response::Phasor6;
use faer::c64;
use nalgebra::{Complex, DMatrix, DVector, Matrix3};
use std::f64::consts::PI;

/// Settings of [`VehicleForced`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcedOptions {
    /// Modes are kept up to this frequency, Hz; [`VehicleForced::solve_into`] refuses
    /// frequencies above it. Keep it a few times the highest frequency asked for
    /// (the transmissibility uses [`super::spec::CUTOFF_FACTOR`] = 5).
    pub cutoff_hz: f64,
    /// Modal damping ratio ζ on every kept mode (0 for the mounts' and dampers' own
    /// damping alone).
    pub modal_damping: f64,
}

impl ForcedOptions {
    /// The vehicle's own settings: modes up to [`VehicleModel::modal_limit_hz`] (5 × the
    /// transmissibility's top frequency, at least the listing limit) and the
    /// transmissibility's modal damping (`[vehicle.transmissibility] modal_damping`,
    /// default 0.05).
    pub fn for_vehicle(vehicle: &VehicleModel) -> Self {
        ForcedOptions {
            cutoff_hz: vehicle.modal_limit_hz(),
            modal_damping: vehicle.transmissibility.modal_damping,
        }
    }
}

/// The prepared full-vehicle forced response (stage 4 of the file's frame variant).
#[derive(Debug, Clone)]
pub struct VehicleForced {
    mounts: Vec<Mount>,
    /// The mount rates of the modal basis, vehicle axes, N/m.
    basis: Vec<Matrix3<f64>>,
    /// Corner dampers, N·s/m (those that are non-zero).
    dampers: Vec<f64>,
    point_names: Vec<String>,
    cutoff_hz: f64,
    /// Kept modes' `λ_j` (rad²/s²) and viscous term `2ζω_j` (1/s).
    lambda: Vec<f64>,
    visc: Vec<f64>,
    /// The kept modes' output and channel rows and the residuals.
    modal: Prepared,
}

/// The scratch of [`VehicleForced::solve_into`] ([`VehicleForced::workspace`]).
pub struct ForcedWorkspace {
    /// `1 / D_j`.
    d: Vec<Complex<f64>>,
    /// `p_j`, then `q_j`.
    q: Vec<Complex<f64>>,
    /// `S` (r × r, row-major).
    s: Vec<Complex<f64>>,
    /// `k*_i(f) − k_i` per mount.
    dk: Vec<Matrix3<Complex<f64>>>,
    /// The output rows.
    out: Vec<Complex<f64>>,
    lu: DenseSolve,
}

/// The response at one frequency (phasors, vehicle axes), index-aligned with the
/// layout's mounts and [`VehicleForced::point_names`].
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedPoint {
    /// Frequency, Hz.
    pub f_hz: f64,
    /// The powertrain CG's displacement and rotation `[x, y, z, rx, ry, rz]`, m and rad.
    pub cg: [Complex<f64>; 6],
    /// Per mount, the engine-side point's acceleration, m/s².
    pub engine_side: Vec<[Complex<f64>; 3]>,
    /// Per mount, the frame-side point's acceleration (the bracket end), m/s².
    pub frame_side: Vec<[Complex<f64>; 3]>,
    /// Per mount, its deflection, engine side minus frame side, m.
    pub deflection: Vec<[Complex<f64>; 3]>,
    /// Per mount, the force it exerts on the frame, `k*(f) (û_e − û_f)`, N.
    pub force_on_frame: Vec<[Complex<f64>; 3]>,
    /// Per response point, its acceleration, m/s².
    pub points: Vec<[Complex<f64>; 3]>,
}

fn norm3(v: &[Complex<f64>; 3]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

impl ForcedPoint {
    /// Isolation of mount `mount`, dB: `20 log₁₀(|a_engine| / |a_frame|)` (vector norms;
    /// +∞ if the frame side does not move, NaN at ω = 0 where both accelerations vanish).
    pub fn isolation_db(&self, mount: usize) -> f64 {
        20.0 * (norm3(&self.engine_side[mount]) / norm3(&self.frame_side[mount])).log10()
    }
}

/// Output rows of a displacement vector: CG, mounts (engine, frame), points.
struct Rows<'a> {
    links: &'a [MountLink],
    points: &'a [PointLink],
}

impl Rows<'_> {
    fn width(&self) -> usize {
        6 + 6 * self.links.len() + 3 * self.points.len()
    }

    fn fill(&self, v: &[f64], out: &mut [f64]) {
        out[..6].copy_from_slice(&v[..6]);
        for (i, l) in self.links.iter().enumerate() {
            let (e, f) = (l.engine.displacement(v), l.frame.displacement(v));
            out[6 + 6 * i..9 + 6 * i].copy_from_slice(e.as_slice());
            out[9 + 6 * i..12 + 6 * i].copy_from_slice(f.as_slice());
        }
        let o = 6 + 6 * self.links.len();
        for (k, p) in self.points.iter().enumerate() {
            out[o + 3 * k..o + 3 * k + 3].copy_from_slice(p.displacement(v).as_slice());
        }
    }
}

/// The channel vectors `G` (n × r): per mount its three relative-displacement
/// directions `[B_iᵀ e_c; −T_iᵀ e_c]`, per damper `e_node − e_wheel`.
fn channels(sys: &StageSystem, dampers: &[(usize, usize)]) -> DMatrix<f64> {
    let n = sys.k.nrows();
    let r = 3 * sys.mounts.len() + dampers.len();
    let mut g = DMatrix::zeros(n, r);
    for (i, l) in sys.mounts.iter().enumerate() {
        for c in 0..3 {
            for (link, sign) in [(&l.engine, 1.0), (&l.frame, -1.0)] {
                for (d, dof) in link.dofs.iter().enumerate() {
                    if let Some(dof) = dof {
                        g[(*dof, 3 * i + c)] += sign * link.t[(c, d)];
                    }
                }
            }
        }
    }
    for (k, &(a, b)) in dampers.iter().enumerate() {
        g[(a, 3 * sys.mounts.len() + k)] = 1.0;
        g[(b, 3 * sys.mounts.len() + k)] = -1.0;
    }
    g
}

/// A corner damper: its frame DOF and wheel DOF (system numbering), rate N·s/m.
struct Damper {
    dofs: (usize, usize),
    rate: f64,
}

/// The non-zero corner dampers.
fn corner_dampers(sys: &StageSystem, vehicle: &VehicleModel) -> Result<Vec<Damper>, VehicleError> {
    let mut out = Vec::new();
    let Some(f) = sys.frame.as_ref() else {
        return Ok(out);
    };
    for c in vehicle.corners.iter().filter(|c| c.damping != 0.0) {
        let a = f.node_dof(&c.node, c.direction)?;
        if let (Some(a), Some(b)) = (a, f.wheel_dof(&c.name)) {
            out.push(Damper {
                dofs: (a + 6, b + 6),
                rate: c.damping,
            });
        }
    }
    Ok(out)
}

/// What a stage-4 system carries besides its matrices: the response points' links, the
/// corner dampers and the channel vectors `G`.
struct Attached {
    points: Vec<PointLink>,
    dampers: Vec<Damper>,
    g: DMatrix<f64>,
}

fn attached(sys: &StageSystem, vehicle: &VehicleModel) -> Result<Attached, VehicleError> {
    let frame = sys.frame.as_ref().ok_or(VehicleError::NoSuspension)?;
    let points = vehicle
        .response_points
        .iter()
        .map(|p| frame.point_link(&p.node, &p.offset, 6))
        .collect::<Result<Vec<_>, _>>()?;
    let dampers = corner_dampers(sys, vehicle)?;
    let dofs: Vec<(usize, usize)> = dampers.iter().map(|d| d.dofs).collect();
    let g = channels(sys, &dofs);
    Ok(Attached { points, dampers, g })
}

/// `R_flex x = K₀⁻¹ x − Σ_j φ_j (φ_jᵀ x) / λ_j` for each column of `x`, in place.
fn residual_flexibility(
    k_inv_x: &mut DMatrix<f64>,
    x: &DMatrix<f64>,
    phi: &DMatrix<f64>,
    lambda: &[f64],
) {
    let proj = phi.transpose() * x;
    for c in 0..x.ncols() {
        for (j, l) in lambda.iter().enumerate() {
            k_inv_x
                .column_mut(c)
                .axpy(-proj[(j, c)] / l, &phi.column(j), 1.0);
        }
    }
}

impl VehicleForced {
    /// Prepares the response of `vehicle` (stage 4, its `frame` variant) with
    /// [`ForcedOptions::for_vehicle`].
    pub fn new(problem: &Problem, vehicle: &VehicleModel) -> Result<Self, VehicleError> {
        Self::with_options(problem, vehicle, &ForcedOptions::for_vehicle(vehicle))
    }

    /// Prepares the response with `options`: the stage-4 modes up to
    /// `options.cutoff_hz` (Lanczos), `K₀`'s Cholesky factor for the residuals, the
    /// output rows and channel products.
    pub fn with_options(
        problem: &Problem,
        vehicle: &VehicleModel,
        options: &ForcedOptions,
    ) -> Result<Self, VehicleError> {
        for (key, v) in [
            ("cutoff_hz", options.cutoff_hz),
            ("modal_damping", options.modal_damping),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(VehicleError::BadValue {
                    what: format!("forced response {key}"),
                    value: v,
                    rule: "must be non-negative and finite",
                });
            }
        }
        let s1 = stage1_shapes(problem, vehicle)?;
        let sys = assemble_stage(problem, vehicle, 4, vehicle.variant)?;
        let stage = solve_stage_below(sys, &s1, options.cutoff_hz)?;
        let (sys, modes) = (&stage.system, &stage.modes);
        let lam_cut = (2.0 * PI * options.cutoff_hz).powi(2);
        if modes.complete_below < lam_cut {
            return Err(EigenError::IncompleteModes {
                have_hz: lambda_to_hz(modes.complete_below),
                need_hz: options.cutoff_hz,
            }
            .into());
        }
        let nkeep = modes
            .eigenvalues
            .iter()
            .take_while(|&&l| l <= lam_cut)
            .count();
        let phi = modes.shapes.columns(0, nkeep).into_owned();
        let lambda: Vec<f64> = modes.eigenvalues[..nkeep].to_vec();
        let Attached { points, dampers, g } = attached(sys, vehicle)?;
        let rows = Rows {
            links: &sys.mounts,
            points: &points,
        };
        let prepared = Prepared::new(sys, &phi, &lambda, &g, &rows)?;
        Ok(VehicleForced {
            mounts: problem.layout.mounts.clone(),
            basis: sys.mounts.iter().map(|l| l.stiffness).collect(),
            dampers: dampers.iter().map(|d| d.rate).collect(),
            point_names: vehicle
                .response_points
                .iter()
                .map(|p| p.name.clone())
                .collect(),
            cutoff_hz: options.cutoff_hz,
            visc: lambda
                .iter()
                .map(|l| 2.0 * options.modal_damping * l.sqrt())
                .collect(),
            lambda,
            modal: prepared,
        })
    }
}

/// The per-mode and residual rows of [`VehicleForced`] (`w` output rows, `r` channels).
#[derive(Debug, Clone)]
struct Prepared {
    /// Output rows of each kept mode, mode-major (`w` per mode): CG (6), per mount
    /// engine side and frame side (6), per point (3), m per unit `q_j`.
    rows: Vec<f64>,
    /// Channel displacements `u_j = Uᵀ e_j`, mode-major (`r` per mode).
    u: Vec<f64>,
    /// `u_ja u_jb` for `a ≤ b` (packed pairs), pair-major (`J` per pair).
    products: Vec<f64>,
    /// Output rows of `R_flex E e_k`, per load component `k` (`w` each), m per N.
    residual_load: Vec<f64>,
    /// Output rows of `R_flex G e_a`, per channel `a` (`w` each), m per N.
    residual_channel: Vec<f64>,
    /// `Gᵀ R_flex G` (r × r, row-major), m/N.
    rgg: Vec<f64>,
    /// `Gᵀ R_flex E` (r × 6, row-major), m/N.
    rge: Vec<f64>,
}

impl Prepared {
    fn new(
        sys: &StageSystem,
        phi: &DMatrix<f64>,
        lambda: &[f64],
        g: &DMatrix<f64>,
        rows: &Rows,
    ) -> Result<Self, VehicleError> {
        let (n, nkeep, r, w) = (sys.k.nrows(), lambda.len(), g.ncols(), rows.width());
        let mut out = Prepared {
            rows: vec![0.0; w * nkeep],
            u: Vec::with_capacity(r * nkeep),
            products: Vec::with_capacity(r * (r + 1) / 2 * nkeep),
            residual_load: vec![0.0; 6 * w],
            residual_channel: vec![0.0; r * w],
            rgg: Vec::with_capacity(r * r),
            rge: Vec::with_capacity(6 * r),
        };
        let u = phi.transpose() * g; // J × r
        for j in 0..nkeep {
            rows.fill(phi.column(j).as_slice(), &mut out.rows[j * w..(j + 1) * w]);
            out.u.extend(u.row(j).iter());
        }
        for a in 0..r {
            for b in a..r {
                out.products
                    .extend((0..nkeep).map(|j| u[(j, a)] * u[(j, b)]));
            }
        }
        let chol = sys
            .k
            .clone()
            .cholesky()
            .ok_or(EigenError::NotPositiveDefinite("K"))?;
        let e = DMatrix::from_fn(n, 6, |i, k| if i == k { 1.0 } else { 0.0 });
        for (x, dst) in [(&e, &mut out.residual_load), (g, &mut out.residual_channel)] {
            let mut y = chol.solve(x);
            residual_flexibility(&mut y, x, phi, lambda);
            for c in 0..x.ncols() {
                rows.fill(y.column(c).as_slice(), &mut dst[c * w..(c + 1) * w]);
            }
            if x.ncols() == r {
                // R_flex is symmetric: Gᵀ R_flex E = (R_flex G)ᵀ E, its first six rows
                let rgg = g.transpose() * &y;
                for a in 0..r {
                    out.rgg.extend(rgg.row(a).iter());
                    out.rge.extend((0..6).map(|k| y[(k, a)]));
                }
            }
        }
        Ok(out)
    }
}

impl VehicleForced {
    /// Number of mounts (the layout's order).
    pub fn mount_count(&self) -> usize {
        self.mounts.len()
    }

    /// The response points' names (`[[vehicle.response_point]]`, file order).
    pub fn point_names(&self) -> &[String] {
        &self.point_names
    }

    /// Number of kept modes `J`.
    pub fn kept_modes(&self) -> usize {
        self.lambda.len()
    }

    /// The modal cutoff, Hz (the highest frequency [`Self::solve_into`] accepts).
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    fn channels(&self) -> usize {
        3 * self.mounts.len() + self.dampers.len()
    }

    fn width(&self) -> usize {
        6 + 6 * self.mounts.len() + 3 * self.point_names.len()
    }

    /// The workspace of [`Self::solve_into`] (allocated here, once per thread).
    pub fn workspace(&self) -> ForcedWorkspace {
        let (j, r) = (self.lambda.len(), self.channels());
        ForcedWorkspace {
            d: vec![Complex::default(); j],
            q: vec![Complex::default(); j],
            s: vec![Complex::default(); r * r],
            dk: vec![Matrix3::zeros(); self.mounts.len()],
            out: vec![Complex::default(); self.width()],
            lu: DenseSolve::new(r),
        }
    }

    /// An output of the right shape for [`Self::solve_into`] (zeros).
    pub fn output(&self) -> ForcedPoint {
        let z = [Complex::default(); 3];
        let nm = self.mounts.len();
        ForcedPoint {
            f_hz: 0.0,
            cg: [Complex::default(); 6],
            engine_side: vec![z; nm],
            frame_side: vec![z; nm],
            deflection: vec![z; nm],
            force_on_frame: vec![z; nm],
            points: vec![z; self.point_names.len()],
        }
    }

    /// The response at `f_hz` (Hz, `0 ≤ f ≤` [`Self::cutoff_hz`]) to `load` (`[F; M]`
    /// phasor at the powertrain CG, vehicle axes, N and N·m) into `out` (from
    /// [`Self::output`]), with `ws` from [`Self::workspace`]. Allocates nothing.
    pub fn solve_into(
        &self,
        f_hz: f64,
        load: &Phasor6,
        ws: &mut ForcedWorkspace,
        out: &mut ForcedPoint,
    ) -> Result<(), VehicleError> {
        if !(f_hz.is_finite() && (0.0..=self.cutoff_hz).contains(&f_hz)) {
            return Err(VehicleError::ForcedFrequency {
                f_hz,
                cutoff_hz: self.cutoff_hz,
            });
        }
        let om = 2.0 * PI * f_hz;
        self.modal_terms(om, load, ws);
        for (i, m) in self.mounts.iter().enumerate() {
            let basis = self.basis[i].map(|v| Complex::new(v, 0.0));
            ws.dk[i] = m.dynamic_stiffness(f_hz) - basis;
        }
        self.channel_solve(om, load, ws);
        self.outputs(load, ws);
        write_point(f_hz, &ws.out, &self.basis, &ws.dk, out);
        let finite = |v: &[[Complex<f64>; 3]]| {
            v.iter()
                .flatten()
                .all(|z| z.re.is_finite() && z.im.is_finite())
        };
        if finite(&out.force_on_frame) && finite(&out.points) && finite(&out.frame_side) {
            Ok(())
        } else {
            Err(VehicleError::ForcedSingular { f_hz })
        }
    }

    /// `1 / D_j` into `ws.d`, `p_j = φ_jᵀ E F̂` into `ws.q`.
    fn modal_terms(&self, om: f64, load: &Phasor6, ws: &mut ForcedWorkspace) {
        let w = self.width();
        for j in 0..self.lambda.len() {
            ws.d[j] = Complex::new(self.lambda[j] - om * om, om * self.visc[j]).inv();
            let phi = &self.modal.rows[j * w..j * w + 6];
            ws.q[j] = (0..6).map(|k| load[k] * phi[k]).sum();
        }
    }

    /// The channel forces `s`: `(I + W (S + Gᵀ R_flex G)) s = W (Uᵀ D⁻¹ p + Gᵀ R_flex E F̂)`,
    /// into `ws.lu.q`.
    fn channel_solve(&self, om: f64, load: &Phasor6, ws: &mut ForcedWorkspace) {
        let (nj, r, nm) = (self.lambda.len(), self.channels(), self.mounts.len());
        // S = Σ_j u_j u_jᵀ / D_j (packed products), both triangles
        let mut pair = 0;
        for a in 0..r {
            for b in a..r {
                let p = &self.modal.products[pair * nj..(pair + 1) * nj];
                let (mut re, mut im) = (0.0, 0.0);
                for (x, d) in p.iter().zip(&ws.d) {
                    re += x * d.re;
                    im += x * d.im;
                }
                let v = Complex::new(re + self.modal.rgg[a * r + b], im);
                ws.s[a * r + b] = v;
                ws.s[b * r + a] = v;
                pair += 1;
            }
        }
        // t = Uᵀ D⁻¹ p + Gᵀ R_flex E F̂ (into the solve's right-hand side, before W)
        let mut t = [Complex::default(); 3];
        for a in 0..r {
            let mut acc: Complex<f64> = (0..6).map(|k| load[k] * self.modal.rge[6 * a + k]).sum();
            for j in 0..nj {
                acc += ws.d[j] * ws.q[j] * self.modal.u[j * r + a];
            }
            ws.lu.q[(a, 0)] = c64::new(acc.re, acc.im);
        }
        // rows of W: mount blocks (3 × 3) and dampers (iωc)
        for i in 0..nm {
            let dk = &ws.dk[i];
            for c in 0..3 {
                t[c] = (0..3)
                    .map(|e| {
                        let z = ws.lu.q[(3 * i + e, 0)];
                        dk[(c, e)] * Complex::new(z.re, z.im)
                    })
                    .sum();
                for b in 0..r {
                    let ws_cb: Complex<f64> =
                        (0..3).map(|e| dk[(c, e)] * ws.s[(3 * i + e) * r + b]).sum();
                    let diag = if 3 * i + c == b { 1.0 } else { 0.0 };
                    ws.lu.a[(3 * i + c, b)] = c64::new(diag + ws_cb.re, ws_cb.im);
                }
            }
            for (c, tc) in t.iter().enumerate() {
                ws.lu.q[(3 * i + c, 0)] = c64::new(tc.re, tc.im);
            }
        }
        for (k, &c) in self.dampers.iter().enumerate() {
            let a = 3 * nm + k;
            let wc = Complex::new(0.0, om * c);
            for b in 0..r {
                let v = wc * ws.s[a * r + b] + if a == b { 1.0 } else { 0.0 };
                ws.lu.a[(a, b)] = c64::new(v.re, v.im);
            }
            let z = ws.lu.q[(a, 0)];
            let v = wc * Complex::new(z.re, z.im);
            ws.lu.q[(a, 0)] = c64::new(v.re, v.im);
        }
        if r > 0 {
            ws.lu.solve();
        }
    }

    /// `q = D⁻¹ (p − U s)` and the output rows `Φ q + R_flex (E F̂ − G s)` into `ws.out`.
    fn outputs(&self, load: &Phasor6, ws: &mut ForcedWorkspace) {
        let (nj, r, w) = (self.lambda.len(), self.channels(), self.width());
        let s = |a: usize, ws: &ForcedWorkspace| {
            let z = ws.lu.q[(a, 0)];
            Complex::new(z.re, z.im)
        };
        for j in 0..nj {
            let mut us = Complex::default();
            for a in 0..r {
                us += s(a, ws) * self.modal.u[j * r + a];
            }
            ws.q[j] = ws.d[j] * (ws.q[j] - us);
        }
        ws.out.fill(Complex::default());
        for j in 0..nj {
            let q = ws.q[j];
            for (o, x) in ws.out.iter_mut().zip(&self.modal.rows[j * w..(j + 1) * w]) {
                *o += q * *x;
            }
        }
        for k in 0..6 {
            let f = load[k];
            for (o, x) in ws
                .out
                .iter_mut()
                .zip(&self.modal.residual_load[k * w..(k + 1) * w])
            {
                *o += f * *x;
            }
        }
        for a in 0..r {
            let sa = s(a, ws);
            let rc = &self.modal.residual_channel[a * w..(a + 1) * w];
            for (o, x) in ws.out.iter_mut().zip(rc) {
                *o -= sa * *x;
            }
        }
    }

    /// [`Self::solve_into`] allocating its workspace and output (tests, one-off calls).
    pub fn solve(&self, f_hz: f64, load: &Phasor6) -> Result<ForcedPoint, VehicleError> {
        let (mut ws, mut out) = (self.workspace(), self.output());
        self.solve_into(f_hz, load, &mut ws, &mut out)?;
        Ok(out)
    }
}

/// Accelerations, deflections and forces at `f_hz` from the output rows `o` (CG,
/// mounts' engine and frame sides, points; m, rad), the basis rates and `k*(f) − k`.
fn write_point(
    f_hz: f64,
    o: &[Complex<f64>],
    basis: &[Matrix3<f64>],
    dk: &[Matrix3<Complex<f64>>],
    out: &mut ForcedPoint,
) {
    let om = 2.0 * PI * f_hz;
    let acc = Complex::new(-om * om, 0.0);
    out.f_hz = f_hz;
    out.cg.copy_from_slice(&o[..6]);
    for i in 0..basis.len() {
        let e: [Complex<f64>; 3] = std::array::from_fn(|c| o[6 + 6 * i + c]);
        let f: [Complex<f64>; 3] = std::array::from_fn(|c| o[9 + 6 * i + c]);
        let d: [Complex<f64>; 3] = std::array::from_fn(|c| e[c] - f[c]);
        let k = basis[i].map(|v| Complex::new(v, 0.0)) + dk[i];
        out.engine_side[i] = e.map(|z| z * acc);
        out.frame_side[i] = f.map(|z| z * acc);
        out.deflection[i] = d;
        out.force_on_frame[i] = std::array::from_fn(|c| (0..3).map(|e| k[(c, e)] * d[e]).sum());
    }
    let base = 6 + 6 * basis.len();
    for (p, a) in out.points.iter_mut().enumerate() {
        *a = std::array::from_fn(|c| o[base + 3 * p + c] * acc);
    }
}

/// The reference for tests: a dense complex LU solve of the full stage-4 system
/// `(K₀ + ΔK(f) + iω C_d − ω² M) û = E F̂` (every DOF, no modal damping, no truncation),
/// reported as [`VehicleForced::solve_into`] reports (`O(n³)`: allocates, slow).
pub fn direct_response(
    problem: &Problem,
    vehicle: &VehicleModel,
    f_hz: f64,
    load: &Phasor6,
) -> Result<ForcedPoint, VehicleError> {
    let sys = assemble_stage(problem, vehicle, 4, vehicle.variant)?;
    let Attached { points, dampers, g } = attached(&sys, vehicle)?;
    let (n, nm) = (sys.k.nrows(), sys.mounts.len());
    let om = 2.0 * PI * f_hz;
    let mut w = DMatrix::<Complex<f64>>::zeros(g.ncols(), g.ncols());
    let basis: Vec<Matrix3<f64>> = sys.mounts.iter().map(|l| l.stiffness).collect();
    let dk: Vec<Matrix3<Complex<f64>>> = problem
        .layout
        .mounts
        .iter()
        .zip(&basis)
        .map(|(m, k)| m.dynamic_stiffness(f_hz) - k.map(|v| Complex::new(v, 0.0)))
        .collect();
    for (i, d) in dk.iter().enumerate() {
        w.view_mut((3 * i, 3 * i), (3, 3)).copy_from(d);
    }
    for (k, d) in dampers.iter().enumerate() {
        w[(3 * nm + k, 3 * nm + k)] = Complex::new(0.0, om * d.rate);
    }
    let gc = g.map(|v| Complex::new(v, 0.0));
    let a = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(sys.k[(i, j)] - om * om * sys.m[(i, j)], 0.0)
    }) + &gc * w * gc.transpose();
    let b = DVector::from_fn(n, |i, _| if i < 6 { load[i] } else { Complex::default() });
    let u = a
        .lu()
        .solve(&b)
        .ok_or(VehicleError::ForcedSingular { f_hz })?;
    let rows = Rows {
        links: &sys.mounts,
        points: &points,
    };
    let wd = rows.width();
    let (mut re, mut im) = (vec![0.0; wd], vec![0.0; wd]);
    rows.fill(u.map(|z| z.re).as_slice(), &mut re);
    rows.fill(u.map(|z| z.im).as_slice(), &mut im);
    let o: Vec<Complex<f64>> = re
        .iter()
        .zip(&im)
        .map(|(a, b)| Complex::new(*a, *b))
        .collect();
    let z = [Complex::default(); 3];
    let mut out = ForcedPoint {
        f_hz,
        cg: [Complex::default(); 6],
        engine_side: vec![z; nm],
        frame_side: vec![z; nm],
        deflection: vec![z; nm],
        force_on_frame: vec![z; nm],
        points: vec![z; points.len()],
    };
    write_point(f_hz, &o, &basis, &dk, &mut out);
    Ok(out)
}
