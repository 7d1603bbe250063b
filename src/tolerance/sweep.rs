//! The tolerance sweep of a mount layout: outputs, per-sample evaluation, and the
//! `robust.json` report.
//!
//! Outputs per sample (SI; frequencies Hz, shares %): the six frequencies `f1..f6`
//! (limits: the objective's band `f_lo`, `f_hi`), each mode's largest KE share in the
//! objective's frame `ke1..ke6` (lower limit `ked_min_percent` if given), the five adjacent
//! gaps `gap12..gap56` (lower limit the required separation), the objective `J` and its
//! decoupling, band and separation terms, the largest static mount deflection under
//! gravity (upper limit `max_deflection` if given), and 0/1 indicators: mode `j`'s
//! dominant DOF differs from nominal (`switch1..switch6`) and the nominal modes appear in
//! a different order (`order_switch`). The mean of an indicator is its probability.
//! Modes are taken in frequency order in every sample. These are the base outputs
//! [`SweepOutput::BASE`] (name, position in a sample's row, limits); the terms beside `J`
//! are [`SWEEP_TERMS`]. A sweep's outputs are built at run time from the problem
//! ([`SweepOutputs`]: the base outputs first, then any optional group), so a row's width
//! is [`SweepOutputs::len`]. With load cases the optional group is theirs: per case `c`,
//! `lc_<c>_utilisation` (largest deflection relative to its travel limit, dimensionless,
//! upper limit 1), `lc_<c>_max_deflection_m` (m), and the 0/1 indicators `lc_<c>_exceed`
//! (a travel or load limit exceeded, or no equilibrium: its mean is P(exceed)) and
//! `lc_<c>_snubber` (snubber contact); see [`super::load_cases`]. `robust.json` looks every
//! output up by name ([`report`]): a partial without one is an error ([`MissingOutput`]).
//!
//! KE shares are written in the objective's frame (vehicle, principal or TRA axes), fixed
//! at its nominal orientation `Q`. When mass properties vary, each sample's shares use its
//! own mass matrix in that frame, `E = KED(TᵀM_sT, Tᵀφ)` with `T = blockdiag(Q, Q)`, so
//! that dominant DOFs are compared with the nominal ones in the same axes.

use super::load_cases::{CaseOutput, LoadCaseSweep};
use super::{Target, Tolerances};
use crate::eigen6::basis::{accumulate_terms, ModalBasis};
use crate::eigen6::batch::Batch;
use crate::eigen6::lanes::{packed_index, MassLanes, LANES};
use crate::eigen6::MassFactor6;
use crate::error::FieldError;
use crate::frames::{Frame, FrameKind, COORDINATE_NAMES};
use crate::modal::ModalSolver;
use crate::modal_rates;
use crate::model::{ModalRates, MountLayout, Powertrain, Problem};
use crate::objective::{Objective, Separation, Term, Terms, Violations};
use crate::problem::LoadedProblem;
use crate::robust::{
    fnv1a64_hex, limits::wilson95, Limits, Method, OutputSpec, OutputSummary, Partial, RangeRule,
    SamplingSpec, SweepSpec, DEFAULT_BINS, DEFAULT_PILOT_SAMPLES,
};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The objective terms a sweep reports beside `J` (every term is in `J`).
pub const SWEEP_TERMS: [Term; 3] = [Term::Decoupling, Term::Band, Term::Separation];

/// Number of the outputs every sweep has ([`SweepOutput::BASE`]), first in each row.
pub const BASE_OUTPUTS: usize = 6 + 6 + 5 + 1 + SWEEP_TERMS.len() + 1 + 6 + 1;

/// One output of a sample: the enumerable table that names and places each of them in a
/// sample's row (`out[o.index()]`) and in `robust.json`. Modes and gaps count from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepOutput {
    /// Frequency of mode `j`, Hz (`f{j+1}_hz`).
    Frequency(usize),
    /// Largest KE share of mode `j` in the objective's frame, % (`ke{j+1}_percent`).
    KeShare(usize),
    /// Gap between modes `j` and `j + 1`, Hz (`gap{j+1}{j+2}_hz`).
    Gap(usize),
    /// The objective `J` (`objective`).
    Objective,
    /// Term `SWEEP_TERMS[i]` of the objective (named after the term).
    Term(usize),
    /// Largest static mount deflection under gravity, m (`max_static_deflection_m`).
    MaxStaticDeflection,
    /// 1 if mode `j`'s dominant DOF differs from nominal (`switch{j+1}`).
    Switch(usize),
    /// 1 if the nominal modes appear in another order (`order_switch`).
    OrderSwitch,
}

const TERMS_AT: usize = 18;
const DEFLECTION_AT: usize = TERMS_AT + SWEEP_TERMS.len();
const SWITCH_AT: usize = DEFLECTION_AT + 1;

impl SweepOutput {
    /// The outputs of every sweep, in row order (a sweep's [`SweepOutputs`] starts with
    /// them).
    pub const BASE: [SweepOutput; BASE_OUTPUTS] = {
        let mut all = [SweepOutput::Objective; BASE_OUTPUTS];
        let mut i = 0;
        while i < BASE_OUTPUTS {
            all[i] = SweepOutput::at(i);
            i += 1;
        }
        all
    };

    /// The output at row position `i` (`i < BASE_OUTPUTS`).
    const fn at(i: usize) -> SweepOutput {
        match i {
            0..=5 => SweepOutput::Frequency(i),
            6..=11 => SweepOutput::KeShare(i - 6),
            12..=16 => SweepOutput::Gap(i - 12),
            17 => SweepOutput::Objective,
            _ if i < DEFLECTION_AT => SweepOutput::Term(i - TERMS_AT),
            _ if i == DEFLECTION_AT => SweepOutput::MaxStaticDeflection,
            _ if i < SWITCH_AT + 6 => SweepOutput::Switch(i - SWITCH_AT),
            _ => SweepOutput::OrderSwitch,
        }
    }

    /// Position in a sample's row of outputs.
    #[inline]
    pub const fn index(self) -> usize {
        match self {
            SweepOutput::Frequency(j) => j,
            SweepOutput::KeShare(j) => 6 + j,
            SweepOutput::Gap(j) => 12 + j,
            SweepOutput::Objective => 17,
            SweepOutput::Term(i) => TERMS_AT + i,
            SweepOutput::MaxStaticDeflection => DEFLECTION_AT,
            SweepOutput::Switch(j) => SWITCH_AT + j,
            SweepOutput::OrderSwitch => SWITCH_AT + 6,
        }
    }

    /// The output's name in `samples.csv`, `partial.json` and `robust.json`.
    pub fn name(self) -> String {
        match self {
            SweepOutput::Frequency(j) => format!("f{}_hz", j + 1),
            SweepOutput::KeShare(j) => format!("ke{}_percent", j + 1),
            SweepOutput::Gap(j) => format!("gap{}{}_hz", j + 1, j + 2),
            SweepOutput::Objective => "objective".into(),
            SweepOutput::Term(i) => SWEEP_TERMS[i].name().into(),
            SweepOutput::MaxStaticDeflection => "max_static_deflection_m".into(),
            SweepOutput::Switch(j) => format!("switch{}", j + 1),
            SweepOutput::OrderSwitch => "order_switch".into(),
        }
    }

    /// 0/1 indicators (mean = probability; fixed histogram range `[0, 1]`).
    pub const fn is_indicator(self) -> bool {
        matches!(self, SweepOutput::Switch(_) | SweepOutput::OrderSwitch)
    }
}

/// One sweep's outputs, in row order: built at run time from the problem (see the
/// module docs), so that optional groups follow [`SweepOutput::BASE`]. A sample's row
/// has [`SweepOutputs::len`] values; the names are unique and are what `samples.csv`,
/// `partial.json` (hence a merge's check) and `robust.json` know the outputs by.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutputs {
    outputs: Vec<SweepColumn>,
    names: Vec<String>,
}

/// One column of a sample's row: a base output, or an output of load case `0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepColumn {
    /// One of [`SweepOutput::BASE`].
    Base(SweepOutput),
    /// An output of load case `0` (index in the problem's cases).
    LoadCase(usize, CaseOutput),
}

impl SweepColumn {
    /// 0/1 indicators (mean = probability; fixed histogram range `[0, 1]`).
    pub fn is_indicator(self) -> bool {
        match self {
            SweepColumn::Base(o) => o.is_indicator(),
            SweepColumn::LoadCase(_, o) => o.is_indicator(),
        }
    }
}

impl SweepOutputs {
    /// The outputs of a sweep: [`SweepOutput::BASE`], then per load case (`cases`: their
    /// names and the outputs of each) its outputs.
    pub fn new(cases: Option<(&[String], &[CaseOutput])>) -> Self {
        let mut outputs: Vec<SweepColumn> = SweepOutput::BASE
            .iter()
            .map(|&o| SweepColumn::Base(o))
            .collect();
        let mut names: Vec<String> = SweepOutput::BASE.iter().map(|o| o.name()).collect();
        if let Some((case_names, kinds)) = cases {
            for (j, case) in case_names.iter().enumerate() {
                for &k in kinds {
                    outputs.push(SweepColumn::LoadCase(j, k));
                    names.push(k.name(case));
                }
            }
        }
        Self { outputs, names }
    }

    /// Values per sample.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// Whether there are none (never: the base outputs are always there).
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// Each output with its name, in row order.
    pub fn iter(&self) -> impl Iterator<Item = (SweepColumn, &str)> {
        self.outputs
            .iter()
            .copied()
            .zip(self.names.iter().map(String::as_str))
    }

    /// The output called `name` and its position in a row, if any.
    pub fn find(&self, name: &str) -> Option<(usize, SweepColumn)> {
        let i = self.names.iter().position(|n| n == name)?;
        Some((i, self.outputs[i]))
    }
}

/// A `robust.json` could not be assembled: the partial lacks an output the report needs
/// (e.g. a partial written by another version).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the sweep's statistics have no output `{0}`")]
pub struct MissingOutput(pub String);

/// Samples per evaluation block (one SIMD batch of modal solves).
pub const BLOCK: usize = LANES;

/// Default sample count.
pub const DEFAULT_SAMPLES: u64 = 100_000;

/// Everything needed to evaluate samples of one problem.
#[derive(Debug, Clone)]
pub struct ToleranceSweep {
    /// The problem (nominal design).
    pub problem: Problem,
    /// Fingerprint of the problem file (the run identity of partials and merges).
    problem_hash: String,
    /// Its tolerances.
    pub tolerances: Tolerances,
    /// Objective used for the limits and terms (the problem's `[optimize.objective]`,
    /// else the defaults).
    pub objective: Objective,
    /// Nominal dominant DOF of each mode (index into x..rz).
    pub nominal_dominant: [usize; 6],
    /// Nominal frequencies, Hz.
    pub nominal_frequencies_hz: [f64; 6],
    factor: MassFactor6,
    mass_lanes: MassLanes,
    gravity: Vector6<f64>,
    /// `blockdiag(Qᵀ, Qᵀ)` of the objective's KE frame (nominal orientation).
    frame_t: Matrix6<f64>,
    /// Nominal modes as the basis of every sample's solve, when `M` is fixed.
    basis: Option<ModalBasis>,
    /// Per spring, when only rates vary: `A = Σ_s k_s h_s h_sᵀ` in the basis.
    springs: Option<Vec<SpringTerm>>,
    /// The packed `h_s h_sᵀ` of `springs`, in the same order.
    spring_hh: Vec<[f64; 21]>,
    /// The modal rates in effect ([`crate::modal_rates::effective`]); other than `Static`
    /// every sample takes the scalar path with its own modal-rates solve.
    rates: ModalRates,
    /// The outputs, in row order.
    outputs: SweepOutputs,
    /// The load cases solved in every sample (the problem's, if it has any).
    load_cases: Option<LoadCaseSweep>,
}

/// One mount spring (mount, local axis) whose rate weights its modal term
/// `h hᵀ` in `A = Σ_s k_s h_s h_sᵀ`; `h = Wᵀ g`, `g = [r_a; r × r_a]` (unit direction
/// `r_a` of the local axis, `r` the mount's offset from the CG). `k_s` is the spring's
/// static rate ([`crate::mount_rate::RateModel::static_rate`]), the rate today's modes
/// use: the form is linear in one real rate per spring, so it holds for any rate model at
/// one fixed frequency; rates at each mode's own frequency would need a fixed-point
/// iteration per mode on top of it.
#[derive(Debug, Clone, Copy)]
struct SpringTerm {
    mount: usize,
    axis: usize,
}

/// Per-chunk scratch: a powertrain and layout to perturb, and a block's SIMD buffers.
#[derive(Debug, Clone)]
pub struct SampleState {
    pt: Powertrain,
    layout: MountLayout,
    mass_lanes: MassLanes,
    batch: Batch,
    masses: [Matrix6<f64>; LANES],
    terms: [(Terms, Violations); LANES],
    failed: [bool; LANES],
    /// Each lane's mount offsets from its CG, m (for the static deflections).
    offsets: Vec<[Vector3<f64>; LANES]>,
    /// Each lane's spring rates, N/m, in `ToleranceSweep::springs` order.
    rates: Vec<[f64; LANES]>,
    /// One equilibrium per load case (the start of the cases that start from another).
    case_q: Vec<Vector6<f64>>,
}

/// `meta.json` of a run or shard: what the report needs besides the statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Problem name.
    pub problem: String,
    /// Nominal frequencies, Hz.
    pub nominal_frequencies_hz: [f64; 6],
    /// Nominal dominant DOFs.
    pub nominal_dominant: Vec<String>,
    /// Toleranced parameters (names).
    pub parameters: Vec<String>,
    /// The load cases swept, in the problem's order (none: absent from the file).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub load_cases: Vec<String>,
}

/// The coordinate of largest share in mode `j` (the last of equal maxima).
#[inline]
fn dominant(ke: &Matrix6<f64>, j: usize) -> usize {
    let c = &ke.data.0[j];
    let mut best = 0;
    for i in 1..6 {
        if c[i] >= c[best] {
            best = i;
        }
    }
    best
}

/// The springs of the nominal layout and their packed `h hᵀ` in `basis` (see
/// [`SpringTerm`]).
fn spring_terms(basis: &ModalBasis, problem: &Problem) -> (Vec<SpringTerm>, Vec<[f64; 21]>) {
    let cg = problem.powertrain.cg;
    let mut out = Vec::with_capacity(3 * problem.layout.mounts.len());
    let mut terms = Vec::with_capacity(3 * problem.layout.mounts.len());
    for (mount, m) in problem.layout.mounts.iter().enumerate() {
        let r = m.position - cg;
        for axis in 0..3 {
            let d: Vector3<f64> = m.axes.column(axis).into();
            let c = r.cross(&d);
            let g = Vector6::new(d.x, d.y, d.z, c.x, c.y, c.z);
            let h = basis.project_vector(&g);
            let mut hh = [0.0; 21];
            for p in 0..6 {
                for q in p..6 {
                    hh[packed_index(p, q)] = h[p] * h[q];
                }
            }
            out.push(SpringTerm { mount, axis });
            terms.push(hh);
        }
    }
    (out, terms)
}

impl ToleranceSweep {
    /// Build from a problem with a `[tolerance]` section.
    pub fn new(loaded: &LoadedProblem) -> Result<Self, FieldError> {
        let problem = &loaded.problem;
        let setup = loaded.tolerance.as_ref().ok_or_else(|| {
            FieldError::new(
                "tolerance",
                "the problem has no [tolerance] section: nothing to sample",
            )
        })?;
        let tolerances = setup.tolerances.clone();
        let objective = setup.objective.clone();
        let m = problem.mass_matrix();
        let factor = MassFactor6::new(&m).ok_or_else(|| {
            FieldError::new("powertrain.inertia", "mass matrix not positive definite")
        })?;
        let g = -problem.axes.vertical.into_inner()
            * problem.powertrain.mass
            * problem.criteria.gravity;
        let q: Matrix3<f64> = match objective.frame {
            FrameKind::Vehicle => Matrix3::identity(),
            FrameKind::Principal => Frame::principal(&problem.powertrain.inertia).0.axes,
            FrameKind::Tra => {
                Frame::tra(
                    &crate::tra::tra_direction(&problem.powertrain.inertia, &problem.axes.crank),
                    &problem.axes.crank,
                    &problem.axes.vertical,
                )
                .axes
            }
        };
        let mut frame_t = Matrix6::zeros();
        frame_t
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&q.transpose());
        frame_t
            .fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&q.transpose());
        let k = problem.stiffness_matrix();
        let rates = modal_rates::effective(problem);
        let mut nominal = factor.solve(&k);
        if rates != ModalRates::Static {
            let solver = ModalSolver::new(&m)
                .map_err(|e| FieldError::new("powertrain.inertia", e.to_string()))?;
            let d = modal_rates::solve(&solver, &problem.layout, &problem.powertrain.cg, rates)
                .map_err(|e| FieldError::new("criteria.modal_rates", e.to_string()))?;
            nominal.eigenvalues = d.modal.eigenvalues;
            nominal.modes = d.modal.modes;
        }
        let load_cases = loaded.load_cases.as_ref().map(|c| {
            let loads_vary = tolerances
                .targets
                .iter()
                .any(|t| matches!(t, Target::Mass | Target::Cg(_)));
            LoadCaseSweep::new(problem, c, loads_vary)
        });
        let case_names = load_cases.as_ref().map(|l| l.names()).unwrap_or_default();
        let outputs = SweepOutputs::new(
            load_cases
                .as_ref()
                .map(|l| (case_names.as_slice(), l.outputs.as_slice())),
        );
        let ke = objective.ke_fractions(&nominal.modes, objective.frame);
        let nominal_dominant = [0, 1, 2, 3, 4, 5].map(|j| dominant(&ke, j));
        let basis = (!tolerances.mass_varies).then(|| ModalBasis::new(&nominal.modes));
        let rates_only = tolerances.rates_only();
        let (springs, spring_hh) = match (&basis, rates_only) {
            (Some(b), true) => {
                let (s, h) = spring_terms(b, problem);
                (Some(s), h)
            }
            _ => (None, Vec::new()),
        };
        Ok(Self {
            problem: problem.clone(),
            problem_hash: fnv1a64_hex(loaded.source.identity_json().as_bytes()),
            tolerances,
            objective,
            nominal_dominant,
            nominal_frequencies_hz: nominal.frequencies_hz().into(),
            mass_lanes: MassLanes::splat(&factor),
            factor,
            gravity: Vector6::new(g.x, g.y, g.z, 0.0, 0.0, 0.0),
            frame_t,
            basis,
            spring_hh,
            springs,
            rates,
            outputs,
            load_cases,
        })
    }

    /// The sweep's outputs (a sample's row).
    pub fn outputs(&self) -> &SweepOutputs {
        &self.outputs
    }

    /// The sweep specification: sampling plus outputs with their limits.
    pub fn spec(&self, samples: u64, seed: u64, method: Method) -> SweepSpec {
        let outputs = self
            .outputs
            .iter()
            .map(|(out, name)| OutputSpec {
                name: name.to_string(),
                limits: self.limits(out),
                range: if out.is_indicator() {
                    RangeRule::Fixed { lo: 0.0, hi: 1.0 }
                } else {
                    RangeRule::default()
                },
            })
            .collect();
        SweepSpec {
            problem_name: self.problem.name.clone(),
            problem_hash: self.problem_hash.clone(),
            sampling: SamplingSpec {
                seed,
                samples,
                method,
                parameters: self.tolerances.parameters.clone(),
                correlations: self.tolerances.correlations.clone(),
            },
            outputs,
            bins: DEFAULT_BINS,
            pilot_samples: DEFAULT_PILOT_SAMPLES,
        }
    }

    /// Limits of an output: the band for frequencies, `ked_min_percent` for KE shares,
    /// the required gap (when fixed in Hz), `max_deflection`; none for the rest.
    fn limits(&self, out: SweepColumn) -> Limits {
        let o = &self.objective;
        let lim = |lower: Option<f64>, upper: Option<f64>| Limits { lower, upper };
        let out = match out {
            SweepColumn::Base(out) => out,
            SweepColumn::LoadCase(_, k) => return k.limits(),
        };
        match out {
            SweepOutput::Frequency(_) => lim(Some(o.f_lo), Some(o.f_hi)),
            SweepOutput::KeShare(_) => lim(self.tolerances.ked_min_percent, None),
            SweepOutput::Gap(_) => match o.separation {
                Separation::Hz(d) => lim(Some(d), None),
                Separation::Ratio(_) => lim(None, None),
            },
            SweepOutput::MaxStaticDeflection => lim(None, self.tolerances.max_deflection_m),
            SweepOutput::Objective
            | SweepOutput::Term(_)
            | SweepOutput::Switch(_)
            | SweepOutput::OrderSwitch => lim(None, None),
        }
    }

    /// Fresh per-chunk scratch.
    pub fn state(&self) -> SampleState {
        SampleState {
            pt: self.problem.powertrain.clone(),
            layout: self.problem.layout.clone(),
            mass_lanes: self.mass_lanes,
            batch: Batch::new(),
            masses: [self.problem.mass_matrix(); LANES],
            terms: [(Terms::default(), Violations::default()); LANES],
            failed: [false; LANES],
            offsets: vec![[Vector3::zeros(); LANES]; self.problem.layout.mounts.len()],
            rates: vec![[0.0; LANES]; self.spring_hh.len()],
            case_q: vec![
                Vector6::zeros();
                self.load_cases.as_ref().map_or(0, |l| l.cases.cases.len())
            ],
        }
    }

    /// Evaluate one sample (`values` in parameter order) into `out` (length
    /// [`SweepOutputs::len`]).
    /// Allocation-free. A design that cannot be solved leaves NaN (counted as failed).
    pub fn evaluate(&self, s: &mut SampleState, values: &[f64], out: &mut [f64]) {
        self.tolerances.apply(
            values,
            &self.problem.powertrain,
            &self.problem.layout,
            &mut s.pt,
            &mut s.layout,
        );
        if !Tolerances::physical(&s.pt, &s.layout) {
            out.fill(f64::NAN);
            return;
        }
        let cg = s.pt.cg;
        let k = s.layout.stiffness_matrix(&cg);
        if self.rates != ModalRates::Static {
            self.evaluate_dynamic(s, &k, out);
            return;
        }
        let g = if self.tolerances.mass_varies {
            match MassFactor6::new(&s.pt.mass_matrix()) {
                Some(f) => f.solve(&k),
                None => return,
            }
        } else {
            self.factor.solve(&k)
        };
        let f: [f64; 6] = g.eigenvalues.map(|l| l.max(0.0).sqrt() / (2.0 * PI)).into();
        let (mut t, mut v) = (Terms::default(), Violations::default());
        self.objective
            .layout_terms(&s.layout, &cg, &k, &mut t, &mut v);
        // KE shares; with varying mass properties the frames' M must follow the sample.
        let ke = if self.tolerances.mass_varies {
            self.ke_sampled_mass(&s.pt.mass_matrix(), &g.modes)
        } else {
            self.objective.ke_fractions(&g.modes, self.objective.frame)
        };
        self.objective
            .shape_terms_from(&ke, &g.modes, &mut t, &mut v);
        self.objective.frequency_terms(&f, &mut t, &mut v);
        self.objective.finish(&mut t, &mut v);
        self.fill_base(&f, &ke, &t, out);
        out[SweepOutput::MaxStaticDeflection.index()] =
            self.max_static_deflection(&s.layout, &cg, &k);
        self.fill_load_cases(s, out);
    }

    /// The load cases' outputs of the sample in `s.pt`, `s.layout` into its row `row`.
    #[inline]
    fn fill_load_cases(&self, s: &mut SampleState, row: &mut [f64]) {
        if let Some(lc) = &self.load_cases {
            lc.fill(&s.pt, &s.layout, &mut s.case_q, &mut row[BASE_OUTPUTS..]);
        }
    }

    /// The rest of [`Self::evaluate`] with dynamic modal rates: the sample's modes from
    /// [`modal_rates::solve`] with its own mass matrix; NaN outputs if it fails.
    fn evaluate_dynamic(&self, s: &mut SampleState, k: &Matrix6<f64>, out: &mut [f64]) {
        let cg = s.pt.cg;
        let m = s.pt.mass_matrix();
        let d = ModalSolver::new(&m)
            .ok()
            .and_then(|solver| modal_rates::solve_modes(&solver, &s.layout, &cg, self.rates).ok());
        let Some(d) = d else {
            out.fill(f64::NAN);
            return;
        };
        let f: [f64; 6] = d.modal.frequencies_hz.into();
        let (mut t, mut v) = (Terms::default(), Violations::default());
        self.objective
            .layout_terms(&s.layout, &cg, k, &mut t, &mut v);
        let ke = if self.tolerances.mass_varies {
            self.ke_sampled_mass(&m, &d.modal.modes)
        } else {
            self.objective
                .ke_fractions(&d.modal.modes, self.objective.frame)
        };
        self.objective
            .shape_terms_from(&ke, &d.modal.modes, &mut t, &mut v);
        self.objective.frequency_terms(&f, &mut t, &mut v);
        self.objective.finish(&mut t, &mut v);
        self.fill_base(&f, &ke, &t, out);
        out[SweepOutput::MaxStaticDeflection.index()] =
            self.max_static_deflection(&s.layout, &cg, k);
        self.fill_load_cases(s, out);
    }

    /// Largest mount deflection under gravity, m (NaN if K is singular).
    fn max_static_deflection(
        &self,
        layout: &MountLayout,
        cg: &nalgebra::Vector3<f64>,
        k: &Matrix6<f64>,
    ) -> f64 {
        match k.cholesky() {
            Some(c) => {
                let u = c.solve(&self.gravity);
                layout
                    .mounts
                    .iter()
                    .map(|m| (MountLayout::point_matrix(&(m.position - cg)) * u).norm())
                    .fold(0.0, f64::max)
            }
            None => f64::NAN,
        }
    }

    /// Evaluate `n ≤ BLOCK` samples at once (`values` row-major, `out` row-major with
    /// [`SweepOutputs::len`] per sample), solving their modal problems in one SIMD batch.
    /// Allocation-free. Equal to [`Self::evaluate`] up to rounding (tested).
    ///
    /// With the nominal mass matrix (no mass, CG or inertia tolerance) the batch is
    /// solved in the nominal modal basis ([`crate::eigen6::basis`]): `A = Wᵀ K W`, formed
    /// from precomputed spring terms when only rates vary, else by projecting `K`; the
    /// static deflection is then `u = Φ Λ⁻¹ Φᵀ F` from the modes (no second solve).
    /// Otherwise each lane gets its own Cholesky factor of `M` and is solved cold.
    pub fn evaluate_block(&self, s: &mut SampleState, values: &[f64], out: &mut [f64], n: usize) {
        let dim = self.tolerances.parameters.len();
        let width = self.outputs.len();
        if self.rates != ModalRates::Static {
            for lane in 0..n {
                let (x, o) = (
                    &values[lane * dim..(lane + 1) * dim],
                    &mut out[lane * width..(lane + 1) * width],
                );
                self.evaluate(s, x, o);
            }
            return;
        }
        let vary = self.tolerances.mass_varies;
        let statics = self.objective.needs_statics();
        s.batch.clear();
        for lane in 0..n {
            let x = &values[lane * dim..(lane + 1) * dim];
            if self.springs.is_some() {
                self.tolerances
                    .apply_rates(x, &self.problem.layout, &mut s.layout);
            } else {
                self.tolerances.apply(
                    x,
                    &self.problem.powertrain,
                    &self.problem.layout,
                    &mut s.pt,
                    &mut s.layout,
                );
            }
            let cg = s.pt.cg;
            // Non-physical samples (a rate or the mass ≤ 0) fail as a whole: their
            // frequencies would be clipped to 0 Hz and distort the statistics.
            s.failed[lane] = !Tolerances::physical(&s.pt, &s.layout);
            // The load cases need this lane's layout, which the next lane overwrites.
            if !s.failed[lane] {
                self.fill_load_cases(s, &mut out[lane * width..(lane + 1) * width]);
            }
            for (off, m) in s.offsets.iter_mut().zip(&s.layout.mounts) {
                off[lane] = m.position - cg;
            }
            // K itself only where something needs it: a projection, a cold solve, or
            // the objective's static limits.
            let need_k = statics || self.springs.is_none();
            let k = if need_k {
                s.layout.stiffness_matrix(&cg)
            } else {
                Matrix6::zeros()
            };
            match (&self.basis, &self.springs) {
                (Some(_), Some(springs)) => {
                    for (r, sp) in s.rates.iter_mut().zip(springs) {
                        r[lane] = s.layout.mounts[sp.mount].rate.static_rate(sp.axis);
                    }
                }
                (Some(b), None) => {
                    s.batch.set_packed(lane, &b.project(&k));
                }
                (None, _) => {
                    s.batch.set(lane, &k);
                    let m = s.pt.mass_matrix();
                    match MassFactor6::new(&m).filter(|_| !s.failed[lane]) {
                        Some(f) => s.mass_lanes.set_lane(lane, &f),
                        None => {
                            s.failed[lane] = true;
                            s.mass_lanes.set_lane(lane, &self.factor);
                        }
                    }
                    s.masses[lane] = m;
                }
            }
            let (t, v) = &mut s.terms[lane];
            *t = Terms::default();
            *v = Violations::default();
            // `k` is read only for static limits (`statics`), and formed then.
            self.objective.layout_terms(&s.layout, &cg, &k, t, v);
        }
        // Pad the unused lanes' rates with lane 0's (the batch pads its input likewise).
        for lane in n..LANES {
            for r in s.rates.iter_mut() {
                r[lane] = r[0];
            }
        }
        if self.springs.is_some() {
            accumulate_terms(s.batch.packed_mut(), &s.rates, &self.spring_hh);
        }
        match &self.basis {
            Some(b) => s.batch.solve_in_basis(n, b),
            None => s.batch.solve(n, &s.mass_lanes),
        }
        for lane in 0..n {
            let o = &mut out[lane * width..(lane + 1) * width];
            if s.failed[lane] {
                o.fill(f64::NAN);
                continue;
            }
            let lam = s.batch.eigenvalues(lane);
            let f = s.batch.frequencies_hz(lane);
            let modes = s.batch.modes(lane);
            let ke = if vary {
                self.ke_sampled_mass(&s.masses[lane], &modes)
            } else {
                self.objective.ke_fractions(&modes, self.objective.frame)
            };
            let (t, v) = &mut s.terms[lane];
            self.objective.shape_terms_from(&ke, &modes, t, v);
            self.objective.frequency_terms(&f, t, v);
            self.objective.finish(t, v);
            self.fill_base(&f, &ke, t, o);
            o[SweepOutput::MaxStaticDeflection.index()] =
                self.modal_static_deflection(&modes, &lam, s.offsets.iter().map(|x| &x[lane]));
        }
    }

    /// Largest mount deflection under gravity from the modes, m:
    /// `u = K⁻¹F = Φ Λ⁻¹ Φᵀ F` (`ΦᵀKΦ = Λ`, `ΦᵀMΦ = I`), mount `i` moves `u_t + θ × r_i`.
    /// NaN if an eigenvalue is not positive (K singular), as the Cholesky path gives.
    fn modal_static_deflection<'a>(
        &self,
        modes: &Matrix6<f64>,
        lam: &[f64; 6],
        offsets: impl Iterator<Item = &'a Vector3<f64>>,
    ) -> f64 {
        if lam.iter().any(|&l| l.is_nan() || l <= 0.0) {
            return f64::NAN;
        }
        let mut u = Vector6::zeros();
        for (phi, l) in modes.column_iter().zip(lam) {
            u += phi * (phi.dot(&self.gravity) / l);
        }
        let ut = Vector3::new(u[0], u[1], u[2]);
        let th = Vector3::new(u[3], u[4], u[5]);
        offsets
            .map(|r| (ut + th.cross(r)).norm())
            .fold(0.0, f64::max)
    }

    /// KE fractions of `modes` (vehicle axes) for a sample's own mass matrix `m`, in the
    /// objective's frame at its nominal orientation.
    fn ke_sampled_mass(&self, m: &Matrix6<f64>, modes: &Matrix6<f64>) -> Matrix6<f64> {
        let t = &self.frame_t;
        crate::ked::ked_fractions(&(t * m * t.transpose()), &(t * modes))
    }

    /// Fill every output but the static deflection.
    fn fill_base(&self, f: &[f64; 6], ke: &Matrix6<f64>, t: &Terms, out: &mut [f64]) {
        use SweepOutput as O;
        let mut dom = [0usize; 6];
        for j in 0..6 {
            out[O::Frequency(j).index()] = f[j];
            dom[j] = dominant(ke, j);
            out[O::KeShare(j).index()] = 100.0 * ke[(dom[j], j)];
        }
        for j in 0..5 {
            out[O::Gap(j).index()] = f[j + 1] - f[j];
        }
        out[O::Objective.index()] = t.total;
        for (i, &term) in SWEEP_TERMS.iter().enumerate() {
            out[O::Term(i).index()] = t.get(term);
        }
        let mut order = false;
        for j in 0..6 {
            let switched = dom[j] != self.nominal_dominant[j];
            out[O::Switch(j).index()] = f64::from(u8::from(switched));
            order |= switched;
        }
        // The same set of dominant DOFs in another order: modes swapped places.
        let swapped = order && {
            let mut a = dom;
            let mut b = self.nominal_dominant;
            a.sort_unstable();
            b.sort_unstable();
            a == b
        };
        out[O::OrderSwitch.index()] = f64::from(u8::from(swapped));
    }

    /// Metadata for `meta.json`.
    pub fn meta(&self) -> SweepMeta {
        let load_cases = self
            .load_cases
            .as_ref()
            .map(|l| l.names())
            .unwrap_or_default();
        SweepMeta {
            problem: self.problem.name.clone(),
            nominal_frequencies_hz: self.nominal_frequencies_hz,
            nominal_dominant: self
                .nominal_dominant
                .iter()
                .map(|&d| COORDINATE_NAMES[d].to_string())
                .collect(),
            parameters: self
                .tolerances
                .parameters
                .iter()
                .map(|p| p.name.clone())
                .collect(),
            load_cases,
        }
    }
}

/// One mode in `robust.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ModeStats {
    /// 1-based mode number (frequency order).
    pub mode: usize,
    /// Nominal frequency, Hz.
    pub nominal_frequency_hz: f64,
    /// Nominal dominant DOF.
    pub nominal_dominant: String,
    /// Frequency statistics, Hz (with band-limit capability).
    pub frequency_hz: OutputSummary,
    /// Largest KE share statistics, %.
    pub ke_max_percent: OutputSummary,
    /// Probability that the dominant DOF differs from nominal.
    pub dominant_switch_probability: f64,
}

/// `robust.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RobustReport {
    /// Problem name.
    pub problem: String,
    /// mountopt version.
    pub version: String,
    /// Samples evaluated.
    pub samples: u64,
    /// Samples whose evaluation failed.
    pub failed_samples: u64,
    /// Seed.
    pub seed: u64,
    /// `"mc"` or `"lhs"`.
    pub method: Method,
    /// Units of the numbers below.
    pub units: &'static str,
    /// Toleranced parameters.
    pub parameters: Vec<String>,
    /// The six modes.
    pub modes: Vec<ModeStats>,
    /// Adjacent gaps, Hz (with separation capability).
    pub separations: Vec<OutputSummary>,
    /// Objective and its terms.
    pub objective: Vec<OutputSummary>,
    /// Largest static mount deflection under gravity, m.
    pub max_static_deflection_m: OutputSummary,
    /// Probability that modes change order.
    pub mode_order_switch_probability: f64,
    /// The load cases, in the problem's order (absent without load cases).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub load_cases: Vec<LoadCaseStats>,
}

/// One load case in `robust.json` (its outputs: [`super::load_cases`]).
#[derive(Debug, Clone, Serialize)]
pub struct LoadCaseStats {
    /// Case name.
    pub case: String,
    /// Samples in which the case has no equilibrium (counted as exceeding a limit; their
    /// utilisation, deflection and snubber outputs are empty).
    pub no_equilibrium_samples: u64,
    /// P(a travel or load limit exceeded, or no equilibrium): the mean of `exceed`.
    pub exceed_probability: f64,
    /// Wilson 95 % interval of `exceed_probability`.
    pub exceed_probability_wilson95: [f64; 2],
    /// P(snubber contact), among the samples with an equilibrium.
    pub snubber_probability: f64,
    /// Largest deflection relative to its travel limit (capability against 1); absent
    /// when no mount has a travel limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub utilisation: Option<OutputSummary>,
    /// Largest deflection of any mount direction, m.
    pub max_deflection_m: OutputSummary,
    /// The 0/1 exceed indicator.
    pub exceed: OutputSummary,
    /// The 0/1 snubber indicator.
    pub snubber: OutputSummary,
}

/// `units` of `robust.json` without and with load cases.
const UNITS: &str = "frequencies Hz, KE shares %, deflections m, objective terms dimensionless";
const UNITS_LOAD_CASES: &str = "frequencies Hz, KE shares %, deflections m, objective terms dimensionless; load cases: utilisation dimensionless (limit 1), deflections m, exceed and snubber 0/1 (mean = probability)";

/// Assemble `robust.json` from a whole-run partial (single process or merged). Every
/// output the report shows is looked up by name; one missing is an error.
pub fn report(partial: &Partial, meta: &SweepMeta) -> Result<RobustReport, MissingOutput> {
    let s = partial.summaries();
    let by_name = |name: String| -> Result<OutputSummary, MissingOutput> {
        s.iter()
            .find(|o| o.name == name)
            .cloned()
            .ok_or(MissingOutput(name))
    };
    let at = |out: SweepOutput| by_name(out.name());
    let modes = (0..6)
        .map(|j| {
            Ok(ModeStats {
                mode: j + 1,
                nominal_frequency_hz: meta.nominal_frequencies_hz[j],
                nominal_dominant: meta.nominal_dominant.get(j).cloned().unwrap_or_default(),
                frequency_hz: at(SweepOutput::Frequency(j))?,
                ke_max_percent: at(SweepOutput::KeShare(j))?,
                dominant_switch_probability: at(SweepOutput::Switch(j))?.mean,
            })
        })
        .collect::<Result<_, MissingOutput>>()?;
    // A failed sample has no base outputs (a case without equilibrium empties only its
    // own outputs: counted per case below).
    let mut failed = 0;
    for &o in &SweepOutput::BASE {
        failed = failed.max(at(o)?.non_finite);
    }
    let load_cases = meta
        .load_cases
        .iter()
        .map(|c| {
            let exceed = by_name(CaseOutput::Exceed.name(c))?;
            let max_deflection_m = by_name(CaseOutput::MaxDeflection.name(c))?;
            let snubber = by_name(CaseOutput::Snubber.name(c))?;
            Ok(LoadCaseStats {
                case: c.clone(),
                no_equilibrium_samples: max_deflection_m.non_finite.saturating_sub(failed),
                exceed_probability: exceed.mean,
                exceed_probability_wilson95: wilson95(exceed.mean, exceed.count as f64),
                snubber_probability: snubber.mean,
                utilisation: by_name(CaseOutput::Utilisation.name(c)).ok(),
                max_deflection_m,
                exceed,
                snubber,
            })
        })
        .collect::<Result<_, MissingOutput>>()?;
    let objective = std::iter::once(SweepOutput::Objective)
        .chain((0..SWEEP_TERMS.len()).map(SweepOutput::Term))
        .map(at)
        .collect::<Result<_, _>>()?;
    Ok(RobustReport {
        problem: meta.problem.clone(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        samples: partial.samples(),
        failed_samples: failed,
        seed: partial.identity.seed,
        method: partial.identity.method,
        units: if meta.load_cases.is_empty() {
            UNITS
        } else {
            UNITS_LOAD_CASES
        },
        parameters: meta.parameters.clone(),
        modes,
        separations: (0..5)
            .map(|j| at(SweepOutput::Gap(j)))
            .collect::<Result<_, _>>()?,
        objective,
        max_static_deflection_m: at(SweepOutput::MaxStaticDeflection)?,
        mode_order_switch_probability: at(SweepOutput::OrderSwitch)?.mean,
        load_cases,
    })
}

fn cap(o: &OutputSummary) -> String {
    let c = &o.capability;
    if o.limits.lower.is_none() && o.limits.upper.is_none() {
        return String::new();
    }
    format!(
        "  P(viol) {:.4}  sigma {}  Cpk {}",
        c.p_violation,
        c.sigma_level.map_or("-".into(), |x| format!("{x:.2}")),
        c.cpk.map_or("-".into(), |x| format!("{x:.2}"))
    )
}

/// The readable summary table.
pub fn summary_table(r: &RobustReport) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} samples ({:?}, seed {}), {} failed",
        r.problem, r.samples, r.method, r.seed, r.failed_samples
    );
    let _ = writeln!(
        out,
        "{:<5}{:>9}{:>10}{:>9}{:>9}{:>9}{:>9}{:>9}{:>9}  band limits",
        "mode", "nominal", "mean", "std", "p01", "p50", "p99", "KE% p05", "switch"
    );
    for m in &r.modes {
        let f = &m.frequency_hz;
        let _ = writeln!(
            out,
            "{:<5}{:>9.3}{:>10.3}{:>9.3}{:>9.3}{:>9.3}{:>9.3}{:>9.1}{:>9.4}{}",
            m.mode,
            m.nominal_frequency_hz,
            f.mean,
            f.std,
            f.p01,
            f.p50,
            f.p99,
            m.ke_max_percent.p05,
            m.dominant_switch_probability,
            cap(f)
        );
    }
    for g in &r.separations {
        let _ = writeln!(
            out,
            "{:<12} mean {:>8.3} Hz  p01 {:>8.3}{}",
            g.name,
            g.mean,
            g.p01,
            cap(g)
        );
    }
    let j = &r.objective[0];
    let _ = writeln!(
        out,
        "objective J  mean {:.6}  std {:.6}  p95 {:.6}",
        j.mean, j.std, j.p95
    );
    let d = &r.max_static_deflection_m;
    let _ = writeln!(
        out,
        "max static deflection  mean {:.3} mm  p99 {:.3} mm{}",
        d.mean * 1e3,
        d.p99 * 1e3,
        cap(d)
    );
    let _ = writeln!(
        out,
        "mode order switch probability {:.4}",
        r.mode_order_switch_probability
    );
    load_case_table(&mut out, &r.load_cases);
    out
}

/// The load cases' block of [`summary_table`] (nothing without load cases).
fn load_case_table(out: &mut String, cases: &[LoadCaseStats]) {
    use std::fmt::Write;
    if cases.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "load cases: P(exceed) = P(a travel or load limit exceeded or no equilibrium), Wilson 95 %; utilisation = largest |d| / max_deflection"
    );
    let _ = writeln!(
        out,
        "{:<16}{:>10}{:>20}{:>11}{:>11}{:>10}{:>14}{:>11}",
        "case",
        "P(exceed)",
        "95 % interval",
        "P(snubber)",
        "util mean",
        "util p99",
        "max d p99 mm",
        "no equil."
    );
    for c in cases {
        let [lo, hi] = c.exceed_probability_wilson95;
        let (um, u99) = c
            .utilisation
            .as_ref()
            .map_or(("-".to_string(), "-".to_string()), |u| {
                (format!("{:.3}", u.mean), format!("{:.3}", u.p99))
            });
        let _ = writeln!(
            out,
            "{:<16}{:>10.4}{:>20}{:>11.4}{:>11}{:>10}{:>14.3}{:>11}",
            c.case,
            c.exceed_probability,
            format!("[{lo:.4}, {hi:.4}]"),
            c.snubber_probability,
            um,
            u99,
            c.max_deflection_m.p99 * 1e3,
            c.no_equilibrium_samples
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::Sampler;

    /// The shipped example `file` with `tolerance` appended as its `[tolerance]` section.
    fn sweep_of(file: &str, tolerance: &str) -> ToleranceSweep {
        let path = format!("{}/problems/{file}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap() + "\n" + tolerance;
        let p =
            crate::problem::from_str(&text, crate::problem::Format::Toml, path.as_ref()).unwrap();
        ToleranceSweep::new(&p).unwrap()
    }

    /// The thesis problem with `tolerance` as its `[tolerance]` section.
    fn sweep_with(tolerance: &str) -> ToleranceSweep {
        sweep_of("thesis.toml", tolerance)
    }

    /// Every output of `evaluate_block` (basis or per-lane-mass path) equals the scalar
    /// cold solve of `evaluate` (Cholesky form, static deflection by a K solve).
    fn block_equals_scalar(sw: &ToleranceSweep, expect_springs: bool, expect_basis: bool) {
        assert_eq!(sw.springs.is_some(), expect_springs);
        assert_eq!(sw.basis.is_some(), expect_basis);
        let spec = sw.spec(64, 7, crate::robust::Method::MonteCarlo);
        let sampler = Sampler::new(&spec.sampling).unwrap();
        let dim = sampler.dimension();
        let width = sw.outputs().len();
        let mut scratch = sampler.scratch();
        let mut state = sw.state();
        let mut scalar_state = sw.state();
        for block in 0..8 {
            let n = if block == 7 { 5 } else { BLOCK }; // a short last block too
            let mut values = vec![0.0; dim * n];
            for i in 0..n {
                let k = (block * BLOCK + i) as u64;
                sampler.sample(k, &mut scratch, &mut values[i * dim..(i + 1) * dim]);
            }
            let mut out = vec![f64::NAN; width * n];
            sw.evaluate_block(&mut state, &values, &mut out, n);
            for i in 0..n {
                let mut one = vec![f64::NAN; width];
                sw.evaluate(&mut scalar_state, &values[i * dim..(i + 1) * dim], &mut one);
                for (o, (&a, &b)) in out[i * width..(i + 1) * width].iter().zip(&one).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-9 * b.abs().max(1e-3),
                        "sample {i} of block {block}, output {o}: block {a} vs scalar {b}"
                    );
                }
            }
        }
    }

    /// The sweep's `objective` output is the optimizer's objective of the same sampled
    /// design (all terms, here with a KE target that is not met, so `targets` counts).
    #[test]
    fn objective_output_is_the_objective_of_the_sampled_design() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/thesis-robust-opt.toml"
        );
        let text = std::fs::read_to_string(path).unwrap()
            + "\n[[optimize.objective.target]]\ndof = \"rx\"\nframe = \"tra\"\nmin_percent = 99\nrho = 10\n";
        let p =
            crate::problem::from_str(&text, crate::problem::Format::Toml, path.as_ref()).unwrap();
        let sw = ToleranceSweep::new(&p).unwrap();
        let spec = sw.spec(16, 3, crate::robust::Method::MonteCarlo);
        let sampler = Sampler::new(&spec.sampling).unwrap();
        let dim = sampler.dimension();
        let mut scratch = sampler.scratch();
        let mut values = vec![0.0; dim * BLOCK];
        for i in 0..BLOCK {
            sampler.sample(i as u64, &mut scratch, &mut values[i * dim..(i + 1) * dim]);
        }
        let width = sw.outputs().len();
        let mut out = vec![f64::NAN; width * BLOCK];
        sw.evaluate_block(&mut sw.state(), &values, &mut out, BLOCK);
        let (mut pt, mut layout) = (p.powertrain.clone(), p.layout.clone());
        let mut with_targets = 0;
        for i in 0..BLOCK {
            let x = &values[i * dim..(i + 1) * dim];
            sw.tolerances
                .apply(x, &p.powertrain, &p.layout, &mut pt, &mut layout);
            let k = layout.stiffness_matrix(&pt.cg);
            let g = MassFactor6::new(&pt.mass_matrix()).unwrap().solve(&k);
            let f: [f64; 6] = g.frequencies_hz().into();
            let (t, _) = sw.objective.evaluate(&f, &g.modes, &layout, &pt.cg, &k);
            let j = out[i * width + SweepOutput::Objective.index()];
            assert!(
                (j - t.total).abs() <= 1e-9 * t.total.abs().max(1e-9),
                "{j} vs {}",
                t.total
            );
            with_targets += usize::from(t.targets > 0.0);
        }
        assert!(
            with_targets > 0,
            "the target never counts: the test is void"
        );
    }

    /// `problems/load-cases.toml` with `tolerance` as its `[tolerance]` section.
    fn load_case_sweep(tolerance: &str) -> ToleranceSweep {
        sweep_of("load-cases.toml", tolerance)
    }

    /// The load-case outputs of a block equal the scalar path's on the three block paths
    /// (spring terms, projection, per-lane mass), and they follow the base outputs.
    #[test]
    fn load_case_outputs_of_a_block_equal_the_scalar_path() {
        let rates =
            "[tolerance]\n[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 8 }\n";
        let sw = load_case_sweep(rates);
        let cases = sw.load_cases.as_ref().unwrap().cases.cases.len();
        assert_eq!(sw.outputs().len(), BASE_OUTPUTS + 4 * cases);
        let names: Vec<&str> = sw.outputs().iter().map(|o| o.1).collect();
        assert_eq!(
            names[BASE_OUTPUTS..BASE_OUTPUTS + 4],
            [
                "lc_curb_utilisation",
                "lc_curb_max_deflection_m",
                "lc_curb_exceed",
                "lc_curb_snubber"
            ]
        );
        block_equals_scalar(&sw, true, true);
        let geometry = format!("{rates}position = {{ sigma = 2 }}\n");
        block_equals_scalar(&load_case_sweep(&geometry), false, true);
        let mass = format!(
            "{rates}[tolerance.powertrain]\nmass = {{ sigma_percent = 3 }}\ncg = {{ sigma = 3 }}\n"
        );
        block_equals_scalar(&load_case_sweep(&mass), false, false);
    }

    /// Shards carry their outputs' names: shards of a sweep with load cases merge, and one
    /// whose outputs differ (here without a case's outputs, as a run without that case
    /// would have) is refused by name, not merged column by column.
    #[test]
    fn shards_with_other_outputs_do_not_merge() {
        let sw = load_case_sweep(
            "[tolerance]\n[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 5 }\n",
        );
        let spec = sw.spec(40, 2, Method::default());
        let shard = |index| {
            crate::robust::sweep_blocks(
                &spec,
                crate::robust::Shard { index, count: 2 },
                || sw.state(),
                |s, v, out, n| sw.evaluate_block(s, v, out, n),
                BLOCK,
                &crate::robust::SweepOptions::default(),
            )
            .unwrap()
        };
        let (a, mut b) = (shard(0), shard(1));
        let merged = crate::robust::merge_partials(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(merged.outputs.len(), sw.outputs().len());
        assert!(report(&merged, &sw.meta()).unwrap().load_cases.len() > 1);
        let mut renamed = b.clone();
        renamed.outputs[BASE_OUTPUTS].name = "lc_other_utilisation".into();
        let e = crate::robust::merge_partials(&[a.clone(), renamed]).unwrap_err();
        assert!(e.to_string().contains("output name"), "{e}");
        b.outputs.retain(|o| !o.name.starts_with("lc_pothole_"));
        let e = crate::robust::merge_partials(&[a, b])
            .unwrap_err()
            .to_string();
        assert!(e.contains("number of outputs"), "{e}");
    }

    #[test]
    fn rate_tolerances_use_spring_terms_in_the_modal_basis() {
        let sw = sweep_with(
            "[tolerance]\n[[tolerance.mount]]\nname = \"mid\"\nstiffness = { sigma_percent = 8 }\n\
             [[tolerance.mount]]\nname = \"left_rear\"\nstiffness = { three_sigma_percent = 20 }\n\
             [[tolerance.mount]]\nname = \"front\"\nstiffness_factor = { uniform_percent = 10 }\n",
        );
        block_equals_scalar(&sw, true, true);
    }

    #[test]
    fn geometry_tolerances_project_k_into_the_modal_basis() {
        let sw = sweep_with(
            "[tolerance]\n[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 5 }\n\
             position = { sigma = 5 }\nangles = { uniform = 3 }\n",
        );
        block_equals_scalar(&sw, false, true);
    }

    #[test]
    fn mass_tolerances_solve_each_lane_with_its_own_mass() {
        let sw = sweep_with(
            "[tolerance]\n[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 5 }\n\
             [tolerance.powertrain]\nmass = { sigma_percent = 3 }\ncg = { sigma = 4 }\n\
             inertia = { sigma_percent = 5 }\n",
        );
        block_equals_scalar(&sw, false, false);
    }

    #[test]
    fn output_table_places_and_names_every_output_once() {
        let sw = sweep_with(
            "[tolerance]\n[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 5 }\n",
        );
        let table = sw.outputs();
        assert_eq!(table.len(), BASE_OUTPUTS);
        for (i, (o, name)) in table.iter().enumerate() {
            assert_eq!(SweepOutput::BASE[i].index(), i, "{o:?}");
            assert_eq!(SweepColumn::Base(SweepOutput::BASE[i]), o);
            assert_eq!(table.find(name), Some((i, o)));
        }
        assert_eq!(table.find("f7_hz"), None);
        let names: Vec<String> = sw
            .spec(8, 0, Method::default())
            .outputs
            .into_iter()
            .map(|o| o.name)
            .collect();
        assert_eq!(names.len(), BASE_OUTPUTS);
        assert_eq!(
            names[17..21],
            ["objective", "decoupling", "band", "separation"]
        );
        assert_eq!(names[21], "max_static_deflection_m");
        assert_eq!(names[BASE_OUTPUTS - 1], "order_switch");
    }

    #[test]
    fn a_missing_output_is_an_error_not_output_zero() {
        let sw = sweep_with(
            "[tolerance]\n[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 5 }\n",
        );
        let spec = sw.spec(64, 1, Method::default());
        let mut p = crate::robust::sweep_blocks(
            &spec,
            crate::robust::Shard::WHOLE,
            || sw.state(),
            |s, v, out, n| sw.evaluate_block(s, v, out, n),
            BLOCK,
            &crate::robust::SweepOptions::default(),
        )
        .unwrap();
        assert!(report(&p, &sw.meta()).is_ok());
        p.outputs.retain(|o| o.name != "band");
        assert_eq!(
            report(&p, &sw.meta()).unwrap_err(),
            MissingOutput("band".into())
        );
    }
}
