//! Harmonic response of the complete vehicle (stage 4) to a force at the powertrain
//! (thesis chapter 7): per mount, the transmissibility `|u_frame| / |u_engine|` (ratio of
//! the frame-side to the engine-side displacement amplitude of the mount, the thesis's
//! definition; vector norms of the complex 3-D amplitudes) and the transmitted force
//! `|k_i (u_engine − u_frame)|` (N).
//!
//! **Method: modal superposition with a static residual** (mode-acceleration form).
//! With M-normalised modes `φ_j`, `λ_j = ω_j²`, modal force `p_j = φ_jᵀ F`:
//!
//! ```text
//! u(ω) = Σ_{j ≤ J} φ_j p_j / (λ_j (1 + i η_j) − ω² + i ω (2 ζ ω_j + c_j))  +  r,
//! r = K⁻¹ F − Σ_{j ≤ J} φ_j p_j / λ_j
//! ```
//!
//! The J kept modes are those up to `cutoff_factor × f_max` (default
//! [`super::spec::CUTOFF_FACTOR`] = 5); `r` carries the
//! quasi-static contribution of the higher modes exactly at ω = 0 and to O(ω²/ω_{J+1}²)
//! above. Damping: ζ on every mode (modal damping), a diagonal modal term, so that one
//! frequency costs `O(J · n_mounts)` (only the `9 × n_mounts` output rows are kept:
//! engine side, frame side, force).
//!
//! The hysteretic mount loss factor η (`K* = K + iη K_mounts`) and the discrete
//! suspension dampers `C` couple the modes. When either is present, the response is the
//! exact solution *in the basis of the J kept modes* (a Ritz projection):
//! `(Λ + iη Φᵀ K_mounts Φ + iω (diag(2ζω_j) + Φᵀ C Φ) − ω² I) q = Φᵀ F`, solved per
//! frequency by faer's complex LU with partial pivoting (`O(J³)`), `u = Φ q + r − iη R K_mounts Φ q`
//! with the residual flexibility `R = K⁻¹ − Φ_J Λ_J⁻¹ Φ_Jᵀ` (the truncated modes' quasi-
//! static answer to the mounts' hysteretic forces, first order). Only the modal
//! truncation is approximate; the measured difference to a direct complex solve of the
//! full system is in the tests.
//!
//! **Why faer's LU.** The `J × J` solve is faer's in-place partial-pivoting LU
//! (`faer::linalg::lu::partial_pivoting`), its matrix, permutation and workspace held in
//! a [`SweepWorkspace`], so a frequency allocates nothing. It replaced a hand-written
//! complex Gaussian elimination: `benches/numerics.rs` measured, for the 31 kept modes
//! of `problems/vehicle.toml`'s loss-factor sweep (fill and solve, medians), 83 µs for
//! faer against 110 µs for ours and 146 µs for nalgebra's (allocating) complex LU in one
//! run, and 66 against 64 and 79 µs in another (both on a loaded machine): ours was not
//! clearly faster, so the maintained crate does it. The old elimination stays in the
//! bench as the reference.

use super::coupled::StageSystem;
use super::eigen::Modes;
use super::spec::TransmissibilitySettings;
use faer::c64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::{Mat, Par};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A prepared sweep: output rows per kept mode, modal forces, damping terms.
#[derive(Debug, Clone)]
pub struct HarmonicModel {
    /// Mount count.
    pub n_mounts: usize,
    /// Kept modes' λ_j (rad²/s²).
    lambda: Vec<f64>,
    /// Viscous modal term `2ζω_j` (1/s).
    visc: Vec<f64>,
    /// `C φ_j p_j`: rows `9 × n_mounts` (engine xyz, frame xyz, force xyz per mount) per mode,
    /// stored mode-major.
    rows: Vec<f64>,
    /// Static residual rows (9 × n_mounts).
    residual: Vec<f64>,
    /// Coupled damping (J × J, row-major): `η Φᵀ K_mounts Φ` and `Φᵀ C Φ`; `None` if
    /// the damping is purely modal.
    coupled: Option<(Vec<f64>, Vec<f64>)>,
    /// Modal forces p_j (for the coupled solve).
    p: Vec<f64>,
    /// Output rows of the residual flexibility times the mount stiffness,
    /// `R K_mounts φ_j` (`R = K⁻¹ − Φ Λ⁻¹ Φᵀ`), mode-major, scaled by η.
    residual_damping: Vec<f64>,
}

/// The scratch of [`HarmonicModel::evaluate_into`] (from [`HarmonicModel::workspace`]):
/// the output accumulators and, for coupled damping, the `J × J` complex system, its
/// right-hand side, LU permutation and faer's workspace.
pub struct SweepWorkspace {
    /// Real and imaginary output rows (`9 × n_mounts` each).
    acc: Vec<f64>,
    lu: DenseSolve,
}

/// `A q = b` for a dense complex `A` (`J × J`) by faer's in-place partial-pivoting LU,
/// with everything it needs held here: [`Self::solve`] allocates nothing.
pub(super) struct DenseSolve {
    /// `A` on entry, its LU factors after a solve.
    pub(super) a: Mat<c64>,
    /// `b` on entry, `q` after a solve.
    pub(super) q: Mat<c64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl DenseSolve {
    /// The workspace of a `j × j` solve.
    pub(super) fn new(j: usize) -> Self {
        let req =
            lu_factor::lu_in_place_scratch::<usize, c64>(j, j, Par::Seq, Default::default()).or(
                lu_solve::solve_in_place_scratch::<usize, c64>(j, 1, Par::Seq),
            );
        DenseSolve {
            a: Mat::zeros(j, j),
            q: Mat::zeros(j, 1),
            perm: vec![0; j],
            perm_inv: vec![0; j],
            mem: MemBuffer::new(req),
        }
    }

    /// Overwrites `q` with `A⁻¹ q` (and `a` with its factors).
    pub(super) fn solve(&mut self) {
        let (_, row_perm) = lu_factor::lu_in_place(
            self.a.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        lu_solve::solve_in_place(
            self.a.as_ref(),
            self.a.as_ref(),
            row_perm,
            self.q.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
    }
}

/// Sweep output per mount.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepResult {
    /// Frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Per mount (layout order), `|u_frame| / |u_engine|` at each frequency.
    pub ratio: Vec<Vec<f64>>,
    /// Per mount, transmitted force amplitude (N).
    pub force_n: Vec<Vec<f64>>,
}

/// A local maximum of a mount's transmissibility curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peak {
    /// Mount name.
    pub mount: String,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Transmissibility there.
    pub ratio: f64,
    /// Transmitted force there, N.
    pub force_n: f64,
}

fn output_rows(sys: &StageSystem, v: &DVector<f64>, out: &mut [f64]) {
    for (i, l) in sys.mounts.iter().enumerate() {
        let ue = l.engine.displacement(v.as_slice());
        let uf = l.frame.displacement(v.as_slice());
        let f = l.stiffness * (ue - uf);
        for c in 0..3 {
            out[9 * i + c] = ue[c];
            out[9 * i + 3 + c] = uf[c];
            out[9 * i + 6 + c] = f[c];
        }
    }
}

impl HarmonicModel {
    /// Prepares the sweep for `force` (N, system DOFs) on `sys` with its `modes`
    /// (M-normalised; complete at least up to `cutoff_hz`, else
    /// [`super::eigen::EigenError::IncompleteModes`]), keeping modes up to `cutoff_hz`;
    /// `zeta` modal damping, `eta` mount loss factor.
    pub fn new(
        sys: &StageSystem,
        modes: &Modes,
        force: &DVector<f64>,
        cutoff_hz: f64,
        zeta: f64,
        eta: f64,
    ) -> Result<Self, super::eigen::EigenError> {
        let nm = sys.mounts.len();
        let w = 9 * nm;
        let lam_cut = (2.0 * std::f64::consts::PI * cutoff_hz).powi(2);
        if modes.complete_below < lam_cut {
            return Err(super::eigen::EigenError::IncompleteModes {
                have_hz: super::eigen::lambda_to_hz(modes.complete_below),
                need_hz: cutoff_hz,
            });
        }
        let (mut lambda, mut visc, mut rows) = (vec![], vec![], vec![]);
        let chol = sys
            .k
            .clone()
            .cholesky()
            .ok_or(super::eigen::EigenError::NotPositiveDefinite("K"))?;
        let mut resid_vec = chol.solve(force);
        let mut buf = vec![0.0; w];
        let nkeep = modes
            .eigenvalues
            .iter()
            .take_while(|&&l| l <= lam_cut)
            .count();
        let phi_k = modes.shapes.columns(0, nkeep).into_owned();
        let has_dampers = sys.c_dampers.iter().any(|&c| c != 0.0);
        let coupled = (eta > 0.0 || has_dampers).then(|| {
            let h = phi_k.transpose() * (&sys.k_mounts * &phi_k) * eta;
            let c = phi_k.transpose() * (&sys.c_dampers * &phi_k);
            // row-major copies
            let rm = |a: &DMatrix<f64>| {
                (0..nkeep)
                    .flat_map(|i| (0..nkeep).map(move |j| (i, j)))
                    .map(|(i, j)| a[(i, j)])
                    .collect::<Vec<f64>>()
            };
            (rm(&h), rm(&c))
        });
        let mut pv = Vec::with_capacity(nkeep);
        let mut residual_damping = Vec::new();
        if eta > 0.0 {
            // R K_m φ_j = K⁻¹ K_m φ_j − Σ_k φ_k (φ_kᵀ K_m φ_j) / λ_k
            let kmphi = &sys.k_mounts * &phi_k;
            let mut g = chol.solve(&kmphi);
            let proj = phi_k.transpose() * &kmphi;
            for j in 0..nkeep {
                for k in 0..nkeep {
                    let c = -proj[(k, j)] / modes.eigenvalues[k];
                    g.column_mut(j).axpy(c, &phi_k.column(k), 1.0);
                }
                output_rows(sys, &(g.column(j) * eta), &mut buf);
                residual_damping.extend_from_slice(&buf);
            }
        }
        for j in 0..nkeep {
            let l = modes.eigenvalues[j];
            let phi = phi_k.column(j).into_owned();
            let p = phi.dot(force);
            resid_vec.axpy(-p / l, &phi, 1.0);
            lambda.push(l);
            pv.push(p);
            visc.push(2.0 * zeta * l.sqrt());
            if coupled.is_some() {
                // the coupled solve returns q itself: rows per unit q
                output_rows(sys, &phi, &mut buf);
            } else {
                output_rows(sys, &(phi * p), &mut buf);
            }
            rows.extend_from_slice(&buf);
        }
        let mut residual = vec![0.0; w];
        output_rows(sys, &resid_vec, &mut residual);
        Ok(HarmonicModel {
            n_mounts: nm,
            lambda,
            visc,
            rows,
            residual,
            coupled,
            p: pv,
            residual_damping,
        })
    }

    /// Number of kept modes.
    pub fn kept_modes(&self) -> usize {
        self.lambda.len()
    }

    /// The workspace of [`Self::evaluate_into`] (allocated here, once).
    pub fn workspace(&self) -> SweepWorkspace {
        let j = if self.coupled.is_some() {
            self.lambda.len()
        } else {
            0
        };
        SweepWorkspace {
            acc: vec![0.0; 18 * self.n_mounts],
            lu: DenseSolve::new(j),
        }
    }

    /// Evaluates the sweep at `freqs` (Hz) into `ratio` and `force` (each
    /// `n_mounts × freqs.len()`, frequency-major: `[f * n_mounts + mount]`) using `ws`
    /// (from [`Self::workspace`]). Allocates nothing.
    pub fn evaluate_into(
        &self,
        freqs: &[f64],
        ws: &mut SweepWorkspace,
        ratio: &mut [f64],
        force: &mut [f64],
    ) {
        let nm = self.n_mounts;
        let w = 9 * nm;
        let nj = self.lambda.len();
        for (fi, &f) in freqs.iter().enumerate() {
            let om = 2.0 * std::f64::consts::PI * f;
            let om2 = om * om;
            let (re, im) = ws.acc.split_at_mut(w);
            re.copy_from_slice(&self.residual);
            im.fill(0.0);
            if let Some((h, c)) = &self.coupled {
                // A q = p, A = Λ − ω²I + i(H + ω(D + C))
                for j in 0..nj {
                    for i in 0..nj {
                        let diag = i == j;
                        let ar = if diag { self.lambda[i] - om2 } else { 0.0 };
                        let ai = h[i * nj + j]
                            + om * (c[i * nj + j] + if diag { self.visc[i] } else { 0.0 });
                        ws.lu.a[(i, j)] = c64::new(ar, ai);
                    }
                    ws.lu.q[(j, 0)] = c64::new(self.p[j], 0.0);
                }
                ws.lu.solve();
                let with_residual = !self.residual_damping.is_empty();
                for j in 0..nj {
                    let (qr, qi) = (ws.lu.q[(j, 0)].re, ws.lu.q[(j, 0)].im);
                    let r = &self.rows[j * w..(j + 1) * w];
                    for k in 0..w {
                        re[k] += r[k] * qr;
                        im[k] += r[k] * qi;
                    }
                    if with_residual {
                        // quasi-static response of the truncated modes to the mounts'
                        // hysteretic force −iη K_m Φ q: −i (R η K_m φ_j) q_j
                        let g = &self.residual_damping[j * w..(j + 1) * w];
                        for k in 0..w {
                            re[k] += g[k] * qi;
                            im[k] -= g[k] * qr;
                        }
                    }
                }
            }
            for j in 0..if self.coupled.is_some() { 0 } else { nj } {
                // 1 / (a + i b) = (a − i b) / (a² + b²)
                let a = self.lambda[j] - om2;
                let b = om * self.visc[j];
                let d = 1.0 / (a * a + b * b);
                let (hr, hi) = (a * d, -b * d);
                let r = &self.rows[j * w..(j + 1) * w];
                for k in 0..w {
                    re[k] += r[k] * hr;
                    im[k] += r[k] * hi;
                }
            }
            for m in 0..nm {
                let norm = |o: usize| {
                    let mut s = 0.0;
                    for c in 0..3 {
                        s += re[9 * m + o + c].powi(2) + im[9 * m + o + c].powi(2);
                    }
                    s.sqrt()
                };
                let (ue, uf, fo) = (norm(0), norm(3), norm(6));
                ratio[fi * nm + m] = if ue > 0.0 { uf / ue } else { 0.0 };
                force[fi * nm + m] = fo;
            }
        }
    }

    /// Evaluates the sweep (allocating the result).
    pub fn sweep(&self, freqs: &[f64]) -> SweepResult {
        let nm = self.n_mounts;
        let mut ws = self.workspace();
        let mut r = vec![0.0; nm * freqs.len()];
        let mut f = vec![0.0; nm * freqs.len()];
        self.evaluate_into(freqs, &mut ws, &mut r, &mut f);
        let per = |v: &[f64]| {
            (0..nm)
                .map(|m| (0..freqs.len()).map(|i| v[i * nm + m]).collect())
                .collect()
        };
        SweepResult {
            frequencies_hz: freqs.to_vec(),
            ratio: per(&r),
            force_n: per(&f),
        }
    }
}

impl TransmissibilitySettings {
    /// The sweep's force (`amplitude_n` along `force_direction` at `force_point`) as a
    /// system force vector of `n` DOFs, the powertrain's at the CG `cg` (m).
    pub fn force(&self, n: usize, cg: &nalgebra::Vector3<f64>) -> DVector<f64> {
        powertrain_force(
            n,
            cg,
            &self.force_point,
            &self.force_direction,
            self.amplitude_n,
        )
    }
}

/// System force vector of a force `amplitude · direction` (N) at `point` (m) applied to
/// the powertrain (DOFs 0..6 at the CG `cg`), `n` DOFs.
pub fn powertrain_force(
    n: usize,
    cg: &nalgebra::Vector3<f64>,
    point: &nalgebra::Vector3<f64>,
    direction: &nalgebra::Vector3<f64>,
    amplitude: f64,
) -> DVector<f64> {
    let q = super::coupled::powertrain_load(cg, point, &(direction * amplitude));
    let mut f = DVector::zeros(n);
    for i in 0..6 {
        f[i] = q[i];
    }
    f
}

/// Local maxima of each mount's ratio curve (interior points), the `per_mount` highest
/// per mount, in mount order then descending ratio.
pub fn peaks(sweep: &SweepResult, names: &[String], per_mount: usize) -> Vec<Peak> {
    let mut out = Vec::new();
    for (m, r) in sweep.ratio.iter().enumerate() {
        let mut p: Vec<usize> = (1..r.len().saturating_sub(1))
            .filter(|&i| r[i] > r[i - 1] && r[i] >= r[i + 1])
            .collect();
        p.sort_by(|&a, &b| r[b].total_cmp(&r[a]));
        for i in p.into_iter().take(per_mount) {
            out.push(Peak {
                mount: names[m].clone(),
                frequency_hz: sweep.frequencies_hz[i],
                ratio: r[i],
                force_n: sweep.force_n[m][i],
            });
        }
    }
    out
}

/// Direct complex solve `(K + iηK_mounts + iωC_modal − ω²M) u = F` at one frequency
/// (reference for tests; `C_modal = M Φ diag(2ζω_j) Φᵀ M` with all modes), returning
/// the `9 × n_mounts` output amplitudes `|·|` grouped as in [`HarmonicModel`]:
/// `(ratio, force)` per mount.
pub fn direct_response(
    sys: &StageSystem,
    modes: &Modes,
    force: &DVector<f64>,
    f_hz: f64,
    zeta: f64,
    eta: f64,
) -> Vec<(f64, f64)> {
    use nalgebra::Complex;
    let n = sys.k.nrows();
    let om = 2.0 * std::f64::consts::PI * f_hz;
    let mphi = &sys.m * &modes.shapes;
    let d = DVector::from_iterator(
        modes.len(),
        modes.eigenvalues.iter().map(|l| 2.0 * zeta * l.sqrt()),
    );
    let c = &mphi * DMatrix::from_diagonal(&d) * mphi.transpose() + &sys.c_dampers;
    let a = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(
            sys.k[(i, j)] - om * om * sys.m[(i, j)],
            eta * sys.k_mounts[(i, j)] + om * c[(i, j)],
        )
    });
    let b = force.map(|x| Complex::new(x, 0.0));
    let u = a.lu().solve(&b).expect("regular dynamic stiffness");
    let (re, im) = (u.map(|z| z.re), u.map(|z| z.im));
    let nm = sys.mounts.len();
    let (mut orr, mut oi) = (vec![0.0; 9 * nm], vec![0.0; 9 * nm]);
    output_rows(sys, &re, &mut orr);
    output_rows(sys, &im, &mut oi);
    (0..nm)
        .map(|m| {
            let norm = |o: usize| {
                (0..3)
                    .map(|c| orr[9 * m + o + c].powi(2) + oi[9 * m + o + c].powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            (norm(3) / norm(0), norm(6))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;
    use rand::{Rng, SeedableRng};

    /// faer's LU in the workspace against nalgebra's complex LU on random systems
    /// (seeded), twice with the same workspace.
    #[test]
    fn dense_solve_matches_nalgebra_lu() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in [1, 3, 8, 31] {
            let mut lu = DenseSolve::new(n);
            for _ in 0..2 {
                let a = DMatrix::from_fn(n, n, |_, _| {
                    Complex::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
                });
                let b = DVector::from_fn(n, |_, _| Complex::new(rng.random_range(-1.0..1.0), 0.0));
                let x = a.clone().lu().solve(&b).unwrap();
                for i in 0..n {
                    for j in 0..n {
                        lu.a[(i, j)] = c64::new(a[(i, j)].re, a[(i, j)].im);
                    }
                    lu.q[(i, 0)] = c64::new(b[i].re, b[i].im);
                }
                lu.solve();
                for i in 0..n {
                    let y = Complex::new(lu.q[(i, 0)].re, lu.q[(i, 0)].im);
                    assert!(
                        (y - x[i]).norm() < 1e-10 * (1.0 + x[i].norm()),
                        "n {n} row {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn peaks_are_interior_local_maxima() {
        let sweep = SweepResult {
            frequencies_hz: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            ratio: vec![vec![5.0, 1.0, 2.0, 1.0, 3.0, 2.0]],
            force_n: vec![vec![0.0; 6]],
        };
        // the end points (5 at 1 Hz) are not peaks; the two interior maxima, highest first
        let p = peaks(&sweep, &["m".to_string()], 3);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].frequency_hz, p[1].frequency_hz), (5.0, 3.0));
        assert_eq!(peaks(&sweep, &["m".to_string()], 1).len(), 1);
    }
}
