//! The optimizer's full-vehicle paths on `problems/thesis-vehicle-optimize.toml`:
//! `evaluate = "every"` (a design scored with the reduced vehicle's powertrain
//! frequencies) per design in a batch of 1 and of 64, the rigid-base path of the same file
//! without `[optimize.vehicle]` for comparison, and one full stage-4 evaluation of a
//! candidate (what `evaluate = "final"` does per candidate).
//! Run: `cargo bench --bench optimize_vehicle`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mountopt::optimize::DesignEvaluator;
use mountopt::search::BatchObjective;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

const OPTION: &str = "[optimize.vehicle]\nevaluate = \"final\"\ncandidates = 5\n";

fn evaluator(option: &str) -> DesignEvaluator {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("problems/thesis-vehicle-optimize.toml"))
        .expect("example");
    assert_eq!(text.matches(OPTION).count(), 1, "example option changed");
    let text = text.replace(OPTION, option);
    let p = mountopt::problem::from_str(&text, mountopt::problem::Format::Toml, Path::new("x"))
        .expect("problem");
    DesignEvaluator::new(&p).expect("design space")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("optimize_vehicle");
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let every = evaluator("[optimize.vehicle]\nevaluate = \"every\"\n");
    let rigid = evaluator("");
    let n = every.dim();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for (label, ev, batches) in [
        ("every", &every, &[1usize, 64][..]),
        ("rigid_base", &rigid, &[64usize][..]),
    ] {
        for &batch in batches {
            let points: Vec<f64> = (0..batch * n).map(|_| rng.random::<f64>()).collect();
            let mut out = vec![0.0; batch];
            g.throughput(Throughput::Elements(batch as u64));
            g.bench_with_input(BenchmarkId::new(label, batch), &batch, |b, _| {
                b.iter(|| ev.eval_batch(black_box(&points), &mut out))
            });
        }
    }
    let fin = evaluator(OPTION);
    let step = fin.vehicle().expect("vehicle step");
    let layout = fin.space.decode(&vec![0.5; n]);
    g.throughput(Throughput::Elements(1));
    g.sample_size(10);
    g.bench_function("final_full_model_per_candidate", |b| {
        b.iter(|| step.full(&fin.problem, &fin.objective, black_box(&layout)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
