//! The design space of `mountopt optimize`: which mount parameters are free, their
//! bounds, and the map from normalised coordinates `u ∈ [0, 1]ⁿ` to a [`MountLayout`].
//!
//! - Rates: bounds absolute (`min`/`max`) or as `factor` of nominal; mapped on a log
//!   scale by default (`k = lo·(hi/lo)^u`: equal steps are equal ratios, as rubber rates
//!   are specified), or linear. A rate variable is a direction's static rate and scales
//!   that direction's whole rate curve (`mount_rate`).
//! - Angles: the three Euler angles of the mount's own sequence (Z-X-Z when the mount was
//!   given by axes), bounds absolute or `delta` (±) around nominal; linear.
//! - Position: a box (`min`/`max`) or `delta` (±) per axis around nominal; linear.
//! - Catalogue: one discrete variable picks part `⌊u·n⌋` (clamped) of a supplier CSV.
//! - Mirror pairs: the mirrored mount copies its source's rate model, and its position and
//!   axes are reflected about the plane `n·x = d`: `x' = x − 2(n·x − d) n`, and its
//!   spring set is the mirror image, global stiffness `G' = S G S` with `S = I − 2 n nᵀ`.
//!   The reflected axes `S R` are a left-handed frame; reversing the local u axis makes
//!   them a proper rotation without changing the springs: `R' = S R F`,
//!   `F = diag(−1, 1, 1)`, so `R' diag(k) R'ᵀ = S R diag(k) Rᵀ S`. For a plane normal to
//!   x, `F = S` and `R' = S R S`. (`S R S` for any other normal would be wrong: it gives
//!   `S R (S D S) Rᵀ S`, and `S D S ≠ D` unless `n` is a coordinate axis.)
//!   It has no variables of its own.
//! - A component whose lower and upper bounds coincide is fixed (no variable).
//!
//! All values are SI once validated. Decoding is allocation-free.

use crate::error::FieldError;
use crate::geometry::EulerSequence;
use crate::model::{Mount, MountLayout, Problem};
use crate::problem::input::read_bytes;
use crate::problem::raw_optimize::{BoundsSpec, MirrorSpec, MountDesignSpec, OptimizeSpec, Scale};
use crate::problem::validate::{within, MAX_ANGLE_RAD, MAX_POSITION_M, MAX_RATE_N_PER_M};
use crate::units::Units;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use std::collections::HashMap;
use std::path::Path;

/// Largest number of parts in a supplier catalogue: 100 000 (a part variable picks one
/// by index; the file is also bounded in bytes, see [`crate::problem::input`]).
pub const MAX_CATALOGUE_PARTS: usize = 100_000;
/// Largest rate tolerance of a catalogue part, as a fraction of its rate: 1 (±100 %;
/// beyond it a sampled rate would change sign).
pub const MAX_PART_TOLERANCE: f64 = crate::problem::validate::MAX_RATE_TOLERANCE;
/// Smallest lower bound of a rate on a log scale, N/m: 10⁻⁶ (`lo·(hi/lo)^u` must not
/// overflow; a micro-newton per metre is no rate at all).
pub const MIN_LOG_RATE_N_PER_M: f64 = 1e-6;

/// Which parameter a design variable sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// Rate along local axis 0, 1, 2 (u, v, w), N/m.
    Rate(usize),
    /// Euler angle 0, 1, 2 of the mount's sequence, rad.
    Angle(usize),
    /// Position component 0, 1, 2 (x, y, z), m.
    Position(usize),
    /// Catalogue part index.
    Part,
}

/// One design variable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variable {
    /// Index of the mount in the layout.
    pub mount: usize,
    /// What it sets.
    pub param: Param,
    /// Lower bound, SI (parts: 0).
    pub lo: f64,
    /// Upper bound, SI (parts: number of parts).
    pub hi: f64,
    /// Mapping from the unit interval.
    #[serde(skip)]
    pub scale: Scale,
    /// Human-readable name, e.g. `front.kv`.
    pub label: String,
}

impl Variable {
    /// The parameter value for normalised coordinate `u` (clamped to [0, 1]).
    #[inline]
    pub fn value(&self, u: f64) -> f64 {
        let u = if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.5
        };
        match self.scale {
            Scale::Linear => self.lo + u * (self.hi - self.lo),
            Scale::Log => self.lo * (self.hi / self.lo).powf(u),
        }
    }

    /// The normalised coordinate of value `v` (clamped to [0, 1]).
    pub fn coordinate(&self, v: f64) -> f64 {
        if self.hi == self.lo {
            return 0.5;
        }
        let u = match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log => (v / self.lo).ln() / (self.hi / self.lo).ln(),
        };
        u.clamp(0.0, 1.0)
    }
}

/// One part of a supplier catalogue.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Part {
    /// Part number.
    pub part: String,
    /// Rates `[ku, kv, kw]`, N/m.
    pub rates: [f64; 3],
    /// Rate tolerances as fractions (e.g. 0.1 for ±10 %), if the catalogue gives them.
    pub tolerance: Option<[f64; 3]>,
}

/// A supplier catalogue.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Catalogue {
    /// Where it was read from.
    pub path: String,
    /// Its parts, in file order.
    pub parts: Vec<Part>,
}

/// A rate-ratio limit `lo ≤ k_a / k_b ≤ hi` inside one mount.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RatioLimit {
    /// Mount index.
    pub mount: usize,
    /// Numerator axis.
    pub a: usize,
    /// Denominator axis.
    pub b: usize,
    /// Bounds.
    pub lo: f64,
    /// Bounds.
    pub hi: f64,
}

/// A validated mirror pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Mirror {
    /// The mirrored mount.
    pub mount: usize,
    /// Its source.
    pub source: usize,
    /// Unit normal of the plane.
    pub normal: Vector3<f64>,
    /// Plane offset along the normal, m.
    pub offset: f64,
    /// `S = I − 2 n nᵀ`.
    pub reflection: Matrix3<f64>,
}

impl Mirror {
    /// Reflect a point.
    #[inline]
    pub fn point(&self, x: &Vector3<f64>) -> Vector3<f64> {
        x - self.normal * (2.0 * (self.normal.dot(x) - self.offset))
    }
    /// Mirror a mount's axes: `S R F` with `F = diag(−1, 1, 1)` (the reflected frame with
    /// its u axis reversed, a proper rotation; equal to `S R S` for a plane normal to x).
    #[inline]
    pub fn axes(&self, r: &Matrix3<f64>) -> Matrix3<f64> {
        let mut out = self.reflection * r;
        for i in 0..3 {
            out[(i, 0)] = -out[(i, 0)];
        }
        out
    }
}

/// The validated design space.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpace {
    /// The variables, in order of the normalised vector.
    pub variables: Vec<Variable>,
    /// The nominal layout (from `[[mount]]`, with mirrors applied).
    pub nominal: MountLayout,
    /// Each mount's Euler sequence and nominal angles, rad.
    pub angles: Vec<(EulerSequence, [f64; 3])>,
    /// Whether any angle of a mount is free.
    pub angles_free: Vec<bool>,
    /// For each mount and Euler angle, the index of its variable, if free.
    pub angle_vars: Vec<[Option<usize>; 3]>,
    /// Catalogue per mount, if it picks a part.
    pub catalogues: Vec<Option<Catalogue>>,
    /// Mirror pairs.
    pub mirrors: Vec<Mirror>,
    /// Rate-ratio limits.
    pub ratio_limits: Vec<RatioLimit>,
}

const AXIS: [&str; 3] = ["x", "y", "z"];
const RATE: [&str; 3] = ["ku", "kv", "kw"];

fn bounds3(
    field: &str,
    spec: &BoundsSpec,
    nominal: [f64; 3],
    to_si: f64,
    allow_factor: bool,
) -> Result<[(f64, f64); 3], FieldError> {
    let forms = [
        spec.min.is_some() || spec.max.is_some(),
        spec.factor.is_some(),
        spec.delta.is_some(),
    ];
    if forms.iter().filter(|f| **f).count() != 1 {
        return Err(FieldError::new(
            field,
            if allow_factor {
                "expected exactly one of `min` and `max` (together), `factor = [lo, hi]`, or `delta`"
            } else {
                "expected exactly one of `min` and `max` (together), or `delta`"
            },
        ));
    }
    let mut out = [(0.0, 0.0); 3];
    if let Some(f) = spec.factor {
        if !allow_factor {
            return Err(FieldError::new(field, "`factor` applies to rates only"));
        }
        if !(f[0].is_finite() && f[1].is_finite()) || f[0] < 0.0 || f[0] > f[1] {
            return Err(FieldError::new(
                format!("{field}.factor"),
                format!("expected 0 <= lo <= hi, found [{}, {}]", f[0], f[1]),
            ));
        }
        for a in 0..3 {
            out[a] = (nominal[a] * f[0], nominal[a] * f[1]);
        }
    } else if let Some(d) = spec.delta {
        let d = d.get();
        for a in 0..3 {
            if !d[a].is_finite() || d[a] < 0.0 {
                return Err(FieldError::new(
                    format!("{field}.delta"),
                    format!("expected finite deltas >= 0, found {}", d[a]),
                ));
            }
            out[a] = (nominal[a] - d[a] * to_si, nominal[a] + d[a] * to_si);
        }
    } else {
        let (Some(lo), Some(hi)) = (spec.min, spec.max) else {
            return Err(FieldError::new(
                field,
                "`min` and `max` must be given together",
            ));
        };
        let (lo, hi) = (lo.get(), hi.get());
        for a in 0..3 {
            if !(lo[a].is_finite() && hi[a].is_finite()) || lo[a] > hi[a] {
                return Err(FieldError::new(
                    field,
                    format!(
                        "expected min <= max for component {a}, found min {} > max {}",
                        lo[a], hi[a]
                    ),
                ));
            }
            out[a] = (lo[a] * to_si, hi[a] * to_si);
        }
    }
    Ok(out)
}

/// Read a supplier catalogue: header `part,ku,kv,kw` with optional `tol_ku,tol_kv,tol_kw`
/// (fractions, e.g. 0.1); rates in the problem's stiffness unit.
///
/// The file is read with the input bound ([`read_bytes`]) and may hold at most
/// [`MAX_CATALOGUE_PARTS`] parts. Errors never quote a file whose header is not a
/// catalogue's (the path may name any file).
pub fn read_catalogue(path: &Path, stiffness_to_si: f64) -> Result<Catalogue, String> {
    let shown = path.display().to_string();
    let bytes = read_bytes(path).map_err(|e| format!("cannot read catalogue `{shown}`: {e}"))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes.as_slice());
    let not_a_catalogue = || {
        format!(
            "catalogue `{shown}`: the first line is not a catalogue header: expected the columns part, ku, kv, kw (optional tol_ku, tol_kv, tol_kw)"
        )
    };
    let headers = rdr.headers().map_err(|_| not_a_catalogue())?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let (Some(cp), Some(cu), Some(cv), Some(cw)) = (col("part"), col("ku"), col("kv"), col("kw"))
    else {
        return Err(not_a_catalogue());
    };
    let tol = [col("tol_ku"), col("tol_kv"), col("tol_kw")];
    if tol.iter().any(Option::is_some) && !tol.iter().all(Option::is_some) {
        return Err(format!(
            "catalogue `{shown}`: give all three tolerance columns tol_ku, tol_kv, tol_kw, or none"
        ));
    }
    let mut parts: Vec<Part> = Vec::new();
    let mut lines: HashMap<String, usize> = HashMap::new();
    for (i, rec) in rdr.records().enumerate() {
        // The file's own line number (comment lines count); the csv error carries its own.
        let rec = rec.map_err(|e| format!("catalogue `{shown}`: {e}"))?;
        let line = rec.position().map_or(i as u64 + 2, |p| p.line()) as usize;
        if parts.len() == MAX_CATALOGUE_PARTS {
            return Err(format!(
                "catalogue `{shown}`, line {line}: more than {MAX_CATALOGUE_PARTS} parts (the limit of a catalogue)"
            ));
        }
        // A cell as a number, times `to_si`, in [0, max] (`unit`, SI).
        let num = |c: usize, name: &str, to_si: f64, max: f64, unit: &str| -> Result<f64, String> {
            let t = rec.get(c).unwrap_or("");
            let v: f64 = t.parse().map_err(|_| {
                let t: String = t.chars().take(40).collect();
                format!("catalogue `{shown}`, line {line}, column `{name}`: expected a number, found {t:?}")
            })?;
            let si = v * to_si;
            if !(0.0..=max).contains(&si) {
                let t: String = t.chars().take(40).collect();
                return Err(format!(
                    "catalogue `{shown}`, line {line}, column `{name}`: expected a value >= 0 and at most {max:e}{unit} after conversion to SI, found {t}"
                ));
            }
            Ok(si)
        };
        let part = rec.get(cp).unwrap_or("").to_string();
        if part.is_empty() {
            return Err(format!(
                "catalogue `{shown}`, line {line}: empty part number"
            ));
        }
        // The supplier sheet names parts by number: it must be unambiguous.
        if let Some(k) = lines.get(&part) {
            return Err(format!(
                "catalogue `{shown}`, line {line}: part number {part:?} already given on line {k}"
            ));
        }
        lines.insert(part.clone(), line);
        let (k, kmax, t, tmax) = (stiffness_to_si, MAX_RATE_N_PER_M, 1.0, MAX_PART_TOLERANCE);
        let rates = [
            num(cu, "ku", k, kmax, " N/m")?,
            num(cv, "kv", k, kmax, " N/m")?,
            num(cw, "kw", k, kmax, " N/m")?,
        ];
        let tolerance = match tol {
            [Some(a), Some(b), Some(c)] => Some([
                num(a, "tol_ku", t, tmax, "")?,
                num(b, "tol_kv", t, tmax, "")?,
                num(c, "tol_kw", t, tmax, "")?,
            ]),
            _ => None,
        };
        parts.push(Part {
            part,
            rates,
            tolerance,
        });
    }
    if parts.is_empty() {
        return Err(format!("catalogue `{shown}`: no parts"));
    }
    Ok(Catalogue { path: shown, parts })
}

/// The index of the mount called `name`; `field` names the key in errors.
fn mount_index(problem: &Problem, field: &str, name: &str) -> Result<usize, FieldError> {
    let mounts = &problem.layout.mounts;
    mounts.iter().position(|m| m.name == name).ok_or_else(|| {
        FieldError::new(
            field,
            format!(
                "no mount named {name:?}; the mounts are {:?}",
                mounts.iter().map(|m| &m.name).collect::<Vec<_>>()
            ),
        )
    })
}

/// `[[optimize.mirror]]`: the pairs, each mirrored once, never of itself or of a
/// mirrored mount.
fn mirrors(problem: &Problem, spec: &OptimizeSpec) -> Result<Vec<Mirror>, FieldError> {
    let length_to_si = problem.units.length_to_si();
    let mut mirrors = Vec::new();
    for (i, ms) in spec.mirrors.iter().enumerate() {
        let field = format!("optimize.mirror[{i}]");
        let mount = mount_index(problem, &format!("{field}.mount"), &ms.mount)?;
        let source = mount_index(problem, &format!("{field}.source"), &ms.source)?;
        mirrors.push(mirror(&field, ms, mount, source, length_to_si)?);
    }
    for (i, a) in mirrors.iter().enumerate() {
        if a.mount == a.source {
            return Err(FieldError::new(
                format!("optimize.mirror[{i}]"),
                "a mount cannot mirror itself",
            ));
        }
        for b in &mirrors[..i] {
            if b.mount == a.mount {
                return Err(FieldError::new(
                    format!("optimize.mirror[{i}].mount"),
                    "this mount is already mirrored by an earlier entry",
                ));
            }
        }
        if mirrors.iter().any(|b| b.mount == a.source) {
            return Err(FieldError::new(
                format!("optimize.mirror[{i}].source"),
                "the source is itself a mirrored mount; mirror the original instead",
            ));
        }
    }
    Ok(mirrors)
}

/// The design space's per-mount parts as `[[optimize.mount]]` entries are read.
struct SpaceBuilder {
    variables: Vec<Variable>,
    catalogues: Vec<Option<Catalogue>>,
    angles_free: Vec<bool>,
    angle_vars: Vec<[Option<usize>; 3]>,
    ratio_limits: Vec<RatioLimit>,
}

impl SpaceBuilder {
    fn new(n: usize) -> Self {
        Self {
            variables: Vec::new(),
            catalogues: vec![None; n],
            angles_free: vec![false; n],
            angle_vars: vec![[None; 3]; n],
            ratio_limits: Vec::new(),
        }
    }

    /// `catalogue` (one part variable) or `stiffness` bounds of mount `mi`.
    fn rates(
        &mut self,
        field: &str,
        ds: &MountDesignSpec,
        mi: usize,
        mount: &Mount,
        units: &Units,
        base_dir: &Path,
    ) -> Result<(), FieldError> {
        let name = &mount.name;
        match (&ds.catalogue, &ds.stiffness) {
            (Some(_), Some(_)) => {
                return Err(FieldError::new(
                    format!("{field}.catalogue"),
                    "give either `catalogue` or `stiffness` bounds, not both",
                ))
            }
            (Some(path), None) => {
                let full = base_dir.join(path);
                let cat = read_catalogue(&full, units.stiffness_to_si())
                    .map_err(|m| FieldError::new(format!("{field}.catalogue"), m))?;
                self.variables.push(Variable {
                    mount: mi,
                    param: Param::Part,
                    lo: 0.0,
                    hi: cat.parts.len() as f64,
                    scale: Scale::Linear,
                    label: format!("{name}.part"),
                });
                self.catalogues[mi] = Some(cat);
            }
            (None, Some(b)) => {
                let f = format!("{field}.stiffness");
                let nominal: [f64; 3] = mount.rate.static_rates().into();
                let bs = bounds3(&f, b, nominal, units.stiffness_to_si(), true)?;
                let scale = b.scale.unwrap_or(Scale::Log);
                for (a, &(lo, hi)) in bs.iter().enumerate() {
                    if lo < 0.0 {
                        return Err(FieldError::new(
                            &f,
                            format!("rates must stay >= 0; {} would reach {lo}", RATE[a]),
                        ));
                    }
                    within(&f, &[lo, hi], MAX_RATE_N_PER_M, "a rate bound", "N/m")?;
                    if lo == hi {
                        continue;
                    }
                    if scale == Scale::Log && lo < MIN_LOG_RATE_N_PER_M {
                        return Err(FieldError::new(
                            &f,
                            format!(
                                "a log scale needs lower bounds of at least {MIN_LOG_RATE_N_PER_M:e} N/m (its limit: lo·(hi/lo)^u must not overflow), found {lo:e} N/m for {}; set scale = \"linear\"",
                                RATE[a]
                            ),
                        ));
                    }
                    self.variables.push(Variable {
                        mount: mi,
                        param: Param::Rate(a),
                        lo,
                        hi,
                        scale,
                        label: format!("{name}.{}", RATE[a]),
                    });
                }
            }
            (None, None) => {}
        }
        Ok(())
    }

    /// `angles` bounds of mount `mi` (its own Euler sequence `angles`, linear).
    fn angles(
        &mut self,
        f: &str,
        b: &BoundsSpec,
        mi: usize,
        name: &str,
        angles: &(EulerSequence, [f64; 3]),
        angle_to_si: f64,
    ) -> Result<(), FieldError> {
        if b.scale == Some(Scale::Log) {
            return Err(FieldError::new(f, "angles map linearly only"));
        }
        let bs = bounds3(f, b, angles.1, angle_to_si, false)?;
        for (a, &(lo, hi)) in bs.iter().enumerate() {
            within(f, &[lo, hi], MAX_ANGLE_RAD, "an angle bound", "rad")?;
            if lo == hi {
                continue;
            }
            self.angles_free[mi] = true;
            self.angle_vars[mi][a] = Some(self.variables.len());
            self.variables.push(Variable {
                mount: mi,
                param: Param::Angle(a),
                lo,
                hi,
                scale: Scale::Linear,
                label: format!("{name}.{}[{a}]", angles.0.key()),
            });
        }
        Ok(())
    }

    /// `position` bounds of mount `mi` (linear).
    fn position(
        &mut self,
        f: &str,
        b: &BoundsSpec,
        mi: usize,
        mount: &Mount,
        length_to_si: f64,
    ) -> Result<(), FieldError> {
        if b.scale == Some(Scale::Log) {
            return Err(FieldError::new(f, "positions map linearly only"));
        }
        let bs = bounds3(f, b, mount.position.into(), length_to_si, false)?;
        for (a, &(lo, hi)) in bs.iter().enumerate() {
            within(f, &[lo, hi], MAX_POSITION_M, "a position bound", "m")?;
            if lo == hi {
                continue;
            }
            self.variables.push(Variable {
                mount: mi,
                param: Param::Position(a),
                lo,
                hi,
                scale: Scale::Linear,
                label: format!("{}.{}", mount.name, AXIS[a]),
            });
        }
        Ok(())
    }

    /// `ratio_uv`, `ratio_uw`, `ratio_vw` limits of mount `mi`.
    fn ratios(&mut self, field: &str, ds: &MountDesignSpec, mi: usize) -> Result<(), FieldError> {
        for (key, lim, a, b) in [
            ("ratio_uv", ds.ratio_uv, 0, 1),
            ("ratio_uw", ds.ratio_uw, 0, 2),
            ("ratio_vw", ds.ratio_vw, 1, 2),
        ] {
            if let Some([lo, hi]) = lim {
                if !(lo.is_finite() && hi.is_finite()) || lo < 0.0 || lo > hi {
                    return Err(FieldError::new(
                        format!("{field}.{key}"),
                        format!("expected 0 <= lo <= hi, found [{lo}, {hi}]"),
                    ));
                }
                self.ratio_limits.push(RatioLimit {
                    mount: mi,
                    a,
                    b,
                    lo,
                    hi,
                });
            }
        }
        Ok(())
    }
}

impl DesignSpace {
    /// Validate the `[optimize]` mounts and mirrors of `problem`. `base_dir` resolves
    /// catalogue paths (the problem file's directory).
    pub fn new(
        problem: &Problem,
        spec: &OptimizeSpec,
        base_dir: &Path,
    ) -> Result<Self, FieldError> {
        let units = &problem.units;
        let n = problem.layout.mounts.len();
        let angles: Vec<(EulerSequence, [f64; 3])> = problem
            .layout
            .mounts
            .iter()
            .map(Mount::euler_angles)
            .collect();

        // Mirrors first: a mirrored mount may not have variables of its own.
        let mirrors = mirrors(problem, spec)?;
        let mut b = SpaceBuilder::new(n);
        let mut seen = vec![false; n];
        for (i, ds) in spec.mounts.iter().enumerate() {
            let field = format!("optimize.mount[{i}]");
            let mi = mount_index(problem, &format!("{field}.name"), &ds.name)?;
            if seen[mi] {
                return Err(FieldError::new(
                    format!("{field}.name"),
                    format!("mount {:?} appears twice in [[optimize.mount]]", ds.name),
                ));
            }
            seen[mi] = true;
            if let Some(m) = mirrors.iter().find(|m| m.mount == mi) {
                return Err(FieldError::new(
                    format!("{field}.name"),
                    format!(
                        "mount {:?} mirrors {:?}; its parameters follow the source, so it takes no variables",
                        ds.name, problem.layout.mounts[m.source].name
                    ),
                ));
            }
            let mount = &problem.layout.mounts[mi];
            if mount.body_point.is_some() {
                rod_variables(&field, ds, &mount.name)?;
            }
            b.rates(&field, ds, mi, mount, units, base_dir)?;
            if mount.body_point.is_some()
                && b.variables
                    .iter()
                    .any(|v| v.mount == mi && matches!(v.param, Param::Rate(1 | 2)))
            {
                return Err(FieldError::new(
                    format!("{field}.stiffness"),
                    format!("mount {:?} is a rod: it has one rate (u, its axis); bound only u (e.g. factor = [lo, hi], or min/max with v and w at 0)", mount.name),
                ));
            }
            if let Some(bs) = &ds.angles {
                let f = format!("{field}.angles");
                b.angles(&f, bs, mi, &mount.name, &angles[mi], units.angle_to_si())?;
            }
            if let Some(bs) = &ds.position {
                let f = format!("{field}.position");
                b.position(&f, bs, mi, mount, units.length_to_si())?;
            }
            b.ratios(&field, ds, mi)?;
        }
        let mut space = DesignSpace {
            variables: b.variables,
            nominal: problem.layout.clone(),
            angles,
            angles_free: b.angles_free,
            angle_vars: b.angle_vars,
            catalogues: b.catalogues,
            mirrors,
            ratio_limits: b.ratio_limits,
        };
        // The nominal layout with mirrors applied (what u = encode(nominal) decodes to).
        let mut nominal = space.nominal.clone();
        space.apply_mirrors(&mut nominal);
        space.nominal = nominal;
        Ok(space)
    }

    /// Number of design variables.
    pub fn dim(&self) -> usize {
        self.variables.len()
    }

    fn apply_mirrors(&self, out: &mut MountLayout) {
        for m in &self.mirrors {
            let (rate, pos, axes) = {
                let s = &out.mounts[m.source];
                (s.rate.clone(), s.position, s.axes)
            };
            let t = &mut out.mounts[m.mount];
            t.rate = rate;
            t.position = m.point(&pos);
            t.axes = m.axes(&axes);
        }
    }

    /// Decode normalised coordinates `u` (length [`Self::dim`]) into `out`, which must be
    /// a clone of [`Self::nominal`]. Allocation-free. Returns nothing; values out of
    /// [0, 1] are clamped. A rate variable is a direction's static rate: it scales that
    /// direction's whole rate curve ([`crate::mount_rate::RateModel::set_static_rate`]); so does a catalogue
    /// part (its static rates; a mount's dynamic law keeps its shape).
    pub fn decode_into(&self, u: &[f64], out: &mut MountLayout) {
        debug_assert_eq!(u.len(), self.variables.len());
        // Reset to nominal, then apply the variables.
        for (o, m) in out.mounts.iter_mut().zip(&self.nominal.mounts) {
            o.rate.clone_from(&m.rate);
            o.position = m.position;
            o.axes = m.axes;
        }
        for (v, &x) in self.variables.iter().zip(u) {
            let o = &mut out.mounts[v.mount];
            match v.param {
                Param::Rate(a) => o.rate.set_static_rate(a, v.value(x)),
                Param::Position(a) => o.position[a] = v.value(x),
                Param::Angle(_) => {} // below, all three angles at once
                Param::Part => {
                    if let Some(cat) = &self.catalogues[v.mount] {
                        let idx = part_index(x, cat.parts.len());
                        for a in 0..3 {
                            o.rate.set_static_rate(a, cat.parts[idx].rates[a]);
                        }
                    }
                }
            }
        }
        for (i, o) in out.mounts.iter_mut().enumerate() {
            if self.angles_free[i] {
                let (seq, mut a) = self.angles[i];
                for (k, var) in self.angle_vars[i].iter().enumerate() {
                    if let Some(j) = *var {
                        a[k] = self.variables[j].value(u[j]);
                    }
                }
                o.axes = seq.matrix(a);
            }
        }
        self.apply_mirrors(out);
    }

    /// A fresh decoded layout (allocates; for reports).
    pub fn decode(&self, u: &[f64]) -> MountLayout {
        let mut out = self.nominal.clone();
        self.decode_into(u, &mut out);
        out
    }

    /// The normalised coordinates of the nominal design (clamped into the box).
    pub fn nominal_coordinates(&self) -> Vec<f64> {
        self.variables
            .iter()
            .map(|v| {
                let m = &self.nominal.mounts[v.mount];
                match v.param {
                    Param::Rate(a) => v.coordinate(m.rate.static_rate(a)),
                    Param::Position(a) => v.coordinate(m.position[a]),
                    Param::Angle(a) => v.coordinate(self.angles[v.mount].1[a]),
                    Param::Part => {
                        // The part closest (in log rates) to the nominal rates.
                        let cat = self.catalogues[v.mount].as_ref();
                        let n = cat.map_or(1, |c| c.parts.len());
                        let best = cat
                            .and_then(|c| {
                                (0..n).min_by(|&x, &y| {
                                    let d = |p: &Part| -> f64 {
                                        (0..3)
                                            .map(|k| {
                                                ((p.rates[k] + 1.0) / (m.rate.static_rate(k) + 1.0))
                                                    .ln()
                                                    .powi(2)
                                            })
                                            .sum()
                                    };
                                    d(&c.parts[x]).total_cmp(&d(&c.parts[y]))
                                })
                            })
                            .unwrap_or(0);
                        (best as f64 + 0.5) / n as f64
                    }
                }
            })
            .collect()
    }

    /// Which catalogue part each catalogue mount uses at `u`: (mount index, part). A mount
    /// that mirrors a catalogue mount uses the same part (its rates are the source's).
    pub fn parts_at(&self, u: &[f64]) -> Vec<(usize, &Part)> {
        let mut parts: Vec<(usize, &Part)> = self
            .variables
            .iter()
            .zip(u)
            .filter_map(|(v, &x)| {
                let cat = self.catalogues[v.mount].as_ref()?;
                (v.param == Param::Part)
                    .then(|| (v.mount, &cat.parts[part_index(x, cat.parts.len())]))
            })
            .collect();
        for m in &self.mirrors {
            if let Some(&(_, part)) = parts.iter().find(|(i, _)| *i == m.source) {
                parts.push((m.mount, part));
            }
        }
        parts
    }

    /// The current Euler angles of mount `i` at `u` (its sequence), rad.
    pub fn angles_at(&self, i: usize, u: &[f64]) -> (EulerSequence, [f64; 3]) {
        let (seq, mut a) = self.angles[i];
        if let Some(m) = self.mirrors.iter().find(|m| m.mount == i) {
            // Mirrored: recover the angles of the mirrored axes in the same sequence.
            let src = self.angles_at(m.source, u);
            let r = m.axes(&src.0.matrix(src.1));
            return (seq, seq.angles(&r));
        }
        for (v, &x) in self.variables.iter().zip(u) {
            if let (true, Param::Angle(k)) = (v.mount == i, v.param) {
                a[k] = v.value(x);
            }
        }
        (seq, a)
    }
}

#[inline]
fn part_index(u: f64, n: usize) -> usize {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((u * n as f64) as usize).min(n - 1)
}

fn mirror(
    field: &str,
    ms: &MirrorSpec,
    mount: usize,
    source: usize,
    length_to_si: f64,
) -> Result<Mirror, FieldError> {
    let normal = ms
        .normal
        .direction()
        .ok_or_else(|| FieldError::new(format!("{field}.normal"), "expected a non-zero direction"))?
        .into_inner();
    if !ms.offset.is_finite() {
        return Err(FieldError::new(
            format!("{field}.offset"),
            "expected a finite number",
        ));
    }
    let offset = ms.offset * length_to_si;
    within(
        &format!("{field}.offset"),
        &[offset],
        MAX_POSITION_M,
        "an offset",
        "m",
    )?;
    Ok(Mirror {
        mount,
        source,
        normal,
        offset,
        reflection: Matrix3::identity() - 2.0 * normal * normal.transpose(),
    })
}

/// A rod's design variables: only its axial rate (`stiffness` bounds on u); its ends are
/// points of the powertrain and the body, so angles, positions, the other two rates and
/// catalogues of three-spring parts do not apply.
fn rod_variables(field: &str, ds: &MountDesignSpec, name: &str) -> Result<(), FieldError> {
    let bad = [
        ("angles", ds.angles.is_some()),
        ("position", ds.position.is_some()),
        ("catalogue", ds.catalogue.is_some()),
        ("ratio_uv", ds.ratio_uv.is_some()),
        ("ratio_uw", ds.ratio_uw.is_some()),
    ];
    if let Some((key, _)) = bad.iter().find(|(_, on)| *on) {
        return Err(FieldError::new(
            format!("{field}.{key}"),
            format!(
                "mount {name:?} is a rod: only its axial rate (stiffness bounds on u) can vary"
            ),
        ));
    }
    Ok(())
}
