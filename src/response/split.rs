//! A layout's mount rates split once by how they depend on frequency, so that the forced
//! response at many frequencies evaluates as little as possible per frequency; held in
//! fixed-size arrays, so that the optimizer can build one per design without allocating.
//!
//! Spring `s` is local axis `r_s` (a column of the mount's `R`) of mount `i` at `d_i` from
//! the CG, with `p_s = B_iᵀ r_s = [r_s; d_i × r_s]` and complex rate `k*_s(f)`:
//! `K*(f) = Σ_s k*_s(f) p_s p_sᵀ`. For `f > 0` most laws are linear in one function of
//! `ω`: constant and hysteretic rates are fixed complex numbers, Kelvin–Voigt is
//! `k + iωc`, fractional `k₀ + k₁ ω^α e^{iαπ/2}`. So
//!
//! ```text
//! K*(f) = K_c + iω C_kv + Σ_α ω^α e^{iαπ/2} K_α + Σ_{s general} k*_s(f) p_s p_sᵀ
//! ```
//!
//! with `K_c` (complex), `C_kv` and one `K_α = Σ k₁ p pᵀ` per distinct α (at most
//! [`MAX_GROUPS`]) summed here once; the other laws (Maxwell, table, hydraulic; fractional
//! beyond the groups) are evaluated per frequency from the layout. At `f ≤ 0` every spring
//! takes its static rate.
//!
//! **Solve.** `A = K*(f) + iωC − ω²M` is complex *symmetric* (not Hermitian): factored
//! `A = L D Lᵀ` without pivoting (`n³/6` complex multiply-adds, about 3× fewer than a
//! pivoted LU); a pivot below `1e-13` of the largest diagonal entry (a resonance of an
//! undamped system; an indefinite matrix that wants pivoting) falls back to nalgebra's
//! partially pivoted LU, which reports a singular matrix as [`ResponseError::Singular`].
//! Magnitudes are compared squared: `Complex::norm` is libm's overflow-safe `hypot`, which
//! took half of the sweep's time (perf), and nothing here comes near overflow.
//!
//! Units SI: m, rad, N, N·m, Hz.

// Index loops mirror the subscripts of the equations.
#![allow(clippy::needless_range_loop)]

use super::Phasor6;
use crate::error::ResponseError;
use crate::model::MountLayout;
use crate::mount_rate::{AxisRate, RateLaw};
use nalgebra::{Complex, Matrix6, Vector3};
use std::f64::consts::PI;

type C64 = Complex<f64>;

/// Most springs (local axes with a rate) of a split layout: 16 three-spring mounts.
pub const MAX_SPRINGS: usize = 48;
/// Most distinct fractional orders α summed as matrices (beyond: per-frequency springs).
pub const MAX_GROUPS: usize = 4;

/// How a spring's complex rate depends on frequency (`f > 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rate {
    /// The same at every `f > 0` (constant, hysteretic), N/m.
    Fixed(C64),
    /// `k + iωc` (Kelvin–Voigt), N/m and N·s/m.
    Viscous(f64, f64),
    /// `k₀ + k₁ ω^α e^{iαπ/2}` (fractional), `group` indexing the α.
    Power { k0: f64, k1: f64, group: usize },
    /// Evaluated per frequency from the layout's law.
    General,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Spring {
    mount: usize,
    axis: usize,
    /// `r` in vehicle axes.
    dir: [f64; 3],
    /// `p = Bᵀ r`.
    p: [f64; 6],
    /// The static rate, N/m.
    statik: f64,
    rate: Rate,
}

const NO_SPRING: Spring = Spring {
    mount: 0,
    axis: 0,
    dir: [0.0; 3],
    p: [0.0; 6],
    statik: 0.0,
    rate: Rate::General,
};

/// A layout's springs and summed matrices (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Split {
    n: usize,
    springs: [Spring; MAX_SPRINGS],
    /// `K_c` (upper triangle).
    constant: Matrix6<C64>,
    /// `C_kv` (upper triangle).
    viscous: Matrix6<f64>,
    /// `K(0) = Σ k_static p pᵀ`.
    statik: Matrix6<f64>,
    ng: usize,
    /// Per group: α and `(cos, sin)(απ/2)`.
    orders: [(f64, (f64, f64)); MAX_GROUPS],
    /// Per group: `K_α` (upper triangle).
    k_alpha: [Matrix6<f64>; MAX_GROUPS],
}

/// The per-frequency factors: `z_g = ω^α_g e^{iα_gπ/2}`.
pub type GroupFactors = [C64; MAX_GROUPS];

#[inline]
fn add_outer(m: &mut Matrix6<f64>, p: &[f64; 6], k: f64) {
    for r in 0..6 {
        for c in 0..6 {
            m[(r, c)] += k * p[r] * p[c];
        }
    }
}

impl Split {
    /// The split of `layout` about `cg`; `None` with more than [`MAX_SPRINGS`] springs.
    pub fn build(layout: &MountLayout, cg: &Vector3<f64>) -> Option<Box<Split>> {
        let mut s = Box::new(Split::empty());
        s.rebuild(layout, cg).then_some(s)
    }

    /// A split of no springs.
    pub fn empty() -> Split {
        Split {
            n: 0,
            springs: [NO_SPRING; MAX_SPRINGS],
            constant: Matrix6::zeros(),
            viscous: Matrix6::zeros(),
            statik: Matrix6::zeros(),
            ng: 0,
            orders: [(0.0, (0.0, 0.0)); MAX_GROUPS],
            k_alpha: [Matrix6::zeros(); MAX_GROUPS],
        }
    }

    /// Split `layout` about `cg` in place (allocation-free); `false` with more than
    /// [`MAX_SPRINGS`] springs.
    pub fn rebuild(&mut self, layout: &MountLayout, cg: &Vector3<f64>) -> bool {
        self.n = 0;
        self.ng = 0;
        self.constant = Matrix6::zeros();
        self.viscous = Matrix6::zeros();
        self.statik = Matrix6::zeros();
        for (i, m) in layout.mounts.iter().enumerate() {
            let d = m.position - cg;
            for a in 0..3 {
                let law = m.rate.law(a);
                let statik = m.rate.static_rate(a);
                if matches!(law, AxisRate::Constant(k) if *k == 0.0) {
                    continue;
                }
                if self.n == MAX_SPRINGS {
                    return false;
                }
                let r: Vector3<f64> = m.axes.column(a).into_owned();
                let dr = d.cross(&r);
                let p = [r.x, r.y, r.z, dr.x, dr.y, dr.z];
                let rate = self.rate_of(law);
                add_outer(&mut self.statik, &p, statik);
                let (k, extra) = match rate {
                    Rate::Fixed(k) => (k, None),
                    Rate::Viscous(k, c) => (C64::new(k, 0.0), Some((&mut self.viscous, c))),
                    Rate::Power { k0, k1, group } => {
                        (C64::new(k0, 0.0), Some((&mut self.k_alpha[group], k1)))
                    }
                    Rate::General => (C64::new(0.0, 0.0), None),
                };
                // Upper triangles only: `assemble` reads r ≤ c.
                for r in 0..6 {
                    let kp = k * p[r];
                    for c in r..6 {
                        self.constant[(r, c)] += kp * p[c];
                    }
                }
                if let Some((m, v)) = extra {
                    for r in 0..6 {
                        for c in r..6 {
                            m[(r, c)] += v * p[r] * p[c];
                        }
                    }
                }
                self.springs[self.n] = Spring {
                    mount: i,
                    axis: a,
                    dir: [r.x, r.y, r.z],
                    p,
                    statik,
                    rate,
                };
                self.n += 1;
            }
        }
        true
    }

    /// The split of one law (a new group for a new α while there is room).
    fn rate_of(&mut self, law: &AxisRate) -> Rate {
        let (l, s) = match law {
            AxisRate::Constant(k) => return Rate::Fixed(C64::new(*k, 0.0)),
            AxisRate::Curve { law, scale } => (law, *scale),
        };
        match **l {
            RateLaw::Hysteretic { k_dyn, eta, .. } => {
                Rate::Fixed(C64::new(k_dyn * s, k_dyn * s * eta))
            }
            RateLaw::KelvinVoigt { k, c } => Rate::Viscous(k * s, c * s),
            RateLaw::Fractional {
                k0,
                k1,
                alpha,
                cos_sin,
            } => {
                let group = match self.orders[..self.ng].iter().position(|g| g.0 == alpha) {
                    Some(g) => g,
                    None if self.ng < MAX_GROUPS => {
                        self.orders[self.ng] = (alpha, cos_sin);
                        self.k_alpha[self.ng] = Matrix6::zeros();
                        self.ng += 1;
                        self.ng - 1
                    }
                    None => return Rate::General,
                };
                Rate::Power {
                    k0: k0 * s,
                    k1: k1 * s,
                    group,
                }
            }
            _ => Rate::General,
        }
    }

    /// The group factors at `f_hz > 0`.
    #[inline]
    pub fn factors(&self, f_hz: f64) -> GroupFactors {
        let w = 2.0 * PI * f_hz;
        let mut z = [C64::new(0.0, 0.0); MAX_GROUPS];
        for g in 0..self.ng {
            let (alpha, (c, s)) = self.orders[g];
            let m = w.powf(alpha);
            z[g] = C64::new(m * c, m * s);
        }
        z
    }

    /// `A(f) = K*(f) + iω(C + C_kv) − ω²M` (`damping` is `C`), full.
    fn assemble(
        &self,
        layout: &MountLayout,
        f_hz: f64,
        z: &GroupFactors,
        mass: &Matrix6<f64>,
        damping: &Matrix6<f64>,
        a: &mut [[C64; 6]; 6],
    ) {
        if f_hz <= 0.0 {
            for r in 0..6 {
                for c in 0..6 {
                    a[r][c] = C64::new(self.statik[(r, c)], 0.0);
                }
            }
            return;
        }
        let w = 2.0 * PI * f_hz;
        let w2 = w * w;
        for r in 0..6 {
            for c in r..6 {
                let mut v = self.constant[(r, c)]
                    + C64::new(
                        -w2 * mass[(r, c)],
                        w * (damping[(r, c)] + self.viscous[(r, c)]),
                    );
                for g in 0..self.ng {
                    v += z[g] * self.k_alpha[g][(r, c)];
                }
                a[r][c] = v;
            }
        }
        for sp in &self.springs[..self.n] {
            if sp.rate != Rate::General {
                continue;
            }
            let k = layout.mounts[sp.mount].rate.law(sp.axis).dynamic(f_hz);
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

    /// Solve `A(f) x̂ = F̂` for the CG response (m, rad); `layout` is the layout this split
    /// was built from (its general laws are read). Allocation-free.
    pub fn solve(
        &self,
        layout: &MountLayout,
        f_hz: f64,
        z: &GroupFactors,
        mass: &Matrix6<f64>,
        damping: &Matrix6<f64>,
        load: &Phasor6,
    ) -> Result<Phasor6, ResponseError> {
        let mut a = [[C64::new(0.0, 0.0); 6]; 6];
        self.assemble(layout, f_hz, z, mass, damping, &mut a);
        let mut x = [C64::new(0.0, 0.0); 6];
        x.copy_from_slice(load.as_slice());
        if !ldlt_solve(&mut a, &mut x) {
            // Rebuilt (the factorisation spoiled it): rare.
            self.assemble(layout, f_hz, z, mass, damping, &mut a);
            let m = Matrix6::<C64>::from_fn(|r, c| a[r][c]);
            let sol = m.lu().solve(load).ok_or(ResponseError::Singular { f_hz })?;
            x.copy_from_slice(sol.as_slice());
        }
        if x.iter().any(|c| !(c.re.is_finite() && c.im.is_finite())) {
            return Err(ResponseError::Singular { f_hz });
        }
        Ok(Phasor6::from_column_slice(&x))
    }

    /// Per mount of `layout` (about `cg`), its deflection `B_i x̂` (m) and the force it
    /// exerts on the body `Σ_{s ∈ i} k*_s (r_s · B_i x̂) r_s` (N) at `f_hz`.
    #[allow(clippy::too_many_arguments)]
    pub fn mounts(
        &self,
        layout: &MountLayout,
        cg: &Vector3<f64>,
        f_hz: f64,
        z: &GroupFactors,
        x: &Phasor6,
        deflection: &mut [Vector3<C64>],
        force: &mut [Vector3<C64>],
    ) {
        let w = 2.0 * PI * f_hz;
        let t = Vector3::new(x[0], x[1], x[2]);
        let th = Vector3::new(x[3], x[4], x[5]);
        for (i, m) in layout.mounts.iter().enumerate() {
            let d = (m.position - cg).map(|v| C64::new(v, 0.0));
            deflection[i] = t + th.cross(&d);
            force[i] = Vector3::zeros();
        }
        for sp in &self.springs[..self.n] {
            let k = if f_hz <= 0.0 {
                C64::new(sp.statik, 0.0)
            } else {
                match sp.rate {
                    Rate::Fixed(k) => k,
                    Rate::Viscous(k, c) => C64::new(k, w * c),
                    Rate::Power { k0, k1, group } => C64::new(k0, 0.0) + z[group] * k1,
                    Rate::General => layout.mounts[sp.mount].rate.law(sp.axis).dynamic(f_hz),
                }
            };
            // p·x = r·(B x): the deflection along the spring's axis.
            let u = &deflection[sp.mount];
            let ks = k * (u[0] * sp.dir[0] + u[1] * sp.dir[1] + u[2] * sp.dir[2]);
            for j in 0..3 {
                force[sp.mount][j] += ks * sp.dir[j];
            }
        }
    }
}

/// Solve `A x = b` in place by `A = L D Lᵀ` (complex symmetric, no pivoting); `false` if
/// a pivot is below `1e-13` of the largest diagonal entry (`a` and `b` are then spoiled).
fn ldlt_solve(a: &mut [[C64; 6]; 6], b: &mut [C64; 6]) -> bool {
    let scale = (0..6).map(|i| a[i][i].norm_sqr()).fold(0.0, f64::max);
    let tiny = 1e-26 * scale;
    // dd: the pivots; d: their inverses.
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
        let y = m.lu().solve(&Phasor6::from_column_slice(&b)).unwrap();
        for i in 0..6 {
            assert!((x[i] - y[i]).norm() < 1e-12, "{i}");
        }
    }

    #[test]
    fn a_zero_pivot_is_refused() {
        let mut a = [[C64::new(0.0, 0.0); 6]; 6];
        for i in 1..6 {
            a[i][i] = C64::new(1.0, 0.0);
        }
        let mut b = [C64::new(1.0, 0.0); 6];
        assert!(!ldlt_solve(&mut a, &mut b));
    }
}
