//! Benchmark of the load cases on nonlinear mounts (`mountopt::load_solve`): every case
//! of `problems/load-cases.toml` (the standard set with snubbers on a four-mount layout,
//! a measured table, overrides and a case of its own: 9 cases), the Newton solve of each
//! from its start ([`equilibrium`], allocation-free), as the optimizer's load-case
//! constraints would call it. Target: all cases in ≤ 20 µs.
//! Run: `cargo bench --bench load_cases`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mountopt::load_solve::equilibrium;
use nalgebra::Vector6;
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases.toml");
    let p = mountopt::problem::load(&path).expect("problems/load-cases.toml loads");
    let cases = p.load_cases.clone().expect("the example has load cases");
    let cg = p.powertrain.cg;
    let mut g = c.benchmark_group("load_cases");
    g.throughput(Throughput::Elements(cases.cases.len() as u64));
    g.bench_function("all_cases", |b| {
        b.iter(|| {
            let mut rest = Vector6::zeros();
            let mut sum = 0.0;
            // Cases starting from rest first (the curb), then the others from it.
            for from_curb in [false, true] {
                for case in cases
                    .cases
                    .iter()
                    .filter(|k| k.start_from.is_some() == from_curb)
                {
                    let start = if from_curb { rest } else { Vector6::zeros() };
                    let e = equilibrium(
                        &p.layout,
                        &cases.mounts,
                        &cg,
                        &case.load,
                        &start,
                        &case.name,
                    )
                    .expect("equilibrium");
                    if !from_curb {
                        rest = e.q;
                    }
                    sum += e.q[1];
                }
            }
            black_box(sum)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
