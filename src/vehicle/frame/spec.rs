//! The frame as plain data (serde-friendly): named nodes, members (section, material,
//! orientation, beam theory), point masses, ground springs, wheel stations, supports.
//! SI units, global axes as in [`super`]. [`FrameSpec::build`] ([`super::mesh`])
//! validates and meshes it.

use serde::{Deserialize, Serialize};

use super::FrameError;
use crate::vehicle::beam::{BeamTheory, TorsionalMass};
use crate::vehicle::section::Section;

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

    /// Checks E > 0, −1 < ν < 0.5, ρ ≥ 0 (finite) for member `member`.
    pub(super) fn check(&self, member: &str) -> Result<(), FrameError> {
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

/// Extra mass at a node: a rigid body of mass `m` (kg) whose centre sits at `offset`
/// (m, global axes) from the node, rigidly attached to it, with the inertia tensor `J`
/// about its own centre (kg·m², global axes: diagonal `rotary_inertia`, off-diagonal
/// entries `products` = `[J_xy, J_xz, J_yz]`, the tensor's entries, i.e. `−∫xy dm` …).
/// Its kinetic energy `½ m |u_n + θ_n × d|² + ½ θ_nᵀ J θ_n` gives the node's 6 × 6 mass
/// `T(d)ᵀ m T(d) + blockdiag(0, J)`, `T(d) = [I | −[d]×]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMass {
    /// Node name.
    pub node: String,
    /// Mass (kg).
    pub mass: f64,
    /// Moments of inertia about global x, y, z at the mass's centre (kg·m²).
    #[serde(default)]
    pub rotary_inertia: [f64; 3],
    /// Off-diagonal entries of the inertia tensor `[J_xy, J_xz, J_yz]` (kg·m²; the
    /// tensor's own entries, `−∫xy dm` …), default zero.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub products: [f64; 3],
    /// Offset of the mass's centre from the node (m, global axes), default zero.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub offset: [f64; 3],
}

fn is_zero3(v: &[f64; 3]) -> bool {
    v.iter().all(|&x| x == 0.0)
}

impl PointMass {
    /// The inertia tensor `J` about the mass's centre (kg·m², global axes).
    pub fn inertia(&self) -> nalgebra::Matrix3<f64> {
        let [a, b, c] = self.rotary_inertia;
        let [xy, xz, yz] = self.products;
        nalgebra::Matrix3::new(a, xy, xz, xy, b, yz, xz, yz, c)
    }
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
