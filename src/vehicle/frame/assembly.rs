//! The meshed frame ([`FrameModel`]): lookups by name, DOF labels, masses, and the
//! assembly `K = Σ_e Aₑᵀ Kₑ Aₑ`, `M = Σ_e Aₑᵀ Mₑ Aₑ` over the free DOFs (plus point
//! masses, ground springs and wheel stations), into its own matrices or at an offset
//! in larger system matrices (allocation-free).

use std::collections::HashMap;

use nalgebra::{DMatrix, Vector3};

use super::link::{rigid_link, PointLink};
use super::mesh::{DofMap, MeshElement, MeshNode, NodeMass, NodeSpring, Wheel};
use super::{Dof, FrameError};

/// A validated, meshed frame ready for assembly.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameModel {
    /// Mesh nodes (named nodes first, in spec order).
    pub nodes: Vec<MeshNode>,
    /// Beam elements.
    pub elements: Vec<MeshElement>,
    /// DOF map.
    pub dofs: DofMap,
    pub(super) node_index: HashMap<String, usize>,
    pub(super) masses: Vec<NodeMass>,
    pub(super) springs: Vec<NodeSpring>,
    pub(super) wheels: Vec<Wheel>,
    pub(super) member_names: Vec<String>,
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
            for (a, da) in Dof::ALL.iter().enumerate() {
                let Some(ga) = map.node_dof(pm.node, *da) else {
                    continue;
                };
                for (b, db) in Dof::ALL.iter().enumerate() {
                    if let Some(gb) = map.node_dof(pm.node, *db) {
                        m[(ga + offset, gb + offset)] += pm.matrix[(a, b)];
                    }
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
}
