//! Manufacturing tolerances: the validated `[tolerance]` section and its application to
//! a layout.
//!
//! Each toleranced scalar becomes a [`crate::robust::Parameter`] (SI value, distribution
//! of the deviation from nominal: normal by σ or by a ±3σ band, uniform ±, or a normal
//! truncated at ±kσ; relative (fraction of nominal) or absolute). A mount's three rates can
//! be correlated (one coefficient ρ for the three pairs, a Gaussian copula), or share one
//! factor (`stiffness_factor`: a softer rubber batch is softer in every direction). Angle
//! tolerances act on the Euler angles of the mount's own sequence (Z-X-Z when it was given
//! by axes); inertia tolerances on the moments Ixx, Iyy, Izz (products kept).
//! A sample is a vector of parameter values in [`Tolerances::parameters`] order;
//! [`Tolerances::apply`] writes it into a powertrain and layout (allocation-free).
//!
//! [`sweep`] evaluates samples (its outputs are the table [`sweep::SweepOutputs`]: the base
//! outputs [`sweep::SweepOutput`], then with load cases [`load_cases`]' per case: the
//! utilisation of the travel limits, the largest deflection, the exceed and snubber
//! indicators) and assembles `robust.json`; [`run`] is the job of `mountopt robust` / `merge` (settings,
//! chunked sweep of a shard, the samples pass, merge, output files).

pub mod load_cases;
pub mod run;
pub mod setup;
pub mod sweep;

use crate::error::FieldError;
use crate::geometry::EulerSequence;
use crate::model::{Mount, MountLayout, Powertrain, Problem};
use crate::problem::raw_optimize::OneOrThree;
use crate::problem::raw_tolerance::{
    DistributionSpec, MountToleranceSpec, PowertrainToleranceSpec, ToleranceSpec,
};
use crate::problem::validate::{
    within, MAX_ANGLE_RAD, MAX_INERTIA_KG_M2, MAX_MASS_KG, MAX_POSITION_M, MAX_RATE_N_PER_M,
};
use crate::robust::{CorrelationGroup, Distribution, Parameter, Scale};
use crate::units::Units;

/// What a parameter perturbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Rate along local axis `1` of mount `0`, N/m.
    Rate(usize, usize),
    /// A factor on all three rates of mount `0` (nominal 1).
    RateFactor(usize),
    /// Position component of a mount, m.
    Position(usize, usize),
    /// Euler angle `1` of mount `0`, rad.
    Angle(usize, usize),
    /// Powertrain mass, kg.
    Mass,
    /// CG component, m.
    Cg(usize),
    /// Moment of inertia `Iaa`, kg·m².
    Inertia(usize),
}

/// Validated tolerances of a problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances {
    /// Parameters in sample-vector order.
    pub parameters: Vec<Parameter>,
    /// What each parameter perturbs.
    pub targets: Vec<Target>,
    /// Correlation groups.
    pub correlations: Vec<CorrelationGroup>,
    /// Each mount's Euler sequence and nominal angles, rad.
    pub angles: Vec<(EulerSequence, [f64; 3])>,
    /// Whether mass properties vary (then M changes per sample).
    pub mass_varies: bool,
    /// Lower limit on each mode's largest KE share, %.
    pub ked_min_percent: Option<f64>,
    /// Upper limit on the largest static mount deflection, m.
    pub max_deflection_m: Option<f64>,
}

/// Largest accepted relative tolerance (`*_percent` forms), %: 1000 (ten times the
/// nominal value; a manufacturing tolerance is a few percent).
pub const MAX_RELATIVE_TOLERANCE_PERCENT: f64 = 1000.0;

/// A quantity's factor to SI, the largest accepted absolute tolerance of it (SI; the
/// bound of the quantity itself, from [`crate::problem::validate`]) and its SI unit.
type Quantity = (f64, f64, &'static str);

fn dist(
    field: &str,
    d: &DistributionSpec,
    (to_si, max_si, unit): Quantity,
    allow_absolute: bool,
    allow_relative: bool,
) -> Result<[(Scale, Distribution); 3], FieldError> {
    let forms: [(&str, Option<OneOrThree>, bool); 6] = [
        ("sigma", d.sigma, false),
        ("sigma_percent", d.sigma_percent, true),
        ("three_sigma", d.three_sigma, false),
        ("three_sigma_percent", d.three_sigma_percent, true),
        ("uniform", d.uniform, false),
        ("uniform_percent", d.uniform_percent, true),
    ];
    let given: Vec<_> = forms.iter().filter(|f| f.1.is_some()).collect();
    if given.len() != 1 {
        return Err(FieldError::new(
            field,
            "expected exactly one of sigma, sigma_percent, three_sigma, three_sigma_percent, uniform, uniform_percent",
        ));
    }
    let (key, value, relative) = (
        given[0].0,
        given[0].1.unwrap_or(OneOrThree::One(0.0)),
        given[0].2,
    );
    if relative && !allow_relative {
        return Err(FieldError::new(
            format!("{field}.{key}"),
            "a relative (percent) tolerance is not meaningful here; give an absolute one",
        ));
    }
    if !relative && !allow_absolute {
        return Err(FieldError::new(
            format!("{field}.{key}"),
            "only relative (percent) tolerances apply here",
        ));
    }
    let v = value.get();
    if let Some(i) = v.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(FieldError::new(
            format!("{field}.{key}"),
            format!("expected a finite value >= 0, found {}", v[i]),
        ));
    }
    let (scale, factor) = if relative {
        (Scale::Relative, 0.01)
    } else {
        (Scale::Absolute, to_si)
    };
    if relative {
        within(
            &format!("{field}.{key}"),
            &v,
            MAX_RELATIVE_TOLERANCE_PERCENT,
            "a relative tolerance",
            "%",
        )?;
    } else {
        within(
            &format!("{field}.{key}"),
            &v.map(|x| x * to_si),
            max_si,
            "a tolerance",
            unit,
        )?;
    }
    let trunc = d.truncate_sigma;
    if let Some(k) = trunc {
        if !(k.is_finite() && k > 0.0) {
            return Err(FieldError::new(
                format!("{field}.truncate_sigma"),
                format!("expected a number > 0, found {k}"),
            ));
        }
        if key.starts_with("uniform") {
            return Err(FieldError::new(
                format!("{field}.truncate_sigma"),
                "truncation applies to normal distributions only",
            ));
        }
    }
    Ok(v.map(|x| {
        let x = x * factor;
        let sigma = if key.starts_with("three_sigma") {
            x / 3.0
        } else {
            x
        };
        let d = if key.starts_with("uniform") {
            Distribution::Uniform { half_width: x }
        } else if let Some(k) = trunc {
            Distribution::TruncatedNormal {
                sigma,
                lower: -k * sigma,
                upper: k * sigma,
            }
        } else if key.starts_with("three_sigma") {
            Distribution::NormalBand { three_sigma: x }
        } else {
            Distribution::Normal { sigma: x }
        };
        (scale, d)
    }))
}

/// The parameters in sample-vector order, with what each perturbs, as they are built.
#[derive(Default)]
struct Builder {
    parameters: Vec<Parameter>,
    targets: Vec<Target>,
    correlations: Vec<CorrelationGroup>,
}

impl Builder {
    fn push(&mut self, name: String, nominal: f64, sd: (Scale, Distribution), t: Target) {
        self.parameters.push(Parameter {
            name,
            nominal,
            scale: sd.0,
            distribution: sd.1,
        });
        self.targets.push(t);
    }

    /// One `[[tolerance.mount]]` entry (`f` its key path) applied to mount `mi`.
    fn mount(
        &mut self,
        f: &str,
        ms: &MountToleranceSpec,
        mi: usize,
        m: &Mount,
        angles: &(EulerSequence, [f64; 3]),
        u: &Units,
    ) -> Result<(), FieldError> {
        let name = &m.name;
        if let Some(d) = &ms.stiffness {
            let q = (u.stiffness_to_si(), MAX_RATE_N_PER_M, "N/m");
            let ds = dist(&format!("{f}.stiffness"), d, q, true, true)?;
            let names = ["ku", "kv", "kw"].map(|k| format!("{name}.{k}"));
            // A rod has one rate (u, its axis); its v and w have none to vary.
            let n = if m.body_point.is_some() { 1 } else { 3 };
            for a in 0..n {
                self.push(
                    names[a].clone(),
                    m.rate.static_rate(a),
                    ds[a],
                    Target::Rate(mi, a),
                );
            }
            if let Some(r) = ms.stiffness_correlation.filter(|_| n == 3) {
                self.correlations.push(rate_correlation(f, r, &names)?);
            }
        }
        if let Some(d) = &ms.stiffness_factor {
            let ds = dist(
                &format!("{f}.stiffness_factor"),
                d,
                (1.0, 1.0, ""),
                false,
                true,
            )?;
            if ds[0] != ds[1] || ds[0] != ds[2] {
                return Err(FieldError::new(
                    format!("{f}.stiffness_factor"),
                    "one factor scales all three rates: give one value, not three",
                ));
            }
            self.push(
                format!("{name}.k_factor"),
                1.0,
                ds[0],
                Target::RateFactor(mi),
            );
        }
        if let Some(d) = &ms.position {
            let q = (u.length_to_si(), MAX_POSITION_M, "m");
            let ds = dist(&format!("{f}.position"), d, q, true, false)?;
            for a in 0..3 {
                let axis = ["x", "y", "z"][a];
                self.push(
                    format!("{name}.{axis}"),
                    m.position[a],
                    ds[a],
                    Target::Position(mi, a),
                );
            }
        }
        if let Some(d) = &ms.angles {
            let q = (u.angle_to_si(), MAX_ANGLE_RAD, "rad");
            let ds = dist(&format!("{f}.angles"), d, q, true, false)?;
            for (k, d) in ds.iter().enumerate() {
                self.push(
                    format!("{name}.{}[{k}]", angles.0.key()),
                    angles.1[k],
                    *d,
                    Target::Angle(mi, k),
                );
            }
        }
        Ok(())
    }

    /// `[tolerance.powertrain]`; returns whether the mass properties vary.
    fn powertrain(
        &mut self,
        p: &PowertrainToleranceSpec,
        pt: &Powertrain,
        u: &Units,
    ) -> Result<bool, FieldError> {
        let mut mass_varies = false;
        if let Some(d) = &p.mass {
            let q = (u.mass_to_si(), MAX_MASS_KG, "kg");
            let ds = dist("tolerance.powertrain.mass", d, q, true, true)?;
            self.push("powertrain.mass".into(), pt.mass, ds[0], Target::Mass);
            mass_varies = true;
        }
        if let Some(d) = &p.cg {
            let q = (u.length_to_si(), MAX_POSITION_M, "m");
            let ds = dist("tolerance.powertrain.cg", d, q, true, false)?;
            for a in 0..3 {
                self.push(
                    format!("powertrain.cg.{}", ["x", "y", "z"][a]),
                    pt.cg[a],
                    ds[a],
                    Target::Cg(a),
                );
            }
        }
        if let Some(d) = &p.inertia {
            let q = (u.inertia_to_si(), MAX_INERTIA_KG_M2, "kg*m^2");
            let ds = dist("tolerance.powertrain.inertia", d, q, true, true)?;
            for a in 0..3 {
                let key = ["xx", "yy", "zz"][a];
                self.push(
                    format!("powertrain.inertia.{key}"),
                    pt.inertia[(a, a)],
                    ds[a],
                    Target::Inertia(a),
                );
            }
            mass_varies = true;
        }
        Ok(mass_varies)
    }

    /// Rates, rate factors, mass and moments of inertia are positive: a bounded
    /// deviation (uniform, truncated normal) must not reach zero. Unbounded normals can
    /// (rarely) do so; such samples are counted as failed by the sweep.
    fn check_positive_bands(&self) -> Result<(), FieldError> {
        for (p, t) in self.parameters.iter().zip(&self.targets) {
            let positive = matches!(
                t,
                Target::Rate(..) | Target::RateFactor(_) | Target::Mass | Target::Inertia(_)
            );
            let lower = match p.distribution {
                Distribution::Uniform { half_width } => Some(half_width),
                Distribution::TruncatedNormal { lower, .. } => Some(-lower),
                _ => None,
            };
            if let (true, Some(dev)) = (positive, lower) {
                let dev = match p.scale {
                    Scale::Relative => dev * p.nominal.abs(),
                    Scale::Absolute => dev,
                };
                if p.nominal - dev <= 0.0 {
                    return Err(FieldError::new(
                        "tolerance",
                        format!(
                            "the tolerance band of `{}` reaches {:e} (nominal {:e}, SI units); \
                             a rate, mass or moment of inertia must stay positive",
                            p.name,
                            p.nominal - dev,
                            p.nominal
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The mounts one `[[tolerance.mount]]` entry (`f` its key path) applies to: the named
/// one, or all for `"*"`; its stiffness keys must not conflict.
fn entry_mounts(
    f: &str,
    ms: &MountToleranceSpec,
    mounts: &[Mount],
) -> Result<Vec<usize>, FieldError> {
    let which: Vec<usize> = if ms.name == "*" {
        (0..mounts.len()).collect()
    } else {
        vec![mounts
            .iter()
            .position(|m| m.name == ms.name)
            .ok_or_else(|| {
                FieldError::new(
                    format!("{f}.name"),
                    format!(
                        "no mount named {:?}; the mounts are {:?} (or \"*\" for all)",
                        ms.name,
                        mounts.iter().map(|m| &m.name).collect::<Vec<_>>()
                    ),
                )
            })?]
    };
    if ms.stiffness.is_some() && ms.stiffness_factor.is_some() {
        return Err(FieldError::new(
            format!("{f}.stiffness_factor"),
            "give either per-direction `stiffness` or one `stiffness_factor`, not both",
        ));
    }
    if ms.stiffness_correlation.is_some() && ms.stiffness.is_none() {
        return Err(FieldError::new(
            format!("{f}.stiffness_correlation"),
            "needs per-direction `stiffness` tolerances to correlate",
        ));
    }
    Ok(which)
}

/// The correlation group of a mount's three rates (`names`), all pairs at `r`.
fn rate_correlation(f: &str, r: f64, names: &[String; 3]) -> Result<CorrelationGroup, FieldError> {
    if !(-1.0..=1.0).contains(&r) || !r.is_finite() {
        return Err(FieldError::new(
            format!("{f}.stiffness_correlation"),
            format!("expected a correlation in [-1, 1], found {r}"),
        ));
    }
    // Three equal pairwise correlations: PD for −0.5 < ρ < 1.
    if r >= 1.0 || r <= -0.5 {
        return Err(FieldError::new(
            format!("{f}.stiffness_correlation"),
            format!(
                "a 3×3 correlation matrix with all pairs at {r} is not positive definite \
                 (needs −0.5 < ρ < 1); for a common factor use `stiffness_factor`"
            ),
        ));
    }
    Ok(CorrelationGroup {
        members: names.to_vec(),
        matrix: vec![vec![1.0, r, r], vec![r, 1.0, r], vec![r, r, 1.0]],
    })
}

/// `tolerance.ked_min_percent` (%) and `tolerance.max_deflection` (in SI, m).
fn limits(spec: &ToleranceSpec, u: &Units) -> Result<(Option<f64>, Option<f64>), FieldError> {
    let ked_min_percent = match spec.ked_min_percent {
        Some(k) if !(0.0..=100.0).contains(&k) => {
            return Err(FieldError::new(
                "tolerance.ked_min_percent",
                format!("expected a share in [0, 100] %, found {k}"),
            ))
        }
        k => k,
    };
    let max_deflection_m = match spec.max_deflection {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            return Err(FieldError::new(
                "tolerance.max_deflection",
                format!("expected a deflection > 0, found {d}"),
            ))
        }
        d => d.map(|d| d * u.length_to_si()),
    };
    Ok((ked_min_percent, max_deflection_m))
}

impl Tolerances {
    /// Validate the `[tolerance]` section of `problem`.
    pub fn new(problem: &Problem, spec: &ToleranceSpec) -> Result<Tolerances, FieldError> {
        let u = &problem.units;
        let mounts = &problem.layout.mounts;
        let angles: Vec<(EulerSequence, [f64; 3])> =
            mounts.iter().map(Mount::euler_angles).collect();
        let mut b = Builder::default();
        let mut seen = vec![false; mounts.len()];
        for (i, ms) in spec.mounts.iter().enumerate() {
            let f = format!("tolerance.mount[{i}]");
            for mi in entry_mounts(&f, ms, mounts)? {
                if seen[mi] {
                    return Err(FieldError::new(
                        format!("{f}.name"),
                        format!("mount {:?} is toleranced twice", mounts[mi].name),
                    ));
                }
                seen[mi] = true;
                b.mount(&f, ms, mi, &mounts[mi], &angles[mi], u)?;
            }
        }
        let mass_varies = match &spec.powertrain {
            Some(p) => b.powertrain(p, &problem.powertrain, u)?,
            None => false,
        };
        b.check_positive_bands()?;
        if b.parameters.is_empty() {
            return Err(FieldError::new(
                "tolerance",
                "no toleranced parameter: add [[tolerance.mount]] or [tolerance.powertrain] entries",
            ));
        }
        let (ked_min_percent, max_deflection_m) = limits(spec, u)?;
        Ok(Tolerances {
            parameters: b.parameters,
            targets: b.targets,
            correlations: b.correlations,
            angles,
            mass_varies,
            ked_min_percent,
            max_deflection_m,
        })
    }

    /// Whether a perturbed design is physical: every rate and the mass positive and
    /// finite (a normal deviation can, rarely, cross zero). Other samples are failed.
    pub fn physical(pt: &Powertrain, layout: &MountLayout) -> bool {
        pt.mass.is_finite()
            && pt.mass > 0.0
            && layout.mounts.iter().all(|m| {
                // A rod's one rate is along u; its v and w are zero by construction.
                let n = if m.body_point.is_some() { 1 } else { 3 };
                m.rate
                    .static_rates()
                    .iter()
                    .take(n)
                    .all(|k| k.is_finite() && *k > 0.0)
            })
    }

    /// Whether every toleranced parameter is a mount rate (or a mount's rate factor):
    /// then geometry and mass properties stay nominal in every sample.
    pub fn rates_only(&self) -> bool {
        self.targets
            .iter()
            .all(|t| matches!(t, Target::Rate(..) | Target::RateFactor(_)))
    }

    /// [`Self::apply`] when [`Self::rates_only`]: resets and perturbs only the rates
    /// (positions, axes and the powertrain are never changed, so need no reset).
    pub fn apply_rates(&self, values: &[f64], nominal: &MountLayout, layout: &mut MountLayout) {
        debug_assert!(self.rates_only());
        for (o, m) in layout.mounts.iter_mut().zip(&nominal.mounts) {
            o.rate.clone_from(&m.rate);
        }
        for (t, &v) in self.targets.iter().zip(values) {
            match *t {
                Target::Rate(i, a) => layout.mounts[i].rate.set_static_rate(a, v),
                Target::RateFactor(i) => layout.mounts[i].rate.scale(v),
                _ => {}
            }
        }
    }

    /// Write sample `values` (in parameter order) into `pt` and `layout`, which must hold
    /// the nominal design (they are reset first from `nominal_pt`/`nominal`).
    pub fn apply(
        &self,
        values: &[f64],
        nominal_pt: &Powertrain,
        nominal: &MountLayout,
        pt: &mut Powertrain,
        layout: &mut MountLayout,
    ) {
        pt.mass = nominal_pt.mass;
        pt.cg = nominal_pt.cg;
        pt.inertia = nominal_pt.inertia;
        for (o, m) in layout.mounts.iter_mut().zip(&nominal.mounts) {
            o.rate.clone_from(&m.rate);
            o.position = m.position;
            o.axes = m.axes;
        }
        let mut any_angle = false;
        for (t, &v) in self.targets.iter().zip(values) {
            match *t {
                Target::Rate(i, a) => layout.mounts[i].rate.set_static_rate(a, v),
                Target::RateFactor(i) => layout.mounts[i].rate.scale(v),
                Target::Position(i, a) => layout.mounts[i].position[a] = v,
                Target::Angle(..) => any_angle = true,
                Target::Mass => pt.mass = v,
                Target::Cg(a) => pt.cg[a] = v,
                Target::Inertia(a) => pt.inertia[(a, a)] = v,
            }
        }
        if any_angle {
            // Mount-by-mount: start from the nominal angles, overwrite the toleranced ones.
            for (i, o) in layout.mounts.iter_mut().enumerate() {
                let (seq, mut a) = self.angles[i];
                let mut hit = false;
                for (t, &v) in self.targets.iter().zip(values) {
                    if let Target::Angle(mi, k) = *t {
                        if mi == i {
                            a[k] = v;
                            hit = true;
                        }
                    }
                }
                if hit {
                    o.axes = seq.matrix(a);
                }
            }
        }
        // A factor applied after per-direction rates would double count; validation
        // forbids both on one mount, so order does not matter.
    }
}
