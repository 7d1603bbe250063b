//! The default search strategy: multi-start SPSO-2011, then bounded Nelder–Mead polish.
//!
//! Budget `B` objective evaluations, split as follows:
//!
//! 1. **Swarm phase** (`⌈swarm_fraction·B⌉` evaluations, at least one swarm
//!    initialisation): swarms are run one after the other; swarm `r` (restart index,
//!    from 0) draws from its own ChaCha8 stream `(seed, r)`. A swarm ends when it
//!    stagnates ([`super::spso`]), or when the swarm phase cannot pay for another whole
//!    iteration (`S` evaluations); then the next restart starts, up to `max_restarts`.
//!    From each finished swarm, the best `polish_count` mutually distinct personal
//!    bests become candidates.
//! 2. **Polish phase** (the rest): the best `polish_count` candidates that are mutually
//!    at least `polish_distinct` apart (L∞ norm, box units) are polished in order of
//!    cost by Nelder–Mead in the box transform ([`super::nelder_mead`]). Each gets the
//!    remaining budget divided by the number of candidates left; a polish ends when its
//!    simplex converges (cost standard deviation below `nm_sd_tolerance`) or when one
//!    more iteration (worst case `n + 2` evaluations) would exceed its share.
//!
//! The evaluation count never exceeds `B`: every iteration is only started when its
//! worst-case cost fits.
//!
//! Between two iterations the strategy checks the stop flag, reports progress and,
//! if due, writes a [`Checkpoint`]. The solvers are driven through argmin's
//! [`Solver`] interface the way argmin's `Executor` does it (`init`, then repeatedly
//! `terminate_internal` → `next_iter` → `update` → `increment_iter`); the `Executor`
//! itself cannot pause between iterations, which checkpoints and the stop flag need.
//!
//! Everything random descends from `seed`, and every evaluation is bit-deterministic
//! ([`super::objective`]), so a search is reproducible bit for bit, across thread
//! counts and across checkpoint/resume.

use std::sync::atomic::Ordering;
use std::time::Instant;

use argmin::core::{PopulationState, Problem, Solver, State, TerminationStatus};

use super::checkpoint::Checkpoint;
use super::config::SearchConfig;
use super::control::{ProgressInfo, RunControl};
use super::nelder_mead::{box_nelder_mead, to_box_point, BoxCost, NmState};
use super::objective::{BatchObjective, Evaluator};
use super::result::{PhaseEnd, PhaseInfo, PhaseKind, SearchResult};
use super::spso::Spso;
use super::state::{Candidate, Phase, PolishRun, SearchState, SwarmRun};
use super::SearchError;

/// Picks up to `count` candidates, best first, each at least `distinct` (L∞) from the
/// ones already picked. Sorting is stable, so ties keep their order (determinism).
fn distinct_best(mut pool: Vec<Candidate>, count: usize, distinct: f64) -> Vec<Candidate> {
    pool.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let mut picked: Vec<Candidate> = Vec::with_capacity(count);
    for c in pool {
        if picked.len() >= count {
            break;
        }
        let far = picked.iter().all(|p| {
            p.point
                .iter()
                .zip(&c.point)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                >= distinct
        });
        if far {
            picked.push(c);
        }
    }
    picked
}

fn solver_err(e: argmin::core::Error) -> SearchError {
    SearchError::Solver(e.to_string())
}

fn cost_count<O>(p: &Problem<O>) -> u64 {
    p.counts.get("cost_count").copied().unwrap_or(0)
}

/// A search bound to an objective: start it with [`Search::new`] or continue one with
/// [`Search::resume`], then [`Search::run`] (again after an interruption, if wanted).
pub struct Search<'a, B: ?Sized> {
    evaluator: Evaluator<'a, B>,
    state: SearchState,
}

impl<'a, B: BatchObjective + ?Sized> Search<'a, B> {
    /// A new search of `objective` with `config` (validated).
    pub fn new(objective: &'a B, config: SearchConfig) -> Result<Self, SearchError> {
        config.validate()?;
        let evaluator = Evaluator::new(objective, config.chunk, config.penalty)?;
        let state = SearchState {
            dim: objective.dim(),
            config,
            evaluations: 0,
            iterations: 0,
            swarm_evaluations: 0,
            round: 0,
            swarm_limit: 0,
            next_restart: 0,
            refining: false,
            refine_from: 0.0,
            best: None,
            history: Vec::new(),
            phases: Vec::new(),
            candidates: Vec::new(),
            phase: Phase::Swarm {
                restart: 0,
                run: None,
            },
        };
        let mut state = state;
        state.swarm_limit = state.config.swarm_budget();
        Ok(Self { evaluator, state })
    }

    /// Continues the search saved in `checkpoint` (the objective must have its dimension).
    pub fn resume(objective: &'a B, checkpoint: Checkpoint) -> Result<Self, SearchError> {
        let state = checkpoint.state;
        if state.dim != objective.dim() {
            return Err(SearchError::DimensionMismatch {
                expected: state.dim,
                got: objective.dim(),
            });
        }
        state.config.validate()?;
        let evaluator = Evaluator::new(objective, state.config.chunk, state.config.penalty)?;
        Ok(Self { evaluator, state })
    }

    /// The current state as a checkpoint (taken at an iteration boundary).
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint::new(self.state.clone())
    }

    /// Whether the strategy has finished.
    pub fn is_finished(&self) -> bool {
        self.state.is_done()
    }

    /// Runs until the strategy finishes or the stop flag is raised.
    pub fn run(&mut self, control: &mut RunControl<'_>) -> Result<SearchResult, SearchError> {
        let mut swarm_problem = Problem::new(self.evaluator);
        let mut nm_problem = Problem::new(BoxCost::new(self.evaluator));
        let mut last_checkpoint = Instant::now();
        let mut interrupted = false;
        loop {
            if self.state.is_done() {
                break;
            }
            if control.stop.is_some_and(|f| f.load(Ordering::SeqCst)) {
                interrupted = true;
                break;
            }
            if !self.advance(&mut swarm_problem, &mut nm_problem)? {
                continue;
            }
            self.state.iterations += 1;
            if let (Some(progress), Some(phase), Some(best)) = (
                control.progress.as_mut(),
                self.state.current_kind(),
                self.state.best.as_ref(),
            ) {
                progress.update(&ProgressInfo {
                    phase,
                    evaluations: self.state.evaluations,
                    budget: self.state.config.budget,
                    iterations: self.state.iterations,
                    best_cost: best.cost,
                    done_fraction: self.state.evaluations as f64 / self.state.config.budget as f64,
                });
            }
            if let Some(policy) = &control.checkpoint {
                let by_iter = policy
                    .every_iterations()
                    .is_some_and(|k| self.state.iterations.is_multiple_of(k));
                let by_time = policy
                    .every()
                    .is_some_and(|t| last_checkpoint.elapsed() >= t);
                if by_iter || by_time {
                    self.checkpoint()
                        .with_run(policy.run().cloned())
                        .save(policy.path())?;
                    last_checkpoint = Instant::now();
                }
            }
        }
        if let Some(policy) = &control.checkpoint {
            self.checkpoint()
                .with_run(policy.run().cloned())
                .save(policy.path())?;
        }
        Ok(self.result(interrupted))
    }

    /// The result so far (`interrupted` marks the current phase as interrupted).
    pub fn result(&self, interrupted: bool) -> SearchResult {
        let s = &self.state;
        let mut phases = s.phases.clone();
        if interrupted {
            if let Some(kind) = s.current_kind() {
                let mut u = vec![0.0; s.dim];
                let info = match &s.phase {
                    Phase::Swarm { run: Some(r), .. } => Some(PhaseInfo {
                        kind,
                        evaluations: r.evaluations,
                        iterations: r.iterations,
                        best_cost: r.solver.best_cost(),
                        best_point: r.solver.best_position().to_vec(),
                        end: PhaseEnd::Interrupted,
                    }),
                    Phase::Polish { run: Some(r), .. } => r.state.get_best_param().map(|t| {
                        to_box_point(t, &mut u);
                        PhaseInfo {
                            kind,
                            evaluations: r.evaluations,
                            iterations: r.iterations,
                            best_cost: r.state.get_best_cost(),
                            best_point: u.clone(),
                            end: PhaseEnd::Interrupted,
                        }
                    }),
                    _ => None,
                };
                phases.extend(info);
            }
        }
        let (best_point, best_cost) = match &s.best {
            Some(b) => (b.point.clone(), b.cost),
            None => (vec![f64::NAN; s.dim], f64::NAN),
        };
        SearchResult {
            best_point,
            best_cost,
            evaluations: s.evaluations,
            iterations: s.iterations,
            interrupted,
            phases,
            history: s.history.clone(),
        }
    }

    /// Performs phase transitions until one iteration (or initialisation) has been
    /// run; returns `false` if the strategy reached `Done` without running one.
    fn advance(
        &mut self,
        swarm_problem: &mut Problem<Evaluator<'a, B>>,
        nm_problem: &mut Problem<BoxCost<'a, B>>,
    ) -> Result<bool, SearchError> {
        loop {
            let phase = std::mem::replace(&mut self.state.phase, Phase::Done);
            let (phase, iterated) = match phase {
                Phase::Done => return Ok(false),
                Phase::Swarm { restart, run } => self.swarm_step(restart, run, swarm_problem)?,
                Phase::Polish { queue, index, run } => {
                    self.polish_step(queue, index, run, nm_problem)?
                }
            };
            self.state.phase = phase;
            if iterated {
                return Ok(true);
            }
        }
    }

    fn swarm_step(
        &mut self,
        restart: u64,
        run: Option<Box<SwarmRun>>,
        problem: &mut Problem<Evaluator<'a, B>>,
    ) -> Result<(Phase, bool), SearchError> {
        let cfg = &self.state.config;
        let s = cfg.swarm.swarm_size as u64;
        let left = self
            .state
            .swarm_limit
            .saturating_sub(self.state.evaluations);
        match run {
            None => {
                if left < s || restart >= cfg.max_restarts {
                    return Ok((self.start_polish(restart), false));
                }
                let mut solver = Spso::new(self.state.dim, cfg.swarm.clone(), cfg.seed, restart)?;
                let before = solver.evaluations();
                let (mut state, _) = solver
                    .init(problem, PopulationState::new())
                    .map_err(solver_err)?;
                state.update();
                let used = solver.evaluations() - before;
                self.state.evaluations += used;
                self.state.swarm_evaluations += used;
                self.state
                    .record(solver.best_position(), solver.best_cost());
                let run = SwarmRun {
                    solver,
                    state,
                    evaluations: used,
                    iterations: 0,
                };
                Ok((
                    Phase::Swarm {
                        restart,
                        run: Some(Box::new(run)),
                    },
                    true,
                ))
            }
            Some(mut r) => {
                let end = if let TerminationStatus::Terminated(_) =
                    Solver::<Evaluator<'a, B>, _>::terminate_internal(&mut r.solver, &r.state)
                {
                    Some(PhaseEnd::Stagnated)
                } else if r.iterations >= cfg.swarm_iterations {
                    Some(PhaseEnd::IterationLimit)
                } else if left < s {
                    Some(PhaseEnd::BudgetExhausted)
                } else {
                    None
                };
                if let Some(end) = end {
                    self.finish_swarm(restart, &r, end);
                    return Ok((
                        Phase::Swarm {
                            restart: restart + 1,
                            run: None,
                        },
                        false,
                    ));
                }
                let before = r.solver.evaluations();
                let (mut state, _) = r.solver.next_iter(problem, r.state).map_err(solver_err)?;
                state.update();
                state.increment_iter();
                r.state = state;
                let used = r.solver.evaluations() - before;
                r.evaluations += used;
                r.iterations += 1;
                self.state.evaluations += used;
                self.state.swarm_evaluations += used;
                self.state
                    .record(r.solver.best_position(), r.solver.best_cost());
                Ok((
                    Phase::Swarm {
                        restart,
                        run: Some(r),
                    },
                    true,
                ))
            }
        }
    }

    fn finish_swarm(&mut self, restart: u64, r: &SwarmRun, end: PhaseEnd) {
        let cfg = &self.state.config;
        let pool: Vec<Candidate> = r
            .solver
            .personal_bests()
            .map(|(p, c)| Candidate {
                point: p.to_vec(),
                cost: c,
            })
            .collect();
        let picked = distinct_best(pool, cfg.polish_count, cfg.polish_distinct);
        self.state.candidates.extend(picked);
        self.state.phases.push(PhaseInfo {
            kind: PhaseKind::Swarm { restart },
            evaluations: r.evaluations,
            iterations: r.iterations,
            best_cost: r.solver.best_cost(),
            best_point: r.solver.best_position().to_vec(),
            end,
        });
    }

    fn start_polish(&mut self, next_restart: u64) -> Phase {
        self.state.next_restart = next_restart;
        let cfg = &self.state.config;
        let pool = std::mem::take(&mut self.state.candidates);
        let queue = distinct_best(pool, cfg.polish_count, cfg.polish_distinct);
        Phase::Polish {
            queue,
            index: 0,
            run: None,
        }
    }

    fn polish_step(
        &mut self,
        queue: Vec<Candidate>,
        index: usize,
        run: Option<Box<PolishRun>>,
        problem: &mut Problem<BoxCost<'a, B>>,
    ) -> Result<(Phase, bool), SearchError> {
        let n = self.state.dim as u64;
        let cfg = &self.state.config;
        // Worst-case costs: initial simplex n+1, one iteration n+2 (reflection,
        // contraction, shrink of n vertices).
        let (init_cost, iter_cost) = (n + 1, n + 2);
        match run {
            None => {
                // Outside the refinement, the refinement's reserve is not available.
                let reserve = if self.state.refining {
                    0
                } else {
                    (cfg.refine_fraction * cfg.budget as f64).ceil() as u64
                };
                let left = (cfg.budget - self.state.evaluations).saturating_sub(reserve);
                if index >= queue.len() || left < init_cost + iter_cost {
                    return Ok((self.next_round(), false));
                }
                let share = left / (queue.len() - index) as u64;
                let allowance = if share >= init_cost + iter_cost {
                    share
                } else {
                    left
                };
                let mut solver =
                    box_nelder_mead(&queue[index].point, cfg.nm_step, cfg.nm_sd_tolerance)?;
                let before = cost_count(problem);
                let (mut state, _) = solver.init(problem, NmState::new()).map_err(solver_err)?;
                state.update();
                let used = cost_count(problem) - before;
                self.state.evaluations += used;
                let mut run = PolishRun {
                    solver,
                    state,
                    evaluations: used,
                    iterations: 0,
                    allowance,
                };
                self.record_polish(&mut run);
                Ok((
                    Phase::Polish {
                        queue,
                        index,
                        run: Some(Box::new(run)),
                    },
                    true,
                ))
            }
            Some(mut r) => {
                let end = if let TerminationStatus::Terminated(_) =
                    Solver::<BoxCost<'a, B>, _>::terminate_internal(&mut r.solver, &r.state)
                {
                    Some(PhaseEnd::Converged)
                } else if r.evaluations + iter_cost > r.allowance {
                    Some(PhaseEnd::BudgetExhausted)
                } else {
                    None
                };
                if let Some(end) = end {
                    let mut u = vec![0.0; self.state.dim];
                    if let Some(t) = r.state.get_best_param() {
                        to_box_point(t, &mut u);
                    }
                    self.state.phases.push(PhaseInfo {
                        kind: PhaseKind::Polish { candidate: index },
                        evaluations: r.evaluations,
                        iterations: r.iterations,
                        best_cost: r.state.get_best_cost(),
                        best_point: u,
                        end,
                    });
                    return Ok((
                        Phase::Polish {
                            queue,
                            index: index + 1,
                            run: None,
                        },
                        false,
                    ));
                }
                let before = cost_count(problem);
                let (mut state, _) = r.solver.next_iter(problem, r.state).map_err(solver_err)?;
                state.update();
                state.increment_iter();
                r.state = state;
                let used = cost_count(problem) - before;
                r.evaluations += used;
                r.iterations += 1;
                self.state.evaluations += used;
                self.record_polish(&mut r);
                Ok((
                    Phase::Polish {
                        queue,
                        index,
                        run: Some(r),
                    },
                    true,
                ))
            }
        }
    }

    /// After a round's polish: start another round (new swarms on fresh streams, then
    /// their polish) if the budget left can pay for a swarm initialisation and a polish,
    /// else finish.
    fn next_round(&mut self) -> Phase {
        let cfg = &self.state.config;
        let left = cfg.budget - self.state.evaluations;
        let s = cfg.swarm.swarm_size as u64;
        let n = self.state.dim as u64;
        let reserve = (cfg.refine_fraction * cfg.budget as f64).ceil() as u64;
        let round_left = left.saturating_sub(reserve);
        if cfg.rounds
            && !self.state.refining
            && round_left >= 2 * s + 2 * (n + 2)
            && self.state.next_restart < cfg.max_restarts
        {
            self.state.round += 1;
            self.state.swarm_limit = self.state.evaluations
                + ((cfg.swarm_fraction * round_left as f64).ceil() as u64).max(s);
            return Phase::Swarm {
                restart: self.state.next_restart,
                run: None,
            };
        }
        // Refinement: Nelder–Mead restarted from the overall best while it improves
        // (a converged simplex can be degenerate; a fresh one removes that).
        let Some(best) = self.state.best.clone() else {
            return Phase::Done;
        };
        let improved = !self.state.refining
            || best.cost < self.state.refine_from - 1e-12 * best.cost.abs().max(1e-300);
        if cfg.refine_fraction <= 0.0 || !improved || left < 2 * (n + 2) {
            return Phase::Done;
        }
        self.state.refining = true;
        self.state.refine_from = best.cost;
        Phase::Polish {
            queue: vec![best],
            index: 0,
            run: None,
        }
    }

    fn record_polish(&mut self, r: &mut PolishRun) {
        let cost = r.state.get_best_cost();
        let improves = self.state.best.as_ref().is_none_or(|b| cost < b.cost);
        if improves {
            if let Some(t) = r.state.get_best_param() {
                let mut u = vec![0.0; t.len()];
                to_box_point(t, &mut u);
                self.state.record(&u, cost);
            }
        }
    }
}

/// Runs a new search of `objective` with `config` (see the module docs).
pub fn search<B: BatchObjective + ?Sized>(
    objective: &B,
    config: SearchConfig,
    control: &mut RunControl<'_>,
) -> Result<SearchResult, SearchError> {
    Search::new(objective, config)?.run(control)
}

/// Continues the search saved in `checkpoint` to its end (or the next stop).
pub fn resume<B: BatchObjective + ?Sized>(
    objective: &B,
    checkpoint: Checkpoint,
    control: &mut RunControl<'_>,
) -> Result<SearchResult, SearchError> {
    Search::resume(objective, checkpoint)?.run(control)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::objective::PointwiseObjective;

    fn sphere(u: &[f64]) -> f64 {
        u.iter()
            .enumerate()
            .map(|(i, x)| (x - 0.2 - 0.05 * i as f64).powi(2))
            .sum()
    }

    #[test]
    fn setters_validate() {
        let c = SearchConfig::default();
        assert!(c.clone().with_budget(0).is_err());
        assert!(c.clone().with_swarm_fraction(0.0).is_err());
        assert!(c.clone().with_swarm_fraction(1.5).is_err());
        assert!(c.clone().with_max_restarts(0).is_err());
        assert!(c.clone().with_polish_distinct(-1.0).is_err());
        assert!(c.clone().with_nm_step(0.0).is_err());
        assert!(c.clone().with_nm_sd_tolerance(f64::NAN).is_err());
        assert!(c.clone().with_chunk(0).is_err());
        assert!(c.clone().with_penalty(f64::INFINITY).is_err());
        assert!(c.clone().with_swarm_size(1).is_err());
        let small = c.clone().with_budget(10).unwrap();
        assert!(small.validate().is_err());
        // A deserialised configuration is checked field by field too.
        let mut v = serde_json::to_value(&c).unwrap();
        v["nm_step"] = serde_json::json!(-1.0);
        let bad: SearchConfig = serde_json::from_value(v).unwrap();
        assert!(bad.validate().is_err());
        assert!(c.validate().is_ok());
        let f = PointwiseObjective::new(2, sphere);
        assert!(Search::new(&f, small).is_err());
    }

    #[test]
    fn distinct_selection() {
        let pool = vec![
            Candidate {
                point: vec![0.5, 0.5],
                cost: 3.0,
            },
            Candidate {
                point: vec![0.1, 0.1],
                cost: 1.0,
            },
            Candidate {
                point: vec![0.12, 0.1],
                cost: 2.0,
            },
            Candidate {
                point: vec![0.9, 0.9],
                cost: 4.0,
            },
        ];
        let p = distinct_best(pool, 2, 0.05);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].cost, 1.0);
        assert_eq!(p[1].cost, 3.0);
    }

    #[test]
    fn phases_add_up_and_history_is_monotone() {
        let f = PointwiseObjective::new(3, sphere);
        let cfg = SearchConfig::default()
            .with_budget(6000)
            .unwrap()
            .with_seed(5);
        let r = search(&f, cfg, &mut RunControl::new()).unwrap();
        assert!(!r.interrupted);
        let total: u64 = r.phases.iter().map(|p| p.evaluations).sum();
        assert_eq!(total, r.evaluations);
        assert!(r.evaluations <= 6000);
        for w in r.history.windows(2) {
            assert!(w[1].best_cost < w[0].best_cost);
            assert!(w[1].evaluations >= w[0].evaluations);
        }
        assert_eq!(r.history.last().unwrap().best_cost, r.best_cost);
        assert!(r.phases.iter().any(|p| p.kind.name() == "polish"));
        assert!(r.best_cost < 1e-9, "{r:?}");
    }
}
