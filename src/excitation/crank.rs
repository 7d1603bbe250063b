//! Unbalanced inertia forces and couples of the crank train, order by order.
//!
//! # Frame and phase
//! Right-handed engine axes `(e_a, e_b, e_c)`: `e_a` along the crank axis (the crank turns
//! positively about it), `e_c` the reference cylinder axis (pointing from the crank to
//! the head; usually the vertical, tilted for a slanted engine; perpendicular to `e_a`),
//! and `e_b = e_c × e_a`. A direction at angle `α` from `e_c`, turned about `e_a` in the
//! sense of rotation, is `cos α e_c − sin α e_b`. Crank angle `θ = ωt`; at `t = 0`
//! cylinder 1's crank pin points along `e_c` (its top dead centre when its bank angle is
//! 0). A cylinder `i` has its position `x_i` along `e_a` (m, from the reference point `O`
//! on the crank axis), its throw `φ_i` (the pin's angle ahead of cylinder 1's, in the
//! sense of rotation) and its bank angle `ψ_i` (its axis `c_i = cos ψ_i e_c − sin ψ_i e_b`).
//! Its crank angle from its own axis is `β_i = θ + φ_i − ψ_i`.
//!
//! # Slider-crank kinematics (exact)
//! With crank radius `r`, conrod length `l`, `λ = r/l`, the piston's distance from the
//! crank centre along `c_i` is `s(β) = r cos β + l √(1 − λ² sin² β)`, and
//!
//! ```text
//! −s̈ / (r ω²) = a(β) = cos β + λ cos 2β / √u + λ³ sin² 2β / (4 u^{3/2}),  u = 1 − λ² sin² β
//! ```
//!
//! (constant ω). `a` is even and 2π-periodic: `a(β) = Σ_n A_n cos nβ` with only odd
//! `n = 1` and even `n` present; `A_1 = 1` and, to `O(λ⁵)`,
//! `A_2 = λ + λ³/4 + 15λ⁵/128`, `A_4 = −(λ³/4 + 3λ⁵/16)`, `A_6 = 9λ⁵/128`
//! (Taylor, *The Internal-Combustion Engine in Theory and Practice*, vol. 2, ch. 8).
//! **We compute the exact `A_n`**: the cosine coefficients of `a(β)` by a 256-point
//! trapezoidal rule, exact to round-off for this analytic periodic function. At
//! `λ = 0.3` the exact `A_2` is 2.3 % above the first-order `λ`.
//!
//! # Forces and couples on the powertrain
//! The reciprocating mass `m` of a cylinder (piston, pin, rings, about ⅓ of the rod)
//! accelerates by `s̈ c_i` relative to the block, so the rigid powertrain is excited by
//! `F_i = −m s̈ c_i = m r ω² a(β_i) c_i`, acting on the cylinder's axis through the crank
//! axis at `x_i e_a`; about `O` its moment is `x_i e_a × F_i`. Order `n` (frequency
//! `n ω / 2π`) of the sum over cylinders is the phasor (`F_n(t) = Re(F̂_n e^{inωt})`)
//!
//! ```text
//! F̂_n = m r ω² A_n Σ_i e^{in(φ_i − ψ_i)} c_i,   M̂_n = m r ω² A_n Σ_i x_i e^{in(φ_i − ψ_i)} e_a × c_i
//! ```
//!
//! Rotating masses are taken as balanced by the crank's counterweights; an extra
//! counterweight of `k_cw m r` opposite each pin (`counterweight_fraction`) adds the
//! first-order rotating force `−k_cw m r ω² (cos(θ+φ_i) e_c − sin(θ+φ_i) e_b)` at `x_i`,
//! which moves part of a first-order reciprocating couple to the other axis (the usual
//! compromise of an inline-3). Not included here: the gas and inertia torques about the
//! crank axis (the firing torque is [`super::firing`]).
//!
//! # Layouts ([`CylinderLayout`])
//! Cylinders at a pitch `p` along `e_a`, centred on `O`:
//! - inline-2 (throws 0/0: pistons together, even firing) — 1st and 2nd-order forces
//!   `2 m r ω² A_n`, no couples;
//! - inline-3 (0/240/120) — no free forces of orders 1 and 2; couples about `e_b`
//!   `√3 m r ω² p` (1st) and `√3 m r ω² A_2 p` (2nd);
//! - inline-4 (0/180/180/0) — no 1st order; 2nd-order force `4 m r ω² A_2 e_c`
//!   (`≈ 4 m r ω² λ`);
//! - inline-5 (0/144/216/288/72, firing 1-2-4-5-3) — no free forces of orders 1 and 2;
//!   1st and 2nd-order couples;
//! - inline-6 (0/120/240/240/120/0) — forces and couples of orders 1, 2 and 4 balanced;
//! - V6, 60° (two inline-3 banks at ±30°, each right-bank pin 60° behind its partner:
//!   split pins, even firing) and V6, 90° (±45°, pins split by 30°, even firing) — no
//!   free forces of orders 1 and 2;
//! - V8 cross-plane (pins 0/90/270/180, two cylinders per pin at ±45°) — no free forces
//!   of orders 1 and 2, no 2nd-order couple; a 1st-order couple of constant magnitude that
//!   turns with the crank (cancelled in practice by counterweights).
//!
//! Units: kg, m, rad, rad/s, N, N·m. Every layout is checked in the tests against a
//! direct sum over the cylinders of the slider-crank positions (`s(β)` from the geometry,
//! its order-`n` coefficient times `−(nω)²`), which shares nothing with the closed form
//! of `a(β)` above.

// Index loops mirror the subscripts of the equations.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Complex, Unit, Vector3};
use std::f64::consts::PI;

/// Points of the trapezoidal rule of the harmonic coefficients.
const FOURIER_POINTS: usize = 256;

/// The named cylinder layouts (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CylinderLayout {
    /// Inline, 2 to 6 cylinders.
    Inline(u32),
    /// V6 with a 60° bank angle.
    V6Deg60,
    /// V6 with a 90° bank angle.
    V6Deg90,
    /// V8 with a cross-plane crank.
    V8CrossPlane,
}

/// One cylinder: position along the crank axis (m), throw and bank angle (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Position along `e_a` from the reference point, m.
    pub x: f64,
    /// Throw `φ`: the pin's angle ahead of cylinder 1's, rad.
    pub throw: f64,
    /// Bank angle `ψ` of the cylinder axis from `e_c` about `e_a`, rad.
    pub bank: f64,
}

impl CylinderLayout {
    /// The number of cylinders.
    pub fn cylinders(&self) -> u32 {
        match self {
            CylinderLayout::Inline(n) => *n,
            CylinderLayout::V6Deg60 | CylinderLayout::V6Deg90 => 6,
            CylinderLayout::V8CrossPlane => 8,
        }
    }

    /// The cylinders at pitch `pitch` (m) between adjacent pins, centred on the reference
    /// point; `None` for an inline count outside 2–6.
    pub fn cylinders_at(&self, pitch: f64) -> Option<Vec<Cylinder>> {
        let deg = PI / 180.0;
        let row = |throws: &[f64], bank: f64, lag: f64| -> Vec<Cylinder> {
            let n = throws.len() as f64;
            throws
                .iter()
                .enumerate()
                .map(|(i, t)| Cylinder {
                    x: (i as f64 - (n - 1.0) / 2.0) * pitch,
                    throw: (t - lag) * deg,
                    bank: bank * deg,
                })
                .collect()
        };
        let i3 = [0.0, 240.0, 120.0];
        Some(match *self {
            CylinderLayout::Inline(2) => row(&[0.0, 0.0], 0.0, 0.0),
            CylinderLayout::Inline(3) => row(&i3, 0.0, 0.0),
            CylinderLayout::Inline(4) => row(&[0.0, 180.0, 180.0, 0.0], 0.0, 0.0),
            CylinderLayout::Inline(5) => row(&[0.0, 144.0, 216.0, 288.0, 72.0], 0.0, 0.0),
            CylinderLayout::Inline(6) => row(&[0.0, 120.0, 240.0, 240.0, 120.0, 0.0], 0.0, 0.0),
            CylinderLayout::Inline(_) => return None,
            CylinderLayout::V6Deg60 => [row(&i3, -30.0, 0.0), row(&i3, 30.0, 60.0)].concat(),
            CylinderLayout::V6Deg90 => [row(&i3, -45.0, 0.0), row(&i3, 45.0, 30.0)].concat(),
            CylinderLayout::V8CrossPlane => {
                let pins = [0.0, 90.0, 270.0, 180.0];
                [row(&pins, -45.0, 0.0), row(&pins, 45.0, 0.0)].concat()
            }
        })
    }
}

/// A crank train: its reciprocating masses, geometry and cylinders.
#[derive(Debug, Clone, PartialEq)]
pub struct CrankTrain {
    /// Reciprocating mass per cylinder, kg.
    pub reciprocating_mass: f64,
    /// Crank radius `r`, m.
    pub crank_radius: f64,
    /// Conrod length `l` (centre to centre), m; `l > r`.
    pub conrod_length: f64,
    /// Extra counterweight per pin as a fraction of `m r` (module docs; 0 = rotating
    /// masses balanced, nothing more).
    pub counterweight_fraction: f64,
    /// The cylinders.
    pub cylinders: Vec<Cylinder>,
}

/// One order's force and moment phasors about the reference point, in engine axes
/// `(e_a, e_b, e_c)` components: `F(t) = Re(F̂ e^{inωt})` (N), `M(t)` likewise (N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrderLoad {
    /// The order `n` (per crank revolution).
    pub order: u32,
    /// `F̂` along `e_a`, `e_b`, `e_c`, N.
    pub force: [Complex<f64>; 3],
    /// `M̂` about `e_a`, `e_b`, `e_c`, N·m.
    pub moment: [Complex<f64>; 3],
}

impl OrderLoad {
    /// The largest magnitude of the force over a revolution, N: `max_t |Re(F̂ e^{iτ})|`.
    pub fn force_peak(&self) -> f64 {
        peak(&self.force)
    }

    /// The largest magnitude of the moment over a revolution, N·m.
    pub fn moment_peak(&self) -> f64 {
        peak(&self.moment)
    }
}

/// `max_τ |Re(v e^{iτ})|` of a complex 3-vector: the semi-major axis of its ellipse.
pub fn peak(v: &[Complex<f64>; 3]) -> f64 {
    // Re(v e^{iτ}) = a cos τ − b sin τ; |·|² = A cos² + B sin² − 2C sin cos, max =
    // (A + B)/2 + √(((A − B)/2)² + C²).
    let a: Vector3<f64> = Vector3::new(v[0].re, v[1].re, v[2].re);
    let b: Vector3<f64> = Vector3::new(v[0].im, v[1].im, v[2].im);
    let (aa, bb, ab) = (a.dot(&a), b.dot(&b), a.dot(&b));
    ((aa + bb) / 2.0 + (((aa - bb) / 2.0).powi(2) + ab * ab).sqrt())
        .max(0.0)
        .sqrt()
}

/// The harmonic coefficients `A_1 … A_max` of `a(β)` (module docs) for `λ = r/l`.
pub fn harmonics(lambda: f64, max_order: usize) -> Vec<f64> {
    let n = FOURIER_POINTS;
    let a = |b: f64| {
        let u = 1.0 - (lambda * b.sin()).powi(2);
        b.cos()
            + lambda * (2.0 * b).cos() / u.sqrt()
            + lambda.powi(3) * (2.0 * b).sin().powi(2) / (4.0 * u.powf(1.5))
    };
    let samples: Vec<f64> = (0..n).map(|k| a(2.0 * PI * k as f64 / n as f64)).collect();
    (1..=max_order)
        .map(|order| {
            let s: f64 = samples
                .iter()
                .enumerate()
                .map(|(k, v)| v * (2.0 * PI * (order * k) as f64 / n as f64).cos())
                .sum();
            2.0 * s / n as f64
        })
        .collect()
}

impl CrankTrain {
    /// `λ = r/l`.
    pub fn lambda(&self) -> f64 {
        self.crank_radius / self.conrod_length
    }

    /// The loads of orders `1 ..= max_order` at crank speed `omega` (rad/s).
    pub fn orders(&self, omega: f64, max_order: u32) -> Vec<OrderLoad> {
        let amp = self.harmonics(max_order as usize);
        let scale = self.reciprocating_mass * self.crank_radius * omega * omega;
        (1..=max_order)
            .map(|n| {
                let mut force = [Complex::new(0.0, 0.0); 3];
                let mut moment = [Complex::new(0.0, 0.0); 3];
                for c in &self.cylinders {
                    let e = Complex::from_polar(
                        scale * amp[n as usize - 1],
                        n as f64 * (c.throw - c.bank),
                    );
                    // c_i = cos ψ e_c − sin ψ e_b; e_a × c_i = −cos ψ e_b − sin ψ e_c.
                    let (s, co) = c.bank.sin_cos();
                    force[1] -= e * s;
                    force[2] += e * co;
                    moment[1] -= e * (c.x * co);
                    moment[2] -= e * (c.x * s);
                }
                if n == 1 && self.counterweight_fraction != 0.0 {
                    // −k m r ω² (cos(θ+φ) e_c − sin(θ+φ) e_b) = Re(−k m r ω² e^{iφ}(e_c + i e_b) e^{iθ}).
                    for c in &self.cylinders {
                        let e = Complex::from_polar(-self.counterweight_fraction * scale, c.throw);
                        let (fb, fc) = (e * Complex::new(0.0, 1.0), e);
                        force[1] += fb;
                        force[2] += fc;
                        // x e_a × (f_b e_b + f_c e_c) = x (f_b e_c − f_c e_b).
                        moment[2] += fb * c.x;
                        moment[1] -= fc * c.x;
                    }
                }
                OrderLoad {
                    order: n,
                    force,
                    moment,
                }
            })
            .collect()
    }

    /// The exact harmonic coefficients `A_n` of this crank train.
    pub fn harmonics(&self, max_order: usize) -> Vec<f64> {
        harmonics(self.lambda(), max_order)
    }
}

/// The engine axes `(e_a, e_b, e_c)` from the crank axis and the cylinder axis (any
/// direction not along the crank: its part normal to the crank is used).
pub fn engine_axes(
    crank: &Unit<Vector3<f64>>,
    cylinder: &Vector3<f64>,
) -> Option<[Vector3<f64>; 3]> {
    let a = crank.into_inner();
    let c = cylinder - a * a.dot(cylinder);
    let c = Unit::try_new(c, 1e-9 * cylinder.norm().max(1.0))?.into_inner();
    Some([a, c.cross(&a), c])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn train(layout: CylinderLayout) -> CrankTrain {
        CrankTrain {
            reciprocating_mass: 0.45,
            crank_radius: 0.043,
            conrod_length: 0.143,
            counterweight_fraction: 0.0,
            cylinders: layout.cylinders_at(0.09).unwrap(),
        }
    }

    const ALL: [CylinderLayout; 8] = [
        CylinderLayout::Inline(2),
        CylinderLayout::Inline(3),
        CylinderLayout::Inline(4),
        CylinderLayout::Inline(5),
        CylinderLayout::Inline(6),
        CylinderLayout::V6Deg60,
        CylinderLayout::V6Deg90,
        CylinderLayout::V8CrossPlane,
    ];

    /// The direct sum: each cylinder's piston position from the slider-crank geometry,
    /// its order-`n` Fourier coefficient (a DFT over one revolution) times `−(nω)²`,
    /// as a force along its own axis at its own position, plus the counterweights'
    /// rotating forces summed in time. Independent of `a(β)` and of the phasor algebra.
    fn direct(t: &CrankTrain, omega: f64, order: u32) -> ([Complex<f64>; 3], [Complex<f64>; 3]) {
        let samples = 720;
        let (r, l) = (t.crank_radius, t.conrod_length);
        let scale = t.reciprocating_mass * r * omega * omega;
        let mut f = [Complex::new(0.0, 0.0); 3];
        let mut m = [Complex::new(0.0, 0.0); 3];
        let mut add = |w: Complex<f64>, at: f64, v: Vector3<f64>| {
            let arm = Vector3::new(at, 0.0, 0.0).cross(&v);
            for i in 0..3 {
                f[i] += w * v[i];
                m[i] += w * arm[i];
            }
        };
        for k in 0..samples {
            let theta = 2.0 * PI * k as f64 / samples as f64;
            let w = Complex::from_polar(2.0 / samples as f64, -(order as f64) * theta);
            for c in &t.cylinders {
                let beta = theta + c.throw - c.bank;
                // Piston position along its axis (geometry: pin at r(cos β, sin β)).
                let (pin_c, pin_s) = (r * beta.cos(), r * beta.sin());
                let s = pin_c + (l * l - pin_s * pin_s).sqrt();
                // Acceleration coefficient of order n: −(nω)² ŝ_n; force −m s̈.
                let fmag = t.reciprocating_mass * (order as f64 * omega).powi(2) * s;
                add(
                    w,
                    c.x,
                    Vector3::new(0.0, -c.bank.sin(), c.bank.cos()) * fmag,
                );
                // The counterweight opposite the pin, in time.
                let pin = theta + c.throw;
                let cw = -t.counterweight_fraction * scale;
                add(w, c.x, Vector3::new(0.0, -pin.sin(), pin.cos()) * cw);
            }
        }
        (f, m)
    }

    #[test]
    fn exact_harmonics_match_the_series_and_the_first_order_form() {
        let lam = 0.3;
        let a = harmonics(lam, 6);
        assert_relative_eq!(a[0], 1.0, epsilon = 1e-13);
        for odd in [2, 4] {
            assert!(a[odd].abs() < 1e-13, "A_{} = {}", odd + 1, a[odd]);
        }
        // The series to O(λ⁵); what it leaves out is O(λ⁷) ≈ 2e-4 here.
        let (l5, l7) = (lam.powi(5), lam.powi(7));
        assert!((a[1] - (lam + lam.powi(3) / 4.0 + 15.0 * l5 / 128.0)).abs() < 0.5 * l7);
        assert!((a[3] + (lam.powi(3) / 4.0 + 3.0 * l5 / 16.0)).abs() < 0.5 * l7);
        assert!((a[5] - 9.0 * l5 / 128.0).abs() < 0.5 * l7);
        // Independent numbers (numpy FFT of the exact piston position, 4096 points).
        assert_relative_eq!(a[1], 0.307_050_659_062_166, max_relative = 1e-12);
        assert_relative_eq!(a[3], -0.007_237_694_996_822, max_relative = 1e-10);
        assert_relative_eq!(a[5], 0.000_191_936_746_636, max_relative = 1e-8);
        // The exact 2nd order is about 2 % above λ at λ = 0.3.
        let excess = a[1] / lam - 1.0;
        assert!(excess > 0.022 && excess < 0.024, "{excess}");
    }

    #[test]
    fn every_layout_matches_the_direct_sum_over_its_cylinders() {
        let omega = 2.0 * PI * 6000.0 / 60.0;
        for layout in ALL {
            let mut t = train(layout);
            for kcw in [0.0, 0.5] {
                t.counterweight_fraction = kcw;
                let scale = t.reciprocating_mass * t.crank_radius * omega * omega;
                for o in t.orders(omega, 6) {
                    let (f, m) = direct(&t, omega, o.order);
                    for i in 0..3 {
                        assert!(
                            (o.force[i] - f[i]).norm() < 1e-9 * scale,
                            "{layout:?} cw {kcw} order {} force {i}: {} vs {}",
                            o.order,
                            o.force[i],
                            f[i]
                        );
                        assert!(
                            (o.moment[i] - m[i]).norm() < 1e-9 * scale,
                            "{layout:?} cw {kcw} order {} moment {i}: {} vs {}",
                            o.order,
                            o.moment[i],
                            m[i]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_textbook_balance_of_each_layout() {
        let omega = 2.0 * PI * 50.0;
        let tiny = |x: f64, t: &CrankTrain| {
            x < 1e-9 * t.reciprocating_mass * t.crank_radius * omega * omega
        };
        for layout in ALL {
            let t = train(layout);
            let o = t.orders(omega, 4);
            let s = t.reciprocating_mass * t.crank_radius * omega * omega;
            let a2 = t.harmonics(2)[1];
            let p = 0.09;
            match layout {
                CylinderLayout::Inline(2) => {
                    assert_relative_eq!(o[0].force_peak(), 2.0 * s, max_relative = 1e-12);
                    assert!(tiny(o[0].moment_peak(), &t));
                }
                CylinderLayout::Inline(3) => {
                    assert!(tiny(o[0].force_peak(), &t) && tiny(o[1].force_peak(), &t));
                    assert_relative_eq!(
                        o[0].moment_peak(),
                        3f64.sqrt() * s * p,
                        max_relative = 1e-12
                    );
                    assert_relative_eq!(
                        o[1].moment_peak(),
                        3f64.sqrt() * s * a2 * p,
                        max_relative = 1e-12
                    );
                    // In the plane of the cylinders: about e_b only.
                    assert!(o[0].moment[0].norm() + o[0].moment[2].norm() < 1e-9 * s);
                }
                CylinderLayout::Inline(4) => {
                    assert!(tiny(o[0].force_peak(), &t) && tiny(o[0].moment_peak(), &t));
                    assert_relative_eq!(o[1].force[2].norm(), 4.0 * s * a2, max_relative = 1e-12);
                    let lam = t.lambda();
                    let first_order = 4.0 * s * lam;
                    assert!((o[1].force_peak() / first_order - 1.0).abs() < 0.025);
                    assert!(tiny(o[1].moment_peak(), &t));
                }
                CylinderLayout::Inline(6) => {
                    for k in 0..4 {
                        assert!(
                            tiny(o[k].force_peak(), &t) && tiny(o[k].moment_peak(), &t),
                            "order {}",
                            k + 1
                        );
                    }
                }
                CylinderLayout::V8CrossPlane => {
                    assert!(tiny(o[0].force_peak(), &t) && tiny(o[1].force_peak(), &t));
                    assert!(tiny(o[1].moment_peak(), &t));
                    // The primary couple turns with the crank at constant magnitude: its
                    // ellipse is a circle.
                    let m = &o[0].moment;
                    let (re, im) = (
                        Vector3::new(m[0].re, m[1].re, m[2].re),
                        Vector3::new(m[0].im, m[1].im, m[2].im),
                    );
                    assert!(re.norm() > 0.1 * s * p);
                    assert_relative_eq!(re.norm(), im.norm(), max_relative = 1e-9);
                    assert!(re.dot(&im).abs() < 1e-9 * re.norm_squared());
                }
                _ => {
                    assert!(
                        tiny(o[0].force_peak(), &t) && tiny(o[1].force_peak(), &t),
                        "{layout:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn counterweights_move_an_inline_three_couple_to_the_other_axis() {
        let omega = 2.0 * PI * 50.0;
        let mut t = train(CylinderLayout::Inline(3));
        let bare = t.orders(omega, 1)[0];
        t.counterweight_fraction = 0.5;
        let half = t.orders(omega, 1)[0];
        assert!(half.moment_peak() < bare.moment_peak());
        assert!(half.moment[2].norm() > 0.1 * bare.moment_peak());
        assert!(half.force_peak() < 1e-9 * bare.moment_peak());
    }

    #[test]
    fn engine_axes_are_right_handed_and_follow_a_slanted_cylinder() {
        let crank = Unit::new_normalize(Vector3::new(0.0, 1.0, 0.0));
        let slant = Vector3::new(0.3, 0.1, 1.0);
        let [a, b, c] = engine_axes(&crank, &slant).unwrap();
        assert_relative_eq!(a.cross(&b), c, epsilon = 1e-15);
        assert!(c.dot(&a).abs() < 1e-15 && c.z > 0.9 && c.x > 0.2);
        assert!(engine_axes(&crank, &Vector3::new(0.0, 2.0, 0.0)).is_none());
    }
}
