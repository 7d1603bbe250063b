//! The mesher: [`FrameSpec::build`] validates the spec and meshes it into a
//! [`FrameModel`]. Each member between two named nodes is split into
//! `n = ⌈L / max_element_length⌉` equal beam elements (interior nodes `"{member}#{k}"`);
//! the members must join all nodes into one structure; held DOFs are numbered out
//! ([`DofMap`]: full numbering `6 i + d`, then one DOF per wheel station).

use std::collections::{HashMap, HashSet};

use std::ops::AddAssign;

use nalgebra::Vector3;

use super::{Dof, FrameError, FrameModel, FrameSpec, Member, PointMass, Support, WheelStation};
use super::{GroundSpring, Node};
use crate::vehicle::beam::{local_frame, BeamElement, BeamTheory};
use crate::vehicle::section::{SectionError, SectionProperties};

/// Largest number of mesh nodes (named and interior): 1000. Every stage is assembled
/// and may be solved densely, `n = 6·nodes + …` DOFs, `8·n²` bytes per matrix: 1000
/// nodes are about 290 MB per matrix. The shipped frame has about 100.
pub const MAX_MESH_NODES: usize = 1000;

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
    pub(super) free: Vec<Option<usize>>,
    pub(super) n_nodes: usize,
    pub(super) n_free: usize,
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

/// A ground spring on a mesh node DOF.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct NodeSpring {
    pub(super) node: usize,
    pub(super) dof: Dof,
    pub(super) k: f64,
}

/// A point mass on a mesh node: mass (kg), inertia tensor about its centre (kg·m²),
/// the centre's offset from the node (m) and the node's resulting 6 × 6 mass
/// `T(d)ᵀ m T(d) + blockdiag(0, J)` ([`PointMass`]).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct NodeMass {
    pub(super) node: usize,
    pub(super) mass: f64,
    pub(super) inertia: nalgebra::Matrix3<f64>,
    pub(super) offset: Vector3<f64>,
    pub(super) matrix: nalgebra::Matrix6<f64>,
}

/// A wheel station on a mesh node DOF (rates N/m, mass kg).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Wheel {
    pub(super) name: String,
    pub(super) node: usize,
    pub(super) dof: Dof,
    pub(super) ks: f64,
    pub(super) mu: f64,
    pub(super) kt: f64,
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

/// Named nodes by mesh index, for the spec's references.
struct NodeIndex(HashMap<String, usize>);

impl NodeIndex {
    fn lookup(&self, by: String, name: &str) -> Result<usize, FrameError> {
        self.0
            .get(name)
            .copied()
            .ok_or_else(|| FrameError::UnknownNode {
                by,
                node: name.to_string(),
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
        let (mut nodes, index) = named_nodes(&self.nodes)?;
        let mut names = HashSet::new();
        let mut elements = Vec::new();
        let mut member_names = Vec::new();
        for (mi, mem) in self.members.iter().enumerate() {
            if !names.insert(mem.name.clone()) {
                return Err(FrameError::DuplicateName(mem.name.clone()));
            }
            member_names.push(mem.name.clone());
            let by = format!("member {:?}", mem.name);
            let a = index.lookup(by.clone(), &mem.start)?;
            let b = index.lookup(by, &mem.end)?;
            let ends = [a, b];
            mesh_member(
                mem,
                mi,
                ends,
                self.max_element_length,
                &mut nodes,
                &mut elements,
            )?;
        }
        check_connected(&nodes, &elements)?;
        let masses = point_masses(&self.point_masses, &index)?;
        let springs = ground_springs(&self.ground_springs, &index)?;
        let wheels = wheel_stations(&self.wheels, &index, &mut names)?;
        let dofs = dof_map(&self.supports, &index, nodes.len(), wheels.len())?;
        Ok(FrameModel {
            dofs,
            nodes,
            elements,
            node_index: index.0,
            masses,
            springs,
            wheels,
            member_names,
        })
    }
}

/// The named nodes (mesh nodes `0..n`, spec order) and their index by name.
fn named_nodes(spec: &[Node]) -> Result<(Vec<MeshNode>, NodeIndex), FrameError> {
    let mut node_index = HashMap::new();
    let mut nodes = Vec::new();
    if spec.len() > MAX_MESH_NODES {
        return Err(FrameError::TooManyNodes {
            by: "the named nodes".into(),
            nodes: spec.len() as u64,
            limit: MAX_MESH_NODES,
        });
    }
    for n in spec {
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
    Ok((nodes, NodeIndex(node_index)))
}

/// A member's section properties, checked for the member's beam theory (Timoshenko
/// needs both shear areas).
fn member_section(mem: &Member) -> Result<SectionProperties, FrameError> {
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
    Ok(section)
}

/// Validates member `mi` (between mesh nodes `ends`) and appends its
/// `⌈L / h⌉` elements and their interior nodes.
fn mesh_member(
    mem: &Member,
    mi: usize,
    [a, b]: [usize; 2],
    max_element_length: f64,
    nodes: &mut Vec<MeshNode>,
    elements: &mut Vec<MeshElement>,
) -> Result<(), FrameError> {
    let (xa, xb) = (nodes[a].position, nodes[b].position);
    let length = (xb - xa).norm();
    if length.is_nan() || length <= 1e-9 {
        return Err(FrameError::ZeroLengthMember(mem.name.clone()));
    }
    let section = member_section(mem)?;
    mem.material.check(&mem.name)?;
    let up = Vector3::from(mem.up);
    let orientation = |source| FrameError::Orientation {
        member: mem.name.clone(),
        source,
    };
    // validate orientation once on the whole member
    local_frame(&xa, &xb, &up).map_err(orientation)?;
    // ⌈L/h⌉ with a tolerance so that 0.7/0.1 gives 7, not 8
    let nseg = ((length / max_element_length) - 1e-9).ceil().max(1.0);
    // Checked before anything is allocated: the count may be astronomically large.
    let total = nodes.len() as f64 + nseg - 1.0;
    if total.is_nan() || total > MAX_MESH_NODES as f64 {
        return Err(FrameError::TooManyNodes {
            by: format!(
                "member {:?} ({length:.4} m in elements of at most {max_element_length} m)",
                mem.name
            ),
            nodes: if total.is_finite() {
                total as u64
            } else {
                u64::MAX
            },
            limit: MAX_MESH_NODES,
        });
    }
    let nseg = nseg as usize;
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
        let frame =
            local_frame(&nodes[w[0]].position, &nodes[w[1]].position, &up).map_err(orientation)?;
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
    Ok(())
}

/// Connectivity over all mesh nodes (every named node must be on a member): union–find
/// over the elements.
fn check_connected(nodes: &[MeshNode], elements: &[MeshElement]) -> Result<(), FrameError> {
    let mut parent: Vec<usize> = (0..nodes.len()).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for e in elements {
        let (ra, rb) = (find(&mut parent, e.nodes[0]), find(&mut parent, e.nodes[1]));
        parent[ra] = rb;
    }
    let root0 = find(&mut parent, 0);
    let mut roots = HashSet::new();
    let mut example = None;
    for i in 0..nodes.len() {
        let r = find(&mut parent, i);
        roots.insert(r);
        if r != root0 && example.is_none() {
            example = Some(i);
        }
    }
    match example {
        Some(i) => Err(FrameError::NotConnected {
            components: roots.len(),
            first: nodes[0].name.clone(),
            example: nodes[i].name.clone(),
        }),
        None => Ok(()),
    }
}

/// The `[[point_masses]]`: mass and rotary inertia non-negative.
fn point_masses(spec: &[PointMass], index: &NodeIndex) -> Result<Vec<NodeMass>, FrameError> {
    let mut masses = Vec::new();
    for pm in spec {
        let node = index.lookup(format!("point mass at {:?}", pm.node), &pm.node)?;
        check_value(format!("point mass at {:?}", pm.node), pm.mass, false)?;
        for (c, &j) in pm.rotary_inertia.iter().enumerate() {
            check_value(format!("rotary_inertia[{c}] at {:?}", pm.node), j, false)?;
        }
        for (c, &v) in pm.products.iter().chain(&pm.offset).enumerate() {
            if !v.is_finite() {
                let what = if c < 3 { "products" } else { "offset" };
                return Err(FrameError::BadValue {
                    what: format!("{what}[{}] at {:?}", c % 3, pm.node),
                    value: v,
                    rule: "finite",
                });
            }
        }
        let inertia = pm.inertia();
        // A tensor that is not positive semi-definite has negative kinetic energy.
        let smallest = inertia.symmetric_eigenvalues().min();
        if smallest < -1e-12 * inertia.abs().max() {
            return Err(FrameError::BadValue {
                what: format!("inertia tensor at {:?} (smallest eigenvalue)", pm.node),
                value: smallest,
                rule: "non-negative",
            });
        }
        let offset = Vector3::from(pm.offset);
        let t = super::rigid_link(&offset);
        let mut matrix = t.transpose() * t * pm.mass;
        matrix.fixed_view_mut::<3, 3>(3, 3).add_assign(&inertia);
        masses.push(NodeMass {
            node,
            mass: pm.mass,
            inertia,
            offset,
            matrix,
        });
    }
    Ok(masses)
}

/// The `[[ground_springs]]`: stiffness non-negative.
fn ground_springs(spec: &[GroundSpring], index: &NodeIndex) -> Result<Vec<NodeSpring>, FrameError> {
    let mut springs = Vec::new();
    for gs in spec {
        let node = index.lookup(format!("ground spring at {:?}", gs.node), &gs.node)?;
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
    Ok(springs)
}

/// The `[[wheels]]`: names unique among members and wheels, `k_s, m_u > 0`, `k_t ≥ 0`.
fn wheel_stations(
    spec: &[WheelStation],
    index: &NodeIndex,
    names: &mut HashSet<String>,
) -> Result<Vec<Wheel>, FrameError> {
    let mut wheels = Vec::new();
    for w in spec {
        if !names.insert(w.name.clone()) {
            return Err(FrameError::DuplicateName(w.name.clone()));
        }
        let node = index.lookup(format!("wheel {:?}", w.name), &w.node)?;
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
    Ok(wheels)
}

/// Numbers the free DOFs: full DOFs `6 i + d` for `n_nodes` mesh nodes, then one per
/// wheel; the `[[supports]]`' DOFs are held (dropped), the order kept.
fn dof_map(
    supports: &[Support],
    index: &NodeIndex,
    n_nodes: usize,
    n_wheels: usize,
) -> Result<DofMap, FrameError> {
    let n_full = 6 * n_nodes + n_wheels;
    let mut held = vec![false; n_full];
    for s in supports {
        let node = index.lookup(format!("support at {:?}", s.node), &s.node)?;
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
    Ok(DofMap {
        free,
        n_nodes,
        n_free,
    })
}
