//! The full-vehicle stages on `problems/vehicle.toml` (issue 5): stage 1 against
//! `mountopt analyze`, the rigid frame's stage 2 against stage 1, kinetic-energy and mass
//! bookkeeping, the Craig–Bampton reduced model against the full model, and the modal
//! superposition of the transmissibility against a direct complex solve. (That the
//! reduced evaluation allocates nothing is checked in `tests/no_alloc.rs`.)
//! Each test computes only the stages it needs (debug builds, 2 CI cores).

use mountopt::model::Problem;
use mountopt::problem::raw_vehicle::FrameVariant;
use mountopt::vehicle::cb::{ReducedVehicle, DEFAULT_INTERFACE_MODES};
use mountopt::vehicle::coupled::{
    assemble_stage, energy_partition, mount_strain_energy_percent, powertrain_shares, run_stage,
    solve_stage, solve_stage_below, stage1_shapes,
};
use mountopt::vehicle::eigen::{lambda_to_hz, EigenError};
use mountopt::vehicle::frame::example_ladder_frame;
use mountopt::vehicle::spec::VehicleModel;
use mountopt::vehicle::transmissibility::{direct_response, HarmonicModel};
use std::path::Path;

fn load() -> (Problem, VehicleModel) {
    let p = mountopt::problem::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/vehicle.toml"
    )))
    .unwrap();
    let v = p.vehicle.clone().expect("[vehicle]");
    (p.problem, v)
}

#[test]
fn stage1_equals_analyze() {
    let (p, v) = load();
    let a = mountopt::analysis::analyze(&p).unwrap();
    let r = run_stage(&p, &v, 1, FrameVariant::Flexible).unwrap();
    assert_eq!(r.system.k.nrows(), 6);
    for (m, s) in a.modes.iter().zip(&r.selection.modes) {
        let rel = (m.frequency_hz - s.frequency_hz).abs() / m.frequency_hz;
        assert!(
            rel < 1e-9,
            "{} vs {}: {rel:e}",
            m.frequency_hz,
            s.frequency_hz
        );
        assert_eq!(m.dominant, s.dominant);
        for k in 0..6 {
            assert!((m.ked_percent[k] - s.ked_percent[k]).abs() < 1e-6);
        }
        assert!((s.powertrain_energy_percent - 100.0).abs() < 1e-9);
        assert!((s.mac - 1.0).abs() < 1e-9);
    }
}

#[test]
fn rigid_frame_stage2_equals_stage1() {
    // With E × 10⁴ the held frame still has a finite compliance: the flexible frame
    // lowers mode 6 by ~18 %, so E × 10⁴ lowers it by ~2e-5 (first order in 1/E). The
    // numerics must follow that physics: relative difference × factor constant from
    // 10⁴ to 10⁶, and below 1e-6 at E × 10⁶ (where the physical shift is ~2.5e-7).
    let (p, mut v) = load();
    let s1 = run_stage(&p, &v, 1, FrameVariant::Flexible).unwrap();
    let mut scaled = Vec::new();
    for factor in [1e4, 1e6] {
        v.rigid_factor = factor;
        let s2 = run_stage(&p, &v, 2, FrameVariant::Rigid).unwrap();
        let mut worst: f64 = 0.0;
        for (a, b) in s1.selection.modes.iter().zip(&s2.selection.modes) {
            worst = worst.max((a.frequency_hz - b.frequency_hz).abs() / a.frequency_hz);
            assert!(b.powertrain_energy_percent > 99.99);
        }
        eprintln!(
            "rigid (E x {factor:e}) stage 2 vs stage 1: largest relative difference {worst:.3e}"
        );
        scaled.push(worst * factor);
        if factor == 1e6 {
            assert!(worst < 1e-6, "{worst:e}");
        }
    }
    let ratio = scaled[1] / scaled[0];
    assert!((ratio - 1.0).abs() < 0.05, "not 1/E: {scaled:?}");
    v.rigid_factor = 1e4;
    // the flexible frame does move the modes (the comparison can fail)
    let f2 = run_stage(&p, &v, 2, FrameVariant::Flexible).unwrap();
    let d = (f2.selection.modes[5].frequency_hz - s1.selection.modes[5].frequency_hz).abs();
    assert!(d > 0.1, "{d}");
}

#[test]
fn energy_and_mass_bookkeeping() {
    let (p, v) = load();
    // frame mass = ρ A L: 2 rails × 2.8 m + 5 cross members × 0.8 m, box 100×50×4 mm
    let area = 0.100 * 0.050 - 0.092 * 0.042;
    let rho_a_l = 7850.0 * area * (2.0 * 2.8 + 5.0 * 0.8);
    let frame = v.frame.build().unwrap();
    assert!((frame.structural_mass() - rho_a_l).abs() < 1e-9 * rho_a_l);
    // the partition identities hold for any mesh: a coarser one (0.4 m) keeps debug fast
    let mut v = v;
    v.frame.max_element_length = 0.4;
    let s1 = stage1_shapes(&p, &v).unwrap();
    let r = solve_stage(
        assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap(),
        &s1,
    )
    .unwrap();
    // total mass on the diagonal's translations: powertrain + frame + unsprung
    let n = r.system.m.nrows();
    assert_eq!(r.modes.len(), n, "all modes kept");
    for j in 0..n {
        let parts = energy_partition(&r.system, &r.modes, j);
        let sum: f64 = parts.iter().sum();
        assert!((sum - 100.0).abs() < 1e-9, "mode {j}: {parts:?}");
    }
    // Σ_j φ_pjᵀ M_p φ_pj = tr(M_p (Φ Φᵀ)_pp) = tr(M_p M_p⁻¹) = 6 for a complete basis
    let total: f64 = powertrain_shares(&r.modes.shapes, &r.system.m_powertrain)
        .iter()
        .sum();
    assert!((total - 600.0).abs() < 1e-6, "{total}");
    // the six selected shares are the largest ones and beat the margin
    let sel = &r.selection;
    let min_sel = sel
        .modes
        .iter()
        .map(|m| m.powertrain_energy_percent)
        .fold(f64::INFINITY, f64::min);
    assert!(sel.margin_percent.unwrap() > 0.0 && min_sel > 50.0);
    assert!(sel
        .modes
        .windows(2)
        .all(|w| w[0].frequency_hz < w[1].frequency_hz));
}

#[test]
fn file_frame_is_the_issue_frame() {
    let (_, v) = load();
    let a = v.frame.build().unwrap();
    let b = example_ladder_frame().build().unwrap();
    assert_eq!(a.nodes.len(), b.nodes.len());
    assert_eq!(a.elements.len(), b.elements.len());
    for (x, y) in a.nodes.iter().zip(&b.nodes) {
        assert_eq!(x.name, y.name);
        assert!((x.position - y.position).norm() < 1e-12);
    }
    for (x, y) in a.elements.iter().zip(&b.elements) {
        assert_eq!(x.nodes, y.nodes);
        assert!((x.beam.section.iz - y.beam.section.iz).abs() < 1e-18);
    }
}

/// Strain energy in the mounts: all of it in stage 1 (the frame side is ground), and in
/// stage 4 the mount-link sum equals `φᵀ K_mounts φ / λ` from the assembled mount
/// stiffness (an independent path), between 0 and 100 %.
#[test]
fn mount_strain_energy_bookkeeping() {
    let (p, mut v) = load();
    v.frame.max_element_length = 0.4;
    let s1 = run_stage(&p, &v, 1, FrameVariant::Flexible).unwrap();
    for m in &s1.selection.modes {
        assert!(
            (m.mount_strain_energy_percent - 100.0).abs() < 1e-9,
            "{m:?}"
        );
    }
    let r = run_stage(&p, &v, 4, FrameVariant::Flexible).unwrap();
    let mut seen_low = false;
    for j in 0..r.modes.len().min(30) {
        let se = mount_strain_energy_percent(&r.system, &r.modes, j);
        let phi = r.modes.shapes.column(j);
        let direct =
            100.0 * (phi.transpose() * &r.system.k_mounts * phi)[0] / r.modes.eigenvalues[j];
        assert!(
            (se - direct).abs() < 1e-8 * 100.0,
            "mode {j}: {se} vs {direct}"
        );
        assert!((-1e-9..=100.0 + 1e-9).contains(&se), "mode {j}: {se}");
        seen_low |= se < 10.0;
    }
    assert!(
        seen_low,
        "some stage-4 modes hardly load the mounts (suspension, frame)"
    );
    for m in &r.selection.modes {
        assert_eq!(
            m.mount_strain_energy_percent,
            mount_strain_energy_percent(&r.system, &r.modes, m.mode - 1)
        );
    }
}

/// The Lanczos stage solve (modes up to the modal limit, what the CLI and the optimizer
/// use) against the dense solve of all modes: the same modes below the limit, the same
/// six powertrain modes, shares, margins and MACs.
#[test]
fn stage_solve_below_the_limit_matches_all_modes() {
    let (p, v) = load();
    let s1 = stage1_shapes(&p, &v).unwrap();
    let limit = v.modal_limit_hz();
    for variant in [FrameVariant::Flexible, FrameVariant::Rigid] {
        for stage in 2..=4 {
            let all = solve_stage(assemble_stage(&p, &v, stage, variant).unwrap(), &s1).unwrap();
            let below =
                solve_stage_below(assemble_stage(&p, &v, stage, variant).unwrap(), &s1, limit)
                    .unwrap();
            assert!(below.modes.len() < all.modes.len(), "a partial spectrum");
            let f_all = all.modes.frequencies_hz();
            let f_below = below.modes.frequencies_hz();
            let n_all = f_all.iter().filter(|&&f| f < limit).count();
            assert!(f_below.len() >= n_all, "every mode below {limit} Hz");
            // the floating stiff (rigid) frame: both solvers carry the round-off of the
            // assembled K in the frame's rigid-body null space, ≈ 1e-6 (eigen docs)
            let tol = match variant {
                FrameVariant::Flexible => 1e-9,
                FrameVariant::Rigid => 1e-5,
            };
            let mut worst: f64 = 0.0;
            for (a, b) in f_below.iter().zip(&f_all) {
                worst = worst.max((a - b).abs() / b);
            }
            for (a, b) in below.selection.modes.iter().zip(&all.selection.modes) {
                assert_eq!(a.mode, b.mode);
                assert_eq!(a.dominant, b.dominant);
                assert_eq!(a.stage1_mode, b.stage1_mode);
                worst = worst.max((a.frequency_hz - b.frequency_hz).abs() / b.frequency_hz);
                assert!(
                    (a.powertrain_energy_percent - b.powertrain_energy_percent).abs() < tol * 100.0
                );
                assert!((a.mac - b.mac).abs() < tol);
            }
            let (ma, mb) = (below.selection.margin_percent, all.selection.margin_percent);
            assert!(
                (ma.unwrap() - mb.unwrap()).abs() < tol * 100.0,
                "{ma:?} {mb:?}"
            );
            eprintln!(
                "stage {stage} {variant:?}: {} of {} modes, largest relative frequency difference {worst:.1e}",
                below.modes.len(),
                all.modes.len()
            );
            assert!(worst < tol, "stage {stage} {variant:?}: {worst:e}");
        }
    }
}

#[test]
fn reduced_model_matches_full_stage4() {
    let (p, v) = load();
    let s1 = stage1_shapes(&p, &v).unwrap();
    for variant in [FrameVariant::Flexible, FrameVariant::Rigid] {
        let full = solve_stage(assemble_stage(&p, &v, 4, variant).unwrap(), &s1).unwrap();
        let red = ReducedVehicle::with_options(&p, &v, variant, DEFAULT_INTERFACE_MODES).unwrap();
        let f = red.powertrain_modes(&p.layout);
        let mut worst: f64 = 0.0;
        for (a, b) in full.selection.modes.iter().zip(&f) {
            worst = worst.max((a.frequency_hz - b).abs() / a.frequency_hz);
        }
        eprintln!(
            "{variant:?}: reduced ({} DOF) vs full: {worst:.2e}",
            red.size()
        );
        assert!(worst < 5e-3, "{variant:?}: {worst:e}");
        // a different layout: the mid mount moved 30 mm forward and softened
        let mut layout = p.layout.clone();
        layout.mounts[1].position.z += 0.03;
        layout.mounts[1].rate.scale(0.7);
        let mut p2 = p.clone();
        p2.layout = layout.clone();
        let full2 = solve_stage(assemble_stage(&p2, &v, 4, variant).unwrap(), &s1).unwrap();
        let f2 = red.powertrain_modes(&layout);
        for (a, b) in full2.selection.modes.iter().zip(&f2) {
            let rel = (a.frequency_hz - b).abs() / a.frequency_hz;
            assert!(
                rel < 5e-3,
                "{variant:?} moved layout: {} vs {b}",
                a.frequency_hz
            );
        }
    }
}

#[test]
fn transmissibility_superposition_matches_direct_solve() {
    let (p, mut v) = load();
    // a coarser mesh (0.4 m elements) keeps the dense complex reference solves cheap
    v.frame.max_element_length = 0.4;
    let s1 = stage1_shapes(&p, &v).unwrap();
    let r = solve_stage(
        assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap(),
        &s1,
    )
    .unwrap();
    let t = &v.transmissibility;
    let force = t.force(r.system.k.nrows(), &p.powertrain.cg);
    let freqs = [2.0, 9.7, 19.9, 33.3, 61.7, 95.0];
    for eta in [0.0, 0.1] {
        let h = HarmonicModel::new(&r.system, &r.modes, &force, 500.0, 0.05, eta).unwrap();
        let sweep = h.sweep(&freqs);
        let mut worst: f64 = 0.0;
        for (i, &f) in freqs.iter().enumerate() {
            let d = direct_response(&r.system, &r.modes, &force, f, 0.05, eta);
            for (m, (ratio, fo)) in d.iter().enumerate() {
                worst = worst.max((sweep.ratio[m][i] - ratio).abs() / ratio);
                worst = worst.max((sweep.force_n[m][i] - fo).abs() / fo);
            }
        }
        eprintln!("eta {eta}: superposition vs direct, largest relative difference {worst:.2e}");
        let tol = 1e-3;
        assert!(worst < tol, "eta {eta}: {worst:e}");
    }
    // a partial spectrum (Lanczos below 50 Hz, raised if the selection needs it) serves a
    // cutoff it covers and is refused for one it does not
    let short = solve_stage_below(
        assemble_stage(&p, &v, 4, FrameVariant::Flexible).unwrap(),
        &s1,
        50.0,
    )
    .unwrap();
    let covered = lambda_to_hz(short.modes.complete_below);
    assert!(
        covered.is_finite() && covered < 1e4,
        "a partial spectrum: {covered} Hz"
    );
    assert!(HarmonicModel::new(
        &short.system,
        &short.modes,
        &force,
        0.9 * covered,
        0.05,
        0.0
    )
    .is_ok());
    assert!(matches!(
        HarmonicModel::new(
            &short.system,
            &short.modes,
            &force,
            1.5 * covered,
            0.05,
            0.0
        ),
        Err(EigenError::IncompleteModes { .. })
    ));
}
