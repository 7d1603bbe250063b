//! Unit tests of the frame model.

use super::*;
use crate::vehicle::section::Section;
use nalgebra::{DMatrix, Matrix3, Vector3};

#[test]
fn example_mesh_has_the_required_nodes_and_short_elements() {
    let model = example_ladder_frame().build().unwrap();
    for n in [EXAMPLE_FRONT_MOUNT_NODE, EXAMPLE_MID_MOUNT_NODE]
        .iter()
        .chain(EXAMPLE_REAR_MOUNT_NODES.iter())
        .chain(EXAMPLE_SUSPENSION_NODES.iter())
    {
        model.node(n).unwrap();
    }
    let p = model.nodes[model.node(EXAMPLE_FRONT_MOUNT_NODE).unwrap()].position;
    assert_eq!([p.x, p.y, p.z], [-0.05, 0.2, -1.2]);
    assert!(model
        .elements
        .iter()
        .all(|e| e.beam.frame.length <= 0.1 + 1e-12));
    // rails: 29 elements each (0.1-m segments, nodes at the stations); cross
    // members: 3 × 8 + 2 × 9
    assert_eq!(model.elements.len(), 2 * 29 + 3 * 8 + 2 * 9);
    assert_eq!(model.n_dofs(), 6 * model.nodes.len());
    // the depth (local y) of every member is vertical
    assert!(model
        .elements
        .iter()
        .all(|e| (e.beam.frame.rotation[(1, 1)] - 1.0).abs() < 1e-15));
}

#[test]
fn frame_mass_is_rho_a_length_and_rigid_translation_sees_it() {
    let model = example_ladder_frame().build().unwrap();
    let a = EXAMPLE_SECTION.properties().unwrap().area;
    let length = 2.0 * 2.8 + 5.0 * 0.8;
    let expected = 7850.0 * a * length;
    assert!((model.structural_mass() - expected).abs() < 1e-10 * expected);
    let (_, m) = model.assemble();
    for d in Dof::TRANSLATIONS {
        let r = nalgebra::DVector::from_fn(model.n_dofs(), |i, _| {
            if model.dof_label(i).unwrap().1 == Some(d) {
                1.0
            } else {
                0.0
            }
        });
        let mr = (r.transpose() * &m * &r)[0];
        assert!((mr - expected).abs() < 1e-10 * expected, "{d:?}: {mr}");
    }
}

#[test]
fn wheels_point_masses_and_supports_are_assembled() {
    let mut spec = example_ladder_frame_with_suspension();
    spec.point_masses.push(PointMass {
        node: EXAMPLE_MID_MOUNT_NODE.into(),
        mass: 3.0,
        rotary_inertia: [0.1, 0.2, 0.3],
        products: [0.0; 3],
        offset: [0.0; 3],
    });
    spec.ground_springs.push(GroundSpring {
        node: "L_z-0.20".into(),
        dof: Dof::Uz,
        stiffness: 1e5,
    });
    spec.supports.push(Support {
        node: "R_z-3.00".into(),
        dofs: vec![Dof::Rx],
    });
    let model = spec.build().unwrap();
    assert_eq!(model.n_dofs(), 6 * model.nodes.len() + 4 - 1);
    assert_eq!(model.node_dof("R_z-3.00", Dof::Rx).unwrap(), None);
    let (k, m) = model.assemble();
    let fl = model.wheel_dof("FL").unwrap();
    let n = model.node_dof("L_z-0.50", Dof::Uy).unwrap().unwrap();
    assert_eq!(m[(fl, fl)], 12.0);
    assert_eq!(k[(fl, fl)], 25e3 + EXAMPLE_TYRE_STIFFNESS);
    assert_eq!(k[(fl, n)], -25e3);
    let g = model
        .node_dof(EXAMPLE_MID_MOUNT_NODE, Dof::Rz)
        .unwrap()
        .unwrap();
    let (k0, m0) = example_ladder_frame_with_suspension()
        .build()
        .unwrap()
        .assemble();
    let g0 = 6 * model.node(EXAMPLE_MID_MOUNT_NODE).unwrap() + 5;
    assert!((m[(g, g)] - m0[(g0, g0)] - 0.3).abs() < 1e-12);
    assert!((&k - k.transpose()).abs().max() < 1e-6 * k0.abs().max());
    assert_eq!(model.unsprung_mass_total(), 74.0);
    assert_eq!(model.point_mass_total(), 3.0);
}

#[test]
fn invalid_frames_are_typed_errors() {
    let mut spec = example_ladder_frame();
    spec.members[0].end = "nowhere".into();
    assert!(matches!(
        spec.build(),
        Err(FrameError::UnknownNode { node, .. }) if node == "nowhere"
    ));
    let mut spec = example_ladder_frame();
    spec.nodes.push(Node {
        name: "lonely".into(),
        position: [5.0, 0.0, 0.0],
    });
    assert!(matches!(
        spec.build(),
        Err(FrameError::NotConnected { components: 2, .. })
    ));
    let mut spec = example_ladder_frame();
    spec.nodes.push(Node {
        name: "twin".into(),
        position: [0.4, 0.2, -0.2],
    });
    spec.members[0].end = "twin".into();
    assert!(matches!(spec.build(), Err(FrameError::ZeroLengthMember(_))));
    let mut spec = example_ladder_frame();
    spec.members[3].up = [0.0, 0.0, 1.0];
    assert!(matches!(spec.build(), Err(FrameError::Orientation { .. })));
    let mut spec = example_ladder_frame();
    spec.nodes.push(spec.nodes[0].clone());
    assert!(matches!(spec.build(), Err(FrameError::DuplicateNode(_))));
    let mut spec = example_ladder_frame();
    spec.members[0].section = Section::RectangularHollow {
        height: 0.1,
        width: 0.05,
        wall: 0.03,
    };
    assert!(matches!(spec.build(), Err(FrameError::Section { .. })));
    let mut spec = example_ladder_frame();
    spec.members[0].material.poisson_ratio = 0.7;
    assert!(matches!(spec.build(), Err(FrameError::Material { .. })));
}

#[test]
fn rigid_link_moves_the_offset_point() {
    let d = Vector3::new(0.1, -0.2, 0.3);
    let t = rigid_link(&d);
    let q = nalgebra::Vector6::new(1.0, 2.0, 3.0, 0.01, -0.02, 0.03);
    let theta = Vector3::new(q[3], q[4], q[5]);
    let expected = Vector3::new(q[0], q[1], q[2]) + theta.cross(&d);
    assert!((t * q - expected).norm() < 1e-15);
}

/// A mount spring between a rigid body and a frame node: moving both by the same
/// rigid translation stores no energy; the block structure is [Bᵀ; −Tᵀ] K [B, −T].
#[test]
fn point_spring_blocks_and_rigid_invariance() {
    let model = example_ladder_frame().build().unwrap();
    let n = 6 + model.n_dofs();
    let mut k = DMatrix::zeros(n, n);
    let mut m = DMatrix::zeros(n, n);
    model.assemble_into(&mut k, &mut m, 6);
    let kmount = Matrix3::new(150e3, 1e3, 0.0, 1e3, 700e3, 0.0, 0.0, 0.0, 150e3);
    let cg = Vector3::new(-0.045, 0.45, -1.65);
    let mount = Vector3::new(-0.05, 0.275, -1.42);
    let d = mount - model.node_position(EXAMPLE_FRONT_MOUNT_NODE).unwrap();
    let body = PointLink::rigid_body(0, &(mount - cg));
    let frame = model.point_link(EXAMPLE_FRONT_MOUNT_NODE, &d, 6).unwrap();
    let before = k.clone();
    add_point_spring(&mut k, &body, &frame, &kmount);
    let dk = &k - &before;
    // body–body block = Bᵀ K B
    let bb = body.t.transpose() * kmount * body.t;
    assert!((dk.fixed_view::<6, 6>(0, 0) - bb).abs().max() < 1e-9);
    // body–frame block = −Bᵀ K T
    let g = frame.dofs[0].unwrap();
    let bf = -(body.t.transpose() * kmount * frame.t);
    assert!((dk.fixed_view::<6, 6>(0, g) - bf).abs().max() < 1e-9);
    // a common rigid translation of everything stores nothing
    let mut u = nalgebra::DVector::zeros(n);
    for i in 0..n {
        let d = if i < 6 {
            Some(Dof::ALL[i])
        } else {
            model.dof_label(i - 6).unwrap().1
        };
        if d == Some(Dof::Uy) {
            u[i] = 1.0;
        }
    }
    assert!((&dk * &u).norm() < 1e-9 * kmount.norm());
    assert!((&k * &u).norm() < 1e-6 * k.norm());
}

#[test]
fn spec_round_trips_through_toml() {
    let spec = example_ladder_frame_with_suspension();
    let text = toml::to_string(&spec).unwrap();
    let back: FrameSpec = toml::from_str(&text).unwrap();
    assert_eq!(back, spec);
}
