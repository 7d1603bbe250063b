//! A measured rate curve: storage rate and loss factor at frequencies.
//!
//! Between measured frequencies the storage rate is interpolated **log–log**
//! (`ln K′` linear in `ln f`, the straight lines of a supplier's log plot) and the loss
//! factor linearly in `ln f`. Outside the measured range both are **held at the nearest
//! measured value** (no extrapolation of a trend): the static rate is the storage rate at
//! the lowest measured frequency. `analysis` warns when a mode or the idle firing
//! frequency falls outside a table's range.
//!
//! Several excitation amplitudes: the validated table is the curve at the one amplitude
//! the model is evaluated at, built at load by linear interpolation in amplitude between
//! the two measured amplitudes around it (each evaluated at the union of their
//! frequencies); outside the measured amplitudes the nearest one is used, with a warning.
//!
//! Units: Hz, N/m, loss factor dimensionless.

use nalgebra::Complex;

/// A validated rate curve: at least two rows, frequencies positive and strictly
/// increasing, storage rates positive, loss factors ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct RateTable {
    /// Frequencies, Hz (ascending).
    pub frequency_hz: Vec<f64>,
    /// Storage rates `K′`, N/m.
    pub storage: Vec<f64>,
    /// Loss factors `η = K″/K′`.
    pub loss_factor: Vec<f64>,
}

impl RateTable {
    /// The storage rate as `f → 0` (held from the lowest measured frequency), N/m.
    pub fn static_rate(&self) -> f64 {
        self.storage[0]
    }

    /// The lowest and highest measured frequencies, Hz.
    pub fn range_hz(&self) -> (f64, f64) {
        (
            self.frequency_hz[0],
            *self.frequency_hz.last().unwrap_or(&0.0),
        )
    }

    /// `(K′, η)` at `f_hz` by the module's rule.
    pub fn at(&self, f_hz: f64) -> (f64, f64) {
        let f = &self.frequency_hz;
        let n = f.len();
        if f_hz <= f[0] {
            return (self.storage[0], self.loss_factor[0]);
        }
        if f_hz >= f[n - 1] {
            return (self.storage[n - 1], self.loss_factor[n - 1]);
        }
        // First index with f[i] > f_hz: the interval is [i-1, i].
        let i = f.partition_point(|&x| x <= f_hz);
        let t = (f_hz.ln() - f[i - 1].ln()) / (f[i].ln() - f[i - 1].ln());
        let k = (self.storage[i - 1].ln() * (1.0 - t) + self.storage[i].ln() * t).exp();
        let eta = self.loss_factor[i - 1] * (1.0 - t) + self.loss_factor[i] * t;
        (k, eta)
    }

    /// `K*(f) = K′ (1 + iη)`, N/m.
    pub fn dynamic(&self, f_hz: f64) -> Complex<f64> {
        let (k, eta) = self.at(f_hz);
        Complex::new(k, k * eta)
    }

    /// The curve at amplitude `a` from curves measured at amplitudes `amps` (ascending,
    /// each with its table): linear in amplitude between the two around `a`, evaluated at
    /// the union of their frequencies; clamped to the nearest measured amplitude outside.
    /// Returns the table and whether `a` was outside the measured amplitudes.
    pub fn at_amplitude(amps: &[(f64, RateTable)], a: f64) -> (RateTable, bool) {
        let n = amps.len();
        if a <= amps[0].0 || n == 1 {
            return (amps[0].1.clone(), a < amps[0].0);
        }
        if a >= amps[n - 1].0 {
            return (amps[n - 1].1.clone(), a > amps[n - 1].0);
        }
        let i = amps.partition_point(|(x, _)| *x <= a);
        let (a0, t0) = (&amps[i - 1].0, &amps[i - 1].1);
        let (a1, t1) = (&amps[i].0, &amps[i].1);
        if (a - a0).abs() == 0.0 {
            return (t0.clone(), false);
        }
        let s = (a - a0) / (a1 - a0);
        let mut freqs: Vec<f64> = t0
            .frequency_hz
            .iter()
            .chain(&t1.frequency_hz)
            .copied()
            .collect();
        freqs.sort_by(f64::total_cmp);
        freqs.dedup();
        let (mut storage, mut loss) = (Vec::new(), Vec::new());
        for &f in &freqs {
            let (k0, e0) = t0.at(f);
            let (k1, e1) = t1.at(f);
            storage.push(k0 * (1.0 - s) + k1 * s);
            loss.push(e0 * (1.0 - s) + e1 * s);
        }
        (
            RateTable {
                frequency_hz: freqs,
                storage,
                loss_factor: loss,
            },
            false,
        )
    }

    /// Multiply every storage rate by `s`.
    pub fn scaled(&self, s: f64) -> RateTable {
        RateTable {
            storage: self.storage.iter().map(|k| k * s).collect(),
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn table() -> RateTable {
        RateTable {
            frequency_hz: vec![1.0, 10.0, 100.0],
            storage: vec![1e5, 1.2e5, 1.6e5],
            loss_factor: vec![0.05, 0.1, 0.2],
        }
    }

    #[test]
    fn log_log_between_rows_and_held_outside() {
        let t = table();
        // At the rows exactly.
        assert_relative_eq!(t.at(10.0).0, 1.2e5, max_relative = 1e-14);
        // Half-way in ln f between 1 and 10 Hz: the geometric mean of the rates.
        let f = 10f64.sqrt();
        let (k, eta) = t.at(f);
        assert_relative_eq!(k, (1e5_f64 * 1.2e5).sqrt(), max_relative = 1e-13);
        assert_relative_eq!(eta, 0.075, max_relative = 1e-13);
        // A power law between two rows: K′ = K₀ (f/f₀)^p with p from the rows.
        let p = (1.6_f64 / 1.2).ln() / 10f64.ln();
        assert_relative_eq!(t.at(40.0).0, 1.2e5 * 4f64.powf(p), max_relative = 1e-13);
        // Held outside.
        assert_eq!(t.at(0.1), (1e5, 0.05));
        assert_eq!(t.at(0.0), (1e5, 0.05));
        assert_eq!(t.at(1e4), (1.6e5, 0.2));
        assert_eq!(t.static_rate(), 1e5);
        let d = t.dynamic(100.0);
        assert_relative_eq!(d.im, 1.6e5 * 0.2, max_relative = 1e-15);
    }

    #[test]
    fn amplitude_interpolation_is_linear_between_curves() {
        let small = table();
        let large = small.scaled(0.8);
        let amps = vec![(0.1, small.clone()), (1.0, large.clone())];
        let (mid, out) = RateTable::at_amplitude(&amps, 0.55);
        assert!(!out);
        for f in [1.0, 3.0, 10.0, 55.0, 100.0] {
            assert_relative_eq!(mid.at(f).0, 0.9 * small.at(f).0, max_relative = 1e-12);
        }
        let (lo, out) = RateTable::at_amplitude(&amps, 0.01);
        assert!(out);
        assert_eq!(lo, small);
        let (hi, out) = RateTable::at_amplitude(&amps, 1.0);
        assert!(!out);
        assert_eq!(hi, large);
    }
}
