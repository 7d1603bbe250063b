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

use std::collections::HashMap;

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::beam::{local_frame, BeamElement, BeamError, BeamTheory, TorsionalMass};
use super::section::{Section, SectionError, SectionProperties};

/// Isotropic linear-elastic material (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν (−), −1 < ν < 0.5.
    pub poisson_ratio: f64,
    /// Density ρ (kg/m³).
    pub density: f64,
}

impl Material {
    /// Steel as in the thesis (chapter 6): E = 200 GPa, ν = 0.3, ρ = 7850 kg/m³.
    pub fn steel() -> Self {
        Material {
            youngs_modulus: 200e9,
            poisson_ratio: 0.3,
            density: 7850.0,
        }
    }

    /// Shear modulus `G = E / (2 (1 + ν))` (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    fn check(&self, member: &str) -> Result<(), FrameError> {
        let bad = |what: &'static str, value: f64| FrameError::Material {
            member: member.to_string(),
            what,
            value,
        };
        if !(self.youngs_modulus.is_finite() && self.youngs_modulus > 0.0) {
            return Err(bad("youngs_modulus", self.youngs_modulus));
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(bad("poisson_ratio", self.poisson_ratio));
        }
        if !(self.density.is_finite() && self.density >= 0.0) {
            return Err(bad("density", self.density));
        }
        Ok(())
    }
}

/// A nodal degree of freedom (global axes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    /// translation along x (m)
    Ux,
    /// translation along y (m)
    Uy,
    /// translation along z (m)
    Uz,
    /// rotation about x (rad)
    Rx,
    /// rotation about y (rad)
    Ry,
    /// rotation about z (rad)
    Rz,
}

impl Dof {
    /// All six, in node order.
    pub const ALL: [Dof; 6] = [Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx, Dof::Ry, Dof::Rz];
    /// The three translations.
    pub const TRANSLATIONS: [Dof; 3] = [Dof::Ux, Dof::Uy, Dof::Uz];

    /// Position 0..6 within a node's DOFs.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A named frame node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Node {
    /// Unique name.
    pub name: String,
    /// Position (m), global axes.
    pub position: [f64; 3],
}

/// A straight member between two named nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Member {
    /// Unique name.
    pub name: String,
    /// Start node name.
    pub start: String,
    /// End node name.
    pub end: String,
    /// Cross-section.
    pub section: Section,
    /// Material.
    pub material: Material,
    /// Orientation vector: the section's depth ("up") direction, local y; any vector
    /// not parallel to the member (its axial component is removed).
    pub up: [f64; 3],
    /// Torsional mass convention (default ρ·Ip).
    #[serde(default)]
    pub torsional_mass: TorsionalMass,
    /// Beam theory (default Euler–Bernoulli).
    #[serde(default)]
    pub theory: BeamTheory,
}

/// Extra mass at a node (kg; rotary inertia kg·m² about global axes at the node).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMass {
    /// Node name.
    pub node: String,
    /// Mass (kg), on ux, uy, uz.
    pub mass: f64,
    /// Rotary inertia about global x, y, z at the node (kg·m²).
    #[serde(default)]
    pub rotary_inertia: [f64; 3],
}

/// A spring from one node DOF to ground (N/m or N·m/rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundSpring {
    /// Node name.
    pub node: String,
    /// DOF.
    pub dof: Dof,
    /// Stiffness (N/m for translations, N·m/rad for rotations).
    pub stiffness: f64,
}

/// A wheel station: suspension spring from a frame node DOF to a 1-DOF unsprung mass,
/// tyre spring from that mass to ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelStation {
    /// Unique name (labels the unsprung DOF).
    pub name: String,
    /// Frame node carrying the suspension.
    pub node: String,
    /// Direction of suspension travel (usually `uy`).
    pub dof: Dof,
    /// Suspension rate k_s (N/m).
    pub suspension_stiffness: f64,
    /// Unsprung (wheel) mass m_u (kg).
    pub unsprung_mass: f64,
    /// Tyre rate k_t (N/m); 0 leaves the wheel free (then needs no ground).
    pub tyre_stiffness: f64,
}

/// Held (eliminated) DOFs at a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Support {
    /// Node name.
    pub node: String,
    /// DOFs held at zero.
    pub dofs: Vec<Dof>,
}

/// Plain-data description of a frame (serde-friendly; [`FrameSpec::build`] validates).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// Named nodes.
    pub nodes: Vec<Node>,
    /// Members between named nodes.
    pub members: Vec<Member>,
    /// Largest beam element length after subdivision (m).
    pub max_element_length: f64,
    /// Extra point masses.
    #[serde(default)]
    pub point_masses: Vec<PointMass>,
    /// Springs to ground.
    #[serde(default)]
    pub ground_springs: Vec<GroundSpring>,
    /// Wheel stations.
    #[serde(default)]
    pub wheels: Vec<WheelStation>,
    /// Held DOFs.
    #[serde(default)]
    pub supports: Vec<Support>,
}

/// Why a frame is invalid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FrameError {
    /// Two nodes share a name.
    #[error("duplicate node name {0:?}")]
    DuplicateNode(String),
    /// Two members or wheel stations share a name.
    #[error("duplicate name {0:?}")]
    DuplicateName(String),
    /// A reference to a node that does not exist.
    #[error("{by} refers to unknown node {node:?}")]
    UnknownNode {
        /// Who refers to it.
        by: String,
        /// The missing node name.
        node: String,
    },
    /// A node position is not finite.
    #[error("node {0:?} has a non-finite position")]
    BadPosition(String),
    /// A member of (near) zero length.
    #[error("member {0:?} has zero length")]
    ZeroLengthMember(String),
    /// A member's section is invalid.
    #[error("member {member:?}: {source}")]
    Section {
        /// Member name.
        member: String,
        /// Section error.
        source: SectionError,
    },
    /// A member's orientation vector is invalid.
    #[error("member {member:?}: {source}")]
    Orientation {
        /// Member name.
        member: String,
        /// Beam error.
        source: BeamError,
    },
    /// A member's material is invalid.
    #[error("member {member:?}: material {what} = {value} is invalid")]
    Material {
        /// Member name.
        member: String,
        /// Field.
        what: &'static str,
        /// Value.
        value: f64,
    },
    /// A mass, stiffness or length is negative or not finite.
    #[error("{what} = {value} must be finite and {rule}")]
    BadValue {
        /// What.
        what: String,
        /// Value.
        value: f64,
        /// "positive" or "non-negative".
        rule: &'static str,
    },
    /// The members do not join all nodes into one structure.
    #[error("frame is not connected: {components} separate parts (node {example:?} is not joined to node {first:?})")]
    NotConnected {
        /// Number of connected parts among the nodes.
        components: usize,
        /// A node in the first part.
        first: String,
        /// A node outside it.
        example: String,
    },
    /// The frame has no members.
    #[error("frame has no members")]
    NoMembers,
}

/// One mesh node.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshNode {
    /// Name: the spec's name, or `"{member}#{k}"` for the k-th interior node of a member.
    pub name: String,
    /// Position (m).
    pub position: Vector3<f64>,
}

/// One beam element of the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshElement {
    /// Mesh node indices (start, end).
    pub nodes: [usize; 2],
    /// Index of the member it belongs to.
    pub member: usize,
    /// The element.
    pub beam: BeamElement,
}

/// Map from full DOF numbers (6 per mesh node, then one per wheel) to free DOF numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct DofMap {
    free: Vec<Option<usize>>,
    n_nodes: usize,
    n_free: usize,
}

impl DofMap {
    /// Number of free DOFs.
    pub fn n_free(&self) -> usize {
        self.n_free
    }

    /// Number of DOFs before elimination.
    pub fn n_full(&self) -> usize {
        self.free.len()
    }

    /// Free index of a mesh node's DOF, `None` if held.
    pub fn node_dof(&self, node: usize, dof: Dof) -> Option<usize> {
        self.free[6 * node + dof.index()]
    }

    /// Free index of wheel station `w`'s unsprung DOF.
    pub fn wheel_dof(&self, w: usize) -> Option<usize> {
        self.free[6 * self.n_nodes + w]
    }

    /// Free index of a full DOF number.
    pub fn free_index(&self, full: usize) -> Option<usize> {
        self.free[full]
    }
}

#[derive(Debug, Clone, PartialEq)]
struct NodeSpring {
    node: usize,
    dof: Dof,
    k: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct NodeMass {
    node: usize,
    mass: f64,
    rotary: [f64; 3],
}

#[derive(Debug, Clone, PartialEq)]
struct Wheel {
    name: String,
    node: usize,
    dof: Dof,
    ks: f64,
    mu: f64,
    kt: f64,
}

/// A validated, meshed frame ready for assembly.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameModel {
    /// Mesh nodes (named nodes first, in spec order).
    pub nodes: Vec<MeshNode>,
    /// Beam elements.
    pub elements: Vec<MeshElement>,
    /// DOF map.
    pub dofs: DofMap,
    node_index: HashMap<String, usize>,
    masses: Vec<NodeMass>,
    springs: Vec<NodeSpring>,
    wheels: Vec<Wheel>,
    member_names: Vec<String>,
}

/// 3×6 rigid-link matrix `T(d) = [I₃ | −[d]×]`: a point at offset `d` (m) from a
/// reference with translations `u` and small rotations `θ` moves by `u + θ × d = T q`.
pub fn rigid_link(d: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    let mut t = SMatrix::<f64, 3, 6>::zeros();
    t.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    // −[d]× : θ × d = −d × θ
    let skew = Matrix3::new(0.0, -d.z, d.y, d.z, 0.0, -d.x, -d.y, d.x, 0.0);
    t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew));
    t
}

/// The motion of one point as `u_p = T q` over (up to) six system DOFs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLink {
    /// System DOF index of each column of `t`; `None` for held (or ground) columns.
    pub dofs: [Option<usize>; 6],
    /// 3×6 matrix from those DOFs to the point's displacement (m per m or rad).
    pub t: SMatrix<f64, 3, 6>,
}

impl PointLink {
    /// A point fixed to ground (no DOFs).
    pub fn ground() -> Self {
        PointLink {
            dofs: [None; 6],
            t: SMatrix::zeros(),
        }
    }

    /// A point at offset `r` (m) from a rigid body's reference (CG) whose six
    /// coordinates `x, y, z, rx, ry, rz` are system DOFs `first .. first + 6`:
    /// `B(r) = [I | −[r]×]`.
    pub fn rigid_body(first: usize, r: &Vector3<f64>) -> Self {
        PointLink {
            dofs: std::array::from_fn(|i| Some(first + i)),
            t: rigid_link(r),
        }
    }

    /// The point's displacement `T q` (m) for the system displacement vector `v` (held
    /// columns contribute nothing).
    pub fn displacement(&self, v: &[f64]) -> Vector3<f64> {
        let q = nalgebra::Vector6::from_fn(|c, _| self.dofs[c].map_or(0.0, |g| v[g]));
        self.t * q
    }
}

/// Adds a 3×3 spring `k` (N/m, global axes, symmetric) between points `a` and `b` to the
/// system stiffness: `½ (T_a q_a − T_b q_b)ᵀ k (T_a q_a − T_b q_b)`, i.e. the blocks of
/// `[T_aᵀ; −T_bᵀ] k [T_a, −T_b]`. Held DOFs (`None`) are skipped.
pub fn add_point_spring(
    stiffness: &mut DMatrix<f64>,
    a: &PointLink,
    b: &PointLink,
    k: &Matrix3<f64>,
) {
    let sides = [(a, 1.0), (b, -1.0)];
    for (p, sp) in sides {
        for (q, sq) in sides {
            let block = p.t.transpose() * k * q.t * (sp * sq);
            for i in 0..6 {
                let Some(gi) = p.dofs[i] else { continue };
                for j in 0..6 {
                    let Some(gj) = q.dofs[j] else { continue };
                    stiffness[(gi, gj)] += block[(i, j)];
                }
            }
        }
    }
}

fn check_value(what: String, value: f64, positive: bool) -> Result<(), FrameError> {
    let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(FrameError::BadValue {
            what,
            value,
            rule: if positive { "positive" } else { "non-negative" },
        })
    }
}

impl FrameSpec {
    /// Validates, meshes and numbers the frame.
    pub fn build(&self) -> Result<FrameModel, FrameError> {
        check_value("max_element_length".into(), self.max_element_length, true)?;
        if self.members.is_empty() {
            return Err(FrameError::NoMembers);
        }
        let mut node_index = HashMap::new();
        let mut nodes = Vec::new();
        for n in &self.nodes {
            if n.position.iter().any(|x| !x.is_finite()) {
                return Err(FrameError::BadPosition(n.name.clone()));
            }
            if node_index.insert(n.name.clone(), nodes.len()).is_some() {
                return Err(FrameError::DuplicateNode(n.name.clone()));
            }
            nodes.push(MeshNode {
                name: n.name.clone(),
                position: Vector3::from(n.position),
            });
        }
        let lookup = |by: String, name: &str| -> Result<usize, FrameError> {
            node_index
                .get(name)
                .copied()
                .ok_or_else(|| FrameError::UnknownNode {
                    by,
                    node: name.to_string(),
                })
        };
        let mut names = std::collections::HashSet::new();
        let mut elements = Vec::new();
        let mut member_names = Vec::new();
        for (mi, mem) in self.members.iter().enumerate() {
            if !names.insert(mem.name.clone()) {
                return Err(FrameError::DuplicateName(mem.name.clone()));
            }
            member_names.push(mem.name.clone());
            let by = format!("member {:?}", mem.name);
            let a = lookup(by.clone(), &mem.start)?;
            let b = lookup(by, &mem.end)?;
            let (xa, xb) = (nodes[a].position, nodes[b].position);
            let length = (xb - xa).norm();
            if length.is_nan() || length <= 1e-9 {
                return Err(FrameError::ZeroLengthMember(mem.name.clone()));
            }
            let section: SectionProperties =
                mem.section
                    .properties()
                    .map_err(|source| FrameError::Section {
                        member: mem.name.clone(),
                        source,
                    })?;
            if mem.theory == BeamTheory::Timoshenko {
                for (what, a) in [
                    ("shear_area_y", section.shear_area_y),
                    ("shear_area_z", section.shear_area_z),
                ] {
                    if !a.is_finite() {
                        return Err(FrameError::Section {
                            member: mem.name.clone(),
                            source: SectionError::MissingShearArea(what),
                        });
                    }
                }
            }
            mem.material.check(&mem.name)?;
            let up = Vector3::from(mem.up);
            // validate orientation once on the whole member
            local_frame(&xa, &xb, &up).map_err(|source| FrameError::Orientation {
                member: mem.name.clone(),
                source,
            })?;
            // ⌈L/h⌉ with a tolerance so that 0.7/0.1 gives 7, not 8
            let nseg = ((length / self.max_element_length) - 1e-9).ceil().max(1.0) as usize;
            let mut chain = vec![a];
            for s in 1..nseg {
                let x = xa + (xb - xa) * (s as f64 / nseg as f64);
                chain.push(nodes.len());
                nodes.push(MeshNode {
                    name: format!("{}#{}", mem.name, s),
                    position: x,
                });
            }
            chain.push(b);
            for w in chain.windows(2) {
                let frame = local_frame(&nodes[w[0]].position, &nodes[w[1]].position, &up)
                    .map_err(|source| FrameError::Orientation {
                        member: mem.name.clone(),
                        source,
                    })?;
                elements.push(MeshElement {
                    nodes: [w[0], w[1]],
                    member: mi,
                    beam: BeamElement {
                        frame,
                        section,
                        e: mem.material.youngs_modulus,
                        g: mem.material.shear_modulus(),
                        rho: mem.material.density,
                        torsion: mem.torsional_mass,
                        theory: mem.theory,
                    },
                });
            }
        }
        // connectivity over all mesh nodes (every named node must be on a member)
        let mut parent: Vec<usize> = (0..nodes.len()).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for e in &elements {
            let (ra, rb) = (find(&mut parent, e.nodes[0]), find(&mut parent, e.nodes[1]));
            parent[ra] = rb;
        }
        let root0 = find(&mut parent, 0);
        let mut roots = std::collections::HashSet::new();
        let mut example = None;
        for i in 0..nodes.len() {
            let r = find(&mut parent, i);
            roots.insert(r);
            if r != root0 && example.is_none() {
                example = Some(i);
            }
        }
        if let Some(i) = example {
            return Err(FrameError::NotConnected {
                components: roots.len(),
                first: nodes[0].name.clone(),
                example: nodes[i].name.clone(),
            });
        }
        let mut masses = Vec::new();
        for pm in &self.point_masses {
            let node = lookup(format!("point mass at {:?}", pm.node), &pm.node)?;
            check_value(format!("point mass at {:?}", pm.node), pm.mass, false)?;
            for (c, &j) in pm.rotary_inertia.iter().enumerate() {
                check_value(format!("rotary_inertia[{c}] at {:?}", pm.node), j, false)?;
            }
            masses.push(NodeMass {
                node,
                mass: pm.mass,
                rotary: pm.rotary_inertia,
            });
        }
        let mut springs = Vec::new();
        for gs in &self.ground_springs {
            let node = lookup(format!("ground spring at {:?}", gs.node), &gs.node)?;
            check_value(
                format!("ground spring at {:?}", gs.node),
                gs.stiffness,
                false,
            )?;
            springs.push(NodeSpring {
                node,
                dof: gs.dof,
                k: gs.stiffness,
            });
        }
        let mut wheels = Vec::new();
        for w in &self.wheels {
            if !names.insert(w.name.clone()) {
                return Err(FrameError::DuplicateName(w.name.clone()));
            }
            let node = lookup(format!("wheel {:?}", w.name), &w.node)?;
            check_value(
                format!("wheel {:?} suspension_stiffness", w.name),
                w.suspension_stiffness,
                true,
            )?;
            check_value(
                format!("wheel {:?} unsprung_mass", w.name),
                w.unsprung_mass,
                true,
            )?;
            check_value(
                format!("wheel {:?} tyre_stiffness", w.name),
                w.tyre_stiffness,
                false,
            )?;
            wheels.push(Wheel {
                name: w.name.clone(),
                node,
                dof: w.dof,
                ks: w.suspension_stiffness,
                mu: w.unsprung_mass,
                kt: w.tyre_stiffness,
            });
        }
        let n_full = 6 * nodes.len() + wheels.len();
        let mut held = vec![false; n_full];
        for s in &self.supports {
            let node = lookup(format!("support at {:?}", s.node), &s.node)?;
            for d in &s.dofs {
                held[6 * node + d.index()] = true;
            }
        }
        let mut free = Vec::with_capacity(n_full);
        let mut n_free = 0;
        for h in held {
            if h {
                free.push(None);
            } else {
                free.push(Some(n_free));
                n_free += 1;
            }
        }
        Ok(FrameModel {
            dofs: DofMap {
                free,
                n_nodes: nodes.len(),
                n_free,
            },
            nodes,
            elements,
            node_index,
            masses,
            springs,
            wheels,
            member_names,
        })
    }
}

impl FrameModel {
    /// Number of free DOFs (frame nodes + unsprung masses, minus held).
    pub fn n_dofs(&self) -> usize {
        self.dofs.n_free()
    }

    /// Mesh index of a named node.
    pub fn node(&self, name: &str) -> Result<usize, FrameError> {
        self.node_index
            .get(name)
            .copied()
            .ok_or_else(|| FrameError::UnknownNode {
                by: "lookup".into(),
                node: name.to_string(),
            })
    }

    /// Position (m) of a named node.
    pub fn node_position(&self, name: &str) -> Result<Vector3<f64>, FrameError> {
        Ok(self.nodes[self.node(name)?].position)
    }

    /// Free DOF index of a named node's DOF (`Ok(None)` if held).
    pub fn node_dof(&self, name: &str, dof: Dof) -> Result<Option<usize>, FrameError> {
        Ok(self.dofs.node_dof(self.node(name)?, dof))
    }

    /// Free DOF index of the unsprung mass of the named wheel station.
    pub fn wheel_dof(&self, name: &str) -> Option<usize> {
        let w = self.wheels.iter().position(|w| w.name == name)?;
        self.dofs.wheel_dof(w)
    }

    /// Member names, in spec order.
    pub fn member_names(&self) -> &[String] {
        &self.member_names
    }

    /// Label of free DOF `i`: `("node name", Some(dof))`, or `("wheel name", None)`.
    pub fn dof_label(&self, i: usize) -> Option<(String, Option<Dof>)> {
        let full = self.dofs.free.iter().position(|&f| f == Some(i))?;
        let nn = self.nodes.len();
        if full < 6 * nn {
            Some((self.nodes[full / 6].name.clone(), Some(Dof::ALL[full % 6])))
        } else {
            Some((self.wheels[full - 6 * nn].name.clone(), None))
        }
    }

    /// Structural (beam) mass `Σ ρ A L` (kg).
    pub fn structural_mass(&self) -> f64 {
        self.elements.iter().map(|e| e.beam.mass()).sum()
    }

    /// Sum of the extra point masses (kg).
    pub fn point_mass_total(&self) -> f64 {
        self.masses.iter().map(|m| m.mass).sum()
    }

    /// Sum of the unsprung masses (kg).
    pub fn unsprung_mass_total(&self) -> f64 {
        self.wheels.iter().map(|w| w.mu).sum()
    }

    /// The motion of a point rigidly attached to named node `name` at offset `d` (m),
    /// as a [`PointLink`] over system DOFs (frame free DOF + `offset`):
    /// `u_p = u_n + θ_n × d = T(d) q_n`.
    pub fn point_link(
        &self,
        name: &str,
        d: &Vector3<f64>,
        offset: usize,
    ) -> Result<PointLink, FrameError> {
        let n = self.node(name)?;
        Ok(PointLink {
            dofs: std::array::from_fn(|i| self.dofs.node_dof(n, Dof::ALL[i]).map(|g| g + offset)),
            t: rigid_link(d),
        })
    }

    /// Assembles the frame's `K` (N/m …) and `M` (kg …) over its free DOFs.
    pub fn assemble(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.n_dofs();
        let mut k = DMatrix::zeros(n, n);
        let mut m = DMatrix::zeros(n, n);
        self.assemble_into(&mut k, &mut m, 0);
        (k, m)
    }

    /// Adds the frame's `K` and `M` into larger system matrices, frame free DOF `i`
    /// going to row/column `offset + i`. Allocates nothing.
    ///
    /// # Panics
    /// If the matrices are smaller than `offset + self.n_dofs()`.
    pub fn assemble_into(&self, k: &mut DMatrix<f64>, m: &mut DMatrix<f64>, offset: usize) {
        self.assemble_beams_into(k, m, offset);
        self.assemble_attachments_into(k, m, offset);
    }

    /// Adds only the beam elements' `K` and `M` (the frame's own structure).
    ///
    /// # Panics
    /// If the matrices are smaller than `offset + self.n_dofs()`.
    pub fn assemble_beams_into(&self, k: &mut DMatrix<f64>, m: &mut DMatrix<f64>, offset: usize) {
        let need = offset + self.n_dofs();
        assert!(k.nrows() >= need && k.ncols() >= need && m.nrows() >= need && m.ncols() >= need);
        let map = &self.dofs;
        for e in &self.elements {
            let ke = e.beam.global_stiffness();
            let me = e.beam.global_mass();
            let idx: [Option<usize>; 12] = std::array::from_fn(|a| {
                map.node_dof(e.nodes[a / 6], Dof::ALL[a % 6])
                    .map(|g| g + offset)
            });
            for a in 0..12 {
                let Some(ga) = idx[a] else { continue };
                for b in 0..12 {
                    let Some(gb) = idx[b] else { continue };
                    k[(ga, gb)] += ke[(a, b)];
                    m[(ga, gb)] += me[(a, b)];
                }
            }
        }
    }

    /// Adds only the attachments: point masses, ground springs, wheel stations.
    ///
    /// # Panics
    /// If the matrices are smaller than `offset + self.n_dofs()`.
    pub fn assemble_attachments_into(
        &self,
        k: &mut DMatrix<f64>,
        m: &mut DMatrix<f64>,
        offset: usize,
    ) {
        let need = offset + self.n_dofs();
        assert!(k.nrows() >= need && k.ncols() >= need && m.nrows() >= need && m.ncols() >= need);
        let map = &self.dofs;
        for pm in &self.masses {
            for (c, dof) in Dof::ALL.iter().enumerate() {
                let v = if c < 3 { pm.mass } else { pm.rotary[c - 3] };
                if let Some(g) = map.node_dof(pm.node, *dof) {
                    m[(g + offset, g + offset)] += v;
                }
            }
        }
        for s in &self.springs {
            if let Some(g) = map.node_dof(s.node, s.dof) {
                k[(g + offset, g + offset)] += s.k;
            }
        }
        for (w, wh) in self.wheels.iter().enumerate() {
            let gu = map.node_dof(wh.node, wh.dof).map(|g| g + offset);
            let gw = map.wheel_dof(w).map(|g| g + offset);
            if let Some(a) = gu {
                k[(a, a)] += wh.ks;
            }
            if let Some(b) = gw {
                k[(b, b)] += wh.ks + wh.kt;
                m[(b, b)] += wh.mu;
                if let Some(a) = gu {
                    k[(a, b)] -= wh.ks;
                    k[(b, a)] -= wh.ks;
                }
            }
        }
    }

    /// The frame's six rigid-body motions about the global origin (columns
    /// `ux, uy, uz, θx, θy, θz`) as an `n_total × 6` matrix, frame free DOF `i` at row
    /// `offset + i`; zero on wheels and on any other system DOF (held DOFs have no row).
    /// For [`super::reduction::RigidBodySplit`] of a floating (unsupported) frame.
    pub fn rigid_body_basis(&self, n_total: usize, offset: usize) -> DMatrix<f64> {
        let mut r = DMatrix::zeros(n_total, 6);
        for (i, node) in self.nodes.iter().enumerate() {
            let t = rigid_link(&node.position);
            for (c, d) in Dof::ALL.iter().enumerate() {
                let Some(g) = self.dofs.node_dof(i, *d) else {
                    continue;
                };
                for b in 0..6 {
                    r[(g + offset, b)] = if c < 3 {
                        t[(c, b)]
                    } else if b == c {
                        1.0
                    } else {
                        0.0
                    };
                }
            }
        }
        r
    }

    /// System DOF indices of the six DOFs of a named node (a reference for
    /// [`super::reduction::RigidBodySplit`]); `None` if any is held.
    pub fn node_dofs(&self, name: &str, offset: usize) -> Result<Option<[usize; 6]>, FrameError> {
        let n = self.node(name)?;
        let mut out = [0; 6];
        for (c, d) in Dof::ALL.iter().enumerate() {
            match self.dofs.node_dof(n, *d) {
                Some(g) => out[c] = g + offset,
                None => return Ok(None),
            }
        }
        Ok(Some(out))
    }

    /// Plain-data export of the mesh (for independent solvers).
    pub fn mesh_export(&self) -> MeshExport {
        let nn = self.nodes.len();
        MeshExport {
            nodes: self
                .nodes
                .iter()
                .map(|n| ExportNode {
                    name: n.name.clone(),
                    position: [n.position.x, n.position.y, n.position.z],
                })
                .collect(),
            elements: self
                .elements
                .iter()
                .map(|e| {
                    let r = e.beam.frame.rotation;
                    ExportElement {
                        nodes: e.nodes,
                        member: self.member_names[e.member].clone(),
                        area: e.beam.section.area,
                        iy: e.beam.section.iy,
                        iz: e.beam.section.iz,
                        j: e.beam.section.j,
                        ip: e.beam.section.ip,
                        youngs_modulus: e.beam.e,
                        shear_modulus: e.beam.g,
                        density: e.beam.rho,
                        local_y: [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                        local_z: [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
                    }
                })
                .collect(),
            held: (0..nn)
                .filter_map(|i| {
                    let dofs: Vec<Dof> = Dof::ALL
                        .iter()
                        .copied()
                        .filter(|&d| self.dofs.node_dof(i, d).is_none())
                        .collect();
                    (!dofs.is_empty()).then_some((i, dofs))
                })
                .collect(),
            wheels: self
                .wheels
                .iter()
                .map(|w| ExportWheel {
                    name: w.name.clone(),
                    node: w.node,
                    dof: w.dof,
                    suspension_stiffness: w.ks,
                    unsprung_mass: w.mu,
                    tyre_stiffness: w.kt,
                })
                .collect(),
            point_masses: self
                .masses
                .iter()
                .map(|m| (m.node, m.mass, m.rotary))
                .collect(),
            ground_springs: self.springs.iter().map(|g| (g.node, g.dof, g.k)).collect(),
        }
    }
}

/// A wheel station in [`MeshExport`] (node is a mesh node index).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportWheel {
    /// Name.
    pub name: String,
    /// Mesh node index.
    pub node: usize,
    /// Travel DOF.
    pub dof: Dof,
    /// k_s (N/m).
    pub suspension_stiffness: f64,
    /// m_u (kg).
    pub unsprung_mass: f64,
    /// k_t (N/m).
    pub tyre_stiffness: f64,
}

/// A mesh node in [`MeshExport`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportNode {
    /// Name.
    pub name: String,
    /// Position (m).
    pub position: [f64; 3],
}

/// A beam element in [`MeshExport`] (SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportElement {
    /// Node indices into [`MeshExport::nodes`].
    pub nodes: [usize; 2],
    /// Member name.
    pub member: String,
    /// A (m²).
    pub area: f64,
    /// Iy (m⁴).
    pub iy: f64,
    /// Iz (m⁴).
    pub iz: f64,
    /// J (m⁴).
    pub j: f64,
    /// Ip (m⁴).
    pub ip: f64,
    /// E (Pa).
    pub youngs_modulus: f64,
    /// G (Pa).
    pub shear_modulus: f64,
    /// ρ (kg/m³).
    pub density: f64,
    /// Local y (section depth) in global axes.
    pub local_y: [f64; 3],
    /// Local z in global axes (OpenSees' `vecxz`).
    pub local_z: [f64; 3],
}

/// The mesh as plain data: nodes, elements, held DOFs (`(node index, dofs)`), wheels,
/// point masses and ground springs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshExport {
    /// Mesh nodes.
    pub nodes: Vec<ExportNode>,
    /// Beam elements.
    pub elements: Vec<ExportElement>,
    /// Held DOFs per node.
    pub held: Vec<(usize, Vec<Dof>)>,
    /// Wheel stations.
    pub wheels: Vec<ExportWheel>,
    /// Point masses `(node, mass kg, rotary inertia kg·m² about x, y, z)`.
    pub point_masses: Vec<(usize, f64, [f64; 3])>,
    /// Ground springs `(node, dof, stiffness)`.
    pub ground_springs: Vec<(usize, Dof, f64)>,
}

/// The example ladder frame's section: rectangular hollow 100 mm tall (local y,
/// vertical) × 50 mm wide × 4 mm wall.
pub const EXAMPLE_SECTION: Section = Section::RectangularHollow {
    height: 0.100,
    width: 0.050,
    wall: 0.004,
};

/// Rail stations (m, z) of the example frame's named rail nodes.
pub const EXAMPLE_RAIL_Z: [f64; 10] = [-0.2, -0.3, -0.5, -1.2, -1.75, -2.0, -2.4, -2.6, -2.9, -3.0];
/// Cross-member stations (z, m).
pub const EXAMPLE_CROSS_Z: [f64; 5] = [-0.3, -1.2, -1.75, -2.4, -2.9];
/// Front / rear suspension stations (z, m).
pub const EXAMPLE_AXLE_Z: [f64; 2] = [-0.5, -2.6];
/// Front mount bracket node (on the z = −1.2 cross member at x = −0.05).
pub const EXAMPLE_FRONT_MOUNT_NODE: &str = "mount_front";
/// Mid mount bracket node (on the z = −1.75 cross member at x = −0.04).
pub const EXAMPLE_MID_MOUNT_NODE: &str = "mount_mid";
/// Rear mount bracket nodes (rails at z = −2.0; left x = +0.4, right x = −0.4).
pub const EXAMPLE_REAR_MOUNT_NODES: [&str; 2] = ["L_z-2.00", "R_z-2.00"];
/// Suspension nodes: front left, front right, rear left, rear right.
pub const EXAMPLE_SUSPENSION_NODES: [&str; 4] = ["L_z-0.50", "R_z-0.50", "L_z-2.60", "R_z-2.60"];
/// Tyre vertical rate assumed for the example (N/m): the thesis gives none; 200 N/mm
/// is a typical passenger/light-truck value.
pub const EXAMPLE_TYRE_STIFFNESS: f64 = 200e3;

/// Name of the example's rail node: side `'L'` (x = +0.40) or `'R'` (x = −0.40) at `z`.
pub fn example_rail_node(side: char, z: f64) -> String {
    format!("{side}_z{z:.2}")
}

/// The example ladder frame (issue text): steel, rails at x = ±0.40, y = 0.20 from
/// z = −0.2 to −3.0, five cross members at z = −0.3, −1.2, −1.75, −2.4, −2.9 sharing
/// nodes with the rails, every member [`EXAMPLE_SECTION`] with its depth vertical,
/// elements ≤ 0.1 m; bracket nodes [`EXAMPLE_FRONT_MOUNT_NODE`], [`EXAMPLE_MID_MOUNT_NODE`],
/// [`EXAMPLE_REAR_MOUNT_NODES`], suspension nodes [`EXAMPLE_SUSPENSION_NODES`].
/// Free–free (no suspension, no supports).
pub fn example_ladder_frame() -> FrameSpec {
    let y = 0.20;
    let mut nodes = Vec::new();
    for (side, x) in [('L', 0.40), ('R', -0.40)] {
        for &z in &EXAMPLE_RAIL_Z {
            nodes.push(Node {
                name: example_rail_node(side, z),
                position: [x, y, z],
            });
        }
    }
    nodes.push(Node {
        name: EXAMPLE_FRONT_MOUNT_NODE.into(),
        position: [-0.05, y, -1.2],
    });
    nodes.push(Node {
        name: EXAMPLE_MID_MOUNT_NODE.into(),
        position: [-0.04, y, -1.75],
    });
    let member = |name: String, start: String, end: String| Member {
        name,
        start,
        end,
        section: EXAMPLE_SECTION,
        material: Material::steel(),
        up: [0.0, 1.0, 0.0],
        torsional_mass: TorsionalMass::PolarMoment,
        theory: BeamTheory::EulerBernoulli,
    };
    let mut members = Vec::new();
    for side in ['L', 'R'] {
        for w in EXAMPLE_RAIL_Z.windows(2) {
            members.push(member(
                format!("rail_{side}_{:.2}_{:.2}", w[0], w[1]),
                example_rail_node(side, w[0]),
                example_rail_node(side, w[1]),
            ));
        }
    }
    for &z in &EXAMPLE_CROSS_Z {
        let (l, r) = (example_rail_node('L', z), example_rail_node('R', z));
        let mid = if z == -1.2 {
            Some(EXAMPLE_FRONT_MOUNT_NODE)
        } else if z == -1.75 {
            Some(EXAMPLE_MID_MOUNT_NODE)
        } else {
            None
        };
        match mid {
            Some(mnode) => {
                members.push(member(format!("cross_{z:.2}_L"), l, mnode.into()));
                members.push(member(format!("cross_{z:.2}_R"), mnode.into(), r));
            }
            None => members.push(member(format!("cross_{z:.2}"), l, r)),
        }
    }
    FrameSpec {
        nodes,
        members,
        max_element_length: 0.1,
        point_masses: vec![],
        ground_springs: vec![],
        wheels: vec![],
        supports: vec![],
    }
}

/// The example frame on its suspension (thesis chapter 6): vertical suspension springs
/// 25 N/mm front, 30 N/mm rear, wheel masses 12 kg front, 25 kg rear, tyres
/// [`EXAMPLE_TYRE_STIFFNESS`]. Wheel stations `FL, FR, RL, RR`. The frame stays free in
/// x, z and yaw (vertical springs only), so its K is singular.
pub fn example_ladder_frame_with_suspension() -> FrameSpec {
    let mut spec = example_ladder_frame();
    let data = [
        ("FL", EXAMPLE_SUSPENSION_NODES[0], 25e3, 12.0),
        ("FR", EXAMPLE_SUSPENSION_NODES[1], 25e3, 12.0),
        ("RL", EXAMPLE_SUSPENSION_NODES[2], 30e3, 25.0),
        ("RR", EXAMPLE_SUSPENSION_NODES[3], 30e3, 25.0),
    ];
    spec.wheels = data
        .iter()
        .map(|&(name, node, ks, mu)| WheelStation {
            name: name.into(),
            node: node.into(),
            dof: Dof::Uy,
            suspension_stiffness: ks,
            unsprung_mass: mu,
            tyre_stiffness: EXAMPLE_TYRE_STIFFNESS,
        })
        .collect();
    spec
}

/// The example frame held in x, y, z at its four suspension nodes.
pub fn example_ladder_frame_held_at_suspension() -> FrameSpec {
    let mut spec = example_ladder_frame();
    spec.supports = EXAMPLE_SUSPENSION_NODES
        .iter()
        .map(|n| Support {
            node: (*n).into(),
            dofs: Dof::TRANSLATIONS.to_vec(),
        })
        .collect();
    spec
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
