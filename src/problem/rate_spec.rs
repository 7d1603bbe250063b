//! Validation of `[mount.rate_model]` into [`RateModel`] (SI), once, at load.
//!
//! Rules (README "Mount rate models"):
//! - `stiffness` (a rod: `axial_stiffness`) always gives the **static** rates. The laws
//!   whose static rate is a parameter (hysteretic, Kelvin–Voigt, fractional, Maxwell) take
//!   it from there; a measured table (`K′` at its lowest frequency, times `scale`) and the
//!   hydraulic model (`k_r + A_p²/(C₁ + C₂)`) define their own, which must agree with the
//!   given static rate within 1 % (the curve is then scaled to it exactly).
//! - A frequency-dependent law needs a static rate > 0.
//! - Every key must belong to the direction's `model`; every number is finite; rates,
//!   dampings and loss factors are ≥ 0; `0 < α < 1`; compliances, inertances, areas and
//!   relaxation times are > 0; hydraulic inertances and resistances at most 10¹⁵,
//!   compliances 10⁻²⁰ to 10⁻³ m⁵/N, the piston area at most 1 m², and `K*(f)` finite
//!   from 0.01 Hz to 10 kHz; a table has at least two rows per amplitude, frequencies > 0
//!   and strictly increasing, storage rates > 0.
//!
//! Units: rates `units.stiffness`, dampings `units.stiffness`·s, `k1`
//! `units.stiffness`·s^α; the hydraulic fluid parameters SI (their unit in the key);
//! amplitudes mm; table columns `frequency_hz`, `storage_rate` (`units.stiffness`),
//! `loss_factor` or `loss_angle_deg`, optional `amplitude_mm`.

use super::bounds::{within, MAX_RATE_N_PER_M};
use super::input;
use super::raw_rate::{AxisRateSpec, RateModelSpec};
use crate::error::FieldError;
use crate::mount_rate::{AxisRate, Hydraulic, RateModel, RateTable, MAX_PRONY_TERMS};
use crate::units::Units;
use nalgebra::Vector3;
use std::path::Path;

/// How far a table's or hydraulic model's own static rate may be from the given one.
pub const STATIC_RATE_AGREEMENT: f64 = 0.01;
/// Largest accepted loss factor (a loss angle of about 84°).
pub const MAX_LOSS_FACTOR: f64 = 10.0;

/// The context of one mount's validation.
pub struct RateContext<'a> {
    /// Key path of the mount, e.g. `mount[2]`.
    pub path: &'a str,
    /// The file's units.
    pub units: &'a Units,
    /// The problem file's directory (tables are relative to it).
    pub base_dir: &'a Path,
    /// A rod (only `u`, its axis, has a rate).
    pub rod: bool,
}

/// The mount's rate model from its static rates (SI) and its `rate_model` table.
pub fn rate_model(
    cx: &RateContext,
    spec: Option<&RateModelSpec>,
    static_rates: Vector3<f64>,
    warnings: &mut Vec<String>,
) -> Result<RateModel, FieldError> {
    let Some(spec) = spec else {
        return Ok(RateModel::constant(static_rates));
    };
    let keys = ["u", "v", "w"];
    let given = [&spec.u, &spec.v, &spec.w];
    if cx.rod {
        for a in 1..3 {
            if given[a].is_some() {
                return Err(FieldError::new(
                    format!("{}.rate_model.{}", cx.path, keys[a]),
                    "a rod has one rate, along its axis: give its law as rate_model.u (or all)",
                ));
            }
        }
    }
    let mut laws = [0, 1, 2].map(|a| AxisRate::Constant(static_rates[a]));
    let n = if cx.rod { 1 } else { 3 };
    for a in 0..n {
        let (key, law) = match (given[a], &spec.all) {
            (Some(l), _) => (keys[a], l),
            (None, Some(l)) => ("all", l),
            (None, None) => continue,
        };
        let field = format!("{}.rate_model.{key}", cx.path);
        laws[a] = axis_law(cx, &field, law, static_rates[a], warnings)?;
    }
    Ok(RateModel::from_laws(laws))
}

/// The keys each model takes (besides `model`).
fn allowed_keys(model: &str) -> Option<&'static [&'static str]> {
    Some(match model {
        "static" => &[],
        "hysteretic" => &["loss_factor", "dynamic_ratio", "dynamic_rate"],
        "kelvin_voigt" => &["damping"],
        "fractional" => &["alpha", "k1", "k1_ratio"],
        "maxwell" => &["terms"],
        "table" => &["file", "scale", "amplitude_mm"],
        "hydraulic" => &[
            "rubber_rate",
            "rubber_damping",
            "piston_area_m2",
            "compliance_upper_m5_per_n",
            "compliance_lower_m5_per_n",
            "track_inertance_kg_per_m4",
            "track_resistance_n_s_per_m5",
            "decoupler",
            "amplitude_mm",
        ],
        _ => return None,
    })
}

/// The keys set in a law's table.
fn given_keys(s: &AxisRateSpec) -> Vec<&'static str> {
    let flags = [
        ("loss_factor", s.loss_factor.is_some()),
        ("dynamic_ratio", s.dynamic_ratio.is_some()),
        ("dynamic_rate", s.dynamic_rate.is_some()),
        ("damping", s.damping.is_some()),
        ("alpha", s.alpha.is_some()),
        ("k1", s.k1.is_some()),
        ("k1_ratio", s.k1_ratio.is_some()),
        ("terms", s.terms.is_some()),
        ("file", s.file.is_some()),
        ("scale", s.scale.is_some()),
        ("amplitude_mm", s.amplitude_mm.is_some()),
        ("rubber_rate", s.rubber_rate.is_some()),
        ("rubber_damping", s.rubber_damping.is_some()),
        ("piston_area_m2", s.piston_area_m2.is_some()),
        (
            "compliance_upper_m5_per_n",
            s.compliance_upper_m5_per_n.is_some(),
        ),
        (
            "compliance_lower_m5_per_n",
            s.compliance_lower_m5_per_n.is_some(),
        ),
        (
            "track_inertance_kg_per_m4",
            s.track_inertance_kg_per_m4.is_some(),
        ),
        (
            "track_resistance_n_s_per_m5",
            s.track_resistance_n_s_per_m5.is_some(),
        ),
        ("decoupler", s.decoupler.is_some()),
    ];
    flags
        .iter()
        .filter(|(_, on)| *on)
        .map(|(k, _)| *k)
        .collect()
}

/// A required number of a law, finite and at least `min` (`> min` when `strict`).
fn number(
    field: &str,
    key: &str,
    v: Option<f64>,
    min: f64,
    strict: bool,
) -> Result<f64, FieldError> {
    let f = format!("{field}.{key}");
    let x = v.ok_or_else(|| FieldError::new(&f, "missing: this model needs it"))?;
    let ok = x.is_finite() && if strict { x > min } else { x >= min };
    if !ok {
        let rel = if strict { ">" } else { ">=" };
        return Err(FieldError::new(
            f,
            format!("expected a finite number {rel} {min}, found {x}"),
        ));
    }
    Ok(x)
}

/// Exactly one of two keys.
fn one_of(field: &str, a: (&str, Option<f64>), b: (&str, Option<f64>)) -> Result<(), FieldError> {
    if a.1.is_some() == b.1.is_some() {
        return Err(FieldError::new(
            field,
            format!("expected exactly one of {} and {}", a.0, b.0),
        ));
    }
    Ok(())
}

fn axis_law(
    cx: &RateContext,
    field: &str,
    s: &AxisRateSpec,
    k: f64,
    warnings: &mut Vec<String>,
) -> Result<AxisRate, FieldError> {
    let Some(allowed) = allowed_keys(&s.model) else {
        return Err(FieldError::new(
            format!("{field}.model"),
            format!(
                "unknown model {:?}; expected one of static, hysteretic, kelvin_voigt, fractional, maxwell, table, hydraulic",
                s.model
            ),
        ));
    };
    if let Some(bad) = given_keys(s).into_iter().find(|k| !allowed.contains(k)) {
        return Err(FieldError::new(
            format!("{field}.{bad}"),
            format!(
                "not a key of model {:?} (its keys: {})",
                s.model,
                if allowed.is_empty() {
                    "none".to_string()
                } else {
                    allowed.join(", ")
                }
            ),
        ));
    }
    if s.model != "static" && k <= 0.0 {
        return Err(FieldError::new(
            field,
            format!(
                "model {:?} needs a static rate > 0 in this direction (stiffness is 0)",
                s.model
            ),
        ));
    }
    let ks = cx.units.stiffness_to_si();
    let law = match s.model.as_str() {
        "static" => AxisRate::Constant(k),
        "hysteretic" => {
            let eta = number(field, "loss_factor", s.loss_factor, 0.0, false)?;
            loss_bound(field, "loss_factor", eta)?;
            one_of(
                field,
                ("dynamic_ratio", s.dynamic_ratio),
                ("dynamic_rate", s.dynamic_rate),
            )?;
            let k_dyn = match s.dynamic_ratio {
                Some(_) => k * number(field, "dynamic_ratio", s.dynamic_ratio, 0.0, true)?,
                None => ks * number(field, "dynamic_rate", s.dynamic_rate, 0.0, true)?,
            };
            rate_bound(&format!("{field}.dynamic_rate"), k_dyn)?;
            let ratio = k_dyn / k;
            if !(0.9..=3.0).contains(&ratio) {
                warnings.push(format!(
                    "{field}: dynamic-to-static rate ratio {ratio:.2} is outside the usual 1.0–2.0 of rubber mounts"
                ));
            }
            AxisRate::hysteretic(k, k_dyn, eta)
        }
        "kelvin_voigt" => {
            AxisRate::kelvin_voigt(k, ks * number(field, "damping", s.damping, 0.0, false)?)
        }
        "fractional" => {
            let alpha = number(field, "alpha", s.alpha, 0.0, true)?;
            if alpha >= 1.0 {
                return Err(FieldError::new(
                    format!("{field}.alpha"),
                    format!("expected 0 < alpha < 1, found {alpha}"),
                ));
            }
            one_of(field, ("k1", s.k1), ("k1_ratio", s.k1_ratio))?;
            let k1 = match s.k1 {
                Some(_) => ks * number(field, "k1", s.k1, 0.0, false)?,
                None => k * number(field, "k1_ratio", s.k1_ratio, 0.0, false)?,
            };
            rate_bound(&format!("{field}.k1"), k1)?;
            AxisRate::fractional(k, k1, alpha)
        }
        "maxwell" => maxwell(field, s, k, ks)?,
        "table" => table_law(cx, field, s, k)?,
        "hydraulic" => hydraulic_law(field, s, k, cx.units)?,
        _ => unreachable!("allowed_keys names every model"),
    };
    Ok(law)
}

fn rate_bound(field: &str, k: f64) -> Result<(), FieldError> {
    within(field, &[k], MAX_RATE_N_PER_M, "a rate", "N/m")
}

fn loss_bound(field: &str, key: &str, eta: f64) -> Result<(), FieldError> {
    if eta > MAX_LOSS_FACTOR {
        return Err(FieldError::new(
            format!("{field}.{key}"),
            format!("a loss factor of {eta} is beyond {MAX_LOSS_FACTOR} (a loss angle near 90°); check the value"),
        ));
    }
    Ok(())
}

fn maxwell(field: &str, s: &AxisRateSpec, k: f64, ks: f64) -> Result<AxisRate, FieldError> {
    let terms = s.terms.as_deref().unwrap_or_default();
    if terms.is_empty() || terms.len() > MAX_PRONY_TERMS {
        return Err(FieldError::new(
            format!("{field}.terms"),
            format!(
                "expected 1 to {MAX_PRONY_TERMS} terms {{ rate or ratio, tau_s }}, found {}",
                terms.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(terms.len());
    for (i, t) in terms.iter().enumerate() {
        let f = format!("{field}.terms[{i}]");
        one_of(&f, ("rate", t.rate), ("ratio", t.ratio))?;
        let ki = match t.rate {
            Some(_) => ks * number(&f, "rate", t.rate, 0.0, false)?,
            None => k * number(&f, "ratio", t.ratio, 0.0, false)?,
        };
        rate_bound(&format!("{f}.rate"), ki)?;
        let tau = number(&f, "tau_s", Some(t.tau_s), 0.0, true)?;
        out.push((ki, tau));
    }
    Ok(AxisRate::maxwell(k, &out))
}

/// The model's own static rate `own` must match the given `k` within 1 %.
fn agree(field: &str, what: &str, own: f64, k: f64, units: &Units) -> Result<f64, FieldError> {
    let rel = (own - k).abs() / k;
    if rel > STATIC_RATE_AGREEMENT {
        let u = units.stiffness_to_si();
        return Err(FieldError::new(
            field,
            format!(
                "the {what} ({:.6} {s}) differs from the given static rate ({:.6} {s}) by {:.1} %; make them agree within {} % (the given stiffness is the static rate)",
                own / u,
                k / u,
                100.0 * rel,
                100.0 * STATIC_RATE_AGREEMENT,
                s = units.stiffness_symbol()
            ),
        ));
    }
    Ok(k / own)
}

fn hydraulic_law(
    field: &str,
    s: &AxisRateSpec,
    k: f64,
    units: &Units,
) -> Result<AxisRate, FieldError> {
    let ks = units.stiffness_to_si();
    let positive = |key, v| number(field, key, v, 0.0, true);
    let decoupler = match &s.decoupler {
        None => None,
        Some(d) => {
            let f = format!("{field}.decoupler");
            let i_d = number(
                &f,
                "inertance_kg_per_m4",
                Some(d.inertance_kg_per_m4),
                0.0,
                true,
            )?;
            let r_d = number(
                &f,
                "resistance_n_s_per_m5",
                Some(d.resistance_n_s_per_m5),
                0.0,
                false,
            )?;
            let gap = number(&f, "gap_mm", Some(d.gap_mm), 0.0, false)?;
            let amp = number(field, "amplitude_mm", s.amplitude_mm, 0.0, false)?;
            (amp <= gap).then_some((i_d, r_d))
        }
    };
    let model = Hydraulic {
        rubber_rate: ks * number(field, "rubber_rate", s.rubber_rate, 0.0, false)?,
        rubber_damping: ks * number(field, "rubber_damping", s.rubber_damping, 0.0, false)?,
        piston_area: positive("piston_area_m2", s.piston_area_m2)?,
        compliance_upper: positive("compliance_upper_m5_per_n", s.compliance_upper_m5_per_n)?,
        compliance_lower: positive("compliance_lower_m5_per_n", s.compliance_lower_m5_per_n)?,
        track_inertance: positive("track_inertance_kg_per_m4", s.track_inertance_kg_per_m4)?,
        track_resistance: number(
            field,
            "track_resistance_n_s_per_m5",
            s.track_resistance_n_s_per_m5,
            0.0,
            false,
        )?,
        open_decoupler: decoupler,
    };
    hydraulic_bounds(field, s, &model)?;
    let own = model.static_rate();
    if !own.is_finite() || own > MAX_RATE_N_PER_M {
        return Err(FieldError::new(
            field,
            format!("the hydraulic model's static rate k_r + A_p²/(C₁+C₂) = {own:e} N/m is beyond {MAX_RATE_N_PER_M:e} N/m"),
        ));
    }
    let scale = agree(
        field,
        "hydraulic model's static rate k_r + A_p²/(C₁+C₂)",
        own,
        k,
        units,
    )?;
    Ok(AxisRate::hydraulic(model, scale))
}

/// Largest accepted hydraulic inertance (kg/m⁴) or resistance (N·s/m⁵): 10¹⁵ (plausible
/// mounts have 10⁶–10⁷ and 10⁸).
pub const MAX_HYDRAULIC_IMPEDANCE: f64 = 1e15;
/// Accepted hydraulic compliances, m⁵/N: 10⁻²⁰ to 10⁻³ (plausible: 10⁻¹¹–10⁻⁸).
pub const HYDRAULIC_COMPLIANCE_RANGE: (f64, f64) = (1e-20, 1e-3);
/// Largest accepted piston area, m²: 1.
pub const MAX_PISTON_AREA_M2: f64 = 1.0;

/// The hydraulic parameters within physical bounds, and `K*(f)` finite from 0.01 Hz to
/// 10 kHz (so that no mode, sweep or objective meets an overflow).
fn hydraulic_bounds(field: &str, s: &AxisRateSpec, m: &Hydraulic) -> Result<(), FieldError> {
    let key = |k: &str| format!("{field}.{k}");
    let mut impedances = vec![
        ("track_inertance_kg_per_m4", m.track_inertance),
        ("track_resistance_n_s_per_m5", m.track_resistance),
    ];
    if let Some(d) = &s.decoupler {
        impedances.push(("decoupler.inertance_kg_per_m4", d.inertance_kg_per_m4));
        impedances.push(("decoupler.resistance_n_s_per_m5", d.resistance_n_s_per_m5));
    }
    for (k, v) in impedances {
        within(
            &key(k),
            &[v],
            MAX_HYDRAULIC_IMPEDANCE,
            "a fluid inertance or resistance",
            "SI",
        )?;
    }
    for (k, v) in [
        ("compliance_upper_m5_per_n", m.compliance_upper),
        ("compliance_lower_m5_per_n", m.compliance_lower),
    ] {
        let (lo, hi) = HYDRAULIC_COMPLIANCE_RANGE;
        if !(lo..=hi).contains(&v) {
            return Err(FieldError::new(
                key(k),
                format!("expected a compliance from {lo:e} to {hi:e} m^5/N, found {v:e}"),
            ));
        }
    }
    within(
        &key("piston_area_m2"),
        &[m.piston_area],
        MAX_PISTON_AREA_M2,
        "a piston area",
        "m^2",
    )?;
    for e in -2..=4 {
        let f = 10f64.powi(e);
        let k = m.dynamic(f);
        if !(k.re.is_finite() && k.im.is_finite()) {
            return Err(FieldError::new(
                field,
                format!(
                    "the hydraulic model's K*(f) is not finite at {f} Hz; check its parameters"
                ),
            ));
        }
    }
    Ok(())
}

fn table_law(
    cx: &RateContext,
    field: &str,
    s: &AxisRateSpec,
    k: f64,
) -> Result<AxisRate, FieldError> {
    let file_key = format!("{field}.file");
    let name = s
        .file
        .as_deref()
        .ok_or_else(|| FieldError::new(&file_key, "missing: a table needs its CSV file"))?;
    let path = cx.base_dir.join(name);
    let amps = read_table(&path, cx.units.stiffness_to_si())
        .map_err(|m| FieldError::new(&file_key, format!("{}: {m}", path.display())))?;
    // A table of one amplitude (or none) holds at any amplitude.
    let table = if amps.len() == 1 {
        amps[0].1.clone()
    } else {
        let a = number(field, "amplitude_mm", s.amplitude_mm, 0.0, false).map_err(|e| {
            FieldError::new(
                e.field,
                format!("{} (the table has several amplitudes)", e.message),
            )
        })?;
        let (t, outside) = RateTable::at_amplitude(&amps, a);
        if outside {
            return Err(FieldError::new(
                format!("{field}.amplitude_mm"),
                format!(
                    "{a} mm is outside the measured amplitudes {} to {} mm",
                    amps[0].0,
                    amps[amps.len() - 1].0
                ),
            ));
        }
        t
    };
    let scale = match s.scale {
        None => 1.0,
        Some(_) => number(field, "scale", s.scale, 0.0, true)?,
    };
    let own = scale * table.static_rate();
    let to_k = agree(
        field,
        "table's static rate (its storage rate at the lowest frequency, times scale)",
        own,
        k,
        cx.units,
    )?;
    Ok(AxisRate::table(table, scale * to_k))
}

/// Read a measured rate table: one curve per amplitude (ascending); amplitude NaN when
/// the file has no `amplitude_mm` column.
pub fn read_table(path: &Path, stiffness_to_si: f64) -> Result<Vec<(f64, RateTable)>, String> {
    let bytes = input::read_bytes(path).map_err(|e| e.to_string())?;
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes.as_slice());
    let headers = rd.headers().map_err(|e| e.to_string())?.clone();
    let col = |n: &str| headers.iter().position(|h| h == n);
    let f_col = col("frequency_hz").ok_or("expected a column frequency_hz")?;
    let k_col = col("storage_rate").ok_or("expected a column storage_rate (units.stiffness)")?;
    let (l_col, angle) = match (col("loss_factor"), col("loss_angle_deg")) {
        (Some(c), None) => (c, false),
        (None, Some(c)) => (c, true),
        _ => {
            return Err("expected exactly one of the columns loss_factor and loss_angle_deg".into())
        }
    };
    let a_col = col("amplitude_mm");
    let mut groups: Vec<(f64, RateTable)> = Vec::new();
    for (i, rec) in rd.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| format!("line {line}: {e}"))?;
        let num = |c: usize, what: &str| -> Result<f64, String> {
            let cell = rec.get(c).unwrap_or("");
            let x: f64 = cell
                .parse()
                .map_err(|_| format!("line {line}: {what} {cell:?} is not a number"))?;
            if !x.is_finite() {
                return Err(format!(
                    "line {line}: {what} is {x}, expected a finite number"
                ));
            }
            Ok(x)
        };
        let f = num(f_col, "frequency_hz")?;
        let k = num(k_col, "storage_rate")? * stiffness_to_si;
        let l = num(
            l_col,
            if angle {
                "loss_angle_deg"
            } else {
                "loss_factor"
            },
        )?;
        let eta = if angle {
            if !(0.0..90.0).contains(&l) {
                return Err(format!(
                    "line {line}: loss_angle_deg {l} is outside [0, 90)"
                ));
            }
            l.to_radians().tan()
        } else {
            l
        };
        let amp = match a_col {
            Some(c) => num(c, "amplitude_mm")?,
            None => f64::NAN,
        };
        if f <= 0.0 || k <= 0.0 || !(0.0..=MAX_LOSS_FACTOR).contains(&eta) || k > MAX_RATE_N_PER_M {
            return Err(format!(
                "line {line}: expected frequency_hz > 0, 0 < storage_rate (≤ {MAX_RATE_N_PER_M:e} N/m) and 0 ≤ loss factor ≤ {MAX_LOSS_FACTOR}"
            ));
        }
        let g = match groups.iter().position(|(a, _)| a.total_cmp(&amp).is_eq()) {
            Some(g) => g,
            None => {
                groups.push((
                    amp,
                    RateTable {
                        frequency_hz: vec![],
                        storage: vec![],
                        loss_factor: vec![],
                    },
                ));
                groups.len() - 1
            }
        };
        let t = &mut groups[g].1;
        if let Some(&last) = t.frequency_hz.last() {
            if f <= last {
                return Err(format!(
                    "line {line}: frequency_hz {f} is not above the previous row's {last} (rows must be sorted by frequency{})",
                    if a_col.is_some() { " within each amplitude" } else { "" }
                ));
            }
        }
        t.frequency_hz.push(f);
        t.storage.push(k);
        t.loss_factor.push(eta);
    }
    if groups.is_empty() {
        return Err("expected at least two rows, found none".into());
    }
    for (a, t) in &groups {
        if t.frequency_hz.len() < 2 {
            return Err(format!(
                "expected at least two rows{}, found {}",
                if a.is_nan() {
                    String::new()
                } else {
                    format!(" at amplitude {a} mm")
                },
                t.frequency_hz.len()
            ));
        }
        if !a.is_nan() && *a < 0.0 {
            return Err(format!("amplitude_mm {a} is negative"));
        }
    }
    groups.sort_by(|x, y| x.0.total_cmp(&y.0));
    Ok(groups)
}

/// Write a design's rates back into its mount's table (`best.toml`): the static rates
/// (`stiffness`, a rod's `axial_stiffness`) in the file's units, and, where a direction's
/// curve was scaled from the nominal one by `s ≠ 1`, the law's absolute parameters scaled
/// by `s` (ratios stay; a hydraulic piston area by `√s`; a table's `scale`), so that the
/// file re-analyses to the same curves. `all` is expanded into `u`, `v`, `w` then.
pub fn write_back(
    spec: &mut super::raw::MountSpec,
    nominal: &RateModel,
    design: &RateModel,
    units: &Units,
) {
    let ks = units.stiffness_to_si();
    let rates = design.static_rates() / ks;
    if spec.kind == super::raw_rate::MountKind::Rod {
        spec.axial_stiffness = Some(rates[0]);
    } else {
        spec.stiffness = Some(rates.into());
    }
    let Some(rm) = spec.rate_model.as_mut() else {
        return;
    };
    let scale = |a: usize| {
        let k0 = nominal.static_rate(a);
        if k0 > 0.0 {
            design.static_rate(a) / k0
        } else {
            1.0
        }
    };
    if (0..3).all(|a| scale(a) == 1.0) {
        return;
    }
    let all = rm.all.take();
    let n = if spec.kind == super::raw_rate::MountKind::Rod {
        1
    } else {
        3
    };
    let slots = [&mut rm.u, &mut rm.v, &mut rm.w];
    for (a, slot) in slots.into_iter().enumerate().take(n) {
        if slot.is_none() {
            slot.clone_from(&all);
        }
        if let Some(l) = slot.as_mut() {
            scale_spec(l, scale(a));
        }
    }
}

fn scale_spec(l: &mut AxisRateSpec, s: f64) {
    let mul = |v: &mut Option<f64>, f: f64| {
        if let Some(x) = v.as_mut() {
            *x *= f;
        }
    };
    mul(&mut l.dynamic_rate, s);
    mul(&mut l.damping, s);
    mul(&mut l.k1, s);
    mul(&mut l.rubber_rate, s);
    mul(&mut l.rubber_damping, s);
    mul(&mut l.piston_area_m2, s.sqrt());
    if let Some(t) = l.terms.as_mut() {
        for term in t {
            mul(&mut term.rate, s);
        }
    }
    if l.model == "table" {
        l.scale = Some(l.scale.unwrap_or(1.0) * s);
    }
}
