//! The forced response at many frequencies, prepared once: what a sweep over engine speed
//! and orders calls thousands of times.
//!
//! The same equations as [`super::solve`] and [`super::mount_response`] (module docs of
//! [`super`]), with an optional viscous modal damping `C`:
//!
//! ```text
//! (K*(f) + iω C − ω² M) x̂ = F̂,   K*(f) = Σ_s k*_s(f) p_s p_sᵀ,   p_s = B_iᵀ r_s
//! C = M Φ diag(2 ζ ω_j) Φᵀ M      (Φ the static modes, Φᵀ M Φ = I)
//! ```
//!
//! where spring `s` is local axis `r_s` (a column of the mount's `R`) of mount `i` with
//! complex rate `k*_s(f)`. The force mount `i` exerts on the body is
//! `Σ_{s ∈ i} k*_s (p_s · x̂) r_s` and its deflection `B_i x̂`.
//!
//! **Split by law, once.** For `f > 0` most laws are linear in one function of `ω`:
//! constant and hysteretic rates are fixed complex numbers, Kelvin–Voigt is `k + iωc`,
//! fractional is `k₀ + k₁ ω^α e^{iαπ/2}`. Their parts are summed at preparation into a
//! constant complex matrix `K_c`, a viscous matrix (with `C`), and one real matrix
//! `K_α = Σ k₁ p pᵀ` per distinct α (at most four), so that a frequency costs one `powf`
//! per α instead of one complex law evaluation per spring; the other laws (Maxwell,
//! table, hydraulic) are evaluated per spring. At `f ≤ 0` the static rates are used,
//! through the reference solve.
//!
//! **Solve.** `A = K* + iωC − ω²M` is complex *symmetric* (not Hermitian), so it is
//! factored `A = L D Lᵀ` without pivoting (`n³/6` complex multiply-adds, about 3× fewer than
//! a pivoted LU); a pivot below `1e-13` of the largest diagonal entry (a resonance of an
//! undamped system, or a symmetric indefinite matrix that needs pivoting) falls back to
//! nalgebra's partially pivoted LU, which reports a singular matrix as
//! [`ResponseError::Singular`]. Allocation-free per frequency (`tests/no_alloc.rs`).
//!
//! Units SI: m, rad, N, N·m, Hz.

// Index loops mirror the subscripts of the equations.
#![allow(clippy::needless_range_loop)]

use super::Phasor6;
use crate::error::ResponseError;
use crate::modal;
use crate::model::{MountLayout, Powertrain};
use crate::mount_rate::{AxisRate, RateLaw};
use nalgebra::{Complex, Matrix6, Vector3, Vector6};
use std::f64::consts::PI;

type C64 = Complex<f64>;

/// How a spring's complex rate depends on frequency (`f > 0`), split so that the sweep
/// evaluates as little as possible per frequency.
#[derive(Debug, Clone)]
enum SpringRate {
    /// The same complex rate at every `f > 0` (constant, hysteretic), N/m.
    Fixed(C64),
    /// `k + iωc` (Kelvin–Voigt), N/m and N·s/m.
    Viscous(f64, f64),
    /// `k₀ + k₁ ω^α e^{iαπ/2}` (fractional), `group` indexing the springs of one α.
    Power { k0: f64, k1: f64, group: usize },
    /// Any other law, evaluated per frequency.
    General(AxisRate),
}

/// The fractional springs of one order α: `Σ k₁ p pᵀ` and `e^{iαπ/2}`.
#[derive(Debug, Clone)]
struct PowerGroup {
    alpha: f64,
    cos_sin: (f64, f64),
    k1: Matrix6<f64>,
}

/// One spring: a local axis of a mount.
#[derive(Debug, Clone)]
struct Spring {
    /// The mount it belongs to.
    mount: usize,
    /// `p = Bᵀ r` (m-less for translations, m for rotations).
    p: Vector6<f64>,
    /// The axis `r` in vehicle axes.
    dir: Vector3<f64>,
    /// Its local axis (0, 1, 2 for u, v, w).
    axis: usize,
    rate: SpringRate,
}

/// The response at one frequency (phasors, vehicle axes).
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicPoint {
    /// The frequency, Hz.
    pub f_hz: f64,
    /// The CG's response `x̂`, m and rad.
    pub x: Phasor6,
    /// Per mount, the deflection `B_i x̂`, m.
    pub deflection: Vec<Vector3<C64>>,
    /// Per mount, the force it exerts on the body, N.
    pub force: Vec<Vector3<C64>>,
}

impl HarmonicPoint {
    /// The CG's acceleration `−ω² x̂`, m/s² and rad/s².
    pub fn cg_acceleration(&self) -> Phasor6 {
        self.x * C64::new(-(2.0 * PI * self.f_hz).powi(2), 0.0)
    }

    /// Mount `i`'s engine-side acceleration `−ω² B_i x̂`, m/s².
    pub fn acceleration(&self, i: usize) -> Vector3<C64> {
        self.deflection[i] * C64::new(-(2.0 * PI * self.f_hz).powi(2), 0.0)
    }
}

/// A mount layout prepared for the forced response at many frequencies.
#[derive(Debug, Clone)]
pub struct HarmonicSolver {
    mass: Matrix6<f64>,
    /// Viscous: the modal damping plus the Kelvin–Voigt springs' `Σ c p pᵀ`, N·s/m.
    damping: Matrix6<f64>,
    /// The frequency-independent part: `Σ` of the fixed rates, the Kelvin–Voigt and the
    /// fractional springs' `k` / `k₀`.
    constant: Matrix6<C64>,
    groups: Vec<PowerGroup>,
    springs: Vec<Spring>,
    /// Indices of the springs of [`SpringRate::General`].
    general: Vec<usize>,
    /// Mount positions from the CG, m.
    arms: Vec<Vector3<f64>>,
    /// The layout, for `f ≤ 0` (the static rates) through the reference solve.
    layout: MountLayout,
    cg: Vector3<f64>,
}

/// Most distinct fractional orders summed as groups (beyond: general springs).
const MAX_GROUPS: usize = 4;

/// The split of `law` (module docs) and the group it joins.
fn split(law: &AxisRate, groups: &mut Vec<PowerGroup>) -> SpringRate {
    let AxisRate::Curve { law: l, scale } = law else {
        let AxisRate::Constant(k) = law else {
            unreachable!()
        };
        return SpringRate::Fixed(C64::new(*k, 0.0));
    };
    let s = *scale;
    match **l {
        RateLaw::Hysteretic { k_dyn, eta, .. } => {
            SpringRate::Fixed(C64::new(k_dyn * s, k_dyn * s * eta))
        }
        RateLaw::KelvinVoigt { k, c } => SpringRate::Viscous(k * s, c * s),
        RateLaw::Fractional {
            k0,
            k1,
            alpha,
            cos_sin,
        } => {
            let group = match groups.iter().position(|g| g.alpha == alpha) {
                Some(g) => g,
                None if groups.len() < MAX_GROUPS => {
                    groups.push(PowerGroup {
                        alpha,
                        cos_sin,
                        k1: Matrix6::zeros(),
                    });
                    groups.len() - 1
                }
                None => return SpringRate::General(law.clone()),
            };
            SpringRate::Power {
                k0: k0 * s,
                k1: k1 * s,
                group,
            }
        }
        _ => SpringRate::General(law.clone()),
    }
}

impl HarmonicSolver {
    /// Prepare `layout` on `powertrain` with viscous modal damping ratio `zeta` on every
    /// static mode (0: none; the modes are solved only when `zeta > 0`).
    pub fn new(
        layout: &MountLayout,
        powertrain: &Powertrain,
        zeta: f64,
    ) -> Result<Self, ResponseError> {
        let cg = powertrain.cg;
        let mass = powertrain.mass_matrix();
        let mut springs = Vec::new();
        let mut groups = Vec::new();
        let mut constant = Matrix6::<C64>::zeros();
        let mut damping = Matrix6::zeros();
        let mut arms = Vec::with_capacity(layout.mounts.len());
        for (i, m) in layout.mounts.iter().enumerate() {
            let arm = m.position - cg;
            let b = MountLayout::point_matrix(&arm);
            arms.push(arm);
            for a in 0..3 {
                let law = m.rate.law(a);
                if matches!(law, AxisRate::Constant(k) if *k == 0.0) {
                    continue;
                }
                let dir: Vector3<f64> = m.axes.column(a).into_owned();
                let p = b.transpose() * dir;
                let ppt = p * p.transpose();
                let rate = split(law, &mut groups);
                match &rate {
                    SpringRate::Fixed(k) => constant += ppt.map(|v| *k * v),
                    SpringRate::Viscous(k, c) => {
                        constant += ppt.map(|v| C64::new(k * v, 0.0));
                        damping += ppt * *c;
                    }
                    SpringRate::Power { k0, k1, group } => {
                        constant += ppt.map(|v| C64::new(k0 * v, 0.0));
                        groups[*group].k1 += ppt * *k1;
                    }
                    SpringRate::General(_) => {}
                }
                springs.push(Spring {
                    mount: i,
                    p,
                    dir,
                    axis: a,
                    rate,
                });
            }
        }
        let general = (0..springs.len())
            .filter(|&s| matches!(springs[s].rate, SpringRate::General(_)))
            .collect();
        if zeta > 0.0 {
            let k = layout.stiffness_matrix(&cg);
            let modes =
                modal::solve(&mass, &k).map_err(|_| ResponseError::Singular { f_hz: 0.0 })?;
            let w: Vector6<f64> = modes.eigenvalues.map(|l| 2.0 * zeta * l.max(0.0).sqrt());
            let mphi = mass * modes.modes;
            damping += mphi * Matrix6::from_diagonal(&w) * mphi.transpose();
        }
        Ok(HarmonicSolver {
            mass,
            damping,
            constant,
            groups,
            springs,
            general,
            arms,
            layout: layout.clone(),
            cg,
        })
    }

    /// The number of mounts.
    pub fn mount_count(&self) -> usize {
        self.arms.len()
    }

    /// A result buffer for [`Self::solve_into`].
    pub fn point(&self) -> HarmonicPoint {
        let n = self.arms.len();
        HarmonicPoint {
            f_hz: 0.0,
            x: Phasor6::zeros(),
            deflection: vec![Vector3::zeros(); n],
            force: vec![Vector3::zeros(); n],
        }
    }

    /// `A(f) = K_c + Σ_g ω^α_g e^{iα_gπ/2} K_g + Σ_general k*_s p pᵀ + iωC − ω²M` (upper
    /// triangle), and each group's factor `z_g`.
    fn assemble(&self, f_hz: f64, a: &mut [[C64; 6]; 6], z: &mut [C64; MAX_GROUPS]) {
        let w = 2.0 * PI * f_hz;
        let w2 = w * w;
        for (g, grp) in self.groups.iter().enumerate() {
            let m = w.powf(grp.alpha);
            z[g] = C64::new(m * grp.cos_sin.0, m * grp.cos_sin.1);
        }
        for r in 0..6 {
            for c in r..6 {
                let mut v = self.constant[(r, c)]
                    + C64::new(-w2 * self.mass[(r, c)], w * self.damping[(r, c)]);
                for (g, grp) in self.groups.iter().enumerate() {
                    v += z[g] * grp.k1[(r, c)];
                }
                a[r][c] = v;
            }
        }
        for &s in &self.general {
            let sp = &self.springs[s];
            let SpringRate::General(law) = &sp.rate else {
                continue;
            };
            let k = law.dynamic(f_hz);
            for r in 0..6 {
                let kp = k * sp.p[r];
                for c in r..6 {
                    a[r][c] += kp * sp.p[c];
                }
            }
        }
        for r in 0..6 {
            for c in 0..r {
                a[r][c] = a[c][r];
            }
        }
    }

    /// The response to `load` (`[F; M]` at the CG, N and N·m) at `f_hz`, into `out`.
    /// Allocation-free.
    pub fn solve_into(
        &self,
        f_hz: f64,
        load: &Phasor6,
        out: &mut HarmonicPoint,
    ) -> Result<(), ResponseError> {
        if f_hz <= 0.0 {
            // The static limit: every law's static rate, through the reference solve.
            let x = super::solve(&self.layout, &self.mass, &self.cg, f_hz, load)?;
            return self.finish(f_hz, &x, &[C64::new(0.0, 0.0); MAX_GROUPS], out);
        }
        let mut a = [[C64::new(0.0, 0.0); 6]; 6];
        let mut z = [C64::new(0.0, 0.0); MAX_GROUPS];
        self.assemble(f_hz, &mut a, &mut z);
        let mut x = [C64::new(0.0, 0.0); 6];
        for i in 0..6 {
            x[i] = load[i];
        }
        if !ldlt_solve(&mut a, &mut x) {
            // Rebuilt (the factorisation spoiled it): rare.
            self.assemble(f_hz, &mut a, &mut z);
            let mut m = Matrix6::<C64>::zeros();
            for r in 0..6 {
                for c in 0..6 {
                    m[(r, c)] = a[r][c];
                }
            }
            let sol = m.lu().solve(load).ok_or(ResponseError::Singular { f_hz })?;
            x.copy_from_slice(sol.as_slice());
        }
        if x.iter().any(|c| !(c.re.is_finite() && c.im.is_finite())) {
            return Err(ResponseError::Singular { f_hz });
        }
        self.finish(f_hz, &Phasor6::from_column_slice(&x), &z, out)
    }

    /// The mounts' deflections and forces from the CG response `x`.
    fn finish(
        &self,
        f_hz: f64,
        x: &Phasor6,
        z: &[C64; MAX_GROUPS],
        out: &mut HarmonicPoint,
    ) -> Result<(), ResponseError> {
        let w = 2.0 * PI * f_hz;
        out.f_hz = f_hz;
        out.x = *x;
        let t = Vector3::new(x[0], x[1], x[2]);
        let th = Vector3::new(x[3], x[4], x[5]);
        for (i, arm) in self.arms.iter().enumerate() {
            out.deflection[i] = t + th.cross(&arm.map(|v| C64::new(v, 0.0)));
            out.force[i] = Vector3::zeros();
        }
        for sp in &self.springs {
            let k = if f_hz <= 0.0 {
                C64::new(self.layout.mounts[sp.mount].rate.static_rate(sp.axis), 0.0)
            } else {
                match &sp.rate {
                    SpringRate::Fixed(k) => *k,
                    SpringRate::Viscous(k, c) => C64::new(*k, w * c),
                    SpringRate::Power { k0, k1, group } => C64::new(*k0, 0.0) + z[*group] * *k1,
                    SpringRate::General(law) => law.dynamic(f_hz),
                }
            };
            // p·x = (Bᵀr)·x = r·(B x): the deflection along the spring's axis.
            let u = &out.deflection[sp.mount];
            let s = u[0] * sp.dir[0] + u[1] * sp.dir[1] + u[2] * sp.dir[2];
            let ks = k * s;
            out.force[sp.mount] += sp.dir.map(|d| ks * d);
        }
        Ok(())
    }
}

/// Solve `A x = b` in place by `A = L D Lᵀ` (complex symmetric, no pivoting); `false` if
/// a pivot is below `1e-13` of the largest diagonal entry (`a` and `b` are then spoiled).
fn ldlt_solve(a: &mut [[C64; 6]; 6], b: &mut [C64; 6]) -> bool {
    // Squared magnitudes: `norm()` is libm's careful `hypot`, several times slower, and
    // nothing here comes near overflow.
    let scale = (0..6).map(|i| a[i][i].norm_sqr()).fold(0.0, f64::max);
    let tiny = 1e-26 * scale;
    // d: the pivots' inverses; dd: the pivots.
    let mut d = [C64::new(0.0, 0.0); 6];
    let mut dd = [C64::new(0.0, 0.0); 6];
    for j in 0..6 {
        // v_k = L_jk d_k; d_j = A_jj − Σ L_jk v_k; L_ij = (A_ij − Σ L_ik v_k) / d_j.
        let mut v = [C64::new(0.0, 0.0); 6];
        let mut djj = a[j][j];
        for k in 0..j {
            v[k] = a[j][k] * dd[k];
            djj -= a[j][k] * v[k];
        }
        // A NaN pivot fails too.
        if djj.norm_sqr().is_nan() || djj.norm_sqr() <= tiny {
            return false;
        }
        let inv = djj.inv();
        d[j] = inv;
        dd[j] = djj;
        for i in j + 1..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * v[k];
            }
            a[i][j] = s * inv;
        }
    }
    for i in 0..6 {
        for k in 0..i {
            let l = a[i][k];
            b[i] -= l * b[k];
        }
    }
    for i in 0..6 {
        b[i] *= d[i];
    }
    for i in (0..6).rev() {
        for k in i + 1..6 {
            let l = a[k][i];
            b[i] -= l * b[k];
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mount_rate::RateModel;
    use crate::response::tests::{powertrain, skewed};
    use crate::response::{mount_response, solve};

    /// The skewed four-mount layout with a constant mount, a hysteretic one and two
    /// fractional ones (both the constant and the per-frequency springs).
    fn four_mounts() -> (MountLayout, Powertrain) {
        let mut l = skewed(|k| AxisRate::fractional(k, 0.4 * k, 0.35));
        l.mounts[0].rate = RateModel::constant(l.mounts[0].rate.static_rates());
        let k = l.mounts[1].rate.static_rates();
        l.mounts[1].rate =
            RateModel::from_laws([k.x, k.y, k.z].map(|k| AxisRate::hysteretic(k, 1.3 * k, 0.2)));
        (l, powertrain())
    }

    #[test]
    fn agrees_with_the_reference_solve_at_every_frequency() {
        let (layout, pt) = four_mounts();
        let s = HarmonicSolver::new(&layout, &pt, 0.0).unwrap();
        let mut out = s.point();
        let mut load = Phasor6::zeros();
        load[1] = C64::new(100.0, 20.0);
        load[3] = C64::new(-5.0, 3.0);
        load[5] = C64::new(0.0, 40.0);
        for f in [0.5, 7.0, 11.3, 25.0, 80.0, 200.0] {
            s.solve_into(f, &load, &mut out).unwrap();
            let x = solve(&layout, &pt.mass_matrix(), &pt.cg, f, &load).unwrap();
            let scale = x.norm();
            assert!(
                (out.x - x).norm() <= 1e-10 * scale,
                "f {f}: {} vs {}",
                out.x,
                x
            );
            for i in 0..layout.mounts.len() {
                let m = mount_response(&layout, &pt.cg, f, i, &x);
                let fs = m.force_on_body.norm();
                assert!(
                    (out.force[i] - m.force_on_body).norm() <= 1e-9 * fs,
                    "force {i} at {f}"
                );
                assert!((out.deflection[i] - m.deflection).norm() <= 1e-10 * m.deflection.norm());
            }
        }
    }

    #[test]
    fn modal_damping_caps_an_undamped_resonance() {
        let (layout, pt) = four_mounts();
        let frozen = layout.frozen_at(0.0);
        let k = frozen.stiffness_matrix(&pt.cg);
        let modes = modal::solve(&pt.mass_matrix(), &k).unwrap();
        let zeta = 0.05;
        let s = HarmonicSolver::new(&frozen, &pt, zeta).unwrap();
        // At mode j's frequency, a load along M φ_j drives that mode alone: the modal
        // coordinate is q = p / (i 2ζ ω²), so x̂ = φ_j p / (i 2 ζ ω_j²) exactly.
        for j in [0, 3, 5] {
            let phi = modes.modes.column(j).into_owned();
            let f = modes.frequencies_hz[j];
            let lam = modes.eigenvalues[j];
            let load = (pt.mass_matrix() * phi).map(|v| C64::new(v, 0.0));
            let mut out = s.point();
            s.solve_into(f, &load, &mut out).unwrap();
            let expect = phi.map(|v| C64::new(v, 0.0)) / C64::new(0.0, 2.0 * zeta * lam);
            assert!((out.x - expect).norm() <= 1e-8 * expect.norm(), "mode {j}");
        }
    }

    #[test]
    fn an_undamped_resonance_is_singular_not_a_wrong_number() {
        let (layout, pt) = four_mounts();
        let frozen = layout.frozen_at(0.0);
        let modes = modal::solve(&pt.mass_matrix(), &frozen.stiffness_matrix(&pt.cg)).unwrap();
        let s = HarmonicSolver::new(&frozen, &pt, 0.0).unwrap();
        let mut out = s.point();
        let mut load = Phasor6::zeros();
        load[2] = C64::new(1.0, 0.0);
        // Exactly at a mode the matrix is singular up to round-off: either a refusal or a
        // response far above the neighbours' (never a silent ordinary number).
        let f = modes.frequencies_hz[2];
        match s.solve_into(f, &load, &mut out) {
            Err(ResponseError::Singular { .. }) => {}
            Ok(()) => {
                let at = out.x.norm();
                s.solve_into(f * 1.05, &load, &mut out).unwrap();
                assert!(at > 1e6 * out.x.norm(), "{at} vs {}", out.x.norm());
            }
        }
    }

    #[test]
    fn ldlt_matches_lu_on_a_random_complex_symmetric_matrix() {
        let mut a = [[C64::new(0.0, 0.0); 6]; 6];
        let mut m = Matrix6::<C64>::zeros();
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for r in 0..6 {
            for c in r..6 {
                let v = C64::new(rnd() + if r == c { 4.0 } else { 0.0 }, rnd());
                a[r][c] = v;
                a[c][r] = v;
                m[(r, c)] = v;
                m[(c, r)] = v;
            }
        }
        let b: Vec<C64> = (0..6).map(|_| C64::new(rnd(), rnd())).collect();
        let mut x = [C64::new(0.0, 0.0); 6];
        x.copy_from_slice(&b);
        assert!(ldlt_solve(&mut a, &mut x));
        let bb = Phasor6::from_column_slice(&b);
        let y = m.lu().solve(&bb).unwrap();
        for i in 0..6 {
            assert!((x[i] - y[i]).norm() < 1e-12, "{i}");
        }
    }
}
