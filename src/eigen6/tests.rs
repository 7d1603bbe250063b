//! Tests of the 6×6 eigen kernels against nalgebra's `SymmetricEigen`, closed forms,
//! invariants (orthonormality, residuals, recomposition) and the thesis example.

// Index loops mirror the subscripts of the equations and give LLVM fixed trip
// counts to unroll and vectorize; iterator rewrites would obscure both.
#![allow(clippy::needless_range_loop)]

use super::lanes::{
    pack_lane, packed_index, solve_lanes_values_with, solve_lanes_with, solve_many,
    solve_many_per_sample, solve_many_values, Backend, GenEigenLanes, KLanes, MassLanes, LANES,
};
use super::*;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------- helpers

fn cross(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// `R = Rz(a) Rx(b) Rz(c)` (Z-X-Z Euler angles, radians).
fn euler_zxz(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    rz(a) * rx(b) * rz(c)
}

/// `Bᵀ R diag(k) Rᵀ B` with `B = [I | −[r]×]` (pms-model.md).
fn mount_stiffness(r: &Vector3<f64>, k: &Vector3<f64>, rot: &Matrix3<f64>) -> Matrix6<f64> {
    let kg = rot * Matrix3::from_diagonal(k) * rot.transpose();
    let mut b = nalgebra::Matrix3x6::<f64>::zeros();
    b.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    b.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cross(r)));
    b.transpose() * kg * b
}

fn block_mass(m: f64, j: &Matrix3<f64>) -> Matrix6<f64> {
    let mut mm = Matrix6::zeros();
    mm.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * m));
    mm.fixed_view_mut::<3, 3>(3, 3).copy_from(j);
    mm
}

/// The thesis example (pms-model.md, tables 1–5) in SI units: `(M, K)`.
fn thesis() -> (Matrix6<f64>, Matrix6<f64>) {
    let (ixx, ixy, ixz, iyy, iyz, izz) = (4.0e7, 1.5e5, 7.0e5, 1.3e7, 4.5e5, 8.0e6);
    let j = Matrix3::new(ixx, -ixy, -ixz, -ixy, iyy, -iyz, -ixz, -iyz, izz) * 1e-6;
    let m = block_mass(150.0, &j);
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
    let mut k = Matrix6::zeros();
    for (p, kk, e) in mounts {
        let r = (Vector3::from(p) - cg) * 1e-3;
        let rot = euler_zxz(e[0].to_radians(), e[1].to_radians(), e[2].to_radians());
        k += mount_stiffness(&r, &(Vector3::from(kk) * 1e3), &rot);
    }
    (m, k)
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    (rng.random_range(lo.ln()..hi.ln())).exp()
}

fn random_rotation(rng: &mut ChaCha8Rng) -> Matrix3<f64> {
    let tau = std::f64::consts::TAU;
    euler_zxz(
        rng.random_range(0.0..tau),
        rng.random_range(0.0..tau),
        rng.random_range(0.0..tau),
    )
}

fn random_orthogonal6(rng: &mut ChaCha8Rng) -> Matrix6<f64> {
    let x = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0));
    x.qr().q()
}

/// Realistic mass: `m ≈ 100–200 kg`, `J = Q diag(1–40 kg·m²) Qᵀ` (full in vehicle axes).
/// With `offset`, the mass matrix is written about a point off the CG, so the
/// translation-rotation blocks couple (a general SPD `M`).
fn random_mass(rng: &mut ChaCha8Rng, offset: bool) -> Matrix6<f64> {
    let m = rng.random_range(100.0..200.0);
    let q = random_rotation(rng);
    let d = Vector3::from_fn(|_, _| rng.random_range(1.0..40.0));
    let j = q * Matrix3::from_diagonal(&d) * q.transpose();
    let mm = block_mass(m, &j);
    if offset {
        // q_cg = T q_point with T = [[I, −[c]×], [0, I]]; M_point = Tᵀ M T.
        let c = Vector3::from_fn(|_, _| rng.random_range(-0.3..0.3));
        let mut t = Matrix6::identity();
        t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cross(&c)));
        t.transpose() * mm * t
    } else {
        mm
    }
}

/// Realistic stiffness from `n` random mounts (rates 1e5–1e6 N/m, positions ±0.6 m).
fn random_mount_k(rng: &mut ChaCha8Rng, n: usize) -> Matrix6<f64> {
    let mut k = Matrix6::zeros();
    for _ in 0..n {
        let r = Vector3::from_fn(|_, _| rng.random_range(-0.6..0.6));
        let kk = Vector3::from_fn(|_, _| log_uniform(rng, 1e5, 1e6));
        let rot = random_rotation(rng);
        k += mount_stiffness(&r, &kk, &rot);
    }
    k
}

/// Random SPD/PSD `K = D G D`, `G = XᵀX / rank` with `X` rank×6 Gaussian-ish, `D` the
/// square roots of translational (1e5–1e6) and rotational (1e3–1e5) scales.
fn random_scaled_gram(rng: &mut ChaCha8Rng, rank: usize) -> Matrix6<f64> {
    let mut g = Matrix6::zeros();
    for _ in 0..rank {
        let x = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
        g += x * x.transpose();
    }
    let d = Vector6::from_fn(|i, _| {
        if i < 3 {
            log_uniform(rng, 1e5, 1e6).sqrt()
        } else {
            log_uniform(rng, 1e3, 1e5).sqrt()
        }
    });
    let dm = Matrix6::from_diagonal(&d);
    dm * g * dm
}

/// Random symmetric matrix with entries over several orders of magnitude.
fn random_symmetric(rng: &mut ChaCha8Rng) -> Matrix6<f64> {
    let s = Vector6::from_fn(|_, _| log_uniform(rng, 1e-2, 1e2));
    let x = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0));
    let a = (x + x.transpose()) * 0.5;
    Matrix6::from_diagonal(&s) * a * Matrix6::from_diagonal(&s)
}

fn sorted_nalgebra(a: &Matrix6<f64>) -> Vector6<f64> {
    let mut v: Vec<f64> = SymmetricEigen::new(*a)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    v.sort_by(|x, y| x.partial_cmp(y).unwrap());
    Vector6::from_column_slice(&v)
}

/// Independent reduction with nalgebra: `L⁻¹ K L⁻ᵀ` via triangular solves.
fn reference_generalized(m: &Matrix6<f64>, k: &Matrix6<f64>) -> Vector6<f64> {
    let l = m.cholesky().expect("SPD").l();
    let x = l.solve_lower_triangular(k).unwrap(); // L⁻¹ K
    let a = l.solve_lower_triangular(&x.transpose()).unwrap(); // L⁻¹ (L⁻¹ K)ᵀ
    sorted_nalgebra(&((a + a.transpose()) * 0.5))
}

fn max_abs(v: &Vector6<f64>) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn assert_ascending(v: &Vector6<f64>) {
    for i in 1..6 {
        assert!(v[i - 1] <= v[i], "not ascending: {v}");
    }
}

/// All accuracy requirements for a symmetric decomposition of `a`.
fn check_sym(a: &Matrix6<f64>, e: &SymEigen6) {
    assert_ascending(&e.values);
    let reference = sorted_nalgebra(a);
    let scale = max_abs(&reference).max(f64::MIN_POSITIVE);
    for i in 0..6 {
        let err = (e.values[i] - reference[i]).abs() / scale;
        assert!(err <= 1e-12, "eigenvalue {i}: rel err {err:e}");
    }
    let v = &e.vectors;
    let orth = (v.transpose() * v - Matrix6::identity()).abs().max();
    assert!(orth <= 1e-12, "VᵀV − I = {orth:e}");
    let recomposed = v * Matrix6::from_diagonal(&e.values) * v.transpose();
    let rec = (recomposed - a).norm() / a.norm().max(f64::MIN_POSITIVE);
    assert!(rec <= 1e-12, "‖V Λ Vᵀ − A‖/‖A‖ = {rec:e}");
}

/// All accuracy requirements for a generalized solution.
fn check_gen(m: &Matrix6<f64>, k: &Matrix6<f64>, g: &GenEigen6) {
    assert_ascending(&g.eigenvalues);
    let reference = reference_generalized(m, k);
    let scale = max_abs(&reference);
    for i in 0..6 {
        let err = (g.eigenvalues[i] - reference[i]).abs() / scale;
        assert!(err <= 1e-12, "λ_{i}: rel err {err:e}");
    }
    let phi = &g.modes;
    let orth = (phi.transpose() * m * phi - Matrix6::identity())
        .abs()
        .max();
    assert!(orth <= 1e-12, "ΦᵀMΦ − I = {orth:e}");
    let kn = k.norm();
    for j in 0..6 {
        let p = phi.column(j);
        let res = (k * p - m * p * g.eigenvalues[j]).norm();
        assert!(
            res <= 1e-10 * kn * p.norm(),
            "mode {j}: residual {res:e} vs ‖K‖‖φ‖ = {:e}",
            kn * p.norm()
        );
    }
}

fn backends() -> Vec<Backend> {
    [Backend::Portable, Backend::Avx2]
        .into_iter()
        .filter(|b| b.is_available())
        .collect()
}

/// Compare a batched lane with the scalar solution. Eigenvalues: to 1e-12 of the
/// largest. Modes (defined up to sign, so aligned first): the two paths round
/// differently (fused or not, sweeps until all lanes converged), and a perturbation
/// `δ` of `A` turns an eigenvector by up to `δ/gap` (Davis–Kahan), so the bound is
/// 1e-12 relative plus `1e-14 · max|λ| / gap_j`: exactly 1e-12-level for modes with a
/// relative gap ≥ 1 %, gap-scaled (as any two correct solvers must be) below that.
fn assert_lane_equals_scalar(b: &GenEigen6, s: &GenEigen6) {
    let scale = max_abs(&s.eigenvalues);
    for j in 0..6 {
        let err = (b.eigenvalues[j] - s.eigenvalues[j]).abs() / scale;
        assert!(err <= 1e-12, "λ_{j}: batched vs scalar {err:e}");
        let gap = (0..6)
            .filter(|&i| i != j)
            .map(|i| (s.eigenvalues[i] - s.eigenvalues[j]).abs())
            .fold(f64::INFINITY, f64::min);
        let (pb, ps) = (b.modes.column(j), s.modes.column(j));
        let sign = if pb.dot(&ps) < 0.0 { -1.0 } else { 1.0 };
        let d = (pb * sign - ps).norm() / ps.norm();
        let tol = 1e-12 + 1e-14 * scale / gap;
        assert!(
            d <= tol,
            "mode {j}: batched vs scalar {d:e} > {tol:e} (gap/max {:e})",
            gap / scale
        );
    }
}

// ---------------------------------------------------------------- structure

#[test]
fn rounds_cover_every_plane_once_with_disjoint_pairs() {
    let mut seen = [[0u32; 6]; 6];
    for round in &ROUNDS {
        let mut used = [false; 6];
        for &(p, q) in round {
            assert!(p < q);
            assert!(!used[p] && !used[q], "round {round:?} not disjoint");
            used[p] = true;
            used[q] = true;
            seen[p][q] += 1;
        }
    }
    for p in 0..6 {
        for q in (p + 1)..6 {
            assert_eq!(seen[p][q], 1, "plane ({p},{q})");
        }
    }
}

#[test]
fn sorting_network_sorts_all_binary_inputs() {
    // 0-1 principle: a comparator network sorts everything iff it sorts all 2^6 0-1 inputs.
    for bits in 0u32..64 {
        let mut v: [u32; 6] = std::array::from_fn(|i| (bits >> i) & 1);
        for &(i, j) in &SORT6 {
            if v[j] < v[i] {
                v.swap(i, j);
            }
        }
        assert!(v.windows(2).all(|w| w[0] <= w[1]), "{bits:06b} -> {v:?}");
    }
}

#[test]
fn packed_index_is_a_symmetric_bijection() {
    let mut hit = [0u32; 21];
    for i in 0..6 {
        for j in i..6 {
            assert_eq!(packed_index(i, j), packed_index(j, i));
            hit[packed_index(i, j)] += 1;
        }
    }
    assert!(hit.iter().all(|&h| h == 1));
    assert_eq!(packed_index(0, 5), 5);
    assert_eq!(packed_index(1, 1), 6);
    assert_eq!(packed_index(5, 5), 20);
}

#[test]
fn jacobi_angle_annihilates_the_off_diagonal() {
    let cases = [
        (1.0, 3.0, 0.7),
        (3.0, 1.0, -0.7),
        (2.0, 2.0, 1e-3), // equal diagonal: 45°
        (2.0, 2.0, 0.0),  // already diagonal, equal: identity
        (1.0, 5.0, 0.0),
        (1e4, 1e4 + 1e-9, 1e3),
        (-5.0, 7.0, 1e-20),
    ];
    for (app, aqq, apq) in cases {
        let mut rots = vec![jacobi_angle((), app, aqq, apq)];
        if is_small_angle((), app, aqq, apq) {
            rots.push(jacobi_angle_series((), app, aqq, apq));
        }
        for (c, s, t) in rots {
            assert!((c * c + s * s - 1.0).abs() < 1e-15);
            assert!((s - t * c).abs() < 1e-15);
            // New off-diagonal (Jᵀ A J)_pq = (c² − s²) a_pq + c s (a_pp − a_qq).
            let new_pq = (c * c - s * s) * apq + c * s * (app - aqq);
            let scale = app.abs().max(aqq.abs()).max(apq.abs());
            assert!(
                new_pq.abs() <= 4e-16 * scale,
                "{app} {aqq} {apq}: {new_pq:e}"
            );
            // Diagonal update used by the kernel equals the exact similarity transform.
            let new_pp = c * c * app - 2.0 * c * s * apq + s * s * aqq;
            assert!((new_pp - (app - t * apq)).abs() <= 1e-14 * scale);
        }
    }
}

#[test]
fn series_rotation_equals_exact_rotation_below_threshold() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut worst: f64 = 0.0;
    for _ in 0..100_000 {
        let app = rng.random_range(-1e4..1e4);
        let d = rng.random_range(-1e4..1e4);
        let x = SMALL_ANGLE * rng.random_range(-1.0..1.0);
        let (aqq, apq) = (app + d, x * d);
        if !is_small_angle((), app, aqq, apq) {
            continue;
        }
        let (c0, s0, t0) = jacobi_angle((), app, aqq, apq);
        let (c1, s1, t1) = jacobi_angle_series((), app, aqq, apq);
        worst = worst
            .max((c0 - c1).abs())
            .max((s0 - s1).abs() / s0.abs().max(f64::MIN_POSITIVE))
            .max((t0 - t1).abs() / t0.abs().max(f64::MIN_POSITIVE));
        assert!((c1 * c1 + s1 * s1 - 1.0).abs() <= 3e-16);
    }
    assert!(worst <= 1e-15, "worst relative difference {worst:e}");
    assert!(
        !is_small_angle((), 1.0, 1.0, 0.0),
        "d = 0 must take the exact formula"
    );
}

// ---------------------------------------------------------------- symmetric kernel

#[test]
fn diagonal_with_duplicates_is_returned_sorted_and_exact() {
    let d = Vector6::new(3.0, 1.0, 3.0, 2.0, 1.0, 3.0);
    let a = Matrix6::from_diagonal(&d);
    let e = sym_eigen6(&a);
    assert_eq!(e.values, Vector6::new(1.0, 1.0, 2.0, 3.0, 3.0, 3.0));
    // Vectors are a permutation of the unit vectors.
    assert_eq!(
        (e.vectors.abs().transpose() * e.vectors.abs()),
        Matrix6::identity()
    );
    check_sym(&a, &e);
    assert_eq!(jacobi_sweeps(&a), 0);
}

#[test]
fn rotated_multiple_eigenvalues() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for spectrum in [
        [2.0, 2.0, 2.0, 2.0, 2.0, 2.0],
        [2.0, 2.0, 2.0, 5.0, 5.0, 7.0],
        [0.0, 0.0, 1.0, 1.0, 1.0, 1e3],
        [-1.0, -1.0, 0.0, 0.0, 4.0, 4.0],
    ] {
        let q = random_orthogonal6(&mut rng);
        let a = q * Matrix6::from_diagonal(&Vector6::from(spectrum)) * q.transpose();
        let a = (a + a.transpose()) * 0.5;
        let e = sym_eigen6(&a);
        check_sym(&a, &e);
        let scale = max_abs(&Vector6::from(spectrum));
        for i in 0..6 {
            assert!((e.values[i] - spectrum[i]).abs() <= 1e-13 * scale);
        }
    }
}

#[test]
fn zero_and_identity_matrices() {
    let z = sym_eigen6(&Matrix6::zeros());
    assert_eq!(z.values, Vector6::zeros());
    assert_eq!(z.vectors, Matrix6::identity());
    let i = sym_eigen6(&Matrix6::identity());
    assert_eq!(i.values, Vector6::repeat(1.0));
}

#[test]
fn values_only_equals_full_solve_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..50 {
        let a = random_symmetric(&mut rng);
        assert_eq!(sym_eigenvalues6(&a), sym_eigen6(&a).values);
        let m = random_mass(&mut rng, false);
        let k = random_mount_k(&mut rng, 4);
        let f = MassFactor6::new(&m).unwrap();
        assert_eq!(f.solve_values(&k), f.solve(&k).eigenvalues);
    }
}

#[test]
fn only_the_lower_triangle_is_read() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let a = random_symmetric(&mut rng);
    let mut garbage = a;
    for i in 0..6 {
        for j in (i + 1)..6 {
            garbage[(i, j)] = 1e9;
        }
    }
    assert_eq!(sym_eigen6(&a), sym_eigen6(&garbage));
}

// ---------------------------------------------------------------- mass factor

#[test]
fn mass_factor_reproduces_m_and_its_inverse() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for offset in [false, true] {
        let m = random_mass(&mut rng, offset);
        let f = MassFactor6::new(&m).unwrap();
        let l = f.l();
        assert!((l * l.transpose() - m).norm() <= 1e-13 * m.norm());
        assert!((f.l_inv() * l - Matrix6::identity()).norm() <= 1e-13);
        for i in 0..6 {
            for j in (i + 1)..6 {
                assert_eq!(l[(i, j)], 0.0);
                assert_eq!(f.l_inv()[(i, j)], 0.0);
            }
        }
    }
}

#[test]
fn mass_factor_rejects_non_spd() {
    let mut m = block_mass(150.0, &Matrix3::identity());
    assert!(MassFactor6::new(&m).is_some());
    m[(4, 4)] = 0.0;
    assert!(MassFactor6::new(&m).is_none());
    m[(4, 4)] = -2.0;
    assert!(MassFactor6::new(&m).is_none());
    m[(4, 4)] = f64::NAN;
    assert!(MassFactor6::new(&m).is_none());
    // Indefinite although every diagonal entry is positive.
    let mut m = Matrix6::identity();
    m[(3, 4)] = 2.0;
    m[(4, 3)] = 2.0;
    assert!(MassFactor6::new(&m).is_none());
}

// ---------------------------------------------------------------- generalized

#[test]
fn thesis_frequencies() {
    let (m, k) = thesis();
    let f = MassFactor6::new(&m).unwrap();
    let g = f.solve(&k);
    check_gen(&m, &k, &g);
    let hz: Vec<f64> = g.frequencies_hz().iter().copied().collect();
    for (h, l) in hz.iter().zip(g.eigenvalues.iter()) {
        assert!(((h * std::f64::consts::TAU).powi(2) / l - 1.0).abs() < 1e-14);
    }
    let expected = [3.41, 5.90, 8.31, 9.90, 12.69, 15.83];
    for (h, e) in hz.iter().zip(expected) {
        assert!((h - e).abs() < 0.005, "{hz:?}");
    }
    // Batched path on the same problem, every backend.
    let ml = MassLanes::splat(&f);
    let mut kl: KLanes = [[0.0; LANES]; 21];
    for lane in 0..LANES {
        pack_lane(&k, lane, &mut kl);
    }
    for b in backends() {
        let mut out = GenEigenLanes::default();
        solve_lanes_with(b, &ml, &kl, &mut out);
        for lane in 0..LANES {
            assert_lane_equals_scalar(&out.lane(lane), &g);
        }
    }
}

#[test]
fn symmetric_layout_gives_exact_triple_translation() {
    // Four identical isotropic mounts on the corners of a tetrahedron about the CG:
    // Σ r = 0, hence Σ [r]× = 0, so the translations decouple from the rotations with
    // λ = 4k/m, three times.
    let (kr, mass, a, h, b) = (2.0e5, 150.0, 0.3, 0.2, 0.4);
    let mut k = Matrix6::zeros();
    for (sx, sy, sz) in [
        (1.0, 1.0, 1.0),
        (-1.0, -1.0, 1.0),
        (1.0, -1.0, -1.0),
        (-1.0, 1.0, -1.0),
    ] {
        let r = Vector3::new(sx * a, sy * h, sz * b);
        k += mount_stiffness(&r, &Vector3::repeat(kr), &Matrix3::identity());
    }
    let m = block_mass(
        mass,
        &Matrix3::from_diagonal(&Vector3::new(10.0, 12.0, 8.0)),
    );
    let g = MassFactor6::new(&m).unwrap().solve(&k);
    check_gen(&m, &k, &g);
    let lt = 4.0 * kr / mass;
    let hits = g
        .eigenvalues
        .iter()
        .filter(|&&l| (l - lt).abs() <= 1e-12 * lt)
        .count();
    assert_eq!(hits, 3, "{}", g.eigenvalues);
}

#[test]
fn rank_deficient_k_has_zero_eigenvalues() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for rank in [0usize, 1, 3, 5] {
        let m = random_mass(&mut rng, true);
        let k = random_scaled_gram(&mut rng, rank);
        let g = MassFactor6::new(&m).unwrap().solve(&k);
        if rank > 0 {
            check_gen(&m, &k, &g);
        }
        let scale = max_abs(&g.eigenvalues).max(1.0);
        for j in 0..(6 - rank) {
            assert!(g.eigenvalues[j].abs() <= 1e-12 * scale, "{}", g.eigenvalues);
        }
        for j in (6 - rank)..6 {
            assert!(g.eigenvalues[j] > 1e-9 * scale, "{}", g.eigenvalues);
        }
        let orth = (g.modes.transpose() * m * g.modes - Matrix6::identity())
            .abs()
            .max();
        assert!(orth <= 1e-12);
    }
}

#[test]
fn batched_remainder_and_per_sample_mass() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let n = 2 * LANES + 5;
    let ms: Vec<Matrix6<f64>> = (0..n).map(|i| random_mass(&mut rng, i % 2 == 0)).collect();
    let fs: Vec<MassFactor6> = ms.iter().map(|m| MassFactor6::new(m).unwrap()).collect();
    let ks: Vec<Matrix6<f64>> = (0..n).map(|_| random_mount_k(&mut rng, 4)).collect();
    let zero = GenEigen6 {
        eigenvalues: Vector6::zeros(),
        modes: Matrix6::zeros(),
    };

    let mut shared = vec![zero; n];
    solve_many(&fs[0], &ks, &mut shared);
    let mut values = vec![Vector6::zeros(); n];
    solve_many_values(&fs[0], &ks, &mut values);
    let mut per = vec![zero; n];
    solve_many_per_sample(&fs, &ks, &mut per);
    for i in 0..n {
        let s0 = fs[0].solve(&ks[i]);
        check_gen(&ms[0], &ks[i], &shared[i]);
        assert_lane_equals_scalar(&shared[i], &s0);
        let scale = max_abs(&s0.eigenvalues);
        assert!((values[i] - s0.eigenvalues).abs().max() <= 1e-12 * scale);
        check_gen(&ms[i], &ks[i], &per[i]);
        assert_lane_equals_scalar(&per[i], &fs[i].solve(&ks[i]));
    }
    // Empty input is fine.
    solve_many(&fs[0], &[], &mut []);
}

#[test]
fn plain_and_fused_scalar_builds_agree() {
    // The scalar entry points run the FMA build on this CPU if it has FMA; the plain
    // build (portable batches, CPUs without FMA) must meet the same requirements.
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for _ in 0..200 {
        let m = random_mass(&mut rng, true);
        let k = random_mount_k(&mut rng, 4);
        let f = MassFactor6::new(&m).unwrap();
        let kk = pack_lower(&k);
        let (w, phi) = kernel::gen_on::<f64, true>(f.linv_rows(), &kk);
        let plain = GenEigen6 {
            eigenvalues: Vector6::from_column_slice(&w),
            modes: Matrix6::from_data(nalgebra::ArrayStorage(phi)),
        };
        check_gen(&m, &k, &plain);
        assert_lane_equals_scalar(&plain, &f.solve(&k));
        let a = random_symmetric(&mut rng);
        let (w, v) = kernel::sym_on::<f64, true>(&pack_lower(&a));
        let e = SymEigen6 {
            values: Vector6::from_column_slice(&w),
            vectors: Matrix6::from_data(nalgebra::ArrayStorage(v)),
        };
        check_sym(&a, &e);
    }
}

#[test]
fn non_finite_input_gives_nan_without_hanging() {
    let mut k = thesis().1;
    k[(2, 1)] = f64::NAN;
    let f = MassFactor6::new(&thesis().0).unwrap();
    let g = f.solve(&k);
    assert!(g.eigenvalues.iter().any(|x| x.is_nan()));
}

// ---------------------------------------------------------------- properties

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn prop_sym_matches_nalgebra(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a = random_symmetric(&mut rng);
        check_sym(&a, &sym_eigen6(&a));
    }

    #[test]
    fn prop_generalized_mount_k(seed in any::<u64>(), n in 3usize..7, offset in any::<bool>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = random_mass(&mut rng, offset);
        let k = random_mount_k(&mut rng, n);
        check_gen(&m, &k, &MassFactor6::new(&m).unwrap().solve(&k));
    }

    #[test]
    fn prop_generalized_scaled_gram(seed in any::<u64>(), rank in 1usize..=6) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = random_mass(&mut rng, false);
        let k = random_scaled_gram(&mut rng, rank);
        let g = MassFactor6::new(&m).unwrap().solve(&k);
        check_gen(&m, &k, &g);
    }

    #[test]
    fn prop_batched_equals_scalar(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut ml = MassLanes::splat(&MassFactor6::identity());
        let mut kl: KLanes = [[0.0; LANES]; 21];
        let mut scalar = Vec::with_capacity(LANES);
        let (mut ms, mut ks) = (Vec::new(), Vec::new());
        for lane in 0..LANES {
            let m = random_mass(&mut rng, lane % 3 == 0);
            let k = if lane % 2 == 0 {
                random_mount_k(&mut rng, 4)
            } else {
                random_scaled_gram(&mut rng, 6)
            };
            let f = MassFactor6::new(&m).unwrap();
            ml.set_lane(lane, &f);
            pack_lane(&k, lane, &mut kl);
            scalar.push(f.solve(&k));
            ms.push(m);
            ks.push(k);
        }
        for b in backends() {
            let mut out = GenEigenLanes::default();
            solve_lanes_with(b, &ml, &kl, &mut out);
            let mut vals = [[0.0; LANES]; 6];
            solve_lanes_values_with(b, &ml, &kl, &mut vals);
            prop_assert_eq!(vals, out.eigenvalues);
            for (lane, s) in scalar.iter().enumerate() {
                check_gen(&ms[lane], &ks[lane], &out.lane(lane));
                assert_lane_equals_scalar(&out.lane(lane), s);
            }
        }
    }
}
