//! Standard particle swarm optimisation, SPSO-2011 style, as an argmin [`Solver`].
//!
//! The swarm of `S` particles lives in the unit box `[0,1]ⁿ`. Particle `i` has a
//! position `xᵢ`, a velocity `vᵢ` and its best visited position `pᵢ` (cost `f(pᵢ)`).
//! Per iteration (Zambrano-Bigiarini, Clerc & Rojas, "Standard Particle Swarm
//! Optimisation 2011 at CEC-2013", IEEE CEC 2013, eqs. 4–8; Clerc, "Standard
//! Particle Swarm Optimisation", 2012, HAL hal-00764996):
//!
//! 1. `lᵢ` = best `pₖ` among the informants of `i` (itself included).
//! 2. Centre of gravity `Gᵢ = xᵢ + c·(pᵢ + lᵢ − 2xᵢ)/3`, or `Gᵢ = xᵢ + c·(pᵢ − xᵢ)/2`
//!    when `lᵢ = pᵢ` (the particle is its own best informant).
//! 3. `x'ᵢ` random in the hypersphere `H(Gᵢ, r = ‖Gᵢ − xᵢ‖)`: direction uniform (a
//!    normalised standard normal vector), which makes the update rotation-invariant;
//!    distance from `Gᵢ` by default `r·U` ([`RadiusLaw::UniformRadius`]), or `r·U^{1/n}`
//!    (uniform in volume, [`RadiusLaw::UniformVolume`]).
//! 4. `vᵢ ← w·vᵢ + x'ᵢ − xᵢ`, clamped component-wise to `|v| ≤ v_max`;
//!    `xᵢ ← xᵢ + vᵢ`.
//! 5. Bounds: a component leaving `[0,1]` is clamped to the face and its velocity
//!    reversed and halved (`v ← −v/2`), as in SPSO-2011.
//!
//! with `w = 1/(2 ln 2) ≈ 0.721` and `c = 1/2 + ln 2 ≈ 1.193`.
//! Adaptive random topology: each particle informs itself and `K` (default 3)
//! particles drawn at random; the links are redrawn after every iteration in which
//! the swarm's best cost did not improve.
//!
//! Departures from the reference code: the swarm is updated synchronously (all moves,
//! then one batch evaluation; the reference moves and evaluates particles one by one in
//! a random order), so that one iteration is one batch for the parallel evaluator; the
//! random topology draws exactly `K` informees per particle (the reference links each
//! pair with probability `1 − (1 − 1/S)^K`, the same on average); velocities are clamped
//! to `v_max` (the reference does not clamp) and steps below 1e-150 are flushed to zero.
//!
//! Stagnation: if the best cost has not improved by more than
//! `stall_tolerance·|f_ref|` during `stall_iterations` iterations, [`Solver::terminate`]
//! reports `SolverConverged`; the multi-start strategy then starts a new swarm.
//!
//! Randomness: one `ChaCha8Rng`, seeded from `(seed, stream)`; all draws are made in a
//! fixed order on the calling thread, so a run is reproducible bit for bit. The whole
//! solver is serde-serialisable (RNG included) for checkpoints.
//!
//! argmin state: [`PopulationState<Vec<f64>, f64>`]. After every iteration its
//! `individual` is the swarm's best position and `cost` its cost; the population itself
//! stays inside the solver (flat arrays, no allocation per iteration).

use argmin::core::{PopulationState, Problem, Solver, TerminationReason, TerminationStatus, KV};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::objective::{BatchObjective, Evaluator};
use super::SearchError;

/// Velocities and centre offsets below this (box units) are set to zero. Far below any
/// meaningful step, and it keeps every product of two such numbers a normal float.
const TINY: f64 = 1e-150;

/// Settings of one SPSO-2011 swarm (all quantities dimensionless, in box units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpsoConfig {
    /// Number of particles `S` (default 40).
    pub swarm_size: usize,
    /// Number of particles each particle informs when the topology is redrawn, `K` (default 3).
    pub informants: usize,
    /// Inertia weight `w` (default `1/(2 ln 2)`).
    pub inertia: f64,
    /// Acceleration `c` (default `1/2 + ln 2`).
    pub acceleration: f64,
    /// Velocity clamp per component, in box units (default 0.5).
    pub max_velocity: f64,
    /// Iterations without significant improvement before the swarm reports stagnation (default 150).
    pub stall_iterations: u64,
    /// Relative improvement of the best cost that counts as significant (default 1e-9).
    pub stall_tolerance: f64,
    /// How the distance of `x'` from `G` is drawn (default [`RadiusLaw::UniformRadius`]).
    pub radius_law: RadiusLaw,
}

/// Distribution of the distance `ρ` of the sampled point `x'` from the centre `G`,
/// for a hypersphere of radius `r` in `n` dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RadiusLaw {
    /// `ρ = r·U`: uniform in radius, so samples are denser near `G`; this is also the
    /// default of Clerc's reference SPSO-2011 C code (`alea_sphere`). The default: on
    /// 10-D Rosenbrock (40 particles, 80 000 evaluations, seeds 0–9) it reached
    /// 0.037–0.051, against 7.1–109 for `UniformVolume` (`examples/swarm_probe.rs`).
    UniformRadius,
    /// `ρ = r·U^{1/n}`: uniform in the ball's volume; in high dimension almost all
    /// samples lie near the surface, which keeps the swarm exploring.
    UniformVolume,
}

impl Default for SpsoConfig {
    fn default() -> Self {
        Self {
            swarm_size: 40,
            informants: 3,
            inertia: 1.0 / (2.0 * std::f64::consts::LN_2),
            acceleration: 0.5 + std::f64::consts::LN_2,
            max_velocity: 0.5,
            stall_iterations: 150,
            stall_tolerance: 1e-9,
            radius_law: RadiusLaw::UniformRadius,
        }
    }
}

fn invalid(field: &'static str, reason: String) -> SearchError {
    SearchError::InvalidConfig { field, reason }
}

impl SpsoConfig {
    /// Checks every field; returns the first violation.
    pub fn validate(&self) -> Result<(), SearchError> {
        if self.swarm_size < 2 {
            return Err(invalid("swarm_size", "need at least 2 particles".into()));
        }
        if self.informants == 0 {
            return Err(invalid("informants", "need at least 1 informant".into()));
        }
        if !(self.inertia.is_finite() && self.inertia >= 0.0 && self.inertia < 1.0) {
            return Err(invalid(
                "inertia",
                format!("must be in [0,1), got {}", self.inertia),
            ));
        }
        if !(self.acceleration.is_finite() && self.acceleration > 0.0) {
            return Err(invalid(
                "acceleration",
                format!("must be > 0, got {}", self.acceleration),
            ));
        }
        if !(self.max_velocity.is_finite() && self.max_velocity > 0.0 && self.max_velocity <= 1.0) {
            return Err(invalid(
                "max_velocity",
                format!("must be in (0,1], got {}", self.max_velocity),
            ));
        }
        if self.stall_iterations == 0 {
            return Err(invalid("stall_iterations", "must be at least 1".into()));
        }
        if !(self.stall_tolerance.is_finite() && self.stall_tolerance >= 0.0) {
            return Err(invalid(
                "stall_tolerance",
                format!("must be >= 0, got {}", self.stall_tolerance),
            ));
        }
        Ok(())
    }
}

/// One SPSO-2011 swarm. Implements [`Solver`] for the problem [`Evaluator`] and the
/// state [`PopulationState<Vec<f64>, f64>`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Spso {
    config: SpsoConfig,
    dim: usize,
    rng: ChaCha8Rng,
    /// Positions, row-major `S × n`.
    x: Vec<f64>,
    /// Velocities, `S × n`.
    v: Vec<f64>,
    /// Personal best positions, `S × n`.
    p: Vec<f64>,
    /// Cost of the current positions (sanitised).
    fx: Vec<f64>,
    /// Cost of the personal bests.
    fp: Vec<f64>,
    /// Particles informed by particle `i`: `links[i·(K+1) .. (i+1)·(K+1)]`, itself
    /// first, then `K` drawn at random (repeats allowed).
    links: Vec<u32>,
    /// Index of the best personal best.
    best: usize,
    /// Best cost at the last significant improvement.
    stall_reference: f64,
    /// Iterations since the last significant improvement.
    stall: u64,
    /// Whether the last iteration improved the swarm's best cost.
    improved: bool,
    /// Evaluations spent by this swarm.
    evaluations: u64,
    initialised: bool,
    /// Best informant of each particle, recomputed at the start of every iteration.
    #[serde(skip)]
    best_informant: Vec<usize>,
    #[serde(skip)]
    scratch_g: Vec<f64>,
    #[serde(skip)]
    scratch_z: Vec<f64>,
}

impl Spso {
    /// A swarm over `[0,1]^dim` whose random stream is `(seed, stream)`
    /// (ChaCha8 seeded from `seed`, stream number `stream`).
    pub fn new(
        dim: usize,
        config: SpsoConfig,
        seed: u64,
        stream: u64,
    ) -> Result<Self, SearchError> {
        config.validate()?;
        if dim == 0 {
            return Err(invalid("dim", "need at least one variable".into()));
        }
        let (s, k) = (config.swarm_size, config.informants);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Ok(Self {
            config,
            dim,
            rng,
            x: vec![0.0; s * dim],
            v: vec![0.0; s * dim],
            p: vec![0.0; s * dim],
            fx: vec![0.0; s],
            fp: vec![0.0; s],
            links: vec![0; s * (k + 1)],
            best: 0,
            stall_reference: 0.0,
            stall: 0,
            improved: true,
            evaluations: 0,
            initialised: false,
            best_informant: vec![0; s],
            scratch_g: vec![0.0; dim],
            scratch_z: vec![0.0; dim],
        })
    }

    /// Settings of this swarm.
    pub fn config(&self) -> &SpsoConfig {
        &self.config
    }

    /// Number of evaluations one iteration (and the initialisation) costs: `S`.
    pub fn evaluations_per_iteration(&self) -> u64 {
        self.config.swarm_size as u64
    }

    /// Evaluations spent so far by this swarm.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Best position found (unit box); meaningless before `init`.
    pub fn best_position(&self) -> &[f64] {
        &self.p[self.best * self.dim..(self.best + 1) * self.dim]
    }

    /// Cost of [`Self::best_position`] (sanitised).
    pub fn best_cost(&self) -> f64 {
        self.fp[self.best]
    }

    /// Iterations since the last significant improvement.
    pub fn stalled_iterations(&self) -> u64 {
        self.stall
    }

    /// Personal bests `(position, cost)` of all particles.
    pub fn personal_bests(&self) -> impl Iterator<Item = (&[f64], f64)> {
        self.p.chunks_exact(self.dim).zip(self.fp.iter().copied())
    }

    fn redraw_topology(&mut self) {
        let s = self.config.swarm_size;
        let k = self.config.informants + 1;
        for i in 0..s {
            self.links[i * k] = i as u32;
            for m in 1..k {
                self.links[i * k + m] = self.rng.random_range(0..s) as u32;
            }
        }
    }

    fn find_best(&self) -> usize {
        // First index of the minimum: ties resolved by index, deterministic.
        let mut b = 0;
        for (i, &f) in self.fp.iter().enumerate() {
            if f < self.fp[b] {
                b = i;
            }
        }
        b
    }

    /// For every particle `j`, the informant with the lowest personal-best cost
    /// (`j` itself on ties with `j`, otherwise the lowest index): O(S·K).
    fn update_best_informants(&mut self) {
        let k = self.config.informants + 1;
        for (j, l) in self.best_informant.iter_mut().enumerate() {
            *l = j;
        }
        for (i, targets) in self.links.chunks_exact(k).enumerate() {
            for &t in targets {
                let t = t as usize;
                if self.fp[i] < self.fp[self.best_informant[t]] {
                    self.best_informant[t] = i;
                }
            }
        }
    }

    fn ensure_scratch(&mut self) {
        if self.scratch_g.len() != self.dim {
            self.scratch_g = vec![0.0; self.dim];
            self.scratch_z = vec![0.0; self.dim];
        }
        if self.best_informant.len() != self.config.swarm_size {
            self.best_informant = vec![0; self.config.swarm_size];
        }
    }

    /// Moves particle `j` (steps 1–5 of the module docs).
    fn move_particle(&mut self, j: usize) {
        let n = self.dim;
        let (w, c, vmax) = (
            self.config.inertia,
            self.config.acceleration,
            self.config.max_velocity,
        );
        let l = self.best_informant[j];
        let (c3, c2) = (c / 3.0, c / 2.0);
        let r = j * n..(j + 1) * n;
        let mut radius2 = 0.0;
        for d in 0..n {
            let x = self.x[r.start + d];
            let p = self.p[r.start + d];
            let g = if l != j {
                let lb = self.p[l * n + d];
                x + c3 * (p + lb - 2.0 * x)
            } else {
                x + c2 * (p - x)
            };
            // Flush differences below TINY to zero: in a collapsed swarm they decay
            // geometrically into subnormals, whose arithmetic is ~100× slower.
            let dg = if (g - x).abs() < TINY { 0.0 } else { g - x };
            self.scratch_g[d] = x + dg;
            radius2 += dg * dg;
        }
        let mut znorm2 = 0.0;
        for d in 0..n {
            let z: f64 = self.rng.sample(StandardNormal);
            self.scratch_z[d] = z;
            znorm2 += z * z;
        }
        let u: f64 = self.rng.random();
        let radial = match self.config.radius_law {
            RadiusLaw::UniformRadius => u,
            RadiusLaw::UniformVolume => u.powf(1.0 / n as f64),
        };
        let scale = if znorm2 > 0.0 {
            radius2.sqrt() * radial / znorm2.sqrt()
        } else {
            0.0
        };
        for d in 0..n {
            let k = r.start + d;
            let xp = self.scratch_g[d] + scale * self.scratch_z[d];
            let mut v = (w * self.v[k] + xp - self.x[k]).clamp(-vmax, vmax);
            if v.abs() < TINY {
                v = 0.0;
            }
            let mut x = self.x[k] + v;
            if x < 0.0 {
                x = 0.0;
                v *= -0.5;
            } else if x > 1.0 {
                x = 1.0;
                v *= -0.5;
            }
            self.x[k] = x;
            self.v[k] = v;
        }
    }

    fn evaluate<B: BatchObjective + ?Sized>(
        &mut self,
        problem: &mut Problem<Evaluator<'_, B>>,
    ) -> Result<(), argmin::core::Error> {
        let s = self.config.swarm_size;
        let (x, fx) = (&self.x, &mut self.fx);
        problem.bulk_problem("cost_count", s, |ev| {
            ev.eval(x, fx);
            Ok(())
        })?;
        self.evaluations += s as u64;
        Ok(())
    }

    fn write_state(
        &self,
        mut state: PopulationState<Vec<f64>, f64>,
    ) -> PopulationState<Vec<f64>, f64> {
        // Reuse the individual's buffer: no allocation per iteration.
        let mut ind = state.take_individual().unwrap_or_default();
        ind.clear();
        ind.extend_from_slice(self.best_position());
        state.individual(ind).cost(self.best_cost())
    }
}

impl<B: BatchObjective + ?Sized> Solver<Evaluator<'_, B>, PopulationState<Vec<f64>, f64>> for Spso {
    fn name(&self) -> &str {
        "SPSO-2011"
    }

    fn init(
        &mut self,
        problem: &mut Problem<Evaluator<'_, B>>,
        state: PopulationState<Vec<f64>, f64>,
    ) -> Result<(PopulationState<Vec<f64>, f64>, Option<KV>), argmin::core::Error> {
        let pdim = problem
            .problem
            .as_ref()
            .map(|e| e.dim())
            .unwrap_or(self.dim);
        if pdim != self.dim {
            return Err(argmin::argmin_error!(
                InvalidParameter,
                format!(
                    "SPSO built for {} variables, objective has {pdim}",
                    self.dim
                )
            ));
        }
        if self.initialised {
            return Ok((self.write_state(state), None));
        }
        self.ensure_scratch();
        let vmax = self.config.max_velocity;
        for k in 0..self.x.len() {
            let x: f64 = self.rng.random();
            let v: f64 = self.rng.random_range(-x..=1.0 - x);
            self.x[k] = x;
            self.v[k] = v.clamp(-vmax, vmax);
        }
        self.evaluate(problem)?;
        self.p.copy_from_slice(&self.x);
        self.fp.copy_from_slice(&self.fx);
        self.best = self.find_best();
        self.redraw_topology();
        self.improved = true;
        self.stall_reference = self.best_cost();
        self.stall = 0;
        self.initialised = true;
        Ok((self.write_state(state), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<Evaluator<'_, B>>,
        state: PopulationState<Vec<f64>, f64>,
    ) -> Result<(PopulationState<Vec<f64>, f64>, Option<KV>), argmin::core::Error> {
        if !self.initialised {
            return Err(argmin::argmin_error!(
                NotInitialized,
                "SPSO: next_iter before init"
            ));
        }
        self.ensure_scratch();
        if !self.improved {
            self.redraw_topology();
        }
        self.update_best_informants();
        for j in 0..self.config.swarm_size {
            self.move_particle(j);
        }
        self.evaluate(problem)?;
        let n = self.dim;
        let old_best = self.best_cost();
        for j in 0..self.config.swarm_size {
            if self.fx[j] < self.fp[j] {
                self.fp[j] = self.fx[j];
                let r = j * n..(j + 1) * n;
                self.p[r.clone()].copy_from_slice(&self.x[r]);
            }
        }
        self.best = self.find_best();
        let new_best = self.best_cost();
        self.improved = new_best < old_best;
        let threshold =
            self.stall_reference - self.config.stall_tolerance * self.stall_reference.abs();
        if new_best < threshold {
            self.stall_reference = new_best;
            self.stall = 0;
        } else {
            self.stall += 1;
        }
        // No KV for observers: building one allocates, and this is the hot loop.
        // Observers see the state (best cost, iteration, best individual).
        Ok((self.write_state(state), None))
    }

    fn terminate(&mut self, _state: &PopulationState<Vec<f64>, f64>) -> TerminationStatus {
        if self.initialised && self.stall >= self.config.stall_iterations {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::objective::PointwiseObjective;
    use argmin::core::{Executor, State};

    fn sphere(u: &[f64]) -> f64 {
        u.iter().map(|x| (x - 0.3) * (x - 0.3)).sum()
    }

    #[test]
    fn positions_stay_in_the_box_and_bests_are_monotone() {
        let f = PointwiseObjective::new(4, |u: &[f64]| u.iter().sum::<f64>());
        let ev = Evaluator::with_defaults(&f).unwrap();
        let mut solver = Spso::new(4, SpsoConfig::default(), 3, 0).unwrap();
        let mut problem = Problem::new(ev);
        let (mut state, _) = solver.init(&mut problem, PopulationState::new()).unwrap();
        let mut last = solver.best_cost();
        for _ in 0..50 {
            state = solver.next_iter(&mut problem, state).unwrap().0;
            assert!(solver.x.iter().all(|x| (0.0..=1.0).contains(x)));
            assert!(solver
                .v
                .iter()
                .all(|v| v.abs() <= solver.config.max_velocity));
            assert!(solver.best_cost() <= last);
            last = solver.best_cost();
        }
        assert_eq!(state.cost, solver.best_cost());
        assert_eq!(problem.counts["cost_count"], 51 * 40);
    }

    #[test]
    fn runs_under_argmin_executor() {
        let f = PointwiseObjective::new(3, sphere);
        let ev = Evaluator::with_defaults(&f).unwrap();
        let solver = Spso::new(3, SpsoConfig::default(), 1, 0).unwrap();
        let res = Executor::new(ev, solver)
            .configure(|s| s.max_iters(300))
            .ctrlc(false)
            .run()
            .unwrap();
        let best = res.state().get_best_param().unwrap();
        for x in best {
            assert!((x - 0.3).abs() < 1e-4, "{best:?}");
        }
        assert!(res.state().get_best_cost() < 1e-8);
    }

    /// Counts observer calls and checks that the best cost it sees never increases.
    struct Watch(std::rc::Rc<std::cell::RefCell<(u64, f64)>>);
    impl argmin::core::observers::Observe<PopulationState<Vec<f64>, f64>> for Watch {
        fn observe_iter(
            &mut self,
            state: &PopulationState<Vec<f64>, f64>,
            _kv: &KV,
        ) -> Result<(), argmin::core::Error> {
            let mut w = self.0.borrow_mut();
            assert!(state.get_best_cost() <= w.1);
            *w = (w.0 + 1, state.get_best_cost());
            Ok(())
        }
    }

    #[test]
    fn argmin_observers_see_every_iteration() {
        let f = PointwiseObjective::new(3, sphere);
        let ev = Evaluator::with_defaults(&f).unwrap();
        let solver = Spso::new(3, SpsoConfig::default(), 7, 0).unwrap();
        let seen = std::rc::Rc::new(std::cell::RefCell::new((0u64, f64::INFINITY)));
        let res = Executor::new(ev, solver)
            .configure(|s| s.max_iters(25))
            .add_observer(
                Watch(seen.clone()),
                argmin::core::observers::ObserverMode::Always,
            )
            .ctrlc(false)
            .run()
            .unwrap();
        assert_eq!(seen.borrow().0, 25);
        assert_eq!(seen.borrow().1, res.state().get_best_cost());
    }

    #[test]
    fn stagnation_terminates() {
        // A constant cost never improves: terminate after `stall_iterations`.
        let f = PointwiseObjective::new(2, |_: &[f64]| 1.0);
        let ev = Evaluator::with_defaults(&f).unwrap();
        let cfg = SpsoConfig {
            stall_iterations: 7,
            ..SpsoConfig::default()
        };
        let solver = Spso::new(2, cfg, 0, 0).unwrap();
        let res = Executor::new(ev, solver)
            .configure(|s| s.max_iters(1000))
            .ctrlc(false)
            .run()
            .unwrap();
        assert_eq!(res.state().get_iter(), 7);
        assert_eq!(
            res.state().get_termination_reason(),
            Some(&TerminationReason::SolverConverged)
        );
    }

    #[test]
    fn config_validation() {
        let bad = SpsoConfig {
            swarm_size: 1,
            ..SpsoConfig::default()
        };
        assert!(Spso::new(2, bad, 0, 0).is_err());
        let bad = SpsoConfig {
            inertia: 1.5,
            ..SpsoConfig::default()
        };
        assert!(bad.validate().is_err());
        assert!(Spso::new(0, SpsoConfig::default(), 0, 0).is_err());
    }
}
