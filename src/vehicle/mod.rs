//! Finite-element frame (ladder chassis) under the powertrain: sections, 3-D beam
//! elements, frame assembly with suspension and point masses, dense generalized eigen.
//!
//! Axes and units follow `pms-model.md`: x lateral, y up, z longitudinal; SI (m, kg, N,
//! rad, s). Node DOF order `ux, uy, uz, θx, θy, θz`.
//!
//! - [`section`]: cross-section properties (box, channel, I, explicit).
//! - [`beam`]: 12-DOF Euler–Bernoulli beam, consistent mass, local axes.
//! - [`frame`]: nodes, members, meshing, DOF map, K/M assembly, suspension, couplings.
//! - [`eigen`]: dense `K φ = λ M φ` (inverted / mass-Cholesky reductions via faer).
//! - [`reduction`]: rigid-body / flexible split for a floating stiff frame.

pub mod beam;
pub mod eigen;
pub mod frame;
pub mod reduction;
pub mod section;
