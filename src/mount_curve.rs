//! A mount's nonlinear force–deflection curves, one per local direction, and its travel
//! and load limits: what the load cases (`load_solve`) read.
//!
//! Along local direction `a` with deflection `d` (m, positive along the axis; the mount
//! point's motion relative to the body) the spring force is
//!
//! `f(d) = k · g(d)`, `g(0) = 0`, `g′(0) = 1`,
//!
//! `k` the direction's **static rate** of the rate model (`mount_rate`), read when the
//! curve is evaluated: the curve's slope at zero is the static rate `K′(0)` by
//! construction, and scaling a rate (the optimizer's variables, tolerances) scales the
//! whole curve, as it does the rate laws. The reaction on the powertrain is `−f(d)`. The
//! shape `g` (m) is
//!
//! - linear: `g(d) = d` (the default: the linear statics of `statics`);
//! - progressive, per side `s` (negative, positive) a free travel `t_s` and a snubber
//!   ratio `ρ_s = k_snubber,s / k`: `g(d) = d` for `|d| ≤ t_s`, else
//!   `sign(d) (t_s + ρ_s (|d| − t_s))`; the snubber is engaged by `|d| − t_s`;
//! - a table of points `(d_j, g_j)`, strictly increasing in both, through `(0, 0)`,
//!   linear between points, each side scaled at validation so that its segment at zero
//!   has slope 1 (`problem::curve_spec`: within 1 % of the static rate). Beyond its end
//!   points a table **runs out**: it is continued with its last slope so that Newton's
//!   iterates stay defined, and an equilibrium there is an error.
//!
//! Each curve also gives its strain energy `k e(d)`, `e(d) = ∫₀ᵈ g`, convex since `g` is
//! increasing, and its tangent rate `k g′(d)` (exactly at a corner: a table's segment to
//! the right of the point, a progressive curve's free part).
//!
//! Units: m, N, N/m. Evaluation is allocation-free.

/// Side index of a negative deflection.
pub const NEGATIVE: usize = 0;
/// Side index of a positive deflection.
pub const POSITIVE: usize = 1;

/// A table's shape, normalised to slope 1 at zero (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CurveTable {
    /// Deflections `d_j`, m, strictly increasing, one of them 0.
    deflection_m: Vec<f64>,
    /// `g_j = f_j / k`, m, strictly increasing, 0 at `d = 0`.
    shape_m: Vec<f64>,
    /// `e_j = ∫₀^{d_j} g`, m².
    energy_m2: Vec<f64>,
}

impl CurveTable {
    /// The table from points `(d_j, g_j)` (m) already checked: at least two, strictly
    /// increasing, through `(0, 0)`.
    pub fn new(deflection_m: Vec<f64>, shape_m: Vec<f64>) -> Self {
        let n = deflection_m.len();
        let zero = deflection_m.iter().position(|d| *d == 0.0).unwrap_or(0);
        let mut energy_m2 = vec![0.0; n];
        let trapezoid = |j: usize| {
            0.5 * (shape_m[j] + shape_m[j + 1]) * (deflection_m[j + 1] - deflection_m[j])
        };
        for j in zero..n.saturating_sub(1) {
            energy_m2[j + 1] = energy_m2[j] + trapezoid(j);
        }
        for j in (0..zero).rev() {
            energy_m2[j] = energy_m2[j + 1] - trapezoid(j);
        }
        CurveTable {
            deflection_m,
            shape_m,
            energy_m2,
        }
    }

    /// The deflections, m.
    pub fn deflections_m(&self) -> &[f64] {
        &self.deflection_m
    }

    /// The shape values `g_j`, m.
    pub fn shape_m(&self) -> &[f64] {
        &self.shape_m
    }

    fn point(&self, d: f64) -> Shape {
        let x = &self.deflection_m;
        let n = x.len();
        // The segment [x_j, x_{j+1}] holding d (the end segments continue outwards).
        let j = x.partition_point(|&xi| xi <= d).clamp(1, n - 1) - 1;
        let slope = (self.shape_m[j + 1] - self.shape_m[j]) / (x[j + 1] - x[j]);
        let h = d - x[j];
        let beyond = if d > x[n - 1] {
            d - x[n - 1]
        } else if d < x[0] {
            x[0] - d
        } else {
            0.0
        };
        Shape {
            g: self.shape_m[j] + slope * h,
            slope,
            energy: self.energy_m2[j] + self.shape_m[j] * h + 0.5 * slope * h * h,
            snubber_m: 0.0,
            beyond_end_m: beyond,
        }
    }
}

/// One direction's curve shape (see the module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum AxisCurve {
    /// `g(d) = d`.
    #[default]
    Linear,
    /// Free travel and snubber ratio per side `[negative, positive]`.
    Progressive {
        /// Free travel `t_s`, m (> 0).
        free_travel_m: [f64; 2],
        /// `ρ_s = snubber rate / static rate` (> 0).
        snubber_ratio: [f64; 2],
    },
    /// A measured table.
    Table(CurveTable),
}

/// The shape at one deflection: `g`, `g′`, `e`, the snubber engagement and how far past
/// a table's end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// `g(d)`, m.
    pub g: f64,
    /// `g′(d)`.
    pub slope: f64,
    /// `e(d) = ∫₀ᵈ g`, m².
    pub energy: f64,
    /// `|d| − t_s` past the free travel (progressive), else 0, m.
    pub snubber_m: f64,
    /// How far past a table's end point (0 within it), m.
    pub beyond_end_m: f64,
}

impl AxisCurve {
    /// The shape at deflection `d` (m). Allocation-free.
    #[inline]
    pub fn shape(&self, d: f64) -> Shape {
        match self {
            AxisCurve::Linear => Shape {
                g: d,
                slope: 1.0,
                energy: 0.5 * d * d,
                snubber_m: 0.0,
                beyond_end_m: 0.0,
            },
            AxisCurve::Progressive {
                free_travel_m,
                snubber_ratio,
            } => {
                let side = usize::from(d >= 0.0);
                let (t, rho, x) = (free_travel_m[side], snubber_ratio[side], d.abs());
                let sign = if d >= 0.0 { 1.0 } else { -1.0 };
                if x <= t {
                    return AxisCurve::Linear.shape(d);
                }
                let s = x - t;
                Shape {
                    g: sign * (t + rho * s),
                    slope: rho,
                    energy: 0.5 * t * t + t * s + 0.5 * rho * s * s,
                    snubber_m: s,
                    beyond_end_m: 0.0,
                }
            }
            AxisCurve::Table(t) => t.point(d),
        }
    }

    /// The end of the curve on `side` ([`NEGATIVE`], [`POSITIVE`]) as a travel (m, > 0):
    /// a table's end point; `None` for the curves without an end.
    pub fn end_m(&self, side: usize) -> Option<f64> {
        match self {
            AxisCurve::Table(t) => Some(if side == NEGATIVE {
                -t.deflection_m[0]
            } else {
                t.deflection_m[t.deflection_m.len() - 1]
            }),
            _ => None,
        }
    }

    /// The free travel on `side` of a progressive curve, m (`None` for the others).
    pub fn free_travel_m(&self, side: usize) -> Option<f64> {
        match self {
            AxisCurve::Progressive { free_travel_m, .. } => Some(free_travel_m[side]),
            _ => None,
        }
    }

    /// `linear`, `progressive` or `table`.
    pub fn name(&self) -> &'static str {
        match self {
            AxisCurve::Linear => "linear",
            AxisCurve::Progressive { .. } => "progressive",
            AxisCurve::Table(_) => "table",
        }
    }
}

/// A mount's curves along u, v, w and its limits, SI.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MountCurves {
    /// The curve of each local direction.
    pub axes: [AxisCurve; 3],
    /// Travel limit per direction (either sense), m.
    pub max_deflection_m: [Option<f64>; 3],
    /// Load limit per direction (either sense), N.
    pub max_force_n: [Option<f64>; 3],
}

impl MountCurves {
    /// The end of travel of direction `axis` on `side`, m: the nearer of the table's end
    /// and the travel limit, if either is given.
    pub fn end_of_travel_m(&self, axis: usize, side: usize) -> Option<f64> {
        match (self.axes[axis].end_m(side), self.max_deflection_m[axis]) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn table() -> AxisCurve {
        // Slope 1 at zero on both sides, stiffer outwards.
        AxisCurve::Table(CurveTable::new(
            vec![-0.01, -0.004, 0.0, 0.005, 0.012],
            vec![-0.016, -0.004, 0.0, 0.005, 0.026],
        ))
    }

    fn progressive() -> AxisCurve {
        AxisCurve::Progressive {
            free_travel_m: [0.004, 0.006],
            snubber_ratio: [5.0, 8.0],
        }
    }

    /// `g` is the derivative of `e` and `g′` that of `g` (central differences, away from
    /// corners), and the curves are continuous and increasing.
    #[test]
    fn energy_force_and_tangent_agree() {
        for c in [AxisCurve::Linear, table(), progressive()] {
            let mut last = f64::NEG_INFINITY;
            for i in -140..=140 {
                let d = i as f64 * 1e-4 + 3.3e-6;
                let s = c.shape(d);
                assert!(s.g > last, "{} not increasing at {d}", c.name());
                last = s.g;
                let h = 1e-8;
                let (a, b) = (c.shape(d - h), c.shape(d + h));
                if (a.slope - b.slope).abs() < 1e-12 {
                    assert_relative_eq!((b.energy - a.energy) / (2.0 * h), s.g, epsilon = 1e-9);
                    assert_relative_eq!((b.g - a.g) / (2.0 * h), s.slope, epsilon = 1e-6);
                }
            }
            assert_eq!(c.shape(0.0).slope, 1.0);
            assert_eq!(c.shape(0.0).g, 0.0);
            assert_eq!(c.shape(0.0).energy, 0.0);
        }
    }

    #[test]
    fn progressive_closed_form_and_snubber() {
        let c = progressive();
        let s = c.shape(0.010);
        assert_relative_eq!(s.g, 0.006 + 8.0 * 0.004, epsilon = 1e-15);
        assert_relative_eq!(s.snubber_m, 0.004, epsilon = 1e-15);
        let s = c.shape(-0.005);
        assert_relative_eq!(s.g, -(0.004 + 5.0 * 0.001), epsilon = 1e-15);
        assert_relative_eq!(s.snubber_m, 0.001, epsilon = 1e-15);
        assert_eq!(c.shape(0.0059).snubber_m, 0.0);
        assert_eq!(c.end_m(POSITIVE), None);
    }

    #[test]
    fn table_runs_out_past_its_ends() {
        let c = table();
        assert_eq!(c.shape(0.012).beyond_end_m, 0.0);
        assert_relative_eq!(c.shape(0.015).beyond_end_m, 0.003, epsilon = 1e-15);
        assert_relative_eq!(c.shape(-0.011).beyond_end_m, 0.001, epsilon = 1e-15);
        // Continued with the last slope: (0.026 − 0.005) / 0.007 = 3.
        assert_relative_eq!(c.shape(0.015).g, 0.026 + 3.0 * 0.003, epsilon = 1e-15);
        assert_eq!(c.end_m(NEGATIVE), Some(0.01));
        let m = MountCurves {
            axes: [AxisCurve::Linear, c, AxisCurve::Linear],
            max_deflection_m: [None, Some(0.008), None],
            max_force_n: [None; 3],
        };
        assert_eq!(m.end_of_travel_m(1, POSITIVE), Some(0.008));
        assert_eq!(m.end_of_travel_m(0, POSITIVE), None);
    }
}
