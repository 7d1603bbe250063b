//! End-to-end tests of the search engine: each solver on bounded test functions with
//! known optima, determinism across thread counts, non-finite objectives, exact
//! checkpoint/resume, and the evaluation budget.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use argmin::core::{CostFunction, Executor};
use mountopt::search::nelder_mead::{polish, BoxCost};
use mountopt::search::testfns::{
    BoundaryQuadratic, Linear, NonFinite, Rastrigin, Rosenbrock, ShiftedSphere,
};
use mountopt::search::{
    resume, search, BatchObjective, Checkpoint, CheckpointPolicy, Evaluator, PhaseEnd, PhaseKind,
    ProgressInfo, RunControl, Search, SearchConfig, SearchResult, Spso, SpsoConfig,
};

fn max_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Runs one swarm through argmin's Executor for `iters` iterations.
fn swarm<B: BatchObjective>(f: &B, seed: u64, iters: u64) -> (Vec<f64>, f64) {
    let cfg = SpsoConfig {
        stall_iterations: u64::MAX,
        ..SpsoConfig::default()
    };
    let solver = Spso::new(f.dim(), cfg, seed, 0).unwrap();
    let res = Executor::new(Evaluator::with_defaults(f).unwrap(), solver)
        .configure(|s| s.max_iters(iters))
        .ctrlc(false)
        .run()
        .unwrap();
    let st = res.state();
    (st.best_individual.clone().unwrap(), st.best_cost)
}

fn json(r: &SearchResult) -> String {
    serde_json::to_string(r).unwrap()
}

// ---------------------------------------------------------------- swarm alone

#[test]
fn swarm_finds_shifted_sphere() {
    let c = vec![0.13, 0.77, 0.5, 0.31, 0.92];
    let f = ShiftedSphere { centre: c.clone() };
    let (u, cost) = swarm(&f, 11, 400);
    assert!(max_dist(&u, &c) < 1e-5, "{u:?}");
    assert!(cost < 1e-10);
}

#[test]
fn swarm_finds_rosenbrock_2d() {
    let f = Rosenbrock { dim: 2 };
    let (u, cost) = swarm(&f, 2, 500);
    assert!(max_dist(&u, &[0.6, 0.6]) < 1e-3, "{u:?} {cost}");
}

#[test]
fn swarm_reaches_boundary_optima() {
    let f = BoundaryQuadratic {
        anchor: vec![-0.3, 1.4, 0.25, 1.1, -0.05],
    };
    let (u, cost) = swarm(&f, 4, 300);
    // Coordinates whose minimiser is on a face are exactly on it (clamping).
    let m = f.minimiser();
    for d in [0, 1, 3, 4] {
        assert_eq!(u[d], m[d], "{u:?}");
    }
    assert!((u[2] - m[2]).abs() < 1e-5, "{u:?}");
    assert!((cost - f.minimum()).abs() < 1e-10);
    let g = Linear {
        gradient: vec![1.0, -2.0, 0.5, -0.7, 3.0, -1.0],
    };
    // (With one gradient component 30 times smaller than the largest, the lone swarm
    // converges prematurely on that coordinate; the strategy's restarts and polish
    // handle it: see `strategy_finds_boundary_and_corner_optima`.)
    let (u, cost) = swarm(&g, 4, 300);
    assert!(max_dist(&u, &g.minimiser()) < 1e-12, "{u:?}");
    assert!((cost - g.minimum()).abs() < 1e-12);
}

#[test]
fn swarm_on_rastrigin_finds_the_global_basin() {
    // 3-D Rastrigin, ~10³ local minima in the box; the global one at c.
    let c = vec![0.3, 0.62, 0.45];
    let f = Rastrigin { centre: c.clone() };
    let mut hits = 0;
    for seed in 0..5 {
        let (u, _) = swarm(&f, seed, 500);
        if max_dist(&u, &c) < 1e-4 {
            hits += 1;
        }
    }
    assert!(hits >= 3, "global basin found in {hits}/5 runs");
}

// ---------------------------------------------------------------- Nelder–Mead alone

#[test]
fn nelder_mead_polishes_rosenbrock_and_sphere() {
    let f = Rosenbrock { dim: 2 };
    let r = polish(
        Evaluator::with_defaults(&f).unwrap(),
        &[0.3, 0.4],
        0.05,
        1e-20,
        5000,
    )
    .unwrap();
    assert!(max_dist(&r.point, &[0.6, 0.6]) < 1e-5, "{r:?}");
    let c = vec![0.2, 0.4, 0.6, 0.8];
    let g = ShiftedSphere { centre: c.clone() };
    let r = polish(
        Evaluator::with_defaults(&g).unwrap(),
        &[0.5; 4],
        0.05,
        1e-20,
        5000,
    )
    .unwrap();
    assert!(max_dist(&r.point, &c) < 1e-6, "{r:?}");
}

#[test]
fn nelder_mead_reaches_the_boundary_from_inside() {
    let f = BoundaryQuadratic {
        anchor: vec![-0.3, 1.4, 0.25, 1.1, -0.05],
    };
    let r = polish(
        Evaluator::with_defaults(&f).unwrap(),
        &[0.5; 5],
        0.1,
        1e-20,
        5000,
    )
    .unwrap();
    assert!(max_dist(&r.point, &f.minimiser()) < 1e-5, "{r:?}");
    assert!((r.cost - f.minimum()).abs() < 1e-9);
}

#[test]
fn nelder_mead_sees_only_finite_costs_and_box_points() {
    let f = NonFinite {
        inner: ShiftedSphere {
            centre: vec![0.5, 0.5],
        },
    };
    let ev = Evaluator::new(&f, 64, 1e6).unwrap();
    let cost = BoxCost::new(ev);
    // t = 1 ↦ u = 1: NaN region; (1, 0) ↦ u = (1, 0) ... all sanitised to 1e6.
    for t in [[1.0, 0.5], [0.5, 1.0], [0.0, 0.0], [3.0, -2.0]] {
        let v = cost.cost(&t.to_vec()).unwrap();
        assert_eq!(v, 1e6, "t = {t:?}");
    }
    assert_eq!(cost.cost(&vec![f64::NAN, 0.5]).unwrap(), 1e6);
    // Optimum next to the NaN region: the simplex straddles it without error.
    let g = NonFinite {
        inner: ShiftedSphere {
            centre: vec![0.84, 0.5],
        },
    };
    let r = polish(
        Evaluator::with_defaults(&g).unwrap(),
        &[0.8, 0.6],
        0.2,
        1e-18,
        3000,
    )
    .unwrap();
    assert!(r.cost.is_finite());
    assert!(max_dist(&r.point, &[0.84, 0.5]) < 1e-5, "{r:?}");
}

// ---------------------------------------------------------------- strategy

#[test]
fn strategy_solves_rosenbrock_10d() {
    let f = Rosenbrock { dim: 10 };
    let cfg = SearchConfig::default()
        .with_seed(3)
        .with_budget(80_000)
        .unwrap();
    let r = search(&f, cfg, &mut RunControl::new()).unwrap();
    assert!(r.evaluations <= 80_000);
    assert!(r.best_cost < 1e-8, "{}", r.best_cost);
    assert!(
        max_dist(&r.best_point, &[0.6; 10]) < 1e-4,
        "{:?}",
        r.best_point
    );
}

#[test]
fn strategy_solves_rastrigin_3d_for_every_seed() {
    let c = vec![0.41, 0.27, 0.66];
    let f = Rastrigin { centre: c.clone() };
    for seed in 0..5 {
        let cfg = SearchConfig::default()
            .with_seed(seed)
            .with_budget(30_000)
            .unwrap();
        let r = search(&f, cfg, &mut RunControl::new()).unwrap();
        assert!(r.best_cost < 1e-8, "seed {seed}: {r:?}");
        assert!(max_dist(&r.best_point, &c) < 1e-5);
    }
}

#[test]
fn strategy_on_rastrigin_5d_mostly_finds_the_global_minimum() {
    // 5-D Rastrigin (~10⁵ local minima), 60 000 evaluations: the global minimum was
    // found for 7 of seeds 0–9 when this test was written; the others ended one or
    // two basins away (cost ≈ 0.995 or 1.99, i.e. one or two unit offsets).
    let c = vec![0.41, 0.27, 0.66, 0.5, 0.73];
    let f = Rastrigin { centre: c.clone() };
    let mut hits = 0;
    for seed in 0..10 {
        let cfg = SearchConfig::default()
            .with_seed(seed)
            .with_budget(60_000)
            .unwrap();
        let r = search(&f, cfg, &mut RunControl::new()).unwrap();
        if r.best_cost < 1e-8 {
            assert!(max_dist(&r.best_point, &c) < 1e-5);
            hits += 1;
        } else {
            assert!(r.best_cost < 3.0, "seed {seed}: {}", r.best_cost);
        }
    }
    assert!(hits >= 6, "global minimum in {hits}/10 runs");
}

#[test]
fn strategy_finds_boundary_and_corner_optima() {
    let f = BoundaryQuadratic {
        anchor: vec![1.3, 0.4, -0.2, 0.7, 1.05, -1.0],
    };
    let cfg = SearchConfig::default().with_budget(20_000).unwrap();
    let r = search(&f, cfg.clone(), &mut RunControl::new()).unwrap();
    assert!(max_dist(&r.best_point, &f.minimiser()) < 1e-6, "{r:?}");
    assert!((r.best_cost - f.minimum()).abs() < 1e-10);
    let g = Linear {
        gradient: vec![-1.0, 2.0, -0.3, 0.7, -5.0, 1.0, 0.2, -0.9],
    };
    let r = search(&g, cfg, &mut RunControl::new()).unwrap();
    assert!(max_dist(&r.best_point, &g.minimiser()) < 1e-9, "{r:?}");
    assert!((r.best_cost - g.minimum()).abs() < 1e-9);
}

#[test]
fn strategy_survives_non_finite_objectives() {
    let f = NonFinite {
        inner: ShiftedSphere {
            centre: vec![0.84, 0.5, 0.3],
        },
    };
    let cfg = SearchConfig::default().with_budget(15_000).unwrap();
    let r = search(&f, cfg, &mut RunControl::new()).unwrap();
    assert!(r.best_cost.is_finite());
    assert!(r.phases.iter().all(|p| p.best_cost.is_finite()));
    assert!(r.phases.iter().any(|p| p.kind.name() == "polish"));
    assert!(max_dist(&r.best_point, &[0.84, 0.5, 0.3]) < 1e-5, "{r:?}");
}

#[test]
fn everything_non_finite_still_returns() {
    let f = mountopt::search::PointwiseObjective::new(3, |_: &[f64]| f64::NAN);
    let cfg = SearchConfig::default().with_budget(2_000).unwrap();
    let r = search(&f, cfg, &mut RunControl::new()).unwrap();
    assert_eq!(r.best_cost, mountopt::search::objective::DEFAULT_PENALTY);
    assert!(r.evaluations <= 2_000);
}

/// Counts every point the objective is asked for, independently of the engine.
struct Counting<T> {
    inner: T,
    count: AtomicU64,
}

impl<T: BatchObjective> BatchObjective for Counting<T> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn eval_batch(&self, points: &[f64], out: &mut [f64]) {
        self.count.fetch_add(out.len() as u64, Ordering::Relaxed);
        self.inner.eval_batch(points, out)
    }
}

#[test]
fn budget_is_respected_and_counted_exactly() {
    for budget in [40u64, 41, 79, 123, 1000, 4567, 20_011] {
        let f = Counting {
            inner: Rosenbrock { dim: 3 },
            count: AtomicU64::new(0),
        };
        let cfg = SearchConfig::default()
            .with_budget(budget)
            .unwrap()
            .with_seed(budget);
        let r = search(&f, cfg, &mut RunControl::new()).unwrap();
        let counted = f.count.load(Ordering::Relaxed);
        assert_eq!(counted, r.evaluations, "budget {budget}");
        assert!(
            r.evaluations <= budget,
            "budget {budget}: {}",
            r.evaluations
        );
        let phase_sum: u64 = r.phases.iter().map(|p| p.evaluations).sum();
        assert_eq!(phase_sum, r.evaluations);
    }
}

#[test]
fn progress_reports_are_monotone() {
    let f = Rosenbrock { dim: 4 };
    let cfg = SearchConfig::default().with_budget(10_000).unwrap();
    let seen = Mutex::new(Vec::<ProgressInfo>::new());
    let mut cb = |p: &ProgressInfo| seen.lock().unwrap().push(*p);
    let r = search(&f, cfg, &mut RunControl::new().with_progress(&mut cb)).unwrap();
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen.len() as u64, r.iterations);
    for w in seen.windows(2) {
        assert!(w[1].evaluations > w[0].evaluations);
        assert!(w[1].best_cost <= w[0].best_cost);
        assert!(w[1].done_fraction >= w[0].done_fraction && w[1].done_fraction <= 1.0);
    }
    assert!(matches!(seen[0].phase, PhaseKind::Swarm { restart: 0 }));
    assert!(matches!(
        seen.last().unwrap().phase,
        PhaseKind::Polish { .. }
    ));
    assert_eq!(seen.last().unwrap().best_cost, r.best_cost);
}

// ---------------------------------------------------------------- determinism

#[test]
fn same_seed_is_bit_identical_with_one_and_two_threads() {
    let c = vec![0.41, 0.27, 0.66, 0.5];
    let f = Rastrigin { centre: c };
    // Large swarm and small chunks, so that one batch really is spread over threads.
    let cfg = SearchConfig::default()
        .with_seed(9)
        .with_budget(30_000)
        .unwrap()
        .with_swarm_size(200)
        .unwrap()
        .with_chunk(8)
        .unwrap();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| search(&f, cfg.clone(), &mut RunControl::new()).unwrap())
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(json(&one), json(&two));
    let other_seed = search(&f, cfg.clone().with_seed(10), &mut RunControl::new()).unwrap();
    assert_ne!(json(&one), json(&other_seed));
}

// ---------------------------------------------------------------- checkpoints

/// Small swarms that stagnate early, so that a run has restarts and a long polish.
fn resume_config() -> SearchConfig {
    SearchConfig::default()
        .with_seed(42)
        .with_budget(12_000)
        .unwrap()
        .with_swarm(SpsoConfig {
            swarm_size: 20,
            stall_iterations: 30,
            stall_tolerance: 1e-6,
            ..SpsoConfig::default()
        })
        .unwrap()
}

fn resume_objective() -> Rastrigin {
    Rastrigin {
        centre: vec![0.41, 0.27, 0.66, 0.5],
    }
}

/// Interrupts after `k` iterations (stop flag raised by the progress callback),
/// reloads the checkpoint file written on stop, resumes.
fn interrupt_and_resume(f: &Rastrigin, k: u64, dir: &std::path::Path) -> SearchResult {
    let path = dir.join(format!("ck-{k}.json"));
    let stop = AtomicBool::new(false);
    let mut cb = |p: &ProgressInfo| {
        if p.iterations == k {
            stop.store(true, Ordering::SeqCst);
        }
    };
    let policy = CheckpointPolicy::new(&path)
        .with_every_iterations(5)
        .unwrap();
    let first = search(
        f,
        resume_config(),
        &mut RunControl::new()
            .with_stop(&stop)
            .with_progress(&mut cb)
            .with_checkpoint(policy),
    )
    .unwrap();
    assert!(first.interrupted);
    assert_eq!(first.iterations, k);
    assert_eq!(first.phases.last().unwrap().end, PhaseEnd::Interrupted);
    let ck = Checkpoint::load(&path).unwrap();
    assert_eq!(ck.iterations(), k);
    assert!(!ck.is_finished());
    resume(f, ck, &mut RunControl::new()).unwrap()
}

#[test]
fn resume_is_bit_identical_to_an_uninterrupted_run() {
    let f = resume_objective();
    let reference = search(&f, resume_config(), &mut RunControl::new()).unwrap();
    assert!(!reference.interrupted);
    let swarms = reference
        .phases
        .iter()
        .filter(|p| p.kind.name() == "swarm")
        .count();
    let polish_iters: u64 = reference
        .phases
        .iter()
        .filter(|p| p.kind.name() == "polish")
        .map(|p| p.iterations + 1)
        .sum();
    assert!(swarms >= 2, "want a restart inside the test: {swarms}");
    assert!(polish_iters > 10);
    let dir = tempfile::tempdir().unwrap();
    // Right after the first initialisation, mid swarm, and inside the polish phase.
    for k in [1, 57, reference.iterations - 5] {
        let resumed = interrupt_and_resume(&f, k, dir.path());
        assert!(!resumed.interrupted);
        assert_eq!(json(&resumed), json(&reference), "interrupted at {k}");
    }
}

#[test]
fn periodic_checkpoints_are_written_and_resumable() {
    let f = resume_objective();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("periodic.json");
    let reference = search(&f, resume_config(), &mut RunControl::new()).unwrap();
    let mid: Mutex<Option<Checkpoint>> = Mutex::new(None);
    let mut cb = |p: &ProgressInfo| {
        // The progress call precedes the save of its own iteration: the file holds 28.
        if p.iterations == 30 {
            *mid.lock().unwrap() = Some(Checkpoint::load(&path).unwrap());
        }
    };
    let policy = CheckpointPolicy::new(&path)
        .with_every_iterations(7)
        .unwrap();
    let full = search(
        &f,
        resume_config(),
        &mut RunControl::new()
            .with_progress(&mut cb)
            .with_checkpoint(policy),
    )
    .unwrap();
    assert_eq!(json(&full), json(&reference));
    let mid = mid.into_inner().unwrap().unwrap();
    assert_eq!(mid.iterations(), 28);
    // Checkpoint → JSON → checkpoint is lossless.
    let again = Checkpoint::from_json(&mid.to_json().unwrap()).unwrap();
    assert_eq!(again.to_json().unwrap(), mid.to_json().unwrap());
    let resumed = resume(&f, again, &mut RunControl::new()).unwrap();
    assert_eq!(json(&resumed), json(&reference));
    // The final checkpoint is a finished search; resuming it returns the same result.
    let last = Checkpoint::load(&path).unwrap();
    assert!(last.is_finished());
    let same = resume(&f, last, &mut RunControl::new()).unwrap();
    assert_eq!(json(&same), json(&reference));
}

#[test]
fn in_memory_continue_after_stop_and_wrong_dimension() {
    let f = resume_objective();
    let reference = search(&f, resume_config(), &mut RunControl::new()).unwrap();
    let stop = AtomicBool::new(false);
    let mut s = Search::new(&f, resume_config()).unwrap();
    let mut cb = |p: &ProgressInfo| {
        if p.iterations == 100 {
            stop.store(true, Ordering::SeqCst);
        }
    };
    let part = s
        .run(&mut RunControl::new().with_stop(&stop).with_progress(&mut cb))
        .unwrap();
    assert!(part.interrupted && !s.is_finished());
    assert!(part.best_cost >= reference.best_cost);
    let ck = s.checkpoint();
    let rest = s.run(&mut RunControl::new()).unwrap();
    assert_eq!(json(&rest), json(&reference));
    let g = Rosenbrock { dim: 5 };
    assert!(Search::resume(&g, ck).is_err());
    assert!(Checkpoint::from_json("{\"format\":\"other\"}").is_err());
}

#[test]
fn time_based_checkpoints_and_stop_before_start() {
    let f = resume_objective();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("timed.json");
    let seen = Mutex::new(None);
    let halt = AtomicBool::new(false);
    let mut cb = |p: &ProgressInfo| {
        if p.iterations == 10 {
            *seen.lock().unwrap() = Some(Checkpoint::load(&path).unwrap().iterations());
            halt.store(true, Ordering::SeqCst);
        }
    };
    let policy = CheckpointPolicy::new(&path)
        .with_every_seconds(1e-6)
        .unwrap();
    let r = search(
        &f,
        resume_config(),
        &mut RunControl::new()
            .with_stop(&halt)
            .with_progress(&mut cb)
            .with_checkpoint(policy),
    )
    .unwrap();
    assert!(r.interrupted);
    let at = seen.into_inner().unwrap().unwrap();
    assert!((1..=9).contains(&at), "checkpoint of iteration {at}");
    // A stop flag raised before the start: nothing evaluated, still resumable.
    let stop = AtomicBool::new(true);
    let mut s = Search::new(&f, resume_config()).unwrap();
    let r = s.run(&mut RunControl::new().with_stop(&stop)).unwrap();
    assert!(r.interrupted && r.evaluations == 0 && r.best_cost.is_nan());
    let reference = search(&f, resume_config(), &mut RunControl::new()).unwrap();
    let done = resume(&f, s.checkpoint(), &mut RunControl::new()).unwrap();
    assert_eq!(json(&done), json(&reference));
}
