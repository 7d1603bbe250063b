//! Validation: the plain-data [`ProblemFile`] becomes a typed, SI-unit [`Problem`].
//!
//! Checked once here, never again in the core: finite numbers, positive mass, an inertia
//! tensor that is symmetric positive definite, non-negative rates, orthonormal axes,
//! unique mount names, distinct vertical and crank axes, and a stiffness matrix that
//! restrains all six rigid-body motions. Suspicious but physically possible input is
//! accepted with a warning (e.g. principal moments breaking the triangle inequality, as in
//! the thesis's Table 1; unusual rate ratios; mounts implausibly far from the CG).

use super::raw::{OrientationSpec, ProblemFile, ProductsOfInertia};
use crate::error::FieldError;
use crate::geometry::{orthonormality_error, EulerSequence};
use crate::model::{
    Axes, Criteria, Engine, Mount, MountLayout, OrientationSource, Powertrain, Problem,
};
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3};

/// Largest accepted deviation from unit length / orthogonality of explicit mount axes.
pub const AXES_TOLERANCE: f64 = 1e-4;

fn finite(field: &str, values: &[f64]) -> Result<(), FieldError> {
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
pub fn validate(file: &ProblemFile) -> Result<Problem, FieldError> {
    let u = &file.units;
    let mut warnings = Vec::new();

    if file.name.trim().is_empty() {
        return Err(FieldError::new("name", "expected a non-empty name"));
    }

    // Axes.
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

    // Powertrain.
    let p = &file.powertrain;
    finite("powertrain.mass", &[p.mass])?;
    if p.mass <= 0.0 {
        return Err(FieldError::new(
            "powertrain.mass",
            format!("expected a mass > 0, found {}", p.mass),
        ));
    }
    finite("powertrain.cg", &p.cg)?;
    let i = &p.inertia;
    finite("powertrain.inertia", &[i.xx, i.yy, i.zz, i.xy, i.xz, i.yz])?;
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
    let powertrain = Powertrain {
        mass: p.mass * u.mass_to_si(),
        cg: Vector3::from(p.cg) * u.length_to_si(),
        inertia: j,
    };

    // Engine.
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
    let engine = Engine {
        cylinders: e.cylinders,
        strokes: e.strokes,
        idle_rpm: e.idle_rpm,
        reaction_torque: e.max_torque.map(|t| t * u.torque_to_si() * gear_ratio),
    };

    // Criteria.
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
        criteria.lower_limit_hz = Some(f);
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
        criteria.gravity = g;
    }

    // Mounts.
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
        let path = format!("mount[{idx}] ({:?})", m.name);
        finite(&format!("{path}.position"), &m.position)?;
        finite(&format!("{path}.stiffness"), &m.stiffness)?;
        if let Some(k) = m.stiffness.iter().find(|k| **k < 0.0) {
            return Err(FieldError::new(
                format!("{path}.stiffness"),
                format!("expected rates >= 0, found {k}"),
            ));
        }
        let (axes, source) = orientation(&path, m.orientation.as_ref(), u.angle_to_si())?;
        let rates = Vector3::from(m.stiffness) * u.stiffness_to_si();
        let position = Vector3::from(m.position) * u.length_to_si();
        let (kmin, kmax) = (rates.min(), rates.max());
        if kmax > 0.0 && (kmin <= 0.0 || kmax / kmin > 15.0) {
            warnings.push(format!(
                "{path}.stiffness: rate ratio max/min = {} is outside the usual range of rubber mounts (up to ~10)",
                if kmin > 0.0 { format!("{:.1}", kmax / kmin) } else { "inf".into() }
            ));
        }
        let dist = (position - powertrain.cg).norm();
        if dist > 3.0 {
            warnings.push(format!(
                "{path}.position is {dist:.2} m from the CG; check units.length"
            ));
        }
        mounts.push(Mount {
            name: m.name.clone(),
            position,
            rates,
            axes,
            orientation_source: source,
            note: m.note.clone(),
        });
    }
    let layout = MountLayout { mounts };

    // A layout must restrain all six rigid-body motions.
    check_restrained(&layout, &powertrain)?;

    let problem = Problem {
        name: file.name.clone(),
        description: file.description.clone(),
        source: file.clone(),
        axes: Axes {
            vertical,
            crank,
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
        finite(&format!("{field}.{}", seq.key()), &a)?;
        let rad = a.map(|x| x * angle_to_si);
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

/// Name the rigid-body motion a singular stiffness matrix leaves free.
fn check_restrained(layout: &MountLayout, pt: &Powertrain) -> Result<(), FieldError> {
    let k = layout.stiffness_matrix(&pt.cg);
    // Make rotations commensurate with translations: θ scaled by a characteristic length.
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
    let ks = t * k * t;
    let eig = SymmetricEigen::new(ks);
    let kmax = eig.eigenvalues.amax();
    if kmax <= 0.0 {
        return Err(FieldError::new(
            "mount",
            "every mount rate is zero: nothing restrains the powertrain",
        ));
    }
    let mut free = Vec::new();
    for (i, &l) in eig.eigenvalues.iter().enumerate() {
        if l <= 1e-10 * kmax {
            let v = eig.eigenvectors.column(i);
            free.push(describe_motion(
                &Vector3::new(v[0], v[1], v[2]),
                &(Vector3::new(v[3], v[4], v[5]) / len),
                &pt.cg,
            ));
        }
    }
    if free.is_empty() {
        Ok(())
    } else {
        Err(FieldError::new(
            "mount",
            format!(
                "the stiffness matrix is singular: no mount resists {}; add a mount or a rate in that direction",
                free.join(", nor ")
            ),
        ))
    }
}

/// Describe a small rigid motion `u(p) = t + ω × (p − cg)` in words.
fn describe_motion(t: &Vector3<f64>, w: &Vector3<f64>, cg: &Vector3<f64>) -> String {
    let dir = |v: &Vector3<f64>| -> String {
        let n = v.normalize();
        for (i, name) in ["x", "y", "z"].iter().enumerate() {
            if n[i].abs() > 1.0 - 1e-6 {
                return (*name).to_string();
            }
        }
        format!("({:.3}, {:.3}, {:.3})", n.x, n.y, n.z)
    };
    let tn = t.norm();
    let wn = w.norm();
    if wn * 1e-3 < 1e-9 * tn || wn < 1e-12 {
        format!("translation along {}", dir(t))
    } else {
        // Point on the instantaneous axis: u = 0 ⇒ a = cg + ω × t / |ω|².
        let a = cg + w.cross(t) / (wn * wn);
        format!(
            "rotation about an axis along {} through ({:.4}, {:.4}, {:.4}) m",
            dir(w),
            a.x,
            a.y,
            a.z
        )
    }
}
