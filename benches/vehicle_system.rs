//! Full-vehicle benches on `problems/vehicle.toml`: the stage-4 modal solve as the CLI
//! and the optimizer run it (assembly + every mode below the 500 Hz modal limit, by
//! shift-invert Lanczos with a Sturm check), the dense solve of all 584 modes for
//! comparison, the assembly alone, one transmissibility sweep of 10,000 frequencies (modal superposition;
//! also with a mount loss factor, which couples the modes), and one Craig–Bampton
//! reduced-model evaluation of a layout (`powertrain_modes_with` in a reused workspace,
//! the optimizer's hot path, on the example's layout and cycling over 64 seeded
//! candidate layouts; and once with the allocating convenience form).
//!
//! Run: `cargo bench --bench vehicle_system`.

use criterion::{criterion_group, criterion_main, Criterion};
use mountopt::model::MountLayout;
use mountopt::problem::raw_vehicle::FrameVariant;
use mountopt::vehicle::cb::{ReducedVehicle, DEFAULT_INTERFACE_MODES};
use mountopt::vehicle::coupled::{assemble_stage, solve_stage, solve_stage_below, stage1_shapes};
use mountopt::vehicle::transmissibility::HarmonicModel;
use nalgebra::Rotation3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;

/// `count` layouts around `base` (seeded): positions ±40 mm, rates × 0.3 … 3, axes
/// turned by up to ±0.5 rad about each axis.
fn random_layouts(base: &MountLayout, count: usize, seed: u64) -> Vec<MountLayout> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let mut l = base.clone();
            for m in &mut l.mounts {
                for c in 0..3 {
                    m.position[c] += rng.random_range(-0.04..0.04);
                    m.rate.scale_axis(c, rng.random_range(0.3..3.0));
                }
                let r = Rotation3::from_euler_angles(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                );
                m.axes = r.matrix() * m.axes;
            }
            l
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let p = mountopt::problem::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/vehicle.toml"
    )))
    .unwrap();
    let v = p.vehicle.clone().expect("[vehicle]");
    let s1 = stage1_shapes(&p, &v).unwrap();
    let mut group = c.benchmark_group("vehicle_system");
    group.sample_size(20);
    group.bench_function("stage4_flexible_assemble_and_all_modes", |b| {
        b.iter(|| {
            let sys = assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap();
            black_box(solve_stage(sys, &s1).unwrap().selection.modes[0].frequency_hz)
        })
    });
    // what `mountopt vehicle` and the optimizer run: the modes up to the modal limit
    // (500 Hz here: 5 × the sweep's 100 Hz top) by shift-invert Lanczos
    let limit = v.modal_limit_hz();
    group.bench_function("stage4_flexible_assemble_and_modes_below_limit", |b| {
        b.iter(|| {
            let sys = assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap();
            black_box(solve_stage_below(sys, &s1, limit).unwrap().selection.modes[0].frequency_hz)
        })
    });
    group.bench_function("stage4_flexible_assemble_only", |b| {
        b.iter(|| black_box(assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap().k[(0, 0)]))
    });
    let r = solve_stage(
        assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap(),
        &s1,
    )
    .unwrap();
    let t = &v.transmissibility;
    let force = t.force(r.system.k.nrows(), &p.powertrain.cg);
    let freqs: Vec<f64> = (0..10_000)
        .map(|i| 1.0 + 99.0 * i as f64 / 9999.0)
        .collect();
    for (name, eta) in [
        ("sweep_10000_modal_zeta", 0.0),
        ("sweep_10000_loss_factor", 0.1),
    ] {
        let h = HarmonicModel::new(&r.system, &r.modes, &force, 500.0, 0.05, eta).unwrap();
        let nm = h.n_mounts;
        let mut ws = h.workspace();
        let mut ratio = vec![0.0; nm * freqs.len()];
        let mut fo = vec![0.0; nm * freqs.len()];
        eprintln!("{name}: {} modes kept", h.kept_modes());
        group.bench_function(name, |b| {
            b.iter(|| {
                h.evaluate_into(&freqs, &mut ws, &mut ratio, &mut fo);
                black_box(ratio[0])
            })
        });
    }
    for variant in [FrameVariant::Flexible, FrameVariant::Rigid] {
        let red = ReducedVehicle::with_options(&p, &v, variant, DEFAULT_INTERFACE_MODES).unwrap();
        eprintln!("reduced {variant:?}: {} DOF", red.size());
        let mut ws = red.workspace();
        group.bench_function(format!("reduced_powertrain_modes_{variant:?}"), |b| {
            b.iter(|| black_box(red.powertrain_modes_with(&p.layout, &mut ws)))
        });
        if variant == FrameVariant::Flexible {
            group.bench_function("reduced_powertrain_modes_allocating_Flexible", |b| {
                b.iter(|| black_box(red.powertrain_modes(&p.layout)))
            });
            // The QL's early stop depends on the layout's shares: the time per layout
            // over 64 seeded candidates such as a search visits (positions ±40 mm, rates
            // × 0.3 … 3, axes turned by up to ±0.5 rad).
            let layouts = random_layouts(&p.layout, 64, 11);
            let mut next = 0usize;
            group.bench_function("reduced_powertrain_modes_64_layouts_Flexible", |b| {
                b.iter(|| {
                    next = (next + 1) % layouts.len();
                    black_box(red.powertrain_modes_with(&layouts[next], &mut ws))
                })
            });
        }
    }
    group.bench_function("reduce_once_flexible", |b| {
        b.iter(|| {
            black_box(
                ReducedVehicle::with_options(
                    &p,
                    &v,
                    FrameVariant::Flexible,
                    DEFAULT_INTERFACE_MODES,
                )
                .unwrap()
                .size(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
