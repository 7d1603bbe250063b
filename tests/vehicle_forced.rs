//! The full-vehicle forced response (`vehicle::forced`, issue 13 item 3) on
//! `problems/vehicle.toml` (coarser 0.4 m mesh: debug builds, 2 CI cores) with dynamic
//! mount laws, a body mass and a response point: against a direct dense complex solve
//! of the full stage-4 system, the stiffly grounded frame against the 6-DOF
//! `response::solve`, input power against the power the mounts dissipate, and ω → 0
//! against the static solve.

use mountopt::model::Problem;
use mountopt::mount_rate::{AxisRate, RateModel};
use mountopt::response::{self, Phasor6};
use mountopt::vehicle::forced::{direct_response, ForcedOptions, ForcedPoint, VehicleForced};
use mountopt::vehicle::spec::{ResponsePoint, VehicleError, VehicleModel};
use nalgebra::{Complex, DMatrix, DVector, Vector3};
use std::f64::consts::PI;
use std::path::Path;

const EXTRA: &str = r#"
[[vehicle.mass]]
name = "body"
node = "L_z-1.20"
mass = 250
inertia = { xx = 3.0e7, yy = 5.0e7, zz = 2.5e7, xy = 1.0e6 }
offset = [-400, 300, -300]
"#;

/// The example (which has a seat rail on R_z-2.00, 50 mm up) with a body, 0.4 m elements, and each mount's law
/// `law(k)` on its three static rates.
fn load(law: impl Fn(f64) -> AxisRate) -> (Problem, VehicleModel) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/vehicle.toml"
    ))
    .unwrap()
    .replace("max_element_length = 100 ", "max_element_length = 400 ");
    let lp = mountopt::problem::from_str(
        &(text + EXTRA),
        mountopt::problem::Format::Toml,
        Path::new("v.toml"),
    )
    .unwrap();
    let (mut p, v) = (lp.problem, lp.vehicle.unwrap());
    assert!(v.frame.max_element_length > 0.39, "the coarse mesh");
    for m in &mut p.layout.mounts {
        let k = [0, 1, 2].map(|a| m.rate.static_rate(a));
        m.rate = RateModel::from_laws(k.map(&law));
    }
    (p, v)
}

fn c(x: f64) -> Complex<f64> {
    Complex::new(x, 0.0)
}

/// A general complex load: forces and moments with phases.
fn load_vector() -> Phasor6 {
    Phasor6::new(
        Complex::new(40.0, -15.0),
        c(-120.0),
        Complex::new(25.0, 60.0),
        c(18.0),
        Complex::new(-4.0, 9.0),
        Complex::new(0.0, -12.0),
    )
}

fn norm3(v: &[Complex<f64>; 3]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// Largest relative difference of `a` against `b` over every reported vector (each
/// against the largest of its kind, so that a near-zero component does not dominate).
fn difference(a: &ForcedPoint, b: &ForcedPoint) -> f64 {
    let kinds = [
        (&a.engine_side, &b.engine_side),
        (&a.frame_side, &b.frame_side),
        (&a.force_on_frame, &b.force_on_frame),
        (&a.deflection, &b.deflection),
        (&a.points, &b.points),
    ];
    let mut worst: f64 = 0.0;
    for (x, y) in kinds {
        let scale = y.iter().map(norm3).fold(0.0, f64::max);
        for (u, v) in x.iter().zip(y.iter()) {
            let d: [Complex<f64>; 3] = std::array::from_fn(|k| u[k] - v[k]);
            worst = worst.max(norm3(&d) / scale);
        }
    }
    worst
}

fn undamped_options(v: &VehicleModel) -> ForcedOptions {
    ForcedOptions {
        modal_damping: 0.0,
        ..ForcedOptions::for_vehicle(v)
    }
}

#[test]
fn modal_response_matches_a_direct_dense_solve() {
    type Law = fn(f64) -> AxisRate;
    let laws: [(&str, Law); 2] = [
        ("hysteretic", |k| AxisRate::hysteretic(k, 1.4 * k, 0.15)),
        ("fractional", |k| AxisRate::fractional(k, 0.3 * k, 0.25)),
    ];
    let f = load_vector();
    for (name, law) in laws {
        let (p, v) = load(law);
        let forced = VehicleForced::with_options(&p, &v, &undamped_options(&v)).unwrap();
        assert_eq!(forced.point_names(), ["seat_rail"]);
        assert_eq!(forced.mount_count(), 4);
        let mut worst: f64 = 0.0;
        for f_hz in [3.0, 9.3, 21.0, 47.5, 96.0] {
            let a = forced.solve(f_hz, &f).unwrap();
            let b = direct_response(&p, &v, f_hz, &f).unwrap();
            let d = difference(&a, &b);
            eprintln!(
                "{name} {f_hz} Hz: {d:.2e} ({} kept modes)",
                forced.kept_modes()
            );
            worst = worst.max(d);
            for m in 0..4 {
                assert!(a.isolation_db(m).is_finite());
                let want = 20.0 * (norm3(&b.engine_side[m]) / norm3(&b.frame_side[m])).log10();
                assert!(
                    (a.isolation_db(m) - want).abs() < 0.05,
                    "{name} {f_hz} Hz mount {m}"
                );
            }
        }
        eprintln!("{name}: modal vs direct, largest relative difference {worst:.2e}");
        assert!(worst < 2.5e-3, "{name}: {worst:e}");
        // the difference is the truncation: four times the cutoff, far smaller at 96 Hz
        let wide = ForcedOptions {
            cutoff_hz: 4.0 * forced.cutoff_hz(),
            ..undamped_options(&v)
        };
        let wide = VehicleForced::with_options(&p, &v, &wide).unwrap();
        let (a, b) = (
            forced.solve(96.0, &f).unwrap(),
            wide.solve(96.0, &f).unwrap(),
        );
        let exact = direct_response(&p, &v, 96.0, &f).unwrap();
        let (d1, d4) = (difference(&a, &exact), difference(&b, &exact));
        eprintln!(
            "{name} 96 Hz: {d1:.2e} with {} modes, {d4:.2e} with {}",
            forced.kept_modes(),
            wide.kept_modes()
        );
        assert!(d4 < 0.25 * d1, "{d4:e} vs {d1:e}");
    }
    // a frequency beyond the kept modes is refused
    let (p, v) = load(|k| AxisRate::hysteretic(k, k, 0.1));
    let forced = VehicleForced::new(&p, &v).unwrap();
    assert!(matches!(
        forced.solve(1.01 * forced.cutoff_hz(), &f),
        Err(VehicleError::ForcedFrequency { .. })
    ));
}

#[test]
fn a_stiffly_grounded_frame_reproduces_the_six_dof_response() {
    let (p, mut v) = load(|k| AxisRate::hysteretic(k, 1.2 * k, 0.2));
    v.variant = mountopt::problem::raw_vehicle::FrameVariant::Rigid;
    v.rigid_factor = 1e6;
    for c in &mut v.corners {
        c.spring_rate = 1e12;
        c.tyre_rate = 1e12;
    }
    v.response_points.push(ResponsePoint {
        name: "cross member".into(),
        node: "L_z-1.75".into(),
        offset: Vector3::zeros(),
    });
    let forced = VehicleForced::with_options(&p, &v, &undamped_options(&v)).unwrap();
    let f = load_vector();
    let mp = p.mass_matrix();
    let cg = p.powertrain.cg;
    let mut worst: f64 = 0.0;
    for f_hz in [2.0, 7.7, 15.0, 33.3, 80.0] {
        let a = forced.solve(f_hz, &f).unwrap();
        let x = response::solve(&p.layout, &mp, &cg, f_hz, &f).unwrap();
        let scale = a.engine_side.iter().map(norm3).fold(0.0, f64::max);
        for (i, got) in a.engine_side.iter().enumerate() {
            let mr = response::mount_response(&p.layout, &cg, f_hz, i, &x);
            let d: [Complex<f64>; 3] = std::array::from_fn(|k| got[k] - mr.acceleration[k]);
            worst = worst.max(norm3(&d) / scale);
            let fd: [Complex<f64>; 3] =
                std::array::from_fn(|k| a.force_on_frame[i][k] - mr.force_on_body[k]);
            worst = worst.max(norm3(&fd) / norm3(&a.force_on_frame[i]).max(1e-300));
            // the frame side and the frame's points stand (nearly) still
            assert!(
                norm3(&a.frame_side[i]) < 1e-5 * norm3(got),
                "{f_hz} Hz mount {i}"
            );
        }
        assert!(a.points.iter().all(|pt| norm3(pt) < 1e-5 * scale));
        for k in 0..6 {
            assert!(
                (a.cg[k] - x[k]).norm() <= 1e-4 * x.norm(),
                "{f_hz} Hz dof {k}"
            );
        }
    }
    eprintln!("stiffly grounded frame vs 6-DOF: largest relative difference {worst:.2e}");
    assert!(worst < 1e-4, "{worst:e}");
}

#[test]
fn input_power_equals_the_power_the_mounts_dissipate() {
    let (p, v) = load(|k| AxisRate::fractional(k, 0.25 * k, 0.3));
    let forced = VehicleForced::with_options(&p, &v, &undamped_options(&v)).unwrap();
    let f = load_vector();
    let mut worst: f64 = 0.0;
    for f_hz in [4.0, 11.0, 26.0, 58.0] {
        let a = forced.solve(f_hz, &f).unwrap();
        let w = 2.0 * PI * f_hz;
        let pin: f64 = 0.5
            * (0..6)
                .map(|k| (f[k].conj() * Complex::new(0.0, w) * a.cg[k]).re)
                .sum::<f64>();
        let pd: f64 = (0..4)
            .map(|i| {
                let k = p.layout.mounts[i].dynamic_stiffness(f_hz);
                let d = a.deflection[i];
                let kd: [Complex<f64>; 3] =
                    std::array::from_fn(|r| (0..3).map(|s| k[(r, s)] * d[s]).sum());
                0.5 * w * (0..3).map(|r| (d[r].conj() * kd[r]).im).sum::<f64>()
            })
            .sum();
        assert!(pin > 0.0, "{f_hz} Hz: {pin}");
        worst = worst.max((pin - pd).abs() / pin);
    }
    eprintln!("input vs dissipated power: largest relative difference {worst:.2e}");
    assert!(worst < 1e-4, "{worst:e}");
}

#[test]
fn the_quasi_static_limit_is_the_static_solve() {
    // Kelvin–Voigt mounts: K*(0) is the static rate, the loss vanishes like ωc
    let (p, v) = load(|k| AxisRate::kelvin_voigt(k, 2e-3 * k));
    let forced = VehicleForced::new(&p, &v).unwrap();
    let f = load_vector();
    let a = forced.solve(0.0, &f).unwrap();
    // K u = E F on the full stage-4 system, real and imaginary parts
    let sys = mountopt::vehicle::coupled::assemble_stage(&p, &v, 4, v.variant).unwrap();
    let n = sys.k.nrows();
    let chol = sys.k.clone().cholesky().unwrap();
    let rhs = DMatrix::from_fn(n, 2, |i, j| match (i < 6, j) {
        (true, 0) => f[i].re,
        (true, _) => f[i].im,
        _ => 0.0,
    });
    let u = chol.solve(&rhs);
    let ux = DVector::from_fn(n, |i, _| Complex::new(u[(i, 0)], u[(i, 1)]));
    let scale = (0..6).map(|k| ux[k].norm()).fold(0.0, f64::max);
    for k in 0..6 {
        assert!((a.cg[k] - ux[k]).norm() < 1e-10 * scale, "dof {k}");
    }
    for (i, l) in sys.mounts.iter().enumerate() {
        let re = u.column(0).into_owned();
        let im = u.column(1).into_owned();
        let d = |v: &DVector<f64>| {
            l.engine.displacement(v.as_slice()) - l.frame.displacement(v.as_slice())
        };
        let (dr, di) = (d(&re), d(&im));
        let force = l.stiffness * dr;
        let force_i = l.stiffness * di;
        for k in 0..3 {
            let want = Complex::new(force[k], force_i[k]);
            assert!(
                (a.force_on_frame[i][k] - want).norm() < 1e-9 * force.norm().max(force_i.norm()),
                "mount {i} axis {k}"
            );
        }
        assert_eq!(a.engine_side[i], [Complex::default(); 3]);
    }
    // and continuously so as f → 0
    for f_hz in [1e-2, 1e-3] {
        let slow = forced.solve(f_hz, &f).unwrap();
        let d = (0..6)
            .map(|k| (slow.cg[k] - a.cg[k]).norm())
            .fold(0.0, f64::max);
        assert!(d < 0.1 * f_hz * scale, "{f_hz} Hz: {d:e}");
    }
}
