//! Benchmarks of the 6×6 eigen kernels (`mountopt::eigen6`) on realistic problems:
//! the thesis example (pms-model.md) and 64 seeded perturbations of it (rates ±30 %,
//! positions ±30 mm, Euler angles ±10°), like the designs an optimizer evaluates.
//!
//! Every group iterates over all 64 designs per sample and reports throughput in
//! solves (criterion "elements"), so time/element = time per solve.
//! Run: `cargo bench --bench eigen6`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mountopt::eigen6::lanes::{
    pack_lane, solve_lanes, solve_lanes_values_with, solve_lanes_with, solve_many,
    solve_many_per_sample, Backend, GenEigenLanes, KLanes, MassLanes, LANES,
};
use mountopt::eigen6::{sym_eigen6, sym_eigenvalues6, GenEigen6, MassFactor6};
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const DESIGNS: usize = 64;

fn cross(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

fn euler_zxz(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let rz = |t: f64| {
        let (s, c) = t.sin_cos();
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    };
    let (sb, cb) = b.sin_cos();
    rz(a) * Matrix3::new(1.0, 0.0, 0.0, 0.0, cb, -sb, 0.0, sb, cb) * rz(c)
}

/// `Bᵀ R diag(k) Rᵀ B`, `B = [I | −[r]×]`.
fn mount_stiffness(r: &Vector3<f64>, k: &Vector3<f64>, rot: &Matrix3<f64>) -> Matrix6<f64> {
    let kg = rot * Matrix3::from_diagonal(k) * rot.transpose();
    let mut b = nalgebra::Matrix3x6::<f64>::zeros();
    b.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    b.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cross(r)));
    b.transpose() * kg * b
}

/// Thesis mass matrix (SI) and `DESIGNS` stiffness matrices; design 0 is the thesis
/// example itself, the others are seeded perturbations of it.
fn problems() -> (Matrix6<f64>, Vec<Matrix6<f64>>) {
    let (ixx, ixy, ixz, iyy, iyz, izz) = (4.0e7, 1.5e5, 7.0e5, 1.3e7, 4.5e5, 8.0e6);
    let j = Matrix3::new(ixx, -ixy, -ixz, -ixy, iyy, -iyz, -ixz, -iyz, izz) * 1e-6;
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * 150.0));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&j);
    let cg = Vector3::new(-45.0, 450.0, -1650.0);
    let mounts: [([f64; 3], [f64; 3], [f64; 3]); 4] = [
        (
            [-50.0, 275.0, -1420.0],
            [150.0, 700.0, 150.0],
            [0.0, -20.0, 0.0],
        ),
        (
            [-40.0, 275.0, -1750.0],
            [160.0, 710.0, 160.0],
            [0.0, 0.0, 0.0],
        ),
        (
            [155.0, 450.0, -2000.0],
            [50.0, 300.0, 50.0],
            [0.0, 75.0, 0.0],
        ),
        (
            [-155.0, 450.0, -2000.0],
            [50.0, 300.0, 50.0],
            [0.0, 75.0, 0.0],
        ),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let ks = (0..DESIGNS)
        .map(|d| {
            let mut k = Matrix6::zeros();
            for (p, kk, e) in mounts {
                let jit = if d == 0 { 0.0 } else { 1.0 };
                let p = Vector3::from(p).map(|x| x + jit * rng.random_range(-30.0..30.0));
                let kk = Vector3::from(kk).map(|x| x * (1.0 + jit * rng.random_range(-0.3..0.3)));
                let e = Vector3::from(e).map(|x| x + jit * rng.random_range(-10.0..10.0));
                let rot = euler_zxz(e.x.to_radians(), e.y.to_radians(), e.z.to_radians());
                k += mount_stiffness(&((p - cg) * 1e-3), &(kk * 1e3), &rot);
            }
            k
        })
        .collect();
    (m, ks)
}

/// nalgebra reference pipeline: Cholesky, `L⁻¹ K L⁻ᵀ`, `SymmetricEigen`, sort,
/// back-transform (this is what the product would do without `eigen6`).
fn nalgebra_generalized(m: &Matrix6<f64>, k: &Matrix6<f64>) -> (Vector6<f64>, Matrix6<f64>) {
    let l = m.cholesky().unwrap().l();
    let x = l.solve_lower_triangular(k).unwrap();
    let a = l.solve_lower_triangular(&x.transpose()).unwrap();
    let e = SymmetricEigen::new(a);
    let mut idx = [0usize, 1, 2, 3, 4, 5];
    idx.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
    let y = Matrix6::from_fn(|r, c| e.eigenvectors[(r, idx[c])]);
    let phi = l.transpose().solve_upper_triangular(&y).unwrap();
    (Vector6::from_fn(|i, _| e.eigenvalues[idx[i]]), phi)
}

/// Worst-case accuracy over the bench designs (printed once, not timed): eigenvalues
/// against the nalgebra pipeline, residuals, M-orthonormality, batched vs scalar.
fn accuracy_report(m: &Matrix6<f64>, f: &MassFactor6, ks: &[Matrix6<f64>]) {
    let (mut ev, mut res, mut orth, mut bvs, mut bvs_modes) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let ml = MassLanes::splat(f);
    for chunk in ks.chunks(LANES) {
        let mut kl: KLanes = [[0.0; LANES]; 21];
        for (lane, k) in chunk.iter().enumerate() {
            pack_lane(k, lane, &mut kl);
        }
        let mut out = GenEigenLanes::default();
        solve_lanes(&ml, &kl, &mut out);
        for (lane, k) in chunk.iter().enumerate() {
            let g = f.solve(k);
            let (lr, _) = nalgebra_generalized(m, k);
            let scale = g.eigenvalues.amax();
            ev = ev.max((g.eigenvalues - lr).amax() / scale);
            orth = orth.max((g.modes.transpose() * m * g.modes - Matrix6::identity()).amax());
            for j in 0..6 {
                let p = g.modes.column(j);
                let r = (k * p - m * p * g.eigenvalues[j]).norm() / (k.norm() * p.norm());
                res = res.max(r);
            }
            let b = out.lane(lane);
            bvs = bvs.max((b.eigenvalues - g.eigenvalues).amax() / scale);
            for j in 0..6 {
                let (pb, ps) = (b.modes.column(j), g.modes.column(j));
                let sign = if pb.dot(&ps) < 0.0 { -1.0 } else { 1.0 };
                bvs_modes = bvs_modes.max((pb * sign - ps).norm() / ps.norm());
            }
        }
    }
    eprintln!(
        "accuracy over {} designs: max |λ − λ_nalgebra|/max|λ| = {ev:.1e}, \
         max ‖Kφ − λMφ‖/(‖K‖‖φ‖) = {res:.1e}, max |ΦᵀMΦ − I| = {orth:.1e}, \
         batched vs scalar: λ {bvs:.1e}, modes {bvs_modes:.1e}",
        ks.len()
    );
}

fn bench(c: &mut Criterion) {
    let (m, ks) = problems();
    let f = MassFactor6::new(&m).unwrap();
    let reduced: Vec<Matrix6<f64>> = ks.iter().map(|k| f.reduce(k)).collect();
    let hz: Vec<f64> = f
        .solve(&ks[0])
        .eigenvalues
        .iter()
        .map(|l| l.sqrt() / std::f64::consts::TAU)
        .collect();
    eprintln!("thesis eigenfrequencies [Hz]: {hz:.2?}");
    let sweeps: Vec<usize> = reduced
        .iter()
        .map(mountopt::eigen6::jacobi_sweeps)
        .collect();
    eprintln!(
        "Jacobi sweeps over the {DESIGNS} designs: min {} max {} mean {:.2}",
        sweeps.iter().min().unwrap(),
        sweeps.iter().max().unwrap(),
        sweeps.iter().sum::<usize>() as f64 / DESIGNS as f64
    );
    eprintln!("batched backend detected: {:?}", Backend::detect());
    accuracy_report(&m, &f, &ks);

    let mut g = c.benchmark_group("eigen6");
    g.throughput(Throughput::Elements(DESIGNS as u64));

    g.bench_function("sym_eigen6 (reduced A)", |b| {
        b.iter(|| {
            for a in &reduced {
                black_box(sym_eigen6(black_box(a)));
            }
        })
    });
    g.bench_function("sym_eigenvalues6 (reduced A)", |b| {
        b.iter(|| {
            for a in &reduced {
                black_box(sym_eigenvalues6(black_box(a)));
            }
        })
    });
    g.bench_function("nalgebra SymmetricEigen (reduced A)", |b| {
        b.iter(|| {
            for a in &reduced {
                black_box(SymmetricEigen::new(*black_box(a)));
            }
        })
    });
    g.bench_function("MassFactor6::solve", |b| {
        b.iter(|| {
            for k in &ks {
                black_box(f.solve(black_box(k)));
            }
        })
    });
    g.bench_function("MassFactor6::reduce", |b| {
        b.iter(|| {
            for k in &ks {
                black_box(f.reduce(black_box(k)));
            }
        })
    });
    g.bench_function("MassFactor6::solve_values", |b| {
        b.iter(|| {
            for k in &ks {
                black_box(f.solve_values(black_box(k)));
            }
        })
    });
    g.bench_function("nalgebra generalized pipeline", |b| {
        b.iter(|| {
            for k in &ks {
                black_box(nalgebra_generalized(black_box(&m), black_box(k)));
            }
        })
    });

    // Batched: the designs pre-packed in SoA (as a batched evaluation would build them).
    let ml = MassLanes::splat(&f);
    let packed: Vec<KLanes> = ks
        .chunks(LANES)
        .map(|chunk| {
            let mut kl: KLanes = [[0.0; LANES]; 21];
            for (lane, k) in chunk.iter().enumerate() {
                pack_lane(k, lane, &mut kl);
            }
            kl
        })
        .collect();
    for backend in [Backend::Portable, Backend::Avx2] {
        if !backend.is_available() {
            continue;
        }
        let mut out = GenEigenLanes::default();
        g.bench_function(format!("solve_lanes {backend:?}"), |b| {
            b.iter(|| {
                for kl in &packed {
                    solve_lanes_with(backend, &ml, black_box(kl), &mut out);
                    black_box(&out);
                }
            })
        });
        let mut vals = [[0.0; LANES]; 6];
        g.bench_function(format!("solve_lanes_values {backend:?}"), |b| {
            b.iter(|| {
                for kl in &packed {
                    solve_lanes_values_with(backend, &ml, black_box(kl), &mut vals);
                    black_box(&vals);
                }
            })
        });
    }
    let mut out = vec![
        GenEigen6 {
            eigenvalues: Vector6::zeros(),
            modes: Matrix6::zeros(),
        };
        DESIGNS
    ];
    g.bench_function("solve_many (Matrix6 in/out, packing included)", |b| {
        b.iter(|| {
            solve_many(&f, black_box(&ks), &mut out);
            black_box(&out);
        })
    });
    // Robustness sweeps: one mass matrix per sample (here m and J scaled per design).
    let masses: Vec<MassFactor6> = (0..DESIGNS)
        .map(|d| MassFactor6::new(&(m * (1.0 + 0.002 * d as f64))).unwrap())
        .collect();
    g.bench_function("solve_many_per_sample (per-design M)", |b| {
        b.iter(|| {
            solve_many_per_sample(black_box(&masses), black_box(&ks), &mut out);
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
