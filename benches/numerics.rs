//! Hand-written numerics against maintained crates, on the real matrices of
//! `problems/vehicle.toml`'s stage-4 vehicle (flexible frame, 584 DOF). This bench
//! decided that faer replaces two hand-written kernels (issue 11, item 6); the figures
//! are in the module docs of `vehicle::sparse_ldlt` and `vehicle::transmissibility`.
//!
//! (a) `vehicle::sparse_ldlt`, faer 0.24's sparse `L D Lᵀ` (AMD ordering, simplicial or
//!     supernodal as faer chooses; what `vehicle::lanczos` uses): symbolic,
//!     factorisation of `K` and of the indefinite `K − λ_c M` of the Sturm check (λ_c at
//!     500 Hz) with the inertia count, and one solve. It replaced a profile (skyline)
//!     `L D Lᵀ` with an RCM ordering, measured here at 1.83 ms (RCM + profile), 1.21 ms
//!     (factor `K`), 1.19 ms (factor and count) and 70 µs (solve) before it was removed.
//! (b) the coupled modal system of a loss-factor sweep (`J × J`, J the kept modes):
//!     faer's in-place partial-pivoting LU (allocation-free; what
//!     `vehicle::transmissibility` uses) against the complex Gaussian elimination it
//!     replaced (kept below as [`gauss_in_place`]) and nalgebra's complex LU
//!     (allocating).
//!
//! Run: `cargo bench --bench numerics -- --warm-up-time 1 --measurement-time 3`.

use criterion::{criterion_group, criterion_main, Criterion};
use faer::c64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::{Mat, Par};
use mountopt::problem::raw_vehicle::FrameVariant;
use mountopt::vehicle::coupled::{assemble_stage, solve_stage, stage1_shapes};
use mountopt::vehicle::sparse_ldlt::{Ldl, Pattern};
use mountopt::vehicle::transmissibility::HarmonicModel;
use nalgebra::{Complex, DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;

/// `vehicle::sparse_ldlt` (faer's sparse `L D Lᵀ`, what `vehicle::lanczos` uses):
/// symbolic analysis, factor of `K`, factor of `K − λ_c M` with the Sturm count, one solve.
fn sparse_ldlt(c: &mut Criterion, k: &DMatrix<f64>, m: &DMatrix<f64>, lam_c: f64) {
    let n = k.nrows();
    let pattern = Pattern::new(k, m);
    let sturm = Ldl::factor(&pattern, k, Some((m, -lam_c))).expect("K - λc M factors");
    eprintln!(
        "n = {n}: faer {}, L {} entries; Sturm count at λc {}",
        if pattern.is_supernodal() {
            "supernodal"
        } else {
            "simplicial"
        },
        pattern.factor_len(),
        sturm.negative_pivots(),
    );
    let mut g = c.benchmark_group("numerics_ldlt");
    g.sample_size(30);
    g.bench_function("faer_amd_symbolic", |b| {
        b.iter(|| black_box(Pattern::new(k, m).factor_len()))
    });
    g.bench_function("faer_factor_k", |b| {
        b.iter(|| black_box(Ldl::factor(&pattern, k, None).unwrap().negative_pivots()))
    });
    g.bench_function("faer_factor_k_minus_lc_m_and_count", |b| {
        b.iter(|| {
            black_box(
                Ldl::factor(&pattern, k, Some((m, -lam_c)))
                    .unwrap()
                    .negative_pivots(),
            )
        })
    });
    // one solve with K (the Lanczos operator's step)
    let mut op = Ldl::factor(&pattern, k, None).unwrap();
    let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut x = rhs.clone();
    g.bench_function("faer_solve", |b| {
        b.iter(|| {
            x.copy_from_slice(&rhs);
            op.solve_in_place(&pattern, &mut x);
            black_box(x[0])
        })
    });
    g.finish();
}

/// The complex Gaussian elimination with partial pivoting that `vehicle::transmissibility`
/// used before faer's LU (kept here as the measured reference): row-major augmented
/// `[A | b]` (`n × (n + 1)`, real and imaginary parts separate); the solution overwrites
/// the last column.
fn gauss_in_place(ar: &mut [f64], ai: &mut [f64], n: usize) {
    let wd = n + 1;
    for k in 0..n {
        let mut piv = k;
        let mut best = 0.0;
        for i in k..n {
            let v = ar[i * wd + k].powi(2) + ai[i * wd + k].powi(2);
            if v > best {
                best = v;
                piv = i;
            }
        }
        if piv != k {
            for j in k..wd {
                ar.swap(k * wd + j, piv * wd + j);
                ai.swap(k * wd + j, piv * wd + j);
            }
        }
        let (pr, pi) = (ar[k * wd + k], ai[k * wd + k]);
        let d = 1.0 / (pr * pr + pi * pi);
        let (ir, ii) = (pr * d, -pi * d);
        for i in k + 1..n {
            let (xr, xi) = (ar[i * wd + k], ai[i * wd + k]);
            let (fr, fi) = (xr * ir - xi * ii, xr * ii + xi * ir);
            for j in k..wd {
                let (yr, yi) = (ar[k * wd + j], ai[k * wd + j]);
                ar[i * wd + j] -= fr * yr - fi * yi;
                ai[i * wd + j] -= fr * yi + fi * yr;
            }
        }
    }
    for k in (0..n).rev() {
        let (mut sr, mut si) = (ar[k * wd + n], ai[k * wd + n]);
        for j in k + 1..n {
            let (xr, xi) = (ar[k * wd + j], ai[k * wd + j]);
            let (yr, yi) = (ar[j * wd + n], ai[j * wd + n]);
            sr -= xr * yr - xi * yi;
            si -= xr * yi + xi * yr;
        }
        let (pr, pi) = (ar[k * wd + k], ai[k * wd + k]);
        let d = 1.0 / (pr * pr + pi * pi);
        ar[k * wd + n] = (sr * pr + si * pi) * d;
        ai[k * wd + n] = (si * pr - sr * pi) * d;
    }
}

/// A coupled modal system like the loss-factor sweep's: `Λ − ω²I + i(H + ωD)`, `J × J`,
/// with the stage's λ_j, a dense symmetric `H` (η-scaled modal mount stiffness) and
/// modal damping `D`, at 50 Hz; right-hand side the modal force.
fn complex_vs_lu(c: &mut Criterion, lambda: &[f64]) {
    let j = lambda.len();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let om = 2.0 * std::f64::consts::PI * 50.0;
    let mut h = DMatrix::<f64>::zeros(j, j);
    for a in 0..j {
        for b in 0..=a {
            let v = 0.1 * rng.random_range(-1.0..1.0) * (lambda[a] * lambda[b]).sqrt().min(1e7);
            h[(a, b)] = v;
            h[(b, a)] = v;
        }
    }
    let p: Vec<f64> = (0..j).map(|_| rng.random_range(-1.0..1.0)).collect();
    let wd = j + 1;
    let fill = |ar: &mut [f64], ai: &mut [f64]| {
        for a in 0..j {
            for b in 0..j {
                ar[a * wd + b] = if a == b { lambda[a] - om * om } else { 0.0 };
                ai[a * wd + b] = h[(a, b)]
                    + if a == b {
                        om * 0.1 * lambda[a].sqrt()
                    } else {
                        0.0
                    };
            }
            ar[a * wd + j] = p[a];
            ai[a * wd + j] = 0.0;
        }
    };
    let (mut ar, mut ai) = (vec![0.0; j * wd], vec![0.0; j * wd]);
    let mut g = c.benchmark_group("numerics_complex_solve");
    g.sample_size(50);
    g.bench_function(format!("ours_gauss_{j}"), |b| {
        b.iter(|| {
            fill(&mut ar, &mut ai);
            gauss_in_place(&mut ar, &mut ai, j);
            black_box(ar[j])
        })
    });
    // faer, in place (no allocation in the loop)
    let mut a = Mat::<c64>::zeros(j, j);
    let mut x = Mat::<c64>::zeros(j, 1);
    let (mut perm, mut perm_inv) = (vec![0usize; j], vec![0usize; j]);
    let mut fbuf = MemBuffer::new(
        lu_factor::lu_in_place_scratch::<usize, c64>(j, j, Par::Seq, Default::default()).or(
            lu_solve::solve_in_place_scratch::<usize, c64>(j, 1, Par::Seq),
        ),
    );
    g.bench_function(format!("faer_lu_in_place_{j}"), |b| {
        b.iter(|| {
            fill(&mut ar, &mut ai);
            for r in 0..j {
                for s in 0..j {
                    a[(r, s)] = c64::new(ar[r * wd + s], ai[r * wd + s]);
                }
                x[(r, 0)] = c64::new(ar[r * wd + j], 0.0);
            }
            let (_, rp) = lu_factor::lu_in_place(
                a.as_mut(),
                &mut perm,
                &mut perm_inv,
                Par::Seq,
                MemStack::new(&mut fbuf),
                Default::default(),
            );
            lu_solve::solve_in_place(
                a.as_ref(),
                a.as_ref(),
                rp,
                x.as_mut(),
                Par::Seq,
                MemStack::new(&mut fbuf),
            );
            black_box(x[(0, 0)])
        })
    });
    g.bench_function(format!("nalgebra_lu_{j}"), |b| {
        b.iter(|| {
            fill(&mut ar, &mut ai);
            let a = DMatrix::from_fn(j, j, |r, s| Complex::new(ar[r * wd + s], ai[r * wd + s]));
            let rhs = DVector::from_fn(j, |r, _| Complex::new(ar[r * wd + j], 0.0));
            black_box(a.lu().solve(&rhs).unwrap()[0])
        })
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    let p = mountopt::problem::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/vehicle.toml"
    )))
    .unwrap();
    let v = p.vehicle.clone().expect("[vehicle]");
    let sys = assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap();
    let lam_c = (2.0 * std::f64::consts::PI * v.modal_limit_hz()).powi(2);
    sparse_ldlt(c, &sys.k, &sys.m, lam_c);
    let s1 = stage1_shapes(&p, &v).unwrap();
    let r = solve_stage(sys, &s1).unwrap();
    let t = &v.transmissibility;
    let force = t.force(r.system.k.nrows(), &p.powertrain.cg);
    let cutoff = v.modal_limit_hz();
    let h = HarmonicModel::new(&r.system, &r.modes, &force, cutoff, 0.05, 0.1).unwrap();
    let lam_cut = (2.0 * std::f64::consts::PI * cutoff).powi(2);
    let lambda: Vec<f64> = r
        .modes
        .eigenvalues
        .iter()
        .copied()
        .filter(|&l| l <= lam_cut)
        .take(h.kept_modes())
        .collect();
    complex_vs_lu(c, &lambda);
}

criterion_group!(benches, bench);
criterion_main!(benches);
