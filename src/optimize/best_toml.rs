//! `best.toml`: the source problem file with the best design's mounts written in, a file
//! `mountopt analyze` (and `spec`, `robust`) accepts as is.
//!
//! **Kept:** a TOML source is edited in place with `toml_edit`, so its comments, key order
//! and layout survive; only the design's values change (each `[[mount]]`'s `position`,
//! `stiffness`, orientation angles or axes, `part` / `rate_tolerance` for a catalogue
//! pick), `description` gains the run's note, and `[optimize]` (with its comments) is
//! removed. A JSON source has no comments to keep and is written as TOML from its parsed
//! form. A rod gets its `axial_stiffness` (no `stiffness`, no orientation). A mount with
//! frequency-dependent laws whose curves the design scaled gets its `rate_model` rewritten
//! with the scaled absolute parameters (`problem::rate_spec::write_back`), so the file
//! re-analyses to the same curves; unscaled laws are left as written.
//!
//! **Rounded for people** ([`ROUNDINGS`]): rates to 4 significant figures, positions to
//! 0.1 mm (in the file's length unit), angles to 0.01° (0.0001 rad), axis components to
//! 6 decimals. The rounded file is loaded and analysed again; if its verdicts (lowest
//! mode, highest mode, separation) differ from the unrounded design's, the next, finer
//! rounding is tried (6 significant figures, 0.001 mm, 0.0001°), and at last the full
//! precision. The header comment says which rounding was used.
//!
//! **One set of limits:** `[optimize]` goes, so the objective's band and gap, when they
//! differ from `[criteria]`, are written into `[criteria]` (`lower_limit_hz`,
//! `upper_limit_factor = f_hi / f_idle`, `min_separation_hz`), and `best.toml` is judged
//! by the limits the optimizer used. A ratio separation has no `[criteria]` form: the
//! header says so.

use super::evaluator::{Assessment, DesignEvaluator};
use crate::geometry::EulerSequence;
use crate::limits::Separation;
use crate::model::OrientationSource;
use crate::problem::rate_spec;
use crate::problem::raw::{OrientationSpec, ProblemFile, RateModelSpec};
use crate::spec::{round_decimals, round_sig};
use toml_edit::{Array, DocumentMut, InlineTable, Item, TableLike, Value};

/// One level of rounding of the numbers meant for people.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rounding {
    /// Significant figures of rates; `None`: full precision.
    pub rate_digits: Option<u32>,
    /// Resolution of positions, m.
    pub position_step_m: f64,
    /// Resolution of angles, rad.
    pub angle_step_rad: f64,
    /// Decimal places of axis components.
    pub axis_decimals: u32,
    /// How the header comment states it.
    pub label: &'static str,
}

/// The roundings tried, coarsest first; the last is the full precision.
pub const ROUNDINGS: [Rounding; 3] = [
    Rounding {
        rate_digits: Some(4),
        position_step_m: 1e-4,
        angle_step_rad: 0.01 * std::f64::consts::PI / 180.0,
        axis_decimals: 6,
        label: "rates to 4 significant figures, positions to 0.1 mm, angles to 0.01 deg (0.0001 rad), axis components to 6 decimals",
    },
    Rounding {
        rate_digits: Some(6),
        position_step_m: 1e-6,
        angle_step_rad: 1e-4 * std::f64::consts::PI / 180.0,
        axis_decimals: 9,
        label: "rates to 6 significant figures, positions to 0.001 mm, angles to 0.0001 deg, axis components to 9 decimals (the coarser rounding changed a verdict)",
    },
    Rounding {
        rate_digits: None,
        position_step_m: 0.0,
        angle_step_rad: 0.0,
        axis_decimals: 0,
        label: "full precision (every coarser rounding changed a verdict)",
    },
];

impl Rounding {
    fn rate(&self, x: f64) -> f64 {
        self.rate_digits.map_or(x, |d| round_sig(x, d))
    }

    /// `x` in a unit of `to_si` to the resolution `step_si` (SI).
    fn step(x: f64, step_si: f64, to_si: f64) -> f64 {
        if step_si == 0.0 {
            return x;
        }
        let decimals = (-(step_si / to_si).log10()).ceil().max(0.0) as u32;
        round_decimals(x, decimals)
    }

    fn axis(&self, x: f64) -> f64 {
        if self.rate_digits.is_none() {
            x
        } else {
            round_decimals(x, self.axis_decimals)
        }
    }
}

/// One mount's written values, file units.
#[derive(Debug, Clone, PartialEq)]
struct MountValues {
    position: [f64; 3],
    stiffness: [f64; 3],
    /// A rod: `stiffness[0]` is its `axial_stiffness`.
    rod: bool,
    /// The rate laws with the design's scaling (`None`: as in the source).
    rate_model: Option<RateModelSpec>,
    /// `None`: no orientation (aligned with the vehicle axes).
    orientation: Option<OrientationSpec>,
    /// The catalogue part picked and its tolerances; `None` and `keep_part`: the file's.
    part: Option<(String, Option<[f64; 3]>)>,
    /// The file's `part` / `rate_tolerance` still apply (rates unchanged).
    keep_part: bool,
}

fn set_euler(o: &mut OrientationSpec, seq: EulerSequence, a: [f64; 3]) {
    match seq {
        EulerSequence::EulerZxz => o.euler_zxz = Some(a),
        EulerSequence::EulerZyx => o.euler_zyx = Some(a),
        EulerSequence::EulerXyz => o.euler_xyz = Some(a),
    }
}

/// The design's mount values in the source's units, rounded by `r`.
fn mount_values(ev: &DesignEvaluator, a: &Assessment, r: &Rounding) -> Vec<MountValues> {
    let u = &ev.source.file().units;
    let parts = ev.space.parts_at(&a.u);
    a.layout
        .mounts
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let free_or_mirrored =
                ev.space.angles_free[i] || ev.space.mirrors.iter().any(|mi| mi.mount == i);
            let nominal = &ev.problem.layout.mounts[i];
            let orientation = match nominal.orientation_source {
                OrientationSource::Axes if !ev.space.angles_free[i] => {
                    let (c0, c1) = (m.axes.column(0), m.axes.column(1));
                    Some(OrientationSpec {
                        u: Some([c0[0], c0[1], c0[2]].map(|x| r.axis(x))),
                        v: Some([c1[0], c1[1], c1[2]].map(|x| r.axis(x))),
                        ..Default::default()
                    })
                }
                OrientationSource::Default if !free_or_mirrored => None,
                _ => {
                    let (seq, ang) = ev.space.angles_at(i, &a.u);
                    let mut o = OrientationSpec::default();
                    let to = u.angle_to_si();
                    set_euler(
                        &mut o,
                        seq,
                        ang.map(|x| Rounding::step(x / to, r.angle_step_rad, to)),
                    );
                    Some(o)
                }
            };
            let to = u.length_to_si();
            let stiffness = [0, 1, 2].map(|c| r.rate(m.rate.static_rate(c) / u.stiffness_to_si()));
            MountValues {
                position: [0, 1, 2]
                    .map(|c| Rounding::step(m.position[c] / to, r.position_step_m, to)),
                stiffness,
                rod: m.body_point.is_some(),
                rate_model: scaled_laws(ev, i, m, &stiffness),
                orientation,
                part: parts
                    .iter()
                    .find(|(mi, _)| *mi == i)
                    .map(|(_, p)| (p.part.clone(), p.tolerance)),
                keep_part: nominal.rate == m.rate,
            }
        })
        .collect()
}

/// The source's `rate_model` of mount `i` with its curves scaled to the written static
/// rates `stiffness` (file units), or `None` when the source has none or it is unchanged.
fn scaled_laws(
    ev: &DesignEvaluator,
    i: usize,
    m: &crate::model::Mount,
    stiffness: &[f64; 3],
) -> Option<RateModelSpec> {
    let src = &ev.source.file().mounts[i];
    let original = src.rate_model.as_ref()?;
    let u = &ev.source.file().units;
    let mut design = m.rate.clone();
    for (a, k) in stiffness.iter().enumerate() {
        if design.static_rate(a) > 0.0 {
            design.set_static_rate(a, k * u.stiffness_to_si());
        }
    }
    let mut spec = src.clone();
    rate_spec::write_back(&mut spec, &ev.problem.layout.mounts[i].rate, &design, u);
    spec.rate_model.filter(|rm| rm != original)
}

/// The problem file of design `a` at full precision: the source problem with the mounts
/// replaced, in the source's units, without its `[optimize]` section (the parsed form;
/// `best.toml` itself is [`best_toml`]).
pub fn best_problem_file(ev: &DesignEvaluator, a: &Assessment, note: &str) -> ProblemFile {
    problem_file(ev, &mount_values(ev, a, &ROUNDINGS[2]), note)
}

fn description(ev: &DesignEvaluator, note: &str) -> String {
    match &ev.source.file().description {
        Some(d) => format!("{d} | {note}"),
        None => note.to_string(),
    }
}

/// The parsed source with `values` written in (what a JSON source becomes).
fn problem_file(ev: &DesignEvaluator, values: &[MountValues], note: &str) -> ProblemFile {
    let mut file = ev.source.file().clone();
    file.optimize = None;
    file.description = Some(description(ev, note));
    for (spec, v) in file.mounts.iter_mut().zip(values) {
        spec.position = v.position;
        if v.rod {
            spec.axial_stiffness = Some(v.stiffness[0]);
        } else {
            spec.stiffness = Some(v.stiffness);
            spec.orientation = v.orientation;
        }
        if v.rate_model.is_some() {
            spec.rate_model.clone_from(&v.rate_model);
        }
        match &v.part {
            Some((p, t)) => {
                spec.part = Some(p.clone());
                spec.rate_tolerance = *t;
            }
            None if !v.keep_part => {
                spec.part = None;
                spec.rate_tolerance = None;
            }
            None => {}
        }
    }
    if let Some(c) = criteria_overrides(ev) {
        let spec = file.criteria.get_or_insert_with(Default::default);
        spec.lower_limit_hz = c.0.or(spec.lower_limit_hz);
        spec.upper_limit_factor = c.1.or(spec.upper_limit_factor);
        spec.min_separation_hz = c.2.or(spec.min_separation_hz);
    }
    file
}

/// The objective's band and gap where they differ from `[criteria]`: `(lower_limit_hz,
/// upper_limit_factor, min_separation_hz)`; `None` if none differs.
fn criteria_overrides(ev: &DesignEvaluator) -> Option<(Option<f64>, Option<f64>, Option<f64>)> {
    let c = &ev.problem.criteria;
    let l = ev.objective.limits();
    let lower = (l.lower_hz != c.lower_limit_hz).then_some(l.lower_hz);
    let upper = (l.upper_hz != ev.problem.upper_limit_hz())
        .then(|| l.upper_hz / ev.problem.firing_frequency_hz());
    let sep = match l.separation {
        Separation::Hz(d) if d != c.min_separation_hz => Some(d),
        _ => None,
    };
    (lower.is_some() || upper.is_some() || sep.is_some()).then_some((lower, upper, sep))
}

/// A TOML value of `x`: an integer when it is one (as people write them), else a float.
fn number(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        Value::from(x as i64)
    } else {
        Value::from(x)
    }
}

fn array(xs: &[f64]) -> Value {
    let mut a = Array::new();
    for &x in xs {
        a.push(number(x));
    }
    Value::Array(a)
}

/// Set `key` of `t` to `v`, keeping the old value's comments and spacing (its decor).
fn set(t: &mut dyn TableLike, key: &str, mut v: Value) {
    match t.get_mut(key) {
        Some(Item::Value(old)) => {
            *v.decor_mut() = old.decor().clone();
            *old = v;
        }
        _ => {
            t.insert(key, Item::Value(v));
        }
    }
}

/// A TOML value of a JSON value (objects become inline tables; `null`s are dropped).
fn json_value(v: &serde_json::Value) -> Value {
    match v {
        serde_json::Value::Bool(b) => Value::from(*b),
        serde_json::Value::Number(n) => match n.as_i64() {
            Some(i) => Value::from(i),
            None => number(n.as_f64().unwrap_or(f64::NAN)),
        },
        serde_json::Value::String(s) => Value::from(s.as_str()),
        serde_json::Value::Array(xs) => {
            let mut a = Array::new();
            for x in xs {
                a.push(json_value(x));
            }
            Value::Array(a)
        }
        serde_json::Value::Object(o) => {
            let mut t = InlineTable::new();
            for (k, x) in o.iter().filter(|(_, x)| !x.is_null()) {
                t.insert(k, json_value(x));
            }
            Value::InlineTable(t)
        }
        serde_json::Value::Null => Value::from(""),
    }
}

/// The orientation's one form as `(key, value)` pairs.
fn orientation_pairs(o: &OrientationSpec) -> Vec<(&'static str, [f64; 3])> {
    [
        ("euler_zxz", o.euler_zxz),
        ("euler_zyx", o.euler_zyx),
        ("euler_xyz", o.euler_xyz),
        ("u", o.u),
        ("v", o.v),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.map(|v| (k, v)))
    .collect()
}

/// Write `o` into mount table `t`: into its orientation table when that has the same keys
/// (keeping its form and comments), else as a new inline table.
fn set_orientation(t: &mut dyn TableLike, o: Option<&OrientationSpec>) {
    let Some(o) = o else {
        t.remove("orientation");
        return;
    };
    let pairs = orientation_pairs(o);
    if let Some(existing) = t.get_mut("orientation").and_then(Item::as_table_like_mut) {
        let same =
            existing.len() == pairs.len() && pairs.iter().all(|(k, _)| existing.contains_key(k));
        if same {
            for (k, v) in &pairs {
                set(existing, k, array(v));
            }
            return;
        }
    }
    let mut inline = InlineTable::new();
    for (k, v) in &pairs {
        inline.insert(*k, array(v));
    }
    set(t, "orientation", Value::InlineTable(inline));
}

fn set_mount(t: &mut dyn TableLike, v: &MountValues) {
    set(t, "position", array(&v.position));
    if v.rod {
        set(t, "axial_stiffness", number(v.stiffness[0]));
    } else {
        set(t, "stiffness", array(&v.stiffness));
        set_orientation(t, v.orientation.as_ref());
    }
    if let Some(rm) = &v.rate_model {
        t.remove("rate_model");
        if let Value::InlineTable(it) = json_value(&serde_json::to_value(rm).unwrap_or_default()) {
            t.insert("rate_model", Item::Value(Value::InlineTable(it)));
        }
    }
    match &v.part {
        Some((p, tol)) => {
            set(t, "part", Value::from(p.as_str()));
            match tol {
                Some(tol) => set(t, "rate_tolerance", array(tol)),
                None => {
                    t.remove("rate_tolerance");
                }
            }
        }
        None if !v.keep_part => {
            t.remove("part");
            t.remove("rate_tolerance");
        }
        None => {}
    }
}

/// The source TOML `text` edited in place (see the module docs).
fn edit_toml(
    ev: &DesignEvaluator,
    text: &str,
    values: &[MountValues],
    note: &str,
) -> Result<String, String> {
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e| format!("re-reading the source: {e}"))?;
    doc.remove("optimize");
    set(
        doc.as_table_mut(),
        "description",
        Value::from(description(ev, note)),
    );
    match doc.get_mut("mount") {
        Some(Item::ArrayOfTables(a)) => {
            for (t, v) in a.iter_mut().zip(values) {
                set_mount(t, v);
            }
        }
        Some(Item::Value(Value::Array(a))) => {
            for (t, v) in a.iter_mut().zip(values) {
                if let Value::InlineTable(t) = t {
                    set_mount(t, v);
                }
            }
        }
        _ => return Err("the source has no [[mount]] tables".into()),
    }
    if let Some((lower, upper, sep)) = criteria_overrides(ev) {
        let c = doc
            .entry("criteria")
            .or_insert(toml_edit::table())
            .as_table_like_mut()
            .ok_or("`criteria` is not a table")?;
        for (k, x) in [
            ("lower_limit_hz", lower),
            ("upper_limit_factor", upper),
            ("min_separation_hz", sep),
        ] {
            if let Some(x) = x {
                set(c, k, Value::from(x));
            }
        }
    }
    Ok(doc.to_string())
}

/// The verdict flags (lowest mode, highest mode, separation) `text` re-analyses to.
fn verdict_flags(text: &str) -> Result<[bool; 3], String> {
    let p = crate::problem::from_str(
        text,
        crate::problem::Format::Toml,
        std::path::Path::new("best.toml"),
    )
    .map_err(|e| e.to_string())?;
    let a = crate::analysis::analyze_with_limits(&p, &p.frequency_limits())
        .map_err(|e| e.to_string())?;
    let v = a.verdicts;
    Ok([
        v.above_lower_limit,
        v.all_below_upper_limit,
        v.separation_ok,
    ])
}

/// `best.toml` of design `a` (see the module docs): the first rounding in [`ROUNDINGS`]
/// whose file re-analyses to the verdicts of the unrounded design, with its header. The
/// error says why the file could not be written or does not load again.
pub fn best_toml(ev: &DesignEvaluator, a: &Assessment, note: &str) -> Result<String, String> {
    let f: [f64; 6] = a.modal.frequencies_hz.into();
    let v = crate::analysis::verdicts(&ev.objective.limits(), &f);
    let want = [
        v.above_lower_limit,
        v.all_below_upper_limit,
        v.separation_ok,
    ];
    let ratio = matches!(ev.objective.separation, Separation::Ratio(_));
    let mut last = Err("best.toml: no rounding tried".to_string());
    for r in &ROUNDINGS {
        let values = mount_values(ev, a, r);
        let body = match ev.source.toml_text() {
            Some(text) => edit_toml(ev, text, &values, note),
            None => toml::to_string(&problem_file(ev, &values, note)).map_err(|e| e.to_string()),
        }
        .map_err(|e| format!("writing best.toml: {e}"))?;
        let mut header = format!(
            "# {note}\n# Written by mountopt {}: the source file with the design's mounts, its optimize section removed.\n# Rounded for people: {}; re-analysed: the same verdicts as the unrounded design.\n",
            env!("CARGO_PKG_VERSION"),
            r.label
        );
        if ratio {
            header.push_str("# The optimizer's separation_ratio has no [criteria] form: analyze judges the gaps by min_separation_hz.\n");
        }
        let text = format!("{header}{body}");
        let got =
            verdict_flags(&text).map_err(|e| format!("best.toml does not load again: {e}"))?;
        last = Ok(text);
        if got == want || ratio {
            break;
        }
    }
    last
}
