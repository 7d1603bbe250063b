//! The validated `[vehicle]` section in SI: frame, mount attachments, suspension corners,
//! transmissibility settings ([`VehicleModel::from_spec`], at load).
//!
//! Conversion (file → SI): lengths × `units.length_to_si()` (positions, section
//! dimensions; section areas × its square, second moments × its fourth power), rates ×
//! `units.stiffness_to_si()`, masses × `units.mass_to_si()`, E = `youngs_modulus_gpa`·10⁹ Pa.
//! The rigid variant multiplies every member's E by `rigid_factor` (default 10⁴) and keeps
//! ρ, ν and the geometry, so the frame mass is unchanged.
//!
//! A mount's frame side is a rigid bracket from its attachment node `n` to the mount's
//! elastic centre `p`: `u_p = u_n + θ_n × (p − x_n)` (exact small-rotation rigid link).

use super::beam::{BeamTheory, TorsionalMass};
use super::frame::{Dof, FrameError, FrameModel, FrameSpec, Material, Member, Node, PointMass};
use super::section::Section;
use crate::error::FieldError;
use crate::model::{Mount, Problem};
use crate::problem::raw::ProductsOfInertia;
use crate::problem::raw_vehicle::{
    AxisName, BeamTheorySpec, FrameVariant, MaterialSpec, SectionSpec, TorsionalMassSpec,
    TransmissibilitySpec, VehicleSpec,
};
use crate::problem::validate::{
    in_range, within, MAX_INERTIA_KG_M2, MAX_MASS_KG, MAX_POSITION_M, MAX_RATE_N_PER_M, MIN_MASS_KG,
};
use nalgebra::Vector3;
use thiserror::Error;

/// Why a vehicle cannot be built or solved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VehicleError {
    /// The problem has no `[vehicle]` section.
    #[error("the problem file has no [vehicle] section")]
    NoVehicleSection,
    /// A powertrain mode at its own frequency was not found (`modal_rates = "at_mode"`).
    #[error("vehicle: {0}")]
    ModalRates(#[from] crate::error::ModalRateError),
    /// `at_mode` rates inside the optimizer's vehicle step (not supported).
    #[error("criteria.modal_rates = \"at_mode\" with [optimize.vehicle]: the vehicle inside the search takes \"static\" or \"at_frequency\" rates (`mountopt vehicle` reports the powertrain modes at their own rates)")]
    AtModeInSearch,
    /// The frame is invalid.
    #[error("vehicle frame: {0}")]
    Frame(#[from] FrameError),
    /// An attachment names a mount that is not in `[[mount]]`.
    #[error("vehicle.attachment[{index}]: unknown mount {mount:?}")]
    UnknownMount {
        /// Index of the attachment.
        index: usize,
        /// The name given.
        mount: String,
    },
    /// A mount has no attachment, or two.
    #[error("mount {mount:?}: {problem}")]
    Attachment {
        /// Mount name.
        mount: String,
        /// What is wrong.
        problem: &'static str,
    },
    /// A reference to a node that does not exist.
    #[error("{by} refers to unknown frame node {node:?}")]
    UnknownNode {
        /// Who refers to it.
        by: String,
        /// Missing node.
        node: String,
    },
    /// No suspension corners.
    #[error("the frame is not connected to the suspension: no [[vehicle.corner]] given")]
    NoSuspension,
    /// A value out of range.
    #[error("{what} = {value} is invalid: {rule}")]
    BadValue {
        /// Key.
        what: String,
        /// Value.
        value: f64,
        /// Rule.
        rule: &'static str,
    },
    /// A stage has a (near) zero-frequency mode.
    #[error("stage {stage} ({frame} frame): free rigid-body mode at {frequency_hz:.2e} Hz: {motion}; restrain it (e.g. vehicle.corner.restrained)")]
    FreeRigidBodyMode {
        /// Stage 1–4.
        stage: u8,
        /// "flexible" or "rigid".
        frame: &'static str,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Which motion dominates.
        motion: String,
    },
    /// A value beyond its physical bound (the key path and the bound in the message).
    #[error(transparent)]
    Field(#[from] FieldError),
    /// The eigen solve failed.
    #[error("eigen solve: {0}")]
    Eigen(#[from] super::eigen::EigenError),
    /// A forced-response frequency outside `0 ..= cutoff` (the kept modes).
    #[error("forced response at {f_hz} Hz: outside 0 to the kept modes' cutoff of {cutoff_hz} Hz (raise ForcedOptions::cutoff_hz)")]
    ForcedFrequency {
        /// The frequency asked for, Hz.
        f_hz: f64,
        /// The modal cutoff, Hz.
        cutoff_hz: f64,
    },
    /// The forced response is singular (an undamped resonance hit exactly).
    #[error(
        "forced response at {f_hz} Hz: the dynamic stiffness is singular (an undamped resonance)"
    )]
    ForcedSingular {
        /// Frequency, Hz.
        f_hz: f64,
    },
}

/// Largest accepted Young's modulus, GPa: 10⁴ (diamond is about 1200).
pub const MAX_YOUNGS_MODULUS_GPA: f64 = 1e4;
/// Largest accepted density, kg/m³: 10⁵ (osmium, the densest element, is 22 590).
pub const MAX_DENSITY_KG_M3: f64 = 1e5;
/// Largest accepted `rigid_factor` (E multiplier of the rigid variant): 10⁶.
pub const MAX_RIGID_FACTOR: f64 = 1e6;
/// Largest accepted section size, m: 10 (areas up to 100 m², second moments and the
/// torsion constant up to 10⁴ m⁴).
pub const MAX_SECTION_SIZE_M: f64 = 10.0;
/// Largest accepted frequency (`modes_up_to_hz`, `frequency_range_hz`), Hz: 10⁵ (a
/// beam model of a frame is meaningful to a few kHz).
pub const MAX_FREQUENCY_HZ: f64 = 1e5;
/// Largest accepted number of sweep frequencies (`transmissibility.points`): 10⁵.
pub const MAX_SWEEP_POINTS: usize = 100_000;
/// Largest accepted damper, N·s/m: 10⁹.
pub const MAX_DAMPING_N_S_PER_M: f64 = 1e9;
/// Largest accepted force amplitude, N: 10⁹.
pub const MAX_AMPLITUDE_N: f64 = 1e9;
/// Largest accepted modal damping ratio ζ and mount loss factor η: 10.
pub const MAX_DAMPING_RATIO: f64 = 10.0;

/// A suspension corner (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Corner {
    /// Name.
    pub name: String,
    /// Frame node.
    pub node: String,
    /// Spring direction (translation DOF).
    pub direction: Dof,
    /// Suspension rate k_s, N/m.
    pub spring_rate: f64,
    /// Suspension damping, N·s/m (0 if none).
    pub damping: f64,
    /// Unsprung mass m_u, kg.
    pub unsprung_mass: f64,
    /// Tyre rate k_t, N/m.
    pub tyre_rate: f64,
    /// Held translations of the corner node in stages 3 and 4.
    pub restrained: Vec<Dof>,
}

/// Harmonic-response settings (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct TransmissibilitySettings {
    /// Force point, m, vehicle axes.
    pub force_point: Vector3<f64>,
    /// Unit force direction.
    pub force_direction: Vector3<f64>,
    /// Amplitude, N.
    pub amplitude_n: f64,
    /// Sweep start, Hz.
    pub from_hz: f64,
    /// Sweep end, Hz.
    pub to_hz: f64,
    /// Number of frequencies.
    pub points: usize,
    /// Modal damping ratio ζ.
    pub modal_damping: f64,
    /// Mount loss factor η (0 if none).
    pub mount_loss_factor: f64,
}

impl TransmissibilitySettings {
    /// The sweep frequencies (Hz), linearly spaced.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        let n = self.points;
        if n == 1 {
            return vec![self.from_hz];
        }
        (0..n)
            .map(|i| self.from_hz + (self.to_hz - self.from_hz) * i as f64 / (n - 1) as f64)
            .collect()
    }
}

/// A `[[vehicle.response_point]]` in SI: a point rigidly attached to a frame node.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponsePoint {
    /// Name.
    pub name: String,
    /// Frame node.
    pub node: String,
    /// The point's offset from the node, m, vehicle axes.
    pub offset: Vector3<f64>,
}

/// The validated vehicle (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleModel {
    /// The flexible frame: nodes and members only (stages add supports and wheels).
    pub frame: FrameSpec,
    /// E multiplier of the rigid variant.
    pub rigid_factor: f64,
    /// Variant of a plain run.
    pub variant: FrameVariant,
    /// Attachment node of each mount, index-aligned with `problem.layout.mounts`.
    pub attachments: Vec<String>,
    /// Suspension corners.
    pub corners: Vec<Corner>,
    /// Listing limit for stage modes, Hz.
    pub modes_up_to_hz: f64,
    /// Transmissibility settings.
    pub transmissibility: TransmissibilitySettings,
    /// Names of the `[[vehicle.mass]]` entries, index-aligned with the first
    /// `mass_names.len()` entries of `frame.point_masses` (which carry them into every
    /// stage and variant, the Craig–Bampton reduction and the FE decks).
    pub mass_names: Vec<String>,
    /// `[[vehicle.response_point]]`, in file order.
    pub response_points: Vec<ResponsePoint>,
}

fn axis_dof(a: AxisName) -> Dof {
    match a {
        AxisName::X => Dof::Ux,
        AxisName::Y => Dof::Uy,
        AxisName::Z => Dof::Uz,
    }
}

fn positive(what: String, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(VehicleError::BadValue {
            what,
            value,
            rule: "must be positive and finite",
        })
    }
}

fn non_negative(what: String, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(VehicleError::BadValue {
            what,
            value,
            rule: "must be non-negative and finite",
        })
    }
}

/// `[vehicle]`'s frame in SI: nodes, members (their section and material, or the
/// defaults), the beam theory and torsional-mass convention.
fn frame_spec(spec: &VehicleSpec, up_axis: &Vector3<f64>, l: f64) -> FrameSpec {
    let torsional_mass = match spec.torsional_mass {
        TorsionalMassSpec::PolarMoment => TorsionalMass::PolarMoment,
        TorsionalMassSpec::TorsionConstant => TorsionalMass::TorsionConstant,
    };
    let theory = match spec.beam_theory {
        BeamTheorySpec::EulerBernoulli => BeamTheory::EulerBernoulli,
        BeamTheorySpec::Timoshenko => BeamTheory::Timoshenko,
    };
    FrameSpec {
        nodes: spec
            .nodes
            .iter()
            .map(|n| Node {
                name: n.name.clone(),
                position: n.position.map(|x| x * l),
            })
            .collect(),
        members: spec
            .members
            .iter()
            .map(|mb| Member {
                name: mb.name.clone(),
                start: mb.start.clone(),
                end: mb.end.clone(),
                section: section(mb.section.as_ref().unwrap_or(&spec.section), l),
                material: material(mb.material.as_ref().unwrap_or(&spec.material)),
                up: mb.up.unwrap_or([up_axis.x, up_axis.y, up_axis.z]),
                torsional_mass,
                theory,
            })
            .collect(),
        max_element_length: spec.max_element_length * l,
        point_masses: vec![],
        ground_springs: vec![],
        wheels: vec![],
        supports: vec![],
    }
}

/// The frame's magnitudes in SI (`l` the length factor): node positions, materials and
/// sections within their bounds (the mesher checks signs and shapes).
fn frame_bounds(spec: &VehicleSpec, l: f64) -> Result<(), FieldError> {
    for (i, n) in spec.nodes.iter().enumerate() {
        let x = n.position.map(|x| x * l);
        let key = format!("vehicle.node[{i}].position");
        within(&key, &x, MAX_POSITION_M, "a coordinate", "m")?;
    }
    let mut materials = vec![("vehicle.material".to_string(), &spec.material)];
    let mut sections = vec![("vehicle.section".to_string(), &spec.section)];
    for (i, mb) in spec.members.iter().enumerate() {
        if let Some(m) = &mb.material {
            materials.push((format!("vehicle.member[{i}].material"), m));
        }
        if let Some(s) = &mb.section {
            sections.push((format!("vehicle.member[{i}].section"), s));
        }
    }
    for (key, m) in materials {
        let e = [m.youngs_modulus_gpa];
        let gpa = "a Young's modulus";
        within(
            &format!("{key}.youngs_modulus_gpa"),
            &e,
            MAX_YOUNGS_MODULUS_GPA,
            gpa,
            "GPa",
        )?;
        let rho = [m.density_kg_m3];
        within(
            &format!("{key}.density_kg_m3"),
            &rho,
            MAX_DENSITY_KG_M3,
            "a density",
            "kg/m^3",
        )?;
    }
    let (a, i4) = (MAX_SECTION_SIZE_M.powi(2), MAX_SECTION_SIZE_M.powi(4));
    for (key, s) in sections {
        // Shape errors (a wall too thick, a missing shear area) are the mesher's.
        let Ok(p) = section(s, l).properties() else {
            continue;
        };
        within(&key, &[p.area], a, "a section area", "m^2")?;
        within(&key, &[p.iy, p.iz, p.j, p.ip], i4, "a second moment", "m^4")?;
        let shear: Vec<f64> = [p.shear_area_y, p.shear_area_z]
            .into_iter()
            .filter(|x| x.is_finite()) // INFINITY: not given
            .collect();
        within(&key, &shear, a, "a shear area", "m^2")?;
    }
    Ok(())
}

/// `[[vehicle.attachment]]`: the frame node of each mount, exactly one per mount.
fn attachments(
    spec: &VehicleSpec,
    mounts: &[Mount],
    model: &FrameModel,
) -> Result<Vec<String>, VehicleError> {
    let mut attachments: Vec<Option<String>> = vec![None; mounts.len()];
    for (index, a) in spec.attachments.iter().enumerate() {
        let i = mounts
            .iter()
            .position(|mt| mt.name == a.mount)
            .ok_or_else(|| VehicleError::UnknownMount {
                index,
                mount: a.mount.clone(),
            })?;
        model.node(&a.node).map_err(|_| VehicleError::UnknownNode {
            by: format!("vehicle.attachment[{index}] (mount {:?})", a.mount),
            node: a.node.clone(),
        })?;
        if attachments[i].replace(a.node.clone()).is_some() {
            return Err(VehicleError::Attachment {
                mount: a.mount.clone(),
                problem: "has two [[vehicle.attachment]] entries",
            });
        }
    }
    attachments
        .into_iter()
        .zip(mounts)
        .map(|(a, mt)| {
            a.ok_or_else(|| VehicleError::Attachment {
                mount: mt.name.clone(),
                problem: "has no [[vehicle.attachment]]: say which frame node carries it",
            })
        })
        .collect::<Result<Vec<_>, _>>()
}

/// `[[vehicle.corner]]`: the suspension corners in SI (`k`, `m` the stiffness and mass
/// factors to SI).
fn corners(
    spec: &VehicleSpec,
    model: &FrameModel,
    up_axis: &Vector3<f64>,
    k: f64,
    m: f64,
) -> Result<Vec<Corner>, VehicleError> {
    if spec.corners.is_empty() {
        return Err(VehicleError::NoSuspension);
    }
    let vertical = vertical_dof(up_axis);
    let mut corners = Vec::new();
    for (i, c) in spec.corners.iter().enumerate() {
        model.node(&c.node).map_err(|_| VehicleError::UnknownNode {
            by: format!("vehicle.corner[{i}] ({:?})", c.name),
            node: c.node.clone(),
        })?;
        let p = |key: &str| format!("vehicle.corner[{i}].{key}");
        positive(p("spring_rate"), c.spring_rate)?;
        positive(p("unsprung_mass"), c.unsprung_mass)?;
        non_negative(p("tyre_rate"), c.tyre_rate)?;
        let damping = c.damping_n_s_per_m.unwrap_or(0.0);
        non_negative(p("damping_n_s_per_m"), damping)?;
        let rate = |v: f64| [v * k];
        within(
            &p("spring_rate"),
            &rate(c.spring_rate),
            MAX_RATE_N_PER_M,
            "a rate",
            "N/m",
        )?;
        within(
            &p("tyre_rate"),
            &rate(c.tyre_rate),
            MAX_RATE_N_PER_M,
            "a rate",
            "N/m",
        )?;
        in_range(
            &p("unsprung_mass"),
            c.unsprung_mass * m,
            (MIN_MASS_KG, MAX_MASS_KG),
            "a mass",
            "kg",
        )?;
        within(
            &p("damping_n_s_per_m"),
            &[damping],
            MAX_DAMPING_N_S_PER_M,
            "a damper",
            "N*s/m",
        )?;
        let direction = c.direction.map(axis_dof).unwrap_or(vertical);
        let restrained: Vec<Dof> = c.restrained.iter().map(|&a| axis_dof(a)).collect();
        if restrained.contains(&direction) {
            return Err(VehicleError::BadValue {
                what: p("restrained"),
                value: f64::NAN,
                rule: "must not hold the spring direction",
            });
        }
        corners.push(Corner {
            name: c.name.clone(),
            node: c.node.clone(),
            direction,
            spring_rate: c.spring_rate * k,
            damping,
            unsprung_mass: c.unsprung_mass * m,
            tyre_rate: c.tyre_rate * k,
            restrained,
        });
    }
    Ok(corners)
}

/// A node reference `node` by `by` (a key path and name), checked against the mesh.
fn known_node(model: &FrameModel, by: String, node: &str) -> Result<(), VehicleError> {
    model
        .node(node)
        .map(|_| ())
        .map_err(|_| VehicleError::UnknownNode {
            by,
            node: node.to_string(),
        })
}

/// An optional offset (file length units) in SI, checked.
fn offset_si(key: String, offset: Option<[f64; 3]>, l: f64) -> Result<Vector3<f64>, VehicleError> {
    let d = Vector3::from(offset.unwrap_or([0.0; 3])) * l;
    within(&key, d.as_slice(), MAX_POSITION_M, "a coordinate", "m")?;
    Ok(d)
}

/// `[[vehicle.mass]]` as frame point masses in SI (`units`; products of inertia read
/// in the powertrain's convention `products`), with their names.
fn lumped_masses(
    spec: &VehicleSpec,
    model: &FrameModel,
    units: &crate::units::Units,
    products: ProductsOfInertia,
) -> Result<Vec<(String, PointMass)>, VehicleError> {
    let mut out: Vec<(String, PointMass)> = Vec::new();
    for (i, ms) in spec.masses.iter().enumerate() {
        let key = |k: &str| format!("vehicle.mass[{i}].{k}");
        if out.iter().any(|(n, _)| *n == ms.name) {
            return Err(FieldError::new(
                key("name"),
                format!("{:?} is used by two [[vehicle.mass]] entries", ms.name),
            )
            .into());
        }
        known_node(
            model,
            format!("vehicle.mass[{i}] ({:?})", ms.name),
            &ms.node,
        )?;
        positive(key("mass"), ms.mass)?;
        let mass = ms.mass * units.mass_to_si();
        in_range(
            &key("mass"),
            mass,
            (MIN_MASS_KG, MAX_MASS_KG),
            "a mass",
            "kg",
        )?;
        let offset = offset_si(key("offset"), ms.offset, units.length_to_si())?;
        let (rotary_inertia, tensor_products) = match &ms.inertia {
            None => ([0.0; 3], [0.0; 3]),
            Some(j) => {
                let s = match products {
                    ProductsOfInertia::Integral => -1.0,
                    ProductsOfInertia::Tensor => 1.0,
                };
                let si = units.inertia_to_si();
                let d = [j.xx, j.yy, j.zz].map(|v| v * si);
                let p = [j.xy, j.xz, j.yz].map(|v| s * v * si);
                for (k, v) in ["xx", "yy", "zz"].iter().zip(d) {
                    non_negative(key(&format!("inertia.{k}")), v)?;
                }
                let all: Vec<f64> = d.iter().chain(&p).copied().collect();
                within(
                    &key("inertia"),
                    &all,
                    MAX_INERTIA_KG_M2,
                    "an inertia",
                    "kg*m^2",
                )?;
                (d, p)
            }
        };
        out.push((
            ms.name.clone(),
            PointMass {
                node: ms.node.clone(),
                mass,
                rotary_inertia,
                products: tensor_products,
                offset: offset.into(),
            },
        ));
    }
    Ok(out)
}

/// `[[vehicle.response_point]]` in SI: names unique, nodes known.
fn response_points(
    spec: &VehicleSpec,
    model: &FrameModel,
    l: f64,
) -> Result<Vec<ResponsePoint>, VehicleError> {
    let mut out: Vec<ResponsePoint> = Vec::new();
    for (i, rp) in spec.response_points.iter().enumerate() {
        let key = |k: &str| format!("vehicle.response_point[{i}].{k}");
        if out.iter().any(|p| p.name == rp.name) {
            return Err(FieldError::new(
                key("name"),
                format!("{:?} is used by two response points", rp.name),
            )
            .into());
        }
        let by = format!("vehicle.response_point[{i}] ({:?})", rp.name);
        known_node(model, by, &rp.node)?;
        out.push(ResponsePoint {
            name: rp.name.clone(),
            node: rp.node.clone(),
            offset: offset_si(key("offset"), rp.offset, l)?,
        });
    }
    Ok(out)
}

/// `[vehicle.transmissibility]` in SI; the force point defaults to the powertrain CG `cg`.
fn transmissibility(
    t: &TransmissibilitySpec,
    cg: &Vector3<f64>,
    up_axis: &Vector3<f64>,
    l: f64,
) -> Result<TransmissibilitySettings, VehicleError> {
    let force_point = t.force_point.map(|p| Vector3::from(p) * l).unwrap_or(*cg);
    within(
        "vehicle.transmissibility.force_point",
        force_point.as_slice(),
        MAX_POSITION_M,
        "a coordinate",
        "m",
    )?;
    let dir = t.force_direction.map(Vector3::from).unwrap_or(-up_axis);
    let norm = dir.norm();
    positive(
        "vehicle.transmissibility.force_direction (length)".into(),
        norm,
    )?;
    let amplitude_n = t.amplitude_n.unwrap_or(10.0);
    positive("vehicle.transmissibility.amplitude_n".into(), amplitude_n)?;
    within(
        "vehicle.transmissibility.amplitude_n",
        &[amplitude_n],
        MAX_AMPLITUDE_N,
        "an amplitude",
        "N",
    )?;
    let [from_hz, to_hz] = t.frequency_range_hz.unwrap_or([1.0, 100.0]);
    positive(
        "vehicle.transmissibility.frequency_range_hz[0]".into(),
        from_hz,
    )?;
    if !(to_hz.is_finite() && to_hz > from_hz) {
        return Err(VehicleError::BadValue {
            what: "vehicle.transmissibility.frequency_range_hz[1]".into(),
            value: to_hz,
            rule: "must be finite and above the start",
        });
    }
    within(
        "vehicle.transmissibility.frequency_range_hz",
        &[from_hz, to_hz],
        MAX_FREQUENCY_HZ,
        "a frequency",
        "Hz",
    )?;
    let points = t.points.unwrap_or(991);
    positive("vehicle.transmissibility.points".into(), points as f64)?;
    if points > MAX_SWEEP_POINTS {
        return Err(FieldError::new(
            "vehicle.transmissibility.points",
            format!("expected at most {MAX_SWEEP_POINTS} frequencies, found {points}"),
        )
        .into());
    }
    let modal_damping = t.modal_damping.unwrap_or(0.05);
    non_negative(
        "vehicle.transmissibility.modal_damping".into(),
        modal_damping,
    )?;
    let mount_loss_factor = t.mount_loss_factor.unwrap_or(0.0);
    non_negative(
        "vehicle.transmissibility.mount_loss_factor".into(),
        mount_loss_factor,
    )?;
    for (key, v) in [
        ("modal_damping", modal_damping),
        ("mount_loss_factor", mount_loss_factor),
    ] {
        within(
            &format!("vehicle.transmissibility.{key}"),
            &[v],
            MAX_DAMPING_RATIO,
            "a damping ratio",
            "",
        )?;
    }
    Ok(TransmissibilitySettings {
        force_point,
        force_direction: dir / norm,
        amplitude_n,
        from_hz,
        to_hz,
        points,
        modal_damping,
        mount_loss_factor,
    })
}

/// The file's section (length `l` to SI: dimensions × l, areas × l², second moments × l⁴).
fn section(s: &SectionSpec, l: f64) -> Section {
    s.scaled(l)
}

fn material(m: &MaterialSpec) -> Material {
    Material {
        youngs_modulus: m.youngs_modulus_gpa * 1e9,
        poisson_ratio: m.poisson_ratio,
        density: m.density_kg_m3,
    }
}

/// The transmissibility sweep's modal cutoff: modes are kept up to this factor × the
/// sweep's top frequency (the stage solves hold them, the sweep sums them).
pub const CUTOFF_FACTOR: f64 = 5.0;

impl VehicleModel {
    /// The modes a stage solve must hold (Hz): up to the listing limit and up to the
    /// transmissibility's modal cutoff ([`CUTOFF_FACTOR`] × the sweep's top frequency),
    /// whichever is higher.
    pub fn modal_limit_hz(&self) -> f64 {
        self.modes_up_to_hz
            .max(CUTOFF_FACTOR * self.transmissibility.to_hz)
    }

    /// Validates the problem's `[vehicle]` section `spec` (SI conversion, names, values;
    /// the frame is meshed once to surface its errors). Called at load.
    /// `products` is the file's `[powertrain] products_of_inertia`, which
    /// `[[vehicle.mass]]` inertias follow too.
    pub fn from_spec(
        spec: &VehicleSpec,
        problem: &Problem,
        products: ProductsOfInertia,
    ) -> Result<VehicleModel, VehicleError> {
        let units = &problem.units;
        let (l, k, m) = (
            units.length_to_si(),
            units.stiffness_to_si(),
            units.mass_to_si(),
        );
        let up_axis = problem.axes.vertical.into_inner();
        let rigid_factor = spec.rigid_factor.unwrap_or(1e4);
        positive("vehicle.rigid_factor".into(), rigid_factor)?;
        within(
            "vehicle.rigid_factor",
            &[rigid_factor],
            MAX_RIGID_FACTOR,
            "a factor",
            "",
        )?;
        frame_bounds(spec, l)?;
        let mut frame = frame_spec(spec, &up_axis, l);
        let model = frame.build()?;
        let masses = lumped_masses(spec, &model, units, products)?;
        let response_points = response_points(spec, &model, l)?;
        let mass_names = masses.iter().map(|(n, _)| n.clone()).collect();
        frame.point_masses = masses.into_iter().map(|(_, pm)| pm).collect();
        let attachments = attachments(spec, &problem.layout.mounts, &model)?;
        let corners = corners(spec, &model, &up_axis, k, m)?;
        let transmissibility =
            transmissibility(&spec.transmissibility, &problem.powertrain.cg, &up_axis, l)?;
        let modes_up_to_hz = spec.modes_up_to_hz.unwrap_or(100.0);
        positive("vehicle.modes_up_to_hz".into(), modes_up_to_hz)?;
        within(
            "vehicle.modes_up_to_hz",
            &[modes_up_to_hz],
            MAX_FREQUENCY_HZ,
            "a frequency",
            "Hz",
        )?;
        Ok(VehicleModel {
            frame,
            rigid_factor,
            variant: spec.frame,
            attachments,
            corners,
            modes_up_to_hz,
            transmissibility,
            mass_names,
            response_points,
        })
    }

    /// The frame of a variant: E × `rigid_factor` on every member for [`FrameVariant::Rigid`].
    pub fn frame_variant(&self, variant: FrameVariant) -> FrameSpec {
        let mut f = self.frame.clone();
        if variant == FrameVariant::Rigid {
            for m in &mut f.members {
                m.material.youngs_modulus *= self.rigid_factor;
            }
        }
        f
    }
}

/// The translation DOF closest to the vertical axis.
fn vertical_dof(up: &Vector3<f64>) -> Dof {
    let a = up.abs();
    if a.x >= a.y && a.x >= a.z {
        Dof::Ux
    } else if a.y >= a.z {
        Dof::Uy
    } else {
        Dof::Uz
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn section_units_scale_with_length_powers() {
        let mm = 1e-3;
        let s = section(
            &SectionSpec::Explicit {
                area: 1136.0,
                iy: 1.0e6,
                iz: 2.0e6,
                j: 3.0e6,
                ip: None,
                shear_area_y: Some(500.0),
                shear_area_z: None,
            },
            mm,
        );
        let Section::Explicit {
            area,
            iy,
            iz,
            j,
            ip,
            shear_area_y,
            shear_area_z,
        } = s
        else {
            panic!("kind changed")
        };
        assert!((area - 1.136e-3).abs() < 1e-15);
        assert!((iy - 1.0e-6).abs() < 1e-18 && (iz - 2.0e-6).abs() < 1e-18);
        assert!((j - 3.0e-6).abs() < 1e-18 && ip.is_none());
        assert!((shear_area_y.unwrap() - 5e-4).abs() < 1e-18 && shear_area_z.is_none());
        let m = material(&MaterialSpec {
            youngs_modulus_gpa: 200.0,
            poisson_ratio: 0.3,
            density_kg_m3: 7850.0,
        });
        assert_eq!(m, Material::steel());
    }
}
