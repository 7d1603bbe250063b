//! The supplier specification of a layout: per mount one sheet (CSV, JSON and a printable
//! HTML page) and an index, the files of `mountopt spec FILE` and of `spec/` in every
//! optimize output directory.
//!
//! Per mount:
//!
//! - **name and part** (the catalogue part `optimize` picked, or `[[mount]] part`);
//! - **position** of the elastic centre in vehicle axes and **orientation**: the Euler
//!   angles of the mount's own sequence (e.g. Z-X-Z, `R = Rz(a)·Rx(b)·Rz(c)`) and the
//!   local axes u, v, w as unit vectors in vehicle axes (the columns of `R`; `w = u × v`);
//! - **static rates** `k_u, k_v, k_w` along u, v, w with a **tolerance window**
//!   `[k_min, k_max]`, from, in this order of precedence: the part's tolerances (the
//!   catalogue's `tol_*`, or `[[mount]] rate_tolerance`), `±t·k`; the `[tolerance]`
//!   section (a normal σ gives ±3σ, a ±3σ band or a uniform ±h its half-width, a
//!   truncated normal its truncation; relative tolerances act on this design's rate,
//!   absolute ones are offsets; a `stiffness_factor` multiplies); else **not specified**
//!   (no window is invented);
//! - **dynamic rate** `|K*(f)|` and **loss angle** `δ = atan2(K″, K′)` per direction at
//!   stated frequencies: the idle firing frequency, the six modes' frequencies of this
//!   layout, and [`FIXED_FREQUENCIES_HZ`] (10, 25, 50, 100 Hz), read through the mount's
//!   rate model (`mount_rate`: a constant rate has `|K*| = k` and `δ = 0`);
//! - **preload at curb**: the static force under gravity alone (powertrain at rest on its
//!   mounts, `K u = F_g`, [`crate::statics`]), stated as the force **on the mount** (by
//!   the powertrain: the negated reaction on the powertrain) in the mount's local axes
//!   u, v, w, positive along the positive local axis; the static deflection with the same
//!   axes and sign (the powertrain side relative to the base).
//!
//! Units are the problem file's (length, stiffness, angle; forces in N, frequencies in Hz),
//! stated in every CSV column header, every HTML table header and the JSON's `units`.
//! Rounding (what is meant for people, [`round_sig`]): rates, forces, deflections and
//! frequencies to 4 significant figures; positions to 0.1 mm (in the file's length unit);
//! angles to 0.01° (0.0001 rad); axis components to 4 decimals; tolerances to 3
//! significant figures of the percentage.

mod html;

use crate::geometry::EulerSequence;
use crate::io::{Output, OutputError};
use crate::modal::ModalSolver;
use crate::model::{MountLayout, Problem};
use crate::robust::{Distribution, Scale};
use crate::statics::{gravity_load, solve_case};
use crate::tolerance::{Target, Tolerances};
use serde::Serialize;

/// The fixed frequencies of every sheet's dynamic-rate table, Hz.
pub const FIXED_FREQUENCIES_HZ: [f64; 4] = [10.0, 25.0, 50.0, 100.0];

/// Where a mount's part and its tolerances come from.
#[derive(Debug, Clone, PartialEq)]
pub struct PartInfo {
    /// Part number.
    pub part: String,
    /// Rate tolerances along u, v, w as fractions (±), if known.
    pub tolerance: Option<[f64; 3]>,
    /// The source, as the sheet names it (e.g. `catalogue problems/catalogue/rear.csv`).
    pub source: String,
}

/// What a specification is made from: a problem, the layout to specify (the problem's own,
/// or an optimized one) and what only the caller knows.
#[derive(Debug, Clone)]
pub struct SpecInput<'a> {
    /// The problem (mass, engine, axes, units, gravity).
    pub problem: &'a Problem,
    /// The layout to specify, SI.
    pub layout: &'a MountLayout,
    /// Each mount's Euler sequence and angles (rad), as the design states them.
    pub orientations: Vec<(EulerSequence, [f64; 3])>,
    /// Each mount's part, if any (file order).
    pub parts: Vec<Option<PartInfo>>,
    /// The `[tolerance]` section, if any.
    pub tolerances: Option<&'a Tolerances>,
    /// What the specification is of (a line for the page headers), e.g. the best design
    /// of an optimization.
    pub subject: String,
}

impl<'a> SpecInput<'a> {
    /// The specification of a problem file's own layout: orientations as given, parts
    /// from `[[mount]] part` / `rate_tolerance`.
    pub fn of_problem(problem: &'a Problem, tolerances: Option<&'a Tolerances>) -> Self {
        SpecInput {
            problem,
            layout: &problem.layout,
            orientations: problem
                .layout
                .mounts
                .iter()
                .map(|m| m.euler_angles())
                .collect(),
            parts: problem
                .layout
                .mounts
                .iter()
                .map(|m| mount_part(m, "[[mount]] rate_tolerance"))
                .collect(),
            tolerances,
            subject: format!("the layout of problem {}", problem.name),
        }
    }
}

/// A mount's own `part` / `rate_tolerance` keys as a [`PartInfo`] (`source` names where
/// the tolerance came from).
pub fn mount_part(m: &crate::model::Mount, source: &str) -> Option<PartInfo> {
    if m.part.is_none() && m.rate_tolerance.is_none() {
        return None;
    }
    Some(PartInfo {
        part: m.part.clone().unwrap_or_default(),
        tolerance: m.rate_tolerance,
        source: source.to_string(),
    })
}

/// A frequency of the dynamic-rate table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Frequency {
    /// What it is: `idle firing`, `mode 1` … `mode 6`, or `fixed`.
    pub label: String,
    /// Hz (4 significant figures).
    pub hz: f64,
}

/// A tolerance window of one static rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Window {
    /// Lowest accepted rate, stiffness unit.
    pub min: f64,
    /// Highest accepted rate, stiffness unit.
    pub max: f64,
    /// `min` as a percentage below the rate (negative), %.
    pub minus_percent: f64,
    /// `max` as a percentage above the rate, %.
    pub plus_percent: f64,
    /// Where the window comes from and how it was formed.
    pub source: String,
}

/// The dynamic rate of one direction at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DynamicRate {
    /// Frequency, Hz.
    pub hz: f64,
    /// `|K*|`, stiffness unit.
    pub magnitude: f64,
    /// Loss angle `atan2(K″, K′)`, angle unit.
    pub loss_angle: f64,
}

/// One local direction of a mount.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Direction {
    /// `u`, `v` or `w`.
    pub axis: &'static str,
    /// The axis as a unit vector in vehicle axes (4 decimals).
    pub vector: [f64; 3],
    /// Static rate, stiffness unit.
    pub static_rate: f64,
    /// Tolerance window; `None`: not specified.
    pub window: Option<Window>,
    /// Preload at curb: force on the mount along this axis, N.
    pub preload_n: f64,
    /// Static deflection at curb along this axis, length unit.
    pub deflection: f64,
    /// `|K*|` and loss angle at each of the sheet's frequencies, in their order.
    pub dynamic: Vec<DynamicRate>,
}

/// One mount's sheet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sheet {
    /// 1-based position in the file.
    pub index: usize,
    /// Mount name.
    pub name: String,
    /// Part number, if any.
    pub part: Option<String>,
    /// The file's note, if any.
    pub note: Option<String>,
    /// Elastic centre in vehicle axes, length unit (to 0.1 mm).
    pub position: [f64; 3],
    /// Euler sequence key (`euler_zxz`, …).
    pub euler_sequence: &'static str,
    /// The sequence's rotation, e.g. `R = Rz(a)·Rx(b)·Rz(c)`.
    pub euler_definition: &'static str,
    /// Euler angles a, b, c, angle unit.
    pub euler_angles: [f64; 3],
    /// Local directions u, v, w.
    pub directions: Vec<Direction>,
    /// Magnitude of the preload, N.
    pub preload_magnitude_n: f64,
    /// The file stem of the sheet's files (`01-front`).
    pub file_stem: String,
}

/// The units of every number of a specification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpecUnits {
    /// Positions and deflections.
    pub length: &'static str,
    /// Rates.
    pub stiffness: &'static str,
    /// Euler and loss angles.
    pub angle: &'static str,
    /// Forces.
    pub force: &'static str,
    /// Frequencies.
    pub frequency: &'static str,
}

/// The conventions stated on every sheet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Conventions {
    /// Vehicle axes and the problem's vertical and crank axes.
    pub axes: String,
    /// Local axes and Euler angles.
    pub orientation: String,
    /// Preload and deflection sign convention.
    pub preload: String,
    /// Tolerance windows and their precedence.
    pub tolerance: String,
    /// Dynamic rate and loss angle.
    pub dynamic: String,
    /// Rounding.
    pub rounding: String,
}

/// A complete specification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spec {
    /// Problem name.
    pub problem: String,
    /// What it specifies.
    pub subject: String,
    /// Units of every number.
    pub units: SpecUnits,
    /// Conventions.
    pub conventions: Conventions,
    /// Powertrain mass, kg (4 significant figures).
    pub powertrain_mass_kg: f64,
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
    /// The dynamic-rate frequencies.
    pub frequencies: Vec<Frequency>,
    /// Per mount.
    pub mounts: Vec<Sheet>,
    /// Decimal places of positions and deflections in the length unit (0.1 mm).
    pub position_decimals: u32,
    /// Decimal places of angles in the angle unit (0.01°, 0.0001 rad).
    pub angle_decimals: u32,
}

/// Building a specification failed.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The modes could not be solved (mass matrix not positive definite).
    #[error("solving the modes: {0}")]
    Solve(#[from] crate::error::SolveError),
    /// The input's per-mount lists do not match the layout.
    #[error("{0}")]
    Input(String),
}

/// `x` rounded to `digits` significant figures (0 and non-finite values unchanged).
pub fn round_sig(x: f64, digits: u32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let text = format!("{:.*e}", digits.saturating_sub(1) as usize, x);
    text.parse().unwrap_or(x)
}

/// `x` rounded to `decimals` decimal places.
pub fn round_decimals(x: f64, decimals: u32) -> f64 {
    let text = format!("{:.*}", decimals as usize, x);
    let r: f64 = text.parse().unwrap_or(x);
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// Decimal places that resolve `step_si` in a unit of `to_si` (0.1 mm in mm: 1; in m: 4).
fn decimals_for(step_si: f64, to_si: f64) -> u32 {
    (-(step_si / to_si).log10()).ceil().max(0.0) as u32
}

/// A file stem for sheet `i` (0-based) of mount `name`: `01-front`; characters other than
/// letters, digits, `-` and `_` become `_`.
pub fn file_stem(i: usize, name: &str) -> String {
    let slug: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{:02}-{slug}", i + 1)
}

/// The deviations `(below, above)` (parameter units) of a distribution's window and how
/// it was formed, its numbers written by `show` (e.g. as a percentage or in N/mm).
fn distribution_window(d: &Distribution, show: &dyn Fn(f64) -> String) -> (f64, f64, String) {
    match *d {
        Distribution::Normal { sigma } => (
            -3.0 * sigma,
            3.0 * sigma,
            format!("normal, sigma {}, window ±3 sigma", show(sigma)),
        ),
        Distribution::NormalBand { three_sigma } => (
            -three_sigma,
            three_sigma,
            format!("normal, ±3 sigma band ±{}", show(three_sigma)),
        ),
        Distribution::Uniform { half_width } => (
            -half_width,
            half_width,
            format!("uniform ±{}", show(half_width)),
        ),
        Distribution::TruncatedNormal {
            sigma,
            lower,
            upper,
        } => (
            lower,
            upper,
            format!(
                "normal, sigma {}, truncated to {} .. +{}",
                show(sigma),
                show(lower),
                show(upper)
            ),
        ),
    }
}

/// The `[tolerance]` window `(min, max)` (N/m) of mount `mi`'s rate along `axis` at
/// design rate `k` (N/m), with its description; `None` if the section does not tolerance it.
fn section_window(
    t: &Tolerances,
    mi: usize,
    axis: usize,
    k: f64,
    units: &crate::units::Units,
) -> Option<(f64, f64, String)> {
    let mut lo = k;
    let mut hi = k;
    let mut how = Vec::new();
    let mut found = false;
    let percent = |x: f64| format!("{} %", num(round_sig(x * 100.0, 3)));
    let rate = |x: f64| {
        format!(
            "{} {}",
            num(round_sig(x / units.stiffness_to_si(), 4)),
            units.stiffness_symbol()
        )
    };
    for (p, target) in t.parameters.iter().zip(&t.targets) {
        let show: &dyn Fn(f64) -> String = match (p.scale, target) {
            (Scale::Absolute, Target::Rate(..)) => &rate,
            _ => &percent,
        };
        let (below, above, form) = distribution_window(&p.distribution, show);
        match *target {
            Target::Rate(m, a) if m == mi && a == axis => {
                found = true;
                let (dl, dh) = match p.scale {
                    Scale::Relative => (below * k, above * k),
                    Scale::Absolute => (below, above),
                };
                lo += dl;
                hi += dh;
                how.push(format!("[tolerance] {}: {form}", p.name));
            }
            Target::RateFactor(m) if m == mi => {
                found = true;
                // The factor's nominal is 1: relative and absolute deviations coincide.
                lo *= 1.0 + below;
                hi *= 1.0 + above;
                how.push(format!("[tolerance] {}: {form} (all three rates)", p.name));
            }
            _ => {}
        }
    }
    found.then(|| (lo.max(0.0), hi, how.join("; ")))
}

/// The window of mount `mi`'s rate along `axis` (SI) by the module's precedence.
fn window(input: &SpecInput, mi: usize, axis: usize, k: f64, to_unit: f64) -> Option<Window> {
    let (lo, hi, source) = match input.parts[mi].as_ref().and_then(|p| {
        p.tolerance
            .map(|t| (k * (1.0 - t[axis]), k * (1.0 + t[axis]), p.source.clone()))
    }) {
        Some(w) => w,
        None => section_window(input.tolerances?, mi, axis, k, &input.problem.units)?,
    };
    let pct = |x: f64| {
        if k > 0.0 {
            round_sig((x / k - 1.0) * 100.0, 3)
        } else {
            0.0
        }
    };
    Some(Window {
        min: round_sig(lo * to_unit, 4),
        max: round_sig(hi * to_unit, 4),
        minus_percent: pct(lo),
        plus_percent: pct(hi),
        source,
    })
}

/// The dynamic-rate frequencies: idle firing, the six modes, the fixed list.
fn frequencies(problem: &Problem, modes_hz: &[f64; 6]) -> Vec<Frequency> {
    let mut f = vec![Frequency {
        label: "idle firing".into(),
        hz: round_sig(problem.firing_frequency_hz(), 4),
    }];
    f.extend(modes_hz.iter().enumerate().map(|(j, &hz)| Frequency {
        label: format!("mode {}", j + 1),
        hz: round_sig(hz, 4),
    }));
    f.extend(FIXED_FREQUENCIES_HZ.iter().map(|&hz| Frequency {
        label: "fixed".into(),
        hz,
    }));
    f
}

fn conventions(problem: &Problem, units: &SpecUnits) -> Conventions {
    let v = problem.axes.vertical.into_inner();
    let c = problem.axes.crank.into_inner();
    Conventions {
        axes: format!(
            "Positions in the vehicle axes x, y, z of the problem file, {}; vertical (up) = ({:.4}, {:.4}, {:.4}), crank axis = ({:.4}, {:.4}, {:.4}); gravity acts along -vertical.",
            units.length, v.x, v.y, v.z, c.x, c.y, c.z
        ),
        orientation: "Each mount's local axes u, v, w are the columns of its rotation R, given as unit vectors in vehicle axes (w = u x v); its rates act along u, v, w. R is stated by the Euler angles a, b, c of the mount's sequence: euler_zxz R = Rz(a)·Rx(b)·Rz(c), euler_zyx R = Rz(a)·Ry(b)·Rx(c), euler_xyz R = Rx(a)·Ry(b)·Rz(c).".into(),
        preload: "Preload at curb: the static force the powertrain applies to the mount under gravity alone (engine at rest, no torque), in the mount's local axes u, v, w, in N, positive along the positive local axis (it is the negated reaction on the powertrain). Static deflection: the displacement of the mount's powertrain side relative to its base, same axes and sign.".into(),
        tolerance: "Static-rate windows, in order of precedence: the part's tolerances (catalogue tol_ku, tol_kv, tol_kw, or [[mount]] rate_tolerance), rate x (1 ± t); else the [tolerance] section (normal sigma: ±3 sigma; a three_sigma band or uniform: its half-width; truncated normal: its truncation; percent forms act on this rate, absolute ones are offsets; a stiffness_factor multiplies); else not specified.".into(),
        dynamic: "Dynamic rate |K*| = |K' + iK''| and loss angle atan2(K'', K') per local direction, from the mount's rate model, at the idle firing frequency, the six rigid-body modes of this layout and 10, 25, 50, 100 Hz. A constant-rate model has |K*| = static rate and loss angle 0.".into(),
        rounding: "Rates, forces, deflections and frequencies to 4 significant figures; positions to 0.1 mm; angles to 0.01 deg (0.0001 rad); axis components to 4 decimals; tolerances to 3 significant figures of the percentage.".into(),
    }
}

/// Build the specification of `input` (modes and gravity statics of its layout).
pub fn build(input: &SpecInput) -> Result<Spec, SpecError> {
    let p = input.problem;
    let n = input.layout.mounts.len();
    if input.parts.len() != n || input.orientations.len() != n {
        return Err(SpecError::Input(format!(
            "{} mounts, {} parts and {} orientations",
            n,
            input.parts.len(),
            input.orientations.len()
        )));
    }
    let u = &p.units;
    let units = SpecUnits {
        length: u.length_symbol(),
        stiffness: u.stiffness_symbol(),
        angle: u.angle_symbol(),
        force: "N",
        frequency: "Hz",
    };
    let cg = &p.powertrain.cg;
    let k = input.layout.stiffness_matrix(cg);
    let modal = ModalSolver::new(&p.mass_matrix())?.solve(&k);
    let freqs = frequencies(p, &modal.frequencies_hz.into());
    let gravity = solve_case(input.layout, cg, &k, "gravity", gravity_load(p));
    let (len, stiff, ang) = (u.length_to_si(), u.stiffness_to_si(), u.angle_to_si());
    let pos_dec = decimals_for(1e-4, len);
    let ang_dec = decimals_for(0.01_f64.to_radians(), ang).min(4);
    let mounts = input
        .layout
        .mounts
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let st = &gravity.mounts[i];
            let (seq, angles) = input.orientations[i];
            let directions = (0..3)
                .map(|a| {
                    let ks = m.rate.static_rate(a);
                    let col = m.axes.column(a);
                    Direction {
                        axis: ["u", "v", "w"][a],
                        vector: [0, 1, 2].map(|r| round_decimals(col[r], 4)),
                        static_rate: round_sig(ks / stiff, 4),
                        window: window(input, i, a, ks, 1.0 / stiff),
                        preload_n: round_sig(-st.reaction_local_n[a], 4),
                        deflection: round_sig(st.deflection_local_m[a] / len, 4),
                        dynamic: freqs
                            .iter()
                            .map(|f| {
                                let kd = m.rate.dynamic_stiffness(f.hz)[a];
                                DynamicRate {
                                    hz: f.hz,
                                    magnitude: round_sig(kd.norm() / stiff, 4),
                                    loss_angle: round_decimals(kd.im.atan2(kd.re) / ang, ang_dec),
                                }
                            })
                            .collect(),
                    }
                })
                .collect();
            Sheet {
                index: i + 1,
                name: m.name.clone(),
                part: input.parts[i]
                    .as_ref()
                    .map(|p| p.part.clone())
                    .filter(|s| !s.is_empty()),
                note: m.note.clone(),
                position: [0, 1, 2].map(|c| round_decimals(m.position[c] / len, pos_dec)),
                euler_sequence: seq.key(),
                euler_definition: euler_definition(seq),
                euler_angles: angles.map(|x| round_decimals(x / ang, ang_dec)),
                directions,
                preload_magnitude_n: round_sig(st.reaction_magnitude_n, 4),
                file_stem: file_stem(i, &m.name),
            }
        })
        .collect();
    Ok(Spec {
        problem: p.name.clone(),
        subject: input.subject.clone(),
        conventions: conventions(p, &units),
        units,
        powertrain_mass_kg: round_sig(p.powertrain.mass, 4),
        gravity_m_s2: p.criteria.gravity,
        frequencies: freqs,
        mounts,
        position_decimals: pos_dec,
        angle_decimals: ang_dec,
    })
}

fn euler_definition(seq: EulerSequence) -> &'static str {
    match seq {
        EulerSequence::EulerZxz => "R = Rz(a)·Rx(b)·Rz(c)",
        EulerSequence::EulerZyx => "R = Rz(a)·Ry(b)·Rx(c)",
        EulerSequence::EulerXyz => "R = Rx(a)·Ry(b)·Rz(c)",
    }
}

/// `x` with `decimals` fixed decimal places (positions, angles), never `-0.0`.
fn fixed(x: f64, decimals: u32) -> String {
    format!("{:.*}", decimals as usize, round_decimals(x, decimals))
}

/// A number as the sheets print it: the shortest text of the (already rounded) value.
fn num(x: f64) -> String {
    let s = format!("{x}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The leading columns of both CSVs: mount, part, a third column (`third`), position and
/// orientation (units in the names).
fn lead_header(u: &SpecUnits, third: &str) -> Vec<String> {
    let mut h: Vec<String> = vec!["mount".into(), "part".into(), third.into()];
    h.extend(["x", "y", "z"].map(|c| format!("{c}_{}", u.length)));
    h.push("euler_sequence".into());
    h.extend(["a", "b", "c"].map(|c| format!("euler_{c}_{}", u.angle)));
    h
}

/// The cells of [`lead_header`] for sheet `s`.
fn lead_cells(spec: &Spec, s: &Sheet, third: String) -> Vec<String> {
    let mut r = vec![s.name.clone(), s.part.clone().unwrap_or_default(), third];
    r.extend(s.position.iter().map(|&x| fixed(x, spec.position_decimals)));
    r.push(s.euler_sequence.trim_start_matches("euler_").to_string());
    r.extend(
        s.euler_angles
            .iter()
            .map(|&x| fixed(x, spec.angle_decimals)),
    );
    r
}

/// The CSV of one sheet: one row per local direction (position and orientation repeated
/// on each row so the file stands alone), units in the column names.
fn sheet_csv(spec: &Spec, s: &Sheet) -> Result<Vec<u8>, csv::Error> {
    let u = &spec.units;
    let mut header = lead_header(u, "direction");
    header.extend(["axis_x", "axis_y", "axis_z"].map(String::from));
    header.push(format!("static_rate_{}", u.stiffness));
    header.push(format!("rate_min_{}", u.stiffness));
    header.push(format!("rate_max_{}", u.stiffness));
    header.push("tolerance_source".into());
    header.push("preload_on_mount_N".into());
    header.push(format!("static_deflection_{}", u.length));
    for f in &spec.frequencies {
        let label = f.label.replace(' ', "_");
        let hz = num(f.hz);
        header.push(format!("dynamic_rate_{label}_{hz}Hz_{}", u.stiffness));
        header.push(format!("loss_angle_{label}_{hz}Hz_{}", u.angle));
    }
    let rows = s.directions.iter().map(|d| {
        let mut r = lead_cells(spec, s, d.axis.to_string());
        r.extend(d.vector.iter().map(|&x| num(x)));
        r.push(num(d.static_rate));
        match &d.window {
            Some(w) => r.extend([num(w.min), num(w.max), w.source.clone()]),
            None => r.extend([String::new(), String::new(), "not specified".into()]),
        }
        r.push(num(d.preload_n));
        r.push(num(d.deflection));
        for dr in &d.dynamic {
            r.push(num(dr.magnitude));
            r.push(fixed(dr.loss_angle, spec.angle_decimals));
        }
        r
    });
    crate::io::csv_bytes(header, rows)
}

/// The index CSV: one row per mount (position, orientation, rates, preload).
fn index_csv(spec: &Spec) -> Result<Vec<u8>, csv::Error> {
    let u = &spec.units;
    let mut header = lead_header(u, "sheet");
    header.extend(["ku", "kv", "kw"].map(|c| format!("{c}_{}", u.stiffness)));
    header.extend(["u", "v", "w"].map(|c| format!("preload_{c}_N")));
    let rows = spec.mounts.iter().map(|s| {
        let mut r = lead_cells(spec, s, format!("{}.html", s.file_stem));
        r.extend(s.directions.iter().map(|d| num(d.static_rate)));
        r.extend(s.directions.iter().map(|d| num(d.preload_n)));
        r
    });
    crate::io::csv_bytes(header, rows)
}

/// One sheet's JSON: the specification's header with this mount only.
#[derive(Serialize)]
struct SheetJson<'a> {
    problem: &'a str,
    subject: &'a str,
    units: &'a SpecUnits,
    conventions: &'a Conventions,
    frequencies: &'a [Frequency],
    mount: &'a Sheet,
}

/// The files of a specification, named relative to its directory: `index.html`,
/// `index.csv`, `spec.json` (everything), and per mount `NN-name.html`, `.csv`, `.json`.
pub fn outputs(spec: &Spec) -> Result<Vec<Output>, OutputError> {
    let mut out = vec![
        Output::new("index.html", html::index(spec)),
        Output::new("index.csv", index_csv(spec)?),
        Output::json("spec.json", spec)?,
    ];
    for s in &spec.mounts {
        out.push(Output::new(
            format!("{}.html", s.file_stem),
            html::sheet(spec, s),
        ));
        out.push(Output::new(
            format!("{}.csv", s.file_stem),
            sheet_csv(spec, s)?,
        ));
        out.push(Output::json(
            format!("{}.json", s.file_stem),
            &SheetJson {
                problem: &spec.problem,
                subject: &spec.subject,
                units: &spec.units,
                conventions: &spec.conventions,
                frequencies: &spec.frequencies,
                mount: s,
            },
        )?);
    }
    Ok(out)
}

/// [`outputs`] with every name under `dir/` (e.g. `spec/` in an optimize directory).
pub fn outputs_in(dir: &str, spec: &Spec) -> Result<Vec<Output>, OutputError> {
    Ok(outputs(spec)?
        .into_iter()
        .map(|o| Output::new(format!("{dir}/{}", o.name), o.contents))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_keeps_the_stated_digits() {
        assert_eq!(round_sig(123.456789, 4), 123.5);
        assert_eq!(round_sig(0.000123456, 3), 0.000123);
        assert_eq!(round_sig(-98765.4, 4), -98770.0);
        assert_eq!(round_sig(0.0, 4), 0.0);
        assert_eq!(round_decimals(-1419.96, 1), -1420.0);
        assert_eq!(round_decimals(-0.00001, 1), 0.0);
        // 0.1 mm in mm is one decimal, in m four.
        assert_eq!(decimals_for(1e-4, 1e-3), 1);
        assert_eq!(decimals_for(1e-4, 1.0), 4);
        assert_eq!(decimals_for(0.01_f64.to_radians(), 1.0_f64.to_radians()), 2);
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(700.0), "700");
        assert_eq!(fixed(155.0, 1), "155.0");
        assert_eq!(fixed(-0.04, 1), "0.0");
        assert_eq!(fixed(-20.0, 2), "-20.00");
    }

    #[test]
    fn file_stems_are_safe_and_numbered() {
        assert_eq!(file_stem(0, "front"), "01-front");
        assert_eq!(file_stem(11, "left rear/2, \"x\""), "12-left_rear_2___x_");
    }

    #[test]
    fn distribution_windows() {
        let show = |x: f64| format!("{x}");
        let (a, b, how) = distribution_window(&Distribution::Normal { sigma: 0.05 }, &show);
        assert!((a + 0.15).abs() < 1e-15 && (b - 0.15).abs() < 1e-15);
        assert_eq!(how, "normal, sigma 0.05, window ±3 sigma");
        let (a, b, _) = distribution_window(&Distribution::Uniform { half_width: 2.0 }, &show);
        assert_eq!((a, b), (-2.0, 2.0));
        let (a, b, _) = distribution_window(&Distribution::NormalBand { three_sigma: 0.3 }, &show);
        assert_eq!((a, b), (-0.3, 0.3));
        let (a, b, _) = distribution_window(
            &Distribution::TruncatedNormal {
                sigma: 1.0,
                lower: -2.0,
                upper: 2.0,
            },
            &show,
        );
        assert_eq!((a, b), (-2.0, 2.0));
    }
}
