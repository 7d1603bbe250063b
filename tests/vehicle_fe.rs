//! End-to-end checks of the vehicle frame FE model against closed forms:
//! Euler–Bernoulli cantilever and free–free beams in both bending planes and four member
//! directions, static tip deflection, torsion and axial frequencies, mass bookkeeping,
//! the example ladder frame (invariance under a rigid rotation of the whole model) and
//! the stiff-frame (E × 10⁴) accuracy of the inverted eigen formulation against the
//! rigid-frame limit.

use mountopt::vehicle::beam::{BeamTheory, TorsionalMass};
use mountopt::vehicle::eigen::{solve_generalized, EigenOptions, Formulation, Modes};
use mountopt::vehicle::frame::*;
use mountopt::vehicle::section::Section;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::f64::consts::PI;

const BOX: Section = EXAMPLE_SECTION;

/// A straight beam from the origin along `dir` (length `l`), `nel` elements.
fn beam_spec(dir: Vector3<f64>, up: Vector3<f64>, l: f64, nel: usize, fixed: bool) -> FrameSpec {
    let d = dir.normalize() * l;
    FrameSpec {
        nodes: vec![
            Node {
                name: "root".into(),
                position: [0.0, 0.0, 0.0],
            },
            Node {
                name: "tip".into(),
                position: [d.x, d.y, d.z],
            },
        ],
        members: vec![Member {
            name: "beam".into(),
            start: "root".into(),
            end: "tip".into(),
            section: BOX,
            material: Material::steel(),
            up: [up.x, up.y, up.z],
            torsional_mass: TorsionalMass::PolarMoment,
            theory: BeamTheory::EulerBernoulli,
        }],
        max_element_length: l / nel as f64,
        point_masses: vec![],
        ground_springs: vec![],
        wheels: vec![],
        supports: if fixed {
            vec![Support {
                node: "root".into(),
                dofs: Dof::ALL.to_vec(),
            }]
        } else {
            vec![]
        },
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Axial,
    /// deflection along the section depth (local y), stiffness E·Iz
    BendDepth,
    /// deflection along the width (local z), stiffness E·Iy
    BendWidth,
    Torsion,
}

/// Classifies each mode by where its kinetic energy φ_k (Mφ)_k sits in local axes.
fn classify(model: &FrameModel, m: &DMatrix<f64>, modes: &Modes, r: &Matrix3<f64>) -> Vec<Kind> {
    let mut out = Vec::new();
    for c in 0..modes.len() {
        let phi = modes.shapes.column(c).into_owned();
        let mphi = m * &phi;
        let mut e = [0.0; 4];
        for n in 0..model.nodes.len() {
            let get =
                |v: &DVector<f64>, d: Dof| model.dofs.node_dof(n, d).map(|i| v[i]).unwrap_or(0.0);
            let loc = |v: &DVector<f64>, o: usize| {
                r * Vector3::new(
                    get(v, Dof::ALL[o]),
                    get(v, Dof::ALL[o + 1]),
                    get(v, Dof::ALL[o + 2]),
                )
            };
            let (u, fu) = (loc(&phi, 0), loc(&mphi, 0));
            let (t, ft) = (loc(&phi, 3), loc(&mphi, 3));
            e[0] += u[0] * fu[0];
            e[1] += u[1] * fu[1] + t[2] * ft[2];
            e[2] += u[2] * fu[2] + t[1] * ft[1];
            e[3] += t[0] * ft[0];
        }
        let k = (0..4)
            .max_by(|&a, &b| e[a].partial_cmp(&e[b]).unwrap())
            .unwrap();
        out.push([Kind::Axial, Kind::BendDepth, Kind::BendWidth, Kind::Torsion][k]);
    }
    out
}

fn rotation_of(dir: Vector3<f64>, up: Vector3<f64>) -> Matrix3<f64> {
    let e1 = dir.normalize();
    let e2 = (up - e1 * up.dot(&e1)).normalize();
    let e3 = e1.cross(&e2);
    Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()])
}

fn frequencies_of(kinds: &[Kind], modes: &Modes, want: Kind) -> Vec<f64> {
    kinds
        .iter()
        .zip(modes.frequencies_hz())
        .filter(|(k, _)| **k == want)
        .map(|(_, f)| f)
        .collect()
}

const DIRECTIONS: [([f64; 3], [f64; 3]); 4] = [
    ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
    ([1.0, 2.0, -3.0], [0.0, 1.0, 0.3]),
];

fn bending_hz(beta_l: f64, ei: f64, rho_a: f64, l: f64) -> f64 {
    beta_l * beta_l / (l * l) * (ei / rho_a).sqrt() / (2.0 * PI)
}

#[test]
fn cantilever_bending_both_planes_all_directions() {
    let p = BOX.properties().unwrap();
    let steel = Material::steel();
    let (l, nel) = (1.5, 16);
    let rho_a = steel.density * p.area;
    let beta = [1.875_104_068_7, 4.694_091_132_9, 7.854_757_438_2];
    let mut worst: f64 = 0.0;
    for (dir, up) in DIRECTIONS {
        let (dir, up) = (Vector3::from(dir), Vector3::from(up));
        let model = beam_spec(dir, up, l, nel, true).build().unwrap();
        let (k, m) = model.assemble();
        let modes = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        let kinds = classify(&model, &m, &modes, &rotation_of(dir, up));
        for (kind, ei) in [
            (Kind::BendDepth, steel.youngs_modulus * p.iz),
            (Kind::BendWidth, steel.youngs_modulus * p.iy),
        ] {
            let f = frequencies_of(&kinds, &modes, kind);
            for (n, b) in beta.iter().enumerate() {
                let exact = bending_hz(*b, ei, rho_a, l);
                let err = (f[n] - exact).abs() / exact;
                worst = worst.max(err);
                assert!(err < 5e-3, "{dir:?} {kind:?} mode {n}: {} vs {exact}", f[n]);
                // consistent-mass Euler–Bernoulli converges from above
                assert!(f[n] >= exact * (1.0 - 1e-9));
            }
        }
    }
    println!("cantilever bending: worst relative error {worst:.3e} ({nel} elements)");
}

#[test]
fn free_free_beam_has_six_rigid_modes_and_closed_form_bending() {
    let p = BOX.properties().unwrap();
    let steel = Material::steel();
    let (l, nel) = (2.0, 20);
    let rho_a = steel.density * p.area;
    let beta = [4.730_040_745, 7.853_204_624];
    let mut worst: f64 = 0.0;
    for (dir, up) in DIRECTIONS {
        let (dir, up) = (Vector3::from(dir), Vector3::from(up));
        let model = beam_spec(dir, up, l, nel, false).build().unwrap();
        let (k, m) = model.assemble();
        let modes = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
        assert!(modes.shift < 0.0, "free-free K must be detected singular");
        let f = modes.frequencies_hz();
        let first_elastic = bending_hz(beta[0], steel.youngs_modulus * p.iy, rho_a, l);
        for (i, fi) in f.iter().take(6).enumerate() {
            assert!(fi.abs() < 1e-4 * first_elastic, "rigid mode {i}: {fi} Hz");
        }
        assert!(f[6] > 0.5 * first_elastic);
        let elastic = Modes {
            eigenvalues: modes.eigenvalues[6..].to_vec(),
            shapes: modes.shapes.columns(6, modes.len() - 6).into_owned(),
            ..modes.clone()
        };
        let kinds = classify(&model, &m, &elastic, &rotation_of(dir, up));
        for (kind, ei) in [
            (Kind::BendDepth, steel.youngs_modulus * p.iz),
            (Kind::BendWidth, steel.youngs_modulus * p.iy),
        ] {
            let fk = frequencies_of(&kinds, &elastic, kind);
            for (n, b) in beta.iter().enumerate() {
                let exact = bending_hz(*b, ei, rho_a, l);
                let err = (fk[n] - exact).abs() / exact;
                worst = worst.max(err);
                assert!(
                    err < 5e-3,
                    "{dir:?} {kind:?} mode {n}: {} vs {exact}",
                    fk[n]
                );
            }
        }
        // M-orthonormality of the modes below 2 kHz (the inverted, shifted form is
        // accurate at the low end of the spectrum; see eigen.rs)
        let low = modes
            .frequencies_hz()
            .iter()
            .filter(|f| **f < 2000.0)
            .count();
        let phi = modes.shapes.columns(0, low);
        let g = phi.transpose() * &m * phi;
        assert!((g - DMatrix::identity(low, low)).abs().max() < 1e-9);
    }
    println!("free-free bending: worst relative error {worst:.3e} ({nel} elements)");
}

/// Tip load on a cantilever in every direction and both bending planes, through the
/// frame assembly: `δ = P L³ / (3 E I)` (Euler–Bernoulli) and `+ P L / (G A_s)`
/// (Timoshenko, with the box's shear areas); both elements are nodally exact for end
/// loads.
#[test]
fn static_tip_deflection_is_pl3_over_3ei() {
    let p = BOX.properties().unwrap();
    let steel = Material::steel();
    let (e, g) = (steel.youngs_modulus, steel.shear_modulus());
    let (l, load) = (1.2, 1000.0);
    for theory in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
        for (dir, up) in DIRECTIONS {
            let (dir, up) = (Vector3::from(dir), Vector3::from(up));
            let r = rotation_of(dir, up);
            let mut spec = beam_spec(dir, up, l, 7, true);
            spec.members[0].theory = theory;
            let model = spec.build().unwrap();
            let (k, _) = model.assemble();
            let chol = k
                .clone()
                .cholesky()
                .expect("held cantilever K is positive definite");
            let tip = model.node("tip").unwrap();
            for (axis, i, a_s) in [(1usize, p.iz, p.shear_area_y), (2, p.iy, p.shear_area_z)] {
                let force = r.row(axis).transpose() * load; // along local y or z
                let mut f = DVector::zeros(model.n_dofs());
                for c in 0..3 {
                    f[model.dofs.node_dof(tip, Dof::ALL[c]).unwrap()] = force[c];
                }
                let u = chol.solve(&f);
                let ut = Vector3::from_fn(|c, _| u[model.dofs.node_dof(tip, Dof::ALL[c]).unwrap()]);
                let along = (r * ut)[axis];
                let shear = match theory {
                    BeamTheory::EulerBernoulli => 0.0,
                    BeamTheory::Timoshenko => load * l / (g * a_s),
                };
                let exact = load * l.powi(3) / (3.0 * e * i) + shear;
                assert!(
                    (along - exact).abs() < 1e-9 * exact,
                    "{theory:?} {dir:?} axis {axis}: {along} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn torsion_and_axial_frequencies_of_fixed_free_shaft() {
    let p = BOX.properties().unwrap();
    let steel = Material::steel();
    let (l, nel) = (1.5, 20);
    let mut worst: f64 = 0.0;
    for (dir, up) in DIRECTIONS {
        let (dir, up) = (Vector3::from(dir), Vector3::from(up));
        for convention in [TorsionalMass::PolarMoment, TorsionalMass::TorsionConstant] {
            let mut spec = beam_spec(dir, up, l, nel, true);
            spec.members[0].torsional_mass = convention;
            let model = spec.build().unwrap();
            let (k, m) = model.assemble();
            let modes = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
            let kinds = classify(&model, &m, &modes, &rotation_of(dir, up));
            let it = match convention {
                TorsionalMass::PolarMoment => p.ip,
                TorsionalMass::TorsionConstant => p.j,
            };
            let ct = (steel.shear_modulus() * p.j / (steel.density * it)).sqrt();
            let ca = (steel.youngs_modulus / steel.density).sqrt();
            let ft = frequencies_of(&kinds, &modes, Kind::Torsion);
            let fa = frequencies_of(&kinds, &modes, Kind::Axial);
            for n in 1..=2 {
                let w = (2 * n - 1) as f64 * PI / (2.0 * l);
                for (f, c, what) in [(&ft, ct, "torsion"), (&fa, ca, "axial")] {
                    let exact = w * c / (2.0 * PI);
                    let err = (f[n - 1] - exact).abs() / exact;
                    worst = worst.max(err);
                    assert!(err < 5e-3, "{dir:?} {what} {n}: {} vs {exact}", f[n - 1]);
                }
            }
        }
    }
    println!("torsion/axial: worst relative error {worst:.3e} ({nel} elements)");
}

fn rotate_spec(spec: &FrameSpec, q: &Matrix3<f64>) -> FrameSpec {
    let mut s = spec.clone();
    for n in &mut s.nodes {
        let p = q * Vector3::from(n.position);
        n.position = [p.x, p.y, p.z];
    }
    for mem in &mut s.members {
        let u = q * Vector3::from(mem.up);
        mem.up = [u.x, u.y, u.z];
    }
    s
}

fn modes_of(spec: &FrameSpec, opts: &EigenOptions) -> (FrameModel, Modes) {
    let model = spec.build().unwrap();
    let (k, m) = model.assemble();
    (model, solve_generalized(&k, &m, opts).unwrap())
}

#[test]
fn example_frame_modes_are_invariant_under_rigid_rotation() {
    let q = *nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).matrix();
    for spec in [
        example_ladder_frame(),
        example_ladder_frame_held_at_suspension(),
    ] {
        let opts = EigenOptions {
            max_modes: Some(20),
            ..Default::default()
        };
        let (_, a) = modes_of(&spec, &opts);
        let (_, b) = modes_of(&rotate_spec(&spec, &q), &opts);
        let (fa, fb) = (a.frequencies_hz(), b.frequencies_hz());
        let fscale = fa[19];
        let rigid = if spec.supports.is_empty() { 6 } else { 0 };
        for i in 0..rigid {
            assert!(fa[i].abs() < 1e-3 && fb[i].abs() < 1e-3);
        }
        for i in rigid..20 {
            assert!(
                (fa[i] - fb[i]).abs() < 1e-8 * fscale,
                "mode {i}: {} vs {}",
                fa[i],
                fb[i]
            );
        }
    }
}

#[test]
fn example_frame_report_and_sanity() {
    let opts = EigenOptions {
        max_modes: Some(16),
        ..Default::default()
    };
    let (model, free) = modes_of(&example_ladder_frame(), &opts);
    let f = free.frequencies_hz();
    println!(
        "example frame: {} nodes, {} elements, {} DOF, mass {:.3} kg",
        model.nodes.len(),
        model.elements.len(),
        model.n_dofs(),
        model.structural_mass()
    );
    println!(
        "free-free (Hz): {:?}",
        &f[..16]
            .iter()
            .map(|x| (x * 1e3).round() / 1e3)
            .collect::<Vec<_>>()
    );
    for fi in &f[..6] {
        assert!(fi.abs() < 1e-3, "rigid mode at {fi} Hz");
    }
    assert!(f[6] > 5.0);
    let (_, held) = modes_of(&example_ladder_frame_held_at_suspension(), &opts);
    let h = held.frequencies_hz();
    println!(
        "held at suspension nodes in x,y,z (Hz): {:?}",
        h.iter()
            .map(|x| (x * 1e3).round() / 1e3)
            .collect::<Vec<_>>()
    );
    assert_eq!(held.shift, 0.0, "held frame K is definite");
    assert!(h[0] > 1.0);
    // both reductions agree on a well-conditioned steel frame
    let (_, held_direct) = modes_of(
        &example_ladder_frame_held_at_suspension(),
        &EigenOptions {
            formulation: Formulation::MassCholesky,
            ..opts
        },
    );
    for (a, b) in held.eigenvalues.iter().zip(&held_direct.eigenvalues) {
        assert!(
            (a - b).abs() < 1e-9 * b,
            "{a} vs {b}: {:?} vs {:?}",
            held.frequencies_hz(),
            held_direct.frequencies_hz()
        );
    }
    let (sm, susp) = modes_of(&example_ladder_frame_with_suspension(), &opts);
    let s = susp.frequencies_hz();
    println!(
        "on suspension + tyres (Hz): {:?}",
        s.iter()
            .map(|x| (x * 1e3).round() / 1e3)
            .collect::<Vec<_>>()
    );
    // x, z translations and yaw stay free with vertical suspension only
    assert!(s[..3].iter().all(|x| x.abs() < 1e-3));
    assert!(s[3] > 0.5);
    assert_eq!(sm.n_dofs(), model.n_dofs() + 4);
}

/// Rigid-frame limit of the frame on suspension: project K_springs and M on the six
/// rigid-body motions of the frame plus the four wheel DOFs (exact as E → ∞).
fn rigid_limit(model: &FrameModel, m: &DMatrix<f64>) -> Vec<f64> {
    let n = model.n_dofs();
    let mut basis = DMatrix::zeros(n, 10);
    for (node_i, node) in model.nodes.iter().enumerate() {
        for c in 0..6 {
            let t = rigid_link(&node.position);
            let Some(g) = model.dofs.node_dof(node_i, Dof::ALL[c]) else {
                continue;
            };
            for b in 0..6 {
                basis[(g, b)] = if c < 3 {
                    t[(c, b)]
                } else if b == c {
                    1.0
                } else {
                    0.0
                };
            }
        }
    }
    for (w, name) in ["FL", "FR", "RL", "RR"].iter().enumerate() {
        basis[(model.wheel_dof(name).unwrap(), 6 + w)] = 1.0;
    }
    // spring-only stiffness: K minus the beam part (beam K annihilates rigid motion)
    let mut kb = DMatrix::zeros(n, n);
    let mut mb = DMatrix::zeros(n, n);
    let mut bare = model.clone();
    bare.elements.clear();
    bare.assemble_into(&mut kb, &mut mb, 0);
    let kr = basis.transpose() * &kb * &basis;
    let mr = basis.transpose() * m * &basis;
    let modes = solve_generalized(&kr, &mr, &EigenOptions::default()).unwrap();
    modes.eigenvalues
}

/// Floating stiff frame on suspension (E × 1e4): the soft modes against the
/// rigid-frame limit. Their physical distance is 3.9e-7 (measured with a rigid-body split
/// of the coordinates, since removed: nothing but that test used it); on
/// top comes the round-off of the assembled K in the frame's rigid-body null space
/// (≈ 10 ε ‖K_frame‖/k_suspension: ~3e-6 at E × 1e4, growing ∝ E).
#[test]
fn stiff_floating_frame_soft_modes_approach_rigid_limit() {
    stiff_frame_case(1e4, 1e-5);
}

/// Held stiff frame (E × 1e4, suspension nodes held in x, y, z) carrying a 150 kg mass
/// on a 150 N/mm vertical spring at the front mount node: the soft eigenvalue solves
/// λ = k / (m (1 + k H(λ))), H(λ) = eᵀ (K_f − λ M_f)⁻¹ e the frame's dynamic compliance
/// at the node (independent reference: a linear solve, iterated to a fixed point).
#[test]
fn stiff_held_frame_soft_mode_matches_compliance_equation() {
    let (k_s, m_s) = (150e3, 150.0);
    let mut frame = example_ladder_frame_held_at_suspension();
    for mem in &mut frame.members {
        mem.material.youngs_modulus *= 1e4;
    }
    let fmodel = frame.build().unwrap();
    let (kf, mf) = fmodel.assemble();
    let e_dof = fmodel
        .node_dof(EXAMPLE_FRONT_MOUNT_NODE, Dof::Uy)
        .unwrap()
        .unwrap();
    let mut lambda = k_s / m_s;
    for _ in 0..4 {
        let a = &kf - &mf * lambda;
        let mut e = DVector::zeros(fmodel.n_dofs());
        e[e_dof] = 1.0;
        let h = a.cholesky().unwrap().solve(&e)[e_dof];
        lambda = k_s / (m_s * (1.0 + k_s * h));
    }
    let mut spec = frame.clone();
    spec.wheels.push(WheelStation {
        name: "oscillator".into(),
        node: EXAMPLE_FRONT_MOUNT_NODE.into(),
        dof: Dof::Uy,
        suspension_stiffness: k_s,
        unsprung_mass: m_s,
        tyre_stiffness: 0.0,
    });
    let model = spec.build().unwrap();
    let (k, m) = model.assemble();
    let inv = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
    let dir = solve_generalized(
        &k,
        &m,
        &EigenOptions {
            formulation: Formulation::MassCholesky,
            ..Default::default()
        },
    )
    .unwrap();
    let e_inv = (inv.eigenvalues[0] - lambda).abs() / lambda;
    let e_dir = (dir.eigenvalues[0] - lambda).abs() / lambda;
    println!(
        "E×1e4 held frame + 150 kg on 150 N/mm: soft mode {:.9} Hz; inverted error {e_inv:.2e}, mass-Cholesky {e_dir:.2e}",
        mountopt::vehicle::eigen::lambda_to_hz(lambda)
    );
    assert!(e_inv < 1e-9, "inverted: {e_inv}");
}

fn stiff_frame_case(factor: f64, tol: f64) {
    let mut spec = example_ladder_frame_with_suspension();
    for mem in &mut spec.members {
        mem.material.youngs_modulus *= factor;
    }
    let model = spec.build().unwrap();
    let (k, m) = model.assemble();
    let limit = rigid_limit(&model, &m);
    let inv = solve_generalized(&k, &m, &EigenOptions::default()).unwrap();
    let dir = solve_generalized(
        &k,
        &m,
        &EigenOptions {
            formulation: Formulation::MassCholesky,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut e_inv, mut e_dir): (f64, f64) = (0.0, 0.0);
    // modes 3..10: bounce, pitch, roll and four wheel hops (0..3 are free rigid motions)
    for (i, l) in limit.iter().enumerate().take(10).skip(3) {
        e_inv = e_inv.max((inv.eigenvalues[i] - l).abs() / l);
        e_dir = e_dir.max((dir.eigenvalues[i] - l).abs() / l);
    }
    println!("E×{factor:e} frame on suspension, soft modes vs rigid-frame limit: inverted {e_inv:.2e}, mass-Cholesky {e_dir:.2e}");
    assert!(e_inv < tol, "inverted: {e_inv}");
}
