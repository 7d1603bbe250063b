//! The optimizer's contract at library level: the design space (mirror pairs) and the
//! objective (hand-computed terms, finiteness).
//!
//! References from outside the code under test:
//! - a reflection about the plane `n·x = d` maps a point to `x − 2(n·x − d) n` (so the
//!   midpoint lies on the plane and the chord is along `n`) and a spring set of global
//!   stiffness `G` to `S G S`, `S = I − 2 n nᵀ`; the mirrored mount's axes must be a proper
//!   rotation, `S R` with one local axis reversed (for a plane normal to x: `S R S`);
//! - symmetry: a rigid body and mount set both symmetric about a coordinate plane
//!   (normal axis `a`) have modes that are either symmetric (translations ⟂ `a`, rotation
//!   about `a`) or antisymmetric (translation along `a`, rotations about the other two
//!   axes); no mode mixes the two sets (rotations are pseudo-vectors: `θ ↦ −S θ`);
//! - the objective: decoupling `Σ_j (1 − max_k KE_kj)`, band
//!   `10 Σ_j [max(0, 5 − f_j)² + max(0, f_j − 0.707 f_idle)²]`, separation
//!   `10 Σ max(0, 1 − (f_{j+1} − f_j))²`, evaluated here from `mountopt analyze --json`;
//!   the nominal thesis design has J = 26.2015 (issue 3).

mod optimize_common;

use mountopt::geometry::EulerSequence;
use mountopt::optimize::DesignEvaluator;
use mountopt::problem::{from_str, Format};
use mountopt::search::BatchObjective;
use nalgebra::{Matrix3, Matrix6, Vector3};
use optimize_common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn evaluator(text: &str, dir: &Path) -> DesignEvaluator {
    let path = dir.join("problem.toml");
    let problem = from_str(text, Format::Toml, &path).expect("problem validates");
    DesignEvaluator::new(&problem).expect("[optimize] validates")
}

fn index(ev: &DesignEvaluator, name: &str) -> usize {
    ev.space
        .nominal
        .mounts
        .iter()
        .position(|m| m.name == name)
        .unwrap_or_else(|| panic!("no mount {name:?}"))
}

fn random_u(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random::<f64>()).collect()
}

fn reflection(n: &Vector3<f64>) -> Matrix3<f64> {
    let n = n.normalize();
    Matrix3::identity() - 2.0 * n * n.transpose()
}

/// The mirrored mount at random `u`: position reflected (midpoint on the plane, chord
/// along n), rates equal, axes `S R S` (a proper rotation), spring set `S G S`; and the
/// Euler angles reported for it (best.toml, mounts.csv) rebuild its axes.
fn check_mirror_pairs(ev: &DesignEvaluator, pairs: &[(&str, &str)], n: Vector3<f64>, d_m: f64) {
    let s = reflection(&n);
    let nn = n.normalize();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for trial in 0..200 {
        let u = random_u(&mut rng, ev.space.dim());
        let layout = ev.space.decode(&u);
        for &(right, left) in pairs {
            let (ri, li) = (index(ev, right), index(ev, left));
            let (r, l) = (&layout.mounts[ri], &layout.mounts[li]);
            // Position: midpoint on the plane, chord along n, same distance from it.
            let mid = (r.position + l.position) * 0.5;
            assert!(
                (nn.dot(&mid) - d_m).abs() < 1e-12,
                "trial {trial}: midpoint of {left}/{right} is off the plane by {} m",
                nn.dot(&mid) - d_m
            );
            let chord = r.position - l.position;
            assert!(
                chord.cross(&nn).norm() < 1e-12,
                "trial {trial}: chord {chord} not along the normal"
            );
            let expect = l.position - nn * (2.0 * (nn.dot(&l.position) - d_m));
            assert!((r.position - expect).norm() < 1e-12);
            // Rates identical (copied, not recomputed).
            assert_eq!(r.rate, l.rate, "trial {trial}: rates differ");
            // Axes: the reflected frame S R with its u axis reversed (S R F, F = diag(−1, 1, 1)),
            // which for a plane normal to x is S R S.
            let srf = s * l.axes * Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
            assert!(
                (r.axes - srf).abs().max() < 1e-14,
                "trial {trial}: axes of {right} are not S R F:\n{}\nvs\n{srf}",
                r.axes
            );
            if nn == Vector3::x() {
                assert_eq!(r.axes, s * l.axes * s, "trial {trial}: x-normal: not S R S");
            }
            assert!((r.axes.determinant() - 1.0).abs() < 1e-12);
            assert!(
                (r.axes.transpose() * r.axes - Matrix3::identity())
                    .abs()
                    .max()
                    < 1e-12
            );
            // Physical content: the mirrored spring set.
            let g = s * l.static_stiffness() * s;
            let gr = r.static_stiffness();
            assert!(
                (gr - g).abs().max() <= 1e-12 * g.abs().max(),
                "trial {trial}: spring set of {right} is not the mirror image"
            );
            // The angles written to best.toml / mounts.csv rebuild the decoded axes.
            let (seq, ang) = ev.space.angles_at(ri, &u);
            assert!(
                (seq.matrix(ang) - r.axes).abs().max() < 1e-12,
                "trial {trial}: reported angles {ang:?} do not rebuild {right}'s axes"
            );
        }
    }
}

#[test]
fn mirror_pair_decodes_to_exact_reflection_x_plane() {
    let dir = tempfile::tempdir().unwrap();
    let ev = evaluator(MIRROR, dir.path());
    // 3 + 3 rates (front, mid) + 3 rates, 3 angles, 3 positions (left_rear); none for right_rear.
    assert_eq!(ev.space.dim(), 15);
    assert!(ev.space.variables.iter().all(|v| v.mount != 3));
    check_mirror_pairs(&ev, &[("right_rear", "left_rear")], Vector3::x(), 0.0);
    // The thesis right rear is the mirror image already: the nominal layout is unchanged.
    let nominal = &ev.space.nominal.mounts[3];
    assert!((nominal.position - Vector3::new(-0.155, 0.450, -2.0)).norm() < 1e-15);
    let r = EulerSequence::EulerZxz.matrix([0.0, 75f64.to_radians(), 0.0]);
    assert!((nominal.axes - r).abs().max() < 1e-15);
}

#[test]
fn mirror_pair_decodes_to_exact_reflection_oblique_plane_with_offset() {
    let dir = tempfile::tempdir().unwrap();
    let text = replace_once(
        &replace_once(MIRROR, "normal = \"x\"", "normal = [1.0, 0.3, -0.5]"),
        "offset = 0 ",
        "offset = 25 ",
    );
    let ev = evaluator(&text, dir.path());
    check_mirror_pairs(
        &ev,
        &[("right_rear", "left_rear")],
        Vector3::new(1.0, 0.3, -0.5),
        0.025,
    );
}

/// Kinetic-energy fractions of every mode in the symmetric and the antisymmetric set.
fn set_energies(m: &Matrix6<f64>, modes: &Matrix6<f64>, axis: usize) -> Vec<(f64, f64)> {
    // Symmetric: translations other than `axis`, rotation about `axis`.
    let sym: Vec<usize> = (0..3).filter(|&i| i != axis).chain([3 + axis]).collect();
    (0..6)
        .map(|j| {
            let phi = modes.column(j);
            let mphi = m * phi;
            let total = phi.dot(&mphi);
            let s: f64 = sym.iter().map(|&k| phi[k] * mphi[k]).sum::<f64>() / total;
            (s, 1.0 - s)
        })
        .collect()
}

#[test]
fn symmetric_layouts_decouple_symmetric_from_antisymmetric_modes() {
    for (axis, offset_mm) in [(0usize, 0.0), (0, 30.0), (2, -1700.0)] {
        let dir = tempfile::tempdir().unwrap();
        let ev = evaluator(&symmetric_problem(axis, offset_mm), dir.path());
        let mut n = Vector3::zeros();
        n[axis] = 1.0;
        check_mirror_pairs(
            &ev,
            &[("right_front", "left_front"), ("right_rear", "left_rear")],
            n,
            offset_mm * 1e-3,
        );
        let m = ev.problem.mass_matrix();
        let cg = ev.problem.powertrain.cg;
        let solver = mountopt::modal::ModalSolver::new(&m).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for trial in 0..100 {
            let u = random_u(&mut rng, ev.space.dim());
            let mut layout = ev.space.decode(&u);
            let modal = solver.solve(&layout.stiffness_matrix(&cg));
            let e = set_energies(&m, &modal.modes, axis);
            let symmetric = e.iter().filter(|(s, _)| *s > 0.5).count();
            assert_eq!(symmetric, 3, "axis {axis}, trial {trial}: {e:?}");
            for (j, (s, a)) in e.iter().enumerate() {
                assert!(
                    s.min(*a) < 1e-9,
                    "axis {axis} offset {offset_mm}, trial {trial}: mode {} mixes the sets ({s}, {a})",
                    j + 1
                );
            }
            // Control: the same check does see mixing once the pair is broken (5 mm).
            let other = (axis + 1) % 3;
            let ri = index(&ev, "right_rear");
            layout.mounts[ri].position[other] += 0.005;
            let modal = solver.solve(&layout.stiffness_matrix(&cg));
            let worst = set_energies(&m, &modal.modes, axis)
                .iter()
                .map(|(s, a)| s.min(*a))
                .fold(0.0, f64::max);
            assert!(
                worst > 1e-6,
                "axis {axis}, trial {trial}: broken symmetry not detected ({worst})"
            );
        }
    }
}

#[test]
fn nominal_thesis_objective_matches_hand_computation() {
    let analysis = analyze_json(&problem_path("thesis.toml"));
    let (dec, band, sep) = hand_terms(&analysis);
    let f1 = analysis_frequencies(&analysis)[0];
    assert!((f1 - 3.41).abs() < 0.005, "f1 = {f1}");
    assert!(
        (band - 10.0 * (5.0 - f1).powi(2)).abs() < 1e-12,
        "only f1 is out of band"
    );
    assert_eq!(sep, 0.0, "the thesis modes are more than 1 Hz apart");
    let j_hand = dec + band + sep;
    assert!((j_hand - 26.2015).abs() < 1e-4, "hand J = {j_hand}");

    let dir = tempfile::tempdir().unwrap();
    for text in [STIFFNESS, LAYOUT, MIRROR] {
        let ev = evaluator(text, dir.path());
        let u0 = ev.space.nominal_coordinates();
        let a = ev.assess(&u0);
        let t = a.terms;
        assert!(rel(t.decoupling, dec) < 1e-9, "{} vs {dec}", t.decoupling);
        assert!(rel(t.band, band) < 1e-9, "{} vs {band}", t.band);
        assert_eq!(t.separation, 0.0);
        assert_eq!(t.targets + t.statics + t.ratio, 0.0);
        assert!((t.total - 26.2015).abs() < 1e-4, "J = {}", t.total);
        assert!(!a.violations.feasible, "f1 < 5 Hz is a band violation");
        assert!((a.violations.band_hz - (5.0 - f1)).abs() < 1e-9);
        // The batched path (SIMD block of 8, partial blocks, single points) agrees.
        for count in [1usize, 2, 3, 8, 11] {
            let points: Vec<f64> = (0..count).flat_map(|_| u0.iter().copied()).collect();
            let mut out = vec![f64::NAN; count];
            ev.eval_batch(&points, &mut out);
            for (i, c) in out.iter().enumerate() {
                assert!(
                    rel(*c, t.total) < 1e-9,
                    "batch {count}[{i}]: {c} vs {}",
                    t.total
                );
            }
        }
    }
}

/// All rates from 0 (linear scale) and a static limit: the zero-rate corner has K = 0
/// (all frequencies 0, the stiffness not invertible for statics).
fn zero_rate_problem() -> String {
    let mut t = STIFFNESS.replace(
        "stiffness = { factor = [0.3, 3.0] }",
        "stiffness = { min = 0, max = 1000, scale = \"linear\" }",
    );
    assert_eq!(t.matches("min = 0, max = 1000").count(), 4);
    t = replace_once(
        &t,
        "[optimize.objective]\nframe = \"vehicle\"\n",
        "[optimize.objective]\nframe = \"vehicle\"\n\n[optimize.objective.static]\nmax_deflection = 5\n",
    );
    t
}

#[test]
fn cost_is_finite_for_zero_rates_and_bad_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    let ev = evaluator(&zero_rate_problem(), dir.path());
    let n = ev.space.dim();
    assert_eq!(n, 12);
    let zero = vec![0.0; n];
    let a = ev.assess(&zero);
    assert!(a
        .layout
        .mounts
        .iter()
        .all(|m| m.rate.static_rates() == Vector3::zeros()));
    assert!(a.terms.total.is_finite(), "J = {}", a.terms.total);
    // All six frequencies are 0: band 10·6·5², separation 10·5·1².
    assert!(a.modal.frequencies_hz.iter().all(|&f| f.abs() < 1e-6));
    assert!(
        (a.terms.band - 1500.0).abs() < 1e-6,
        "band {}",
        a.terms.band
    );
    assert!((a.terms.separation - 50.0).abs() < 1e-6);
    assert!(!a.violations.feasible);
    let mut scratch = ev.space.nominal.clone();
    assert!(ev.cost_scalar(&zero, &mut scratch).is_finite());

    // Batched paths, with zero-rate, non-finite and out-of-box coordinates mixed in.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut points = Vec::new();
    for i in 0..37 {
        let mut u = random_u(&mut rng, n);
        match i % 5 {
            0 => u.iter_mut().for_each(|x| *x = 0.0),
            1 => u[i % n] = f64::NAN,
            2 => u[i % n] = f64::INFINITY,
            3 => u.iter_mut().step_by(2).for_each(|x| *x = -3.0),
            _ => {}
        }
        points.extend(u);
    }
    for count in [1usize, 2, 5, 8, 37] {
        let mut out = vec![f64::NAN; count];
        ev.eval_batch(&points[..count * n], &mut out);
        for (i, c) in out.iter().enumerate() {
            assert!(c.is_finite(), "batch {count}[{i}]: cost {c}");
            // Every term is >= 0 except decoupling, which may dip just below 0.
            assert!(*c > -0.1, "batch {count}[{i}]: cost {c}");
        }
    }
    // Only one mount left (the others at zero): a singular K, still finite.
    let mut u = vec![0.0; n];
    u[0..3].iter_mut().for_each(|x| *x = 0.7);
    assert!(ev.assess(&u).terms.total.is_finite());
}

#[test]
fn objective_terms_match_hand_computation_at_random_designs() {
    let dir = tempfile::tempdir().unwrap();
    let f_hi = 0.707 * 1000.0 / 60.0 * 4.0 * 2.0 / 4.0;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut upper_active = 0;
    let mut separation_active = 0;
    for text in [STIFFNESS, LAYOUT] {
        let ev = evaluator(text, dir.path());
        let m = ev.problem.mass_matrix();
        let n = ev.space.dim();
        let mut points: Vec<Vec<f64>> = (0..60).map(|_| random_u(&mut rng, n)).collect();
        points.push(vec![1.0; n]); // every rate at 3x: modes above f_hi
        for u in points {
            let a = ev.assess(&u);
            let f: Vec<f64> = a.modal.frequencies_hz.iter().copied().collect();
            let phi = &a.modal.modes;
            let mphi = m * phi;
            let decoupling: f64 = (0..6)
                .map(|j| {
                    let total = phi.column(j).dot(&mphi.column(j));
                    let max = (0..6)
                        .map(|k| phi[(k, j)] * mphi[(k, j)] / total)
                        .fold(f64::MIN, f64::max);
                    1.0 - max
                })
                .sum();
            let band: f64 = f
                .iter()
                .map(|&x| 10.0 * ((5.0 - x).max(0.0).powi(2) + (x - f_hi).max(0.0).powi(2)))
                .sum();
            let sep: f64 = f
                .windows(2)
                .map(|w| 10.0 * (1.0 - (w[1] - w[0])).max(0.0).powi(2))
                .sum();
            upper_active += usize::from(f[5] > f_hi);
            separation_active += usize::from(sep > 0.0);
            let t = a.terms;
            assert!(
                (t.decoupling - decoupling).abs() < 1e-10,
                "{} vs {decoupling}",
                t.decoupling
            );
            assert!(
                (t.band - band).abs() < 1e-9 * band.max(1.0),
                "{} vs {band}",
                t.band
            );
            assert!((t.separation - sep).abs() < 1e-9 * sep.max(1.0));
            assert!((t.total - (decoupling + band + sep)).abs() < 1e-9 * t.total.abs().max(1.0));
            let feasible = band == 0.0 && sep == 0.0;
            assert_eq!(a.violations.feasible, feasible);
            // The batched path gives the same cost.
            let mut out = [0.0; 1];
            ev.eval_batch(&u, &mut out);
            assert!(rel(out[0], t.total) < 1e-7, "{} vs {}", out[0], t.total);
        }
    }
    assert!(
        upper_active > 0 && separation_active > 0,
        "terms not exercised"
    );
}

/// `thesis-layout.toml` rewritten in m, N/m, kg·m², rad, its `[optimize]` bounds included.
fn layout_in_si() -> String {
    let mut v: toml::Value = toml::from_str(LAYOUT).unwrap();
    let t = v.as_table_mut().unwrap();
    let units = t["units"].as_table_mut().unwrap();
    for (k, from, to) in [
        ("length", "mm", "m"),
        ("stiffness", "N/mm", "N/m"),
        ("inertia", "kg*mm^2", "kg*m^2"),
        ("angle", "deg", "rad"),
    ] {
        assert_eq!(units[k].as_str(), Some(from), "units.{k}");
        units.insert(k.into(), toml::Value::String(to.into()));
    }
    let scale = |x: &mut toml::Value, f: f64| {
        let scale_one = |y: &mut toml::Value| {
            let n = y
                .as_float()
                .or_else(|| y.as_integer().map(|i| i as f64))
                .unwrap();
            *y = toml::Value::Float(n * f);
        };
        match x.as_array_mut() {
            Some(a) => a.iter_mut().for_each(scale_one),
            None => scale_one(x),
        }
    };
    let deg = std::f64::consts::PI / 180.0;
    let pt = t["powertrain"].as_table_mut().unwrap();
    scale(pt.get_mut("cg").unwrap(), 1e-3);
    for (_, x) in pt["inertia"].as_table_mut().unwrap().iter_mut() {
        scale(x, 1e-6);
    }
    for m in t["mount"].as_array_mut().unwrap() {
        let m = m.as_table_mut().unwrap();
        scale(m.get_mut("position").unwrap(), 1e-3);
        scale(m.get_mut("stiffness").unwrap(), 1e3);
        scale(m["orientation"].get_mut("euler_zxz").unwrap(), deg);
    }
    let opt = t["optimize"].as_table_mut().unwrap();
    for m in opt["mount"].as_array_mut().unwrap() {
        let m = m.as_table_mut().unwrap();
        scale(m["angles"].get_mut("delta").unwrap(), deg);
        scale(m["position"].get_mut("delta").unwrap(), 1e-3);
    }
    toml::to_string(&v).unwrap()
}

#[test]
fn design_space_is_unit_invariant() {
    let dir = tempfile::tempdir().unwrap();
    let si = layout_in_si();
    assert!(si.contains("\"rad\"") && si.contains("0.05"), "{si}");
    let (a, b) = (evaluator(LAYOUT, dir.path()), evaluator(&si, dir.path()));
    assert_eq!(a.space.dim(), b.space.dim());
    for (x, y) in a.space.variables.iter().zip(&b.space.variables) {
        assert_eq!(x.label, y.label);
        assert!(
            rel(x.lo, y.lo) < 1e-12 && rel(x.hi, y.hi) < 1e-12,
            "{x:?} vs {y:?}"
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut scratch = (a.space.nominal.clone(), b.space.nominal.clone());
    for _ in 0..50 {
        let u = random_u(&mut rng, a.space.dim());
        let (la, lb) = (a.space.decode(&u), b.space.decode(&u));
        for (p, q) in la.mounts.iter().zip(&lb.mounts) {
            assert!((p.position - q.position).norm() < 1e-12);
            assert!(
                (p.rate.static_rates() - q.rate.static_rates()).norm()
                    < 1e-9 * p.rate.static_rates().norm()
            );
            assert!((p.axes - q.axes).abs().max() < 1e-12);
        }
        let (ca, cb) = (
            a.cost_scalar(&u, &mut scratch.0),
            b.cost_scalar(&u, &mut scratch.1),
        );
        assert!(rel(ca, cb) < 1e-8, "{ca} vs {cb}");
    }
}

#[test]
fn axes_given_mounts_round_trip_through_best_problem_file() {
    // The front mount's Z-X-Z (0, -20, 0) written as axes u, v; its angles free (±45°)
    // in one problem, fixed in the other; the right rear given by axes and mirrored.
    let (s20, c20) = (20f64.to_radians().sin(), 20f64.to_radians().cos());
    let axes = format!(
        "orientation = {{ u = [1, 0, 0], v = [0, {c20}, {}] }}",
        -s20
    );
    let text = replace_once(LAYOUT, "orientation = { euler_zxz = [0, -20, 0] }", &axes);
    let (s75, c75) = (75f64.to_radians().sin(), 75f64.to_radians().cos());
    let rr = format!(
        "position = [-155, 450, -2000]\nstiffness = [50, 300, 50]\norientation = {{ u = [1, 0, 0], v = [0, {c75}, {s75}] }}"
    );
    let text = replace_once(
        &text,
        "position = [-155, 450, -2000]\nstiffness = [50, 300, 50]\norientation = { euler_zxz = [0, 75, 0] }",
        &rr,
    );
    let cut = text
        .find("[[optimize.mount]]\nname = \"right_rear\"")
        .unwrap();
    let mirrored = format!(
        "{}[[optimize.mirror]]\nmount = \"right_rear\"\nsource = \"left_rear\"\nnormal = \"x\"\n",
        &text[..cut]
    );
    let fixed_front = replace_once(
        &text,
        "name = \"front\"\nstiffness = { factor = [0.3, 3.0] }\nangles = { delta = 45 }",
        "name = \"front\"\nstiffness = { factor = [0.3, 3.0] }",
    );
    let dir = tempfile::tempdir().unwrap();
    for (case, t) in [
        ("free", &text),
        ("mirrored", &mirrored),
        ("fixed", &fixed_front),
    ] {
        let ev = evaluator(t, dir.path());
        // The nominal design is the thesis's.
        let a0 = ev.assess(&ev.space.nominal_coordinates());
        assert!(
            (a0.terms.total - 26.2015).abs() < 1e-4,
            "{case}: {}",
            a0.terms.total
        );
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..20 {
            let u = random_u(&mut rng, ev.space.dim());
            let a = ev.assess(&u);
            let file = mountopt::optimize::output::best_problem_file(&ev, &a, "test");
            assert!(file.optimize.is_none());
            let text = toml::to_string(&file).unwrap();
            let back = from_str(&text, Format::Toml, &dir.path().join("best.toml"))
                .unwrap_or_else(|e| panic!("{case}: best file does not load: {e}\n{text}"));
            for (p, q) in a.layout.mounts.iter().zip(&back.layout.mounts) {
                assert!(
                    (p.position - q.position).norm() < 1e-12,
                    "{case} {}",
                    p.name
                );
                assert!(
                    (p.rate.static_rates() - q.rate.static_rates()).norm()
                        < 1e-9 * p.rate.static_rates().norm()
                );
                assert!(
                    (p.axes - q.axes).abs().max() < 1e-12,
                    "{case} {}: axes\n{}\nvs\n{}",
                    p.name,
                    p.axes,
                    q.axes
                );
            }
        }
    }
}
