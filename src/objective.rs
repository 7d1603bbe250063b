//! Objective terms of `mountopt optimize`, each reported separately.
//!
//! With KE as fractions (the KED of [`crate::ked`] / 100) in the chosen frame:
//! - decoupling `Σ_j w_j (1 − max_k KE_kj)` (entries can be slightly negative with
//!   products of inertia, so the term can dip just below 0; it is not clamped), or the
//!   threshold form `Σ_j w_j max(0, t − max_k KE_kj)`;
//! - target DOF per mode: `ρ · max(0, t − KE_dof,mode)²`;
//! - frequency band `ρ_f Σ_j [max(0, f_lo − f_j)² + max(0, f_j − f_hi)²]` (Hz), `f_hi`
//!   defaulting to 0.707 × the idle firing frequency;
//! - separation `ρ_s Σ_j max(0, Δ_j − (f_{j+1} − f_j))²` (Hz), `Δ_j` = a fixed gap or a
//!   ratio of `f_j`;
//! - static limits (gravity, and torque reaction when given): `ρ Σ_i max(0, d_i/d_max − 1)²`
//!   and the same for loads; with `load_cases = true` also, in every load case (`load_solve`,
//!   each solved from rest), `ρ Σ_ia max(0, |d_ia|/d_max,ia − 1)²` over the mounts'
//!   `max_deflection_mm` and the same over `max_force_n`, and in the cases of `no_snubber`
//!   `ρ Σ_ia (e_ia / t_ia)²`, `e` the snubber engagement and `t` the free travel; a case
//!   without equilibrium costs [`NON_FINITE_COST`] (infinitely infeasible);
//! - rate-ratio limits: `ρ_r Σ [max(0, (lo − r)/lo)² + max(0, (r − hi)/hi)²]`.
//!
//! Defaults `w_j = 1`, `ρ_f = ρ_s = 10`; the band and the gap default to `[criteria]`
//! (`f_lo` = `lower_limit_hz`, 5 Hz; `f_hi` = 0.707 × idle; Δ = `min_separation_hz`,
//! 1 Hz): [`Objective::limits`] is the one set of limits `analyze` judges by too
//! ([`crate::limits`]). Constraint violations
//! (band, separation, targets, statics, ratios) are also reported as amounts, with a
//! feasible flag. [`Objective::evaluate`]'s total is always finite.

use crate::design::RatioLimit;
use crate::error::FieldError;
use crate::excitation::Excitation;
use crate::frames::{Frame, FrameKind, COORDINATE_NAMES};
use crate::ked::ked_fractions;
use crate::limits::{FrequencyLimits, LimitsSource};
use crate::load_case::LoadCases;
use crate::load_solve::{equilibrium, mount_state};
use crate::model::{MountLayout, Problem};
use crate::problem::raw_optimize::{
    DecouplingForm, FrameName, ObjectiveSpec, StaticLimitSpec, TargetSpec,
};
use crate::response::objective::ResponseLimits;
use crate::tra::tra_direction;
use nalgebra::{Matrix3, Matrix6, Vector6};
use serde::Serialize;

/// Cost returned for a design whose evaluation is not finite.
pub const NON_FINITE_COST: f64 = 1e12;

pub use crate::limits::Separation;

/// A target-DOF-per-mode term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Target {
    /// Coordinate index 0–5.
    pub dof: usize,
    /// Frame of the KED.
    pub frame: FrameKind,
    /// Mode index (0-based); `None` = the mode with the largest share in `dof`.
    pub mode: Option<usize>,
    /// Required share, fraction.
    pub min_fraction: f64,
    /// Penalty weight.
    pub rho: f64,
}

/// Static limits, SI.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticLimits {
    /// Largest mount deflection, m.
    pub max_deflection_m: Option<f64>,
    /// Largest mount reaction, N.
    pub max_load_n: Option<f64>,
    /// Penalty weight.
    pub rho: f64,
    /// Load cases `[F; M]` at the CG: gravity, and torque reaction when given.
    #[serde(skip)]
    pub loads: Vec<Vector6<f64>>,
    /// The nonlinear load cases, when `load_cases = true` or `no_snubber` is given.
    #[serde(skip)]
    pub load_cases: Option<LoadCaseLimits>,
}

/// The load cases of the static limits (`[optimize.objective.static] load_cases`,
/// `no_snubber`): each mount direction's deflection and force relative to its limits,
/// and, in the named cases, snubber engagement relative to the free travel.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCaseLimits {
    /// The cases and the mounts' curves.
    pub cases: LoadCases,
    /// Whether the limits of `max_deflection_mm` and `max_force_n` count.
    pub limits: bool,
    /// Per case: snubber contact forbidden.
    pub no_snubber: Vec<bool>,
}

/// The validated objective.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    /// Frame of the decoupling term.
    pub frame: FrameKind,
    /// Mode weights.
    pub weights: [f64; 6],
    /// Decoupling form.
    pub form: DecouplingForm,
    /// Threshold of the threshold form, fraction.
    pub threshold: f64,
    /// Band, Hz.
    pub f_lo: f64,
    /// Band, Hz.
    pub f_hi: f64,
    /// Band weight.
    pub rho_band: f64,
    /// Separation requirement.
    pub separation: Separation,
    /// Separation weight.
    pub rho_separation: f64,
    /// Target terms.
    pub targets: Vec<Target>,
    /// Static limits.
    pub statics: Option<StaticLimits>,
    /// Ratio limits (from the design space) and their weight.
    pub ratio_limits: Vec<RatioLimit>,
    /// Ratio weight.
    pub rho_ratio: f64,
    /// Forced-response terms (`[optimize.objective.response]`).
    pub response: Option<ResponseLimits>,
    /// Mass matrix in vehicle axes.
    mass: Matrix6<f64>,
    /// Per frame (vehicle, principal, tra): axes `Q`, and `M' = T M Tᵀ`.
    frames: FrameMasses,
}

/// Objective terms of one design (already weighted); enumerate them with [`Term::ALL`]
/// and [`Terms::get`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Terms {
    /// Decoupling term.
    pub decoupling: f64,
    /// Target-DOF terms.
    pub targets: f64,
    /// Frequency band term.
    pub band: f64,
    /// Separation term.
    pub separation: f64,
    /// Static-limit term.
    pub statics: f64,
    /// Rate-ratio term.
    pub ratio: f64,
    /// Forced-response term (written only when non-zero: problems without
    /// `[optimize.objective.response]` keep their outputs).
    #[serde(skip_serializing_if = "is_zero")]
    pub response: f64,
    /// Sum (the cost), finite.
    pub total: f64,
}

/// One objective term: the enumerable table of [`Terms`]' parts, in the order they are
/// summed into the total and listed in every table. A new term is a field of [`Terms`], a
/// variant here (with its name and accessor arms) and its evaluation, all in this file;
/// the writers iterate [`Term::ALL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Term {
    /// Decoupling (KE shares of the modes).
    Decoupling,
    /// Target DOF per mode.
    Targets,
    /// Frequency band.
    Band,
    /// Adjacent-mode separation.
    Separation,
    /// Static deflection and load limits.
    Statics,
    /// Rate-ratio limits.
    Ratio,
    /// Forces transmitted under the engine's excitation.
    Response,
}

impl Term {
    /// Every term, in summation and table order.
    pub const ALL: [Term; 7] = [
        Term::Decoupling,
        Term::Targets,
        Term::Band,
        Term::Separation,
        Term::Statics,
        Term::Ratio,
        Term::Response,
    ];

    /// The term's name in every output (the field name of [`Terms`] in JSON).
    pub const fn name(self) -> &'static str {
        match self {
            Term::Decoupling => "decoupling",
            Term::Targets => "targets",
            Term::Band => "band",
            Term::Separation => "separation",
            Term::Statics => "statics",
            Term::Ratio => "ratio",
            Term::Response => "response",
        }
    }

    /// The term called `name`, if any.
    pub fn from_name(name: &str) -> Option<Term> {
        Term::ALL.into_iter().find(|t| t.name() == name)
    }
}

impl Terms {
    /// The value of term `t`.
    #[inline]
    pub fn get(&self, t: Term) -> f64 {
        match t {
            Term::Decoupling => self.decoupling,
            Term::Targets => self.targets,
            Term::Band => self.band,
            Term::Separation => self.separation,
            Term::Statics => self.statics,
            Term::Ratio => self.ratio,
            Term::Response => self.response,
        }
    }

    /// The sum of every term, in [`Term::ALL`] order (not yet made finite: see
    /// [`Objective::finish`]).
    #[inline]
    pub fn sum(&self) -> f64 {
        let (first, rest) = Term::ALL.split_first().unwrap_or((&Term::Decoupling, &[]));
        rest.iter()
            .fold(self.get(*first), |acc, &t| acc + self.get(t))
    }
}

/// Whether a term or violation is exactly zero (then it is not written).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// How far a design is from each constraint (0 = satisfied).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Violations {
    /// Largest excursion outside the band, Hz.
    pub band_hz: f64,
    /// Largest shortfall of an adjacent gap, Hz.
    pub separation_hz: f64,
    /// Largest shortfall of a target share, percentage points.
    pub target_percent: f64,
    /// Largest relative excess of a static deflection or load (0.1 = 10 % over).
    pub statics_relative: f64,
    /// Largest relative violation of a rate-ratio limit.
    pub ratio_relative: f64,
    /// Largest relative excess of a transmitted force over its limit (written only when
    /// non-zero).
    #[serde(skip_serializing_if = "is_zero")]
    pub response_relative: f64,
    /// All constraints satisfied.
    pub feasible: bool,
}

fn frame_index(k: FrameKind) -> usize {
    match k {
        FrameKind::Vehicle => 0,
        FrameKind::Principal => 1,
        FrameKind::Tra => 2,
    }
}

fn frame_kind(f: Option<FrameName>) -> FrameKind {
    match f.unwrap_or(FrameName::Vehicle) {
        FrameName::Vehicle => FrameKind::Vehicle,
        FrameName::Principal => FrameKind::Principal,
        FrameName::Tra => FrameKind::Tra,
    }
}

fn positive(field: &str, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(FieldError::new(
            field,
            format!("expected a finite number >= 0, found {v}"),
        ))
    }
}

/// `T M Tᵀ` with `T = blockdiag(Qᵀ, Qᵀ)`.
fn rotate_mass(m: &Matrix6<f64>, q: &Matrix3<f64>) -> Matrix6<f64> {
    let mut t = Matrix6::zeros();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(&q.transpose());
    t.fixed_view_mut::<3, 3>(3, 3).copy_from(&q.transpose());
    t * m * t.transpose()
}

/// `separation_hz` or `separation_ratio` (not both); default the criteria's gap.
fn separation(problem: &Problem, spec: &ObjectiveSpec) -> Result<Separation, FieldError> {
    let f = "optimize.objective";
    Ok(match (spec.separation_hz, spec.separation_ratio) {
        (Some(_), Some(_)) => {
            return Err(FieldError::new(
                format!("{f}.separation_ratio"),
                "give separation_hz or separation_ratio, not both",
            ))
        }
        (None, Some(r)) => Separation::Ratio(positive(&format!("{f}.separation_ratio"), r)?),
        (Some(h), None) => Separation::Hz(positive(&format!("{f}.separation_hz"), h)?),
        (None, None) => Separation::Hz(problem.criteria.min_separation_hz),
    })
}

/// One `[[optimize.objective.target]]` (field path `tf`).
fn target(tf: &str, t: &TargetSpec) -> Result<Target, FieldError> {
    let dof = COORDINATE_NAMES
        .iter()
        .position(|n| *n == t.dof)
        .ok_or_else(|| {
            FieldError::new(
                format!("{tf}.dof"),
                format!("expected one of x, y, z, rx, ry, rz, found {:?}", t.dof),
            )
        })?;
    if let Some(m) = t.mode {
        if !(1..=6).contains(&m) {
            return Err(FieldError::new(
                format!("{tf}.mode"),
                format!("expected 1 to 6, found {m}"),
            ));
        }
    }
    let min = positive(&format!("{tf}.min_percent"), t.min_percent)?;
    if min > 100.0 {
        return Err(FieldError::new(
            format!("{tf}.min_percent"),
            "expected at most 100",
        ));
    }
    Ok(Target {
        dof,
        frame: frame_kind(t.frame),
        mode: t.mode.map(|m| m - 1),
        min_fraction: min / 100.0,
        rho: positive(&format!("{tf}.rho"), t.rho.unwrap_or(10.0))?,
    })
}

/// `[optimize.objective.static]`: limits in SI and the load cases (gravity, and torque
/// reaction when given).
fn static_limits(
    problem: &Problem,
    s: &StaticLimitSpec,
    load_cases: Option<&LoadCases>,
) -> Result<StaticLimits, FieldError> {
    let sf = "optimize.objective.static";
    let len = problem.units.length_to_si();
    let max_deflection_m = s
        .max_deflection
        .map(|d| positive(&format!("{sf}.max_deflection"), d).map(|d| d * len))
        .transpose()?;
    let max_load_n = s
        .max_load_n
        .map(|d| positive(&format!("{sf}.max_load_n"), d))
        .transpose()?;
    let load_cases = load_case_limits(s, load_cases)?;
    if max_deflection_m.is_none() && max_load_n.is_none() && load_cases.is_none() {
        return Err(FieldError::new(
            sf,
            "expected max_deflection and/or max_load_n (or load_cases = true, no_snubber)",
        ));
    }
    let g =
        -problem.axes.vertical.into_inner() * problem.powertrain.mass * problem.criteria.gravity;
    let mut loads = vec![Vector6::new(g.x, g.y, g.z, 0.0, 0.0, 0.0)];
    if let Some(t) = problem.engine.reaction_torque {
        let m = problem.axes.crank.into_inner() * t;
        loads.push(Vector6::new(0.0, 0.0, 0.0, m.x, m.y, m.z));
    }
    Ok(StaticLimits {
        max_deflection_m,
        max_load_n,
        rho: positive(&format!("{sf}.rho"), s.rho.unwrap_or(10.0))?,
        loads: if max_deflection_m.is_none() && max_load_n.is_none() {
            Vec::new()
        } else {
            loads
        },
        load_cases,
    })
}

/// `load_cases` and `no_snubber` of `[optimize.objective.static]` against the problem's
/// load cases.
fn load_case_limits(
    s: &StaticLimitSpec,
    cases: Option<&LoadCases>,
) -> Result<Option<LoadCaseLimits>, FieldError> {
    let sf = "optimize.objective.static";
    let limits = s.load_cases.unwrap_or(false);
    if !limits && s.no_snubber.is_none() {
        return Ok(None);
    }
    let key = if limits { "load_cases" } else { "no_snubber" };
    let Some(cases) = cases else {
        return Err(FieldError::new(
            format!("{sf}.{key}"),
            "the problem has no load cases (load_cases = \"standard\" or [[load_case]])",
        ));
    };
    let mut no_snubber = vec![false; cases.cases.len()];
    for (i, name) in s.no_snubber.iter().flatten().enumerate() {
        let Some(j) = cases.cases.iter().position(|c| c.name == *name) else {
            let names: Vec<&str> = cases.cases.iter().map(|c| c.name.as_str()).collect();
            return Err(FieldError::new(
                format!("{sf}.no_snubber[{i}]"),
                format!(
                    "unknown load case {name:?}; the cases are {}",
                    names.join(", ")
                ),
            ));
        };
        no_snubber[j] = true;
    }
    Ok(Some(LoadCaseLimits {
        cases: cases.clone(),
        limits,
        no_snubber,
    }))
}

/// The load-case part of the static term (see the module docs). Allocation-free, but
/// for a case without equilibrium.
fn load_case_terms(
    lc: &LoadCaseLimits,
    rho: f64,
    layout: &MountLayout,
    cg: &nalgebra::Vector3<f64>,
    t: &mut Terms,
    v: &mut Violations,
) {
    let curves = &lc.cases.mounts;
    let mut add = |ex: f64| {
        t.statics += rho * ex * ex;
        v.statics_relative = v.statics_relative.max(ex);
    };
    for (j, case) in lc.cases.cases.iter().enumerate() {
        let Ok(e) = equilibrium(
            layout,
            curves,
            cg,
            &case.load,
            &Vector6::zeros(),
            &case.name,
        ) else {
            add(f64::INFINITY);
            continue;
        };
        for (i, c) in curves.iter().enumerate() {
            let (shapes, d) = mount_state(layout, c, i, cg, &e.q);
            let k = layout.mounts[i].rate.static_rates();
            for a in 0..3 {
                if lc.limits {
                    if let Some(l) = c.max_deflection_m[a] {
                        add((d[a].abs() / l - 1.0).max(0.0));
                    }
                    if let Some(l) = c.max_force_n[a] {
                        add(((k[a] * shapes[a].g).abs() / l - 1.0).max(0.0));
                    }
                }
                let side = usize::from(d[a] >= 0.0);
                if let (true, Some(tr)) = (lc.no_snubber[j], c.axes[a].free_travel_m(side)) {
                    add(shapes[a].snubber_m / tr);
                }
            }
        }
    }
    if !t.statics.is_finite() {
        t.statics = NON_FINITE_COST;
    }
}

/// Per frame (vehicle, principal, TRA): its axes `Q` and the mass `T M Tᵀ` in it.
type FrameMasses = [(Matrix3<f64>, Matrix6<f64>); 3];

/// The mass matrix (vehicle axes) and its [`FrameMasses`].
fn frames(problem: &Problem) -> (Matrix6<f64>, FrameMasses) {
    let mass = problem.mass_matrix();
    let (principal, _) = Frame::principal(&problem.powertrain.inertia);
    let tra = Frame::tra(
        &tra_direction(&problem.powertrain.inertia, &problem.axes.crank),
        &problem.axes.crank,
        &problem.axes.vertical,
    );
    let frames = [
        (Matrix3::identity(), mass),
        (principal.axes, rotate_mass(&mass, &principal.axes)),
        (tra.axes, rotate_mass(&mass, &tra.axes)),
    ];
    (mass, frames)
}

impl Objective {
    /// Validate `[optimize.objective]` for `problem` (with its load cases, if any).
    pub fn new(
        problem: &Problem,
        spec: &ObjectiveSpec,
        ratio_limits: Vec<RatioLimit>,
        load_cases: Option<&LoadCases>,
        excitation: Option<&Excitation>,
    ) -> Result<Objective, FieldError> {
        let f = "optimize.objective";
        let weights = spec.weights.unwrap_or([1.0; 6]);
        for w in weights {
            positive(&format!("{f}.weights"), w)?;
        }
        let threshold = positive(
            &format!("{f}.threshold_percent"),
            spec.threshold_percent.unwrap_or(90.0),
        )? / 100.0;
        let f_lo = positive(
            &format!("{f}.f_lo"),
            spec.f_lo.unwrap_or(problem.criteria.lower_limit_hz),
        )?;
        let f_hi = positive(
            &format!("{f}.f_hi"),
            spec.f_hi.unwrap_or_else(|| problem.upper_limit_hz()),
        )?;
        if f_lo >= f_hi {
            return Err(FieldError::new(
                format!("{f}.f_lo"),
                format!("expected f_lo < f_hi, found {f_lo} Hz >= {f_hi} Hz"),
            ));
        }
        let separation = separation(problem, spec)?;
        let targets = spec
            .targets
            .iter()
            .enumerate()
            .map(|(i, t)| target(&format!("{f}.target[{i}]"), t))
            .collect::<Result<Vec<_>, _>>()?;
        let statics = spec
            .statics
            .as_ref()
            .map(|s| static_limits(problem, s, load_cases))
            .transpose()?;
        let response = spec
            .response
            .as_ref()
            .map(|r| ResponseLimits::new(r, excitation, problem.layout.mounts.len()))
            .transpose()?;
        let (mass, frames) = frames(problem);
        Ok(Objective {
            response,
            frame: frame_kind(spec.frame),
            weights,
            form: spec.decoupling.unwrap_or(DecouplingForm::Max),
            threshold,
            f_lo,
            f_hi,
            rho_band: positive(&format!("{f}.rho_band"), spec.rho_band.unwrap_or(10.0))?,
            separation,
            rho_separation: positive(
                &format!("{f}.rho_separation"),
                spec.rho_separation.unwrap_or(10.0),
            )?,
            targets,
            statics,
            ratio_limits,
            rho_ratio: positive(&format!("{f}.rho_ratio"), spec.rho_ratio.unwrap_or(100.0))?,
            mass,
            frames,
        })
    }

    /// KE fractions (rows coordinates, columns modes) of `modes` in frame `k`.
    #[inline]
    pub fn ke_fractions(&self, modes: &Matrix6<f64>, k: FrameKind) -> Matrix6<f64> {
        let (q, m) = &self.frames[frame_index(k)];
        let e = if k == FrameKind::Vehicle {
            ked_fractions(m, modes)
        } else {
            let qt = q.transpose();
            let mut phi = Matrix6::zeros();
            for blk in [0, 3] {
                let rows = qt * modes.fixed_view::<3, 6>(blk, 0);
                phi.fixed_view_mut::<3, 6>(blk, 0).copy_from(&rows);
            }
            ked_fractions(m, &phi)
        };
        e
    }

    /// The terms and violations for a design with frequencies `f` (Hz, ascending),
    /// M-normalised `modes` (vehicle axes), its `layout` and stiffness `k` (used only for
    /// static limits). Allocation-free.
    pub fn evaluate(
        &self,
        f: &[f64; 6],
        modes: &Matrix6<f64>,
        layout: &MountLayout,
        cg: &nalgebra::Vector3<f64>,
        k: &Matrix6<f64>,
    ) -> (Terms, Violations) {
        let mut t = Terms::default();
        let mut v = Violations::default();
        self.layout_terms(layout, cg, k, &mut t, &mut v);
        self.spectral_terms(f, modes, &mut t, &mut v);
        self.finish(&mut t, &mut v);
        (t, v)
    }

    /// Sum the terms into `total` (finite) and set the feasible flag.
    #[inline]
    pub fn finish(&self, t: &mut Terms, v: &mut Violations) {
        t.total = t.sum();
        if !t.total.is_finite() {
            t.total = NON_FINITE_COST;
        }
        v.feasible = v.band_hz == 0.0
            && v.separation_hz == 0.0
            && v.target_percent == 0.0
            && v.statics_relative == 0.0
            && v.ratio_relative == 0.0
            && v.response_relative == 0.0;
    }

    /// Terms that depend on the modes: decoupling, targets, band, separation.
    #[inline]
    pub fn spectral_terms(
        &self,
        f: &[f64; 6],
        modes: &Matrix6<f64>,
        t: &mut Terms,
        v: &mut Violations,
    ) {
        self.shape_terms(modes, t, v);
        self.frequency_terms(f, t, v);
    }

    /// Terms that depend on the mode shapes only: decoupling and targets. `modes` are the
    /// six modes' powertrain coordinates (vehicle axes; any column scaling, the KE shares
    /// are normalised per mode).
    #[inline]
    pub fn shape_terms(&self, modes: &Matrix6<f64>, t: &mut Terms, v: &mut Violations) {
        let ke = self.ke_fractions(modes, self.frame);
        self.shape_terms_from(&ke, modes, t, v);
    }

    /// [`Self::shape_terms`] with the KE fractions of `modes` in the objective's frame
    /// already at hand (`ke`; a tolerance sweep forms them with each sample's mass).
    #[inline]
    pub fn shape_terms_from(
        &self,
        ke: &Matrix6<f64>,
        modes: &Matrix6<f64>,
        t: &mut Terms,
        v: &mut Violations,
    ) {
        self.decoupling_terms(ke, t);
        for tg in &self.targets {
            let e = if tg.frame == self.frame {
                *ke
            } else {
                self.ke_fractions(modes, tg.frame)
            };
            let j = tg.mode.unwrap_or_else(|| {
                (0..6)
                    .max_by(|&a, &b| e[(tg.dof, a)].total_cmp(&e[(tg.dof, b)]))
                    .unwrap_or(0)
            });
            let short = (tg.min_fraction - e[(tg.dof, j)]).max(0.0);
            t.targets += tg.rho * short * short;
            v.target_percent = v.target_percent.max(short * 100.0);
        }
    }

    /// Terms that depend on the layout only: static limits and rate ratios.
    #[inline]
    pub fn layout_terms(
        &self,
        layout: &MountLayout,
        cg: &nalgebra::Vector3<f64>,
        k: &Matrix6<f64>,
        t: &mut Terms,
        v: &mut Violations,
    ) {
        if let Some(s) = &self.statics {
            if let Some(chol) = k.cholesky() {
                for load in &s.loads {
                    let u = chol.solve(load);
                    for m in &layout.mounts {
                        let d = MountLayout::point_matrix(&(m.position - cg)) * u;
                        if let Some(dmax) = s.max_deflection_m {
                            let ex = (d.norm() / dmax - 1.0).max(0.0);
                            t.statics += s.rho * ex * ex;
                            v.statics_relative = v.statics_relative.max(ex);
                        }
                        if let Some(lmax) = s.max_load_n {
                            let ex = ((m.static_stiffness() * d).norm() / lmax - 1.0).max(0.0);
                            t.statics += s.rho * ex * ex;
                            v.statics_relative = v.statics_relative.max(ex);
                        }
                    }
                }
            } else {
                t.statics = NON_FINITE_COST;
                v.statics_relative = f64::INFINITY;
            }
            if let Some(lc) = &s.load_cases {
                load_case_terms(lc, s.rho, layout, cg, t, v);
            }
        }
        if let Some(r) = &self.response {
            match r.evaluate(layout, cg, &self.mass) {
                Some((j, ex)) => {
                    t.response = j;
                    v.response_relative = ex;
                }
                None => {
                    t.response = NON_FINITE_COST;
                    v.response_relative = f64::INFINITY;
                }
            }
        }
        for r in &self.ratio_limits {
            let m = &layout.mounts[r.mount];
            let ratio = m.rate.static_rate(r.a) / m.rate.static_rate(r.b);
            let below = if r.lo > 0.0 {
                ((r.lo - ratio) / r.lo).max(0.0)
            } else {
                0.0
            };
            let above = if ratio.is_finite() {
                ((ratio - r.hi) / r.hi.max(1e-300)).max(0.0)
            } else {
                1.0
            };
            t.ratio += self.rho_ratio * (below * below + above * above);
            v.ratio_relative = v.ratio_relative.max(below.max(above));
        }
    }

    /// Decoupling term from KE fractions in the objective's frame.
    #[inline]
    pub fn decoupling_terms(&self, ke: &Matrix6<f64>, t: &mut Terms) {
        for j in 0..6 {
            let max = ke.column(j).max();
            t.decoupling += match self.form {
                DecouplingForm::Max => self.weights[j] * (1.0 - max),
                DecouplingForm::Threshold => self.weights[j] * (self.threshold - max).max(0.0),
                DecouplingForm::None => 0.0,
            };
        }
    }

    /// Band and separation terms.
    #[inline]
    pub fn frequency_terms(&self, f: &[f64; 6], t: &mut Terms, v: &mut Violations) {
        for &fj in f {
            let lo = (self.f_lo - fj).max(0.0);
            let hi = (fj - self.f_hi).max(0.0);
            t.band += self.rho_band * (lo * lo + hi * hi);
            v.band_hz = v.band_hz.max(lo.max(hi));
        }
        for j in 0..5 {
            let need = match self.separation {
                Separation::Hz(d) => d,
                Separation::Ratio(r) => r * f[j],
            };
            let short = (need - (f[j + 1] - f[j])).max(0.0);
            t.separation += self.rho_separation * short * short;
            v.separation_hz = v.separation_hz.max(short);
        }
    }

    /// The band and separation of this objective as the layout's frequency limits (what
    /// `analyze` judges a file with an `[optimize]` section by).
    pub fn limits(&self) -> FrequencyLimits {
        FrequencyLimits {
            lower_hz: self.f_lo,
            upper_hz: self.f_hi,
            separation: self.separation,
            source: LimitsSource::OptimizeObjective,
        }
    }

    /// Which constraints a design with frequencies `f` (Hz) and violations `v` breaks,
    /// each in plain words with its amount (empty when it is feasible): the band and gaps
    /// mode by mode ([`FrequencyLimits::reasons`]), then the target shares, static limits
    /// and rate ratios by their largest violation.
    pub fn reasons(&self, f: &[f64; 6], v: &Violations) -> Vec<String> {
        let mut out = self.limits().reasons(f);
        if v.target_percent > 0.0 {
            out.push(format!(
                "a target KE share is {:.2} percentage points short",
                v.target_percent
            ));
        }
        if v.statics_relative > 0.0 {
            out.push(format!(
                "a static deflection or load is {:.1} % over its limit",
                v.statics_relative * 100.0
            ));
        }
        if v.ratio_relative > 0.0 {
            out.push(format!(
                "a rate ratio is {:.1} % outside its limits",
                v.ratio_relative * 100.0
            ));
        }
        if v.response_relative > 0.0 {
            out.push(format!(
                "a mount transmits {:.1} % more than its max_force_n under the excitation",
                v.response_relative * 100.0
            ));
        }
        out
    }

    /// The mass matrix (vehicle axes).
    pub fn mass(&self) -> &Matrix6<f64> {
        &self.mass
    }

    /// Whether the objective needs anything beyond frequencies and vehicle/other-frame KE
    /// (static limits need K's solve per design).
    pub fn needs_statics(&self) -> bool {
        self.statics.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_table_names_the_json_fields_and_sums_in_order() {
        let t = Terms {
            decoupling: 1.0,
            targets: 2.0,
            band: 3.0,
            separation: 4.0,
            statics: 5.0,
            ratio: 6.0,
            response: 7.0,
            total: 0.0,
        };
        let v = serde_json::to_value(t).unwrap();
        for term in Term::ALL {
            assert_eq!(v[term.name()].as_f64(), Some(t.get(term)), "{term:?}");
            assert_eq!(Term::from_name(term.name()), Some(term));
        }
        // Every field but the total is a term.
        assert_eq!(v.as_object().unwrap().len(), Term::ALL.len() + 1);
        assert_eq!(t.sum(), 1.0 + 2.0 + 3.0 + 4.0 + 5.0 + 6.0 + 7.0);
        assert_eq!(Term::from_name("total"), None);
        // A zero response term (no [optimize.objective.response]) is not written.
        let v = serde_json::to_value(Terms { response: 0.0, ..t }).unwrap();
        assert!(v.get("response").is_none());
        assert_eq!(v.as_object().unwrap().len(), Term::ALL.len());
    }
}
