//! The sweep over engine speed: every component of the excitation (an order, or a fixed
//! frequency) solved at its own frequency `f = order · rpm / 60` at every speed, and at
//! idle separately.
//!
//! Per speed, component and mount the amplitudes (phasor magnitudes, vehicle axes) of the
//! force the mount exerts on the body per axis `|F̂_x|, |F̂_y|, |F̂_z|` (N) and its
//! resultant **peak** `max_t |F(t)|` (the semi-major axis of the force's ellipse, ≤ the
//! vector norm of the amplitudes), the deflection (m) and the engine-side acceleration
//! (m/s²); per speed and component the CG's displacement (m, rad) and acceleration
//! (m/s², rad/s²). Summed over components at one speed ([`ResponseSweep::rms`]): the
//! **RMS** of the multi-harmonic signal, `√(Σ_c |X̂_c|² / 2)` per axis, and the resultant
//! RMS `√(Σ_axes RMS²)` (components at different frequencies are uncorrelated over a
//! cycle, so their mean squares add).
//!
//! Units SI. [`sweep_into`] allocates nothing (the result is sized once by
//! [`ResponseSweep::new`]).

use super::solver::{HarmonicPoint, HarmonicSolver};
use crate::error::ResponseError;
use crate::excitation::crank::peak;
use crate::excitation::{Excitation, Frequency};
use crate::model::Problem;
use nalgebra::{Complex, Vector3};
use serde::Serialize;

/// One mount's amplitudes at one speed and component.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MountAmplitude {
    /// `|F̂|` per vehicle axis of the force on the body, N.
    pub force_n: [f64; 3],
    /// The resultant peak `max_t |F(t)|`, N.
    pub force_peak_n: f64,
    /// `|û|` per vehicle axis of the deflection, m.
    pub deflection_m: [f64; 3],
    /// `|â|` per vehicle axis of the engine-side acceleration, m/s².
    pub acceleration_m_s2: [f64; 3],
}

/// One speed and component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPoint {
    /// Engine speed, rpm.
    pub rpm: f64,
    /// The component's frequency there, Hz.
    pub f_hz: f64,
    /// `|x̂|` of the CG: x, y, z (m), rx, ry, rz (rad).
    pub cg_displacement: [f64; 6],
    /// `|ω² x̂|` of the CG: m/s², rad/s².
    pub cg_acceleration: [f64; 6],
    /// Per mount.
    pub mounts: Vec<MountAmplitude>,
}

/// One mount's sum over components at one speed (RMS, module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MountRms {
    /// RMS force per vehicle axis, N.
    pub force_n: [f64; 3],
    /// Resultant RMS force, N.
    pub force_n_resultant: f64,
    /// RMS engine-side acceleration per vehicle axis, m/s².
    pub acceleration_m_s2: [f64; 3],
}

/// The whole sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseSweep {
    /// Speeds, rpm.
    pub rpm: Vec<f64>,
    /// The components' frequency rules.
    pub frequencies: Vec<Frequency>,
    /// `points[r * components + c]`: speed `r`, component `c`.
    pub points: Vec<SweepPoint>,
    /// Per component at the idle speed.
    pub idle: Vec<SweepPoint>,
    /// The idle speed, rpm.
    pub idle_rpm: f64,
}

impl ResponseSweep {
    /// A result sized for `excitation` on `mounts` mounts.
    pub fn new(excitation: &Excitation, mounts: usize) -> Self {
        let blank = SweepPoint {
            rpm: 0.0,
            f_hz: 0.0,
            cg_displacement: [0.0; 6],
            cg_acceleration: [0.0; 6],
            mounts: vec![MountAmplitude::default(); mounts],
        };
        let nc = excitation.components.len();
        ResponseSweep {
            rpm: excitation.rpm.clone(),
            frequencies: excitation.components.iter().map(|c| c.frequency).collect(),
            points: vec![blank.clone(); excitation.rpm.len() * nc],
            idle: vec![blank; nc],
            idle_rpm: excitation.idle_rpm,
        }
    }

    /// The number of components.
    pub fn components(&self) -> usize {
        self.frequencies.len()
    }

    /// Speed `r`, component `c`.
    pub fn point(&self, r: usize, c: usize) -> &SweepPoint {
        &self.points[r * self.components() + c]
    }

    /// Per mount, the RMS over components of `points` (one speed's components).
    pub fn rms_of(points: &[SweepPoint]) -> Vec<MountRms> {
        let n = points.first().map_or(0, |p| p.mounts.len());
        (0..n)
            .map(|i| {
                let mut f = [0.0; 3];
                let mut a = [0.0; 3];
                for p in points {
                    for k in 0..3 {
                        f[k] += p.mounts[i].force_n[k].powi(2) / 2.0;
                        a[k] += p.mounts[i].acceleration_m_s2[k].powi(2) / 2.0;
                    }
                }
                MountRms {
                    force_n: f.map(f64::sqrt),
                    force_n_resultant: f.iter().sum::<f64>().sqrt(),
                    acceleration_m_s2: a.map(f64::sqrt),
                }
            })
            .collect()
    }

    /// Per mount, the RMS over components at speed `r`.
    pub fn rms(&self, r: usize) -> Vec<MountRms> {
        let nc = self.components();
        Self::rms_of(&self.points[r * nc..(r + 1) * nc])
    }
}

/// `|z|` as `√(re² + im²)`: `Complex::norm` is libm's overflow-safe `hypot`, which took
/// half of the sweep's time (perf), and no amplitude here comes near overflow.
#[inline]
fn abs(z: Complex<f64>) -> f64 {
    z.norm_sqr().sqrt()
}

fn amplitudes3(v: &Vector3<Complex<f64>>) -> [f64; 3] {
    [abs(v[0]), abs(v[1]), abs(v[2])]
}

/// Fill `p` from the solved `h` at `rpm`.
fn fill(p: &mut SweepPoint, h: &HarmonicPoint, rpm: f64) {
    let w2 = (2.0 * std::f64::consts::PI * h.f_hz).powi(2);
    p.rpm = rpm;
    p.f_hz = h.f_hz;
    for k in 0..6 {
        p.cg_displacement[k] = abs(h.x[k]);
        p.cg_acceleration[k] = w2 * p.cg_displacement[k];
    }
    for (m, (u, f)) in p.mounts.iter_mut().zip(h.deflection.iter().zip(&h.force)) {
        m.force_n = amplitudes3(f);
        m.force_peak_n = peak(&[f[0], f[1], f[2]]);
        m.deflection_m = amplitudes3(u);
        m.acceleration_m_s2 = m.deflection_m.map(|d| w2 * d);
    }
}

/// Solve every speed and component of `excitation` into `out` (sized by
/// [`ResponseSweep::new`]), with `buf` from [`HarmonicSolver::point`]. Allocation-free.
pub fn sweep_into(
    solver: &HarmonicSolver,
    excitation: &Excitation,
    buf: &mut HarmonicPoint,
    out: &mut ResponseSweep,
) -> Result<(), ResponseError> {
    let nc = excitation.components.len();
    for (r, &rpm) in excitation.rpm.iter().enumerate() {
        for (c, comp) in excitation.components.iter().enumerate() {
            let load = comp.load_at(rpm);
            solver.solve_into(comp.frequency.at(rpm), &load, buf)?;
            fill(&mut out.points[r * nc + c], buf, rpm);
        }
    }
    let idle = excitation.idle_rpm;
    for (c, comp) in excitation.components.iter().enumerate() {
        solver.solve_into(comp.frequency.at(idle), &comp.load_at(idle), buf)?;
        fill(&mut out.idle[c], buf, idle);
    }
    Ok(())
}

/// The sweep of `problem`'s layout under `excitation`.
pub fn run(problem: &Problem, excitation: &Excitation) -> Result<ResponseSweep, ResponseError> {
    let solver = HarmonicSolver::new(
        &problem.layout,
        &problem.powertrain,
        excitation.damping_ratio,
    )?;
    let mut buf = solver.point();
    let mut out = ResponseSweep::new(excitation, solver.mount_count());
    sweep_into(&solver, excitation, &mut buf, &mut out)?;
    Ok(out)
}
