//! Validation of `[excitation]` into [`Excitation`] (SI), once, at load, after the core.
//!
//! Rules (README "Excitation"): `max_rpm` finite, above the sweep's start (`min_rpm`,
//! default `engine.idle_rpm`) and at most [`MAX_RPM`]; `rpm_points` 2 to
//! [`MAX_RPM_POINTS`]; `damping_ratio` in `[0, 1)`; at least one source. Firing: exactly
//! one of `amplitude` and `mean_multiple`; `mean_multiple` needs `torque_curve` or both
//! `bmep_bar` and `displacement_l` (never both forms); a table has at least two points,
//! equal lengths, speeds strictly increasing, finite torques ≥ 0; the order > 0. Crank
//! train: a layout that has `engine.cylinders` cylinders; masses and lengths > 0 with
//! `conrod_length > crank_radius`; a cylinder axis not along the crank; orders 1 to
//! [`MAX_CRANK_ORDER`], without repeats; the counterweight fraction in `[0, 2]`. A load:
//! a unique non-empty name, a force or a moment, exactly one of `order` (> 0) and
//! `frequency_hz` (> 0).

use super::crank::{engine_axes, CrankTrain, CylinderLayout};
use super::firing::{firing_order, mean_torque};
use super::harmonic::{Excitation, Frequency, RpmTable, SpeedLaw, Term};
use crate::error::FieldError;
use crate::model::Problem;
use crate::problem::bounds::within;
use crate::problem::raw_excitation::{
    CrankTrainSpec, ExcitationSpec, FiringSpec, HarmonicLoadSpec, RpmTableSpec,
};
use crate::problem::validate::{finite, in_range, MAX_POSITION_M, MAX_TORQUE_N_M};
use crate::response::{point_load, Phasor6};
use crate::units::Units;
use nalgebra::{Complex, Vector3};

/// Highest accepted speed, rpm: 10⁵.
pub const MAX_RPM: f64 = 1e5;
/// Most speeds in a sweep: 10⁵.
pub const MAX_RPM_POINTS: usize = 100_000;
/// Highest crank-train order computed: 8.
pub const MAX_CRANK_ORDER: i64 = 8;
/// Largest accepted harmonic force (N) or moment (N·m) per component: 10⁹.
pub const MAX_HARMONIC_LOAD: f64 = 1e9;

/// The validated `[excitation]` of `spec` for `problem`.
pub fn validate(problem: &Problem, spec: &ExcitationSpec) -> Result<Excitation, FieldError> {
    let idle = problem.engine.idle_rpm;
    let lo = spec.min_rpm.unwrap_or(idle);
    if spec.min_rpm.is_some() {
        finite("excitation.min_rpm", &[lo])?;
        in_range("excitation.min_rpm", lo, (1e-6, MAX_RPM), "a speed", "rpm")?;
    }
    finite("excitation.max_rpm", &[spec.max_rpm])?;
    if spec.max_rpm <= lo || spec.max_rpm > MAX_RPM {
        return Err(FieldError::new(
            "excitation.max_rpm",
            format!(
                "expected a speed above the sweep's start ({lo} rpm, {}) and at most {MAX_RPM:e} rpm, found {}: the rpm range is empty or reversed",
                if spec.min_rpm.is_some() { "excitation.min_rpm" } else { "engine.idle_rpm" },
                spec.max_rpm
            ),
        ));
    }
    let points = spec.rpm_points.unwrap_or(100);
    if !(2..=MAX_RPM_POINTS).contains(&points) {
        return Err(FieldError::new(
            "excitation.rpm_points",
            format!("expected 2 to {MAX_RPM_POINTS} speeds, found {points}"),
        ));
    }
    let rpm = (0..points)
        .map(|i| lo + (spec.max_rpm - lo) * i as f64 / (points - 1) as f64)
        .collect();
    let damping_ratio = spec.damping_ratio.unwrap_or(0.0);
    if !(0.0..1.0).contains(&damping_ratio) {
        return Err(FieldError::new(
            "excitation.damping_ratio",
            format!("expected a ratio in [0, 1), found {damping_ratio}"),
        ));
    }
    let mut out = Excitation {
        rpm,
        idle_rpm: idle,
        damping_ratio,
        components: Vec::new(),
    };
    if let Some(f) = &spec.firing {
        firing(problem, f, &mut out)?;
    }
    if let Some(c) = &spec.crank_train {
        crank_train(problem, c, &mut out)?;
    }
    for (i, l) in spec.loads.iter().flatten().enumerate() {
        let key = format!("excitation.load[{i}]");
        let earlier = spec.loads.iter().flatten().take(i);
        if l.name.trim().is_empty() || earlier.clone().any(|e| e.name == l.name) {
            return Err(FieldError::new(
                format!("{key}.name"),
                format!("expected a unique, non-empty name, found {:?}", l.name),
            ));
        }
        harmonic_load(problem, &key, l, &mut out)?;
    }
    if out.components.is_empty() {
        return Err(FieldError::new(
            "excitation",
            "expected at least one source: [excitation.firing], [excitation.crank_train] or [[excitation.load]]",
        ));
    }
    out.sort();
    Ok(out)
}

/// An order or frequency: finite and > 0.
fn positive(field: &str, value: f64, what: &str) -> Result<f64, FieldError> {
    if value.is_finite() && value > 0.0 && value <= 1e6 {
        Ok(value)
    } else {
        Err(FieldError::new(
            field,
            format!("expected {what} > 0 (and at most 1e6), found {value}"),
        ))
    }
}

/// A torque table in `units.torque` into N·m.
fn table(field: &str, t: &RpmTableSpec, units: &Units) -> Result<RpmTable, FieldError> {
    if t.rpm.len() < 2 || t.rpm.len() != t.torque.len() {
        return Err(FieldError::new(
            field,
            format!(
                "expected `rpm` and `torque` of equal length, at least 2 points; found {} and {}",
                t.rpm.len(),
                t.torque.len()
            ),
        ));
    }
    finite(&format!("{field}.rpm"), &t.rpm)?;
    finite(&format!("{field}.torque"), &t.torque)?;
    if let Some(i) = (1..t.rpm.len()).find(|&i| t.rpm[i] <= t.rpm[i - 1]) {
        return Err(FieldError::new(
            format!("{field}.rpm"),
            format!(
                "expected strictly increasing speeds; {} at index {i} follows {}",
                t.rpm[i],
                t.rpm[i - 1]
            ),
        ));
    }
    let value: Vec<f64> = t.torque.iter().map(|v| v * units.torque_to_si()).collect();
    if let Some(i) = value.iter().position(|v| *v < 0.0) {
        return Err(FieldError::new(
            format!("{field}.torque"),
            format!("expected torques ≥ 0, found {} at index {i}", t.torque[i]),
        ));
    }
    within(
        &format!("{field}.torque"),
        &value,
        MAX_TORQUE_N_M,
        "a torque",
        "N·m",
    )?;
    Ok(RpmTable {
        rpm: t.rpm.clone(),
        value,
    })
}

/// `[excitation.firing]`: the torque about the crank axis (the reaction on the powertrain,
/// with the sense of the torque-reaction statics: `+T · crank`).
fn firing(problem: &Problem, f: &FiringSpec, out: &mut Excitation) -> Result<(), FieldError> {
    let key = "excitation.firing";
    let e = &problem.engine;
    let order = match f.order {
        Some(q) => positive(&format!("{key}.order"), q, "an order")?,
        None => firing_order(e.cylinders, e.strokes),
    };
    let law = match (&f.amplitude, f.mean_multiple) {
        (Some(t), None) => SpeedLaw::Table(table(&format!("{key}.amplitude"), t, &problem.units)?, 1.0),
        (None, Some(k)) => {
            let k = positive(&format!("{key}.mean_multiple"), k, "a multiple")?;
            SpeedLaw::Table(mean_torque_table(problem, f)?, k)
        }
        _ => {
            return Err(FieldError::new(
                key,
                "expected exactly one of `amplitude` (the torque amplitude against rpm) and `mean_multiple` (a multiple of the mean torque)",
            ))
        }
    };
    if f.amplitude.is_some()
        && (f.torque_curve.is_some() || f.bmep_bar.is_some() || f.displacement_l.is_some())
    {
        return Err(FieldError::new(
            key,
            "`torque_curve`, `bmep_bar` and `displacement_l` give the mean torque for `mean_multiple`; with `amplitude` they would be ignored",
        ));
    }
    let phase = f.phase_deg.unwrap_or(0.0);
    finite(&format!("{key}.phase_deg"), &[phase])?;
    let c = problem.axes.crank.into_inner();
    let t = Complex::from_polar(1.0, phase.to_radians());
    let mut load = Phasor6::zeros();
    for k in 0..3 {
        load[3 + k] = t * c[k];
    }
    out.add(
        Frequency::Order(order),
        Term {
            source: "firing".into(),
            load,
            law,
        },
    );
    Ok(())
}

/// The mean torque against speed for `mean_multiple`: the torque curve, or a constant
/// `bmep · V_d / (π · strokes)`.
fn mean_torque_table(problem: &Problem, f: &FiringSpec) -> Result<RpmTable, FieldError> {
    let key = "excitation.firing";
    match (&f.torque_curve, f.bmep_bar, f.displacement_l) {
        (Some(t), None, None) => table(&format!("{key}.torque_curve"), t, &problem.units),
        (None, Some(p), Some(v)) => {
            let p = positive(&format!("{key}.bmep_bar"), p, "a pressure")?;
            let v = positive(&format!("{key}.displacement_l"), v, "a displacement")?;
            let t = mean_torque(p * 1e5, v * 1e-3, problem.engine.strokes);
            Ok(RpmTable {
                rpm: vec![0.0, 1.0],
                value: vec![t, t],
            })
        }
        (None, None, None) => Err(FieldError::new(
            format!("{key}.mean_multiple"),
            "refers to the mean torque, but there is no `torque_curve` and no `bmep_bar` with `displacement_l`",
        )),
        _ => Err(FieldError::new(
            key,
            "expected either `torque_curve` or both `bmep_bar` and `displacement_l` (not both forms, not one of the pair)",
        )),
    }
}

/// The named layout with `engine.cylinders` cylinders.
fn cylinder_layout(name: &str, cylinders: u32) -> Result<CylinderLayout, String> {
    let layout = match name {
        "inline" => CylinderLayout::Inline(cylinders),
        "v6-60" => CylinderLayout::V6Deg60,
        "v6-90" => CylinderLayout::V6Deg90,
        "v8-cross-plane" => CylinderLayout::V8CrossPlane,
        _ => {
            return Err(format!(
                "unknown layout {name:?}; expected inline, v6-60, v6-90 or v8-cross-plane"
            ))
        }
    };
    let ok = match layout {
        CylinderLayout::Inline(n) => (2..=6).contains(&n),
        l => l.cylinders() == cylinders,
    };
    if ok {
        Ok(layout)
    } else {
        Err(format!(
            "layout {name:?} does not have engine.cylinders = {cylinders} cylinders (inline: 2 to 6; v6-60, v6-90: 6; v8-cross-plane: 8)"
        ))
    }
}

/// `[excitation.crank_train]`: per order, the load per unit `ω²` at the CG.
fn crank_train(
    problem: &Problem,
    c: &CrankTrainSpec,
    out: &mut Excitation,
) -> Result<(), FieldError> {
    let key = "excitation.crank_train";
    let u = &problem.units;
    let layout = cylinder_layout(&c.layout, problem.engine.cylinders)
        .map_err(|m| FieldError::new(format!("{key}.layout"), m))?;
    let mut lengths = [0.0; 3];
    for (slot, (name, v)) in lengths.iter_mut().zip([
        ("crank_radius", c.crank_radius),
        ("conrod_length", c.conrod_length),
        ("cylinder_pitch", c.cylinder_pitch),
    ]) {
        *slot = positive(&format!("{key}.{name}"), v * u.length_to_si(), "a length")?;
        within(
            &format!("{key}.{name}"),
            &[*slot],
            MAX_POSITION_M,
            "a length",
            "m",
        )?;
    }
    let [r, l, pitch] = lengths;
    if l <= r {
        return Err(FieldError::new(
            format!("{key}.conrod_length"),
            format!("expected a conrod longer than the crank radius ({r} m), found {l} m"),
        ));
    }
    let m = positive(
        &format!("{key}.reciprocating_mass"),
        c.reciprocating_mass * u.mass_to_si(),
        "a mass",
    )?;
    let cw = c.counterweight_fraction.unwrap_or(0.0);
    if !(0.0..=2.0).contains(&cw) {
        return Err(FieldError::new(
            format!("{key}.counterweight_fraction"),
            format!("expected a fraction in [0, 2], found {cw}"),
        ));
    }
    let centre = match c.centre {
        Some(p) => {
            let p = Vector3::from(p) * u.length_to_si();
            within(
                &format!("{key}.centre"),
                p.as_slice(),
                MAX_POSITION_M,
                "a position",
                "m",
            )?;
            p
        }
        None => problem.powertrain.cg,
    };
    let cyl = match &c.cylinder_axis {
        Some(a) => a
            .direction()
            .ok_or_else(|| {
                FieldError::new(
                    format!("{key}.cylinder_axis"),
                    "expected a non-zero, finite direction",
                )
            })?
            .into_inner(),
        None => problem.axes.vertical.into_inner(),
    };
    let axes = engine_axes(&problem.axes.crank, &cyl).ok_or_else(|| {
        FieldError::new(
            format!("{key}.cylinder_axis"),
            "expected a direction not along the crank axis",
        )
    })?;
    let orders = c.orders.clone().unwrap_or_else(|| vec![1, 2]);
    for (i, &n) in orders.iter().enumerate() {
        if !(1..=MAX_CRANK_ORDER).contains(&n) || orders[..i].contains(&n) {
            return Err(FieldError::new(
                format!("{key}.orders"),
                format!(
                    "expected distinct whole orders 1 to {MAX_CRANK_ORDER}, found {n} at index {i}"
                ),
            ));
        }
    }
    let train = CrankTrain {
        reciprocating_mass: m,
        crank_radius: r,
        conrod_length: l,
        counterweight_fraction: cw,
        cylinders: layout.cylinders_at(pitch).expect("layout checked above"),
    };
    let max = *orders.iter().max().expect("at least one order") as u32;
    let loads = train.orders(1.0, max);
    for &n in &orders {
        let o = &loads[n as usize - 1];
        let to_vehicle = |v: &[Complex<f64>; 3]| {
            axes[0].map(|x| Complex::new(x, 0.0)) * v[0]
                + axes[1].map(|x| Complex::new(x, 0.0)) * v[1]
                + axes[2].map(|x| Complex::new(x, 0.0)) * v[2]
        };
        let load = point_load(
            &problem.powertrain.cg,
            &centre,
            &to_vehicle(&o.force),
            &to_vehicle(&o.moment),
        );
        out.add(
            Frequency::Order(n as f64),
            Term {
                source: "crank train".into(),
                load,
                law: SpeedLaw::OmegaSquared,
            },
        );
    }
    Ok(())
}

/// One `[[excitation.load]]`.
fn harmonic_load(
    problem: &Problem,
    key: &str,
    l: &HarmonicLoadSpec,
    out: &mut Excitation,
) -> Result<(), FieldError> {
    let frequency = match (l.order, l.frequency_hz) {
        (Some(q), None) => Frequency::Order(positive(&format!("{key}.order"), q, "an order")?),
        (None, Some(f)) => Frequency::Fixed(positive(
            &format!("{key}.frequency_hz"),
            f,
            "a frequency in Hz",
        )?),
        _ => {
            return Err(FieldError::new(
                key,
                "expected exactly one of `order` (per crank revolution) and `frequency_hz`",
            ))
        }
    };
    if l.force_n.is_none() && l.moment_n_m.is_none() {
        return Err(FieldError::new(
            key,
            "expected `force_n`, `moment_n_m` or both",
        ));
    }
    let point = Vector3::from(l.point) * problem.units.length_to_si();
    within(
        &format!("{key}.point"),
        point.as_slice(),
        MAX_POSITION_M,
        "a position",
        "m",
    )?;
    let force = Vector3::from(l.force_n.unwrap_or([0.0; 3]));
    let moment = Vector3::from(l.moment_n_m.unwrap_or([0.0; 3]));
    within(
        &format!("{key}.force_n"),
        force.as_slice(),
        MAX_HARMONIC_LOAD,
        "a force",
        "N",
    )?;
    within(
        &format!("{key}.moment_n_m"),
        moment.as_slice(),
        MAX_HARMONIC_LOAD,
        "a moment",
        "N·m",
    )?;
    let phase = l.phase_deg.unwrap_or(0.0);
    finite(&format!("{key}.phase_deg"), &[phase])?;
    let p = Complex::from_polar(1.0, phase.to_radians());
    let load = point_load(
        &problem.powertrain.cg,
        &point,
        &force.map(|v| p * v),
        &moment.map(|v| p * v),
    );
    out.add(
        frequency,
        Term {
            source: l.name.clone(),
            load,
            law: SpeedLaw::Constant,
        },
    );
    Ok(())
}
