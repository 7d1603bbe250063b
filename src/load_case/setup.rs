//! Validation of `load_cases`, `[[load_case]]` and the mounts' curves and limits into
//! [`LoadCases`] (SI), once, at load, after the core problem.
//!
//! Rules (README "Load cases"): `load_cases = "standard"` needs `axes.forward`; a
//! `[[load_case]]` named like a standard case overrides the keys it gives, any other
//! name adds a case; names are unique and non-empty; accelerations finite and within
//! ±[`MAX_ACCELERATION_G`]; a torque case (`drive`, `reverse`) needs `engine.max_torque`,
//! its ratios and factor are finite and > 0 and its torque within the torque bound; the
//! ratios are refused without a torque; a point load has a point and a force or a moment,
//! finite and bounded; `start_from` names another case, which does not itself start from
//! a case; `modes_at` names a case. An error in a key the standard set gave is reported
//! at `load_cases`.

use super::{case_load, standard, LoadCase, LoadCases, PointLoad};
use crate::error::FieldError;
use crate::model::Problem;
use crate::mount_curve::MountCurves;
use crate::problem::bounds::within;
use crate::problem::curve_spec::{mount_curves, CurveKeys};
use crate::problem::raw::ProblemFile;
use crate::problem::raw_load::{LoadCaseSpec, PointLoadSpec, TorqueSense};
use crate::problem::validate::{MAX_POSITION_M, MAX_TORQUE_N_M};
use nalgebra::Vector3;

/// Largest accepted acceleration of a load case, g, per component: 100.
pub const MAX_ACCELERATION_G: f64 = 100.0;
/// Largest accepted point force, N, and point moment, N·m, per component: 10⁹.
pub const MAX_POINT_LOAD: f64 = 1e9;

/// The validated load cases of `file` for `problem` (`None` without any case); the
/// mounts' curves and limits are validated whether or not there are cases.
pub fn validate(problem: &Problem, file: &ProblemFile) -> Result<Option<LoadCases>, FieldError> {
    let mounts = file
        .mounts
        .iter()
        .zip(&problem.layout.mounts)
        .enumerate()
        .map(|(i, (spec, m))| {
            let keys = CurveKeys {
                curve: spec.curve.as_ref(),
                max_deflection_mm: spec.max_deflection_mm,
                max_force_n: spec.max_force_n,
            };
            mount_curves(
                &format!("mount[{i}]"),
                &keys,
                m.rate.static_rates(),
                &file.units,
            )
        })
        .collect::<Result<Vec<MountCurves>, _>>()?;
    let specs = merged_specs(problem, file)?;
    if specs.is_empty() {
        if file.modes_at.is_some() {
            return Err(FieldError::new(
                "modes_at",
                "names a load case, but the problem has none (load_cases = \"standard\" or [[load_case]])",
            ));
        }
        return Ok(None);
    }
    let names: Vec<&str> = specs.iter().map(|s| s.spec.name.as_str()).collect();
    let modes_at = match &file.modes_at {
        None => None,
        Some(name) => Some(names.iter().position(|n| n == name).ok_or_else(|| {
            FieldError::new(
                "modes_at",
                format!(
                    "unknown load case {name:?}; the cases are {}",
                    names.join(", ")
                ),
            )
        })?),
    };
    let mut cases = Vec::with_capacity(specs.len());
    for s in &specs {
        let mut case = load_case(problem, file, s)?;
        case.start_from = start_from(s, &specs, &names)?;
        cases.push(case);
    }
    Ok(Some(LoadCases {
        cases,
        mounts,
        modes_at,
    }))
}

/// A case's keys and where they came from.
struct Merged<'a> {
    /// The keys (a standard case's, overridden by the file's).
    spec: LoadCaseSpec,
    /// The file's `[[load_case]]` of this name, with its index.
    file: Option<(usize, &'a LoadCaseSpec)>,
}

impl Merged<'_> {
    /// The key path of `key`: the file's table if it set the key (`set`), else the
    /// standard set.
    fn path(&self, key: &str, set: impl Fn(&LoadCaseSpec) -> bool) -> String {
        match self.file {
            Some((i, f)) if set(f) => format!("load_case[{i}].{key}"),
            _ => "load_cases".to_string(),
        }
    }

    fn who(&self) -> String {
        format!("load case {:?}", self.spec.name)
    }
}

/// `a` with every key `b` sets taken from `b`.
fn overridden(a: &LoadCaseSpec, b: &LoadCaseSpec) -> LoadCaseSpec {
    LoadCaseSpec {
        name: b.name.clone(),
        description: b.description.clone().or_else(|| a.description.clone()),
        acceleration_g: b.acceleration_g.or(a.acceleration_g),
        gravity: b.gravity.or(a.gravity),
        torque: b.torque.or(a.torque),
        gear_ratio: b.gear_ratio.or(a.gear_ratio),
        final_drive: b.final_drive.or(a.final_drive),
        dynamic_factor: b.dynamic_factor.or(a.dynamic_factor),
        point_load: b.point_load.clone().or_else(|| a.point_load.clone()),
        start_from: b.start_from.clone().or_else(|| a.start_from.clone()),
    }
}

/// The standard set (if taken) with the file's cases merged in by name.
fn merged_specs<'a>(
    problem: &Problem,
    file: &'a ProblemFile,
) -> Result<Vec<Merged<'a>>, FieldError> {
    let mut out: Vec<Merged> = Vec::new();
    if file.load_cases.is_some() {
        let forward = problem.axes.forward.ok_or_else(|| {
            FieldError::new(
                "axes.forward",
                "missing: load_cases = \"standard\" needs the vehicle's forward direction for its cornering, braking and full-throttle cases (e.g. forward = \"-z\")",
            )
        })?;
        let up = problem.axes.vertical.into_inner();
        out.extend(
            standard::cases(&up, &forward.into_inner())
                .into_iter()
                .map(|spec| Merged { spec, file: None }),
        );
    }
    for (i, c) in file.load_case.iter().flatten().enumerate() {
        if c.name.trim().is_empty() {
            return Err(FieldError::new(
                format!("load_case[{i}].name"),
                "expected a non-empty name",
            ));
        }
        if let Some(first) = file
            .load_case
            .iter()
            .flatten()
            .take(i)
            .position(|o| o.name == c.name)
        {
            return Err(FieldError::new(
                format!("load_case[{i}].name"),
                format!(
                    "duplicate load case name {:?} (also load_case[{first}])",
                    c.name
                ),
            ));
        }
        match out.iter_mut().find(|m| m.spec.name == c.name) {
            Some(m) => {
                m.spec = overridden(&m.spec, c);
                m.file = Some((i, c));
            }
            None => out.push(Merged {
                spec: c.clone(),
                file: Some((i, c)),
            }),
        }
    }
    Ok(out)
}

/// One case from its merged keys (without `start_from`).
fn load_case(problem: &Problem, file: &ProblemFile, m: &Merged) -> Result<LoadCase, FieldError> {
    let s = &m.spec;
    let a = s.acceleration_g.unwrap_or([0.0; 3]);
    let field = m.path("acceleration_g", |f| f.acceleration_g.is_some());
    finite(&field, &a)?;
    within(&field, &a, MAX_ACCELERATION_G, "an acceleration", "g")?;
    let point_loads = match &s.point_load {
        None => Vec::new(),
        Some(p) => point_loads(&m.path("point_load", |f| f.point_load.is_some()), p, file)?,
    };
    let mut case = LoadCase {
        name: s.name.clone(),
        description: s.description.clone(),
        acceleration_g: Vector3::from(a),
        gravity: s.gravity.unwrap_or(true),
        torque_n_m: torque(file, m)?,
        point_loads,
        start_from: None,
        load: Default::default(),
    };
    let pt = &problem.powertrain;
    case.load = case_load(
        pt.mass * problem.criteria.gravity,
        &problem.axes.vertical,
        &problem.axes.crank,
        &pt.cg,
        &case,
    );
    Ok(case)
}

fn finite(field: &str, v: &[f64]) -> Result<(), FieldError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(FieldError::new(
            field,
            format!("expected finite numbers, found {} at index {i}", v[i]),
        )),
    }
}

/// The signed torque `s T` of a case, N·m.
fn torque(file: &ProblemFile, m: &Merged) -> Result<f64, FieldError> {
    let s = &m.spec;
    let ratios = [
        (
            "gear_ratio",
            s.gear_ratio,
            m.path("gear_ratio", |f| f.gear_ratio.is_some()),
        ),
        (
            "final_drive",
            s.final_drive,
            m.path("final_drive", |f| f.final_drive.is_some()),
        ),
        (
            "dynamic_factor",
            s.dynamic_factor,
            m.path("dynamic_factor", |f| f.dynamic_factor.is_some()),
        ),
    ];
    let sense = match s.torque.unwrap_or(TorqueSense::None) {
        TorqueSense::Drive => 1.0,
        TorqueSense::Reverse => -1.0,
        TorqueSense::None => {
            if let Some((key, _, path)) = ratios.iter().find(|r| r.1.is_some()) {
                return Err(FieldError::new(
                    path,
                    format!(
                        "{}: {key} is given without a torque (torque = \"drive\" or \"reverse\")",
                        m.who()
                    ),
                ));
            }
            return Ok(0.0);
        }
    };
    let Some(max) = file.engine.max_torque else {
        return Err(FieldError::new(
            m.path("torque", |f| f.torque.is_some()),
            format!(
                "{} applies engine torque, which needs engine.max_torque",
                m.who()
            ),
        ));
    };
    let mut t = max * file.units.torque_to_si();
    let defaults = [file.engine.gear_ratio.unwrap_or(1.0), 1.0, 1.0];
    for ((key, v, path), default) in ratios.iter().zip(defaults) {
        let x = v.unwrap_or(default);
        if !(x.is_finite() && x > 0.0) {
            return Err(FieldError::new(
                path,
                format!("{}: expected {key} > 0, found {x}", m.who()),
            ));
        }
        t *= x;
    }
    let path = m.path("torque", |f| f.torque.is_some());
    within(
        &path,
        &[t],
        MAX_TORQUE_N_M,
        "a torque (max_torque x ratios x factor)",
        "N*m",
    )?;
    Ok(sense * t)
}

fn point_loads(
    path: &str,
    specs: &[PointLoadSpec],
    file: &ProblemFile,
) -> Result<Vec<PointLoad>, FieldError> {
    specs
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let f = format!("{path}[{j}]");
            if p.force_n.is_none() && p.moment_n_m.is_none() {
                return Err(FieldError::new(f, "expected force_n, moment_n_m or both"));
            }
            finite(&format!("{f}.point"), &p.point)?;
            let point = Vector3::from(p.point) * file.units.length_to_si();
            within(
                &format!("{f}.point"),
                point.as_slice(),
                MAX_POSITION_M,
                "a coordinate",
                "m",
            )?;
            let force = p.force_n.unwrap_or([0.0; 3]);
            let moment = p.moment_n_m.unwrap_or([0.0; 3]);
            finite(&format!("{f}.force_n"), &force)?;
            within(
                &format!("{f}.force_n"),
                &force,
                MAX_POINT_LOAD,
                "a force",
                "N",
            )?;
            finite(&format!("{f}.moment_n_m"), &moment)?;
            within(
                &format!("{f}.moment_n_m"),
                &moment,
                MAX_POINT_LOAD,
                "a moment",
                "N*m",
            )?;
            Ok(PointLoad {
                point,
                force_n: Vector3::from(force),
                moment_n_m: Vector3::from(moment),
            })
        })
        .collect()
}

/// The index of the case `m` starts from.
fn start_from(m: &Merged, all: &[Merged], names: &[&str]) -> Result<Option<usize>, FieldError> {
    let Some(name) = &m.spec.start_from else {
        return Ok(None);
    };
    let path = m.path("start_from", |f| f.start_from.is_some());
    let Some(j) = names.iter().position(|n| n == name) else {
        return Err(FieldError::new(
            path,
            format!(
                "unknown load case {name:?}; the cases are {}",
                names.join(", ")
            ),
        ));
    };
    if *name == m.spec.name {
        return Err(FieldError::new(path, "a case cannot start from itself"));
    }
    if all[j].spec.start_from.is_some() {
        return Err(FieldError::new(
            path,
            format!("load case {name:?} starts from a case itself; start from a case that starts from rest (e.g. curb)"),
        ));
    }
    Ok(Some(j))
}
