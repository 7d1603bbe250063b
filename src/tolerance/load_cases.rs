//! The load cases in the tolerance sweep (issue 14, item 5): every sample solves each of
//! the problem's load cases (`load_solve::equilibrium`, Newton on the tangent stiffness)
//! and reports, per case `c`, after the base outputs:
//!
//! - `lc_<c>_utilisation` (dimensionless; upper limit 1): `max_ia |d_ia| / d_max,ia` over
//!   the mount directions with a travel limit (`max_deflection_mm`), `d_ia` the local
//!   deflection; there only when some mount has a travel limit;
//! - `lc_<c>_max_deflection_m` (m): `max_ia |d_ia|` over every mount direction
//!   (`analyze`'s `largest_deflection_m`);
//! - `lc_<c>_exceed` (0/1): a travel limit or a load limit (`max_force_n`) exceeded, or
//!   no equilibrium: the case fails `analyze`'s check. Its mean is P(exceed);
//! - `lc_<c>_snubber` (0/1): a snubber engaged (a progressive curve past its free travel).
//!
//! Each sample's mounts are its own (rates, and with them the curves, which scale with the
//! static rate; positions; orientations), and so is its load where the sweep varies the
//! mass or the CG: `F` is [`case_load`] of the sample's mass and CG (the point loads' and
//! the accelerations' parts follow them; the engine torque does not depend on them). The
//! optimizer's load-case terms, and the sweep's `max_static_deflection_m`, use the nominal
//! loads. Cases are solved in the order of `load_solve::solve_all`, a `start_from` case
//! from the sample's equilibrium of its start case, so that a sample at the nominal values
//! gives `analyze`'s results.
//!
//! A case without equilibrium in a sample (Newton fails, a mechanism, a table that runs
//! out) counts as exceeded (`exceed` = 1) and leaves the case's other outputs empty (NaN:
//! counted in their `non_finite`, never in their statistics); `robust.json` reports how
//! many samples that was per case. Allocation-free.

use crate::load_case::{case_load, LoadCases};
use crate::load_solve::{equilibrium, mount_state};
use crate::model::{MountLayout, Powertrain, Problem};
use crate::robust::Limits;
use nalgebra::{Vector3, Vector6};

/// One output of a load case (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseOutput {
    /// Largest deflection relative to its travel limit (`lc_<c>_utilisation`).
    Utilisation,
    /// Largest deflection, m (`lc_<c>_max_deflection_m`).
    MaxDeflection,
    /// 1 if a limit is exceeded or there is no equilibrium (`lc_<c>_exceed`).
    Exceed,
    /// 1 if a snubber is engaged (`lc_<c>_snubber`).
    Snubber,
}

impl CaseOutput {
    /// The output's name for case `case`.
    pub fn name(self, case: &str) -> String {
        match self {
            CaseOutput::Utilisation => format!("lc_{case}_utilisation"),
            CaseOutput::MaxDeflection => format!("lc_{case}_max_deflection_m"),
            CaseOutput::Exceed => format!("lc_{case}_exceed"),
            CaseOutput::Snubber => format!("lc_{case}_snubber"),
        }
    }

    /// 0/1 indicators (mean = probability).
    pub const fn is_indicator(self) -> bool {
        matches!(self, CaseOutput::Exceed | CaseOutput::Snubber)
    }

    /// The specification limits: utilisation ≤ 1; none for the others.
    pub fn limits(self) -> Limits {
        Limits {
            lower: None,
            upper: (self == CaseOutput::Utilisation).then_some(1.0),
        }
    }
}

/// One case in one sample; `None` (see [`LoadCaseSweep::case`]) without equilibrium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaseOutcome {
    /// `max |d| / d_max` over the directions with a travel limit (0 without any).
    pub utilisation: f64,
    /// `max |d|`, m.
    pub max_deflection_m: f64,
    /// A travel or load limit exceeded.
    pub exceed: bool,
    /// A snubber engaged.
    pub snubber: bool,
}

/// The load cases of a sweep: the cases, their solve order and the outputs per case.
#[derive(Debug, Clone)]
pub struct LoadCaseSweep {
    /// The cases and the mounts' curves.
    pub cases: LoadCases,
    /// Solve order: the cases that start from rest, then those that start from another.
    order: Vec<usize>,
    /// The outputs of each case, in column order.
    pub outputs: Vec<CaseOutput>,
    /// Whether each sample's load follows its mass and CG.
    loads_vary: bool,
    /// `criteria.gravity`, m/s² per g.
    gravity: f64,
    vertical: Vector3<f64>,
    crank: Vector3<f64>,
}

impl LoadCaseSweep {
    /// The sweep of `cases` on `problem`; `loads_vary` when the sweep varies the mass or
    /// the CG.
    pub fn new(problem: &Problem, cases: &LoadCases, loads_vary: bool) -> Self {
        let n = cases.cases.len();
        let order = [false, true]
            .into_iter()
            .flat_map(|pass| (0..n).filter(move |&j| cases.cases[j].start_from.is_some() == pass))
            .collect();
        let limited = cases
            .mounts
            .iter()
            .any(|m| m.max_deflection_m.iter().any(Option::is_some));
        let mut outputs = Vec::with_capacity(4);
        if limited {
            outputs.push(CaseOutput::Utilisation);
        }
        outputs.extend([
            CaseOutput::MaxDeflection,
            CaseOutput::Exceed,
            CaseOutput::Snubber,
        ]);
        Self {
            cases: cases.clone(),
            order,
            outputs,
            loads_vary,
            gravity: problem.criteria.gravity,
            vertical: problem.axes.vertical.into_inner(),
            crank: problem.axes.crank.into_inner(),
        }
    }

    /// Values per sample: outputs per case × cases.
    pub fn width(&self) -> usize {
        self.outputs.len() * self.cases.cases.len()
    }

    /// The case names, in case order.
    pub fn names(&self) -> Vec<String> {
        self.cases.cases.iter().map(|c| c.name.clone()).collect()
    }

    /// Case `j` for one sample's powertrain and layout, Newton from `start`: its outcome
    /// and equilibrium, `None` without equilibrium. Allocation-free.
    pub fn case(
        &self,
        j: usize,
        pt: &Powertrain,
        layout: &MountLayout,
        start: &Vector6<f64>,
    ) -> Option<(CaseOutcome, Vector6<f64>)> {
        let case = &self.cases.cases[j];
        let cg = &pt.cg;
        let load = if self.loads_vary {
            case_load(
                pt.mass * self.gravity,
                &self.vertical,
                &self.crank,
                cg,
                case,
            )
        } else {
            case.load
        };
        // The case's name only names errors, which are not kept: "" allocates nothing.
        let e = equilibrium(layout, &self.cases.mounts, cg, &load, start, "").ok()?;
        let mut o = CaseOutcome {
            utilisation: 0.0,
            max_deflection_m: 0.0,
            exceed: false,
            snubber: false,
        };
        for (i, c) in self.cases.mounts.iter().enumerate() {
            let (shapes, d) = mount_state(layout, c, i, cg, &e.q);
            let k = layout.mounts[i].rate.static_rates();
            for a in 0..3 {
                if shapes[a].beyond_end_m > 0.0 {
                    return None; // the curve runs out: no equilibrium on it
                }
                let x = d[a].abs();
                o.max_deflection_m = o.max_deflection_m.max(x);
                if let Some(l) = c.max_deflection_m[a] {
                    o.utilisation = o.utilisation.max(x / l);
                    o.exceed |= x > l;
                }
                if let Some(l) = c.max_force_n[a] {
                    o.exceed |= (k[a] * shapes[a].g).abs() > l;
                }
                o.snubber |= shapes[a].snubber_m > 0.0;
            }
        }
        Some((o, e.q))
    }

    /// Every case for one sample into `out` ([`Self::width`] values, case by case in
    /// [`Self::outputs`] order); `q` (one per case) is scratch for the equilibria.
    /// Allocation-free.
    pub fn fill(
        &self,
        pt: &Powertrain,
        layout: &MountLayout,
        q: &mut [Vector6<f64>],
        out: &mut [f64],
    ) {
        let w = self.outputs.len();
        for &j in &self.order {
            let start = match self.cases.cases[j].start_from {
                Some(s) => q[s],
                None => Vector6::zeros(),
            };
            let result = self.case(j, pt, layout, &start);
            q[j] = result.map_or(Vector6::zeros(), |r| r.1);
            let o = result.map(|r| r.0);
            let indicator = |b: bool| f64::from(u8::from(b));
            for (slot, kind) in out[j * w..(j + 1) * w].iter_mut().zip(&self.outputs) {
                *slot = match (kind, &o) {
                    (CaseOutput::Exceed, None) => 1.0,
                    (_, None) => f64::NAN,
                    (CaseOutput::Utilisation, Some(o)) => o.utilisation,
                    (CaseOutput::MaxDeflection, Some(o)) => o.max_deflection_m,
                    (CaseOutput::Exceed, Some(o)) => indicator(o.exceed),
                    (CaseOutput::Snubber, Some(o)) => indicator(o.snubber),
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{from_str, Format, LoadedProblem};

    /// `problems/load-cases.toml` with `edit` applied to its text.
    fn problem(edit: impl Fn(&str) -> String) -> LoadedProblem {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/load-cases.toml");
        let text = edit(&std::fs::read_to_string(path).unwrap());
        from_str(&text, Format::Toml, path.as_ref()).unwrap()
    }

    #[test]
    fn utilisation_only_where_a_travel_limit_exists() {
        let p = problem(str::to_string);
        let lc = LoadCaseSweep::new(&p.problem, p.load_cases.as_ref().unwrap(), false);
        assert_eq!(lc.outputs[0], CaseOutput::Utilisation);
        assert_eq!(lc.width(), 4 * lc.cases.cases.len());
        assert_eq!(CaseOutput::Exceed.name("curb"), "lc_curb_exceed");
        assert_eq!(CaseOutput::Utilisation.limits().upper, Some(1.0));
        assert_eq!(CaseOutput::MaxDeflection.limits(), Limits::default());
        let none = problem(|t| {
            t.lines()
                .filter(|l| !l.starts_with("max_deflection_mm"))
                .collect::<Vec<_>>()
                .join("\n")
        });
        let lc = LoadCaseSweep::new(&none.problem, none.load_cases.as_ref().unwrap(), false);
        assert_eq!(
            lc.outputs,
            [
                CaseOutput::MaxDeflection,
                CaseOutput::Exceed,
                CaseOutput::Snubber
            ]
        );
    }

    /// With the loads following the sample (mass or CG toleranced) the curb load is the
    /// sample's weight: on linear mounts twice the mass deflects twice as far; with the
    /// nominal loads the mass does not matter.
    #[test]
    fn the_sample_s_own_mass_loads_the_mounts_when_it_varies() {
        let p = problem(|t| {
            t.lines()
                .filter(|l| {
                    !["curve.", "max_deflection_mm", "max_force_n"]
                        .iter()
                        .any(|k| l.starts_with(k))
                })
                .collect::<Vec<_>>()
                .join("\n")
        });
        let cases = p.load_cases.as_ref().unwrap();
        let curb = cases.cases.iter().position(|c| c.name == "curb").unwrap();
        let mut heavy = p.powertrain.clone();
        heavy.mass *= 2.0;
        let start = Vector6::zeros();
        let at = |vary: bool, pt: &Powertrain| {
            let lc = LoadCaseSweep::new(&p.problem, cases, vary);
            lc.case(curb, pt, &p.layout, &start).unwrap().0
        };
        let nominal = at(true, &p.powertrain);
        assert_eq!(nominal, at(false, &p.powertrain));
        assert!(nominal.max_deflection_m > 1e-4 && !nominal.snubber);
        let twice = at(true, &heavy).max_deflection_m;
        assert!(
            (twice - 2.0 * nominal.max_deflection_m).abs() <= 1e-12 * twice,
            "{twice} vs 2 × {}",
            nominal.max_deflection_m
        );
        assert_eq!(at(false, &heavy), nominal);
    }
}
