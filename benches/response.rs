//! The forced-response sweep of issue 13: 1000 engine speeds × 3 orders, each a complex
//! 6×6 solve plus every mount's force on the body and deflection, into the sweep's
//! amplitudes (`mountopt::response::sweep::sweep_into`, the prepared `HarmonicSolver`).
//! On the thesis layout with fractional rubber (orders 1, 2, 4 of a constant load), on
//! `problems/dynamic-mounts.toml` (hydraulic, fractional, a rod; same loads) and on the
//! shipped `problems/i3-transverse.toml` with its own excitation (orders 1, 1.5, 2) at 1000
//! speeds. Beside them, `reference_*`: the same thesis sweep through the one-frequency
//! reference functions (`response::solve`, `mount_response`: assembly of K′ and K″ apart,
//! a pivoted LU, the mount's K* read again). Target of issue 13: ≤ 1 ms per sweep.
//!
//! The same sweep on the complete vehicle (`vehicle::forced`, stage 4 of
//! `problems/vehicle.toml`: 3000 frequencies up to 400 Hz, modes kept to 5 × 400 Hz,
//! 5 % modal damping, the mounts' static rates and, second, fractional laws on them;
//! every mount's engine- and frame-side acceleration and force on the frame and a seat
//! rail's acceleration). Target of issue 13: ≤ 50 ms.
//! Run: `cargo bench --bench response`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mountopt::excitation::{Component, Excitation, Frequency, SpeedLaw, Term};
use mountopt::model::Problem;
use mountopt::mount_rate::{AxisRate, RateModel};
use mountopt::response::sweep::{sweep_into, ResponseSweep};
use mountopt::response::{mount_response, solve, HarmonicSolver, Phasor6};
use mountopt::vehicle::forced::{ForcedOptions, VehicleForced};
use mountopt::vehicle::spec::ResponsePoint;
use nalgebra::Complex;
use nalgebra::Vector3;
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> mountopt::problem::LoadedProblem {
    mountopt::problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(name))
        .expect("shipped problem")
}

fn constant_load() -> Phasor6 {
    let c = |x: f64| Complex::new(x, 0.0);
    Phasor6::new(c(0.0), c(0.0), c(100.0), c(10.0), c(0.0), c(0.0))
}

/// 1000 speeds from 800 to 6000 rpm, orders 1, 2 and 4 of [`constant_load`].
fn three_orders() -> Excitation {
    Excitation {
        rpm: (0..1000)
            .map(|i| 800.0 + 5200.0 * i as f64 / 999.0)
            .collect(),
        idle_rpm: 800.0,
        damping_ratio: 0.0,
        components: [1.0, 2.0, 4.0]
            .map(|q| Component {
                frequency: Frequency::Order(q),
                terms: vec![Term {
                    source: "bench".into(),
                    load: constant_load(),
                    law: SpeedLaw::Constant,
                }],
            })
            .to_vec(),
    }
}

/// The reference path: Σ over speeds and orders of the mounts' vertical force.
fn reference_sweep(p: &Problem) -> f64 {
    let m = p.mass_matrix();
    let cg = p.powertrain.cg;
    let load = constant_load();
    let mut acc = 0.0;
    for i in 0..1000 {
        let rpm = 800.0 + 5200.0 * i as f64 / 999.0;
        for order in [1.0, 2.0, 4.0] {
            let f = order * rpm / 60.0;
            let x = solve(&p.layout, &m, &cg, f, &load).expect("damped: regular");
            for k in 0..p.layout.mounts.len() {
                acc += mount_response(&p.layout, &cg, f, k, &x).force_on_body[2].norm();
            }
        }
    }
    acc
}

/// Σ over speeds and orders of the seat rail's vertical acceleration and the mounts'
/// vertical forces on the frame (keeps the work live), allocation-free per frequency.
fn vehicle_sweep(forced: &VehicleForced) -> f64 {
    let c = |x: f64| Complex::new(x, 0.0);
    let load = Phasor6::new(c(0.0), c(0.0), c(100.0), c(10.0), c(0.0), c(0.0));
    let (mut ws, mut out) = (forced.workspace(), forced.output());
    let mut acc = 0.0;
    for i in 0..1000 {
        let rpm = 800.0 + 5200.0 * i as f64 / 999.0;
        for order in [1.0, 2.0, 4.0] {
            let f = order * rpm / 60.0;
            forced
                .solve_into(f, &load, &mut ws, &mut out)
                .expect("damped: regular");
            acc += out.points[0][1].norm();
            acc += out.force_on_frame.iter().map(|f| f[1].norm()).sum::<f64>();
        }
    }
    acc
}

/// `problems/vehicle.toml` with a seat rail, prepared for 400 Hz (5 × 400 Hz of modes);
/// `fractional`: fractional laws on the mounts' static rates.
fn vehicle(fractional: bool) -> VehicleForced {
    let lp = mountopt::problem::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml"),
    )
    .expect("shipped problem");
    let mut p = lp.problem.clone();
    if fractional {
        for m in &mut p.layout.mounts {
            let k = m.rate.static_rates();
            m.rate = RateModel::from_laws(
                [0, 1, 2].map(|a| AxisRate::fractional(k[a], 0.127 * k[a], 0.2)),
            );
        }
    }
    let mut v = lp.vehicle.clone().expect("[vehicle]");
    v.response_points.push(ResponsePoint {
        name: "seat_rail".into(),
        node: "R_z-2.00".into(),
        offset: Vector3::new(0.0, 0.05, 0.0),
    });
    let options = ForcedOptions {
        cutoff_hz: 5.0 * 400.0,
        modal_damping: 0.05,
    };
    VehicleForced::with_options(&p, &v, &options).expect("stage 4")
}

fn bench(c: &mut Criterion) {
    let mut thesis = load("problems/thesis.toml").problem;
    for m in &mut thesis.layout.mounts {
        let k = m.rate.static_rates();
        m.rate =
            RateModel::from_laws([0, 1, 2].map(|a| AxisRate::fractional(k[a], 0.127 * k[a], 0.2)));
    }
    let dynamic = load("problems/dynamic-mounts.toml").problem;
    let i3 = load("problems/i3-transverse.toml");
    let mut i3_excitation = i3.excitation.clone().expect("[excitation]");
    let (lo, hi) = (i3_excitation.rpm[0], *i3_excitation.rpm.last().unwrap());
    i3_excitation.rpm = (0..1000)
        .map(|i| lo + (hi - lo) * i as f64 / 999.0)
        .collect();
    let mut g = c.benchmark_group("response");
    g.throughput(Throughput::Elements(3000));
    for (name, p, e) in [
        (
            "sweep_1000_speeds_3_orders_thesis_fractional",
            &thesis,
            three_orders(),
        ),
        (
            "sweep_1000_speeds_3_orders_dynamic_mounts",
            &dynamic,
            three_orders(),
        ),
        (
            "sweep_1000_speeds_i3_transverse_own_excitation",
            &i3.problem,
            i3_excitation,
        ),
    ] {
        let solver =
            HarmonicSolver::new(&p.layout, &p.powertrain, e.damping_ratio).expect("prepared");
        let mut buf = solver.point();
        let mut out = ResponseSweep::new(&e, solver.mount_count());
        g.bench_function(name, |b| {
            b.iter(|| {
                sweep_into(&solver, black_box(&e), &mut buf, &mut out).expect("damped: regular");
                out.points[0].mounts[0].force_peak_n
            })
        });
    }
    g.bench_function("reference_1000_speeds_3_orders_thesis_fractional", |b| {
        b.iter(|| reference_sweep(black_box(&thesis)))
    });
    g.finish();
    let (plain, fractional) = (vehicle(false), vehicle(true));
    let mut g = c.benchmark_group("vehicle_response");
    g.throughput(Throughput::Elements(3000));
    g.bench_function("sweep_1000_speeds_3_orders_vehicle_static_rates", |b| {
        b.iter(|| vehicle_sweep(black_box(&plain)))
    });
    g.bench_function("sweep_1000_speeds_3_orders_vehicle_fractional", |b| {
        b.iter(|| vehicle_sweep(black_box(&fractional)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
