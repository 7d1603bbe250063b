//! The optimizer's evaluation paths on the yardstick problems: the batched path (a swarm
//! batch of 64 designs) and a single design (a Nelder–Mead step), per design.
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
