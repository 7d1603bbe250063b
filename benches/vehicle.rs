//! Vehicle frame benches: assembly and full modal solve of the example ladder frame on
//! its suspension (582 frame DOF + 4 unsprung DOF = 586).
//!
//! Run: `cargo bench --bench vehicle`.

use criterion::{criterion_group, criterion_main, Criterion};
use mountopt::vehicle::eigen::{EigenOptions, Formulation, GeneralizedEigen};
use mountopt::vehicle::frame::example_ladder_frame_with_suspension;
use nalgebra::DMatrix;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = example_ladder_frame_with_suspension().build().unwrap();
    let n = model.n_dofs();
    let mut group = c.benchmark_group("vehicle");
    group.sample_size(20);

    let mut k = DMatrix::zeros(n, n);
    let mut m = DMatrix::zeros(n, n);
    group.bench_function("assemble_586", |b| {
        b.iter(|| {
            k.fill(0.0);
            m.fill(0.0);
            model.assemble_into(&mut k, &mut m, 0);
            black_box(k[(0, 0)]);
        })
    });

    let mut solver = GeneralizedEigen::new(n);
    for (name, opts) in [
        (
            "assemble_and_all_modes_586_inverted_seq",
            EigenOptions::default(),
        ),
        (
            "assemble_and_all_modes_586_inverted_rayon",
            EigenOptions {
                parallel: true,
                ..Default::default()
            },
        ),
        (
            "assemble_and_modes_below_200hz_586_inverted_seq",
            EigenOptions {
                max_frequency_hz: Some(200.0),
                ..Default::default()
            },
        ),
        (
            "assemble_and_all_modes_586_mass_cholesky_seq",
            EigenOptions {
                formulation: Formulation::MassCholesky,
                ..Default::default()
            },
        ),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                k.fill(0.0);
                m.fill(0.0);
                model.assemble_into(&mut k, &mut m, 0);
                let modes = solver.solve(&k, &m, &opts).unwrap();
                black_box(modes.eigenvalues.len());
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
