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
//! the only approximation is the modal truncation of the interior. Per layout: assemble
//! `K = blockdiag(0₆, K_r) + Σ mounts`, `M = blockdiag(M_p, M_r) = L Lᵀ` (factored once),
//! solve `L⁻¹ K L⁻ᵀ y = λ y` (dense symmetric, size `6 + n_b + n_modes`), pick the six
//! modes of largest powertrain kinetic-energy share (as [`super::coupled`]).
//!
//! Measured on `problems/vehicle.toml` (tests/vehicle_stages.rs, benches/vehicle_system.rs):
//! with 8 interface modes (38 DOF) the six powertrain frequencies are within 4.2e-5
//! (flexible frame) and 4.6e-7 (rigid) of the full 584-DOF model (4 modes: 8.4e-3, too
//! coarse); one evaluation takes ~0.11 ms (faer dense symmetric eigen of 38 × 38 with
//! vectors), building the reduction ~90 ms. For the optimizer: build once per frame
//! with [`ReducedVehicle::new`], call [`ReducedVehicle::powertrain_modes`] per candidate
//! (`&self`, so one instance serves a rayon loop).

use super::coupled::stage_frame;
use super::eigen::{lambda_to_hz, solve_generalized, EigenOptions};
use super::frame::{add_point_spring, rigid_link, Dof, PointLink};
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
    k_r: DMatrix<f64>,
    /// `L⁻¹` of the full reduced mass `blockdiag(M_p, M_r)`.
    l_inv: DMatrix<f64>,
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
        Ok(ReducedVehicle {
            cg: problem.powertrain.cg,
            mp,
            attach,
            k_r: kr_full,
            l_inv,
            n,
        })
    }

    /// Size of the reduced coupled system (6 + boundary DOFs + interface modes).
    pub fn size(&self) -> usize {
        self.n
    }

    /// All modes of the reduced coupled system for `layout` (same mounts, same order as
    /// the problem): `(λ ascending (rad²/s²), powertrain share % per mode)`.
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
    pub fn powertrain_modes(&self, layout: &MountLayout) -> [f64; 6] {
        let (lam, shares) = self.modes(layout);
        let mut order: Vec<usize> = (0..lam.len()).collect();
        order.sort_by(|&a, &b| shares[b].total_cmp(&shares[a]));
        let mut six: Vec<usize> = order.into_iter().take(6).collect();
        six.sort_unstable();
        std::array::from_fn(|i| lambda_to_hz(lam[six[i]]))
    }
}
