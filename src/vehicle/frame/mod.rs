//! Frame model: named nodes, beam members, meshing, DOF map, dense K and M assembly,
//! point masses, grounded springs, wheel stations (suspension + unsprung mass + tyre),
//! held DOFs, and the rigid-link coupling API for attaching external bodies.
//!
//! **Axes and units** (as `pms-model.md`): x lateral, y up, z longitudinal; SI (m, kg,
//! N/m, Pa). Node DOFs `ux, uy, uz, θx, θy, θz` (m, rad) in global axes.
//!
//! **Assembly.** Each member between two named nodes is split into
//! `n = ⌈L / max_element_length⌉` equal beam elements ([`super::beam`]); the global
//! matrices are `K = Σ_e Aₑᵀ Kₑ Aₑ`, `M = Σ_e Aₑᵀ Mₑ Aₑ` over the free DOFs. Held DOFs
//! (supports) are eliminated (rows/columns removed), i.e. `u = 0` there.
//! A [`WheelStation`] adds one DOF `w` (the unsprung mass `m_u`) joined to a frame node
//! DOF `u_n` by the suspension spring `k_s` and to ground by the tyre spring `k_t`:
//! energy `½ k_s (u_n − w)² + ½ k_t w²`, kinetic `½ m_u ẇ²`.
//!
//! **DOF numbering.** Full numbering: node `i` DOF `d` is `6 i + d` (mesh nodes: named nodes
//! in the order given, then member-interior nodes member by member), then one DOF per wheel
//! station. Free numbering drops held DOFs and keeps the order ([`DofMap`]).
//!
//! **Coupling to an external rigid body** (the powertrain). A point at offset `d` from a
//! node moves by `u_p = u_n + θ_n × d = T(d) q_n` with `T(d) = [I₃ | −[d]×]` ([`rigid_link`]).
//! A 6-DOF body with coordinates `q_b` (at its CG) moves its point `r` by `B(r) q_b`
//! (the same matrix). A 3×3 spring `K` (global axes) between the two points stores
//! `½ (B q_b − T q_n)ᵀ K (B q_b − T q_n)`, contributing `[Bᵀ; −Tᵀ] K [B, −T]` to the rows
//! and columns of `[q_b; q_n]` ([`add_point_spring`]). To build
//! `[powertrain 6 | frame | unsprung]`, allocate `6 + model.n_dofs()` and call
//! [`FrameModel::assemble_into`] with offset 6, then one [`add_point_spring`] per mount
//! with [`PointLink::rigid_body`] and [`FrameModel::point_link`].

mod assembly;
mod error;
pub mod example;
mod export;
mod link;
mod mesh;
mod spec;
#[cfg(test)]
mod tests;

pub use assembly::FrameModel;
pub use error::FrameError;
pub use example::*;
pub use export::{ExportElement, ExportNode, ExportPointMass, ExportWheel, MeshExport};
pub use link::{add_point_spring, rigid_link, PointLink};
pub use mesh::{DofMap, MeshElement, MeshNode};
pub use spec::{
    Dof, FrameSpec, GroundSpring, Material, Member, Node, PointMass, Support, WheelStation,
};
