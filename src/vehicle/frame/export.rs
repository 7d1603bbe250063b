//! The mesh as plain data ([`MeshExport`], SI) for independent solvers (e.g. OpenSees).

use serde::{Deserialize, Serialize};

use super::{Dof, FrameModel};

impl FrameModel {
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
                .map(|m| ExportPointMass {
                    node: m.node,
                    mass: m.mass,
                    inertia: m.inertia.into(),
                    offset: m.offset.into(),
                })
                .collect(),
            ground_springs: self.springs.iter().map(|g| (g.node, g.dof, g.k)).collect(),
        }
    }
}

/// A point mass in [`MeshExport`] (SI; node is a mesh node index).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportPointMass {
    /// Mesh node index.
    pub node: usize,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about the mass's centre, kg·m², global axes (the tensor's entries:
    /// off-diagonals `−∫xy dm` …), column-major as nalgebra stores it (symmetric).
    pub inertia: [[f64; 3]; 3],
    /// The mass's centre from the node, m.
    pub offset: [f64; 3],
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
    /// Point masses.
    pub point_masses: Vec<ExportPointMass>,
    /// Ground springs `(node, dof, stiffness)`.
    pub ground_springs: Vec<(usize, Dof, f64)>,
}
