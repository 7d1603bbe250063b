//! Validation of a mount's `curve`, `max_deflection_mm` and `max_force_n` into
//! [`MountCurves`] (SI), once, at load.
//!
//! Rules (README "Load cases"):
//! - a curve needs a static rate > 0 in its direction (its slope at zero; a rod has one
//!   direction, `u`); `all` applies to the directions with a rate only;
//! - progressive: `free_travel_mm` > 0 and `snubber_rate` > 0 (`units.stiffness`), one
//!   number or `[negative side, positive side]`, and nothing else;
//! - table: `deflection_mm` and `force_n` of the same length, at least two points, finite,
//!   deflections strictly increasing and reaching both sides of zero, through `(0, 0)`,
//!   forces strictly increasing (monotone); each side's segment at zero within 1 %
//!   ([`STATIC_RATE_AGREEMENT`], as a rate table's) of the static rate, then scaled to it;
//! - every rate of a curve (a snubber rate, a table's segment) between
//!   [`MIN_RATE_RATIO`] × the static rate and the rate bound, deflections within the
//!   position bound and forces within [`MAX_FORCE_N`] (the physics stays finite);
//! - limits: finite and > 0.
//!
//! Units: deflections and travels mm, forces N (their unit in the key); snubber rates
//! `units.stiffness`.

use super::bounds::{within, MAX_RATE_N_PER_M};
use super::rate_spec::STATIC_RATE_AGREEMENT;
use super::raw_load::{AxisCurveSpec, MountCurveSpec};
use crate::error::FieldError;
use crate::mount_curve::{AxisCurve, CurveTable, MountCurves};
use crate::units::Units;
use nalgebra::Vector3;

/// Smallest accepted rate of a curve's part (snubber, table segment) relative to the
/// static rate: 10⁻³ (softer, the tangent stiffness would be all but singular).
pub const MIN_RATE_RATIO: f64 = 1e-3;
/// Largest accepted force of a table and load limit, N: 10¹².
pub const MAX_FORCE_N: f64 = 1e12;
/// Largest accepted deflection, travel and travel limit, m: 1000.
pub const MAX_DEFLECTION_M: f64 = 1e3;

/// A curve part's rate `rate` (N/m) against the static rate `k`: within
/// `[MIN_RATE_RATIO k, MAX_RATE_N_PER_M]`.
fn part_rate(field: &str, what: &str, rate: f64, k: f64) -> Result<(), FieldError> {
    within(field, &[rate], MAX_RATE_N_PER_M, what, "N/m")?;
    if rate < MIN_RATE_RATIO * k {
        return Err(FieldError::new(
            field,
            format!(
                "{what} of {rate:e} N/m is below {MIN_RATE_RATIO} x the static rate ({k:e} N/m); the tangent stiffness would be all but singular"
            ),
        ));
    }
    Ok(())
}

/// The keys a mount's curves and limits come from.
pub struct CurveKeys<'a> {
    /// `[mount.curve]`.
    pub curve: Option<&'a MountCurveSpec>,
    /// `max_deflection_mm`.
    pub max_deflection_mm: Option<[f64; 3]>,
    /// `max_force_n`.
    pub max_force_n: Option<[f64; 3]>,
}

/// Mount `path`'s curves and limits from its keys and its static rates (SI).
pub fn mount_curves(
    path: &str,
    keys: &CurveKeys,
    static_rates: Vector3<f64>,
    units: &Units,
) -> Result<MountCurves, FieldError> {
    let mut out = MountCurves {
        max_deflection_m: limits(path, "max_deflection_mm", keys.max_deflection_mm, 1e-3)?,
        max_force_n: limits(path, "max_force_n", keys.max_force_n, 1.0)?,
        ..MountCurves::default()
    };
    let Some(spec) = keys.curve else {
        return Ok(out);
    };
    let names = ["u", "v", "w"];
    let given = [&spec.u, &spec.v, &spec.w];
    for a in 0..3 {
        let (key, c) = match (given[a], &spec.all) {
            (Some(c), _) => (names[a], c),
            (None, Some(c)) if static_rates[a] > 0.0 => ("all", c),
            _ => continue,
        };
        let field = format!("{path}.curve.{key}");
        if static_rates[a] <= 0.0 {
            return Err(FieldError::new(
                field,
                format!(
                    "direction {} has no static rate: a curve's slope at zero is the static rate (a rod has one direction, u)",
                    names[a]
                ),
            ));
        }
        out.axes[a] = axis_curve(&field, c, static_rates[a], units)?;
    }
    Ok(out)
}

/// Three limits, each finite and > 0, times `to_si`.
fn limits(
    path: &str,
    key: &str,
    v: Option<[f64; 3]>,
    to_si: f64,
) -> Result<[Option<f64>; 3], FieldError> {
    let Some(v) = v else { return Ok([None; 3]) };
    if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(FieldError::new(
            format!("{path}.{key}"),
            format!("expected three finite limits > 0 (u, v, w), found {x}"),
        ));
    }
    let si = v.map(|x| x * to_si);
    let (max, what, unit) = if key == "max_force_n" {
        (MAX_FORCE_N, "a force", "N")
    } else {
        (MAX_DEFLECTION_M, "a deflection", "m")
    };
    within(&format!("{path}.{key}"), &si, max, what, unit)?;
    Ok(si.map(Some))
}

fn axis_curve(
    field: &str,
    c: &AxisCurveSpec,
    k: f64,
    units: &Units,
) -> Result<AxisCurve, FieldError> {
    let progressive = c.free_travel_mm.is_some() || c.snubber_rate.is_some();
    let table = c.deflection_mm.is_some() || c.force_n.is_some();
    match (progressive, table) {
        (true, true) => Err(FieldError::new(
            field,
            "expected either the progressive form (free_travel_mm, snubber_rate) or a table (deflection_mm, force_n), not both",
        )),
        (false, false) => Err(FieldError::new(
            field,
            "expected free_travel_mm and snubber_rate (progressive), or deflection_mm and force_n (a table)",
        )),
        (true, false) => {
            let free = sides(field, "free_travel_mm", c.free_travel_mm.map(|s| s.pair()))?;
            let snub = sides(field, "snubber_rate", c.snubber_rate.map(|s| s.pair()))?;
            let ks = units.stiffness_to_si();
            let f = format!("{field}.free_travel_mm");
            within(&f, &free.map(|t| t * 1e-3), MAX_DEFLECTION_M, "a travel", "m")?;
            for r in snub {
                part_rate(&format!("{field}.snubber_rate"), "a snubber rate", r * ks, k)?;
            }
            Ok(AxisCurve::Progressive {
                free_travel_m: free.map(|t| t * 1e-3),
                snubber_ratio: snub.map(|r| r * ks / k),
            })
        }
        (false, true) => table_curve(field, c, k),
    }
}

/// A required pair of finite numbers > 0.
fn sides(field: &str, key: &str, v: Option<[f64; 2]>) -> Result<[f64; 2], FieldError> {
    let f = format!("{field}.{key}");
    let v = v.ok_or_else(|| {
        FieldError::new(
            &f,
            "missing: the progressive form needs free_travel_mm and snubber_rate",
        )
    })?;
    if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(FieldError::new(
            f,
            format!("expected finite numbers > 0, found {x}"),
        ));
    }
    Ok(v)
}

fn table_curve(field: &str, c: &AxisCurveSpec, k: f64) -> Result<AxisCurve, FieldError> {
    let missing = |key: &str| {
        FieldError::new(
            format!("{field}.{key}"),
            "missing: a table needs deflection_mm and force_n",
        )
    };
    let d = c
        .deflection_mm
        .as_ref()
        .ok_or_else(|| missing("deflection_mm"))?;
    let f = c.force_n.as_ref().ok_or_else(|| missing("force_n"))?;
    for (key, v) in [("deflection_mm", d), ("force_n", f)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(FieldError::new(
                format!("{field}.{key}"),
                format!("expected finite numbers, found {} at index {i}", v[i]),
            ));
        }
    }
    if d.len() < 2 {
        return Err(FieldError::new(
            format!("{field}.deflection_mm"),
            format!("expected at least two points, found {}", d.len()),
        ));
    }
    if f.len() != d.len() {
        return Err(FieldError::new(
            format!("{field}.force_n"),
            format!(
                "expected one force per deflection ({}), found {}",
                d.len(),
                f.len()
            ),
        ));
    }
    let d_si: Vec<f64> = d.iter().map(|x| x * 1e-3).collect();
    within(
        &format!("{field}.deflection_mm"),
        &d_si,
        MAX_DEFLECTION_M,
        "a deflection",
        "m",
    )?;
    within(&format!("{field}.force_n"), f, MAX_FORCE_N, "a force", "N")?;
    increasing(field, "deflection_mm", d)?;
    increasing(field, "force_n", f)?;
    for j in 0..d.len() - 1 {
        let rate = (f[j + 1] - f[j]) / (d_si[j + 1] - d_si[j]);
        let what = format!("the rate between points {j} and {}", j + 1);
        part_rate(&format!("{field}.force_n"), &what, rate, k)?;
    }
    let Some(z) = d.iter().position(|x| *x == 0.0).filter(|&z| f[z] == 0.0) else {
        return Err(FieldError::new(
            field,
            "the curve does not pass through zero: expected a point deflection_mm = 0 with force_n = 0",
        ));
    };
    if z == 0 || z == d.len() - 1 {
        return Err(FieldError::new(
            format!("{field}.deflection_mm"),
            "expected points on both sides of zero (the curve runs out at zero otherwise)",
        ));
    }
    // Each side's segment at zero: its slope (N/m) against the static rate.
    let mut scale = [0.0; 2];
    for (side, j) in [(0, z - 1), (1, z)] {
        let slope = (f[j + 1] - f[j]) / ((d[j + 1] - d[j]) * 1e-3);
        if ((slope - k) / k).abs() > STATIC_RATE_AGREEMENT {
            return Err(FieldError::new(
                field,
                format!(
                    "the table's slope at zero on its {} side, {slope:.6e} N/m, is not the static rate {k:.6e} N/m (within {} %); the curve's slope at zero is the static rate",
                    ["negative", "positive"][side],
                    STATIC_RATE_AGREEMENT * 100.0
                ),
            ));
        }
        scale[side] = 1.0 / slope;
    }
    let deflection_m = d_si;
    let shape_m: Vec<f64> = f
        .iter()
        .enumerate()
        .map(|(j, x)| x * scale[usize::from(j >= z)])
        .collect();
    Ok(AxisCurve::Table(CurveTable::new(deflection_m, shape_m)))
}

fn increasing(field: &str, key: &str, v: &[f64]) -> Result<(), FieldError> {
    match v.windows(2).position(|w| w[1] <= w[0]) {
        None => Ok(()),
        Some(i) => Err(FieldError::new(
            format!("{field}.{key}"),
            format!(
                "not monotone: expected strictly increasing values, found {} then {} (indices {i}, {})",
                v[i],
                v[i + 1],
                i + 1
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::raw_load::Sides;

    fn units() -> Units {
        Units {
            stiffness: crate::units::StiffnessUnit::NewtonPerMillimetre,
            ..Units::SI
        }
    }

    fn table(d: &[f64], f: &[f64]) -> AxisCurveSpec {
        AxisCurveSpec {
            deflection_mm: Some(d.to_vec()),
            force_n: Some(f.to_vec()),
            ..Default::default()
        }
    }

    fn curves(c: AxisCurveSpec) -> Result<MountCurves, FieldError> {
        let spec = MountCurveSpec {
            v: Some(c),
            ..Default::default()
        };
        let keys = CurveKeys {
            curve: Some(&spec),
            max_deflection_mm: None,
            max_force_n: None,
        };
        mount_curves("mount[0]", &keys, Vector3::new(1e5, 2e5, 0.0), &units())
    }

    #[test]
    fn a_table_is_scaled_to_the_static_rate_per_side() {
        // 199.5 and 201 N/mm at zero against 200 N/mm: both within 1 %.
        let m = curves(table(
            &[-4.0, -2.0, 0.0, 1.0, 3.0],
            &[-1200.0, -399.0, 0.0, 201.0, 900.0],
        ))
        .unwrap();
        let AxisCurve::Table(t) = &m.axes[1] else {
            panic!("a table")
        };
        let k = 2e5;
        assert!((k * t.shape_m()[1] + 399.0 * 200.0 / 199.5).abs() < 1e-9);
        assert!((k * t.shape_m()[3] - 200.0).abs() < 1e-9);
        assert_eq!(m.axes[0], AxisCurve::Linear);
    }

    #[test]
    fn bad_tables_name_the_key() {
        let cases: [(AxisCurveSpec, &str, &str); 6] = [
            (
                table(&[0.0], &[0.0]),
                "mount[0].curve.v.deflection_mm",
                "at least two",
            ),
            (
                table(&[-1.0, 0.0, 1.0], &[-200.0, 0.0, -50.0]),
                "mount[0].curve.v.force_n",
                "not monotone",
            ),
            (
                table(&[-1.0, 0.5, 1.0], &[-200.0, 10.0, 200.0]),
                "mount[0].curve.v",
                "through zero",
            ),
            (
                table(&[-1.0, 0.0, 1.0], &[-200.0, f64::NAN, 200.0]),
                "mount[0].curve.v.force_n",
                "finite",
            ),
            (
                table(&[-1.0, 0.0, 1.0], &[-300.0, 0.0, 300.0]),
                "mount[0].curve.v",
                "static rate",
            ),
            (
                AxisCurveSpec {
                    free_travel_mm: Some(Sides::Each([2.0, -1.0])),
                    snubber_rate: Some(Sides::Both(900.0)),
                    ..Default::default()
                },
                "mount[0].curve.v.free_travel_mm",
                "> 0",
            ),
        ];
        for (spec, field, says) in cases {
            let e = curves(spec).unwrap_err();
            assert_eq!(e.field, field, "{e}");
            assert!(e.message.contains(says), "{e}");
        }
    }

    #[test]
    fn a_curve_needs_a_static_rate() {
        let spec = MountCurveSpec {
            w: Some(table(&[-1.0, 0.0, 1.0], &[-1.0, 0.0, 1.0])),
            ..Default::default()
        };
        let keys = CurveKeys {
            curve: Some(&spec),
            max_deflection_mm: Some([5.0, 5.0, 5.0]),
            max_force_n: None,
        };
        let e = mount_curves("mount[1]", &keys, Vector3::new(1e5, 0.0, 0.0), &units()).unwrap_err();
        assert_eq!(e.field, "mount[1].curve.w");
    }
}
