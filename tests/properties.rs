//! Property tests over random mount layouts: the modal solve recomposes its input.

use approx::relative_eq;
use mountopt::geometry::EulerSequence;
use mountopt::modal::ModalSolver;
use mountopt::model::{Mount, MountLayout, OrientationSource, Powertrain};
use mountopt::mount_rate::RateModel;
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3};
use proptest::prelude::*;

fn arb_mount() -> impl Strategy<Value = Mount> {
    (
        prop::array::uniform3(-0.6f64..0.6),
        prop::array::uniform3(2e4f64..1e6),
        prop::array::uniform3(-3.2f64..3.2),
    )
        .prop_map(|(p, k, a)| Mount {
            name: "m".into(),
            position: Vector3::from(p),
            rate: RateModel::constant(Vector3::from(k)),
            axes: EulerSequence::EulerZxz.matrix(a),
            orientation_source: OrientationSource::Axes,
            body_point: None,
            note: None,
            part: None,
            rate_tolerance: None,
        })
}

fn arb_powertrain() -> impl Strategy<Value = Powertrain> {
    (
        50f64..400.0,
        prop::array::uniform3(0.5f64..40.0),
        prop::array::uniform3(-3.2f64..3.2),
        prop::array::uniform3(-1.0f64..1.0),
    )
        .prop_map(|(m, d, a, cg)| {
            let q = EulerSequence::EulerZyx.matrix(a);
            Powertrain {
                mass: m,
                cg: Vector3::from(cg),
                inertia: q * Matrix3::from_diagonal(&Vector3::from(d)) * q.transpose(),
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn modal_solve_recomposes(pt in arb_powertrain(), mounts in prop::collection::vec(arb_mount(), 3..9)) {
        let layout = MountLayout { mounts };
        let m = pt.mass_matrix();
        let k = layout.stiffness_matrix(&pt.cg);
        // K symmetric positive semi-definite.
        prop_assert!(relative_eq!(k, k.transpose(), epsilon = 1e-9 * k.norm()));
        let kev = SymmetricEigen::new(k).eigenvalues;
        prop_assert!(kev.min() >= -1e-9 * kev.amax());

        let r = ModalSolver::new(&m).unwrap().solve(&k);
        let phi = r.modes;
        // Φᵀ M Φ = I and Φᵀ K Φ = diag(λ).
        prop_assert!(relative_eq!(phi.transpose() * m * phi, Matrix6::identity(), epsilon = 1e-9));
        let d = phi.transpose() * k * phi;
        let scale = r.eigenvalues.amax().max(1e-300);
        for i in 0..6 {
            for j in 0..6 {
                let expect = if i == j { r.eigenvalues[i] } else { 0.0 };
                prop_assert!((d[(i, j)] - expect).abs() <= 1e-9 * scale);
            }
        }
        // Ascending, non-negative frequencies; KED columns sum to 100.
        for j in 1..6 {
            prop_assert!(r.frequencies_hz[j] >= r.frequencies_hz[j - 1]);
        }
        let ked = mountopt::ked::ked_percent(&m, &phi);
        for j in 0..6 {
            prop_assert!((ked.column(j).sum() - 100.0).abs() < 1e-8);
        }
    }

    #[test]
    fn rigid_motion_invariance(
        pt in arb_powertrain(),
        mounts in prop::collection::vec(arb_mount(), 3..7),
        a in prop::array::uniform3(-3.2f64..3.2),
        t in prop::array::uniform3(-5.0f64..5.0),
    ) {
        let layout = MountLayout { mounts };
        let base = ModalSolver::new(&pt.mass_matrix()).unwrap().solve(&layout.stiffness_matrix(&pt.cg));
        // Skip near-singular layouts where relative accuracy of tiny modes is meaningless.
        prop_assume!(base.eigenvalues[0] > 1e-6 * base.eigenvalues[5]);
        let q = EulerSequence::EulerXyz.matrix(a);
        let t = Vector3::from(t);
        let pt2 = Powertrain { cg: q * pt.cg + t, inertia: q * pt.inertia * q.transpose(), ..pt.clone() };
        let layout2 = MountLayout {
            mounts: layout.mounts.iter().map(|m| Mount { position: q * m.position + t, axes: q * m.axes, ..m.clone() }).collect(),
        };
        let r = ModalSolver::new(&pt2.mass_matrix()).unwrap().solve(&layout2.stiffness_matrix(&pt2.cg));
        for j in 0..6 {
            prop_assert!(relative_eq!(r.frequencies_hz[j], base.frequencies_hz[j], max_relative = 1e-9));
        }
    }
}
