//! Bounded test functions on the unit box with known minimisers, for tests and benches.
//!
//! | function | definition (`u ∈ [0,1]ⁿ`) | minimiser | minimum |
//! |---|---|---|---|
//! | [`ShiftedSphere`] | `Σ (u_d − c_d)²` | `c` | 0 |
//! | [`Rosenbrock`] | `x = −5 + 10u`, `Σ 100(x_{d+1} − x_d²)² + (1 − x_d)²` | `u = 0.6` | 0 |
//! | [`Rastrigin`] | `x = 10.24(u − c)`, `10n + Σ x_d² − 10 cos 2πx_d` | `c` | 0 |
//! | [`BoundaryQuadratic`] | `Σ (u_d − a_d)²`, some `a_d ∉ [0,1]` | `clamp(a, 0, 1)` | `Σ dist(a_d, [0,1])²` |
//! | [`Linear`] | `Σ g_d u_d` | `u_d = 0` if `g_d > 0`, 1 if `g_d < 0` | `Σ min(g_d, 0)` |
//! | [`NonFinite`] | wraps another; NaN, +∞, −∞ in three regions | that of the inner one, if outside the regions | |
//!
//! Rosenbrock on `[−5, 5]ⁿ` (Rosenbrock, Comput. J. 3 (1960) 175; n-D form of
//! Dixon & Szegő 1978); Rastrigin as in Törn & Žilinskas, "Global Optimization" (1989),
//! with range ±5.12 around the shifted optimum. All costs are dimensionless.

use super::objective::BatchObjective;

fn each_point(dim: usize, points: &[f64], out: &mut [f64], f: impl Fn(&[f64]) -> f64) {
    for (p, o) in points.chunks_exact(dim).zip(out.iter_mut()) {
        *o = f(p);
    }
}

/// `Σ (u_d − c_d)²`, minimum 0 at `c`.
#[derive(Clone, Debug)]
pub struct ShiftedSphere {
    /// Minimiser `c` (box units).
    pub centre: Vec<f64>,
}

impl BatchObjective for ShiftedSphere {
    fn dim(&self) -> usize {
        self.centre.len()
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        each_point(self.dim(), points, out, |u| {
            u.iter()
                .zip(&self.centre)
                .map(|(x, c)| (x - c) * (x - c))
                .sum()
        })
    }
}

/// n-D Rosenbrock on `x = −5 + 10u`; minimum 0 at `x = 1`, i.e. `u = 0.6`.
#[derive(Clone, Debug)]
pub struct Rosenbrock {
    /// Number of variables (≥ 2).
    pub dim: usize,
}

impl Rosenbrock {
    /// Lower end of the physical range of each variable.
    pub const LO: f64 = -5.0;
    /// Upper end of the physical range of each variable.
    pub const HI: f64 = 5.0;
    /// Box coordinate of the minimiser, `(1 − LO)/(HI − LO)`.
    pub const OPTIMUM_U: f64 = 0.6;

    /// The cost at one box point.
    pub fn value(u: &[f64]) -> f64 {
        let x = |i: usize| Self::LO + (Self::HI - Self::LO) * u[i];
        (0..u.len() - 1)
            .map(|i| {
                let (a, b) = (x(i), x(i + 1));
                100.0 * (b - a * a).powi(2) + (1.0 - a).powi(2)
            })
            .sum()
    }
}

impl BatchObjective for Rosenbrock {
    fn dim(&self) -> usize {
        self.dim
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        each_point(self.dim, points, out, Self::value)
    }
}

/// Shifted Rastrigin, `x = 10.24 (u − c)`: `10n + Σ x² − 10 cos(2πx)`, minimum 0 at `c`,
/// about 10ⁿ local minima in the box.
#[derive(Clone, Debug)]
pub struct Rastrigin {
    /// Minimiser `c` (box units).
    pub centre: Vec<f64>,
}

impl BatchObjective for Rastrigin {
    fn dim(&self) -> usize {
        self.centre.len()
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        let n = self.dim() as f64;
        each_point(self.dim(), points, out, |u| {
            10.0 * n
                + u.iter()
                    .zip(&self.centre)
                    .map(|(v, c)| {
                        let x = 10.24 * (v - c);
                        x * x - 10.0 * (2.0 * std::f64::consts::PI * x).cos()
                    })
                    .sum::<f64>()
        })
    }
}

/// `Σ (u_d − a_d)²` with an anchor `a` partly outside the box: the minimiser
/// `clamp(a, 0, 1)` lies on faces of the box.
#[derive(Clone, Debug)]
pub struct BoundaryQuadratic {
    /// Anchor `a` (box units, may lie outside `[0, 1]`).
    pub anchor: Vec<f64>,
}

impl BoundaryQuadratic {
    /// The minimiser `clamp(a, 0, 1)`.
    pub fn minimiser(&self) -> Vec<f64> {
        self.anchor.iter().map(|a| a.clamp(0.0, 1.0)).collect()
    }
    /// The minimum value `Σ (a_d − clamp(a_d))²`.
    pub fn minimum(&self) -> f64 {
        self.anchor
            .iter()
            .map(|a| (a - a.clamp(0.0, 1.0)).powi(2))
            .sum()
    }
}

impl BatchObjective for BoundaryQuadratic {
    fn dim(&self) -> usize {
        self.anchor.len()
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        each_point(self.dim(), points, out, |u| {
            u.iter()
                .zip(&self.anchor)
                .map(|(x, a)| (x - a) * (x - a))
                .sum()
        })
    }
}

/// `Σ g_d u_d`: minimised at a corner of the box.
#[derive(Clone, Debug)]
pub struct Linear {
    /// Gradient `g` (no zero entries, so that the minimiser is unique).
    pub gradient: Vec<f64>,
}

impl Linear {
    /// The minimising corner.
    pub fn minimiser(&self) -> Vec<f64> {
        self.gradient
            .iter()
            .map(|&g| if g < 0.0 { 1.0 } else { 0.0 })
            .collect()
    }
    /// The minimum value.
    pub fn minimum(&self) -> f64 {
        self.gradient.iter().map(|&g| g.min(0.0)).sum()
    }
}

impl BatchObjective for Linear {
    fn dim(&self) -> usize {
        self.gradient.len()
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        each_point(self.dim(), points, out, |u| {
            u.iter().zip(&self.gradient).map(|(x, g)| x * g).sum()
        })
    }
}

/// Wraps an objective and returns NaN where `u₀ > 0.85`, +∞ where `u₁ > 0.85`
/// and −∞ where `u₀ < 0.1` and `u₁ < 0.1` (needs `dim ≥ 2`); elsewhere the inner value.
/// Panics if it is ever asked for a point outside the box.
#[derive(Clone, Debug)]
pub struct NonFinite<T> {
    /// Objective used outside the three regions.
    pub inner: T,
}

impl<T: BatchObjective> BatchObjective for NonFinite<T> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        self.inner.eval_batch(points, out);
        for (u, o) in points.chunks_exact(self.dim()).zip(out.iter_mut()) {
            assert!(
                u.iter().all(|x| (0.0..=1.0).contains(x)),
                "point outside the box: {u:?}"
            );
            if u[0] > 0.85 {
                *o = f64::NAN;
            } else if u[1] > 0.85 {
                *o = f64::INFINITY;
            } else if u[0] < 0.1 && u[1] < 0.1 {
                *o = f64::NEG_INFINITY;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at<B: BatchObjective>(f: &B, u: &[f64]) -> f64 {
        let mut o = [0.0];
        f.eval_batch(u, &mut o);
        o[0]
    }

    #[test]
    fn known_minima() {
        assert_eq!(Rosenbrock::value(&[0.6; 10]), 0.0);
        assert!(Rosenbrock::value(&[0.5; 10]) > 0.0);
        let c = vec![0.3, 0.7, 0.45];
        assert!(at(&Rastrigin { centre: c.clone() }, &c).abs() < 1e-12);
        assert!(at(&Rastrigin { centre: c.clone() }, &[0.31, 0.7, 0.45]) > 0.1);
        let q = BoundaryQuadratic {
            anchor: vec![-0.2, 1.5, 0.3],
        };
        assert_eq!(q.minimiser(), vec![0.0, 1.0, 0.3]);
        assert!((at(&q, &q.minimiser()) - q.minimum()).abs() < 1e-15);
        assert!((q.minimum() - 0.29).abs() < 1e-12);
        let l = Linear {
            gradient: vec![1.0, -2.0],
        };
        assert_eq!(at(&l, &l.minimiser()), l.minimum());
    }
}
