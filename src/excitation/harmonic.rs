//! The validated excitation of a problem: harmonic loads at the powertrain's CG, grouped
//! by frequency rule (an order of the engine speed, or a fixed frequency), each a sum of
//! terms whose amplitude follows the speed.
//!
//! At engine speed `n` (rpm, crank `ω = 2πn/60`), a component of order `q` acts at
//! `f = q n / 60` Hz with the phasor (`F(t) = Re(F̂ e^{i 2π f t})`, `[F; M]` at the CG,
//! vehicle axes, N and N·m)
//!
//! ```text
//! F̂(n) = Σ_terms s_term(n) L̂_term,   s = 1 (a user load), ω² (the crank train: its loads
//!        are stored per unit ω², module `crank`), T(n) (the firing torque table, N·m)
//! ```
//!
//! Terms of the same order add as phasors (the firing torque of an inline-4 and its
//! 2nd-order free force, say, share one frequency). Phases refer to `θ = ωt` with
//! cylinder 1's pin along its cylinder axis at `t = 0`.

use crate::response::Phasor6;
use nalgebra::Complex;
use std::f64::consts::PI;

/// When a component acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Frequency {
    /// An order per crank revolution: `f = order · rpm / 60`.
    Order(f64),
    /// A fixed frequency, Hz, at every speed.
    Fixed(f64),
}

impl Frequency {
    /// The frequency at `rpm`, Hz.
    #[inline]
    pub fn at(&self, rpm: f64) -> f64 {
        match *self {
            Frequency::Order(q) => q * rpm / 60.0,
            Frequency::Fixed(f) => f,
        }
    }

    /// `"order 1.5"` or `"120 Hz"`.
    pub fn label(&self) -> String {
        match *self {
            Frequency::Order(q) => format!("order {q}"),
            Frequency::Fixed(f) => format!("{f} Hz"),
        }
    }
}

/// A torque against speed, linear between points, constant beyond the ends (N·m, rpm).
#[derive(Debug, Clone, PartialEq)]
pub struct RpmTable {
    /// Speeds, rpm, strictly increasing.
    pub rpm: Vec<f64>,
    /// Values, N·m.
    pub value: Vec<f64>,
}

impl RpmTable {
    /// The value at `rpm` (linear interpolation; the end values outside the table).
    pub fn at(&self, rpm: f64) -> f64 {
        let n = self.rpm.len();
        if rpm <= self.rpm[0] {
            return self.value[0];
        }
        if rpm >= self.rpm[n - 1] {
            return self.value[n - 1];
        }
        let i = self.rpm.partition_point(|&r| r <= rpm) - 1;
        let t = (rpm - self.rpm[i]) / (self.rpm[i + 1] - self.rpm[i]);
        self.value[i] + t * (self.value[i + 1] - self.value[i])
    }
}

/// How a term's amplitude follows the speed.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedLaw {
    /// The same at every speed.
    Constant,
    /// Times `ω²` (rad²/s², crank speed): inertia forces.
    OmegaSquared,
    /// Times a torque table (N·m) times a factor.
    Table(RpmTable, f64),
}

impl SpeedLaw {
    /// The factor at `rpm`.
    #[inline]
    pub fn at(&self, rpm: f64) -> f64 {
        match self {
            SpeedLaw::Constant => 1.0,
            SpeedLaw::OmegaSquared => (2.0 * PI * rpm / 60.0).powi(2),
            SpeedLaw::Table(t, k) => k * t.at(rpm),
        }
    }
}

/// One source's contribution to a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// What it is: `firing`, `crank train`, or the user load's name.
    pub source: String,
    /// The load at the CG per unit of the speed law.
    pub load: Phasor6,
    /// How its amplitude follows the speed.
    pub law: SpeedLaw,
}

/// The loads that share one frequency rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// When it acts.
    pub frequency: Frequency,
    /// Its terms.
    pub terms: Vec<Term>,
}

impl Component {
    /// The total load at the CG at `rpm`.
    pub fn load_at(&self, rpm: f64) -> Phasor6 {
        let mut out = Phasor6::zeros();
        for t in &self.terms {
            out += t.load * Complex::new(t.law.at(rpm), 0.0);
        }
        out
    }

    /// `"order 2 (firing, crank train)"`.
    pub fn label(&self) -> String {
        let sources: Vec<&str> = self.terms.iter().map(|t| t.source.as_str()).collect();
        format!("{} ({})", self.frequency.label(), sources.join(", "))
    }
}

/// The validated `[excitation]`: the speeds of the sweep and the components.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// The speeds, rpm, increasing.
    pub rpm: Vec<f64>,
    /// The idle speed, rpm (`engine.idle_rpm`).
    pub idle_rpm: f64,
    /// Viscous modal damping ratio on every mode (0: none).
    pub damping_ratio: f64,
    /// The components, orders ascending, then the fixed frequencies ascending.
    pub components: Vec<Component>,
}

impl Excitation {
    /// Add `term` to the component of `frequency` (a new one if none matches exactly).
    pub fn add(&mut self, frequency: Frequency, term: Term) {
        match self
            .components
            .iter_mut()
            .find(|c| c.frequency == frequency)
        {
            Some(c) => c.terms.push(term),
            None => self.components.push(Component {
                frequency,
                terms: vec![term],
            }),
        }
    }

    /// Sort the components: orders ascending, then fixed frequencies ascending.
    pub fn sort(&mut self) {
        let key = |f: &Frequency| match *f {
            Frequency::Order(q) => (0, q),
            Frequency::Fixed(h) => (1, h),
        };
        self.components
            .sort_by(|a, b| key(&a.frequency).partial_cmp(&key(&b.frequency)).unwrap());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_interpolate_and_hold_their_ends() {
        let t = RpmTable {
            rpm: vec![1000.0, 2000.0, 4000.0],
            value: vec![10.0, 30.0, 20.0],
        };
        assert_eq!(t.at(500.0), 10.0);
        assert_eq!(t.at(1500.0), 20.0);
        assert_eq!(t.at(2000.0), 30.0);
        assert_eq!(t.at(3000.0), 25.0);
        assert_eq!(t.at(9000.0), 20.0);
    }

    #[test]
    fn terms_of_one_order_add_as_phasors() {
        let mut e = Excitation {
            rpm: vec![1000.0],
            idle_rpm: 1000.0,
            damping_ratio: 0.0,
            components: vec![],
        };
        let unit = |i: usize, c: Complex<f64>| {
            let mut v = Phasor6::zeros();
            v[i] = c;
            v
        };
        e.add(
            Frequency::Order(2.0),
            Term {
                source: "crank train".into(),
                load: unit(1, Complex::new(1.0, 0.0)),
                law: SpeedLaw::OmegaSquared,
            },
        );
        e.add(
            Frequency::Fixed(50.0),
            Term {
                source: "pump".into(),
                load: unit(0, Complex::new(0.0, 3.0)),
                law: SpeedLaw::Constant,
            },
        );
        e.add(
            Frequency::Order(2.0),
            Term {
                source: "firing".into(),
                load: unit(1, Complex::new(0.0, 2.0)),
                law: SpeedLaw::Constant,
            },
        );
        e.sort();
        assert_eq!(e.components.len(), 2);
        let c = &e.components[0];
        assert_eq!(c.frequency.at(3000.0), 100.0);
        assert_eq!(c.label(), "order 2 (crank train, firing)");
        let w2 = (2.0 * PI * 1000.0 / 60.0f64).powi(2);
        let l = c.load_at(1000.0);
        assert_eq!(l[1], Complex::new(w2, 2.0));
        assert_eq!(e.components[1].frequency.at(1.0), 50.0);
    }
}
