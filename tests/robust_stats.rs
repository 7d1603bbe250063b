//! End-to-end checks of the robustness engine (`mountopt::robust`) against closed forms,
//! invariances (shards, threads) and its error contract.
//!
//! Monte Carlo tolerances are 4–5 standard errors, computed from the analytic σ of each
//! estimator: mean `σ/√N`, standard deviation `σ/√(2N)` (normal), variance
//! `√((μ₄ − σ⁴)/N)`, probability `√(p(1 − p)/N)`, quantile `√(p(1 − p)/N)/f(x_p)` plus one
//! histogram bin, correlation `(1 − ρ²)/√N`. Seeds are fixed, so the tests are
//! deterministic; the bounds say how far a correct implementation could be off.

use mountopt::robust::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Allocator that counts allocations made on threads that opted in (the test thread and
/// the threads of a rayon pool built with a `start_handler`), so that tests running in
/// parallel do not disturb the count.
struct Counting;
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNT_HERE.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn param(name: &str, nominal: f64, scale: Scale, distribution: Distribution) -> Parameter {
    Parameter {
        name: name.into(),
        nominal,
        scale,
        distribution,
    }
}

fn sampling(seed: u64, samples: u64, method: Method, parameters: Vec<Parameter>) -> SamplingSpec {
    SamplingSpec {
        seed,
        samples,
        method,
        parameters,
        correlations: vec![],
    }
}

fn output(name: &str, lower: Option<f64>, upper: Option<f64>) -> OutputSpec {
    OutputSpec {
        name: name.into(),
        limits: Limits { lower, upper },
        range: RangeRule::default(),
    }
}

fn spec(sampling: SamplingSpec, outputs: Vec<OutputSpec>) -> SweepSpec {
    SweepSpec {
        problem_name: "test".into(),
        problem_hash: fnv1a64_hex(b"test problem"),
        sampling,
        outputs,
        bins: DEFAULT_BINS,
        pilot_samples: DEFAULT_PILOT_SAMPLES,
    }
}

fn run<F: Fn(&[f64], &mut [f64]) + Sync>(s: &SweepSpec, eval: F) -> Partial {
    let p = sweep(s, Shard::WHOLE, eval, &SweepOptions::default()).unwrap();
    assert!(p.is_whole_run());
    p
}

fn within(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}

/// y = a + b·x, x normal: mean, σ, percentiles, tail probabilities, sigma level, Cpk.
#[test]
fn linear_in_one_normal_matches_closed_form() {
    let n = 100_000u64;
    // Two ways to state σ = 2: directly, and as a relative ±3σ band of a nominal 10.
    let dists = [
        (Scale::Absolute, Distribution::Normal { sigma: 2.0 }),
        (
            Scale::Relative,
            Distribution::NormalBand { three_sigma: 0.6 },
        ),
    ];
    for method in [Method::MonteCarlo, Method::LatinHypercube] {
        for (scale, d) in dists {
            let (a, b) = (3.0, -1.5);
            let (mu, sigma) = (a + b * 10.0, 1.5 * 2.0); // μ_y = −12, σ_y = 3
            let (lsl, usl) = (mu - 2.5 * sigma, mu + 2.0 * sigma);
            let s = spec(
                sampling(11, n, method, vec![param("x", 10.0, scale, d)]),
                vec![output("y", Some(lsl), Some(usl))],
            );
            let part = run(&s, |p, o| o[0] = a + b * p[0]);
            let y = &part.summaries()[0];
            let nf = n as f64;
            assert_eq!(y.count, n);
            within("mean", y.mean, mu, 4.0 * sigma / nf.sqrt());
            within("std", y.std, sigma, 4.0 * sigma / (2.0 * nf).sqrt());
            for (p, q) in [
                (0.01, y.p01),
                (0.05, y.p05),
                (0.5, y.p50),
                (0.95, y.p95),
                (0.99, y.p99),
            ] {
                let z = normal_quantile(p);
                let density = normal_pdf(z) / sigma;
                let tol = 4.0 * (p * (1.0 - p) / nf).sqrt() / density + y.resolution;
                within(&format!("p{p}"), q, mu + sigma * z, tol);
            }
            let p_hi = 1.0 - normal_cdf(2.0);
            let p_lo = normal_cdf(-2.5);
            let cap = &y.capability;
            within(
                "P(y > USL)",
                cap.above as f64 / nf,
                p_hi,
                4.0 * (p_hi * (1.0 - p_hi) / nf).sqrt(),
            );
            within(
                "P(y < LSL)",
                cap.below as f64 / nf,
                p_lo,
                4.0 * (p_lo * (1.0 - p_lo) / nf).sqrt(),
            );
            let p = p_hi + p_lo;
            within(
                "P(violation)",
                cap.p_violation,
                p,
                4.0 * (p * (1.0 - p) / nf).sqrt(),
            );
            within(
                "SE",
                cap.p_violation_std_error,
                (p * (1.0 - p) / nf).sqrt(),
                0.05 * (p * (1.0 - p) / nf).sqrt(),
            );
            // Nearest limit is USL at 2σ; error from μ̂ and σ̂ (≈ 2·δσ/σ + δμ/σ).
            let tol = 4.0 * (1.0 / nf.sqrt() + 2.0 / (2.0 * nf).sqrt());
            within("sigma level", cap.sigma_level.unwrap(), 2.0, tol);
            within("Cpk", cap.cpk.unwrap(), 2.0 / 3.0, tol / 3.0);
            assert!(y.min < y.p01 && y.p99 < y.max);
            assert!(
                y.underflow + y.overflow < n / 1000,
                "pilot range too narrow"
            );
        }
    }
}

#[test]
fn uniform_matches_closed_form() {
    let n = 200_000u64;
    let h = 2.0;
    for method in [Method::MonteCarlo, Method::LatinHypercube] {
        let s = spec(
            sampling(
                5,
                n,
                method,
                vec![param(
                    "x",
                    5.0,
                    Scale::Absolute,
                    Distribution::Uniform { half_width: h },
                )],
            ),
            vec![output("y", None, Some(6.0))],
        );
        let part = run(&s, |p, o| o[0] = p[0]);
        let y = &part.summaries()[0];
        let nf = n as f64;
        let var = h * h / 3.0;
        let mu4 = h.powi(4) / 5.0;
        within("mean", y.mean, 5.0, 4.0 * (var / nf).sqrt());
        within(
            "variance",
            y.std * y.std,
            var,
            4.0 * ((mu4 - var * var) / nf).sqrt(),
        );
        within(
            "P(y > 6)",
            y.capability.p_violation,
            0.25,
            4.0 * (0.25f64 * 0.75 / nf).sqrt(),
        );
        assert!(y.min >= 3.0 && y.max <= 7.0);
        within(
            "p05",
            y.p05,
            3.0 + 0.05 * 4.0,
            4.0 * (0.05f64 * 0.95 / nf).sqrt() * 4.0 + y.resolution,
        );
    }
}

/// Moments of N(0,1) truncated to [α, β] by Simpson's rule: an independent check of the
/// closed form used below.
fn truncated_moments_numeric(alpha: f64, beta: f64) -> (f64, f64, f64) {
    let m = 20_000;
    let h = (beta - alpha) / m as f64;
    let simpson = |f: &dyn Fn(f64) -> f64| -> f64 {
        (0..=m)
            .map(|i| {
                let x = alpha + i as f64 * h;
                let w = if i == 0 || i == m {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * f(x) * normal_pdf(x)
            })
            .sum::<f64>()
            * h
            / 3.0
    };
    let z = simpson(&|_| 1.0);
    let mean = simpson(&|x| x) / z;
    let var = simpson(&|x| (x - mean).powi(2)) / z;
    let mu4 = simpson(&|x| (x - mean).powi(4)) / z;
    (mean, var, mu4)
}

#[test]
fn truncated_normal_matches_closed_form() {
    let n = 200_000u64;
    let nf = n as f64;
    // (σ, lower, upper) in absolute deviation units; the second one lies entirely in the
    // upper tail (the sampler's mirrored branch).
    for (sigma, lower, upper) in [(2.0, -2.0, 4.0), (1.0, 1.5, 4.0)] {
        let (alpha, beta) = (lower / sigma, upper / sigma);
        let z = normal_cdf(beta) - normal_cdf(alpha);
        let (pa, pb) = (normal_pdf(alpha), normal_pdf(beta));
        let mean_std = (pa - pb) / z;
        let var_std = 1.0 + (alpha * pa - beta * pb) / z - mean_std * mean_std;
        let (m_num, v_num, mu4_std) = truncated_moments_numeric(alpha, beta);
        within("closed-form mean vs Simpson", mean_std, m_num, 1e-9);
        within("closed-form variance vs Simpson", var_std, v_num, 1e-9);
        for method in [Method::MonteCarlo, Method::LatinHypercube] {
            let d = Distribution::TruncatedNormal {
                sigma,
                lower,
                upper,
            };
            let s = spec(
                sampling(21, n, method, vec![param("x", 100.0, Scale::Absolute, d)]),
                vec![output("y", None, None)],
            );
            let part = run(&s, |p, o| o[0] = p[0]);
            let y = &part.summaries()[0];
            let (mean, var) = (100.0 + sigma * mean_std, sigma * sigma * var_std);
            let mu4 = sigma.powi(4) * mu4_std;
            within("mean", y.mean, mean, 4.0 * (var / nf).sqrt());
            within(
                "variance",
                y.std * y.std,
                var,
                4.0 * ((mu4 - var * var) / nf).sqrt(),
            );
            assert!(y.min >= 100.0 + lower && y.max <= 100.0 + upper);
        }
    }
}

fn correlation(xs: &[Vec<f64>], i: usize, j: usize) -> f64 {
    let n = xs.len() as f64;
    let mi = xs.iter().map(|x| x[i]).sum::<f64>() / n;
    let mj = xs.iter().map(|x| x[j]).sum::<f64>() / n;
    let sij: f64 = xs.iter().map(|x| (x[i] - mi) * (x[j] - mj)).sum();
    let sii: f64 = xs.iter().map(|x| (x[i] - mi).powi(2)).sum();
    let sjj: f64 = xs.iter().map(|x| (x[j] - mj).powi(2)).sum();
    sij / (sii * sjj).sqrt()
}

#[test]
fn correlated_normals_reproduce_the_matrix() {
    let c = vec![
        vec![1.0, 0.6, 0.3],
        vec![0.6, 1.0, -0.2],
        vec![0.3, -0.2, 1.0],
    ];
    let n = 100_000u64;
    for method in [Method::MonteCarlo, Method::LatinHypercube] {
        let mut sp = sampling(
            3,
            n,
            method,
            vec![
                param(
                    "ku",
                    150.0,
                    Scale::Relative,
                    Distribution::Normal { sigma: 0.05 },
                ),
                param(
                    "kv",
                    700.0,
                    Scale::Relative,
                    Distribution::NormalBand { three_sigma: 0.15 },
                ),
                param(
                    "kw",
                    150.0,
                    Scale::Absolute,
                    Distribution::Normal { sigma: 4.0 },
                ),
                param(
                    "free",
                    1.0,
                    Scale::Absolute,
                    Distribution::Normal { sigma: 1.0 },
                ),
            ],
        );
        sp.correlations = vec![CorrelationGroup {
            members: vec!["ku".into(), "kv".into(), "kw".into()],
            matrix: c.clone(),
        }];
        let s = Sampler::new(&sp).unwrap();
        let mut scratch = s.scratch();
        let xs: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let mut x = vec![0.0; 4];
                s.sample(k, &mut scratch, &mut x);
                x
            })
            .collect();
        let se = |rho: f64| 5.0 * (1.0 - rho * rho) / (n as f64).sqrt();
        for (i, row) in c.iter().enumerate() {
            for (j, &rho) in row.iter().enumerate().skip(i + 1) {
                within(&format!("rho{i}{j}"), correlation(&xs, i, j), rho, se(rho));
            }
            within(&format!("rho{i}3"), correlation(&xs, i, 3), 0.0, se(0.0));
        }
        let std = |i: usize| {
            let m = xs.iter().map(|x| x[i]).sum::<f64>() / n as f64;
            (xs.iter().map(|x| (x[i] - m).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt()
        };
        for (i, sigma) in [(0, 7.5), (1, 35.0), (2, 4.0)] {
            within(
                &format!("sigma{i}"),
                std(i),
                sigma,
                5.0 * sigma / (2.0 * n as f64).sqrt(),
            );
        }
    }
}

#[test]
fn correlated_uniforms_follow_the_gaussian_copula() {
    // Two uniforms with copula correlation 0.7: Pearson ρ = (6/π)·asin(0.7/2).
    let n = 100_000u64;
    let mut sp = sampling(
        8,
        n,
        Method::MonteCarlo,
        vec![
            param(
                "a",
                0.0,
                Scale::Absolute,
                Distribution::Uniform { half_width: 1.0 },
            ),
            param(
                "b",
                0.0,
                Scale::Absolute,
                Distribution::Uniform { half_width: 3.0 },
            ),
        ],
    );
    sp.correlations = vec![CorrelationGroup {
        members: vec!["b".into(), "a".into()],
        matrix: vec![vec![1.0, 0.7], vec![0.7, 1.0]],
    }];
    let s = Sampler::new(&sp).unwrap();
    let mut scratch = s.scratch();
    let xs: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let mut x = vec![0.0; 2];
            s.sample(k, &mut scratch, &mut x);
            assert!(x[0].abs() <= 1.0 && x[1].abs() <= 3.0);
            x
        })
        .collect();
    let rho = 6.0 / std::f64::consts::PI * (0.35f64).asin();
    within(
        "pearson",
        correlation(&xs, 0, 1),
        rho,
        5.0 * (1.0 - rho * rho) / (n as f64).sqrt(),
    );
}

#[test]
fn latin_hypercube_hits_every_stratum_once() {
    for n in [1u64, 2, 3, 7, 64, 1000, 4099] {
        let sp = sampling(
            17,
            n,
            Method::LatinHypercube,
            vec![
                param(
                    "a",
                    1.0,
                    Scale::Absolute,
                    Distribution::Normal { sigma: 1.0 },
                ),
                param(
                    "b",
                    1.0,
                    Scale::Absolute,
                    Distribution::Uniform { half_width: 1.0 },
                ),
                param(
                    "c",
                    1.0,
                    Scale::Relative,
                    Distribution::TruncatedNormal {
                        sigma: 0.1,
                        lower: -0.1,
                        upper: 0.2,
                    },
                ),
            ],
        );
        let s = Sampler::new(&sp).unwrap();
        let mut u = [0.0; 3];
        let mut hit = vec![vec![0u32; n as usize]; 3];
        for k in 0..n {
            s.uniforms(k, &mut u);
            for j in 0..3 {
                let stratum = s.lhs_stratum(j, k).unwrap();
                hit[j][stratum as usize] += 1;
                let (lo, hi) = (stratum as f64 / n as f64, (stratum + 1) as f64 / n as f64);
                assert!(
                    u[j] >= lo && u[j] <= hi,
                    "n={n} k={k} j={j}: u={} not in stratum {stratum}",
                    u[j]
                );
            }
        }
        for (j, h) in hit.iter().enumerate() {
            assert!(
                h.iter().all(|&c| c == 1),
                "n={n}, parameter {j}: strata not hit exactly once"
            );
        }
        // The permutations of different parameters differ (otherwise LHS would correlate them).
        if n >= 64 {
            let same = (0..n)
                .filter(|&k| s.lhs_stratum(0, k) == s.lhs_stratum(1, k))
                .count();
            assert!(same < 10, "n={n}: {same} equal strata");
        }
    }
    // Stratification makes the mean of a monotone linear output far more precise than MC:
    // the error is O(σ/N^1.5) instead of σ/√N.
    let n = 2000;
    let s = spec(
        sampling(
            4,
            n,
            Method::LatinHypercube,
            vec![param(
                "x",
                0.0,
                Scale::Absolute,
                Distribution::Normal { sigma: 1.0 },
            )],
        ),
        vec![output("y", None, None)],
    );
    let y = &run(&s, |p, o| o[0] = p[0]).summaries()[0];
    assert!(
        y.mean.abs() < 0.05 / (n as f64).sqrt(),
        "LHS mean {}",
        y.mean
    );
}

/// A spec with correlation, three distributions and outputs that include failures.
fn mixed_spec(method: Method, total: u64) -> SweepSpec {
    let mut sp = sampling(
        99,
        total,
        method,
        vec![
            param(
                "k1",
                150.0,
                Scale::Relative,
                Distribution::NormalBand { three_sigma: 0.15 },
            ),
            param(
                "k2",
                700.0,
                Scale::Relative,
                Distribution::Normal { sigma: 0.05 },
            ),
            param(
                "x",
                0.0,
                Scale::Absolute,
                Distribution::Uniform { half_width: 5.0 },
            ),
            param(
                "m",
                150.0,
                Scale::Absolute,
                Distribution::TruncatedNormal {
                    sigma: 2.0,
                    lower: -3.0,
                    upper: 3.0,
                },
            ),
        ],
    );
    sp.correlations = vec![CorrelationGroup {
        members: vec!["k1".into(), "k2".into()],
        matrix: vec![vec![1.0, 0.5], vec![0.5, 1.0]],
    }];
    let mut s = spec(
        sp,
        vec![
            output("f", Some(1.5), Some(1.9)),
            output("sqrt_x", None, Some(2.0)),
            OutputSpec {
                name: "fixed".into(),
                limits: Limits::default(),
                range: RangeRule::Fixed { lo: -1.0, hi: 1.0 },
            },
        ],
    );
    s.bins = 2048;
    s
}

fn mixed_eval(p: &[f64], o: &mut [f64]) {
    o[0] = ((p[0] + p[1]) / p[3]).sqrt() / (2.0 * std::f64::consts::PI);
    o[1] = p[2].sqrt(); // NaN for x < 0: failed samples
    o[2] = p[2] / 4.0; // partly outside the fixed range [-1, 1]
}

fn assert_same_counts(a: &Partial, b: &Partial) {
    assert_eq!(a.identity, b.identity);
    assert_eq!(a.range, b.range);
    assert_eq!(a.outputs.len(), b.outputs.len());
    for (x, y) in a.outputs.iter().zip(&b.outputs) {
        assert_eq!(x.histogram, y.histogram, "{}", x.name);
        assert_eq!(x.violations, y.violations, "{}", x.name);
        assert_eq!(x.non_finite, y.non_finite);
        assert_eq!(x.moments.count, y.moments.count);
        assert_eq!(x.moments.min.to_bits(), y.moments.min.to_bits());
        assert_eq!(x.moments.max.to_bits(), y.moments.max.to_bits());
        // Rounding of a mean scales with the magnitude of the values, not of the mean.
        let scale = y.moments.min.abs().max(y.moments.max.abs());
        within("merged mean", x.moments.mean, y.moments.mean, 1e-12 * scale);
        within(
            "merged M2",
            x.moments.m2,
            y.moments.m2,
            1e-10 * y.moments.m2,
        );
        let (sx, sy) = (x.summary(), y.summary());
        assert_eq!(sx.p01.to_bits(), sy.p01.to_bits());
        assert_eq!(sx.p99.to_bits(), sy.p99.to_bits());
    }
}

#[test]
fn merged_shards_equal_one_run() {
    let total = 10_007; // not divisible by 3 or 7: uneven splits
    let dir = tempfile::tempdir().unwrap();
    for method in [Method::MonteCarlo, Method::LatinHypercube] {
        let s = mixed_spec(method, total);
        let single = run(&s, mixed_eval);
        assert!(
            single.outputs[1].non_finite > 4000,
            "about half the samples fail sqrt"
        );
        assert!(
            single.outputs[2].histogram.underflow > 0 && single.outputs[2].histogram.overflow > 0
        );
        for count in [1u32, 3, 7] {
            let mut parts: Vec<Partial> = (0..count)
                .map(|i| {
                    let p = sweep(
                        &s,
                        Shard::new(i, count).unwrap(),
                        mixed_eval,
                        &SweepOptions::default(),
                    )
                    .unwrap();
                    // Through the JSON files, as on a cluster.
                    let path = dir.path().join(format!("{method}-{count}-{i}.json"));
                    p.write_json(&path).unwrap();
                    Partial::read_json(&path).unwrap()
                })
                .collect();
            parts.reverse(); // order of the files must not matter
            let merged = merge_partials(&parts).unwrap();
            assert!(merged.is_whole_run());
            assert_same_counts(&merged, &single);
            if count == 1 {
                // Bit for bit, through the JSON files too (serde_json's float_roundtrip).
                assert!(
                    merged.to_json() == single.to_json(),
                    "one shard is not the single run"
                );
            }
        }
    }
}

#[test]
fn bit_identical_for_one_and_two_threads() {
    let s = mixed_spec(Method::MonteCarlo, 50_000);
    let in_pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                sweep(
                    &s,
                    Shard::new(1, 2).unwrap(),
                    mixed_eval,
                    &SweepOptions::default(),
                )
                .unwrap()
            })
    };
    let (one, two) = (in_pool(1), in_pool(2));
    assert!(one.to_json() == two.to_json(), "1 and 2 threads differ");
    // Another chunk size: counts identical, moments equal to rounding.
    let other = sweep(
        &s,
        Shard::new(1, 2).unwrap(),
        mixed_eval,
        &SweepOptions {
            chunk_size: 777,
            ..Default::default()
        },
    )
    .unwrap();
    assert_same_counts(&other, &one);
}

#[test]
fn progress_and_stop() {
    let s = mixed_spec(Method::MonteCarlo, 20_000);
    let last = AtomicU64::new(0);
    let progress = |done: u64, total: u64| {
        assert_eq!(total, 10_000);
        assert!(done >= last.load(Ordering::Relaxed));
        last.store(done, Ordering::Relaxed);
    };
    let p = sweep(
        &s,
        Shard::new(0, 2).unwrap(),
        mixed_eval,
        &SweepOptions {
            progress: Some(&progress),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(p.complete);
    assert_eq!(last.load(Ordering::Relaxed), 10_000);

    // Stop after the first wave (2 threads: 8 chunks of 1024 < 10 000 samples): a shorter,
    // incomplete partial that merge refuses.
    let stop = AtomicBool::new(false);
    let stopper = |_: u64, _: u64| stop.store(true, Ordering::Relaxed);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let q = pool
        .install(|| {
            sweep(
                &s,
                Shard::new(1, 2).unwrap(),
                mixed_eval,
                &SweepOptions {
                    progress: Some(&stopper),
                    stop: Some(&stop),
                    ..Default::default()
                },
            )
        })
        .unwrap();
    assert!(!q.complete && q.samples() > 0 && q.samples() < 10_000);
    assert_eq!(
        q.outputs[0].moments.count + q.outputs[0].non_finite,
        q.samples()
    );
    assert!(matches!(
        merge_partials(&[p, q]),
        Err(RobustError::IncompleteShard { index: 1, .. })
    ));
}

#[test]
fn bad_distributions_and_correlations_are_typed_errors() {
    let n = |d| {
        sampling(
            1,
            10,
            Method::MonteCarlo,
            vec![
                param("a", 1.0, Scale::Absolute, d),
                param(
                    "b",
                    2.0,
                    Scale::Absolute,
                    Distribution::Normal { sigma: 1.0 },
                ),
                param(
                    "c",
                    3.0,
                    Scale::Absolute,
                    Distribution::Normal { sigma: 1.0 },
                ),
            ],
        )
    };
    for d in [
        Distribution::Normal { sigma: -1.0 },
        Distribution::Normal { sigma: f64::NAN },
        Distribution::NormalBand { three_sigma: -0.1 },
        Distribution::Uniform { half_width: -2.0 },
        Distribution::TruncatedNormal {
            sigma: 0.0,
            lower: -1.0,
            upper: 1.0,
        },
        Distribution::TruncatedNormal {
            sigma: 1.0,
            lower: 1.0,
            upper: -1.0,
        },
        Distribution::TruncatedNormal {
            sigma: 1.0,
            lower: 50.0,
            upper: 60.0,
        },
    ] {
        assert!(
            matches!(
                Sampler::new(&n(d)),
                Err(RobustError::InvalidDistribution { .. })
            ),
            "{d:?}"
        );
    }
    let mut rel = n(Distribution::Normal { sigma: 0.1 });
    rel.parameters[0].scale = Scale::Relative;
    rel.parameters[0].nominal = 0.0;
    assert!(matches!(
        Sampler::new(&rel),
        Err(RobustError::InvalidDistribution { .. })
    ));
    let mut dup = n(Distribution::Normal { sigma: 0.1 });
    dup.parameters[1].name = "a".into();
    assert!(matches!(
        Sampler::new(&dup),
        Err(RobustError::DuplicateParameter(_))
    ));
    let mut zero = n(Distribution::Normal { sigma: 0.1 });
    zero.samples = 0;
    assert!(matches!(Sampler::new(&zero), Err(RobustError::NoSamples)));

    let with = |members: &[&str], matrix: Vec<Vec<f64>>| {
        let mut sp = n(Distribution::Normal { sigma: 1.0 });
        sp.correlations = vec![CorrelationGroup {
            members: members.iter().map(|s| s.to_string()).collect(),
            matrix,
        }];
        Sampler::new(&sp)
    };
    let abc = ["a", "b", "c"];
    assert!(with(
        &abc,
        vec![
            vec![1.0, 0.2, 0.1],
            vec![0.2, 1.0, 0.3],
            vec![0.1, 0.3, 1.0]
        ]
    )
    .is_ok());
    assert!(matches!(
        with(
            &abc,
            vec![
                vec![1.0, 1.5, 0.0],
                vec![1.5, 1.0, 0.0],
                vec![0.0, 0.0, 1.0]
            ]
        ),
        Err(RobustError::CorrelationOutOfRange { row: 0, col: 1, .. })
    ));
    assert!(matches!(
        with(
            &abc,
            vec![
                vec![1.0, 0.2, 0.0],
                vec![0.3, 1.0, 0.0],
                vec![0.0, 0.0, 1.0]
            ]
        ),
        Err(RobustError::CorrelationNotSymmetric { .. })
    ));
    assert!(matches!(
        with(
            &abc,
            vec![
                vec![1.0, 0.2, 0.0],
                vec![0.2, 0.9, 0.0],
                vec![0.0, 0.0, 1.0]
            ]
        ),
        Err(RobustError::CorrelationDiagonal { index: 1, .. })
    ));
    // Entries in range and symmetric, but det < 0.
    assert!(matches!(
        with(
            &abc,
            vec![
                vec![1.0, 0.9, 0.1],
                vec![0.9, 1.0, 0.9],
                vec![0.1, 0.9, 1.0]
            ]
        ),
        Err(RobustError::CorrelationNotPositiveDefinite { group: 0 })
    ));
    // Singular (perfect correlation) is refused too.
    assert!(matches!(
        with(&["a", "b"], vec![vec![1.0, 1.0], vec![1.0, 1.0]]),
        Err(RobustError::CorrelationNotPositiveDefinite { .. })
    ));
    assert!(matches!(
        with(&["a", "b"], vec![vec![1.0]]),
        Err(RobustError::CorrelationShape { .. })
    ));
    assert!(matches!(
        with(&["a", "zz"], vec![vec![1.0, 0.0], vec![0.0, 1.0]]),
        Err(RobustError::CorrelationMember { .. })
    ));
    assert!(matches!(
        with(&["a", "a"], vec![vec![1.0, 0.0], vec![0.0, 1.0]]),
        Err(RobustError::CorrelationMember { .. })
    ));
    let mut two_groups = n(Distribution::Normal { sigma: 1.0 });
    let g = CorrelationGroup {
        members: vec!["a".into(), "b".into()],
        matrix: vec![vec![1.0, 0.1], vec![0.1, 1.0]],
    };
    two_groups.correlations = vec![g.clone(), g];
    assert!(matches!(
        Sampler::new(&two_groups),
        Err(RobustError::CorrelationMember { group: 1, .. })
    ));
}

#[test]
fn bad_shards_and_merges_are_typed_errors() {
    for bad in ["4/3", "3/3", "0/0", "garbage", "", "1/x", "-1/2"] {
        assert!(
            matches!(bad.parse::<Shard>(), Err(RobustError::InvalidShard { .. })),
            "{bad:?}"
        );
    }
    let s = mixed_spec(Method::MonteCarlo, 3000);
    let shard = |s: &SweepSpec, i| {
        sweep(
            s,
            Shard::new(i, 3).unwrap(),
            mixed_eval,
            &SweepOptions::default(),
        )
        .unwrap()
    };
    let parts: Vec<Partial> = (0..3).map(|i| shard(&s, i)).collect();
    assert!(merge_partials(&parts).is_ok());
    assert!(matches!(merge_partials(&[]), Err(RobustError::MergeEmpty)));

    let mut other_seed = s.clone();
    other_seed.sampling.seed += 1;
    let mix = [parts[0].clone(), parts[1].clone(), shard(&other_seed, 2)];
    assert!(matches!(
        merge_partials(&mix),
        Err(RobustError::MergeMismatch { field: "seed", .. })
    ));

    let mut other_problem = s.clone();
    other_problem.problem_hash = fnv1a64_hex(b"another problem");
    let mix = [parts[0].clone(), shard(&other_problem, 1), parts[2].clone()];
    assert!(matches!(
        merge_partials(&mix),
        Err(RobustError::MergeMismatch {
            field: "problem_hash",
            ..
        })
    ));

    let mut other_tolerance = s.clone();
    other_tolerance.sampling.parameters[2].distribution = Distribution::Uniform { half_width: 6.0 };
    let mix = [
        parts[0].clone(),
        parts[1].clone(),
        shard(&other_tolerance, 2),
    ];
    assert!(matches!(
        merge_partials(&mix),
        Err(RobustError::MergeMismatch {
            field: "spec_hash",
            ..
        })
    ));

    let dup = [parts[0].clone(), parts[1].clone(), parts[1].clone()];
    assert!(matches!(
        merge_partials(&dup),
        Err(RobustError::DuplicateShard { index: 1 })
    ));
    let missing = [parts[0].clone(), parts[2].clone()];
    assert!(matches!(
        merge_partials(&missing),
        Err(RobustError::MissingShard { index: 1, count: 3 })
    ));

    let halves = sweep(
        &s,
        Shard::new(0, 2).unwrap(),
        mixed_eval,
        &SweepOptions::default(),
    )
    .unwrap();
    let mix = [parts[0].clone(), halves];
    assert!(matches!(
        merge_partials(&mix),
        Err(RobustError::MergeMismatch {
            field: "shard count",
            ..
        })
    ));

    // A tampered range (claims shard 0 but holds other samples).
    let mut tampered = parts[0].clone();
    tampered.range = 1..1001;
    let mix = [tampered, parts[1].clone(), parts[2].clone()];
    assert!(matches!(
        merge_partials(&mix),
        Err(RobustError::IncompleteShard { index: 0, .. })
    ));

    // Corrupt file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.json");
    std::fs::write(&path, "{not json").unwrap();
    assert!(matches!(
        Partial::read_json(&path),
        Err(RobustError::Io { .. })
    ));
}

/// Sampling and accumulation allocate nothing per sample; the sweep allocates per chunk.
#[test]
fn no_allocation_per_sample() {
    let s = mixed_spec(Method::LatinHypercube, 100_000);
    let sampler = Sampler::new(&s.sampling).unwrap();
    let mut scratch = sampler.scratch();
    let mut x = vec![0.0; sampler.dimension()];
    let mut acc = OutputAccumulator::new(
        "y",
        Histogram::new(0.0, 1.0, 4096).unwrap(),
        Limits::default(),
    )
    .unwrap();
    COUNT_HERE.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 0..10_000 {
        sampler.sample(k, &mut scratch, &mut x);
        acc.push(x[2]);
    }
    let sampled = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(sampled, 0, "allocations while sampling and accumulating");

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .start_handler(|_| COUNT_HERE.with(|c| c.set(true)))
        .build()
        .unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let p = pool.install(|| sweep(&s, Shard::WHOLE, mixed_eval, &SweepOptions::default()).unwrap());
    let swept = ALLOCATIONS.load(Ordering::Relaxed) - before;
    COUNT_HERE.with(|c| c.set(false));
    assert!(p.complete);
    // ~98 chunks + the pilot, each a handful of buffers: far below one per sample.
    assert!(
        swept < 100_000 / 20,
        "{swept} allocations for 100 000 samples"
    );
    println!("sweep of 100 000 samples: {swept} allocations");
}
