//! The optimizer's evaluation paths on the yardstick problems: the batched path (a swarm
//! batch of 64 designs) and a single design (a Nelder–Mead step), per design; and the
//! forced-response objective's cost: `problems/i3-transverse.toml` with its
//! `[optimize.objective.response]` (idle: 3 components; range: 12 speeds × 3) and without
//! it, and with the idle term alone (issue 13's target: ≤ 2× the modal evaluation).
//! Run: `cargo bench --bench optimize`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mountopt::optimize::DesignEvaluator;
use mountopt::search::BatchObjective;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::path::Path;

fn evaluator(name: &str) -> DesignEvaluator {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let p = mountopt::problem::load(&root.join("problems").join(name)).expect("problem");
    DesignEvaluator::new(&p).expect("design space")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("optimize_eval");
    for name in ["thesis-stiffness.toml", "thesis-layout.toml"] {
        let ev = evaluator(name);
        let n = ev.dim();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for batch in [1usize, 8, 64, 1024] {
            let points: Vec<f64> = (0..batch * n).map(|_| rng.random::<f64>()).collect();
            let mut out = vec![0.0; batch];
            g.throughput(Throughput::Elements(batch as u64));
            g.bench_with_input(BenchmarkId::new(name, batch), &batch, |b, _| {
                b.iter(|| ev.eval_batch(black_box(&points), &mut out))
            });
        }
    }
    g.finish();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("problems/i3-transverse.toml")).expect("i3");
    let start = text
        .find("[optimize.objective.response]")
        .expect("response section");
    let end = text.find("[optimize.solver]").expect("solver section");
    let without = format!("{}{}", &text[..start], &text[end..]);
    let idle_only = text
        .replacen("range_weight = 0.5", "range_weight = 0.0", 1)
        .replacen("rpm_points = 12", "rpm_points = 2", 1);
    let mut g = c.benchmark_group("optimize_response");
    for (name, t) in [
        ("i3_without_response", without),
        ("i3_idle_response", idle_only),
        ("i3_idle_and_range_response", text.clone()),
    ] {
        let p = mountopt::problem::from_str(
            &t,
            mountopt::problem::Format::Toml,
            &root.join("problems/x.toml"),
        )
        .expect("problem");
        let ev = DesignEvaluator::new(&p).expect("design space");
        let n = ev.dim();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let batch = 1024;
        let points: Vec<f64> = (0..batch * n).map(|_| rng.random::<f64>()).collect();
        let mut out = vec![0.0; batch];
        g.throughput(Throughput::Elements(batch as u64));
        g.bench_function(name, |b| {
            b.iter(|| ev.eval_batch(black_box(&points), &mut out))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
