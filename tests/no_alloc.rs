//! The evaluation hot paths allocate nothing, checked with a counting global allocator
//! around repeated evaluations: one design (assemble K, modal solve, KED), a block of a
//! tolerance sweep (also with load cases), one layout on the reduced full-vehicle model, the
//! load cases' Newton solve, the forced-response sweep over speed and orders, and one
//! frequency of the full-vehicle forced response.

use mountopt::analysis::evaluate;
use mountopt::modal::ModalSolver;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    // Count only on the thread under test (the harness's own threads allocate freely), and
    // per thread: tests run in parallel, and another test's deliberate probe allocation
    // must not land in this one's count.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.with(|n| n.set(n.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread. Also checks that the counter sees a
/// deliberate allocation, so a zero means something.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    let after = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    let probe = std::hint::black_box(vec![1u8; 16]);
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.with(Cell::get) - after, 1, "counter blind");
    drop(probe);
    after - before
}

fn load(name: &str) -> mountopt::problem::LoadedProblem {
    mountopt::problem::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(name),
    )
    .unwrap()
}

#[test]
fn evaluate_does_not_allocate() {
    let p = load("thesis.toml");
    let solver = ModalSolver::new(&p.mass_matrix()).unwrap();
    let cg = p.powertrain.cg;
    let mut layout = p.layout.clone();
    let mut acc = 0.0;
    let n = allocations(|| {
        for i in 0..100 {
            layout.mounts[0].rate.set_static_rate(0, 1.5e5 + i as f64);
            let (modal, ked) = evaluate(&solver, &layout, &cg);
            acc += modal.frequencies_hz[0] + ked[(0, 0)];
        }
    });
    assert!(acc.is_finite());
    assert_eq!(n, 0, "the hot path allocated {n} times");
}

/// The search's evaluation with `modal_rates = "at_mode"` on `problems/dynamic-mounts.toml`
/// (hydraulic, fractional, a rod): the Rayleigh fast path and the general iteration.
#[test]
fn at_mode_modes_do_not_allocate() {
    use mountopt::model::ModalRates;
    let p = load("dynamic-mounts.toml");
    let solver = ModalSolver::new(&p.mass_matrix()).unwrap();
    let cg = p.powertrain.cg;
    let mut layout = p.layout.clone();
    let mut acc = 0.0;
    let n = allocations(|| {
        for i in 0..50 {
            layout.mounts[1]
                .rate
                .set_static_rate(2, 3.0e5 + 1e3 * i as f64);
            let d = mountopt::modal_rates::solve_modes(&solver, &layout, &cg, ModalRates::AtMode)
                .unwrap();
            acc += d.modal.frequencies_hz[0] + d.iterations[0] as f64;
        }
    });
    assert!(acc.is_finite());
    assert_eq!(n, 0, "at_mode allocated {n} times");
}

/// Allocations of sampling and evaluating `blocks` blocks of the sweep of the shipped
/// example `file`, and with `scalar` also the scalar path on each block's first sample;
/// asserts every output finite and returns the row width with the count.
fn sweep_allocations(file: &str, blocks: u64, scalar: bool) -> (usize, usize) {
    use mountopt::tolerance::sweep::{ToleranceSweep, BLOCK};
    let sw = ToleranceSweep::new(&load(file)).unwrap();
    let spec = sw.spec(64, 1, mountopt::robust::Method::MonteCarlo);
    let sampler = mountopt::robust::Sampler::new(&spec.sampling).unwrap();
    let dim = sampler.dimension();
    let width = sw.outputs().len();
    let (mut scratch, mut state) = (sampler.scratch(), sw.state());
    let mut values = vec![0.0; dim * BLOCK];
    let mut out = vec![f64::NAN; width * BLOCK];
    let n = allocations(|| {
        for b in 0..blocks {
            for i in 0..BLOCK {
                let k = b * BLOCK as u64 + i as u64;
                sampler.sample(k, &mut scratch, &mut values[i * dim..(i + 1) * dim]);
            }
            sw.evaluate_block(&mut state, &values, &mut out, BLOCK);
            if scalar {
                sw.evaluate(&mut state, &values[..dim], &mut out[..width]);
            }
        }
    });
    assert!(out.iter().all(|x| x.is_finite()));
    (width, n)
}

#[test]
fn tolerance_sweep_block_does_not_allocate() {
    let (_, n) = sweep_allocations("thesis-robust.toml", 8, false);
    assert_eq!(n, 0, "sampling + evaluate_block allocated {n} times");
}

/// The sweep with load cases (every case's Newton solve per sample, on the per-lane mass
/// path: `problems/load-cases-robust.toml` varies mass and CG) and its scalar path.
#[test]
fn tolerance_sweep_with_load_cases_does_not_allocate() {
    let (width, n) = sweep_allocations("load-cases-robust.toml", 4, true);
    assert!(width > 29, "no load-case outputs: {width}");
    assert_eq!(n, 0, "the sweep with load cases allocated {n} times");
}

/// `powertrain_modes_with` in a workspace allocates nothing, and gives what the
/// convenience form (own workspace per call) gives.
#[test]
fn reduced_vehicle_evaluation_does_not_allocate() {
    use mountopt::vehicle::cb::ReducedVehicle;
    let p = load("vehicle.toml");
    let red = ReducedVehicle::new(&p, p.vehicle.as_ref().expect("[vehicle]")).unwrap();
    let mut ws = red.workspace();
    let mut layout = p.layout.clone();
    let reference = red.powertrain_modes(&layout);
    let mut first = [0.0; 6];
    let mut acc = 0.0;
    let n = allocations(|| {
        first = red.powertrain_modes_with(&layout, &mut ws);
        for i in 0..50 {
            layout.mounts[0].rate.scale_axis(0, 1.0 + 1e-3 * i as f64);
            acc += red.powertrain_modes_with(&layout, &mut ws)[0];
        }
    });
    assert!(acc.is_finite());
    assert_eq!(first, reference);
    assert_eq!(n, 0, "powertrain_modes_with allocated {n} times");
}

/// The stage solver's sparse `L D Lᵀ` solve and the loss-factor sweep (faer's LU per
/// frequency, in the sweep's workspace) allocate nothing after setup.
#[test]
fn sparse_solve_and_coupled_sweep_do_not_allocate() {
    use mountopt::problem::raw_vehicle::FrameVariant;
    use mountopt::vehicle::coupled::{assemble_stage, solve_stage_below, stage1_shapes};
    use mountopt::vehicle::sparse_ldlt::{Ldl, Pattern};
    use mountopt::vehicle::transmissibility::HarmonicModel;
    let p = load("vehicle.toml");
    let v = p.vehicle.clone().expect("[vehicle]");
    let sys = assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap();
    let pattern = Pattern::new(&sys.k, &sys.m);
    let mut op = Ldl::factor(&pattern, &sys.k, None).unwrap();
    let mut x: Vec<f64> = (0..sys.k.nrows()).map(|i| (i as f64).sin()).collect();
    let s1 = stage1_shapes(&p, &v).unwrap();
    let r = solve_stage_below(sys, &s1, v.modal_limit_hz()).unwrap();
    let t = &v.transmissibility;
    let force = t.force(r.system.k.nrows(), &p.powertrain.cg);
    let h = HarmonicModel::new(&r.system, &r.modes, &force, 500.0, 0.05, 0.1).unwrap();
    let freqs: Vec<f64> = (0..50).map(|i| 1.0 + 2.0 * i as f64).collect();
    let mut ws = h.workspace();
    let nm = h.n_mounts;
    let (mut ratio, mut fo) = (vec![0.0; nm * 50], vec![0.0; nm * 50]);
    let n = allocations(|| {
        for _ in 0..5 {
            op.solve_in_place(&pattern, &mut x);
        }
        h.evaluate_into(&freqs, &mut ws, &mut ratio, &mut fo);
    });
    assert!(x.iter().chain(&ratio).all(|v| v.is_finite()));
    let sweep = h.sweep(&freqs);
    for (i, _) in freqs.iter().enumerate() {
        for m in 0..nm {
            assert_eq!(
                ratio[i * nm + m],
                sweep.ratio[m][i],
                "same as the allocating form"
            );
        }
    }
    assert_eq!(n, 0, "sparse solves + coupled sweep allocated {n} times");
}

/// The load cases' Newton solve (`load_solve::equilibrium`) of every case of
/// `problems/load-cases.toml` (snubbers, a table) allocates nothing.
#[test]
fn load_case_equilibrium_does_not_allocate() {
    use mountopt::load_solve::equilibrium;
    let p = load("load-cases.toml");
    let cases = p.load_cases.as_ref().expect("load cases");
    let cg = p.powertrain.cg;
    let start = nalgebra::Vector6::zeros();
    let mut acc = 0.0;
    let n = allocations(|| {
        for c in &cases.cases {
            let e = equilibrium(&p.layout, &cases.mounts, &cg, &c.load, &start, &c.name)
                .expect("equilibrium");
            acc += e.q[1];
        }
    });
    assert!(acc.is_finite());
    assert_eq!(n, 0, "the load-case solve allocated {n} times");
}

#[test]
fn forced_response_sweep_does_not_allocate() {
    use mountopt::response::sweep::{sweep_into, ResponseSweep};
    use mountopt::response::HarmonicSolver;
    // The shipped i3 example: fractional, hydraulic and hysteretic laws; a firing table
    // and the crank train; and the same with modal damping.
    let p = load("i3-transverse.toml");
    let mut e = p.excitation.clone().expect("[excitation]");
    for zeta in [0.0, 0.05] {
        e.damping_ratio = zeta;
        let solver = HarmonicSolver::new(&p.layout, &p.powertrain, zeta).expect("prepared");
        let mut buf = solver.point();
        let mut out = ResponseSweep::new(&e, solver.mount_count());
        let n = allocations(|| {
            sweep_into(&solver, &e, &mut buf, &mut out).expect("regular");
        });
        assert!(out.points[10].mounts[0].force_peak_n > 0.0);
        assert_eq!(
            n, 0,
            "the forced-response sweep allocated {n} times (zeta {zeta})"
        );
    }
}

/// The full-vehicle forced response (`vehicle::forced`) per frequency, with fractional
/// mount laws (so `K*(f) − K(0)` is non-zero) and a response point, allocates nothing
/// after setup, and gives what the allocating form gives.
#[test]
fn vehicle_forced_response_does_not_allocate() {
    use mountopt::mount_rate::{AxisRate, RateModel};
    use mountopt::response::Phasor6;
    use mountopt::vehicle::forced::VehicleForced;
    use mountopt::vehicle::spec::ResponsePoint;
    use nalgebra::{Complex, Vector3};
    let mut p = load("vehicle.toml");
    for m in &mut p.problem.layout.mounts {
        let k = m.rate.static_rates();
        m.rate =
            RateModel::from_laws([0, 1, 2].map(|a| AxisRate::fractional(k[a], 0.2 * k[a], 0.25)));
    }
    let mut v = p.vehicle.clone().expect("[vehicle]");
    v.response_points.push(ResponsePoint {
        name: "seat".into(),
        node: "R_z-2.00".into(),
        offset: Vector3::new(0.0, 0.05, 0.0),
    });
    let forced = VehicleForced::new(&p, &v).unwrap();
    let (mut ws, mut out) = (forced.workspace(), forced.output());
    let load = Phasor6::from_fn(|i, _| Complex::new(10.0 + i as f64, -(i as f64)));
    let mut acc = 0.0;
    let n = allocations(|| {
        for i in 0..50 {
            let f = 1.0 + 2.0 * i as f64;
            forced.solve_into(f, &load, &mut ws, &mut out).unwrap();
            acc += out.points[0][1].norm() + out.force_on_frame[0][1].norm();
        }
    });
    assert!(acc.is_finite() && acc > 0.0);
    assert_eq!(
        out,
        forced.solve(99.0, &load).unwrap(),
        "same as the allocating form"
    );
    assert_eq!(n, 0, "VehicleForced::solve_into allocated {n} times");
}
