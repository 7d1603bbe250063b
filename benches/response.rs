//! The forced response at one frequency (`mountopt::response`, issue 13's building block),
//! swept as the target will be: 1000 engine speeds from idle to 6000 rpm × 3 orders
//! (1, 2, 4), each a complex 6×6 solve plus every mount's force on the body. On the thesis
//! layout with fractional rubber, and on `problems/dynamic-mounts.toml` (hydraulic,
//! fractional, a rod). Target of issue 13 for the whole sweep: ≤ 1 ms.
//!
//! The same sweep on the complete vehicle (`vehicle::forced`, stage 4 of
//! `problems/vehicle.toml`: 3000 frequencies up to 400 Hz, modes kept to 5 × 400 Hz,
//! 5 % modal damping, the mounts' static rates and, second, fractional laws on them;
//! every mount's engine- and frame-side acceleration and force on the frame and a seat
//! rail's acceleration). Target of issue 13: ≤ 50 ms.
//! Run: `cargo bench --bench response`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mountopt::model::Problem;
use mountopt::mount_rate::{AxisRate, RateModel};
use mountopt::response::{mount_response, solve, Phasor6};
use mountopt::vehicle::forced::{ForcedOptions, VehicleForced};
use mountopt::vehicle::spec::ResponsePoint;
use nalgebra::Complex;
use nalgebra::Vector3;
use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> Problem {
    mountopt::problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(name))
        .expect("shipped problem")
        .problem
}

/// Σ over speeds and orders of the largest mount force magnitude (keeps the work live).
fn sweep(p: &Problem) -> f64 {
    let m = p.mass_matrix();
    let cg = p.powertrain.cg;
    let c = |x: f64| Complex::new(x, 0.0);
    let load = Phasor6::new(c(0.0), c(0.0), c(100.0), c(10.0), c(0.0), c(0.0));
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
    acc / (2.0 * PI)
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
    let mut thesis = load("problems/thesis.toml");
    for m in &mut thesis.layout.mounts {
        let k = m.rate.static_rates();
        m.rate =
            RateModel::from_laws([0, 1, 2].map(|a| AxisRate::fractional(k[a], 0.127 * k[a], 0.2)));
    }
    let dynamic = load("problems/dynamic-mounts.toml");
    let mut g = c.benchmark_group("response");
    g.throughput(Throughput::Elements(3000));
    g.bench_function("sweep_1000_speeds_3_orders_thesis_fractional", |b| {
        b.iter(|| sweep(black_box(&thesis)))
    });
    g.bench_function("sweep_1000_speeds_3_orders_dynamic_mounts", |b| {
        b.iter(|| sweep(black_box(&dynamic)))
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
