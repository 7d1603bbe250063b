//! Craig–Bampton reduction of the frame + suspension (stage 4: frame, corner restraints,
//! suspension springs, unsprung masses, tyres) to the mount attachment nodes' DOFs plus a
//! few fixed-interface modes, computed once per frame, so that a candidate mount layout
//! is evaluated on the complete vehicle in microseconds ([`ReducedVehicle`]).
//!
//! Partition the substructure DOFs into boundary `b` (the free DOFs of every attachment
//! node) and interior `i`. Constraint modes `Ψ = −K_ii⁻¹ K_ib`, fixed-interface modes
//! `K_ii Φ = M_ii Φ Λ` (the `n_modes` lowest, M_ii-normalised), and
//!
//! ```text
//! u = T [u_b; η],  T = [[I, 0], [Ψ, Φ]],   K_r = Tᵀ K T,  M_r = Tᵀ M T.
//! ```
//!
//! The mounts join the powertrain to the boundary DOFs exactly as in the full model (the
//! bracket link `T(p − x_n)` acts on the attachment node's six DOFs, which are kept), so
//! the only approximation is the modal truncation of the interior. Per layout, with
//! `M = blockdiag(M_p, M_r) = L Lᵀ` factored once (`L = blockdiag(L_p, L_r)`), the modes
//! solve `C y = λ y` (dense symmetric, size `n = 6 + n_b + n_modes`):
//!
//! ```text
//! C = L⁻¹ K L⁻ᵀ = C_r + Σ_mounts H_i k_i H_iᵀ,   C_r = L⁻¹ blockdiag(0₆, K_r) L⁻ᵀ (once),
//! H_i = L⁻¹ G_i,   G_iᵀ = [B(p_i − cg) | −T(p_i − x_n)]   (n × 3, on 6 + 6 DOFs),
//! ```
//!
//! `k_i = R diag(ku, kv, kw) Rᵀ` the mount's global 3 × 3 stiffness, `G_iᵀ q` its
//! relative displacement. Because `L` is block diagonal, the powertrain part of the mode
//! `φ = L⁻ᵀ y` is `L_p⁻ᵀ y_p`, and its kinetic-energy share is
//! `φ_pᵀ M_p φ_p = ‖y_p‖²` (y unit): only the leading six rows of the eigenvectors are
//! needed. [`ReducedVehicle::powertrain_modes_with`] therefore (i) adds the mounts to a
//! copy of `C_r` (lower triangle), (ii) tridiagonalises `C = Q T Qᵀ` by Householder
//! reflections (LAPACK `dsytd2` order, the rank-2 update fused with the next
//! matrix–vector product), keeping the six leading rows of `Q`, (iii) runs implicit QL
//! with Wilkinson shifts on `T` (EISPACK `tql2`), applying the rotations to those six
//! rows only, and (iv) stops as soon as the six largest converged shares are decided:
//! all shares sum to 6, so the unconverged modes share at most `6 − Σ converged`
//! (QL converges from the top, where the powertrain rows are, so it stops after about
//! eight of 38 eigenvalues here). The six modes of largest powertrain share are listed
//! ascending, as in [`super::coupled`]. [`ReducedVehicle::modes`] keeps the plain dense
//! path (assemble `K`, two products, faer's eigensolver with all vectors) as the
//! reference.
//!
//! Accuracy (the mass-Cholesky form): eigenvalues carry an absolute round-off
//! `≈ ε λ_max`, so the low ones a relative `≈ ε λ_max / λ_min`: ≈ 2e-13 for the flexible
//! frame (λ_max ≈ 2.4e8), ≈ 2e-6 for the rigid one at E × 10⁴ (λ_max ≈ 2.4e12); the fast
//! and the reference path agree within that (unit test).
//!
//! Measured on `problems/vehicle.toml` (tests/vehicle_stages.rs, benches/vehicle_system.rs):
//! with 8 interface modes (38 DOF) the six powertrain frequencies are within 4.2e-5
//! (flexible frame) and 2.2e-7 (rigid, at the round-off level above) of the full 584-DOF
//! model (4 modes: 8.4e-3, too coarse); one evaluation takes ≈ 30–36 µs (criterion
//! medians on two shared, loaded cores; ≈ 110–140 µs with the dense path), of which
//! the tridiagonalisation and the QL sweeps take about 13 and 11 µs; building the
//! reduction ≈ 55–90 ms. For the optimizer: build once
//! per frame with [`ReducedVehicle::new`]; per candidate call
//! [`ReducedVehicle::powertrain_modes_with`] with one [`ReducedWorkspace`] per thread
//! (allocation-free; `&self`, so one instance serves a rayon loop), or
//! [`ReducedVehicle::powertrain_modes`], which allocates its workspace per call.

use super::coupled::stage_frame;
use super::eigen::{lambda_to_hz, solve_generalized, EigenOptions};
use super::frame::{add_point_spring, rigid_link, Dof, PointLink};
use super::spec::{VehicleError, VehicleModel};
use crate::model::{MountLayout, Problem};
use crate::problem::raw_vehicle::FrameVariant;
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3};

/// Default number of fixed-interface modes kept.
pub const DEFAULT_INTERFACE_MODES: usize = 8;

/// A frame + suspension reduced for fast layout evaluation (one per frame variant).
#[derive(Debug, Clone)]
pub struct ReducedVehicle {
    cg: Vector3<f64>,
    mp: Matrix6<f64>,
    /// Per mount (layout order): attachment node position and reduced DOF of each of
    /// its six DOFs.
    attach: Vec<(Vector3<f64>, [Option<usize>; 6])>,
    /// `blockdiag(0₆, K_r)` (n × n).
    k_r: DMatrix<f64>,
    /// `L⁻¹` of the full reduced mass `blockdiag(M_p, M_r) = L Lᵀ` (block diagonal).
    l_inv: DMatrix<f64>,
    /// `C_r = L⁻¹ blockdiag(0₆, K_r) L⁻ᵀ`, the layout-independent part of `C`.
    c_r: DMatrix<f64>,
    n: usize,
}

impl ReducedVehicle {
    /// Reduces the problem's `[vehicle]` (its `frame` variant) with
    /// [`DEFAULT_INTERFACE_MODES`] fixed-interface modes.
    pub fn new(problem: &Problem) -> Result<Self, VehicleError> {
        let v = VehicleModel::from_problem(problem)?;
        Self::with_options(problem, &v, v.variant, DEFAULT_INTERFACE_MODES)
    }

    /// Reduces `variant` of `vehicle` keeping `n_modes` fixed-interface modes.
    pub fn with_options(
        problem: &Problem,
        vehicle: &VehicleModel,
        variant: FrameVariant,
        n_modes: usize,
    ) -> Result<Self, VehicleError> {
        let frame = stage_frame(vehicle, 4, variant)?.build()?;
        let (k, m) = frame.assemble();
        let ns = k.nrows();
        // boundary: free DOFs of the distinct attachment nodes, in first-use order
        let mut boundary: Vec<usize> = Vec::new();
        for node in &vehicle.attachments {
            for d in Dof::ALL {
                if let Some(g) = frame.node_dof(node, d)? {
                    if !boundary.contains(&g) {
                        boundary.push(g);
                    }
                }
            }
        }
        let interior: Vec<usize> = (0..ns).filter(|g| !boundary.contains(g)).collect();
        let (nb, ni) = (boundary.len(), interior.len());
        let sub = |a: &DMatrix<f64>, r: &[usize], c: &[usize]| {
            DMatrix::from_fn(r.len(), c.len(), |i, j| a[(r[i], c[j])])
        };
        let kii = sub(&k, &interior, &interior);
        let kib = sub(&k, &interior, &boundary);
        let mii = sub(&m, &interior, &interior);
        let psi = -kii
            .clone()
            .cholesky()
            .ok_or(super::eigen::EigenError::NotPositiveDefinite("K_ii"))?
            .solve(&kib);
        let fixed = solve_generalized(
            &kii,
            &mii,
            &EigenOptions {
                max_modes: Some(n_modes),
                ..Default::default()
            },
        )?;
        let nk = fixed.len();
        let nr = nb + nk;
        let mut t = DMatrix::zeros(ns, nr);
        for (c, &g) in boundary.iter().enumerate() {
            t[(g, c)] = 1.0;
        }
        for (r, &g) in interior.iter().enumerate() {
            for c in 0..nb {
                t[(g, c)] = psi[(r, c)];
            }
            for c in 0..nk {
                t[(g, nb + c)] = fixed.shapes[(r, c)];
            }
        }
        debug_assert_eq!(ni + nb, ns);
        let k_r = t.transpose() * &k * &t;
        let m_r = t.transpose() * &m * &t;
        let n = 6 + nr;
        let mp = problem.mass_matrix();
        let mut mfull = DMatrix::zeros(n, n);
        mfull.view_mut((0, 0), (6, 6)).copy_from(&mp);
        mfull.view_mut((6, 6), (nr, nr)).copy_from(&m_r);
        let l = mfull
            .cholesky()
            .ok_or(super::eigen::EigenError::NotPositiveDefinite("M"))?
            .l();
        let l_inv = l
            .solve_lower_triangular(&DMatrix::identity(n, n))
            .ok_or(super::eigen::EigenError::NotPositiveDefinite("M"))?;
        let mut kr_full = DMatrix::zeros(n, n);
        kr_full.view_mut((6, 6), (nr, nr)).copy_from(&k_r);
        let attach = vehicle
            .attachments
            .iter()
            .map(|node| {
                let x = frame.node_position(node)?;
                let mut dofs = [None; 6];
                for (c, d) in Dof::ALL.iter().enumerate() {
                    if let Some(g) = frame.node_dof(node, *d)? {
                        dofs[c] = boundary.iter().position(|&b| b == g).map(|p| 6 + p);
                    }
                }
                Ok((x, dofs))
            })
            .collect::<Result<Vec<_>, VehicleError>>()?;
        let c_r = &l_inv * &kr_full * l_inv.transpose();
        Ok(ReducedVehicle {
            cg: problem.powertrain.cg,
            mp,
            attach,
            k_r: kr_full,
            l_inv,
            c_r,
            n,
        })
    }

    /// Size of the reduced coupled system (6 + boundary DOFs + interface modes).
    pub fn size(&self) -> usize {
        self.n
    }

    /// A workspace sized for this model, for [`ReducedVehicle::powertrain_modes_with`].
    pub fn workspace(&self) -> ReducedWorkspace {
        ReducedWorkspace::new(self.n)
    }

    /// All modes of the reduced coupled system for `layout` (same mounts, same order as
    /// the problem): `(λ ascending (rad²/s²), powertrain share % per mode)`.
    ///
    /// The straightforward dense path (assemble `K`, form `L⁻¹ K L⁻ᵀ` with two products,
    /// faer's symmetric eigensolver with all vectors); it allocates, and serves as the
    /// reference for the fast [`ReducedVehicle::powertrain_modes_with`].
    pub fn modes(&self, layout: &MountLayout) -> (Vec<f64>, Vec<f64>) {
        let mut k = self.k_r.clone();
        for (mt, (x, dofs)) in layout.mounts.iter().zip(&self.attach) {
            let engine = PointLink::rigid_body(0, &(mt.position - self.cg));
            let frame = PointLink {
                dofs: *dofs,
                t: rigid_link(&(mt.position - x)),
            };
            add_point_spring(&mut k, &engine, &frame, &mt.global_stiffness());
        }
        let a = &self.l_inv * k * self.l_inv.transpose();
        let n = self.n;
        // faer's self-adjoint solver (eigenvalues ascending); ~2× nalgebra's at this size
        let fa = faer::MatRef::from_column_major_slice(a.as_slice(), n, n);
        let Ok(evd) = fa.self_adjoint_eigen(faer::Side::Lower) else {
            return (vec![f64::NAN; n], vec![0.0; n]);
        };
        let (s, u) = (evd.S().column_vector(), evd.U());
        let lam: Vec<f64> = (0..n).map(|i| s[i]).collect();
        // powertrain rows of φ = L⁻ᵀ y: (L⁻ᵀ)[0..6, :] = (L⁻¹[:, 0..6])ᵀ
        let shares = (0..n)
            .map(|j| {
                let mut p = nalgebra::Vector6::zeros();
                for r in 0..6 {
                    let mut acc = 0.0;
                    for i in 0..n {
                        acc += self.l_inv[(i, r)] * u[(i, j)];
                    }
                    p[r] = acc;
                }
                100.0 * (p.transpose() * self.mp * p)[0]
            })
            .collect();
        (lam, shares)
    }

    /// The six powertrain modes' frequencies (Hz, ascending) for `layout`: the modes of
    /// largest powertrain kinetic-energy share of the reduced complete vehicle.
    ///
    /// Allocates a [`ReducedWorkspace`] per call; in a loop, keep one per thread and call
    /// [`ReducedVehicle::powertrain_modes_with`].
    pub fn powertrain_modes(&self, layout: &MountLayout) -> [f64; 6] {
        self.powertrain_modes_with(layout, &mut self.workspace())
    }

    /// [`ReducedVehicle::powertrain_modes`] in a caller-owned workspace: allocates nothing
    /// (a workspace of another size is resized first). NaN frequencies if the eigenvalue
    /// iteration does not converge (not seen in practice).
    pub fn powertrain_modes_with(
        &self,
        layout: &MountLayout,
        ws: &mut ReducedWorkspace,
    ) -> [f64; 6] {
        let n = self.n;
        if ws.n != n {
            *ws = ReducedWorkspace::new(n);
        }
        // C = C_r + Σ_mounts H k Hᵀ (lower triangle), H = L⁻¹ G.
        ws.a.copy_from_slice(self.c_r.as_slice());
        for (mt, (x, dofs)) in layout.mounts.iter().zip(&self.attach) {
            self.mount_columns(
                &(mt.position - self.cg),
                &(mt.position - x),
                dofs,
                &mut ws.h,
            );
            add_congruence_lower(&mut ws.a, n, &ws.h, &mt.global_stiffness(), &mut ws.hk);
        }
        mirror_lower(&mut ws.a, n);
        tridiagonalize(ws);
        // share of mode j: ‖y_p‖² (see the module docs), y_p = column j of W.
        let Ok(nc) = tridiagonal_ql(&mut ws.d, &mut ws.e, &mut ws.w, &mut ws.share, true) else {
            return [f64::NAN; 6];
        };
        let d = &ws.d;
        ws.order.clear();
        ws.order.extend(0..nc);
        ws.order.sort_unstable_by(|&a, &b| d[a].total_cmp(&d[b]));
        // the six largest shares; ties go to the lower mode (as a stable descending sort)
        let mut six = [0usize; 6];
        let mut taken = 0usize;
        while taken < 6.min(nc) {
            let mut best: Option<usize> = None;
            for &j in &ws.order {
                if six[..taken].contains(&j) {
                    continue;
                }
                if best.is_none_or(|b| ws.share[j] > ws.share[b]) {
                    best = Some(j);
                }
            }
            six[taken] = best.unwrap_or(0);
            taken += 1;
        }
        let mut lam: [f64; 6] = std::array::from_fn(|i| d[six[i]]);
        lam.sort_unstable_by(f64::total_cmp);
        lam.map(lambda_to_hz)
    }

    /// `H = L⁻¹ G` (n × 3, column-major) of one mount: `G` maps the system DOFs to the
    /// mount's relative displacement, `Δ = B(r) q_p − T(d) q_n` with `r = p − cg`,
    /// `d = p − x_n`, so `Gᵀ = [B(r) | −T(d)]` on the powertrain and attachment DOFs.
    /// Column `c` of `L⁻¹` is zero above row `c` (lower triangular).
    fn mount_columns(
        &self,
        r: &Vector3<f64>,
        d: &Vector3<f64>,
        dofs: &[Option<usize>; 6],
        h: &mut [f64],
    ) {
        let n = self.n;
        h.fill(0.0);
        let b = rigid_link(r);
        let t = rigid_link(d);
        let li = self.l_inv.as_slice();
        let mut add = |col: usize, g: [f64; 3]| {
            let l = &li[col * n + col..col * n + n];
            for a in 0..3 {
                if g[a] == 0.0 {
                    continue;
                }
                let ha = &mut h[a * n + col..a * n + n];
                for (hi, li) in ha.iter_mut().zip(l) {
                    *hi += li * g[a];
                }
            }
        };
        for c in 0..6 {
            add(c, [b[(0, c)], b[(1, c)], b[(2, c)]]);
        }
        for (c, dof) in dofs.iter().enumerate() {
            if let Some(g) = *dof {
                add(g, [-t[(0, c)], -t[(1, c)], -t[(2, c)]]);
            }
        }
    }
}

/// Caller-owned scratch of [`ReducedVehicle::powertrain_modes_with`]: one per thread
/// (the model itself is shared by `&`). Sized by [`ReducedVehicle::workspace`].
#[derive(Debug, Clone)]
pub struct ReducedWorkspace {
    n: usize,
    /// `C` (n × n, column-major: assembled on the lower triangle, then mirrored), then
    /// the Householder vectors.
    a: Vec<f64>,
    /// `H` and `H k` of one mount (n × 3 each).
    h: Vec<f64>,
    hk: Vec<f64>,
    /// Tridiagonal: diagonal, subdiagonal; Householder scalars; symv result.
    d: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<f64>,
    p: Vec<f64>,
    /// Leading six rows of the eigenvectors (6 × n, column-major).
    w: Vec<f64>,
    share: Vec<f64>,
    order: Vec<usize>,
    /// Current and next Householder vector, `w` of the rank-2 update.
    v: Vec<f64>,
    vn: Vec<f64>,
    u: Vec<f64>,
}

impl ReducedWorkspace {
    /// Workspace for a reduced model of `n` DOFs ([`ReducedVehicle::size`]).
    pub fn new(n: usize) -> Self {
        ReducedWorkspace {
            n,
            a: vec![0.0; n * n],
            h: vec![0.0; 3 * n],
            hk: vec![0.0; 3 * n],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![0.0; n],
            p: vec![0.0; n],
            w: vec![0.0; 6 * n],
            share: vec![0.0; n],
            order: Vec::with_capacity(n),
            v: vec![0.0; n],
            vn: vec![0.0; n],
            u: vec![0.0; n],
        }
    }
}

/// Copies the lower triangle of the n × n column-major `a` onto its upper triangle.
fn mirror_lower(a: &mut [f64], n: usize) {
    for j in 0..n {
        for i in j + 1..n {
            a[i * n + j] = a[j * n + i];
        }
    }
}

/// The reflector `H = I − τ v vᵀ` with `H x = β e₀` (LAPACK `dlarfg`): writes
/// `v = [1, x₁.. / (x₀ − β)]` into `v` and returns `(τ, β)`; `τ = 0`, `v = 0` if
/// `x₁.. = 0` (no reflection; `v = 0` makes the fused update below a no-op).
#[inline(always)]
fn reflector(x: &[f64], v: &mut [f64]) -> (f64, f64) {
    let alpha = x[0];
    let xnorm2 = dot(&x[1..], &x[1..]);
    if xnorm2 == 0.0 {
        v.fill(0.0);
        return (0.0, alpha);
    }
    let beta = -alpha.signum() * (alpha * alpha + xnorm2).sqrt();
    let scale = 1.0 / (alpha - beta);
    v[0] = 1.0;
    for (vi, xi) in v[1..].iter_mut().zip(&x[1..]) {
        *vi = xi * scale;
    }
    ((beta - alpha) / beta, beta)
}

/// Householder tridiagonalisation of the symmetric `ws.a` (full storage, n × n,
/// column-major): `A = Q T Qᵀ`, `Q = H_0 ⋯ H_{n−3}`, `H_k = I − τ_k v_k v_kᵀ` acting on
/// indices `k+1 ..` (LAPACK `dsytd2` lower, unblocked), with the rank-2 update of step
/// k and the matrix–vector product `A₂₂ v_{k+1}` of step k+1 fused into one pass over
/// the trailing matrix (full columns: long, vectorisable loops at this size). On return
/// `ws.d`, `ws.e` hold `T` (`e[n−1] = 0`), `v_k` is in `a[k+1.., k]`, `τ_k` in `ws.tau`,
/// and `ws.w` holds the leading six rows of `Q` (6 × n).
fn tridiagonalize(ws: &mut ReducedWorkspace) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static AVX2: OnceLock<bool> = OnceLock::new();
        if *AVX2.get_or_init(|| is_x86_feature_detected!("avx2")) {
            // SAFETY: AVX2 was detected on this CPU.
            unsafe { tridiagonalize_avx2(ws) };
            return;
        }
    }
    tridiagonalize_impl(ws);
}

/// [`tridiagonalize_impl`] compiled for AVX2 (4-wide loops; no FMA, so the arithmetic
/// and the results are the same as the portable build's).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn tridiagonalize_avx2(ws: &mut ReducedWorkspace) {
    tridiagonalize_impl(ws);
}

#[inline(always)]
fn tridiagonalize_impl(ws: &mut ReducedWorkspace) {
    let n = ws.n;
    let a = &mut ws.a;
    ws.tau.fill(0.0);
    if n >= 3 {
        // step 0's reflector and p = τ A₂₂ v
        let (t, beta) = reflector(&a[1..n], &mut ws.v[..n - 1]);
        ws.tau[0] = t;
        ws.e[0] = beta;
        let p = &mut ws.p[..n - 1];
        p.fill(0.0);
        for j in 0..n - 1 {
            let col = &a[(j + 1) * n + 1..(j + 1) * n + n];
            let vj = ws.v[j];
            for (pi, ci) in p.iter_mut().zip(col) {
                *pi += ci * vj;
            }
        }
        for pi in p.iter_mut() {
            *pi *= t;
        }
    }
    for k in 0..n.saturating_sub(2) {
        let o = k + 1;
        let m = n - o;
        let t = ws.tau[k];
        let (v, p, u) = (&ws.v[..m], &ws.p[..m], &mut ws.u[..m]);
        // u = p − (τ/2)(pᵀv) v: A₂₂ ← A₂₂ − v uᵀ − u vᵀ
        let c = -0.5 * t * dot(p, v);
        for ((ui, pi), vi) in u.iter_mut().zip(p).zip(v) {
            *ui = pi + c * vi;
        }
        // store v_k for Q and d_k
        ws.d[k] = a[k * n + k];
        a[k * n + o..k * n + n].copy_from_slice(v);
        // column o (first of A₂₂)
        {
            let (u0, v0) = (u[0], v[0]);
            let col = &mut a[o * n + o..o * n + n];
            for ((x, vi), ui) in col.iter_mut().zip(v).zip(u.iter()) {
                *x -= vi * u0 + ui * v0;
            }
        }
        let last = k + 2 == n - 1; // no next reflector (only T's last 2 × 2 remains)
        let (tn, beta) = if last {
            (0.0, 0.0)
        } else {
            reflector(&a[o * n + o + 1..o * n + n], &mut ws.vn[..m - 1])
        };
        // remaining columns: rank-2 update fused with pₙ = A₂₂' vₙ
        let pn = &mut ws.p[..m - 1];
        // p is consumed (u holds what is needed): reuse its storage for pₙ
        pn.fill(0.0);
        for j in 1..m {
            let (uj, vj) = (u[j], v[j]);
            let vnj = if last { 0.0 } else { ws.vn[j - 1] };
            let col = &mut a[(o + j) * n + o..(o + j) * n + n];
            col[0] -= v[0] * uj + u[0] * vj;
            for (((x, vi), ui), pi) in col[1..]
                .iter_mut()
                .zip(&v[1..])
                .zip(&u[1..])
                .zip(pn.iter_mut())
            {
                *x -= vi * uj + ui * vj;
                *pi += *x * vnj;
            }
        }
        if !last {
            for pi in pn.iter_mut() {
                *pi *= tn;
            }
            ws.tau[o] = tn;
            ws.e[o] = beta;
            ws.v[..m - 1].copy_from_slice(&ws.vn[..m - 1]);
        }
    }
    if n >= 2 {
        ws.d[n - 2] = a[(n - 2) * n + n - 2];
        ws.e[n - 2] = a[(n - 2) * n + n - 1];
    }
    if n >= 1 {
        ws.d[n - 1] = a[(n - 1) * n + n - 1];
        ws.e[n - 1] = 0.0;
    }
    leading_rows_of_q(a, n, &ws.tau, &mut ws.w);
}

/// Why the tridiagonal QL iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct NoConvergence;

/// `A += H k Hᵀ` on the lower triangle of the n × n column-major `a`; `h`, `hk` n × 3.
fn add_congruence_lower(a: &mut [f64], n: usize, h: &[f64], k: &Matrix3<f64>, hk: &mut [f64]) {
    for c in 0..3 {
        for i in 0..n {
            hk[c * n + i] = h[i] * k[(0, c)] + h[n + i] * k[(1, c)] + h[2 * n + i] * k[(2, c)];
        }
    }
    for j in 0..n {
        let (h0, h1, h2) = (h[j], h[n + j], h[2 * n + j]);
        if h0 == 0.0 && h1 == 0.0 && h2 == 0.0 {
            continue;
        }
        let col = &mut a[j * n + j..j * n + n];
        let (k0, k1, k2) = (&hk[j..n], &hk[n + j..2 * n], &hk[2 * n + j..3 * n]);
        for (i, x) in col.iter_mut().enumerate() {
            *x += k0[i] * h0 + k1[i] * h1 + k2[i] * h2;
        }
    }
}

/// Dot product with four partial sums (vectorisable; the order is fixed, so the result
/// is deterministic).
#[inline(always)]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let tail: f64 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// The leading six rows of `Q = H_0 ⋯ H_{n−3}` (6 × n, column-major), applying the
/// reflectors stored by [`tridiagonalize_lower`] to `[I₆ 0]` from the right.
#[inline(always)]
fn leading_rows_of_q(a: &[f64], n: usize, tau: &[f64], w: &mut [f64]) {
    w.fill(0.0);
    for r in 0..6.min(n) {
        w[6 * r + r] = 1.0;
    }
    for k in 0..n.saturating_sub(2) {
        if tau[k] == 0.0 {
            continue;
        }
        let o = k + 1;
        let v = &a[k * n + o..k * n + n];
        // s = W[:, o..] v
        let mut s = [0.0; 6];
        for (j, vj) in v.iter().enumerate() {
            let col = &w[6 * (o + j)..6 * (o + j) + 6];
            for r in 0..6 {
                s[r] += col[r] * vj;
            }
        }
        for x in &mut s {
            *x *= tau[k];
        }
        for (j, vj) in v.iter().enumerate() {
            let col = &mut w[6 * (o + j)..6 * (o + j) + 6];
            for r in 0..6 {
                col[r] -= s[r] * vj;
            }
        }
    }
}

/// Implicit QL with Wilkinson shifts on the symmetric tridiagonal `(d, e)` (`e[i]` joins
/// `i` and `i+1`; EISPACK `tql2`): the rotations are applied to the columns of `w`
/// (6 × n), so that column j of `w` becomes `W z_j` for the eigenvector `z_j` of the
/// tridiagonal; `share[j] = ‖w_j‖²`. Eigenvalues converge from the top, index `l` at a
/// time; after `l` has converged, `d[l]` and column `l` of `w` are never touched again.
///
/// With `early_stop`, the iteration stops as soon as the six largest converged shares
/// are decided: the shares of all n modes sum to 6 (`Σ_j ‖y_pj‖² = ‖I₆‖²_F` for the
/// orthonormal eigenvectors), so every unconverged mode has a share below
/// `6 − Σ converged`; once that is below the sixth largest converged share (by a 1e-9
/// margin for round-off), no unconverged mode can be among the six. Returns the number
/// of converged leading indices (n without early stop).
fn tridiagonal_ql(
    d: &mut [f64],
    e: &mut [f64],
    w: &mut [f64],
    share: &mut [f64],
    early_stop: bool,
) -> Result<usize, NoConvergence> {
    let n = d.len();
    let mut top6 = [f64::NEG_INFINITY; 6]; // descending
    let mut converged = 0.0;
    for l in 0..n {
        let mut iter = 0;
        loop {
            let mut m = l;
            while m + 1 < n {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            iter += 1;
            if iter > 60 {
                return Err(NoConvergence);
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = (g * g + 1.0).sqrt();
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0f64, 1.0f64, 0.0f64);
            let mut i = m;
            let mut underflow = false;
            while i > l {
                i -= 1;
                let f = s * e[i];
                let b = c * e[i];
                r = (f * f + g * g).sqrt();
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                let (lo, hi) = w.split_at_mut(6 * (i + 1));
                let (zi, zi1) = (&mut lo[6 * i..], &mut hi[..6]);
                for k in 0..6 {
                    let f = zi1[k];
                    zi1[k] = s * zi[k] + c * f;
                    zi[k] = c * zi[k] - s * f;
                }
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
        let sl: f64 = w[6 * l..6 * l + 6].iter().map(|x| x * x).sum();
        share[l] = sl;
        if early_stop {
            converged += sl;
            if sl > top6[5] {
                let mut i = 5;
                while i > 0 && top6[i - 1] < sl {
                    top6[i] = top6[i - 1];
                    i -= 1;
                }
                top6[i] = sl;
            }
            if l + 1 >= 6 && top6[5] > 6.0 - converged + 1e-9 {
                return Ok(l + 1);
            }
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::path::Path;

    /// The straightforward selection on the dense reference [`ReducedVehicle::modes`].
    fn powertrain_modes_reference(red: &ReducedVehicle, layout: &MountLayout) -> [f64; 6] {
        let (lam, shares) = red.modes(layout);
        let mut order: Vec<usize> = (0..lam.len()).collect();
        order.sort_by(|&a, &b| shares[b].total_cmp(&shares[a]));
        let mut six: Vec<usize> = order.into_iter().take(6).collect();
        six.sort_unstable();
        std::array::from_fn(|i| lambda_to_hz(lam[six[i]]))
    }

    fn load() -> (Problem, VehicleModel) {
        let p = crate::problem::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml"),
        )
        .unwrap();
        let v = VehicleModel::from_problem(&p).unwrap();
        (p, v)
    }

    /// Random layout around the problem's: positions ±40 mm, rates × 0.3 … 3, axes
    /// turned by up to ±0.5 rad about each axis.
    fn random_layout(base: &MountLayout, rng: &mut ChaCha8Rng) -> MountLayout {
        let mut l = base.clone();
        for m in &mut l.mounts {
            for c in 0..3 {
                m.position[c] += rng.random_range(-0.04..0.04);
                m.rates[c] *= rng.random_range(0.3..3.0);
            }
            let r = Rotation3::from_euler_angles(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
            );
            m.axes = r.matrix() * m.axes;
        }
        l
    }

    #[test]
    fn fast_path_equals_dense_reference() {
        let (p, v) = load();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for variant in [FrameVariant::Flexible, FrameVariant::Rigid] {
            let red =
                ReducedVehicle::with_options(&p, &v, variant, DEFAULT_INTERFACE_MODES).unwrap();
            let mut ws = red.workspace();
            let mut worst: f64 = 0.0;
            for i in 0..40 {
                let layout = if i == 0 {
                    p.layout.clone()
                } else {
                    random_layout(&p.layout, &mut rng)
                };
                let fast = red.powertrain_modes_with(&layout, &mut ws);
                let reference = powertrain_modes_reference(&red, &layout);
                for (a, b) in fast.iter().zip(&reference) {
                    worst = worst.max((a - b).abs() / b);
                }
                // the convenience form is the same computation
                assert_eq!(fast, red.powertrain_modes(&layout));
            }
            // Both paths solve the mass-Cholesky form L⁻¹ K L⁻ᵀ, whose low eigenvalues
            // carry an absolute round-off ≈ ε λ_max each: the bound on their relative
            // difference is ≈ 2 ε λ_max / λ_min (1e-9 is far above it for the flexible
            // frame, 2e-6 for the rigid one at E × 10⁴, λ_max ≈ 2.4e12).
            let (lam, _) = red.modes(&p.layout);
            let bound = 2.0 * f64::EPSILON * lam[lam.len() - 1] / lam[0];
            let tol = 1e-9f64.max(bound);
            eprintln!("{variant:?}: fast vs dense reference {worst:.2e} (tolerance {tol:.1e})");
            assert!(worst < tol, "{variant:?}: {worst:e}");
        }
    }

    /// The tridiagonal QL eigenvalues against faer on a random symmetric matrix, and the
    /// six leading eigenvector rows: ‖row-block‖² per eigenvalue and their sum (= 6).
    #[test]
    fn tridiagonal_ql_matches_faer() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 23;
        let g = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let a = &g + g.transpose();
        let mut ws = ReducedWorkspace::new(n);
        ws.a.copy_from_slice(a.as_slice());
        tridiagonalize(&mut ws);
        assert_eq!(
            tridiagonal_ql(&mut ws.d, &mut ws.e, &mut ws.w, &mut ws.share, false),
            Ok(n)
        );
        let fa = faer::MatRef::from_column_major_slice(a.as_slice(), n, n);
        let evd = fa.self_adjoint_eigen(faer::Side::Lower).unwrap();
        let (s, u) = (evd.S().column_vector(), evd.U());
        let mut total = 0.0;
        for j in 0..n {
            let share = ws.share[j];
            total += share;
            // the same eigenvalue in faer's ascending list (distinct here)
            let i = (0..n)
                .min_by(|&x, &y| (s[x] - ws.d[j]).abs().total_cmp(&(s[y] - ws.d[j]).abs()))
                .unwrap();
            assert!(
                (s[i] - ws.d[j]).abs() < 1e-13 * 8.0,
                "{} vs {}",
                s[i],
                ws.d[j]
            );
            let reference: f64 = (0..6).map(|r| u[(r, i)].powi(2)).sum();
            assert!((share - reference).abs() < 1e-12, "{share} vs {reference}");
        }
        assert!((total - 6.0).abs() < 1e-12);
    }
}
