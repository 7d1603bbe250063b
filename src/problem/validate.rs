//! Validation: the plain-data [`ProblemFile`] becomes a typed, SI-unit [`Problem`].
//!
//! Checked once here, never again in the core: finite numbers, positive mass, an inertia
//! tensor that is symmetric positive definite, non-negative rates, orthonormal axes,
//! magnitudes within the physical bounds below (checked in SI, after unit conversion, so
//! that no product the physics forms — `k·r²`, `m·g`, `k/m` — can overflow),
//! unique mount names, distinct vertical and crank axes, and a stiffness matrix that
//! restrains all six rigid-body motions. Suspicious but physically possible input is
//! accepted with a warning (e.g. principal moments breaking the triangle inequality, as in
//! the thesis's Table 1; unusual rate ratios; mounts implausibly far from the CG).

pub use super::bounds::{within, MAX_RATE_N_PER_M};
use super::rate_spec::{self, RateContext};
use super::raw::{
    ModalRatesSpec, MountKind, MountSpec, OrientationSpec, ProblemFile, ProductsOfInertia,
};
use crate::error::FieldError;
use crate::geometry::{orthonormality_error, EulerSequence};
use crate::model::{
    Axes, Criteria, Engine, ModalRates, Mount, MountLayout, OrientationSource, Powertrain, Problem,
};
use crate::units::Units;
use nalgebra::{DMatrix, Matrix3, Matrix6, SymmetricEigen, Unit, Vector3, Vector6};
use std::path::Path;

/// Largest accepted deviation from unit length / orthogonality of explicit mount axes.
pub const AXES_TOLERANCE: f64 = 1e-4;

/// Largest accepted coordinate of a position (CG, mount, frame node, force point,
/// mirror plane, design-space bound), m, in magnitude: 1 km. A powertrain is a metre or
/// two across; a kilometre is a unit mistake, and the bound keeps `k·r²` finite.
pub const MAX_POSITION_M: f64 = 1e3;
/// Smallest accepted mass (powertrain, unsprung), kg: 1 g.
pub const MIN_MASS_KG: f64 = 1e-3;
/// Largest accepted mass, kg: 1000 t.
pub const MAX_MASS_KG: f64 = 1e6;
/// Smallest accepted principal moment of inertia, kg·m²: 10⁻⁹ (1 g at 1 mm).
pub const MIN_INERTIA_KG_M2: f64 = 1e-9;
/// Largest accepted principal moment of inertia, kg·m²: 10¹² ([`MAX_MASS_KG`] at
/// [`MAX_POSITION_M`]).
pub const MAX_INERTIA_KG_M2: f64 = 1e12;
/// Largest accepted gravitational acceleration, m/s²: 1000 (about 100 g).
pub const MAX_GRAVITY_M_S2: f64 = 1e3;
/// Largest accepted torque, N·m: `engine.max_torque`, and the reaction torque
/// `max_torque × gear_ratio`: 10⁸ (the largest marine diesels make about 10⁷).
pub const MAX_TORQUE_N_M: f64 = 1e8;
/// Largest accepted idle speed, rpm: 10⁵.
pub const MAX_IDLE_RPM: f64 = 1e5;
/// Largest accepted angle (Euler angles, their design bounds and tolerances), rad, in
/// magnitude: 1000 (about 160 turns; any orientation is within ±π).
pub const MAX_ANGLE_RAD: f64 = 1e3;

/// `value` (SI) must lie in `[min, max]` (`unit`); `what` names the quantity.
pub fn in_range(
    field: &str,
    value: f64,
    (min, max): (f64, f64),
    what: &str,
    unit: &str,
) -> Result<(), FieldError> {
    if value >= min && value <= max {
        return Ok(());
    }
    Err(FieldError::new(
        field,
        format!(
            "{what} of {value:e} {unit} (after conversion to SI) is outside the accepted range {min:e} to {max:e} {unit}; check the value and its unit"
        ),
    ))
}

pub(crate) fn finite(field: &str, values: &[f64]) -> Result<(), FieldError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) if values.len() == 1 => Err(FieldError::new(
            field,
            format!("expected a finite number, found {}", values[i]),
        )),
        Some(i) => Err(FieldError::new(
            field,
            format!("expected finite numbers, found {} at index {i}", values[i]),
        )),
    }
}

/// Validate a parsed problem file and convert it to SI.
pub fn validate(file: &ProblemFile, base_dir: &Path) -> Result<Problem, FieldError> {
    let mut warnings = Vec::new();

    if file.name.trim().is_empty() {
        return Err(FieldError::new("name", "expected a non-empty name"));
    }
    let (vertical, crank) = axes(file, &mut warnings)?;
    let powertrain = powertrain(file, &mut warnings)?;
    let engine = engine(file)?;
    let criteria = criteria(file)?;
    let layout = mounts(file, &powertrain, base_dir, &mut warnings)?;

    // A layout must restrain all six rigid-body motions.
    check_restrained(&layout, &powertrain)?;

    let problem = Problem {
        name: file.name.clone(),
        description: file.description.clone(),
        units: file.units,
        axes: Axes {
            vertical,
            crank,
            forward: forward(file, &vertical)?,
            vertical_spec: file.axes.vertical.clone(),
            crank_spec: file.axes.crank.clone(),
        },
        powertrain,
        engine,
        layout,
        criteria,
        warnings,
    };
    Ok(problem)
}

/// A unit direction in vehicle axes.
type Direction = Unit<Vector3<f64>>;

/// `[axes]`: the vertical and crank directions (distinct, the crank near horizontal).
fn axes(
    file: &ProblemFile,
    warnings: &mut Vec<String>,
) -> Result<(Direction, Direction), FieldError> {
    let vertical =
        file.axes.vertical.direction().ok_or_else(|| {
            FieldError::new("axes.vertical", "expected a non-zero, finite direction")
        })?;
    let crank =
        file.axes.crank.direction().ok_or_else(|| {
            FieldError::new("axes.crank", "expected a non-zero, finite direction")
        })?;
    if vertical.cross(&crank).norm() < 1e-6 {
        return Err(FieldError::new(
            "axes.crank",
            "the crank axis is parallel to the vertical axis; a crankshaft lies (nearly) horizontal",
        ));
    }
    if vertical.dot(&crank).abs() > 0.5 {
        warnings.push(format!(
            "the crank axis is {:.1} deg from horizontal; check axes.crank",
            90.0 - vertical.dot(&crank).abs().acos().to_degrees()
        ));
    }
    Ok((vertical, crank))
}

/// `[axes] forward`: horizontal to within [`AXES_TOLERANCE`] (then made exactly so).
fn forward(file: &ProblemFile, vertical: &Direction) -> Result<Option<Direction>, FieldError> {
    let Some(spec) = &file.axes.forward else {
        return Ok(None);
    };
    let f = spec
        .direction()
        .ok_or_else(|| FieldError::new("axes.forward", "expected a non-zero, finite direction"))?;
    let c = f.dot(vertical);
    if c.abs() > AXES_TOLERANCE {
        return Err(FieldError::new(
            "axes.forward",
            format!(
                "expected a horizontal direction (normal to axes.vertical to within {AXES_TOLERANCE:e}), found cos = {c:.6}"
            ),
        ));
    }
    Ok(Some(Unit::new_normalize(
        f.into_inner() - vertical.into_inner() * c,
    )))
}

/// `[powertrain]`: mass, CG and the inertia tensor (symmetric positive definite) in SI.
fn powertrain(file: &ProblemFile, warnings: &mut Vec<String>) -> Result<Powertrain, FieldError> {
    let u = &file.units;
    let p = &file.powertrain;
    finite("powertrain.mass", &[p.mass])?;
    if p.mass <= 0.0 {
        return Err(FieldError::new(
            "powertrain.mass",
            format!("expected a mass > 0, found {}", p.mass),
        ));
    }
    finite("powertrain.cg", &p.cg)?;
    let mass = p.mass * u.mass_to_si();
    in_range(
        "powertrain.mass",
        mass,
        (MIN_MASS_KG, MAX_MASS_KG),
        "a mass",
        "kg",
    )?;
    let cg = Vector3::from(p.cg) * u.length_to_si();
    within(
        "powertrain.cg",
        cg.as_slice(),
        MAX_POSITION_M,
        "a coordinate",
        "m",
    )?;
    let i = &p.inertia;
    for (key, v) in [
        ("xx", i.xx),
        ("yy", i.yy),
        ("zz", i.zz),
        ("xy", i.xy),
        ("xz", i.xz),
        ("yz", i.yz),
    ] {
        finite(&format!("powertrain.inertia.{key}"), &[v])?;
    }
    let s = match p.products_of_inertia {
        ProductsOfInertia::Integral => -1.0,
        ProductsOfInertia::Tensor => 1.0,
    };
    let j = Matrix3::new(
        i.xx,
        s * i.xy,
        s * i.xz,
        s * i.xy,
        i.yy,
        s * i.yz,
        s * i.xz,
        s * i.yz,
        i.zz,
    ) * u.inertia_to_si();
    if let Some(k) = j
        .iter()
        .position(|v| v.is_nan() || v.abs() > MAX_INERTIA_KG_M2)
    {
        return Err(FieldError::new(
            "powertrain.inertia",
            format!(
                "an inertia entry of {:e} kg*m^2 (after conversion to SI) is beyond the limit of {MAX_INERTIA_KG_M2:e} kg*m^2; check the values and units.inertia",
                j[k]
            ),
        ));
    }
    let principal = SymmetricEigen::new(j).eigenvalues;
    let (pmin, pmax) = (principal.min(), principal.max());
    if pmin <= 0.0 || j.cholesky().is_none() {
        return Err(FieldError::new(
            "powertrain.inertia",
            format!(
                "the inertia tensor is not positive definite (principal moments {:.4e}, {:.4e}, {:.4e} kg*m^2); \
                 check the values and `products_of_inertia` (\"integral\" means Ixy = ∫xy dm)",
                principal[0], principal[1], principal[2]
            ),
        ));
    }
    if pmin < MIN_INERTIA_KG_M2 {
        return Err(FieldError::new(
            "powertrain.inertia",
            format!(
                "the smallest principal moment, {pmin:e} kg*m^2 (after conversion to SI), is below the limit of {MIN_INERTIA_KG_M2:e} kg*m^2; check the values and units.inertia"
            ),
        ));
    }
    let sum = principal.sum();
    if pmax > sum - pmax {
        let mut pm: Vec<f64> = principal.iter().copied().collect();
        pm.sort_by(f64::total_cmp);
        warnings.push(format!(
            "powertrain.inertia: the principal moments ({:.2}, {:.2}, {:.2} kg*m^2) break the triangle \
             inequality (largest > sum of the other two), which no real body can have; analysed as given",
            pm[0], pm[1], pm[2]
        ));
    }
    Ok(Powertrain {
        mass,
        cg,
        inertia: j,
    })
}

/// `[engine]`: firing data and the torque-reaction case.
fn engine(file: &ProblemFile) -> Result<Engine, FieldError> {
    let u = &file.units;
    let e = &file.engine;
    if e.cylinders == 0 {
        return Err(FieldError::new(
            "engine.cylinders",
            "expected at least 1 cylinder",
        ));
    }
    if e.strokes != 2 && e.strokes != 4 {
        return Err(FieldError::new(
            "engine.strokes",
            format!("expected 2 or 4, found {}", e.strokes),
        ));
    }
    finite("engine.idle_rpm", &[e.idle_rpm])?;
    if e.idle_rpm <= 0.0 {
        return Err(FieldError::new(
            "engine.idle_rpm",
            format!("expected a speed > 0 rpm, found {}", e.idle_rpm),
        ));
    }
    within(
        "engine.idle_rpm",
        &[e.idle_rpm],
        MAX_IDLE_RPM,
        "a speed",
        "rpm",
    )?;
    if let Some(t) = e.max_torque {
        finite("engine.max_torque", &[t])?;
        if t <= 0.0 {
            return Err(FieldError::new(
                "engine.max_torque",
                format!("expected a torque > 0, found {t}"),
            ));
        }
    }
    let gear_ratio = e.gear_ratio.unwrap_or(1.0);
    finite("engine.gear_ratio", &[gear_ratio])?;
    if gear_ratio <= 0.0 {
        return Err(FieldError::new(
            "engine.gear_ratio",
            format!("expected a ratio > 0, found {gear_ratio}"),
        ));
    }
    if e.gear_ratio.is_some() && e.max_torque.is_none() {
        return Err(FieldError::new(
            "engine.gear_ratio",
            "given without engine.max_torque, which it multiplies",
        ));
    }
    if let Some(t) = e.max_torque {
        let t = t * u.torque_to_si();
        within("engine.max_torque", &[t], MAX_TORQUE_N_M, "a torque", "N*m")?;
        let key = if e.gear_ratio.is_some() {
            "engine.gear_ratio"
        } else {
            "engine.max_torque"
        };
        within(
            key,
            &[t * gear_ratio],
            MAX_TORQUE_N_M,
            "a reaction torque (max_torque x gear_ratio)",
            "N*m",
        )?;
    }
    Ok(Engine {
        cylinders: e.cylinders,
        strokes: e.strokes,
        idle_rpm: e.idle_rpm,
        reaction_torque: e.max_torque.map(|t| t * u.torque_to_si() * gear_ratio),
    })
}

/// `[criteria]`: the verdict thresholds, defaults for what is not given.
fn criteria(file: &ProblemFile) -> Result<Criteria, FieldError> {
    let c = file.criteria.unwrap_or_default();
    let mut criteria = Criteria::default();
    if let Some(f) = c.upper_limit_factor {
        finite("criteria.upper_limit_factor", &[f])?;
        if f <= 0.0 {
            return Err(FieldError::new(
                "criteria.upper_limit_factor",
                format!("expected a factor > 0, found {f}"),
            ));
        }
        criteria.upper_limit_factor = f;
    }
    if let Some(f) = c.lower_limit_hz {
        finite("criteria.lower_limit_hz", &[f])?;
        if f < 0.0 {
            return Err(FieldError::new(
                "criteria.lower_limit_hz",
                format!("expected a frequency >= 0 Hz, found {f}"),
            ));
        }
        criteria.lower_limit_hz = f;
    }
    if let Some(f) = c.min_separation_hz {
        finite("criteria.min_separation_hz", &[f])?;
        if f < 0.0 {
            return Err(FieldError::new(
                "criteria.min_separation_hz",
                format!("expected a separation >= 0 Hz, found {f}"),
            ));
        }
        criteria.min_separation_hz = f;
    }
    if let Some(g) = c.gravity {
        finite("criteria.gravity", &[g])?;
        if g <= 0.0 {
            return Err(FieldError::new(
                "criteria.gravity",
                format!("expected an acceleration > 0 m/s^2, found {g}"),
            ));
        }
        within(
            "criteria.gravity",
            &[g],
            MAX_GRAVITY_M_S2,
            "an acceleration",
            "m/s^2",
        )?;
        criteria.gravity = g;
    }
    criteria.modal_rates = match (c.modal_rates, c.modal_frequency_hz) {
        (None | Some(ModalRatesSpec::Static), None) => ModalRates::Static,
        (Some(ModalRatesSpec::AtMode), None) => ModalRates::AtMode,
        (Some(ModalRatesSpec::AtFrequency), Some(f)) => {
            finite("criteria.modal_frequency_hz", &[f])?;
            in_range(
                "criteria.modal_frequency_hz",
                f,
                (1e-3, 1e5),
                "a frequency",
                "Hz",
            )?;
            ModalRates::AtFrequency(f)
        }
        (Some(ModalRatesSpec::AtFrequency), None) => {
            return Err(FieldError::new(
                "criteria.modal_frequency_hz",
                "missing: modal_rates = \"at_frequency\" needs the frequency, Hz",
            ))
        }
        (_, Some(_)) => {
            return Err(FieldError::new(
                "criteria.modal_frequency_hz",
                "only modal_rates = \"at_frequency\" takes a frequency",
            ))
        }
    };
    Ok(criteria)
}

/// `[[mount]]`: names, positions, rates and orientations in SI.
fn mounts(
    file: &ProblemFile,
    powertrain: &Powertrain,
    base_dir: &Path,
    warnings: &mut Vec<String>,
) -> Result<MountLayout, FieldError> {
    let u = &file.units;
    if file.mounts.is_empty() {
        return Err(FieldError::new(
            "mount",
            "expected at least one [[mount]] (three are needed to restrain a rigid body)",
        ));
    }
    let mut mounts = Vec::with_capacity(file.mounts.len());
    for (idx, m) in file.mounts.iter().enumerate() {
        let path = format!("mount[{idx}]");
        if m.name.trim().is_empty() {
            return Err(FieldError::new(
                format!("{path}.name"),
                "expected a non-empty name",
            ));
        }
        if let Some(first) = file.mounts[..idx].iter().position(|o| o.name == m.name) {
            return Err(FieldError::new(
                format!("{path}.name"),
                format!("duplicate mount name {:?} (also mount[{first}])", m.name),
            ));
        }
        let path = format!("mount[{idx}]");
        let who = format!("mount {:?}", m.name);
        let rod = m.kind == MountKind::Rod;
        finite(&format!("{path}.position"), &m.position)?;
        let position = Vector3::from(m.position) * u.length_to_si();
        within(
            &format!("{path}.position"),
            position.as_slice(),
            MAX_POSITION_M,
            "a coordinate",
            "m",
        )?;
        let (rates, axes, source, body_point) = if rod {
            rod_geometry(&path, m, position, u)?
        } else {
            let (rates, axes, source) = mount_springs(&path, &who, m, u, warnings)?;
            (rates, axes, source, None)
        };
        let dist = (position - powertrain.cg).norm();
        if dist > 3.0 {
            warnings.push(format!(
                "{path}.position ({who}) is {dist:.2} m from the CG; check units.length"
            ));
        }
        let cx = RateContext {
            path: &path,
            units: u,
            base_dir,
            rod,
        };
        let rate = rate_spec::rate_model(&cx, m.rate_model.as_ref(), rates, warnings)?;
        mounts.push(Mount {
            name: m.name.clone(),
            position,
            rate,
            axes,
            orientation_source: source,
            body_point,
            note: m.note.clone(),
            part: m.part.clone(),
            rate_tolerance: rate_tolerance(&path, m.rate_tolerance)?,
        });
    }
    Ok(MountLayout { mounts })
}

/// A three-spring mount's static rates (SI), axes and orientation source.
fn mount_springs(
    path: &str,
    who: &str,
    m: &MountSpec,
    u: &Units,
    warnings: &mut Vec<String>,
) -> Result<(Vector3<f64>, Matrix3<f64>, OrientationSource), FieldError> {
    for (key, given) in [
        ("axial_stiffness", m.axial_stiffness.is_some()),
        ("body_point", m.body_point.is_some()),
    ] {
        if given {
            return Err(FieldError::new(
                format!("{path}.{key}"),
                "only a rod (kind = \"rod\") takes this key; a mount takes stiffness = [ku, kv, kw]",
            ));
        }
    }
    let stiffness = m.stiffness.ok_or_else(|| {
        FieldError::new(
            format!("{path}.stiffness"),
            "missing: expected the static rates [ku, kv, kw] in units.stiffness",
        )
    })?;
    finite(&format!("{path}.stiffness"), &stiffness)?;
    if let Some(k) = stiffness.iter().find(|k| **k < 0.0) {
        return Err(FieldError::new(
            format!("{path}.stiffness"),
            format!("{who}: expected rates >= 0, found {k}"),
        ));
    }
    let (axes, source) = orientation(path, m.orientation.as_ref(), u.angle_to_si())?;
    let rates = Vector3::from(stiffness) * u.stiffness_to_si();
    within(
        &format!("{path}.stiffness"),
        rates.as_slice(),
        MAX_RATE_N_PER_M,
        "a rate",
        "N/m",
    )?;
    let (kmin, kmax) = (rates.min(), rates.max());
    if kmax > 0.0 && (kmin <= 0.0 || kmax / kmin > 15.0) {
        warnings.push(if kmin > 0.0 {
            format!(
                "{path}.stiffness ({who}): rate ratio max/min = {:.1} is outside the usual range of rubber mounts (up to ~10)",
                kmax / kmin
            )
        } else {
            format!(
                "{path}.stiffness ({who}): a direction has no rate (max/min unbounded), outside the usual range of rubber mounts (up to ~10)"
            )
        });
    }
    Ok((rates, axes, source))
}

/// A rod's static rates `[k_axial, 0, 0]` (SI), its axes (u from the powertrain end to
/// the body end; v, w completing a right-handed frame, v normal to u and to the vehicle
/// axis least aligned with u) and its body point.
#[allow(clippy::type_complexity)]
fn rod_geometry(
    path: &str,
    m: &MountSpec,
    position: Vector3<f64>,
    u: &Units,
) -> Result<
    (
        Vector3<f64>,
        Matrix3<f64>,
        OrientationSource,
        Option<Vector3<f64>>,
    ),
    FieldError,
> {
    for (key, given, why) in [
        (
            "stiffness",
            m.stiffness.is_some(),
            "a rod takes axial_stiffness (its one rate)",
        ),
        (
            "orientation",
            m.orientation.is_some(),
            "a rod's axis runs from position to body_point",
        ),
    ] {
        if given {
            return Err(FieldError::new(format!("{path}.{key}"), why));
        }
    }
    let k = m.axial_stiffness.ok_or_else(|| {
        FieldError::new(
            format!("{path}.axial_stiffness"),
            "missing: a rod needs its static axial rate in units.stiffness",
        )
    })?;
    finite(&format!("{path}.axial_stiffness"), &[k])?;
    if k <= 0.0 {
        return Err(FieldError::new(
            format!("{path}.axial_stiffness"),
            format!("expected an axial rate > 0, found {k}"),
        ));
    }
    let k = k * u.stiffness_to_si();
    within(
        &format!("{path}.axial_stiffness"),
        &[k],
        MAX_RATE_N_PER_M,
        "a rate",
        "N/m",
    )?;
    let field = format!("{path}.body_point");
    let b = m
        .body_point
        .ok_or_else(|| FieldError::new(&field, "missing: a rod needs its body end [x, y, z]"))?;
    finite(&field, &b)?;
    let body = Vector3::from(b) * u.length_to_si();
    within(&field, body.as_slice(), MAX_POSITION_M, "a coordinate", "m")?;
    let axis = body - position;
    let len = axis.norm();
    if len < 1e-6 * (1.0 + position.norm()) {
        return Err(FieldError::new(
            field,
            format!("a rod of zero length: body_point equals position ({len:e} m apart)"),
        ));
    }
    let e = axis / len;
    let least = (0..3)
        .min_by(|&i, &j| e[i].abs().total_cmp(&e[j].abs()))
        .unwrap_or(0);
    let v = Vector3::ith(least, 1.0).cross(&e).normalize();
    let w = e.cross(&v);
    let axes = Matrix3::from_columns(&[e, v, w]);
    Ok((
        Vector3::new(k, 0.0, 0.0),
        axes,
        OrientationSource::Axes,
        Some(body),
    ))
}

/// Largest rate tolerance of a part (`[[mount]] rate_tolerance`, a catalogue's `tol_*`),
/// as a fraction of its rate: 1 (±100 %).
pub const MAX_RATE_TOLERANCE: f64 = 1.0;

/// `[[mount]] rate_tolerance` (mount key path `path`): three fractions in `[0, 1]`.
fn rate_tolerance(path: &str, t: Option<[f64; 3]>) -> Result<Option<[f64; 3]>, FieldError> {
    let Some(t) = t else { return Ok(None) };
    let field = format!("{path}.rate_tolerance");
    if let Some(x) = t
        .iter()
        .find(|x| !(x.is_finite() && (0.0..=MAX_RATE_TOLERANCE).contains(*x)))
    {
        return Err(FieldError::new(
            field,
            format!("expected fractions from 0 to {MAX_RATE_TOLERANCE} (0.1 = ±10 %), found {x}"),
        ));
    }
    Ok(Some(t))
}

fn orientation(
    path: &str,
    spec: Option<&OrientationSpec>,
    angle_to_si: f64,
) -> Result<(Matrix3<f64>, OrientationSource), FieldError> {
    let field = format!("{path}.orientation");
    let Some(o) = spec else {
        return Ok((Matrix3::identity(), OrientationSource::Default));
    };
    let eulers = [
        (EulerSequence::EulerZxz, o.euler_zxz),
        (EulerSequence::EulerZyx, o.euler_zyx),
        (EulerSequence::EulerXyz, o.euler_xyz),
    ];
    let given: Vec<_> = eulers.iter().filter(|(_, a)| a.is_some()).collect();
    let has_axes = o.u.is_some() || o.v.is_some();
    if given.len() + usize::from(has_axes) != 1 {
        return Err(FieldError::new(
            field,
            "expected exactly one of euler_zxz, euler_zyx, euler_xyz, or the pair u and v",
        ));
    }
    if let Some((seq, Some(a))) = given.first().map(|g| **g) {
        let key = format!("{field}.{}", seq.key());
        finite(&key, &a)?;
        let rad = a.map(|x| x * angle_to_si);
        within(&key, &rad, MAX_ANGLE_RAD, "an angle", "rad")?;
        return Ok((seq.matrix(rad), OrientationSource::Euler(seq, rad)));
    }
    let (Some(uu), Some(vv)) = (o.u, o.v) else {
        return Err(FieldError::new(
            field,
            "explicit axes need both u and v (w = u × v)",
        ));
    };
    finite(&format!("{field}.u"), &uu)?;
    finite(&format!("{field}.v"), &vv)?;
    let (u, v) = (Vector3::from(uu), Vector3::from(vv));
    let (nu, nv, uv) = (u.norm(), v.norm(), u.dot(&v));
    if (nu - 1.0).abs() > AXES_TOLERANCE
        || (nv - 1.0).abs() > AXES_TOLERANCE
        || uv.abs() > AXES_TOLERANCE
    {
        return Err(FieldError::new(
            field,
            format!(
                "u and v must be orthonormal to within {AXES_TOLERANCE:e}: |u| = {nu:.6}, |v| = {nv:.6}, u·v = {uv:.6}"
            ),
        ));
    }
    // Remove the residual (≤ tolerance) by Gram–Schmidt so R is an exact rotation.
    let u = u.normalize();
    let v = (v - u * u.dot(&v)).normalize();
    let w = u.cross(&v);
    let r = Matrix3::from_columns(&[u, v, w]);
    debug_assert!(orthonormality_error(&r) < 1e-12);
    Ok((r, OrientationSource::Axes))
}

/// Name the rigid-body motions a singular stiffness matrix leaves free.
///
/// The null space of `K` (with rotations scaled by a characteristic length so both kinds
/// of motion compare) is split into pure translations (null vectors with no rotation,
/// described along coordinate axes where possible) and the remaining rotations, each
/// described by its axis through the point nearest the CG.
fn check_restrained(layout: &MountLayout, pt: &Powertrain) -> Result<(), FieldError> {
    let k = layout.stiffness_matrix(&pt.cg);
    let len = {
        let s: f64 = layout
            .mounts
            .iter()
            .map(|m| (m.position - pt.cg).norm_squared())
            .sum();
        (s / layout.mounts.len() as f64).sqrt().max(1e-3)
    };
    let mut t = Matrix6::identity();
    for i in 3..6 {
        t[(i, i)] = 1.0 / len;
    }
    let eig = SymmetricEigen::new(t * k * t);
    let kmax = eig.eigenvalues.amax();
    if kmax <= 0.0 {
        return Err(FieldError::new(
            "mount",
            "every mount rate is zero: nothing restrains the powertrain",
        ));
    }
    let null: Vec<Vector6<f64>> = (0..6)
        .filter(|&i| eig.eigenvalues[i] <= 1e-10 * kmax)
        .map(|i| eig.eigenvectors.column(i).into_owned())
        .collect();
    if null.is_empty() {
        return Ok(());
    }
    // Rotational parts of the null basis: R (3 × r). Its right null space gives the pure
    // translations; its row space the rotations.
    // Rotational parts of the null basis form R (3 × r); the eigenvectors of RᵀR with zero
    // eigenvalue combine the null basis into pure translations, the others into rotations.
    let r = null.len();
    let rot = DMatrix::from_fn(3, r, |i, j| null[j][3 + i]);
    let gram = SymmetricEigen::new(rot.transpose() * &rot);
    let mut translations: Vec<Vector3<f64>> = Vec::new();
    let mut rotations: Vec<Vector6<f64>> = Vec::new();
    for c in 0..r {
        let mut n = Vector6::zeros();
        for (j, nj) in null.iter().enumerate() {
            n += nj * gram.eigenvectors[(j, c)];
        }
        if gram.eigenvalues[c] <= 1e-12 {
            translations.push(Vector3::new(n[0], n[1], n[2]));
        } else {
            rotations.push(n);
        }
    }
    let translations = axis_aligned_basis(&translations);
    let mut free: Vec<String> = translations
        .iter()
        .map(|d| format!("translation along {}", direction_name(d)))
        .collect();
    for n in rotations {
        let w = Vector3::new(n[3], n[4], n[5]) / len;
        let mut tr = Vector3::new(n[0], n[1], n[2]);
        // Free translations may be added at will: remove them, and the screw component.
        for d in &translations {
            tr -= d * d.dot(&tr);
        }
        let wn = w.normalize();
        tr -= wn * wn.dot(&tr);
        let a = pt.cg + w.cross(&tr) / w.norm_squared();
        free.push(format!(
            "rotation about an axis along {} through ({:.4}, {:.4}, {:.4}) m",
            direction_name(&w),
            a.x,
            a.y,
            a.z
        ));
    }
    Err(FieldError::new(
        "mount",
        format!(
            "the stiffness matrix is singular: no mount resists {}; add a mount or a rate in that direction",
            free.join(", nor ")
        ),
    ))
}

/// An orthonormal basis of the span of `vs`, preferring coordinate axes that lie in it.
fn axis_aligned_basis(vs: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut span: Vec<Vector3<f64>> = Vec::new();
    for v in vs {
        let mut w = *v;
        for b in &span {
            w -= b * b.dot(&w);
        }
        if w.norm() > 1e-9 {
            span.push(w.normalize());
        }
    }
    let mut out: Vec<Vector3<f64>> = Vec::new();
    for i in 0..3 {
        let e = Vector3::ith(i, 1.0);
        let proj: Vector3<f64> = span.iter().map(|b| b * b.dot(&e)).sum();
        if (proj.norm() - 1.0).abs() < 1e-6 && out.len() < span.len() {
            out.push(e);
        }
    }
    for b in &span {
        if out.len() >= span.len() {
            break;
        }
        let mut w = *b;
        for o in &out {
            w -= o * o.dot(&w);
        }
        if w.norm() > 1e-6 {
            out.push(w.normalize());
        }
    }
    out
}

fn direction_name(v: &Vector3<f64>) -> String {
    let n = v.normalize();
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        if n[i].abs() > 1.0 - 1e-6 {
            return (*name).to_string();
        }
    }
    // Sign convention: first non-zero component positive.
    let n = if n.iter().find(|c| c.abs() > 1e-9).copied().unwrap_or(1.0) < 0.0 {
        -n
    } else {
        n
    };
    let c = |x: f64| if x.abs() < 5e-4 { 0.0 } else { x }; // no printed "-0.000"
    format!("({:.3}, {:.3}, {:.3})", c(n.x), c(n.y), c(n.z))
}
