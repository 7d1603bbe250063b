//! The solver-neutral FE description that both writers render ([`FeDeck`]): numbered
//! nodes, the rigid powertrain, the mounts, and (for the complete vehicle) the frame's
//! beam elements, rigid brackets, suspension corners and held DOFs. SI units, the
//! problem's vehicle axes; node ids are 1-based and assigned in this order: the CG, the
//! engine-side point of each mount, the frame-side (or ground) point of each mount, the
//! frame's mesh nodes (named nodes, then member-interior nodes), per corner its unsprung
//! mass and the ground under its tyre.
//!
//! The frame is stage 4 of `mountopt vehicle` ([`crate::vehicle::coupled::stage_frame`])
//! of the file's variant; every number comes from the meshed [`FrameModel`] (element
//! axes, section properties, E, G, ρ), so the decks and mountopt cannot drift apart.

use crate::model::Problem;
use crate::vehicle::beam::{BeamTheory, TorsionalMass};
use crate::vehicle::coupled::stage_frame;
use crate::vehicle::frame::{Dof, FrameModel, Material};
use crate::vehicle::section::{Section, SectionProperties};
use crate::vehicle::spec::VehicleModel;
use nalgebra::{Matrix3, Vector3};

/// One node: 1-based id, position (m), a label for comments.
#[derive(Debug, Clone, PartialEq)]
pub struct FeNode {
    /// 1-based id.
    pub id: usize,
    /// Position, m, vehicle axes.
    pub position: Vector3<f64>,
    /// What the node is.
    pub label: String,
}

/// The rigid powertrain.
#[derive(Debug, Clone, PartialEq)]
pub struct FeBody {
    /// Node at the CG (the reference node).
    pub cg_node: usize,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about the CG in vehicle axes, kg·m² (the entries of `J`:
    /// off-diagonals are `−∫xy dm` …).
    pub inertia: Matrix3<f64>,
}

/// One mount: three springs along its local axes between two coincident nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct FeMount {
    /// Mount name.
    pub name: String,
    /// Engine-side node (rigid with the powertrain).
    pub engine_node: usize,
    /// Frame-side node (grounded, or rigid with the attachment node).
    pub frame_node: usize,
    /// Local axes u, v, w as columns, vehicle axes.
    pub axes: Matrix3<f64>,
    /// Static rates along u, v, w, N/m.
    pub rates: Vector3<f64>,
}

/// One beam element of the frame (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct FeBeam {
    /// End nodes (ids).
    pub nodes: [usize; 2],
    /// Index of its member in [`FeFrame::members`].
    pub member: usize,
    /// Element axes: rows e1 (along), e2 (section depth, "up"), e3 = e1 × e2.
    pub rotation: Matrix3<f64>,
    /// Length, m.
    pub length: f64,
}

/// One member: its section and material (shared by its elements).
#[derive(Debug, Clone, PartialEq)]
pub struct FeMember {
    /// Member name.
    pub name: String,
    /// The section as given (SI dimensions), for formats that take the shape.
    pub section: Section,
    /// Its properties (A, Iy = ∫z² dA, Iz = ∫y² dA, J, Ip, shear areas).
    pub properties: SectionProperties,
    /// Material (E, ν, ρ); G = E / (2 (1 + ν)).
    pub material: Material,
    /// Beam theory of the member in mountopt.
    pub theory: BeamTheory,
    /// Torsional mass per length in mountopt: ρ·Ip or ρ·J.
    pub torsional_mass: TorsionalMass,
}

impl FeMember {
    /// The torsional mass moment per unit length mountopt uses, kg·m.
    pub fn torsional_inertia_per_length(&self) -> f64 {
        let i = match self.torsional_mass {
            TorsionalMass::PolarMoment => self.properties.ip,
            TorsionalMass::TorsionConstant => self.properties.j,
        };
        self.material.density * i
    }
}

/// A rigid link: `dependent` moves with `independent` (all six DOFs of the pair:
/// `u_d = u_i + θ_i × (x_d − x_i)`).
#[derive(Debug, Clone, PartialEq)]
pub struct FeBracket {
    /// The frame node (independent).
    pub node: usize,
    /// The mount's frame-side node (dependent).
    pub dependent: usize,
}

/// A suspension corner of stage 4.
#[derive(Debug, Clone, PartialEq)]
pub struct FeCorner {
    /// Corner name.
    pub name: String,
    /// Frame node carrying the suspension.
    pub node: usize,
    /// Travel direction (a translation).
    pub dof: Dof,
    /// Suspension rate, N/m.
    pub spring_rate: f64,
    /// Unsprung-mass node (free along `dof` only).
    pub unsprung_node: usize,
    /// Unsprung mass, kg.
    pub unsprung_mass: f64,
    /// Tyre rate to ground, N/m.
    pub tyre_rate: f64,
    /// Ground node under the tyre (held), for formats without grounded springs.
    pub ground_node: usize,
}

/// A lumped mass on a frame node: a rigid body whose centre is `offset` from the node.
#[derive(Debug, Clone, PartialEq)]
pub struct FePointMass {
    /// Node id.
    pub node: usize,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about the mass's centre, kg·m², vehicle axes (the tensor's
    /// entries: off-diagonals `−∫xy dm` …).
    pub inertia: Matrix3<f64>,
    /// The mass's centre from the node, m.
    pub offset: Vector3<f64>,
}

/// The frame part of a complete-vehicle deck.
#[derive(Debug, Clone, PartialEq)]
pub struct FeFrame {
    /// Members (section, material).
    pub members: Vec<FeMember>,
    /// Beam elements.
    pub beams: Vec<FeBeam>,
    /// Mount brackets.
    pub brackets: Vec<FeBracket>,
    /// Suspension corners.
    pub corners: Vec<FeCorner>,
    /// Held DOFs of frame nodes `(node id, dofs)`.
    pub held: Vec<(usize, Vec<Dof>)>,
    /// Point masses (`[[vehicle.mass]]` and any frame point mass).
    pub point_masses: Vec<FePointMass>,
    /// Springs to ground `(node id, dof, stiffness, ground node id)`.
    pub ground_springs: Vec<(usize, Dof, f64, usize)>,
}

impl FeFrame {
    /// The held ground nodes (under the tyres and the ground springs).
    pub fn ground_nodes(&self) -> Vec<usize> {
        let mut g: Vec<usize> = self.corners.iter().map(|c| c.ground_node).collect();
        g.extend(self.ground_springs.iter().map(|s| s.3));
        g
    }
}

/// The whole deck in solver-neutral form.
#[derive(Debug, Clone, PartialEq)]
pub struct FeDeck {
    /// Every node, by id (`nodes[id − 1]`).
    pub nodes: Vec<FeNode>,
    /// The powertrain.
    pub body: FeBody,
    /// The mounts, in file order.
    pub mounts: Vec<FeMount>,
    /// The frame (complete vehicle only); without it the mounts' frame-side nodes are
    /// grounded.
    pub frame: Option<FeFrame>,
}

impl FeDeck {
    fn push(&mut self, position: Vector3<f64>, label: String) -> usize {
        let id = self.nodes.len() + 1;
        self.nodes.push(FeNode {
            id,
            position,
            label,
        });
        id
    }

    /// The powertrain and its mounts (the frame side not yet placed: grounded).
    fn base(problem: &Problem) -> FeDeck {
        let pt = &problem.powertrain;
        let mut deck = FeDeck {
            nodes: vec![],
            body: FeBody {
                cg_node: 1,
                mass: pt.mass,
                inertia: pt.inertia,
            },
            mounts: vec![],
            frame: None,
        };
        deck.push(pt.cg, "powertrain CG".into());
        let n = problem.layout.mounts.len();
        for m in &problem.layout.mounts {
            deck.push(m.position, format!("mount {:?}, engine side", m.name));
        }
        for (i, m) in problem.layout.mounts.iter().enumerate() {
            let frame_node = deck.push(m.position, format!("mount {:?}, frame side", m.name));
            deck.mounts.push(FeMount {
                name: m.name.clone(),
                engine_node: 2 + i,
                frame_node,
                axes: m.axes,
                rates: m.rate.static_rates(),
            });
        }
        debug_assert_eq!(deck.nodes.len(), 1 + 2 * n);
        deck
    }

    /// The 6-DOF deck: the powertrain on its mounts, the frame sides grounded.
    pub fn powertrain(problem: &Problem) -> FeDeck {
        FeDeck::base(problem)
    }

    /// Stage 4 of the complete vehicle (the file's frame variant).
    pub fn vehicle(
        problem: &Problem,
        vehicle: &VehicleModel,
    ) -> Result<FeDeck, super::ExportError> {
        let spec = stage_frame(vehicle, 4, vehicle.variant)?;
        let model: FrameModel = spec.build()?;
        let mut deck = FeDeck::base(problem);
        let first = deck.nodes.len() + 1;
        for n in &model.nodes {
            deck.push(n.position, format!("frame node {:?}", n.name));
        }
        let id_of = |mesh: usize| first + mesh;
        let members = spec
            .members
            .iter()
            .zip(&member_properties(&model))
            .map(|(m, p)| FeMember {
                name: m.name.clone(),
                section: m.section,
                properties: *p,
                material: m.material,
                theory: m.theory,
                torsional_mass: m.torsional_mass,
            })
            .collect();
        let beams = model
            .elements
            .iter()
            .map(|e| FeBeam {
                nodes: [id_of(e.nodes[0]), id_of(e.nodes[1])],
                member: e.member,
                rotation: e.beam.frame.rotation,
                length: e.beam.frame.length,
            })
            .collect();
        let mut brackets = Vec::new();
        for (i, node) in vehicle.attachments.iter().enumerate() {
            brackets.push(FeBracket {
                node: id_of(model.node(node)?),
                dependent: deck.mounts[i].frame_node,
            });
        }
        let export = model.mesh_export();
        let mut corners = Vec::new();
        for w in &export.wheels {
            let node = id_of(w.node);
            let at = deck.nodes[node - 1].position;
            let unsprung_node = deck.push(at, format!("unsprung mass {:?}", w.name));
            let ground_node = deck.push(at, format!("ground under tyre {:?}", w.name));
            corners.push(FeCorner {
                name: w.name.clone(),
                node,
                dof: w.dof,
                spring_rate: w.suspension_stiffness,
                unsprung_node,
                unsprung_mass: w.unsprung_mass,
                tyre_rate: w.tyre_stiffness,
                ground_node,
            });
        }
        let mut ground_springs = Vec::new();
        for &(n, d, k) in &export.ground_springs {
            let at = deck.nodes[id_of(n) - 1].position;
            let g = deck.push(at, "ground under a ground spring".into());
            ground_springs.push((id_of(n), d, k, g));
        }
        deck.frame = Some(FeFrame {
            members,
            beams,
            brackets,
            corners,
            held: export
                .held
                .iter()
                .map(|(n, d)| (id_of(*n), d.clone()))
                .collect(),
            point_masses: export
                .point_masses
                .iter()
                .map(|p| FePointMass {
                    node: id_of(p.node),
                    mass: p.mass,
                    inertia: Matrix3::from(p.inertia),
                    offset: Vector3::from(p.offset),
                })
                .collect(),
            ground_springs,
        });
        Ok(deck)
    }

    /// The position of node `id`, m.
    pub fn position(&self, id: usize) -> Vector3<f64> {
        self.nodes[id - 1].position
    }
}

/// The section properties of each member of `model` (from its first element), member
/// order (the mesher gives every member at least one element).
fn member_properties(model: &FrameModel) -> Vec<SectionProperties> {
    let mut out: Vec<Option<SectionProperties>> = vec![None; model.member_names().len()];
    for e in &model.elements {
        out[e.member].get_or_insert(e.beam.section);
    }
    out.into_iter()
        .map(|p| p.expect("every member has at least one element"))
        .collect()
}

/// Nastran/CalculiX component number of a DOF (1–6).
pub fn dof_number(d: Dof) -> usize {
    d.index() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_deck_numbers_nodes_in_order() {
        let p = crate::problem::load(std::path::Path::new("problems/thesis.toml")).unwrap();
        let d = FeDeck::powertrain(&p);
        assert_eq!(d.nodes.len(), 9);
        for (i, n) in d.nodes.iter().enumerate() {
            assert_eq!(n.id, i + 1);
        }
        assert_eq!(d.mounts[3].engine_node, 5);
        assert_eq!(d.mounts[3].frame_node, 9);
        assert_eq!(d.position(5), d.position(9));
    }

    #[test]
    fn vehicle_deck_has_the_stage4_mesh() {
        let p = crate::problem::load(std::path::Path::new("problems/vehicle.toml")).unwrap();
        let v = p.vehicle.as_ref().unwrap();
        let d = FeDeck::vehicle(&p, v).unwrap();
        let model = stage_frame(v, 4, v.variant).unwrap().build().unwrap();
        let f = d.frame.as_ref().unwrap();
        assert_eq!(f.beams.len(), model.elements.len());
        assert_eq!(f.corners.len(), 4);
        assert_eq!(d.nodes.len(), 9 + model.nodes.len() + 8);
        // Corner nodes held in x and z (stage 4).
        assert_eq!(f.held.len(), 4);
        let mass: f64 = f
            .beams
            .iter()
            .map(|b| {
                let m = &f.members[b.member];
                m.material.density * m.properties.area * b.length
            })
            .sum();
        assert!((mass - model.structural_mass()).abs() < 1e-9 * mass);
    }
}
