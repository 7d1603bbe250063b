//! Robust optimization: the cost of a design is a statistic of its objective over the
//! problem's `[tolerance]` distribution, `mean(J) + k·std(J)` (k = 3 by default, 6 for
//! six sigma), optionally with the constraint `P(infeasible) ≤ p` penalised by
//! `ρ·max(0, P − p)²`.
//!
//! The distribution is evaluated on a fixed set of S samples drawn once per run (common
//! random numbers), so the search sees a smooth, deterministic function of the design.
//! Each sample is stored as a perturbation relative to nominal, applied to the design:
//! a relative tolerance as the factor `value/nominal` (a rate of the design times the
//! sampled factor), an absolute one as the offset `value − nominal`. Samples of one design
//! are solved eight at a time on the SIMD kernel.

use super::evaluator::DesignEvaluator;
use crate::eigen6::batch::Batch;
use crate::eigen6::lanes::{MassLanes, LANES};
use crate::eigen6::MassFactor6;
use crate::error::FieldError;
use crate::model::MountLayout;
use crate::objective::{Terms, Violations, NON_FINITE_COST};
use crate::robust::{Method, Sampler, SamplingSpec, Scale};
use crate::search::BatchObjective;
use crate::tolerance::{Target, Tolerances};
use serde::Serialize;
use std::cell::RefCell;

pub use super::setup::RobustSettings;

/// The robust figures of one design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobustFigures {
    /// Mean objective over the samples.
    pub mean: f64,
    /// Its standard deviation.
    pub std: f64,
    /// Fraction of samples that violate a constraint.
    pub p_infeasible: f64,
    /// The robust cost.
    pub cost: f64,
}

/// The robust objective around a [`DesignEvaluator`].
#[derive(Debug, Clone)]
pub struct RobustObjective {
    /// The nominal objective and design space.
    pub inner: DesignEvaluator,
    /// Settings.
    pub settings: RobustSettings,
    tolerances: Tolerances,
    /// `S × P` perturbations (factor for relative parameters, offset for absolute ones).
    perturbations: Vec<f64>,
    relative: Vec<bool>,
    mass: MassLanes,
}

thread_local! {
    static LAYOUTS: RefCell<Option<(MountLayout, MountLayout)>> = const { RefCell::new(None) };
}

impl RobustObjective {
    /// Build from an evaluator, the validated `[optimize.robust]` settings and the
    /// problem's `[tolerance]` (mount tolerances only, checked at load).
    pub fn new(
        inner: DesignEvaluator,
        settings: RobustSettings,
        tolerances: &Tolerances,
    ) -> Result<Self, FieldError> {
        let tolerances = tolerances.clone();
        let samples = settings.samples;
        let sampling = SamplingSpec {
            seed: settings.seed,
            samples: samples as u64,
            method: Method::LatinHypercube,
            parameters: tolerances.parameters.clone(),
            correlations: tolerances.correlations.clone(),
        };
        let sampler =
            Sampler::new(&sampling).map_err(|e| FieldError::new("tolerance", e.to_string()))?;
        let p = tolerances.parameters.len();
        let mut scratch = sampler.scratch();
        let mut values = vec![0.0; p];
        let relative: Vec<bool> = tolerances
            .parameters
            .iter()
            .map(|q| q.scale == Scale::Relative)
            .collect();
        let mut perturbations = Vec::with_capacity(samples * p);
        for s in 0..samples as u64 {
            sampler.sample(s, &mut scratch, &mut values);
            for (j, q) in tolerances.parameters.iter().enumerate() {
                perturbations.push(if relative[j] && q.nominal != 0.0 {
                    values[j] / q.nominal
                } else {
                    values[j] - q.nominal
                });
            }
        }
        let mass =
            MassLanes::splat(&MassFactor6::new(inner.objective.mass()).ok_or_else(|| {
                FieldError::new("powertrain.inertia", "mass matrix not positive definite")
            })?);
        Ok(Self {
            mass,
            inner,
            settings,
            tolerances,
            perturbations,
            relative,
        })
    }

    /// Apply sample `s`'s perturbations to `design` into `out`.
    fn perturb(&self, s: usize, design: &MountLayout, out: &mut MountLayout) {
        for (o, d) in out.mounts.iter_mut().zip(&design.mounts) {
            o.rate.clone_from(&d.rate);
            o.position = d.position;
            o.axes = d.axes;
        }
        let p = self.tolerances.parameters.len();
        let row = &self.perturbations[s * p..(s + 1) * p];
        let mut angle_hit = false;
        for ((t, &x), &rel) in self.tolerances.targets.iter().zip(row).zip(&self.relative) {
            let apply = |v: &mut f64| {
                if rel {
                    *v *= x
                } else {
                    *v += x
                }
            };
            match *t {
                Target::Rate(i, a) => {
                    let r = &mut out.mounts[i].rate;
                    if rel {
                        r.scale_axis(a, x);
                    } else {
                        r.set_static_rate(a, r.static_rate(a) + x);
                    }
                }
                Target::RateFactor(i) => out.mounts[i].rate.scale(x),
                Target::Position(i, a) => apply(&mut out.mounts[i].position[a]),
                Target::Angle(..) => angle_hit = true,
                Target::Mass | Target::Cg(_) | Target::Inertia(_) => {}
            }
        }
        if angle_hit {
            // Perturb the design's axes by the sampled angle offsets in the mount's sequence.
            for (i, o) in out.mounts.iter_mut().enumerate() {
                let (seq, _) = self.tolerances.angles[i];
                let mut da = [0.0; 3];
                let mut hit = false;
                for ((t, &x), _) in self.tolerances.targets.iter().zip(row).zip(&self.relative) {
                    if let Target::Angle(mi, k) = *t {
                        if mi == i {
                            da[k] = x;
                            hit = true;
                        }
                    }
                }
                if hit {
                    let a = seq.angles(&o.axes);
                    o.axes = seq.matrix([a[0] + da[0], a[1] + da[1], a[2] + da[2]]);
                }
            }
        }
    }

    /// The robust figures of the design at `u`.
    pub fn figures(&self, u: &[f64]) -> RobustFigures {
        LAYOUTS.with(|cell| {
            let mut slot = cell.borrow_mut();
            let n = self.inner.space.nominal.mounts.len();
            if slot.as_ref().is_none_or(|(a, _)| a.mounts.len() != n) {
                *slot = Some((
                    self.inner.space.nominal.clone(),
                    self.inner.space.nominal.clone(),
                ));
            }
            let (design, work) = slot.as_mut().expect("scratch");
            self.inner.space.decode_into(u, design);
            self.figures_of(design, work)
        })
    }

    fn figures_of(&self, design: &MountLayout, work: &mut MountLayout) -> RobustFigures {
        let cg = *self.inner.cg();
        let obj = &self.inner.objective;
        let mass = &self.mass;
        let (mut sum, mut sum2, mut bad) = (0.0, 0.0, 0usize);
        let mut batch = Batch::new();
        let mut tv = [(Terms::default(), Violations::default()); LANES];
        let s_total = self.settings.samples;
        let mut s0 = 0;
        while s0 < s_total {
            let n = (s_total - s0).min(LANES);
            for (lane, (t, v)) in tv.iter_mut().enumerate().take(n) {
                self.perturb(s0 + lane, design, work);
                let k = work.stiffness_matrix(&cg);
                batch.set(lane, &k);
                *t = Terms::default();
                *v = Violations::default();
                obj.layout_terms(work, &cg, &k, t, v);
            }
            batch.solve(n, mass);
            for (lane, (t, v)) in tv.iter_mut().enumerate().take(n) {
                let f = batch.frequencies_hz(lane);
                let modes = batch.modes(lane);
                obj.spectral_terms(&f, &modes, t, v);
                obj.finish(t, v);
                sum += t.total;
                sum2 += t.total * t.total;
                bad += usize::from(!v.feasible);
            }
            s0 += n;
        }
        let n = s_total as f64;
        let mean = sum / n;
        let var = ((sum2 - n * mean * mean) / (n - 1.0)).max(0.0);
        let std = var.sqrt();
        let p_infeasible = bad as f64 / n;
        let mut cost = mean + self.settings.k * std;
        if let Some(p) = self.settings.max_violation_probability {
            let ex = (p_infeasible - p).max(0.0);
            cost += self.settings.rho * ex * ex;
        }
        if !cost.is_finite() {
            cost = NON_FINITE_COST;
        }
        RobustFigures {
            mean,
            std,
            p_infeasible,
            cost,
        }
    }
}

impl BatchObjective for RobustObjective {
    fn dim(&self) -> usize {
        self.inner.space.dim()
    }

    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        let n = self.dim();
        for (p, o) in points.chunks_exact(n).zip(out.iter_mut()) {
            *o = self.figures(p).cost;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{from_str, Format};
    use std::path::Path;

    fn problem(tol: &str, robust: &str) -> crate::problem::LoadedProblem {
        let base = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-stiffness.toml"),
        )
        .unwrap();
        let text = format!("{base}\n[optimize.robust]\n{robust}\n[tolerance]\n{tol}");
        from_str(&text, Format::Toml, Path::new("t.toml")).unwrap()
    }

    #[test]
    fn zero_tolerance_gives_the_nominal_objective() {
        let p = problem(
            "[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 0 }\n",
            "k = 3\nsamples = 9\n",
        );
        let ev = DesignEvaluator::new(&p).unwrap();
        let ro = crate::optimize::run::robust_objective(&ev)
            .unwrap()
            .unwrap();
        let u = ev.space.nominal_coordinates();
        let fig = ro.figures(&u);
        let nominal = ev.assess(&u).terms.total;
        assert!(
            (fig.mean - nominal).abs() < 1e-9 * nominal,
            "{} vs {nominal}",
            fig.mean
        );
        assert!(fig.std < 1e-9);
        assert!((fig.cost - nominal).abs() < 1e-8 * nominal);
    }

    #[test]
    fn spread_raises_the_cost_and_is_deterministic() {
        let p = problem(
            "[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 5 }\n",
            "k = 3\nsamples = 24\nseed = 4\n",
        );
        let ev = DesignEvaluator::new(&p).unwrap();
        let ro = crate::optimize::run::robust_objective(&ev)
            .unwrap()
            .unwrap();
        let u = ev.space.nominal_coordinates();
        let a = ro.figures(&u);
        let b = ro.figures(&u);
        assert_eq!(
            a, b,
            "common random numbers: the same design gives the same figures"
        );
        assert!(a.std > 0.0 && a.cost > a.mean);
        // The mean over ±5 % rates stays near the nominal J (26.2): within a few σ/√S.
        let nominal = ev.assess(&u).terms.total;
        assert!((a.mean - nominal).abs() < 4.0 * a.std / (24f64).sqrt() + 0.05 * nominal);
        let mut out = [0.0; 2];
        let pts: Vec<f64> = u.iter().chain(u.iter()).copied().collect();
        ro.eval_batch(&pts, &mut out);
        assert_eq!(out[0], a.cost);
        assert_eq!(out[1], a.cost);
    }
}
