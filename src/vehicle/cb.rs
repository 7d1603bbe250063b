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
//! needed. The reduced DOFs are ordered `[q_p; η; u_b]` (powertrain, interface modes,
//! boundary): `L⁻¹` is lower triangular, so `H_i` is zero outside the powertrain rows
//! and the rows from its node's first DOF down. [`ReducedVehicle::powertrain_modes_with`]
//! (i) adds the mounts to a copy of `C_r` as `H k Hᵀ = Σ_a σ_a f_a f_aᵀ`,
//! `f_a = √|k_a| H r_a` (`σ_a` the rate's sign), on those rows and columns only and on
//! both triangles (the products `f_a[i] f_a[j]` are the same either side, so `C` is
//! exactly symmetric), in storage padded to a leading dimension `ld` = a multiple of 4
//! and aligned to 64 bytes;
//! (ii) tridiagonalises `C = Q T Qᵀ` by Householder reflections (LAPACK `dsytd2` order),
//! the rank-2 update and the next matrix–vector product fused into one pass over the
//! lower triangle, each stored entry serving the product twice, every column processed
//! from its diagonal row rounded down to a multiple of 4 in whole 4-lane chunks (AVX2 +
//! FMA when the CPU has them, portable arrays with `f64::mul_add` otherwise: the same
//! operations in the same order, the same bits; unit test), two columns per pass,
//! accumulating the six leading rows of `Q` along; (iii) runs implicit QL with
//! Wilkinson shifts on `T` in the root-free form of Pal, Walker and Kahan (LAPACK
//! `dsterf`), whose serial chain from one rotation to the next is one division deep
//! instead of a square root and a division (EISPACK `tql2`, kept as the fallback for a
//! zero intermediate and as the tests' reference), recovering each rotation's `c`, `s`
//! from `c²`, `s²` and tracked signs to apply it to those six rows only, and (iv) stops
//! as soon as the six largest converged shares are decided: all shares sum to 6, so the unconverged
//! modes share at most `6 − Σ converged` (QL converges from the top, where the
//! powertrain rows are, so it stops after eight of 38 eigenvalues here, the fewest that
//! can decide it for this layout's shares). The six modes of largest powertrain share
//! are listed ascending, as in [`super::coupled`]. [`ReducedVehicle::modes`] keeps the
//! plain dense path (assemble `K`, two products, faer's eigensolver with all vectors)
//! as the reference.
//!
//! Accuracy (the mass-Cholesky form): eigenvalues carry an absolute round-off
//! `≈ ε λ_max`, so the low ones a relative `≈ ε λ_max / λ_min`, far larger for the rigid
//! frame at E × 10⁴ than for the flexible one. The unit test bounds the fast path
//! against the reference by `max(1e-9, 2 ε λ_max / λ_min)` (3.7e-6 for the rigid
//! frame); over 40 random layouts they differ by at most 5e-11 (flexible) and 7e-7
//! (rigid), where the `tql2` form differed by 1.4e-10 and 1.2e-6.
//!
//! Measured on `problems/vehicle.toml` (tests/vehicle_stages.rs, benches/vehicle_system.rs):
//! with 8 interface modes (38 DOF) the six powertrain frequencies are within 4.2e-5
//! (flexible frame) and 2.0e-7 (rigid, at the round-off level above) of the full 584-DOF
//! model (4 modes: 8.4e-3, too coarse). One evaluation takes ≈ 17.5 µs on the
//! example's layout (flexible frame; ≈ 17 µs rigid) and ≈ 19.5 µs averaged over 64
//! seeded candidate layouts, where the early stop needs 8–12 eigenvalues (criterion
//! medians, `cargo bench --bench vehicle_system -- reduced_powertrain --warm-up-time 2
//! --measurement-time 8`, two shared cores, ±5 % from run to run; ≈ 110–140 µs with the
//! dense path). The fastest of 60 × 500 runs in a scratch timing loop splits it into
//! ≈ 1.5 µs assembly, 7.2 µs tridiagonalisation (mostly the serial reflector work of
//! its 36 steps: ≈ 80 ns a step already at n = 8) and 7.1 µs QL (≈ 685 rotations in 20 sweeps
//! here, ≈ 31 cycles each against a division chain of ≈ 27; 11 µs with the `tql2`
//! form's square root and division per rotation). Building the
//! reduction takes ≈ 50–90 ms. For the optimizer: build once
//! per frame with [`ReducedVehicle::new`]; per candidate call
//! [`ReducedVehicle::powertrain_modes_with`] with one [`ReducedWorkspace`] per thread
//! (allocation-free; `&self`, so one instance serves a rayon loop), or
//! [`ReducedVehicle::powertrain_modes`], which allocates its workspace per call.

use super::coupled::stage_frame;
use super::eigen::{lambda_to_hz, solve_generalized, EigenOptions};
use super::frame::{add_point_spring, rigid_link, Dof, PointLink};
use super::skyline::dot;
use super::spec::{VehicleError, VehicleModel};
use crate::model::{MountLayout, Problem};
use crate::problem::raw_vehicle::FrameVariant;
use nalgebra::{DMatrix, Matrix6, Vector3};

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
    /// `C_r = L⁻¹ blockdiag(0₆, K_r) L⁻ᵀ`, the layout-independent part of `C`: both
    /// triangles (exactly symmetric), column-major with leading dimension `ld`, zero
    /// padding rows and columns.
    c_r: Vec<f64>,
    n: usize,
    /// `n` rounded up to a multiple of 4 (whole 4-lane chunks in the inner loops).
    ld: usize,
}

/// `n` rounded up to a multiple of 4.
fn padded(n: usize) -> usize {
    n.div_ceil(4) * 4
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
        // reduced coordinates [η; u_b]: the interface modes first, so that column g of
        // the lower-triangular L⁻¹ of a boundary DOF (nonzero from row g down) is short
        // and a mount's update touches only the powertrain rows and those from its
        // node's first DOF down (see `add_mount`)
        let mut t = DMatrix::zeros(ns, nr);
        for (c, &g) in boundary.iter().enumerate() {
            t[(g, nk + c)] = 1.0;
        }
        for (r, &g) in interior.iter().enumerate() {
            for c in 0..nb {
                t[(g, nk + c)] = psi[(r, c)];
            }
            for c in 0..nk {
                t[(g, c)] = fixed.shapes[(r, c)];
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
                        dofs[c] = boundary.iter().position(|&b| b == g).map(|p| 6 + nk + p);
                    }
                }
                Ok((x, dofs))
            })
            .collect::<Result<Vec<_>, VehicleError>>()?;
        let c = &l_inv * &kr_full * l_inv.transpose();
        let ld = padded(n);
        let mut c_r = vec![0.0; ld * ld];
        for j in 0..n {
            for i in 0..n {
                // the lower triangle on both sides: exactly symmetric
                c_r[j * ld + i] = c[(i.max(j), i.min(j))];
            }
        }
        Ok(ReducedVehicle {
            cg: problem.powertrain.cg,
            mp,
            attach,
            k_r: kr_full,
            l_inv,
            c_r,
            n,
            ld,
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
            add_point_spring(&mut k, &engine, &frame, &mt.static_stiffness());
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
        // C = C_r + Σ_mounts Σ_a σ_a f_a f_aᵀ (both triangles), f_a = √|k_a| L⁻¹ G r_a.
        let c = &mut aligned_block(&mut ws.a, self.ld)[..self.ld * self.ld];
        c.copy_from_slice(&self.c_r);
        for (mt, (x, dofs)) in layout.mounts.iter().zip(&self.attach) {
            self.add_mount(mt, x, dofs, &mut ws.f, c);
        }
        tridiagonalize(ws);
        // share of mode j: ‖y_p‖² (see the module docs), y_p = column j of W.
        let ql = tridiagonal_ql_or_rotations(
            (&mut ws.d, &mut ws.e, &mut ws.w),
            &mut ws.share,
            &mut ws.t_copy,
            true,
        );
        let Ok(nc) = ql else {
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

    /// Adds one mount to `C` (`a`, both triangles, leading dimension `ld`):
    /// `C += H k Hᵀ = Σ_a σ_a f_a f_aᵀ` with `k = Σ_a k_a r_a r_aᵀ` (static rates `k_a`
    /// along the local axes `r_a`: rank 3 because each direction has one real rate, as
    /// for any rate model at one fixed frequency), `f_a = √|k_a| L⁻¹ G r_a`,
    /// `σ_a = sign k_a` (rates are non-negative in a validated problem). `G` maps the system DOFs to the mount's
    /// relative displacement, `Δ = B(ρ) q_p − T(d) q_n` with `ρ = p − cg`, `d = p − x_n`,
    /// so `Gᵀ = [B(ρ) | −T(d)]` on the powertrain and attachment DOFs. The products
    /// `f_a[i] (σ_a f_a[j])` are the same for `(i, j)` and `(j, i)`, so `C` stays exactly
    /// symmetric. `L⁻¹ = blockdiag(L_p⁻¹, L_r⁻¹)` is lower triangular, so `f_a` is zero
    /// outside rows `0..6` and `g₀..n` (`g₀` the node's first reduced DOF; the interface
    /// modes come before the boundary DOFs): only those rows and columns are updated,
    /// the rows in whole 4-lane chunks (the extra rows carry `f = 0` and add nothing).
    fn add_mount(
        &self,
        mt: &crate::model::Mount,
        x: &Vector3<f64>,
        dofs: &[Option<usize>; 6],
        f: &mut [f64],
        a: &mut [f64],
    ) {
        let (n, ld) = (self.n, self.ld);
        let b = rigid_link(&(mt.position - self.cg));
        let t = rigid_link(&(mt.position - x));
        let g0 = dofs.iter().flatten().min().copied().unwrap_or(n);
        let li = self.l_inv.as_slice();
        f.fill(0.0);
        let mut sign = [1.0f64; 3];
        for (ax, fa) in f.chunks_exact_mut(ld).enumerate() {
            let r = mt.axes.column(ax);
            let k = mt.rate.static_rate(ax);
            sign[ax] = if k < 0.0 { -1.0 } else { 1.0 };
            let sk = k.abs().sqrt();
            // powertrain: rᵀ B(ρ) on L_p⁻¹'s columns (rows c..6)
            for c in 0..6 {
                let g = sk * (r[0] * b[(0, c)] + r[1] * b[(1, c)] + r[2] * b[(2, c)]);
                if g != 0.0 {
                    for (fi, li) in fa[c..6].iter_mut().zip(&li[c * n + c..c * n + 6]) {
                        *fi += li * g;
                    }
                }
            }
            // attachment node: −rᵀ T(d) on L_r⁻¹'s columns (rows col..n)
            for (c, dof) in dofs.iter().enumerate() {
                if let Some(col) = *dof {
                    let g = -sk * (r[0] * t[(0, c)] + r[1] * t[(1, c)] + r[2] * t[(2, c)]);
                    if g != 0.0 {
                        let l = &li[col * n + col..col * n + n];
                        for (fi, li) in fa[col..n].iter_mut().zip(l) {
                            *fi += li * g;
                        }
                    }
                }
            }
        }
        // row ranges in whole chunks covering 0..6 and g₀..n
        let s2 = g0 & !3;
        let segs: [(usize, usize); 2] = if s2 <= 8 || ld < 8 {
            [(0, ld), (0, 0)]
        } else {
            [(0, 8), (s2, ld)]
        };
        rank3_update(a, f, (ld, n, g0), sign, segs);
    }
}

/// The mount update of [`ReducedVehicle::add_mount`]: `C += Σ_a σ_a f_a f_aᵀ` on the
/// columns `0..6` and `g₀..n`, the rows in `segs` (`dims = (ld, n, g₀)`). The same
/// IEEE operations on every CPU (unfused, in the same order: the same bits), compiled
/// for AVX2 where the CPU has it so that the loop runs on 4 lanes instead of 2.
fn rank3_update(
    a: &mut [f64],
    f: &[f64],
    dims: (usize, usize, usize),
    sign: [f64; 3],
    segs: [(usize, usize); 2],
) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2_fma() {
        // SAFETY: AVX2 and FMA were detected on this CPU.
        unsafe { rank3_update_avx2(a, f, dims, sign, segs) };
        return;
    }
    rank3_update_impl(a, f, dims, sign, segs);
}

/// [`rank3_update`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rank3_update_avx2(
    a: &mut [f64],
    f: &[f64],
    dims: (usize, usize, usize),
    sign: [f64; 3],
    segs: [(usize, usize); 2],
) {
    rank3_update_impl(a, f, dims, sign, segs);
}

#[inline(always)]
fn rank3_update_impl(
    a: &mut [f64],
    f: &[f64],
    (ld, n, g0): (usize, usize, usize),
    sign: [f64; 3],
    segs: [(usize, usize); 2],
) {
    let (f0, rest) = f.split_at(ld);
    let (f1, f2) = rest.split_at(ld);
    for j in (0..6.min(n)).chain(g0..n) {
        let (h0, h1, h2) = (sign[0] * f0[j], sign[1] * f1[j], sign[2] * f2[j]);
        let col = &mut a[j * ld..j * ld + ld];
        for &(lo, hi) in &segs {
            for (((x, a0), a1), a2) in col[lo..hi]
                .iter_mut()
                .zip(&f0[lo..hi])
                .zip(&f1[lo..hi])
                .zip(&f2[lo..hi])
            {
                *x += a0 * h0 + a1 * h1 + a2 * h2;
            }
        }
    }
}

/// Caller-owned scratch of [`ReducedVehicle::powertrain_modes_with`]: one per thread
/// (the model itself is shared by `&`). Sized by [`ReducedVehicle::workspace`].
#[derive(Debug, Clone)]
pub struct ReducedWorkspace {
    n: usize,
    /// Leading dimension of `a` (n rounded up to a multiple of 4).
    ld: usize,
    /// `C` (ld × ld, column-major, both triangles, zero padding), then the Householder
    /// vectors (v_k in column k); followed, in the same allocation, by the
    /// tridiagonalisation's vectors, each of length ld, indexed by row of `C`, zero
    /// outside the active rows: the current Householder vector `v`, `u` of the rank-2
    /// update, the next Householder vector `vₙ`, `pₙ = τ A₂₂ vₙ`, the columns' own terms
    /// of `pₙ`, then the leading six rows of `Q` (6 × ld, row-major). One allocation
    /// keeps their relative offsets fixed (no chance 4 KiB aliasing between them).
    /// Used from its first 64-byte boundary on ([`aligned_block`]).
    a: Vec<f64>,
    /// `f_a` of one mount (3 columns of length ld).
    f: Vec<f64>,
    /// Tridiagonal: diagonal, subdiagonal; Householder scalars.
    d: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<f64>,
    /// Leading six rows of the eigenvectors (6 × n, column-major).
    w: Vec<f64>,
    share: Vec<f64>,
    order: Vec<usize>,
    /// `(d, e, w)` as the tridiagonalisation left them, for the fallback QL.
    t_copy: (Vec<f64>, Vec<f64>, Vec<f64>),
}

impl ReducedWorkspace {
    /// Workspace for a reduced model of `n` DOFs ([`ReducedVehicle::size`]).
    pub fn new(n: usize) -> Self {
        let ld = padded(n);
        ReducedWorkspace {
            n,
            ld,
            a: vec![0.0; ld * ld + 11 * ld + 7],
            f: vec![0.0; 3 * ld],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![0.0; n],
            w: vec![0.0; 6 * n],
            share: vec![0.0; n],
            order: Vec::with_capacity(n),
            t_copy: (vec![0.0; n], vec![0.0; n], vec![0.0; 6 * n]),
        }
    }
}

/// The part of `a` (the workspace's `a`) from its first 64-byte boundary on, of length
/// `ld² + 11 ld` (`a` has 7 more elements). With `ld` a multiple of 4 every 4-lane
/// chunk of the tridiagonalisation is then 32-byte aligned and never straddles a cache
/// line: with the allocator's 16-byte alignment, half of the runs had every other load
/// split, and the same n = 38 tridiagonalisation took 9–12 µs instead of 7.5 µs.
fn aligned_block(a: &mut [f64], ld: usize) -> &mut [f64] {
    let off = match a.as_ptr().align_offset(64) {
        o if o < 8 => o,
        _ => 0,
    };
    &mut a[off..off + ld * ld + 11 * ld]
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

/// Householder tridiagonalisation of the symmetric `ws.a` (n × n in a column-major
/// ld × ld array, both triangles given, zero padding): `A = Q T Qᵀ`,
/// `Q = H_0 ⋯ H_{n−3}`, `H_k = I − τ_k v_k v_kᵀ` acting on indices `k+1 ..` (LAPACK
/// `dsytd2` lower, unblocked), with the rank-2 update of step k and the matrix–vector
/// product `A₂₂ v_{k+1}` of step k+1 fused into one pass over the trailing lower
/// triangle. On return `ws.d`, `ws.e` hold `T` (`e[n−1] = 0`), `v_k` is in
/// `a[k+1.., k]`, `τ_k` in `ws.tau`, and `ws.w` holds the leading six rows of `Q`
/// (6 × n).
///
/// The inner loops run on whole 4-lane chunks ([`Lanes`]: AVX2 + FMA registers when the
/// CPU has them, plain arrays otherwise, the same operations in the same order, fused
/// multiply–adds as `f64::mul_add`, so both give the same numbers). FMA serves the
/// accumulations only: the update `x − (v_i u_j + u_i v_j)` keeps its two rounded
/// products, which are the same for `(i, j)` and `(j, i)`. Column `j` is processed from
/// row `j` rounded down to a multiple of 4 to `ld`: its first chunk holds up to three
/// entries above the diagonal, which are updated along (they stay equal to their
/// mirror images below the diagonal);
/// rows above the active part carry `v = u = 0`, so `x −= v_i u_j + u_i v_j` leaves
/// them unchanged, exactly.
fn tridiagonalize(ws: &mut ReducedWorkspace) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2_fma() {
        // SAFETY: AVX2 and FMA were detected on this CPU.
        unsafe { tridiagonalize_avx2(ws) };
        return;
    }
    tridiagonalize_impl::<[f64; 4]>(ws);
}

/// Whether this CPU has AVX2 and FMA (detected once).
#[cfg(target_arch = "x86_64")]
fn has_avx2_fma() -> bool {
    use std::sync::OnceLock;
    static AVX2_FMA: OnceLock<bool> = OnceLock::new();
    *AVX2_FMA.get_or_init(|| is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"))
}

/// [`tridiagonalize_impl`] on AVX2 registers with FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tridiagonalize_avx2(ws: &mut ReducedWorkspace) {
    tridiagonalize_impl::<avx2::F64x4>(ws);
}

/// Four f64 lanes: element-wise IEEE operations only (the fused multiply–add rounded
/// once), so that every implementation gives the same bits.
trait Lanes: Copy {
    /// Lanes `x[0..4]`.
    fn load(x: &[f64]) -> Self;
    /// Writes the lanes to `x[0..4]`.
    fn store(self, x: &mut [f64]);
    fn splat(v: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// `self · a + b`, rounded once (fused multiply–add; `f64::mul_add` in the portable
    /// lanes, the same bits).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `(l0 + l1) + (l2 + l3)`.
    fn sum(self) -> f64;
    /// Lanes `*x.add(0..4)`.
    ///
    /// # Safety
    /// `x` valid for reading four f64.
    unsafe fn load_ptr(x: *const f64) -> Self;
    /// Writes the lanes to `*x.add(0..4)`.
    ///
    /// # Safety
    /// `x` valid for writing four f64.
    unsafe fn store_ptr(self, x: *mut f64);
}

impl Lanes for [f64; 4] {
    #[inline(always)]
    fn load(x: &[f64]) -> Self {
        [x[0], x[1], x[2], x[3]]
    }
    #[inline(always)]
    fn store(self, x: &mut [f64]) {
        x[..4].copy_from_slice(&self);
    }
    #[inline(always)]
    fn splat(v: f64) -> Self {
        [v; 4]
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] + o[l])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] - o[l])
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] * o[l])
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        std::array::from_fn(|l| self[l].mul_add(a[l], b[l]))
    }
    #[inline(always)]
    fn sum(self) -> f64 {
        (self[0] + self[1]) + (self[2] + self[3])
    }
    #[inline(always)]
    unsafe fn load_ptr(x: *const f64) -> Self {
        // SAFETY: the caller's contract.
        unsafe { [*x, *x.add(1), *x.add(2), *x.add(3)] }
    }
    #[inline(always)]
    unsafe fn store_ptr(self, x: *mut f64) {
        for (l, v) in self.into_iter().enumerate() {
            // SAFETY: the caller's contract.
            unsafe { *x.add(l) = v };
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! [`super::Lanes`] on an AVX2 register (only used from `#[target_feature(enable =
    //! "avx2,fma")]` code, after detection).
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(super) struct F64x4(__m256d);

    impl super::Lanes for F64x4 {
        #[inline(always)]
        fn load(x: &[f64]) -> Self {
            let x = &x[..4];
            // SAFETY: 4 readable f64 (checked above); AVX2 is enabled in every caller.
            F64x4(unsafe { _mm256_loadu_pd(x.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, x: &mut [f64]) {
            let x = &mut x[..4];
            // SAFETY: 4 writable f64 (checked above).
            unsafe { _mm256_storeu_pd(x.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn splat(v: f64) -> Self {
            // SAFETY: AVX is enabled in every caller.
            F64x4(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            // SAFETY: as above.
            F64x4(unsafe { _mm256_add_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            // SAFETY: as above.
            F64x4(unsafe { _mm256_sub_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            // SAFETY: as above.
            F64x4(unsafe { _mm256_mul_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn mul_add(self, a: Self, b: Self) -> Self {
            // SAFETY: FMA is enabled in every caller.
            F64x4(unsafe { _mm256_fmadd_pd(self.0, a.0, b.0) })
        }
        #[inline(always)]
        fn sum(self) -> f64 {
            let mut l = [0.0; 4];
            self.store(&mut l);
            (l[0] + l[1]) + (l[2] + l[3])
        }
        #[inline(always)]
        unsafe fn load_ptr(x: *const f64) -> Self {
            // SAFETY: the caller's contract.
            F64x4(unsafe { _mm256_loadu_pd(x) })
        }
        #[inline(always)]
        unsafe fn store_ptr(self, x: *mut f64) {
            // SAFETY: the caller's contract.
            unsafe { _mm256_storeu_pd(x, self.0) }
        }
    }
}

/// `Σ x_i y_i` over whole chunks (lengths a multiple of 4), eight partial sums (two
/// registers, the even and the odd chunks: half the serial chain of fused adds).
#[inline(always)]
fn dot4<L: Lanes>(x: &[f64], y: &[f64]) -> f64 {
    let (mut even, mut odd) = (L::splat(0.0), L::splat(0.0));
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    if let (Some(a), Some(b)) = (xc.remainder().get(..4), yc.remainder().get(..4)) {
        even = L::load(a).mul(L::load(b));
    }
    for (a, b) in xc.zip(yc) {
        even = L::load(a).mul_add(L::load(b), even);
        odd = L::load(&a[4..]).mul_add(L::load(&b[4..]), odd);
    }
    even.add(odd).sum()
}

/// `y += α x` over whole chunks.
#[inline(always)]
fn axpy4<L: Lanes>(y: &mut [f64], alpha: f64, x: &[f64]) {
    let al = L::splat(alpha);
    for (a, b) in y.chunks_exact_mut(4).zip(x.chunks_exact(4)) {
        L::load(b).mul_add(al, L::load(a)).store(a);
    }
}

#[inline(always)]
fn tridiagonalize_impl<L: Lanes>(ws: &mut ReducedWorkspace) {
    let (n, ld) = (ws.n, ws.ld);
    // the matrix and the vectors in one allocation (fixed relative offsets: no
    // chance 4 KiB aliasing between a vector and another, see ReducedWorkspace::a)
    let (a, vecs) = aligned_block(&mut ws.a, ld).split_at_mut(ld * ld);
    let (mut vb, vecs) = vecs.split_at_mut(ld);
    let (ub, vecs) = vecs.split_at_mut(ld);
    let (mut vnb, vecs) = vecs.split_at_mut(ld);
    let (pb, vecs) = vecs.split_at_mut(ld);
    let (ptb, wrb) = vecs.split_at_mut(ld);
    ws.tau.fill(0.0);
    vb.fill(0.0);
    pb.fill(0.0);
    ub.fill(0.0);
    vnb.fill(0.0);
    if n >= 3 {
        // step 0's reflector and p = τ A₂₂ v (full columns; row 0 of it discarded)
        let (t, beta) = reflector(&a[1..n], &mut vb[1..n]);
        ws.tau[0] = t;
        ws.e[0] = beta;
        for j in 1..n {
            axpy4::<L>(pb, vb[j], &a[j * ld..j * ld + ld]);
        }
        pb[0] = 0.0;
        for pi in pb.iter_mut() {
            *pi *= t;
        }
    }
    wrb.fill(0.0);
    for r in 0..6.min(n) {
        wrb[r * ld + r] = 1.0;
    }
    for k in 0..n.saturating_sub(2) {
        let o = k + 1;
        let s0 = o & !3;
        let t = ws.tau[k];
        // the six leading rows of Q: W ← W H_k (six independent chains that fill the
        // gaps of this step's serial part)
        if t != 0.0 {
            let v = &vb[s0..ld];
            for row in wrb.chunks_exact_mut(ld) {
                let row = &mut row[s0..];
                let s = t * dot4::<L>(row, v);
                axpy4::<L>(row, -s, v);
            }
        }
        // u = p − (τ/2)(pᵀv) v: A₂₂ ← A₂₂ − v uᵀ − u vᵀ
        {
            let (v, p, u) = (&vb[s0..ld], &pb[s0..ld], &mut ub[s0..ld]);
            let c = L::splat(-0.5 * t * dot4::<L>(p, v));
            for ((ui, pi), vi) in u
                .chunks_exact_mut(4)
                .zip(p.chunks_exact(4))
                .zip(v.chunks_exact(4))
            {
                c.mul_add(L::load(vi), L::load(pi)).store(ui);
            }
        }
        // d_k, then v_k into column k (rows s0..o of it are no longer needed)
        ws.d[k] = a[k * ld + k];
        a[k * ld + s0..k * ld + ld].copy_from_slice(&vb[s0..ld]);
        let (v, u) = (&vb[s0..ld], &ub[s0..ld]);
        // column o (first of A₂₂)
        {
            let (u0, v0) = (L::splat(u[o - s0]), L::splat(v[o - s0]));
            let col = &mut a[o * ld + s0..o * ld + ld];
            for ((x, vi), ui) in col
                .chunks_exact_mut(4)
                .zip(v.chunks_exact(4))
                .zip(u.chunks_exact(4))
            {
                let upd = L::load(vi).mul(u0).add(L::load(ui).mul(v0));
                L::load(x).sub(upd).store(x);
            }
        }
        let last = k + 2 == n - 1; // no next reflector (only T's last 2 × 2 remains)
        vnb[s0..o + 1].fill(0.0); // (it held v_{k−1})
        let (tn, beta) = if last {
            vnb.fill(0.0);
            (0.0, 0.0)
        } else {
            reflector(&a[o * ld + o + 1..o * ld + n], &mut vnb[o + 1..n])
        };
        // remaining columns: rank-2 update fused with pₙ = A₂₂' vₙ (p is consumed, u
        // holds what is needed: p's storage takes pₙ), on the lower triangle (column j
        // from its first chunk, see above). Each stored entry serves the product
        // twice: pₙ[i] += x_ij vₙ_j over all the column's rows, and pₙ[j] += x_ij vₙ_i
        // over the rows from its second chunk on (below every row of the first), so
        // that each pair (i, j) is counted once.
        let pn = &mut pb[s0..ld];
        pn.fill(0.0);
        // the columns' own terms Σ_i x_ij vₙ_i go to a separate array, added at the end
        // of the step: a 4-wide load cannot be forwarded from a scalar store into the
        // same chunk (here the difference was within the measurement noise)
        let pt = &mut ptb[s0..ld];
        pt.fill(0.0);
        let vn = &vnb[s0..ld];
        let (vp, up, vnp, pnp) = (v.as_ptr(), u.as_ptr(), vn.as_ptr(), pn.as_mut_ptr());
        // columns two at a time when they start at the same chunk (one pass over v, u,
        // vₙ, pₙ for both; the same operations in the same order as one at a time)
        let mut j = o + 1;
        while j < n {
            let cj = (j & !3) - s0;
            let pair = j + 1 < n && (j + 1) & 3 != 0;
            let width = if pair { 2 } else { 1 };
            let cols = &mut a[j * ld..(j + width) * ld];
            let (c1, c2) = cols.split_at_mut(ld);
            let x1 = &mut c1[s0 + cj..];
            let len = x1.len();
            // v, u, vₙ, pₙ (length ld − s0) from cj on have the column's length
            assert!(cj + len == v.len() && len >= 4 && (!pair || c2.len() == ld));
            let coef = |j: usize| {
                (
                    L::splat(u[j - s0]),
                    L::splat(v[j - s0]),
                    L::splat(vn[j - s0]),
                )
            };
            // SAFETY: every pointer is valid for len f64 from offset cj (checked above;
            // the vectors have length ld − s0, the second column is ld long), and the
            // written buffers (the columns, pₙ) do not overlap the others.
            unsafe {
                if pair {
                    let (a1, a2) = fused_columns2::<L>(
                        [x1.as_mut_ptr(), c2[s0 + cj..].as_mut_ptr()],
                        [vp.add(cj), up.add(cj), vnp.add(cj)],
                        pnp.add(cj),
                        len / 4,
                        [coef(j), coef(j + 1)],
                    );
                    pt[j - s0] = a1;
                    pt[j + 1 - s0] = a2;
                } else {
                    let (uj, vj, vnj) = coef(j);
                    pt[j - s0] = fused_column::<L>(
                        x1.as_mut_ptr(),
                        vp.add(cj),
                        up.add(cj),
                        vnp.add(cj),
                        pnp.add(cj),
                        len / 4,
                        uj,
                        vj,
                        vnj,
                    );
                }
            }
            j += width;
        }
        for (a, b) in pn.chunks_exact_mut(4).zip(pt.chunks_exact(4)) {
            L::load(a).add(L::load(b)).store(a);
        }
        // rows above A₂₂' (up to o) are not part of the product
        pn[..o + 1 - s0].fill(0.0);
        if !last {
            for pi in pn.iter_mut() {
                *pi *= tn;
            }
            ws.tau[o] = tn;
            ws.e[o] = beta;
            std::mem::swap(&mut vb, &mut vnb);
        }
    }
    if n >= 2 {
        ws.d[n - 2] = a[(n - 2) * ld + n - 2];
        ws.e[n - 2] = a[(n - 2) * ld + n - 1];
    }
    if n >= 1 {
        ws.d[n - 1] = a[(n - 1) * ld + n - 1];
        ws.e[n - 1] = 0.0;
    }
    for j in 0..n {
        for r in 0..6 {
            ws.w[6 * j + r] = wrb[r * ld + j];
        }
    }
}

/// One column of the fused pass of [`tridiagonalize_impl`] over `nc` chunks:
/// `x ← x − (v u_j + u v_j)`, `p += x vₙ_j` on all of them, and returns `Σ x_i vₙ_i`
/// over the chunks after the first.
///
/// # Safety
/// `x`, `v`, `u`, `vn`, `p` valid for `4 nc` f64 (`nc ≥ 1`); `x` and `p` do not overlap
/// each other or the rest.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn fused_column<L: Lanes>(
    x: *mut f64,
    v: *const f64,
    u: *const f64,
    vn: *const f64,
    p: *mut f64,
    nc: usize,
    uj: L,
    vj: L,
    vnj: L,
) -> f64 {
    // SAFETY (all blocks): offsets below 4 nc, the caller's contract.
    let x0 = unsafe { L::load_ptr(x) }.sub(
        unsafe { L::load_ptr(v) }
            .mul(uj)
            .add(unsafe { L::load_ptr(u) }.mul(vj)),
    );
    unsafe { x0.store_ptr(x) };
    unsafe { x0.mul_add(vnj, L::load_ptr(p)).store_ptr(p) };
    let mut acc = L::splat(0.0);
    for c in 1..nc {
        let o = 4 * c;
        unsafe {
            let xc = L::load_ptr(x.add(o)).sub(
                L::load_ptr(v.add(o))
                    .mul(uj)
                    .add(L::load_ptr(u.add(o)).mul(vj)),
            );
            xc.store_ptr(x.add(o));
            xc.mul_add(vnj, L::load_ptr(p.add(o))).store_ptr(p.add(o));
            acc = xc.mul_add(L::load_ptr(vn.add(o)), acc);
        }
    }
    acc.sum()
}

/// [`fused_column`] on two adjacent columns `x[0]`, `x[1]` with the same rows, sharing
/// the loads of `vuw = [v, u, vₙ]` and `p`; `p` receives column 1's term, then column
/// 2's, as two single passes would do. `c[i] = (u_j, v_j, vₙ_j)` of column i.
///
/// # Safety
/// As [`fused_column`], for both columns.
#[inline(always)]
unsafe fn fused_columns2<L: Lanes>(
    x: [*mut f64; 2],
    vuw: [*const f64; 3],
    p: *mut f64,
    nc: usize,
    c: [(L, L, L); 2],
) -> (f64, f64) {
    let [v, u, vn] = vuw;
    let [(u1, v1, w1), (u2, v2, w2)] = c;
    // SAFETY (all blocks): offsets below 4 nc, the caller's contract.
    unsafe {
        let (vc, uc) = (L::load_ptr(v), L::load_ptr(u));
        let y1 = L::load_ptr(x[0]).sub(vc.mul(u1).add(uc.mul(v1)));
        let y2 = L::load_ptr(x[1]).sub(vc.mul(u2).add(uc.mul(v2)));
        y1.store_ptr(x[0]);
        y2.store_ptr(x[1]);
        y2.mul_add(w2, y1.mul_add(w1, L::load_ptr(p))).store_ptr(p);
    }
    let (mut acc1, mut acc2) = (L::splat(0.0), L::splat(0.0));
    for k in 1..nc {
        let o = 4 * k;
        unsafe {
            let (vc, uc, wc) = (
                L::load_ptr(v.add(o)),
                L::load_ptr(u.add(o)),
                L::load_ptr(vn.add(o)),
            );
            let y1 = L::load_ptr(x[0].add(o)).sub(vc.mul(u1).add(uc.mul(v1)));
            let y2 = L::load_ptr(x[1].add(o)).sub(vc.mul(u2).add(uc.mul(v2)));
            y1.store_ptr(x[0].add(o));
            y2.store_ptr(x[1].add(o));
            y2.mul_add(w2, y1.mul_add(w1, L::load_ptr(p.add(o))))
                .store_ptr(p.add(o));
            acc1 = y1.mul_add(wc, acc1);
            acc2 = y2.mul_add(wc, acc2);
        }
    }
    (acc1.sum(), acc2.sum())
}

/// Why the tridiagonal QL iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct NoConvergence;

/// The early stop shared by both QL variants: the shares of all n modes sum to 6
/// (`Σ_j ‖y_pj‖² = ‖I₆‖²_F` for the orthonormal eigenvectors), so every unconverged mode
/// has a share below `6 − Σ converged`; once that is below the sixth largest converged
/// share (by a 1e-9 margin for round-off), no unconverged mode can be among the six.
struct SixLargest {
    /// The six largest converged shares, descending.
    top6: [f64; 6],
    converged: f64,
}

impl SixLargest {
    fn new() -> Self {
        SixLargest {
            top6: [f64::NEG_INFINITY; 6],
            converged: 0.0,
        }
    }

    /// Records the share of the `count`-th converged mode; true once the six modes of
    /// largest share are decided.
    fn decided(&mut self, count: usize, share: f64) -> bool {
        self.converged += share;
        let top6 = &mut self.top6;
        if share > top6[5] {
            let mut i = 5;
            while i > 0 && top6[i - 1] < share {
                top6[i] = top6[i - 1];
                i -= 1;
            }
            top6[i] = share;
        }
        count >= 6 && top6[5] > 6.0 - self.converged + 1e-9
    }
}

/// Implicit QL with Wilkinson shifts on the symmetric tridiagonal `(d, e)` (`e[i]` joins
/// `i` and `i+1`), in the root-free form of Pal, Walker and Kahan (LAPACK `dsterf`),
/// with the rotations recovered for the six rows of `w` (6 × n): column j of `w`
/// becomes `W z_j` for the eigenvector `z_j` of the tridiagonal, `share[j] = ‖w_j‖²`.
/// Eigenvalues converge from the top, index `l` at a time; after `l` has converged,
/// `d[l]` and column `l` of `w` are never touched again. `e` is overwritten (with the
/// squares of the scaled off-diagonals).
///
/// Why root-free: the rotation form ([`tridiagonal_ql_rotations`], EISPACK `tql2`) has a
/// square root and a division on the serial chain from one rotation to the next
/// (≈ 55 cycles); here the chain is `N = P(α − σ) − e²γ`, `γ' = N / R`,
/// `P' = N² / (R P)` with `R = P + e²` (one division deep, ≈ 22 cycles), which is
/// `dsterf`'s `γ' = C(α − σ) − Sγ`, `P' = γ'²/C` with `C = P/R`, `S = e²/R` multiplied
/// out. The rotation of each step has `c² = C`, `s² = S` (the same rotations as
/// `tql2`'s, in exact arithmetic); their square roots are off the chain. Signs: with
/// every `e_i ≥ 0` (made so at the start by the similarity `S T S`, `S = diag(±1)`,
/// which changes the sign of columns of `w`), `s_i ≥ 0` except at the sweep's last
/// step, where it takes the sign of `e_l` (the only off-diagonal a sweep can leave
/// negative, tracked), and `sign c_i = sign γ_i · sign c_{i+1}` (`c = 1` before the
/// first step); the new `e_l` has sign `sign γ · sign c_l · sign e_l`. `(d, e)` are
/// scaled by a power of two (exact) so that `max |d|, |e| < 1`, which keeps the
/// products (up to the sixth power of an eigenvalue) in range.
///
/// With `early_stop`, stops as soon as the six largest converged shares are decided
/// ([`SixLargest`]). Returns the number of converged leading indices (n without early
/// stop), or `NoConvergence` after 60 sweeps on one index or on a zero or non-finite
/// intermediate (`γ = 0` makes the sign of the rotations undefined): the caller then
/// runs [`tridiagonal_ql_rotations`] on the original `(d, e, w)`.
fn tridiagonal_ql(
    d: &mut [f64],
    e: &mut [f64],
    w: &mut [f64],
    share: &mut [f64],
    early_stop: bool,
) -> Result<usize, NoConvergence> {
    let n = d.len();
    if n == 0 {
        return Ok(0);
    }
    let amax = d
        .iter()
        .chain(&e[..n - 1])
        .fold(0.0f64, |a, x| a.max(x.abs()));
    if !amax.is_finite() {
        return Err(NoConvergence);
    }
    // 2^-k with 2^(k-1) ≤ amax < 2^k (no scaling for zero or subnormal amax)
    let k = ((amax.to_bits() >> 52) & 0x7ff) as i64 - 1022;
    let scale = if amax > 0.0 && (-1020..=1020).contains(&k) {
        f64::from_bits(((1023 - k) as u64) << 52)
    } else {
        1.0
    };
    let mut negative = false;
    for k in 0..n - 1 {
        negative ^= e[k] < 0.0;
        if negative {
            for x in &mut w[6 * (k + 1)..6 * (k + 1) + 6] {
                *x = -*x;
            }
        }
    }
    for x in d.iter_mut() {
        *x *= scale;
    }
    for x in e.iter_mut() {
        let y = *x * scale;
        *x = y * y;
    }
    e[n - 1] = 0.0;
    let mut six = SixLargest::new();
    let mut done = n;
    for l in 0..n {
        let mut iter = 0;
        let mut el_sign = 1.0f64;
        loop {
            let m = split_below(d, e, l, true);
            if m == l {
                break;
            }
            iter += 1;
            if iter > 60 {
                return Err(NoConvergence);
            }
            // Wilkinson shift from the leading 2 × 2 (independent of the sign of e_l)
            let rte = e[l].sqrt();
            let g = (d[l + 1] - d[l]) / (2.0 * rte);
            let r = (g * g + 1.0).sqrt();
            let sigma = d[l] - rte / (g + r.copysign(g));
            let mut gamma = d[m] - sigma;
            let mut p = gamma * gamma;
            let mut s2 = 0.0f64;
            let mut c_sign = 1.0f64;
            for i in (l..m).rev() {
                let bb = e[i];
                let r = p + bb;
                // e_{i+1}² = S_{i+1} R_i (writes e_m² = 0 on the first step, as tql2)
                e[i + 1] = s2 * r;
                let alpha = d[i];
                let num = p * (alpha - sigma) - bb * gamma;
                let gamma_next = num / r;
                let p_next = num * num / (r * p);
                d[i + 1] = gamma + (alpha - gamma_next);
                // the rotation (off the chain)
                let ir = 1.0 / r;
                s2 = bb * ir;
                c_sign = if gamma < 0.0 { -c_sign } else { c_sign };
                let c = (p * ir).sqrt() * c_sign;
                let s = if i == l {
                    s2.sqrt() * el_sign
                } else {
                    s2.sqrt()
                };
                rotate_rows(w, i, c, s);
                p = p_next;
                gamma = gamma_next;
            }
            if !(p.is_finite() && gamma.is_finite()) {
                return Err(NoConvergence);
            }
            e[l] = s2 * p;
            d[l] = sigma + gamma;
            el_sign *= if gamma < 0.0 { -c_sign } else { c_sign };
        }
        let sl: f64 = w[6 * l..6 * l + 6].iter().map(|x| x * x).sum();
        share[l] = sl;
        if early_stop && six.decided(l + 1, sl) {
            done = l + 1;
            break;
        }
    }
    let unscale = 1.0 / scale;
    for x in &mut d[..done] {
        *x *= unscale;
    }
    Ok(done)
}

/// The first `m ≥ l` where the tridiagonal splits: `|e_m| ≤ ε (|d_m| + |d_{m+1}|)`
/// (`e` holding the off-diagonals, or with `squared` their squares), `n − 1` if nowhere.
#[inline(always)]
fn split_below(d: &[f64], e: &[f64], l: usize, squared: bool) -> usize {
    let mut m = l;
    while m + 1 < d.len() {
        let t = f64::EPSILON * (d[m].abs() + d[m + 1].abs());
        if (squared && e[m] <= t * t) || (!squared && e[m].abs() <= t) {
            break;
        }
        m += 1;
    }
    m
}

/// Applies the QL step's rotation of indices `i`, `i + 1` to the six rows of `w`
/// (6 × n, column-major): `(z_i, z_{i+1}) ← (c z_i − s z_{i+1}, s z_i + c z_{i+1})`.
#[inline(always)]
fn rotate_rows(w: &mut [f64], i: usize, c: f64, s: f64) {
    let (lo, hi) = w.split_at_mut(6 * (i + 1));
    let (zi, zi1) = (&mut lo[6 * i..], &mut hi[..6]);
    for k in 0..6 {
        let f = zi1[k];
        zi1[k] = s * zi[k] + c * f;
        zi[k] = c * zi[k] - s * f;
    }
}

/// [`tridiagonal_ql`] on `t = (d, e, w)`, and if it refuses (a zero `γ`),
/// [`tridiagonal_ql_rotations`] on the same input, kept in `copy` (same lengths).
fn tridiagonal_ql_or_rotations(
    t: (&mut [f64], &mut [f64], &mut [f64]),
    share: &mut [f64],
    copy: &mut (Vec<f64>, Vec<f64>, Vec<f64>),
    early_stop: bool,
) -> Result<usize, NoConvergence> {
    let (d, e, w) = t;
    copy.0.copy_from_slice(d);
    copy.1.copy_from_slice(e);
    copy.2.copy_from_slice(w);
    tridiagonal_ql(d, e, w, share, early_stop).or_else(|NoConvergence| {
        d.copy_from_slice(&copy.0);
        e.copy_from_slice(&copy.1);
        w.copy_from_slice(&copy.2);
        tridiagonal_ql_rotations(d, e, w, share, early_stop)
    })
}

/// The rotation form of [`tridiagonal_ql`] (EISPACK `tql2`, implicit QL with Wilkinson
/// shifts, `c` and `s` from a square root per rotation): the same iteration, the
/// fallback when the root-free form meets a zero `γ`, and its reference in the tests.
fn tridiagonal_ql_rotations(
    d: &mut [f64],
    e: &mut [f64],
    w: &mut [f64],
    share: &mut [f64],
    early_stop: bool,
) -> Result<usize, NoConvergence> {
    let n = d.len();
    let mut six = SixLargest::new();
    for l in 0..n {
        let mut iter = 0;
        loop {
            let m = split_below(d, e, l, false);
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
                // c (2b) = (2c) b exactly, one multiplication less on the serial chain
                r = (d[i] - g) * s + c * (2.0 * b);
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                rotate_rows(w, i, c, s);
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
        if early_stop && six.decided(l + 1, sl) {
            return Ok(l + 1);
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
                m.rate.scale_axis(c, rng.random_range(0.3..3.0));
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

    /// A workspace holding the symmetric `a` for [`tridiagonalize`].
    fn workspace_with(a: &DMatrix<f64>) -> ReducedWorkspace {
        let n = a.nrows();
        let mut ws = ReducedWorkspace::new(n);
        let ld = ws.ld;
        let block = aligned_block(&mut ws.a, ld);
        for j in 0..n {
            block[j * ld..j * ld + n].copy_from_slice(a.column(j).as_slice());
        }
        ws
    }

    /// The AVX2 + FMA and the portable tridiagonalisation give the same bits (the same
    /// operations in the same order, FMA rounded once in both), on a size that is not a
    /// multiple of 4 and on the model's.
    #[test]
    fn tridiagonalize_portable_equals_dispatched() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [23, 38] {
            let g = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let a = &g + g.transpose();
            let mut ws = workspace_with(&a);
            // (not a clone: a clone's buffer can start at another offset from its
            // 64-byte boundary, and the matrix must be written through aligned_block)
            let mut portable = workspace_with(&a);
            tridiagonalize(&mut ws);
            tridiagonalize_impl::<[f64; 4]>(&mut portable);
            assert_eq!(ws.d, portable.d);
            assert_eq!(ws.e, portable.e);
            assert_eq!(ws.w, portable.w);
        }
    }

    type Ql =
        fn(&mut [f64], &mut [f64], &mut [f64], &mut [f64], bool) -> Result<usize, NoConvergence>;

    /// Both tridiagonal QL forms against faer on random symmetric matrices (one scaled
    /// by 1e±100, where the root-free form's products, up to λ⁶, need its power-of-two
    /// scaling; the Householder step squares entries, so not beyond), and
    /// the six leading eigenvector rows: ‖row-block‖² per eigenvalue and their sum (= 6).
    #[test]
    fn tridiagonal_ql_matches_faer() {
        let forms: [(&str, Ql); 2] = [
            ("root-free", tridiagonal_ql),
            ("rotations", tridiagonal_ql_rotations),
        ];
        for (seed, scale) in [(5, 1.0), (6, 1e100), (8, 1e-100)] {
            for (name, ql) in forms {
                ql_against_faer(seed, scale, ql, name);
            }
        }
    }

    fn ql_against_faer(seed: u64, scale: f64, ql: Ql, name: &str) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = 23;
        let g = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let a = (&g + g.transpose()) * scale;
        let mut ws = workspace_with(&a);
        tridiagonalize(&mut ws);
        assert_eq!(
            ql(&mut ws.d, &mut ws.e, &mut ws.w, &mut ws.share, false),
            Ok(n),
            "{name} at scale {scale:e}"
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
                (s[i] - ws.d[j]).abs() < 1e-13 * 8.0 * scale,
                "{name}: {} vs {}",
                s[i],
                ws.d[j]
            );
            let reference: f64 = (0..6).map(|r| u[(r, i)].powi(2)).sum();
            assert!(
                (share - reference).abs() < 1e-12,
                "{name}: {share} vs {reference}"
            );
        }
        assert!((total - 6.0).abs() < 1e-12, "{name}");
    }

    /// The root-free QL against the rotation form on random tridiagonals of every sign
    /// pattern (the signs of the rotations are recovered, not computed), with a leading
    /// 6-row block of a random orthogonal matrix. Without the early stop: the same
    /// eigenvalues (to 1e-13 of the largest) with the same shares (1e-12 plus the
    /// eigenvector perturbation bound 100 ε ‖T‖ / gap), matched by value (rounding can
    /// change the order in which they converge); with it: the same six modes of largest
    /// share.
    #[test]
    fn root_free_ql_equals_rotation_form() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let forms: [Ql; 2] = [tridiagonal_ql, tridiagonal_ql_rotations];
        for trial in 0..300 {
            let n = rng.random_range(2..40usize);
            let mut d: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut e: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            if trial % 3 == 0 {
                // a wide spread, as in the stiff frames
                for (i, x) in d.iter_mut().enumerate() {
                    *x = x.abs() * 10f64.powi(i as i32 % 9);
                }
            }
            if trial % 5 == 0 {
                e[n / 2] = 0.0; // a split
            }
            e[n - 1] = 0.0;
            let q = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0))
                .qr()
                .q();
            let w0: Vec<f64> = (0..n)
                .flat_map(|j| (0..6).map(move |r| (r, j)))
                .map(|(r, j)| if r < n { q[(r, j)] } else { 0.0 })
                .collect();
            let dmax = d.iter().chain(&e).fold(0.0f64, |a, x| a.max(x.abs()));
            let run = |ql: Ql, early: bool| {
                let (mut d, mut e, mut w, mut s) = (d.clone(), e.clone(), w0.clone(), vec![0.0; n]);
                let nc = ql(&mut d, &mut e, &mut w, &mut s, early).unwrap();
                let mut modes: Vec<(f64, f64)> = d.into_iter().zip(s).take(nc).collect();
                modes.sort_by(|a, b| a.0.total_cmp(&b.0));
                modes
            };
            let [all1, all2] = forms.map(|ql| run(ql, false));
            for (j, ((l1, s1), (l2, s2))) in all1.iter().zip(&all2).enumerate() {
                // eigenvector perturbation ≈ ε ‖T‖ / gap (both forms carry it)
                let gap = (0..n)
                    .filter(|&i| i != j)
                    .map(|i| (all2[i].0 - l2).abs())
                    .fold(f64::INFINITY, f64::min);
                let share_tol = 1e-12 + 100.0 * f64::EPSILON * dmax / gap;
                assert!(
                    (l1 - l2).abs() < 1e-13 * dmax,
                    "trial {trial}: {l1} vs {l2}"
                );
                assert!((s1 - s2).abs() < share_tol, "trial {trial}: {s1} vs {s2}");
            }
            if n >= 6 {
                let six = |modes: Vec<(f64, f64)>| {
                    let mut m = modes;
                    m.sort_by(|a, b| b.1.total_cmp(&a.1));
                    let mut l: Vec<f64> = m[..6].iter().map(|x| x.0).collect();
                    l.sort_by(f64::total_cmp);
                    l
                };
                let [six1, six2] = forms.map(|ql| six(run(ql, true)));
                let reference = six(all2);
                for got in [six1, six2] {
                    for (a, b) in got.iter().zip(&reference) {
                        assert!((a - b).abs() < 1e-13 * dmax, "trial {trial}: {a} vs {b}");
                    }
                }
            }
        }
    }

    /// A zero `γ` (here `d₂` equal to the first shift, −1) is refused by the root-free
    /// form, and the fallback's rotation form solves it: the eigenvalues of
    /// `[[0, 1, 0], [1, 0, 1], [0, 1, −1]]` (the characteristic polynomial
    /// `−λ³ − λ² + 2λ + 1`, checked by its residual) and their shares (the six rows are
    /// the identity's three, so the shares are 1 each).
    #[test]
    fn zero_gamma_falls_back_to_the_rotation_form() {
        let t = || (vec![0.0, 0.0, -1.0], vec![1.0, 1.0, 0.0]);
        let w0: Vec<f64> = (0..3)
            .flat_map(|j| (0..6).map(move |r| if r == j { 1.0 } else { 0.0 }))
            .collect();
        let (mut d, mut e) = t();
        let (mut w, mut share) = (w0.clone(), vec![0.0; 3]);
        assert_eq!(
            tridiagonal_ql(&mut d, &mut e, &mut w, &mut share, false),
            Err(NoConvergence)
        );
        let (mut d, mut e) = t();
        let mut w = w0.clone();
        let mut copy = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 18]);
        let nc =
            tridiagonal_ql_or_rotations((&mut d, &mut e, &mut w), &mut share, &mut copy, false);
        assert_eq!(nc, Ok(3));
        let mut sum = 0.0;
        for (l, s) in d.iter().zip(&share) {
            let residual = -l * l * l - l * l + 2.0 * l + 1.0;
            assert!(residual.abs() < 1e-14, "λ = {l}: {residual:e}");
            assert!((s - 1.0).abs() < 1e-14, "{s}");
            sum += l;
        }
        assert!((sum - (-1.0)).abs() < 1e-14, "trace {sum}"); // three distinct roots
    }

    /// A non-finite tridiagonal is refused (the caller then falls back or reports NaN).
    #[test]
    fn root_free_ql_refuses_non_finite_input() {
        let mut d = vec![1.0, f64::NAN, 2.0];
        let mut e = vec![0.5, 0.5, 0.0];
        let mut w = vec![1.0; 18];
        let mut share = vec![0.0; 3];
        assert_eq!(
            tridiagonal_ql(&mut d, &mut e, &mut w, &mut share, false),
            Err(NoConvergence)
        );
    }
}
