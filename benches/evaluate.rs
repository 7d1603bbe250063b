//! One design evaluation of the 6-DOF core: assemble K (4 and 8 mounts), the modal solve,
//! the KED, and the three together. Run: `cargo bench --bench evaluate`.

use criterion::{criterion_group, criterion_main, Criterion};
use mountopt::analysis::evaluate;
use mountopt::ked::ked_percent;
use mountopt::modal::ModalSolver;
use mountopt::model::MountLayout;
use std::hint::black_box;
use std::path::Path;

fn thesis() -> mountopt::model::Problem {
    mountopt::problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis.toml"))
        .expect("thesis problem")
        .problem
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
