//! Throughput of the robustness engine: drawing one sample (Monte Carlo, Latin
//! hypercube, with a correlated group) and the sweep's per-sample overhead with a
//! trivial evaluator (sampling + accumulation of 12 outputs into 4096-bin histograms);
//! and the yardstick, 10⁶ samples of `problems/thesis-robust.toml` (all 12 rates
//! toleranced, 29 outputs) through the same path as `mountopt robust` (batched modal
//! solves, rayon over the machine's threads; `RAYON_NUM_THREADS=1` for one core); and the
//! sweep with load cases (`problems/load-cases-robust.toml`: 9 Newton solves per sample).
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

/// `n` samples of the shipped example `file` through the path of `mountopt robust`
/// (batched solves, rayon over the machine's threads), as benchmark `group`/`name_…_threads`.
fn bench_example_sweep(c: &mut Criterion, file: &str, n: u64, group: &str, name: &str) {
    use mountopt::tolerance::sweep::{ToleranceSweep, BLOCK};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(file);
    let p = mountopt::problem::load(&path).unwrap();
    let sw = ToleranceSweep::new(&p).unwrap();
    let spec = sw.spec(n, 0, Method::MonteCarlo);
    let options = SweepOptions {
        chunk_size: 4096,
        ..SweepOptions::default()
    };
    let mut g = c.benchmark_group(group);
    g.sample_size(10);
    g.throughput(Throughput::Elements(n));
    g.bench_function(
        format!("{name}_{}_threads", rayon::current_num_threads()),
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

fn bench_thesis_sweep(c: &mut Criterion) {
    bench_example_sweep(
        c,
        "thesis-robust.toml",
        1_000_000,
        "robust_thesis",
        "1e6_samples_12_rates",
    );
}

/// The sweep with load cases: `problems/load-cases-robust.toml` (the 9 load cases of
/// `problems/load-cases.toml` solved in every sample, rates, positions, mass and CG
/// toleranced), 2·10⁴ samples.
fn bench_load_case_sweep(c: &mut Criterion) {
    bench_example_sweep(
        c,
        "load-cases-robust.toml",
        20_000,
        "robust_load_cases",
        "2e4_samples_9_cases",
    );
}

criterion_group!(
    benches,
    bench_sample,
    bench_sweep,
    bench_thesis_sweep,
    bench_load_case_sweep
);
criterion_main!(benches);
