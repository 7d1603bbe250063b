//! Why a frame is invalid (typed errors of [`super::FrameSpec::build`]).

use thiserror::Error;

use crate::vehicle::beam::BeamError;
use crate::vehicle::section::SectionError;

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
    /// The mesh would exceed [`super::mesh::MAX_MESH_NODES`] nodes.
    #[error("{by}: the mesh would have {nodes} nodes, more than the limit of {limit} (6 DOFs each, in dense stage matrices); use a larger `vehicle.max_element_length` or fewer nodes")]
    TooManyNodes {
        /// What adds the nodes (a member, or the named nodes).
        by: String,
        /// Nodes the mesh would have (at least).
        nodes: u64,
        /// The limit.
        limit: usize,
    },
    /// The frame has no members.
    #[error("frame has no members")]
    NoMembers,
}
