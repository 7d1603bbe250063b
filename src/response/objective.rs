//! The optimizer's terms on the forced response (`[optimize.objective.response]`): per
//! design, the forces its mounts transmit to the body under the problem's `[excitation]`,
//! at idle and over a coarse grid of the speed range.
//!
//! For mount `i` at speed `n` the force is the resultant RMS over the excitation's
//! components, `F_i(n) = √(Σ_c Σ_axes |F̂_{c,i}|² / 2)` (N, [`super::sweep`]); with the
//! reference force `F_ref`,
//!
//! ```text
//! J_response = w_idle · max_i F_i(idle) / F_ref
//!            + w_range · √(mean over the grid of max_i F_i(n)²) / F_ref
//!            + ρ Σ_{i, n ∈ idle ∪ grid} max(0, F_i(n)/F_max,i − 1)²
//! ```
//!
//! and the design is infeasible while any `F_i(n)` exceeds its limit (the largest relative
//! excess is the violation). Mass and loads are the nominal ones; the mounts' rates are the
//! design's, at each component's frequency ([`super::split`], built per design on the
//! stack: allocation-free). Modal damping (`excitation.damping_ratio`) solves the design's
//! static modes once more per design.

// Index loops run over the mounts of several arrays at once.
#![allow(clippy::needless_range_loop)]

use super::split::{Split, MAX_SPRINGS};
use super::Phasor6;
use crate::error::FieldError;
use crate::excitation::Excitation;
use crate::model::MountLayout;
use crate::problem::raw_optimize::{ForceLimitSpec, ResponseObjectiveSpec};
use nalgebra::{Complex, Matrix6, Vector3};

/// The validated `[optimize.objective.response]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseLimits {
    /// Per evaluation speed (idle first, then the grid), its components' frequency (Hz)
    /// and load at the CG.
    pub speeds: Vec<Vec<(f64, Phasor6)>>,
    /// `F_ref`, N.
    pub reference_n: f64,
    /// `w_idle`.
    pub idle_weight: f64,
    /// `w_range`.
    pub range_weight: f64,
    /// Per mount, `F_max,i` (N; infinite without a limit).
    pub max_force_n: Vec<f64>,
    /// `ρ`.
    pub rho: f64,
    /// The excitation's modal damping ratio.
    pub damping_ratio: f64,
}

fn non_negative(field: &str, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(FieldError::new(
            field,
            format!("expected a finite number ≥ 0, found {v}"),
        ))
    }
}

impl ResponseLimits {
    /// Validate `spec` against the problem's `excitation` and its `mounts` mounts.
    pub fn new(
        spec: &ResponseObjectiveSpec,
        excitation: Option<&Excitation>,
        mounts: usize,
    ) -> Result<Self, FieldError> {
        let f = "optimize.objective.response";
        let e = excitation.ok_or_else(|| {
            FieldError::new(
                f,
                "needs the problem's [excitation] section (README \"Excitation\")",
            )
        })?;
        if mounts * 3 > MAX_SPRINGS {
            return Err(FieldError::new(
                f,
                format!(
                    "supports at most {} mounts, found {mounts}",
                    MAX_SPRINGS / 3
                ),
            ));
        }
        let reference_n = spec.reference_force_n.unwrap_or(100.0);
        if !(reference_n.is_finite() && reference_n > 0.0) {
            return Err(FieldError::new(
                format!("{f}.reference_force_n"),
                format!("expected a force > 0 N, found {reference_n}"),
            ));
        }
        let points = spec.rpm_points.unwrap_or(12);
        if !(2..=1000).contains(&points) {
            return Err(FieldError::new(
                format!("{f}.rpm_points"),
                format!("expected 2 to 1000 speeds, found {points}"),
            ));
        }
        let max_force_n = match &spec.max_force_n {
            None => vec![f64::INFINITY; mounts],
            Some(ForceLimitSpec::All(v)) => vec![*v; mounts],
            Some(ForceLimitSpec::PerMount(v)) if v.len() == mounts => v.clone(),
            Some(ForceLimitSpec::PerMount(v)) => {
                return Err(FieldError::new(
                    format!("{f}.max_force_n"),
                    format!(
                        "expected one number or one per mount ({mounts}), found {} numbers",
                        v.len()
                    ),
                ))
            }
        };
        if let Some(v) = max_force_n.iter().find(|v| v.is_nan() || **v <= 0.0) {
            return Err(FieldError::new(
                format!("{f}.max_force_n"),
                format!("expected forces > 0 N, found {v}"),
            ));
        }
        let (lo, hi) = (e.rpm[0], e.rpm[e.rpm.len() - 1]);
        let speed = |rpm: f64| -> Vec<(f64, Phasor6)> {
            e.components
                .iter()
                .map(|c| (c.frequency.at(rpm), c.load_at(rpm)))
                .collect()
        };
        let mut speeds = vec![speed(e.idle_rpm)];
        speeds.extend((0..points).map(|i| speed(lo + (hi - lo) * i as f64 / (points - 1) as f64)));
        Ok(ResponseLimits {
            speeds,
            reference_n,
            idle_weight: non_negative(
                &format!("{f}.idle_weight"),
                spec.idle_weight.unwrap_or(1.0),
            )?,
            range_weight: non_negative(
                &format!("{f}.range_weight"),
                spec.range_weight.unwrap_or(0.0),
            )?,
            max_force_n,
            rho: non_negative(&format!("{f}.rho"), spec.rho.unwrap_or(100.0))?,
            damping_ratio: e.damping_ratio,
        })
    }

    /// `(J_response, largest relative excess)` of `layout` about `cg` with mass matrix
    /// `mass` (module docs); `None` if a solve fails (the caller makes the cost
    /// non-finite). Allocation-free.
    pub fn evaluate(
        &self,
        layout: &MountLayout,
        cg: &Vector3<f64>,
        mass: &Matrix6<f64>,
    ) -> Option<(f64, f64)> {
        let mut split = Split::empty();
        if !split.rebuild(layout, cg) {
            return None;
        }
        let damping = super::solver::modal_damping(layout, mass, cg, self.damping_ratio).ok()?;
        let zero = Vector3::<Complex<f64>>::zeros();
        let mut deflection = [zero; MAX_SPRINGS];
        let mut force = [zero; MAX_SPRINGS];
        let n = layout.mounts.len();
        let (mut idle, mut range_ms, mut penalty, mut excess) = (0.0f64, 0.0, 0.0, 0.0f64);
        // The grid only when a term or a limit reads it.
        let grid_needed = self.range_weight > 0.0 || self.max_force_n.iter().any(|f| f.is_finite());
        let speeds = if grid_needed {
            &self.speeds[..]
        } else {
            &self.speeds[..1]
        };
        for (s, comps) in speeds.iter().enumerate() {
            let mut sq = [0.0f64; MAX_SPRINGS];
            for (f, load) in comps {
                let z = split.factors(*f);
                let x = split.solve(layout, *f, &z, mass, &damping, load).ok()?;
                split.mounts(
                    layout,
                    cg,
                    *f,
                    &z,
                    &x,
                    &mut deflection[..n],
                    &mut force[..n],
                );
                for i in 0..n {
                    sq[i] += force[i].iter().map(|c| c.norm_sqr()).sum::<f64>() / 2.0;
                }
            }
            let mut worst = 0.0f64;
            for i in 0..n {
                let fi = sq[i].sqrt();
                worst = worst.max(fi);
                let ex = (fi / self.max_force_n[i] - 1.0).max(0.0);
                penalty += ex * ex;
                excess = excess.max(ex);
            }
            if s == 0 {
                idle = worst;
            } else {
                range_ms += worst * worst;
            }
        }
        let grid = (self.speeds.len() - 1) as f64;
        let mut j = self.idle_weight * idle / self.reference_n + self.rho * penalty;
        if self.range_weight > 0.0 {
            j += self.range_weight * (range_ms / grid).sqrt() / self.reference_n;
        }
        Some((j, excess))
    }
}
