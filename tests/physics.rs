//! Physics checks of the 6-DOF core against closed forms, invariances and an independent
//! (non-symmetric) eigensolver.
#![allow(clippy::needless_range_loop)] // 6-DOF index loops read like the equations

use approx::assert_relative_eq;
use mountopt::geometry::EulerSequence;
use mountopt::modal::{ModalResult, ModalSolver};
use mountopt::model::{Mount, MountLayout, OrientationSource, Powertrain};
use mountopt::mount_rate::RateModel;
use mountopt::problem::{self, Format};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::path::{Path, PathBuf};

fn thesis_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis.toml")
}

fn mount(name: &str, p: Vector3<f64>, k: [f64; 3], axes: Matrix3<f64>) -> Mount {
    Mount {
        name: name.into(),
        position: p,
        rate: RateModel::constant(Vector3::from(k)),
        axes,
        orientation_source: OrientationSource::Axes,
        body_point: None,
        note: None,
        part: None,
        rate_tolerance: None,
    }
}

fn modes(pt: &Powertrain, layout: &MountLayout) -> ModalResult {
    ModalSolver::new(&pt.mass_matrix())
        .unwrap()
        .solve(&layout.stiffness_matrix(&pt.cg))
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

#[test]
fn thesis_matches_pms_model_and_table_6() {
    let p = problem::load(&thesis_path()).unwrap();
    let r = modes(&p.powertrain, &p.layout);
    // pms-model.md gives these to two decimals: agree to half the last digit.
    let pms = [3.41, 5.90, 8.31, 9.90, 12.69, 15.83];
    // Thesis Table 6, analytical column: within 2 %.
    let table6 = [3.4, 5.9, 8.2, 10.0, 12.7, 15.8];
    for j in 0..6 {
        let f = r.frequencies_hz[j];
        assert!(
            (f - pms[j]).abs() <= 0.005 + 1e-12,
            "mode {j}: {f} vs {}",
            pms[j]
        );
        assert!((f - table6[j]).abs() / table6[j] < 0.02, "mode {j}: {f}");
    }
}

#[test]
fn thesis_agrees_with_an_independent_nonsymmetric_solver() {
    let p = problem::load(&thesis_path()).unwrap();
    let m = p.mass_matrix();
    let k = p.stiffness_matrix();
    let r = modes(&p.powertrain, &p.layout);
    // Eigenvalues of M⁻¹K by the general (Schur) solver: no Cholesky, no symmetric QL.
    let a = m.try_inverse().unwrap() * k;
    let ev = a.complex_eigenvalues();
    let mut lam: Vec<f64> = ev.iter().map(|c| c.re).collect();
    assert!(ev.iter().all(|c| c.im.abs() < 1e-6 * c.re.abs()));
    lam = sorted(lam);
    for j in 0..6 {
        assert_relative_eq!(r.eigenvalues[j], lam[j], max_relative = 1e-9);
    }
    // And each (λ, φ) satisfies K φ = λ M φ.
    for j in 0..6 {
        let phi = r.modes.column(j);
        let res = k * phi - m * phi * r.eigenvalues[j];
        assert!(res.norm() < 1e-9 * (k * phi).norm());
    }
}

#[test]
fn thesis_ked_shows_x_yaw_coupling() {
    let p = problem::load(&thesis_path()).unwrap();
    let a = mountopt::analysis::analyze(&p).unwrap();
    let m1 = &a.modes[0].ked_percent;
    let m4 = &a.modes[3].ked_percent;
    assert!(
        (m1[0] - 32.0).abs() < 1.0 && (m1[5] - 63.0).abs() < 1.0,
        "{m1:?}"
    );
    assert!(
        (m4[0] - 66.0).abs() < 1.0 && (m4[5] - 31.0).abs() < 1.0,
        "{m4:?}"
    );
    for m in &a.modes {
        assert_relative_eq!(m.ked_percent.iter().sum::<f64>(), 100.0, epsilon = 1e-9);
    }
    assert_relative_eq!(a.firing_frequency_hz, 100.0 / 3.0, epsilon = 1e-12);
    assert_relative_eq!(a.upper_limit_hz, 0.707 * 100.0 / 3.0, epsilon = 1e-12);
    assert!(a.verdicts.all_below_upper_limit);
    assert!(a.warnings.iter().any(|w| w.contains("triangle inequality")));
}

/// Four identical, axis-aligned mounts at (±a, 0, ±b) from the CG, diagonal inertia:
/// K_tr = 0 and K_rr = 4·diag(ky b², kx b² + kz a², ky a²), so six pure modes with
/// ω² = 4kx/m, 4ky/m, 4kz/m, 4ky b²/Jxx, 4(kx b² + kz a²)/Jyy, 4ky a²/Jzz.
#[test]
fn symmetric_layout_gives_six_pure_modes_in_closed_form() {
    let (m, jx, jy, jz) = (120.0, 9.0, 14.0, 6.5);
    let (kx, ky, kz) = (1.3e5, 6.1e5, 2.2e5);
    let (a, b) = (0.31, 0.47);
    let cg = Vector3::new(0.2, 0.5, -1.1);
    let pt = Powertrain {
        mass: m,
        cg,
        inertia: Matrix3::from_diagonal(&Vector3::new(jx, jy, jz)),
    };
    let mounts = [(a, b), (a, -b), (-a, b), (-a, -b)]
        .iter()
        .enumerate()
        .map(|(i, &(x, z))| {
            mount(
                &format!("m{i}"),
                cg + Vector3::new(x, 0.0, z),
                [kx, ky, kz],
                Matrix3::identity(),
            )
        })
        .collect();
    let layout = MountLayout { mounts };
    let r = modes(&pt, &layout);
    let expected = sorted(vec![
        4.0 * kx / m,
        4.0 * ky / m,
        4.0 * kz / m,
        4.0 * ky * b * b / jx,
        4.0 * (kx * b * b + kz * a * a) / jy,
        4.0 * ky * a * a / jz,
    ]);
    for j in 0..6 {
        assert_relative_eq!(r.eigenvalues[j], expected[j], max_relative = 1e-12);
    }
    // Each mode is pure: one coordinate carries 100 % of the kinetic energy.
    let ked = mountopt::ked::ked_percent(&pt.mass_matrix(), &r.modes);
    for j in 0..6 {
        let max = ked.column(j).max();
        assert_relative_eq!(max, 100.0, epsilon = 1e-9);
    }
}

/// Vertical +z, x longitudinal: four mounts at (±d, ±c, −h), i.e. below the CG. Fore–aft
/// x couples with pitch ry through the lever h; the x–ry block is the 2×2 problem
/// det([[4kx − λm, −4kx h], [−4kx h, 4kx h² + 4kz d² − λJyy]]) = 0.
#[test]
fn mounts_below_cg_couple_x_with_pitch_as_2x2_closed_form() {
    let (m, jx, jy, jz) = (150.0, 7.0, 12.0, 10.0);
    let (kx, ky, kz) = (2.0e5, 1.5e5, 7.0e5);
    let (c, d, h) = (0.35, 0.4, 0.12);
    let pt = Powertrain {
        mass: m,
        cg: Vector3::zeros(),
        inertia: Matrix3::from_diagonal(&Vector3::new(jx, jy, jz)),
    };
    let mut mounts = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            mounts.push(mount(
                "m",
                Vector3::new(sx * d, sy * c, -h),
                [kx, ky, kz],
                Matrix3::identity(),
            ));
        }
    }
    let layout = MountLayout { mounts };
    let r = modes(&pt, &layout);
    // Roots of (4kx − λm)(4kx h² + 4kz d² − λJ) − 16 kx² h² = 0.
    let (k11, k12, k22) = (4.0 * kx, -4.0 * kx * h, 4.0 * kx * h * h + 4.0 * kz * d * d);
    let qa = m * jy;
    let qb = -(k11 * jy + k22 * m);
    let qc = k11 * k22 - k12 * k12;
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let roots = [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)];
    for root in roots {
        let hit = r
            .eigenvalues
            .iter()
            .any(|l| ((l - root) / root).abs() < 1e-10);
        assert!(hit, "2x2 root {root} not among {:?}", r.eigenvalues);
    }
    // Those two modes carry only x and ry, in the ratio of the 2×2 eigenvector:
    // x/θy = −k12/(k11 − λm), so the x share is m x² / (m x² + Jyy θy²).
    let ked = mountopt::ked::ked_percent(&pt.mass_matrix(), &r.modes);
    for root in roots {
        let j = (0..6)
            .find(|&j| ((r.eigenvalues[j] - root) / root).abs() < 1e-10)
            .unwrap();
        let ratio = -k12 / (k11 - root * m);
        let x_share = 100.0 * m * ratio * ratio / (m * ratio * ratio + jy);
        assert_relative_eq!(ked[(0, j)], x_share, epsilon = 1e-8);
        assert_relative_eq!(ked[(0, j)] + ked[(4, j)], 100.0, epsilon = 1e-8);
    }
    // Vertical bounce stays pure: ω² = 4kz/m.
    assert!(r
        .eigenvalues
        .iter()
        .any(|l| ((l - 4.0 * kz / m) / l).abs() < 1e-12));
}

fn random_rotation(seed: f64) -> Matrix3<f64> {
    EulerSequence::EulerZyx.matrix([1.1 * seed, -0.7 + 0.3 * seed, 2.3 - seed])
}

#[test]
fn rigid_rotation_and_translation_leave_frequencies_unchanged() {
    let p = problem::load(&thesis_path()).unwrap();
    let base = modes(&p.powertrain, &p.layout);
    for (i, t) in [
        Vector3::new(0.3, -2.0, 5.0),
        Vector3::new(-10.0, 0.1, 0.7),
        Vector3::zeros(),
    ]
    .iter()
    .enumerate()
    {
        let q = random_rotation(i as f64 + 0.37);
        let pt = Powertrain {
            mass: p.powertrain.mass,
            cg: q * p.powertrain.cg + t,
            inertia: q * p.powertrain.inertia * q.transpose(),
        };
        let layout = MountLayout {
            mounts: p
                .layout
                .mounts
                .iter()
                .map(|m| Mount {
                    position: q * m.position + t,
                    axes: q * m.axes,
                    ..m.clone()
                })
                .collect(),
        };
        let r = modes(&pt, &layout);
        for j in 0..6 {
            assert_relative_eq!(
                r.frequencies_hz[j],
                base.frequencies_hz[j],
                max_relative = 1e-9
            );
        }
    }
}

#[test]
fn mount_order_does_not_matter() {
    let p = problem::load(&thesis_path()).unwrap();
    let base = modes(&p.powertrain, &p.layout);
    let mut ms = p.layout.mounts.clone();
    for perm in [[3, 1, 0, 2], [2, 3, 1, 0], [1, 0, 3, 2]] {
        ms = perm.iter().map(|&i| ms[i].clone()).collect();
        let r = modes(&p.powertrain, &MountLayout { mounts: ms.clone() });
        for j in 0..6 {
            assert_relative_eq!(
                r.frequencies_hz[j],
                base.frequencies_hz[j],
                max_relative = 1e-12
            );
        }
    }
}

fn thesis_text() -> String {
    std::fs::read_to_string(thesis_path()).unwrap()
}

fn frequencies_of(text: &str) -> [f64; 6] {
    let p = problem::from_str(text, Format::Toml, Path::new("inline.toml")).unwrap();
    modes(&p.powertrain, &p.layout).frequencies_hz.into()
}

#[test]
fn same_problem_in_metres_and_si_units() {
    let mm = frequencies_of(&thesis_text());
    let si = r#"
name = "thesis-si"
[units]
length = "m"
mass = "kg"
stiffness = "N/m"
inertia = "kg*m^2"
angle = "rad"
[axes]
vertical = "+y"
crank = "+x"
[powertrain]
mass = 150
cg = [-0.045, 0.450, -1.650]
inertia = { xx = 40.0, yy = 13.0, zz = 8.0, xy = 0.15, xz = 0.7, yz = 0.45 }
products_of_inertia = "integral"
[engine]
cylinders = 4
strokes = 4
idle_rpm = 1000
[[mount]]
name = "front"
position = [-0.050, 0.275, -1.420]
stiffness = [150e3, 700e3, 150e3]
orientation = { euler_zxz = [0, -0.3490658503988659, 0] }
[[mount]]
name = "mid"
position = [-0.040, 0.275, -1.750]
stiffness = [160e3, 710e3, 160e3]
[[mount]]
name = "left_rear"
position = [0.155, 0.450, -2.000]
stiffness = [50e3, 300e3, 50e3]
orientation = { euler_zxz = [0, 1.3089969389957472, 0] }
[[mount]]
name = "right_rear"
position = [-0.155, 0.450, -2.000]
stiffness = [50e3, 300e3, 50e3]
orientation = { euler_zxz = [0, 1.3089969389957472, 0] }
"#;
    let m = frequencies_of(si);
    for j in 0..6 {
        assert_relative_eq!(m[j], mm[j], max_relative = 1e-12);
    }
}

#[test]
fn products_of_inertia_convention_switch() {
    let base = frequencies_of(&thesis_text());
    let tensor = thesis_text()
        .replace(
            "xy = 1.5e5, xz = 7.0e5, yz = 4.5e5",
            "xy = -1.5e5, xz = -7.0e5, yz = -4.5e5",
        )
        .replace(
            "products_of_inertia = \"integral\"",
            "products_of_inertia = \"tensor\"",
        );
    assert_ne!(tensor, thesis_text());
    let t = frequencies_of(&tensor);
    for j in 0..6 {
        assert_relative_eq!(t[j], base[j], max_relative = 1e-14);
    }
    // Reading the same numbers in the other convention flips the products and must
    // change the answer (so the switch is really applied).
    let wrong = thesis_text().replace(
        "products_of_inertia = \"integral\"",
        "products_of_inertia = \"tensor\"",
    );
    let w = frequencies_of(&wrong);
    assert!((0..6).any(|j| (w[j] - base[j]).abs() > 1e-4));
}

#[test]
fn orientation_forms_agree() {
    // The front mount's Z-X-Z (0, −20, 0) as explicit axes and as Tait–Bryan Z-Y-X.
    let base = frequencies_of(&thesis_text());
    let r = EulerSequence::EulerZxz.matrix([0.0, (-20f64).to_radians(), 0.0]);
    let (u, v) = (r.column(0), r.column(1));
    let axes = thesis_text().replace(
        "orientation = { euler_zxz = [0, -20, 0] }",
        &format!(
            "orientation = {{ u = [{:.17}, {:.17}, {:.17}], v = [{:.17}, {:.17}, {:.17}] }}",
            u[0], u[1], u[2], v[0], v[1], v[2]
        ),
    );
    let zyx = thesis_text().replace(
        "orientation = { euler_zxz = [0, -20, 0] }",
        "orientation = { euler_zyx = [0, 0, -20] }",
    );
    for text in [axes, zyx] {
        let f = frequencies_of(&text);
        for j in 0..6 {
            assert_relative_eq!(f[j], base[j], max_relative = 1e-12);
        }
    }
}

#[test]
fn statics_balance_the_applied_load() {
    let text = thesis_text().replace(
        "idle_rpm = 1000",
        "idle_rpm = 1000\nmax_torque = 180\ngear_ratio = 3.5",
    );
    let p = problem::from_str(&text, Format::Toml, Path::new("t.toml")).unwrap();
    let a = mountopt::analysis::analyze(&p).unwrap();
    let cg = p.powertrain.cg;
    let cases = [Some(&a.statics.gravity), a.statics.torque_reaction.as_ref()];
    for case in cases.into_iter().flatten() {
        let mut force = Vector3::from(*<&[f64; 3]>::try_from(&case.applied[..3]).unwrap());
        let mut moment = Vector3::new(case.applied[3], case.applied[4], case.applied[5]);
        for (ms, m) in case.mounts.iter().zip(&p.layout.mounts) {
            let f = Vector3::from(ms.reaction_n);
            force += f;
            moment += (m.position - cg).cross(&f);
            // Local components are the global ones in the mount's axes.
            assert_relative_eq!(
                m.axes * Vector3::from(ms.reaction_local_n),
                f,
                epsilon = 1e-9
            );
        }
        assert!(force.norm() < 1e-8, "{}: {force}", case.load);
        assert!(moment.norm() < 1e-8, "{}: {moment}", case.load);
    }
    let tr = a.statics.torque_reaction.as_ref().unwrap();
    assert_relative_eq!(tr.applied[3], 180.0 * 3.5, epsilon = 1e-12);
    // Gravity: the vertical reactions carry the weight.
    let w: f64 = a
        .statics
        .gravity
        .mounts
        .iter()
        .map(|m| m.reaction_n[1])
        .sum();
    assert_relative_eq!(w, 150.0 * 9.80665, max_relative = 1e-12);
}

#[test]
fn elastic_centre_exists_for_a_focalised_layout() {
    // Symmetric layout of identical isotropic mounts about a point e: K_tr(e) = 0.
    let e = Vector3::new(0.05, -0.1, 0.02);
    let pt = Powertrain {
        mass: 100.0,
        cg: Vector3::zeros(),
        inertia: Matrix3::identity() * 5.0,
    };
    let mounts = [
        Vector3::new(0.3, 0.0, 0.2),
        Vector3::new(-0.3, 0.0, 0.2),
        Vector3::new(0.3, 0.0, -0.2),
        Vector3::new(-0.3, 0.0, -0.2),
    ]
    .iter()
    .map(|d| mount("m", e + d, [1e5, 3e5, 2e5], Matrix3::identity()))
    .collect();
    let layout = MountLayout { mounts };
    let k = layout.stiffness_matrix(&pt.cg);
    let c = mountopt::elastic::elastic_centre(&k, &pt.cg).unwrap();
    assert!(c.exists, "residual {}", c.residual);
    assert_relative_eq!(Vector3::from(c.position_m), e, epsilon = 1e-12);
    // The thesis layout has none.
    let p = problem::load(&thesis_path()).unwrap();
    let c = mountopt::elastic::elastic_centre(&p.stiffness_matrix(), &p.powertrain.cg).unwrap();
    assert!(!c.exists);
}

#[test]
fn mirrored_layout_decouples_lateral_from_vertical_plane() {
    // Mirror symmetry about the plane x = x_cg (x lateral): modes split into the symmetric
    // set {y, z, rx} and the antisymmetric set {x, ry, rz}; no mode mixes the two.
    let p = problem::load(&thesis_path()).unwrap();
    let cg = p.powertrain.cg;
    let mirror = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
    let mut mounts = Vec::new();
    for m in p.layout.mounts.iter().take(3) {
        mounts.push(m.clone());
        let mut q = m.clone();
        q.position = cg + mirror * (m.position - cg);
        // Mirrored axes (improper), then flip u to keep a proper rotation; the spring
        // set is unchanged by the sign of an axis.
        let mut axes = mirror * m.axes;
        let u = -axes.column(0).into_owned();
        axes.set_column(0, &u);
        q.axes = axes;
        mounts.push(q);
    }
    let pt = Powertrain {
        inertia: Matrix3::from_diagonal(&Vector3::new(40.0, 13.0, 8.0)),
        ..p.powertrain.clone()
    };
    let r = modes(&pt, &MountLayout { mounts });
    let ked = mountopt::ked::ked_percent(&pt.mass_matrix(), &r.modes);
    for j in 0..6 {
        let sym = ked[(1, j)] + ked[(2, j)] + ked[(3, j)];
        let anti = ked[(0, j)] + ked[(4, j)] + ked[(5, j)];
        assert!(sym.min(anti) < 1e-9, "mode {j} mixes: {sym} / {anti}");
    }
}

#[test]
fn principal_frame_ked_of_pure_inertia_axes() {
    // With isotropic mounts symmetric about the CG, K is diagonal in any frame; in a
    // rotated powertrain the principal-axes KED finds pure rotations.
    let q = random_rotation(0.8);
    let jd = Matrix3::from_diagonal(&Vector3::new(9.0, 14.0, 6.0));
    let pt = Powertrain {
        mass: 100.0,
        cg: Vector3::zeros(),
        inertia: q * jd * q.transpose(),
    };
    // Mounts along the principal axes, rates isotropic: K_rr ∝ identity-like per axis.
    let mut mounts = Vec::new();
    for a in 0..3 {
        for s in [-1.0, 1.0] {
            let d = q.column(a) * (0.3 * s);
            mounts.push(mount("m", d, [2e5, 2e5, 2e5], Matrix3::identity()));
        }
    }
    let layout = MountLayout { mounts };
    let r = modes(&pt, &layout);
    let (frame, _) = mountopt::frames::Frame::principal(&pt.inertia);
    let ke = mountopt::ked::KineticEnergy::new(&pt.mass_matrix(), &r.modes, frame);
    let m: Matrix6<f64> = ke.percent;
    // Translational modes are a triple eigenvalue (any basis); the three rotational ones
    // are pure rotations about the principal axes.
    let mut rotational = 0;
    for j in 0..6 {
        let rot_share: f64 = (3..6).map(|k| m[(k, j)]).sum();
        if rot_share > 50.0 {
            rotational += 1;
            let best = (3..6).map(|k| m[(k, j)]).fold(f64::MIN, f64::max);
            assert!(best > 99.999, "mode {j}: {}", m.column(j).transpose());
        }
    }
    assert_eq!(rotational, 3);
}
