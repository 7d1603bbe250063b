//! Hand-written numerics against maintained crates, on the real matrices of
//! `problems/vehicle.toml`'s stage-4 vehicle (flexible frame, 584 DOF):
//!
//! (a) the profile `L D Lᵀ` + RCM of `vehicle::skyline` (what `vehicle::lanczos` uses)
//!     against faer 0.24's sparse `L D Lᵀ` (AMD ordering, simplicial or supernodal as
//!     faer chooses): symbolic, factorisation of `K` and of the indefinite `K − λ_c M`
//!     of the Sturm check (λ_c at 500 Hz), and one solve. The inertia count of faer's
//!     factor is read from its `D` and printed against ours.
//! (b) the complex Gaussian elimination of `vehicle::transmissibility` (the coupled
//!     modal system of a loss-factor sweep, `J × J` with J the kept modes) against
//!     faer's in-place partial-pivoting LU (allocation-free, like ours) and nalgebra's
//!     complex LU (allocating).
//!
//! Run: `cargo bench --bench numerics -- --warm-up-time 1 --measurement-time 3`.

use criterion::{criterion_group, criterion_main, Criterion};
use faer::c64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal, CholeskySymbolicParams, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Par, Side};
use mountopt::problem::raw_vehicle::FrameVariant;
use mountopt::vehicle::coupled::{assemble_stage, solve_stage, stage1_shapes};
use mountopt::vehicle::skyline::{Profile, ProfileLdl};
use mountopt::vehicle::transmissibility::{
    complex_solve_in_place, powertrain_force, HarmonicModel,
};
use nalgebra::{Complex, DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;

/// The lower triangle of `a + c·b` as a faer sparse matrix.
fn lower_csc(a: &DMatrix<f64>, b: &DMatrix<f64>, c: f64) -> SparseColMat<usize, f64> {
    let n = a.nrows();
    let mut t = Vec::new();
    for j in 0..n {
        for i in j..n {
            if a[(i, j)] != 0.0 || b[(i, j)] != 0.0 {
                t.push(Triplet::new(i, j, a[(i, j)] + c * b[(i, j)]));
            }
        }
    }
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

/// faer's symbolic `L D Lᵀ` (AMD) of `a`'s pattern.
fn faer_symbolic(a: &SparseColMat<usize, f64>) -> SymbolicCholesky<usize> {
    factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .unwrap()
}

/// faer's numeric `L D Lᵀ` of `a` into `values`; `false` on a zero pivot.
fn faer_ldlt(
    sym: &SymbolicCholesky<usize>,
    a: &SparseColMat<usize, f64>,
    values: &mut [f64],
    buf: &mut MemBuffer,
) -> bool {
    sym.factorize_numeric_ldlt(
        values,
        a.as_ref(),
        Side::Lower,
        LdltRegularization::default(),
        Par::Seq,
        MemStack::new(buf),
        Default::default(),
    )
    .is_ok()
}

/// Negative entries of faer's `D` (the inertia count of the factored matrix).
fn faer_negative_pivots(sym: &SymbolicCholesky<usize>, values: &[f64]) -> usize {
    match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = s.factor();
            let (cp, ri) = (f.col_ptr(), f.row_idx());
            (0..s.nrows())
                .filter(|&j| (cp[j]..cp[j + 1]).any(|p| ri[p] == j && values[p] < 0.0))
                .count()
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let l = supernodal::SupernodalLdltRef::new(s, values);
            (0..s.n_supernodes())
                .map(|k| {
                    let v = l.supernode(k).val();
                    (0..v.ncols()).filter(|&j| v[(j, j)] < 0.0).count()
                })
                .sum()
        }
    }
}

fn skyline_vs_faer(c: &mut Criterion, k: &DMatrix<f64>, m: &DMatrix<f64>, lam_c: f64) {
    let n = k.nrows();
    let profile = Profile::new(k, m);
    let ours_k = ProfileLdl::factor(&profile, k, None).expect("K factors");
    let ours_c = ProfileLdl::factor(&profile, k, Some((m, -lam_c))).expect("K - λc M factors");
    let ka = lower_csc(k, m, 0.0);
    let kc = lower_csc(k, m, -lam_c);
    let sym = faer_symbolic(&ka);
    let kind = match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(_) => "simplicial",
        SymbolicCholeskyRaw::Supernodal(_) => "supernodal",
    };
    let mut values = vec![0.0; sym.len_val()];
    let mut buf =
        MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()));
    assert!(faer_ldlt(&sym, &kc, &mut values, &mut buf));
    eprintln!(
        "n = {n}: profile {} entries; faer {kind}, L {} entries; Sturm count at λc: ours {}, faer {}",
        profile.stored(),
        sym.len_val(),
        ours_c.negative_pivots(),
        faer_negative_pivots(&sym, &values),
    );
    let mut g = c.benchmark_group("numerics_ldlt");
    g.sample_size(30);
    g.bench_function("skyline_rcm_profile", |b| {
        b.iter(|| black_box(Profile::new(k, m).stored()))
    });
    g.bench_function("faer_amd_symbolic", |b| {
        b.iter(|| black_box(faer_symbolic(&ka).len_val()))
    });
    g.bench_function("skyline_factor_k", |b| {
        b.iter(|| {
            black_box(
                ProfileLdl::factor(&profile, k, None)
                    .unwrap()
                    .negative_pivots(),
            )
        })
    });
    g.bench_function("faer_factor_k", |b| {
        b.iter(|| black_box(faer_ldlt(&sym, &ka, &mut values, &mut buf)))
    });
    g.bench_function("skyline_factor_k_minus_lc_m_and_count", |b| {
        b.iter(|| {
            black_box(
                ProfileLdl::factor(&profile, k, Some((m, -lam_c)))
                    .unwrap()
                    .negative_pivots(),
            )
        })
    });
    g.bench_function("faer_factor_k_minus_lc_m_and_count", |b| {
        b.iter(|| {
            assert!(faer_ldlt(&sym, &kc, &mut values, &mut buf));
            black_box(faer_negative_pivots(&sym, &values))
        })
    });
    // one solve with K (the Lanczos operator's step)
    let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut x = rhs.clone();
    g.bench_function("skyline_solve", |b| {
        b.iter(|| {
            x.copy_from_slice(&rhs);
            ours_k.solve_in_place(&profile, &mut x);
            black_box(x[0])
        })
    });
    assert!(faer_ldlt(&sym, &ka, &mut values, &mut buf));
    let mut sbuf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
    let mut xf = Mat::<f64>::zeros(n, 1);
    g.bench_function("faer_solve", |b| {
        b.iter(|| {
            for i in 0..n {
                xf[(i, 0)] = rhs[i];
            }
            faer::sparse::linalg::cholesky::LdltRef::new(&sym, &values).solve_in_place_with_conj(
                Conj::No,
                xf.as_mut(),
                Par::Seq,
                MemStack::new(&mut sbuf),
            );
            black_box(xf[(0, 0)])
        })
    });
    g.finish();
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
            complex_solve_in_place(&mut ar, &mut ai, j);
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
    skyline_vs_faer(c, &sys.k, &sys.m, lam_c);
    let s1 = stage1_shapes(&p, &v).unwrap();
    let r = solve_stage(sys, &s1).unwrap();
    let t = &v.transmissibility;
    let force = powertrain_force(
        r.system.k.nrows(),
        &p.powertrain.cg,
        &t.force_point,
        &t.force_direction,
        t.amplitude_n,
    );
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
