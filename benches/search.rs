//! Benchmarks of the search engine.
//!
//! - Quality (printed before the timings): 10-D Rosenbrock (x = −5 + 10u), 40 particles,
//!   80 000 evaluations, seeds 0–9: best cost of one SPSO-2011 swarm and of the default
//!   strategy (multi-start swarm + Nelder–Mead polish).
//! - Engine overhead with a trivial objective (`Σu`, ≈ 1 ns per point): the batch
//!   evaluator (serial path for one chunk, rayon path for many), one swarm iteration,
//!   one Nelder–Mead iteration, and a whole search; divide by the evaluations per
//!   iteration for the overhead per evaluation.
//!
//! `cargo bench --bench search`

use std::hint::black_box;

use argmin::core::{Executor, PopulationState, Problem, Solver, State};
use criterion::{BenchmarkId, Criterion, Throughput};
use mountopt::search::nelder_mead::{box_nelder_mead, BoxCost, NmState};
use mountopt::search::testfns::Rosenbrock;
use mountopt::search::{
    search, BatchObjective, Evaluator, PointwiseObjective, RunControl, SearchConfig, Spso,
    SpsoConfig,
};

fn trivial(dim: usize) -> PointwiseObjective<impl Fn(&[f64]) -> f64 + Sync> {
    PointwiseObjective::new(dim, |u: &[f64]| u.iter().sum::<f64>())
}

fn quality_table() {
    let f = Rosenbrock { dim: 10 };
    let budget = 80_000u64;
    println!("10-D Rosenbrock, 40 particles, {budget} evaluations");
    println!("seed  swarm_best_f            strategy_best_f");
    for seed in 0..10u64 {
        let cfg = SpsoConfig {
            stall_iterations: u64::MAX,
            ..SpsoConfig::default()
        };
        let solver = Spso::new(10, cfg, seed, 0).unwrap();
        let res = Executor::new(Evaluator::with_defaults(&f).unwrap(), solver)
            .configure(|s| s.max_iters(budget / 40 - 1))
            .ctrlc(false)
            .run()
            .unwrap();
        assert_eq!(res.problem().counts["cost_count"], budget);
        let config = SearchConfig::default()
            .with_seed(seed)
            .with_budget(budget)
            .unwrap();
        let r = search(&f, config, &mut RunControl::new()).unwrap();
        println!(
            "{seed:>4}  {:<22.6e}  {:<22.6e}",
            res.state().get_best_cost(),
            r.best_cost
        );
    }
}

fn bench_evaluator(c: &mut Criterion) {
    let mut g = c.benchmark_group("evaluator_trivial_10d");
    let f = trivial(10);
    let ev = Evaluator::with_defaults(&f).unwrap();
    for m in [40usize, 1024] {
        let pts: Vec<f64> = (0..m * 10).map(|i| (i % 97) as f64 / 97.0).collect();
        let mut out = vec![0.0; m];
        g.throughput(Throughput::Elements(m as u64));
        g.bench_with_input(BenchmarkId::from_parameter(m), &m, |b, _| {
            b.iter(|| ev.eval(black_box(&pts), &mut out))
        });
    }
    g.finish();
}

/// About 1.5 µs per point, like one mount evaluation: chunk size vs. rayon overhead
/// for a 40-point batch (one swarm iteration).
fn bench_chunking(c: &mut Criterion) {
    let mut g = c.benchmark_group("evaluator_slow_40_points");
    let f = PointwiseObjective::new(10, |u: &[f64]| {
        let mut acc = 0.0;
        for k in 0..100 {
            acc += (u[k % 10] * k as f64).sin();
        }
        acc
    });
    let pts: Vec<f64> = (0..400).map(|i| (i % 97) as f64 / 97.0).collect();
    let mut out = vec![0.0; 40];
    g.throughput(Throughput::Elements(40));
    for chunk in [64usize, 20, 10] {
        let ev = Evaluator::new(&f, chunk, 1e30).unwrap();
        g.bench_with_input(BenchmarkId::new("chunk", chunk), &chunk, |b, _| {
            b.iter(|| ev.eval(black_box(&pts), &mut out))
        });
    }
    g.finish();
}

fn bench_spso_iteration(c: &mut Criterion) {
    let mut g = c.benchmark_group("spso_iteration_10d");
    let f = trivial(10);
    let r = Rosenbrock { dim: 10 };
    g.throughput(Throughput::Elements(40));
    fn one<B: BatchObjective>(
        f: &B,
    ) -> (
        Spso,
        Problem<Evaluator<'_, B>>,
        PopulationState<Vec<f64>, f64>,
    ) {
        let cfg = SpsoConfig {
            stall_iterations: u64::MAX,
            ..SpsoConfig::default()
        };
        let mut solver = Spso::new(10, cfg, 0, 0).unwrap();
        let mut problem = Problem::new(Evaluator::with_defaults(f).unwrap());
        let (state, _) = solver.init(&mut problem, PopulationState::new()).unwrap();
        (solver, problem, state)
    }
    let (mut solver, mut problem, mut state) = one(&f);
    g.bench_function("trivial_40_particles", |b| {
        b.iter(|| {
            let s = std::mem::take(&mut state);
            state = solver.next_iter(&mut problem, s).unwrap().0;
        })
    });
    let (mut solver, mut problem, mut state) = one(&r);
    g.bench_function("rosenbrock_40_particles", |b| {
        b.iter(|| {
            let s = std::mem::take(&mut state);
            state = solver.next_iter(&mut problem, s).unwrap().0;
        })
    });
    g.finish();
}

fn bench_nm_iteration(c: &mut Criterion) {
    let f = trivial(10);
    let ev = Evaluator::with_defaults(&f).unwrap();
    let mut problem = Problem::new(BoxCost::new(ev));
    let mut nm = box_nelder_mead(&[0.5; 10], 0.05, 0.0).unwrap();
    let (mut state, _) = nm.init(&mut problem, NmState::new()).unwrap();
    c.bench_function("nm_iteration_trivial_10d", |b| {
        b.iter(|| {
            let s = std::mem::take(&mut state);
            state = nm.next_iter(&mut problem, s).unwrap().0;
        })
    });
}

fn bench_search(c: &mut Criterion) {
    let mut g = c.benchmark_group("search_trivial_10d");
    g.sample_size(20);
    let f = trivial(10);
    let budget = 20_000u64;
    g.throughput(Throughput::Elements(budget));
    g.bench_function("budget_20000", |b| {
        b.iter(|| {
            let cfg = SearchConfig::default().with_budget(budget).unwrap();
            black_box(search(&f, cfg, &mut RunControl::new()).unwrap())
        })
    });
    g.finish();
}

fn main() {
    quality_table();
    let mut c = Criterion::default().configure_from_args();
    bench_evaluator(&mut c);
    bench_chunking(&mut c);
    bench_spso_iteration(&mut c);
    bench_nm_iteration(&mut c);
    bench_search(&mut c);
    c.final_summary();
}
