//! The fast path of `at_mode`: each mode's fixed point `K′(f) φ = (2πf)² M φ` by
//! Rayleigh-quotient iteration in the static modal basis, with the frequency updated by
//! secant steps along the way.
//!
//! # Method
//! With `W` the static modes (`Wᵀ M W = I`, `Wᵀ K(0) W = Λ`) and `φ = W y`, the storage
//! stiffness at `f` is, exactly,
//!
//! ```text
//! A(f) = Wᵀ K′(f) W = Λ + Σ_s (k_s(f) − k_s(0)) p_s p_sᵀ,   p_s = Wᵀ h_s,
//! h_s = [r; d × r]
//! ```
//!
//! over the springs `s` whose storage rate depends on frequency (`r` the spring's local
//! axis, `d` the mount's position from the CG: the rank-one form of
//! `K = Σ Bᵀ R diag(k) Rᵀ B`, [`crate::model::MountLayout::stiffness_matrix`]). The
//! projections `p_s` are formed once per layout. Springs whose storage rises as
//! `k_s(f) − k_s(0) = c_s ω^α` (fractional; hysteretic with α = 0:
//! [`AxisRate::storage_rise_power`]) are summed per order, `P_α = Σ c_s p_s p_sᵀ`, so that
//! `A(f)` and the quotient below cost one `powf` per order and 21 products per group, not
//! per spring; other laws (tables, hydraulic, Maxwell) are read spring by spring.
//!
//! For mode `j`, from `y = e_j` and the static frequency, each step (Rayleigh functional
//! iteration, the nonlinear Rayleigh-quotient iteration of a symmetric problem):
//! `f ← p(y)`, the frequency with `(2πf)² = yᵀ A(f) y` (a scalar fixed point by
//! [`own_frequency`], cheap: `yᵀ P_α y` and `(p_sᵀ y)²` are formed once per step); then
//! `σ = yᵀ A(f) y`, `(A − σI) = L D Lᵀ` with coordinate `j` eliminated last, and
//! `y ← (A − σI)⁻¹ y / ‖·‖` (inverse iteration: cubic convergence of `y`). Converged when
//! `|√σ/2π − f| ≤ 10⁻¹⁰ f` (as the general path) and `‖A y − σ y‖ ≤ 10⁻¹¹ σ`: then
//! `(σ, W y)` is an eigenpair of `K′(f)` to round-off. Where every law is proportional to
//! the static rates (one fractional order, one hysteretic ratio) the static shapes are
//! exact and one step converges.
//!
//! **The rank** (mode `j` is the `j`-th lowest at its own frequency, the module rule of
//! [`super`]): the first five pivots of `L D Lᵀ` are those of `A − σI` without row and
//! column `j`, whose eigenvalues interlace `A`'s (Cauchy); while they stay clear of zero
//! (`|d_i| ≥ 10⁻³ σ`) the number of negative ones is the number of `A`'s eigenvalues below
//! `σ` other than the one at `σ`, and must be `j`. A step that finds a small pivot (close
//! modes), a wrong rank, a frequency outside `(0, AT_MODE_MAX_HZ]` or no convergence in
//! [`MAX_STEPS`] steps returns `None`, and the caller takes the general iteration (a full
//! modal solve per step), which also gives the errors. Allocation-free.
//!
//! References: Parlett, *The Symmetric Eigenvalue Problem*, §4.6 (Rayleigh-quotient
//! iteration) and §3.3 (Sylvester inertia, Cauchy interlacing); Voss, *Nonlinear
//! eigenvalue problems*, Handbook of Linear Algebra ch. 115 (Rayleigh functionals).

// Index loops mirror the subscripts of the equations.
#![allow(clippy::needless_range_loop)]

use super::{own_frequency, ModalRateError, AT_MODE_TOLERANCE};
use crate::model::MountLayout;
use crate::mount_rate::AxisRate;
use nalgebra::{Matrix6, Vector3, Vector6};
use std::f64::consts::PI;

/// Steps per mode before the general iteration takes over.
pub const MAX_STEPS: u32 = 16;
/// Converged eigen residual, relative to `σ`.
const RESIDUAL: f64 = 1e-11;
/// Smallest pivot (relative to `σ`) of the five coordinates other than the mode's own.
const MIN_PIVOT: f64 = 1e-3;
/// The most distinct orders α summed as groups; further ones count as single springs.
const MAX_GROUPS: usize = 4;
/// The most single springs (laws without a power rise: tables, hydraulic, Maxwell) of
/// the fast path; a layout with more takes the general iteration.
pub const MAX_SPRINGS: usize = 24;

/// Packed index of `(i, k)`, `i ≤ k`, row by row of the upper triangle: the layout of
/// `eigen6::lanes::packed_index` without its symmetric swap (every call here has
/// `i ≤ k`; measured together with the point matrix above, the shared forms were slower).
#[inline]
fn packed(i: usize, k: usize) -> usize {
    i * (11 - i) / 2 + k
}

/// Springs whose storage rises as `c ω^α`, summed: `P = Σ c_s p_s p_sᵀ` (packed upper).
#[derive(Clone, Copy)]
struct Group {
    alpha: f64,
    p: [f64; 21],
}

/// One spring of another law: its projection on the static modes and its law.
#[derive(Clone, Copy)]
struct Spring<'a> {
    p: [f64; 6],
    k0: f64,
    law: &'a AxisRate,
}

/// The frequency-dependent springs of a layout in the static modal basis: `A(f) = Λ +
/// Σ_groups ω^α P_g + Σ_springs (k_s(f) − k_s(0)) p_s p_sᵀ`.
pub struct Springs<'a> {
    /// False when the layout has more single springs than room.
    complete: bool,
    lambda: [f64; 6],
    ng: usize,
    groups: [Group; MAX_GROUPS],
    n: usize,
    springs: [Option<Spring<'a>>; MAX_SPRINGS],
}

impl<'a> Springs<'a> {
    /// The springs of `layout` (CG `cg`, m) whose storage rate depends on frequency,
    /// projected on the static modes `w` (columns, `Wᵀ M W = I`) of eigenvalues `lambda`
    /// (rad²/s²). With more than [`MAX_SPRINGS`] single springs it is left incomplete
    /// and [`Self::mode`] declines every mode.
    pub fn new(
        layout: &'a MountLayout,
        cg: &Vector3<f64>,
        w: &Matrix6<f64>,
        lambda: &Vector6<f64>,
    ) -> Self {
        let mut out = Springs {
            complete: true,
            lambda: (*lambda).into(),
            ng: 0,
            groups: [Group {
                alpha: 0.0,
                p: [0.0; 21],
            }; MAX_GROUPS],
            n: 0,
            springs: [None; MAX_SPRINGS],
        };
        for m in &layout.mounts {
            let d = m.position - cg;
            for a in 0..3 {
                let law = m.rate.law(a);
                if law.has_constant_storage() {
                    continue;
                }
                // h = Bᵀ r = [r; d × r] (`MountLayout::point_matrix`'s transpose, written
                // out: building B and multiplying was slower in five of six interleaved
                // bench rounds), p = Wᵀ h.
                let r = m.axes.column(a).into_owned();
                let dr = d.cross(&r);
                let h = [r[0], r[1], r[2], dr[0], dr[1], dr[2]];
                let p: [f64; 6] = std::array::from_fn(|c| (0..6).map(|i| w[(i, c)] * h[i]).sum());
                if let Some((c, alpha)) = law.storage_rise_power() {
                    if let Some(g) = out.group(alpha) {
                        for i in 0..6 {
                            for k in i..6 {
                                g.p[packed(i, k)] += c * p[i] * p[k];
                            }
                        }
                        continue;
                    }
                }
                if out.n == MAX_SPRINGS {
                    out.complete = false;
                    return out;
                }
                out.springs[out.n] = Some(Spring {
                    p,
                    k0: law.static_rate(),
                    law,
                });
                out.n += 1;
            }
        }
        out
    }

    /// The group of order `alpha` (a new one while there is room).
    fn group(&mut self, alpha: f64) -> Option<&mut Group> {
        if let Some(i) = self.groups[..self.ng].iter().position(|g| g.alpha == alpha) {
            return Some(&mut self.groups[i]);
        }
        if self.ng == MAX_GROUPS {
            return None;
        }
        self.groups[self.ng].alpha = alpha;
        self.ng += 1;
        Some(&mut self.groups[self.ng - 1])
    }

    /// `ω^α` of each group at `f_hz` (`α = 0`: 1).
    #[inline]
    fn powers(&self, f_hz: f64) -> [f64; MAX_GROUPS] {
        let w = 2.0 * PI * f_hz;
        std::array::from_fn(|g| {
            let alpha = self.groups[g].alpha;
            if g < self.ng && alpha != 0.0 {
                w.powf(alpha)
            } else {
                1.0
            }
        })
    }

    /// `A(f)` (module docs), full 6×6.
    fn matrix_at(&self, f_hz: f64) -> [[f64; 6]; 6] {
        let mut a = [[0.0; 6]; 6];
        for i in 0..6 {
            a[i][i] = self.lambda[i];
        }
        let pw = self.powers(f_hz);
        for (g, gr) in self.groups[..self.ng].iter().enumerate() {
            for i in 0..6 {
                for k in i..6 {
                    a[i][k] += pw[g] * gr.p[packed(i, k)];
                }
            }
        }
        for s in self.springs[..self.n].iter().flatten() {
            let dk = s.law.storage(f_hz) - s.k0;
            for i in 0..6 {
                let di = dk * s.p[i];
                for k in i..6 {
                    a[i][k] += di * s.p[k];
                }
            }
        }
        for i in 0..6 {
            for k in 0..i {
                a[i][k] = a[k][i];
            }
        }
        a
    }

    /// The Rayleigh functional of `y` (module docs): the frequency `f` (Hz) with
    /// `(2πf)² = yᵀ A(f) y`, by [`own_frequency`] from `f_start`; `None` if it has none.
    fn functional(&self, y: &[f64; 6], f_start: f64) -> Option<f64> {
        let quad = |p: &[f64; 21]| {
            let mut q = 0.0;
            for i in 0..6 {
                q += p[packed(i, i)] * y[i] * y[i];
                for k in i + 1..6 {
                    q += 2.0 * p[packed(i, k)] * y[i] * y[k];
                }
            }
            q
        };
        let cg: [f64; MAX_GROUPS] = std::array::from_fn(|g| {
            if g < self.ng {
                quad(&self.groups[g].p)
            } else {
                0.0
            }
        });
        let mut cs = [0.0; MAX_SPRINGS];
        for (c, s) in cs.iter_mut().zip(self.springs[..self.n].iter().flatten()) {
            let py: f64 = (0..6).map(|i| s.p[i] * y[i]).sum();
            *c = py * py;
        }
        let base: f64 = (0..6).map(|i| self.lambda[i] * y[i] * y[i]).sum();
        let q = |f: f64| {
            let pw = self.powers(f);
            let mut q = base;
            for g in 0..self.ng {
                q += pw[g] * cg[g];
            }
            for (c, s) in cs.iter().zip(self.springs[..self.n].iter().flatten()) {
                q += (s.law.storage(f) - s.k0) * c;
            }
            Ok::<_, ModalRateError>((q.max(0.0).sqrt() / (2.0 * PI), ()))
        };
        own_frequency(1, f_start, q).ok().map(|(f, (), _)| f)
    }

    /// Mode `j`'s fixed point from its static frequency `f_static` (Hz): `(f, σ, y, steps)`
    /// with `y` in the static basis (`φ = W y`), or `None` for the general iteration
    /// (module docs).
    pub fn mode(&self, j: usize, f_static: f64) -> Option<(f64, f64, [f64; 6], u32)> {
        if !self.complete {
            return None;
        }
        let mut y = [0.0; 6];
        y[j] = 1.0;
        let mut f = f_static;
        for step in 1..=MAX_STEPS {
            f = self.functional(&y, f)?;
            let a = self.matrix_at(f);
            let ay: [f64; 6] = std::array::from_fn(|i| (0..6).map(|k| a[i][k] * y[k]).sum());
            let sigma: f64 = (0..6).map(|i| y[i] * ay[i]).sum();
            if !(sigma > 0.0 && sigma.is_finite()) {
                return None;
            }
            let res = (0..6)
                .map(|i| (ay[i] - sigma * y[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let ldl = Shifted::factor(&a, sigma, j)?;
            if ldl.negatives_before_last() != j {
                return None;
            }
            let g = sigma.sqrt() / (2.0 * PI);
            if (g - f).abs() <= AT_MODE_TOLERANCE * f && res <= RESIDUAL * sigma {
                return Some((f, sigma, y, step));
            }
            y = ldl.solve(&y)?;
        }
        None
    }
}

/// `A − σI = L D Lᵀ` in the order that eliminates the mode's own coordinate last.
struct Shifted {
    sigma: f64,
    order: [usize; 6],
    l: [[f64; 6]; 6],
    d: [f64; 6],
}

impl Shifted {
    /// `None` when a pivot of the other five coordinates is within `10⁻³ σ` of zero.
    fn factor(a: &[[f64; 6]; 6], sigma: f64, j: usize) -> Option<Self> {
        let mut order = [j; 6];
        for (k, i) in (0..6).filter(|&i| i != j).enumerate() {
            order[k] = i;
        }
        // Permuted shifted matrix, then an in-place LDLᵀ (no pivoting: the order is chosen).
        let mut b = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in 0..6 {
                b[r][c] = a[order[r]][order[c]];
            }
            b[r][r] -= sigma;
        }
        let mut l = [[0.0; 6]; 6];
        let mut d = [0.0; 6];
        for c in 0..6 {
            let mut dc = b[c][c];
            for k in 0..c {
                dc -= l[c][k] * l[c][k] * d[k];
            }
            let clear = dc.abs() >= MIN_PIVOT * sigma; // false for NaN too
            if c < 5 && !clear {
                return None;
            }
            d[c] = dc;
            l[c][c] = 1.0;
            for r in c + 1..6 {
                let mut v = b[r][c];
                for k in 0..c {
                    v -= l[r][k] * l[c][k] * d[k];
                }
                l[r][c] = if c < 5 { v / dc } else { 0.0 };
            }
        }
        Some(Shifted { sigma, order, l, d })
    }

    /// Negative pivots among the first five: `A`'s eigenvalues below `σ` besides the one
    /// at `σ` (module docs).
    fn negatives_before_last(&self) -> usize {
        self.d[..5].iter().filter(|&&x| x < 0.0).count()
    }

    /// `(A − σI)⁻¹ y`, normalised; `None` if not finite.
    fn solve(&self, y: &[f64; 6]) -> Option<[f64; 6]> {
        let mut z: [f64; 6] = std::array::from_fn(|r| y[self.order[r]]);
        for r in 0..6 {
            for k in 0..r {
                z[r] -= self.l[r][k] * z[k];
            }
        }
        // The last pivot is (nearly) zero by design: inverse iteration. One below
        // `ε σ` is taken as `ε σ`, which only scales the result and keeps it finite.
        let floor = f64::EPSILON * self.sigma;
        for r in 0..6 {
            let dr = if r == 5 && self.d[r].abs() < floor {
                floor
            } else {
                self.d[r]
            };
            z[r] /= dr;
        }
        for r in (0..6).rev() {
            for k in r + 1..6 {
                z[r] -= self.l[k][r] * z[k];
            }
        }
        let big = z.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let norm = big * z.iter().map(|x| (x / big).powi(2)).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        let mut out = [0.0; 6];
        for r in 0..6 {
            out[self.order[r]] = z[r] / norm;
        }
        Some(out)
    }
}

/// The rank the shifted factorisation of `a − σI` gives mode `j` (its negative pivots
/// among the other five coordinates), `None` when it declines (a small pivot). For the
/// tests of [`super`].
#[cfg(test)]
pub(super) fn rank(a: &[[f64; 6]; 6], sigma: f64, j: usize) -> Option<usize> {
    Shifted::factor(a, sigma, j).map(|l| l.negatives_before_last())
}
