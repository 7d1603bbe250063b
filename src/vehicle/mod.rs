//! Finite-element frame (ladder chassis) under the powertrain: sections, 3-D beam
//! elements, frame assembly with suspension and point masses, generalized eigen (dense,
//! and shift-invert Lanczos for the modes below a limit), the stages and the
//! transmissibility of the complete vehicle.
//!
//! Axes and units follow `pms-model.md`: x lateral, y up, z longitudinal; SI (m, kg, N,
//! rad, s). Node DOF order `ux, uy, uz, θx, θy, θz`.
//!
//! - [`section`]: cross-section properties (box, channel, I, explicit).
//! - [`beam`]: 12-DOF Euler–Bernoulli or Timoshenko beam, consistent mass, local axes.
//! - [`frame`]: nodes, members, meshing, DOF map, K/M assembly, suspension, couplings,
//!   the example ladder frame.
//! - [`eigen`]: dense `K φ = λ M φ` (inverted / mass-Cholesky reductions via faer).
//! - [`sparse_ldlt`]: sparse `L D Lᵀ` by faer (AMD ordering; solves, inertia).
//! - [`lanczos`]: the modes below a frequency limit by shift-invert Lanczos, certified
//!   by a Sturm count (what the stages use; ≈ 5 ms for stage 4 against ≈ 57 ms dense).
//! - [`spec`]: the problem file's `[vehicle]` section validated into SI ([`spec::VehicleModel`]).
//! - [`coupled`]: powertrain + mounts + frame + suspension per stage (thesis ch. 6), the
//!   six powertrain modes (kinetic-energy share, margin, dominant DOF, MAC vs stage 1).
//! - [`transmissibility`]: harmonic response (thesis ch. 7) by modal superposition.
//! - [`forced`]: the forced harmonic response to a complex load at the powertrain CG
//!   (issue 13): mount and response-point accelerations, forces on the frame, isolation.
//! - [`cb`]: Craig–Bampton reduced frame + suspension for fast layout evaluation
//!   ([`cb::ReducedVehicle::new`] once per frame, then
//!   [`cb::ReducedVehicle::powertrain_modes_with`] per layout, ≈ 17–20 µs, allocation-free).
//! - [`report`]: `mountopt vehicle` orchestration, text tables, CSV, JSON, SVG plot.
//!
//! # Coupling a 6-DOF rigid body (the powertrain) to a frame
//!
//! System DOFs `[body x, y, z, rx, ry, rz | frame free DOFs | unsprung DOFs]`; a mount
//! at global point `p` with global 3×3 stiffness `k` joins the body point
//! `B(p − cg) q_b` to the frame point `T(p − x_node) u_node`:
//!
//! ```
//! use mountopt::vehicle::frame::*;
//! use mountopt::vehicle::eigen::{solve_generalized, EigenOptions};
//! use nalgebra::{DMatrix, Matrix3, Vector3};
//!
//! // a 1 m beam held at one end (a small stand-in for the ladder frame)
//! let spec = FrameSpec {
//!     nodes: vec![
//!         Node { name: "a".into(), position: [0.0, 0.0, 0.0] },
//!         Node { name: "b".into(), position: [0.0, 0.0, -1.0] },
//!     ],
//!     members: vec![Member {
//!         name: "rail".into(), start: "a".into(), end: "b".into(),
//!         section: EXAMPLE_SECTION, material: Material::steel(),
//!         up: [0.0, 1.0, 0.0], torsional_mass: Default::default(), theory: Default::default(),
//!     }],
//!     max_element_length: 0.25,
//!     point_masses: vec![], ground_springs: vec![], wheels: vec![],
//!     supports: vec![Support { node: "a".into(), dofs: Dof::ALL.to_vec() }],
//! };
//! let frame = spec.build()?;
//! let n = 6 + frame.n_dofs();
//! let (mut k, mut m) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
//! frame.assemble_into(&mut k, &mut m, 6); // frame DOFs after the body's six
//! // body: 20 kg, inertia 0.5 kg·m² about each axis, CG 0.2 m above node "b"
//! for i in 0..3 { m[(i, i)] = 20.0; m[(i + 3, i + 3)] = 0.5; }
//! let cg = Vector3::new(0.0, 0.2, -1.0);
//! let p = Vector3::new(0.0, 0.05, -1.0); // mount point
//! let body = PointLink::rigid_body(0, &(p - cg));
//! let node = frame.point_link("b", &(p - frame.node_position("b")?), 6)?;
//! add_point_spring(&mut k, &body, &node, &Matrix3::from_diagonal_element(1e5));
//! // two more mounts, to ground: three non-collinear points fix the body fully
//! for q in [Vector3::new(0.1, 0.35, -1.0), Vector3::new(-0.1, 0.35, -0.9)] {
//!     add_point_spring(&mut k, &PointLink::rigid_body(0, &(q - cg)), &PointLink::ground(),
//!                      &Matrix3::from_diagonal_element(1e5));
//! }
//! let modes = solve_generalized(&k, &m, &EigenOptions::default())?;
//! assert!(modes.frequencies_hz()[0] > 0.1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod beam;
pub mod cb;
pub mod coupled;
pub mod eigen;
pub mod forced;
pub mod forced_sweep;
pub mod frame;
pub mod lanczos;
pub mod own_rates;
pub mod report;
pub mod section;
pub mod sparse_ldlt;
pub mod spec;
mod sym_tridiag;
pub mod transmissibility;
