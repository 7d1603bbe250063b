//! One design evaluation of the 6-DOF core: assemble K (4 and 8 mounts), the modal solve,
//! the KED, and the three together; and the modes with dynamic rates (issue 12) of the
//! thesis layout with fractional rubber in every direction, statically and at each mode's
//! own frequency, and of `problems/dynamic-mounts.toml` (hydraulic, fractional, a rod).
//! Run: `cargo bench --bench evaluate`.

use criterion::{criterion_group, criterion_main, Criterion};
use mountopt::analysis::evaluate;
use mountopt::ked::ked_percent;
use mountopt::modal::ModalSolver;
use mountopt::modal_rates;
use mountopt::model::{ModalRates, MountLayout};
use mountopt::mount_rate::{AxisRate, RateModel};
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> mountopt::model::Problem {
    mountopt::problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(name))
        .expect("shipped problem")
        .problem
}

fn thesis() -> mountopt::model::Problem {
    load("problems/thesis.toml")
}

/// The thesis layout with fractional rubber (α = 0.2, k₁ = 0.127 k₀) in every direction.
fn fractional(layout: &MountLayout) -> MountLayout {
    let mut out = layout.clone();
    for m in &mut out.mounts {
        let k = m.rate.static_rates();
        m.rate =
            RateModel::from_laws([0, 1, 2].map(|a| AxisRate::fractional(k[a], 0.127 * k[a], 0.2)));
    }
    out
}

fn eight_mounts(layout: &MountLayout) -> MountLayout {
    let mut mounts = layout.mounts.clone();
    for m in &layout.mounts {
        let mut q = m.clone();
        q.position.z -= 0.1;
        q.rate.scale(0.5);
        mounts.push(q);
    }
    MountLayout { mounts }
}

fn bench(c: &mut Criterion) {
    let p = thesis();
    let cg = p.powertrain.cg;
    let m = p.mass_matrix();
    let solver = ModalSolver::new(&m).unwrap();
    let layout8 = eight_mounts(&p.layout);
    let k = p.stiffness_matrix();
    let modal = solver.solve(&k);

    let mut g = c.benchmark_group("core");
    g.bench_function("assemble_k_4_mounts", |b| {
        b.iter(|| black_box(&p.layout).stiffness_matrix(black_box(&cg)))
    });
    g.bench_function("assemble_k_8_mounts", |b| {
        b.iter(|| black_box(&layout8).stiffness_matrix(black_box(&cg)))
    });
    g.bench_function("modal_solve", |b| b.iter(|| solver.solve(black_box(&k))));
    g.bench_function("ked", |b| {
        b.iter(|| ked_percent(black_box(&m), black_box(&modal.modes)))
    });
    g.bench_function("evaluate_4_mounts", |b| {
        b.iter(|| evaluate(&solver, black_box(&p.layout), black_box(&cg)))
    });
    g.bench_function("evaluate_8_mounts", |b| {
        b.iter(|| evaluate(&solver, black_box(&layout8), black_box(&cg)))
    });
    g.finish();

    // Dynamic rates: the full design evaluation (modes + KED) each way.
    let frac = fractional(&p.layout);
    let dynamic = load("problems/dynamic-mounts.toml");
    let mut g = c.benchmark_group("dynamic_rates");
    // What the search evaluates: the modes (no damping) and the KED.
    let run = |layout: &MountLayout, cg, rates| {
        let d = modal_rates::solve_modes(&solver, layout, cg, rates).unwrap();
        ked_percent(&m, &d.modal.modes)
    };
    g.bench_function("thesis_fractional_static", |b| {
        b.iter(|| run(black_box(&frac), black_box(&cg), ModalRates::Static))
    });
    g.bench_function("thesis_fractional_at_frequency", |b| {
        b.iter(|| {
            run(
                black_box(&frac),
                black_box(&cg),
                ModalRates::AtFrequency(20.0),
            )
        })
    });
    g.bench_function("thesis_fractional_at_mode", |b| {
        b.iter(|| run(black_box(&frac), black_box(&cg), ModalRates::AtMode))
    });
    let dcg = dynamic.powertrain.cg;
    g.bench_function("dynamic_mounts_at_mode", |b| {
        b.iter(|| {
            run(
                black_box(&dynamic.layout),
                black_box(&dcg),
                ModalRates::AtMode,
            )
        })
    });
    // What `analyze` adds: the modal damping from the loss stiffness.
    g.bench_function("thesis_fractional_at_mode_with_damping", |b| {
        b.iter(|| {
            modal_rates::solve(
                &solver,
                black_box(&frac),
                black_box(&cg),
                ModalRates::AtMode,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
