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
//! are listed ascending, as in [`super::coupled`]. Steps (ii)–(iv) are the dense
//! symmetric eigensolver of `vehicle::sym_tridiag` (its own file), on the 4-lane
//! chunks of [`crate::simd`]. [`ReducedVehicle::modes`] keeps the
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
use super::spec::{VehicleError, VehicleModel};
use super::sym_tridiag::{padded, tridiagonal_ql_or_rotations, tridiagonalize, TridiagWorkspace};
use crate::model::{ModalRates, MountLayout, Problem};
use crate::problem::raw_vehicle::FrameVariant;
use crate::simd::Avx2Fma;
use nalgebra::{DMatrix, Matrix6, Vector3};

/// Default number of fixed-interface modes kept.
pub const DEFAULT_INTERFACE_MODES: usize = 8;

/// A frame + suspension reduced for fast layout evaluation (one per frame variant).
#[derive(Debug, Clone)]
pub struct ReducedVehicle {
    cg: Vector3<f64>,
    /// The problem's modal rates: which mount rates the vehicle uses
    /// ([`crate::model::Mount::vehicle_rate`]).
    rates: ModalRates,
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

impl ReducedVehicle {
    /// Reduces `vehicle` (the problem's `[vehicle]`, its `frame` variant) with
    /// [`DEFAULT_INTERFACE_MODES`] fixed-interface modes.
    pub fn new(problem: &Problem, vehicle: &VehicleModel) -> Result<Self, VehicleError> {
        Self::with_options(problem, vehicle, vehicle.variant, DEFAULT_INTERFACE_MODES)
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
            rates: problem.criteria.modal_rates,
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
            add_point_spring(&mut k, &engine, &frame, &mt.vehicle_stiffness(self.rates));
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
        if ws.sym.n != n {
            *ws = ReducedWorkspace::new(n);
        }
        // C = C_r + Σ_mounts Σ_a σ_a f_a f_aᵀ (both triangles), f_a = √|k_a| L⁻¹ G r_a.
        let c = ws.sym.matrix_mut();
        c.copy_from_slice(&self.c_r);
        for (mt, (x, dofs)) in layout.mounts.iter().zip(&self.attach) {
            self.add_mount(mt, x, dofs, &mut ws.f, c);
        }
        tridiagonalize(&mut ws.sym);
        // share of mode j: ‖y_p‖² (see the module docs), y_p = column j of W.
        let ql = tridiagonal_ql_or_rotations(
            (&mut ws.sym.d, &mut ws.sym.e, &mut ws.sym.w),
            &mut ws.sym.share,
            &mut ws.sym.t_copy,
            true,
        );
        let Ok(nc) = ql else {
            return [f64::NAN; 6];
        };
        let (d, share) = (&ws.sym.d, &ws.sym.share);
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
                if best.is_none_or(|b| share[j] > share[b]) {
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
            let k = mt.vehicle_rate(ax, self.rates);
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
    if let Some(tok) = Avx2Fma::detect() {
        // SAFETY: `tok` proves AVX2 and FMA on this CPU.
        unsafe { rank3_update_avx2(tok, a, f, dims, sign, segs) };
        return;
    }
    rank3_update_impl(a, f, dims, sign, segs);
}

/// [`rank3_update`] compiled for AVX2.
///
/// # Safety
/// None beyond the token's (it proves AVX2 and FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rank3_update_avx2(
    _: Avx2Fma,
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
    /// The eigensolver's scratch (`C` is assembled into its matrix).
    sym: TridiagWorkspace,
    /// `f_a` of one mount (3 columns of length ld).
    f: Vec<f64>,
    order: Vec<usize>,
}

impl ReducedWorkspace {
    /// Workspace for a reduced model of `n` DOFs ([`ReducedVehicle::size`]).
    pub fn new(n: usize) -> Self {
        let sym = TridiagWorkspace::new(n);
        ReducedWorkspace {
            f: vec![0.0; 3 * sym.ld],
            sym,
            order: Vec::with_capacity(n),
        }
    }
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
        let v = p.vehicle.clone().expect("[vehicle]");
        (p.problem, v)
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
}
