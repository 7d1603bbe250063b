//! Throughput of the robustness engine: drawing one sample (Monte Carlo, Latin
//! hypercube, with a correlated group) and the sweep's per-sample overhead with a
//! trivial evaluator (sampling + accumulation of 12 outputs into 4096-bin histograms);
//! and the yardstick, 10⁶ samples of `problems/thesis-robust.toml` (all 12 rates
//! toleranced, 29 outputs) through the same path as `mountopt robust` (batched modal
//! solves, rayon over the machine's threads; `RAYON_NUM_THREADS=1` for one core).
//!
//! Run: `cargo bench --bench robust`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mountopt::robust::*;
use std::hint::black_box;

/// 12 parameters as for four mounts × three rates, one mount's rates correlated.
fn sampling_spec(method: Method, samples: u64) -> SamplingSpec {
    let parameters: Vec<Parameter> = (0..12)
        .map(|i| Parameter {
            name: format!("k{i}"),
            nominal: 100.0 + i as f64,
            scale: Scale::Relative,
            distribution: match i % 3 {
                0 => Distribution::NormalBand { three_sigma: 0.15 },
                1 => Distribution::Uniform { half_width: 0.1 },
                _ => Distribution::TruncatedNormal {
                    sigma: 0.05,
                    lower: -0.1,
                    upper: 0.1,
                },
            },
        })
        .collect();
    SamplingSpec {
        seed: 1,
        samples,
        method,
        parameters,
        correlations: vec![CorrelationGroup {
            members: vec!["k0".into(), "k1".into(), "k2".into()],
            matrix: vec![
                vec![1.0, 0.5, 0.2],
                vec![0.5, 1.0, 0.3],
                vec![0.2, 0.3, 1.0],
            ],
        }],
    }
}

fn bench_sample(c: &mut Criterion) {
    let mut g = c.benchmark_group("robust_sample");
    g.throughput(Throughput::Elements(1));
    for method in [Method::MonteCarlo, Method::LatinHypercube] {
        let s = Sampler::new(&sampling_spec(method, 10_000_000)).unwrap();
        let mut scratch = s.scratch();
        let mut x = vec![0.0; s.dimension()];
        let mut k = 0u64;
        g.bench_function(BenchmarkId::new("12_params", method.to_string()), |b| {
            b.iter(|| {
                k = (k + 1) % 10_000_000;
                s.sample(black_box(k), &mut scratch, &mut x);
                black_box(&x);
            })
        });
    }
    g.finish();
}

fn bench_sweep(c: &mut Criterion) {
    let n = 100_000u64;
    let spec = SweepSpec {
        problem_name: "bench".into(),
        problem_hash: fnv1a64_hex(b"bench"),
        sampling: sampling_spec(Method::MonteCarlo, n),
        outputs: (0..12)
            .map(|i| OutputSpec {
                name: format!("y{i}"),
                limits: Limits {
                    lower: None,
                    upper: Some(110.0),
                },
                range: RangeRule::default(),
            })
            .collect(),
        bins: DEFAULT_BINS,
        pilot_samples: DEFAULT_PILOT_SAMPLES,
    };
    let mut g = c.benchmark_group("robust_sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n));
    g.bench_function("100k_samples_12_outputs_identity_eval", |b| {
        b.iter(|| {
            sweep(
                &spec,
                Shard::WHOLE,
                |p, o| o.copy_from_slice(p),
                &SweepOptions::default(),
            )
            .unwrap()
        })
    });
    g.finish();
}

fn bench_thesis_sweep(c: &mut Criterion) {
    use mountopt::tolerance::sweep::{ToleranceSweep, BLOCK};
    let p = mountopt::problem::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/thesis-robust.toml"
    )))
    .unwrap();
    let sw = ToleranceSweep::new(&p).unwrap();
    let n = 1_000_000u64;
    let spec = sw.spec(n, 0, Method::MonteCarlo);
    let options = SweepOptions {
        chunk_size: 4096,
        ..SweepOptions::default()
    };
    let mut g = c.benchmark_group("robust_thesis");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n));
    g.bench_function(
        format!(
            "1e6_samples_12_rates_{}_threads",
            rayon::current_num_threads()
        ),
        |b| {
            b.iter(|| {
                sweep_blocks(
                    &spec,
                    Shard::WHOLE,
                    || sw.state(),
                    |s, p, out, k| sw.evaluate_block(s, p, out, k),
                    BLOCK,
                    &options,
                )
                .unwrap()
            })
        },
    );
    g.finish();
}

criterion_group!(benches, bench_sample, bench_sweep, bench_thesis_sweep);
criterion_main!(benches);
