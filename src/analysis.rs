//! The full analysis of one layout: modes, KED in three frames, TRA, elastic centre,
//! statics, firing frequency and verdicts. This is what `mountopt analyze` reports.
//!
//! Units in every field are SI and named in the field (`_hz`, `_m`, `_n`, `_rad`, …).
//! Verdicts (thesis chapter 7) against the layout's one set of [`FrequencyLimits`]
//! (`crate::limits`): the first mode at or above the lower limit (`lower_limit_hz`, 5 Hz
//! by default, the optimizer's floor), every mode at or below the upper limit
//! (`upper_limit_factor × f_idle`, 0.707 by default: isolation starts above √2·fₙ), and
//! adjacent modes at least the required gap apart (`min_separation_hz`). A file with an
//! `[optimize]` section is judged by its `[optimize.objective]`'s band and gap
//! ([`analyze_with_limits`]), the same numbers the optimizer's feasibility uses.

use crate::elastic::{elastic_centre, ElasticCentre};
use crate::error::SolveError;
use crate::frames::{Frame, COORDINATE_NAMES};
use crate::ked::{KedTable, KineticEnergy};
use crate::limits::FrequencyLimits;
use crate::load_case::LoadCases;
use crate::load_solve::{solve_all, LoadCaseResults};
use crate::modal::{ModalResult, ModalSolver};
use crate::modal_rates::{self, DynamicModes};
use crate::model::{ModalRates, MountLayout, Problem};
use crate::statics::{statics, Statics};
use crate::tra::TorqueRollAxis;
use nalgebra::{Matrix6, Vector3};
use serde::Serialize;

/// One mode's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeSummary {
    /// 1-based mode number, ascending frequency.
    pub mode: usize,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Eigenvalue ω², rad²/s².
    pub eigenvalue: f64,
    /// Dominant coordinate in vehicle axes (`"x"` … `"rz"`).
    pub dominant: &'static str,
    /// KED in vehicle axes, order x, y, z, rx, ry, rz, %.
    pub ked_percent: [f64; 6],
    /// The dominant coordinate's share, %.
    pub ked_max_percent: f64,
    /// Dominant coordinate in principal inertia axes.
    pub dominant_principal: &'static str,
    /// Dominant coordinate in TRA axes (`"rx"`-like roll = about the TRA when crank is x).
    pub dominant_tra: &'static str,
    /// M-normalised shape at the CG, `[x, y, z (m/√kg), rx, ry, rz (rad/√kg)]`, vehicle axes.
    pub shape: [f64; 6],
    /// Modal damping ratio ζ (strain-energy method, losses at this mode's frequency; 0
    /// with static rates only).
    pub damping_ratio: f64,
    /// The frequency the mode's storage rates were taken at, Hz (0 = static rates).
    pub rate_frequency_hz: f64,
    /// Iterations used (`at_mode`: steps of the fast path or modal solves of the general
    /// iteration, `modal_rates::rayleigh`; 1 otherwise).
    pub iterations: u32,
}

/// Which rates the modes use (`[criteria] modal_rates`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalRatesUsed {
    /// `static`, `at_frequency` or `at_mode`.
    pub choice: &'static str,
    /// The frequency of `at_frequency`, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// `at_mode`: two modes swapped order on the way (results are sorted ascending).
    pub reordered: bool,
}

/// A mount's storage rates and loss angles at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RatesAt {
    /// Where: `mode N` or `idle firing`.
    pub at: String,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Storage rates `K′` along local u, v, w, N/m.
    pub storage_n_per_m: [f64; 3],
    /// Loss angles `atan(K″/K′)` along u, v, w, degrees.
    pub loss_angle_deg: [f64; 3],
}

/// One mount's rate laws and its dynamic rates at the modes and at idle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountRates {
    /// Mount name.
    pub name: String,
    /// `mount` or `rod`.
    pub kind: &'static str,
    /// The law of u, v, w (`static`, `hysteretic`, …).
    pub models: [&'static str; 3],
    /// Static rates along u, v, w, N/m.
    pub static_n_per_m: [f64; 3],
    /// At each mode's frequency, then at the idle firing frequency.
    pub at: Vec<RatesAt>,
}

impl MountRates {
    /// The rates of mount `m` at the modes' frequencies `f` and at `idle_hz`.
    pub fn new(m: &crate::model::Mount, f: &[f64; 6], idle_hz: f64) -> Self {
        let at_f = |at: String, hz: f64| {
            let k = m.rate.dynamic_stiffness(hz);
            RatesAt {
                at,
                frequency_hz: hz,
                storage_n_per_m: [k[0].re, k[1].re, k[2].re],
                loss_angle_deg: [0, 1, 2].map(|a| k[a].im.atan2(k[a].re).to_degrees()),
            }
        };
        let mut at: Vec<RatesAt> = (0..6)
            .map(|j| at_f(format!("mode {}", j + 1), f[j]))
            .collect();
        at.push(at_f("idle firing".to_string(), idle_hz));
        MountRates {
            name: m.name.clone(),
            kind: if m.body_point.is_some() {
                "rod"
            } else {
                "mount"
            },
            models: [0, 1, 2].map(|a| m.rate.law(a).name()),
            static_n_per_m: m.rate.static_rates().into(),
            at,
        }
    }
}

/// KED tables in the three frames.
#[derive(Debug, Clone, Serialize)]
pub struct KedTables {
    /// Vehicle axes.
    pub vehicle: KedTable,
    /// Principal inertia axes.
    pub principal: KedTable,
    /// Torque-roll-axis frame.
    pub tra: KedTable,
}

/// Principal moments and axes of the powertrain inertia.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrincipalInertia {
    /// Moments about the principal axes matched to x, y, z, kg·m².
    pub moments_kg_m2: [f64; 3],
    /// The axes, unit vectors in vehicle coordinates.
    pub axes: [[f64; 3]; 3],
}

/// Pass/fail verdicts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdicts {
    /// The limits judged by (band, gap, and the table they come from).
    pub limits: FrequencyLimits,
    /// Every mode ≤ the upper limit.
    pub all_below_upper_limit: bool,
    /// Highest mode, Hz.
    pub max_frequency_hz: f64,
    /// First mode ≥ the lower limit.
    pub above_lower_limit: bool,
    /// Lowest mode, Hz.
    pub min_frequency_hz: f64,
    /// Every adjacent pair at least its required gap apart.
    pub separation_ok: bool,
    /// Required gap of the pair with the smallest margin (gap − required), Hz (the fixed
    /// gap when the separation is given in Hz).
    pub required_separation_hz: f64,
    /// Smallest adjacent gap, Hz.
    pub min_gap_hz: f64,
    /// Adjacent pairs (1-based mode numbers) closer than required.
    pub close_pairs: Vec<[usize; 2]>,
    /// All verdicts pass.
    pub pass: bool,
    /// Why not, with the amounts (empty when every verdict passes).
    pub reasons: Vec<String>,
}

/// The complete analysis.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// Problem name.
    pub name: String,
    /// Unit system of every number below.
    pub units: &'static str,
    /// Idle firing frequency, Hz.
    pub firing_frequency_hz: f64,
    /// The upper limit of the verdicts, Hz: `upper_limit_factor × firing frequency`
    /// (or `[optimize.objective] f_hi` when the file sets it).
    pub upper_limit_hz: f64,
    /// The factor used (default 0.707).
    pub upper_limit_factor: f64,
    /// Which rates the modes use.
    pub modal_rates: ModalRatesUsed,
    /// Modes, ascending.
    pub modes: Vec<ModeSummary>,
    /// Each mount's rate laws and dynamic rates at the modes and at idle.
    pub mount_rates: Vec<MountRates>,
    /// KED tables.
    pub ked: KedTables,
    /// Torque roll axis.
    pub tra: TorqueRollAxis,
    /// Principal inertia.
    pub principal_inertia: PrincipalInertia,
    /// Elastic centre (absent if K's translational block is singular).
    pub elastic_centre: Option<ElasticCentre>,
    /// Static load cases.
    pub statics: Statics,
    /// The load cases on the nonlinear mounts (`[[load_case]]`; absent without any).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub load_cases: Option<LoadCaseResults>,
    /// Verdicts.
    pub verdicts: Verdicts,
    /// Suspicious input and results.
    pub warnings: Vec<String>,
}

/// The lean per-design evaluation used by search and sweeps: assemble K, solve, KED in
/// vehicle axes. Allocation-free.
#[inline]
pub fn evaluate(
    solver: &ModalSolver,
    layout: &MountLayout,
    cg: &Vector3<f64>,
) -> (ModalResult, Matrix6<f64>) {
    let k = layout.stiffness_matrix(cg);
    let modal = solver.solve(&k);
    let ked = crate::ked::ked_percent(solver.mass(), &modal.modes);
    (modal, ked)
}

/// The verdicts of frequencies `f` (Hz, ascending) against `limits`.
pub fn verdicts(limits: &FrequencyLimits, f: &[f64; 6]) -> Verdicts {
    let min_gap_hz = (0..5)
        .map(|j| f[j + 1] - f[j])
        .fold(f64::INFINITY, f64::min);
    let tightest = (0..5)
        .map(|j| (f[j + 1] - f[j] - limits.separation.required_gap_hz(f[j]), j))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(0, |(_, j)| j);
    let close_pairs = limits
        .close_pairs(f)
        .iter()
        .map(|&(j, _, _)| [j + 1, j + 2])
        .collect::<Vec<_>>();
    let all_below_upper_limit = f[5] <= limits.upper_hz;
    let above_lower_limit = f[0] >= limits.lower_hz;
    let separation_ok = close_pairs.is_empty();
    Verdicts {
        limits: *limits,
        all_below_upper_limit,
        max_frequency_hz: f[5],
        above_lower_limit,
        min_frequency_hz: f[0],
        separation_ok,
        required_separation_hz: limits.separation.required_gap_hz(f[tightest]),
        min_gap_hz,
        close_pairs,
        pass: all_below_upper_limit && separation_ok && above_lower_limit,
        reasons: limits.reasons(f),
    }
}

/// Warnings on the dynamic rates: a mode or the idle firing frequency outside a measured
/// table's range (its rates are held there), and modes reordered by `at_mode`.
fn dynamic_rate_warnings(problem: &Problem, d: &DynamicModes, warnings: &mut Vec<String>) {
    if d.reordered {
        warnings.push(
            "modal_rates = \"at_mode\": two modes changed order between their static and their own frequencies; modes are numbered by ascending frequency at their own rates".to_string(),
        );
    }
    let idle = problem.firing_frequency_hz();
    for m in &problem.layout.mounts {
        for (a, axis) in ["u", "v", "w"].iter().enumerate() {
            let Some((lo, hi)) = m.rate.law(a).table_range_hz() else {
                continue;
            };
            let outside: Vec<String> = d
                .modal
                .frequencies_hz
                .iter()
                .enumerate()
                .map(|(j, &f)| (format!("mode {} ({f:.2} Hz)", j + 1), f))
                .chain(std::iter::once((
                    format!("idle firing ({idle:.2} Hz)"),
                    idle,
                )))
                .filter(|(_, f)| *f < lo || *f > hi)
                .map(|(s, _)| s)
                .collect();
            if !outside.is_empty() {
                warnings.push(format!(
                    "mount {:?} {axis}: {} outside the rate table's {lo}–{hi} Hz; the table's end values are used there",
                    m.name,
                    outside.join(", ")
                ));
            }
        }
    }
}

/// A rotation of the powertrain above which a load case warns that the small-rotation
/// kinematics lose accuracy, rad (3°).
pub const LARGE_ROTATION_WARNING_RAD: f64 = 3.0 * std::f64::consts::PI / 180.0;

/// A deflection above which a load case warns when the direction has no travel limit, m
/// (the gravity case's 20 mm).
pub const UNLIMITED_DEFLECTION_WARNING_M: f64 = 0.02;

/// Add the load cases' equilibria (`load_solve`) to `analysis`, with a warning for each
/// limit a case exceeds, for each deflection over 20 mm where no travel limit is set, and
/// for a rotation over [`LARGE_ROTATION_WARNING_RAD`].
pub fn add_load_cases(
    analysis: &mut Analysis,
    problem: &Problem,
    cases: &LoadCases,
) -> Result<(), SolveError> {
    let results = solve_all(problem, cases)?;
    for c in &results.cases {
        let rot = nalgebra::Vector3::from(c.rotation_rad).norm();
        if rot > LARGE_ROTATION_WARNING_RAD {
            analysis.warnings.push(format!(
                "load case {:?} rotates the powertrain by {:.1} deg; the small-rotation kinematics lose accuracy beyond 3 deg",
                c.name,
                rot.to_degrees()
            ));
        }
        for r in &c.reasons {
            analysis
                .warnings
                .push(format!("load case {:?} fails: {r}", c.name));
        }
        for (m, curves) in c.mounts.iter().zip(&cases.mounts) {
            for (a, axis) in ["u", "v", "w"].iter().enumerate() {
                let d = m.deflection_local_m[a].abs();
                if curves.max_deflection_m[a].is_none() && d > UNLIMITED_DEFLECTION_WARNING_M {
                    analysis.warnings.push(format!(
                        "load case {:?}: mount {:?} deflects {:.1} mm along {axis} (> 20 mm; no max_deflection_mm set)",
                        c.name,
                        m.name,
                        d * 1e3
                    ));
                }
            }
        }
    }
    analysis.load_cases = Some(results);
    Ok(())
}

/// Analyse a validated problem against its `[criteria]` limits.
pub fn analyze(problem: &Problem) -> Result<Analysis, SolveError> {
    analyze_with_limits(problem, &FrequencyLimits::from_criteria(problem))
}

/// Analyse a validated problem, judging its modes by `limits` (a file's
/// `[optimize.objective]` limits when it has one: [`crate::objective::Objective::limits`]).
pub fn analyze_with_limits(
    problem: &Problem,
    limits: &FrequencyLimits,
) -> Result<Analysis, SolveError> {
    let m = problem.mass_matrix();
    let k = problem.stiffness_matrix();
    let solver = ModalSolver::new(&m)?;
    let cg = problem.powertrain.cg;
    let dynamic = modal_rates::solve(&solver, &problem.layout, &cg, problem.criteria.modal_rates)?;
    let modal = &dynamic.modal;
    let f: [f64; 6] = modal.frequencies_hz.into();

    let vehicle = KineticEnergy::new(&m, &modal.modes, Frame::vehicle());
    let (pframe, moments) = Frame::principal(&problem.powertrain.inertia);
    let principal = KineticEnergy::new(&m, &modal.modes, pframe);
    let (tra, tframe) = TorqueRollAxis::new(
        &m,
        &modal.modes,
        &f,
        &problem.axes.crank,
        &problem.axes.vertical,
    );
    let tra_ke = KineticEnergy::new(&m, &modal.modes, tframe);

    let modes = (0..6)
        .map(|j| {
            let c = vehicle.percent.column(j);
            let s = modal.modes.column(j);
            ModeSummary {
                mode: j + 1,
                frequency_hz: f[j],
                eigenvalue: modal.eigenvalues[j],
                dominant: COORDINATE_NAMES[vehicle.dominant(j)],
                ked_percent: [c[0], c[1], c[2], c[3], c[4], c[5]],
                ked_max_percent: vehicle.max_percent(j),
                dominant_principal: COORDINATE_NAMES[principal.dominant(j)],
                dominant_tra: COORDINATE_NAMES[tra_ke.dominant(j)],
                shape: [s[0], s[1], s[2], s[3], s[4], s[5]],
                damping_ratio: dynamic.damping_ratio[j],
                rate_frequency_hz: dynamic.rate_frequency_hz[j],
                iterations: dynamic.iterations[j],
            }
        })
        .collect();

    let mut warnings = problem.warnings.clone();
    if f[0] < 2.0 {
        warnings.push(format!(
            "mode 1 at {:.2} Hz is unusually low for a powertrain mount system (< 2 Hz)",
            f[0]
        ));
    }
    if f[5] > 50.0 {
        warnings.push(format!(
            "mode 6 at {:.2} Hz is unusually high for a powertrain mount system (> 50 Hz)",
            f[5]
        ));
    }
    dynamic_rate_warnings(problem, &dynamic, &mut warnings);
    let statics = statics(problem, &k);
    for mnt in &statics.gravity.mounts {
        if mnt.deflection_magnitude_m > 0.02 {
            warnings.push(format!(
                "mount {:?} deflects {:.1} mm under gravity (> 20 mm)",
                mnt.name,
                mnt.deflection_magnitude_m * 1e3
            ));
        }
    }

    Ok(Analysis {
        name: problem.name.clone(),
        units: "SI: m, kg, N, N/m, kg*m^2, rad; frequencies in Hz, KED in %",
        firing_frequency_hz: problem.firing_frequency_hz(),
        upper_limit_hz: limits.upper_hz,
        upper_limit_factor: problem.criteria.upper_limit_factor,
        modal_rates: ModalRatesUsed {
            choice: problem.criteria.modal_rates.name(),
            frequency_hz: match problem.criteria.modal_rates {
                ModalRates::AtFrequency(f) => Some(f),
                _ => None,
            },
            reordered: dynamic.reordered,
        },
        modes,
        mount_rates: problem
            .layout
            .mounts
            .iter()
            .map(|mt| MountRates::new(mt, &f, problem.firing_frequency_hz()))
            .collect(),
        ked: KedTables {
            vehicle: vehicle.table(),
            principal: principal.table(),
            tra: tra_ke.table(),
        },
        tra,
        principal_inertia: PrincipalInertia {
            moments_kg_m2: moments.into(),
            axes: [0, 1, 2].map(|a| {
                let c = pframe.axes.column(a);
                [c[0], c[1], c[2]]
            }),
        },
        elastic_centre: elastic_centre(&k, &problem.powertrain.cg),
        statics,
        load_cases: None,
        verdicts: verdicts(limits, &f),
        warnings,
    })
}
