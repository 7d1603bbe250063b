//! The firing order and the mean torque of an engine.
//!
//! - Firing order (per crank revolution): `cylinders · 2 / strokes` (4-stroke:
//!   cylinders/2, e.g. 2 for an inline-4, 1.5 for an inline-3; 2-stroke: cylinders). The
//!   firing frequency at `n` rpm is that order times `n/60` (`shared/pms-model.md`).
//! - Mean torque from the brake mean effective pressure: `T = bmep · V_d / (2π · strokes/2)`
//!   (4-stroke `bmep V_d / 4π`, 2-stroke `bmep V_d / 2π`): the work `bmep V_d` is done once
//!   per cycle of `strokes/2` revolutions (Heywood, *Internal Combustion Engine
//!   Fundamentals*, eq. 2.19). 10 bar on 2.0 L gives 159 N·m (`shared/notes/
//!   mount-dynamics.md`).
//!
//! Units: Pa, m³, N·m.

use std::f64::consts::PI;

/// Firing events per crank revolution: `cylinders · 2 / strokes`.
pub fn firing_order(cylinders: u32, strokes: u32) -> f64 {
    f64::from(cylinders) * 2.0 / f64::from(strokes)
}

/// Mean torque (N·m) from `bmep` (Pa) and the displacement `displacement` (m³).
pub fn mean_torque(bmep: f64, displacement: f64, strokes: u32) -> f64 {
    bmep * displacement / (PI * f64::from(strokes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_notes_figures() {
        assert_eq!(firing_order(4, 4), 2.0);
        assert_eq!(firing_order(3, 4), 1.5);
        assert_eq!(firing_order(3, 2), 3.0);
        let t = mean_torque(10e5, 2.0e-3, 4);
        assert!((t - 159.15).abs() < 0.01, "{t}");
        // A 2-stroke does the same work every revolution: twice the torque.
        assert!((mean_torque(10e5, 2.0e-3, 2) - 2.0 * t).abs() < 1e-9);
    }
}
