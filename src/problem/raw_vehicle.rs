//! The `[vehicle]` section of a problem file as plain data (file units, no checks).
//!
//! Lengths (node positions, section dimensions, `max_element_length`, force point) are in
//! the file's `units.length`; section properties in `length²` / `length⁴`; spring and tyre
//! rates in `units.stiffness`; unsprung masses in `units.mass`. Quantities with no file
//! unit carry it in their key: `youngs_modulus_gpa` (GPa), `density_kg_m3` (kg/m³),
//! `damping_n_s_per_m` (N·s/m), `amplitude_n` (N), `*_hz` (Hz).
//! [`crate::vehicle::spec`] validates this into SI.

use serde::{Deserialize, Serialize};

/// Which frame variant a plain evaluation uses (`--stages` runs both).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameVariant {
    /// The frame as given.
    #[default]
    Flexible,
    /// The same frame with E × `rigid_factor` (default 10⁴), same mass.
    Rigid,
}

/// Global axis name, for directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisName {
    /// Lateral.
    X,
    /// Vertical (in the thesis axes).
    Y,
    /// Longitudinal.
    Z,
}

/// Torsional mass moment convention per unit length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TorsionalMassSpec {
    /// ρ·Ip (polar moment; default).
    #[default]
    PolarMoment,
    /// ρ·J (Saint-Venant constant; OpenSees' `-cMass`).
    TorsionConstant,
}

/// Beam theory of the frame members.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeamTheorySpec {
    /// Euler–Bernoulli (default).
    #[default]
    EulerBernoulli,
    /// Timoshenko: shear deformation and rotary inertia.
    Timoshenko,
}

/// `[vehicle.material]` (or a member's `material`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Young's modulus, GPa.
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
}

/// A cross-section (`kind` tag), in the file's `units.length` (areas length², second
/// moments length⁴). [`crate::vehicle::spec`] converts it into the frame's SI section;
/// the serialised form is that of the frame's section (the run identity hashes it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SectionSpec {
    /// Rectangular hollow section (box): outer `height` along local y (depth), outer
    /// `width` along local z, uniform `wall` thickness.
    RectangularHollow {
        /// Outer depth along local y.
        height: f64,
        /// Outer width along local z.
        width: f64,
        /// Wall thickness, `2·wall < min(height, width)`.
        wall: f64,
    },
    /// C-channel: web of outer `height` along local y, two flanges of `width` along local z.
    Channel {
        /// Outer depth along local y.
        height: f64,
        /// Flange width along local z, including the web.
        width: f64,
        /// Web thickness.
        web: f64,
        /// Flange thickness.
        flange: f64,
    },
    /// Doubly symmetric I-section: outer `height` along local y, flanges of `width`.
    ISection {
        /// Outer depth along local y.
        height: f64,
        /// Flange width along local z.
        width: f64,
        /// Web thickness.
        web: f64,
        /// Flange thickness.
        flange: f64,
    },
    /// Explicit properties (length², length⁴). `ip` defaults to `iy + iz`.
    Explicit {
        /// Area.
        area: f64,
        /// Second moment about local y, `∫ z² dA`.
        iy: f64,
        /// Second moment about local z, `∫ y² dA`.
        iz: f64,
        /// Saint-Venant torsion constant.
        j: f64,
        /// Polar second moment; `None` means `iy + iz`.
        #[serde(default)]
        ip: Option<f64>,
        /// Effective shear area for shear along local y (needed by Timoshenko).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shear_area_y: Option<f64>,
        /// Effective shear area for shear along local z (needed by Timoshenko).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shear_area_z: Option<f64>,
    },
}

/// `[[vehicle.node]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// Unique name.
    pub name: String,
    /// Position, vehicle axes, `units.length`.
    #[serde(deserialize_with = "super::exact::array")]
    pub position: [f64; 3],
}

/// `[[vehicle.member]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemberSpec {
    /// Unique name.
    pub name: String,
    /// Start node.
    pub start: String,
    /// End node.
    pub end: String,
    /// Section depth direction (default: the vertical axis of `[axes]`).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub up: Option<[f64; 3]>,
    /// Overrides `[vehicle.section]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section: Option<SectionSpec>,
    /// Overrides `[vehicle.material]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialSpec>,
}

/// `[[vehicle.attachment]]`: a mount's frame side, by a rigid bracket to a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttachmentSpec {
    /// Mount name (as in `[[mount]]`).
    pub mount: String,
    /// Frame node name.
    pub node: String,
}

/// `[[vehicle.mass]]`: a lumped mass (a body, a battery, a seat with its occupant)
/// rigidly carried by a frame node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpec {
    /// Unique name.
    pub name: String,
    /// Frame node carrying it (as in `[[vehicle.node]]`).
    pub node: String,
    /// Mass, `units.mass`.
    pub mass: f64,
    /// Inertia about the mass's own centre, vehicle axes, `units.inertia`, products in
    /// the convention of `[powertrain] products_of_inertia` (default none: a point mass).
    #[serde(
        default,
        deserialize_with = "super::raw_inertia::opt_inertia_table",
        skip_serializing_if = "Option::is_none"
    )]
    pub inertia: Option<super::raw_inertia::InertiaSpec>,
    /// The mass's centre from the node, vehicle axes, `units.length` (default at the node).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub offset: Option<[f64; 3]>,
}

/// `[[vehicle.response_point]]`: a point on the frame at which the full-vehicle forced
/// response reports the acceleration (a seat rail, a steering-column mount).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponsePointSpec {
    /// Unique name.
    pub name: String,
    /// Frame node (as in `[[vehicle.node]]`).
    pub node: String,
    /// The point's offset from the node (a rigid link), vehicle axes, `units.length`
    /// (default the node itself).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub offset: Option<[f64; 3]>,
}

/// `[[vehicle.corner]]`: one suspension corner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CornerSpec {
    /// Unique name (e.g. `FL`).
    pub name: String,
    /// Frame node carrying the corner.
    pub node: String,
    /// Spring direction (default: the vertical axis of `[axes]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<AxisName>,
    /// Suspension spring rate, `units.stiffness`.
    pub spring_rate: f64,
    /// Suspension damper, N·s/m (used by the transmissibility only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_n_s_per_m: Option<f64>,
    /// Unsprung mass, `units.mass` (moves along `direction` only).
    pub unsprung_mass: f64,
    /// Tyre rate to ground, `units.stiffness`.
    pub tyre_rate: f64,
    /// Directions in which the corner node is held (stages 3 and 4), e.g. `["x", "z"]`.
    #[serde(default)]
    pub restrained: Vec<AxisName>,
}

/// `[vehicle.transmissibility]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TransmissibilitySpec {
    /// Force point, vehicle axes, `units.length` (default: the powertrain CG).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub force_point: Option<[f64; 3]>,
    /// Force direction (normalised; default: down, −vertical).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub force_direction: Option<[f64; 3]>,
    /// Force amplitude, N (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_n: Option<f64>,
    /// Sweep range `[from, to]`, Hz (default `[1, 100]`).
    #[serde(
        default,
        deserialize_with = "super::exact::opt_array",
        skip_serializing_if = "Option::is_none"
    )]
    pub frequency_range_hz: Option<[f64; 2]>,
    /// Number of sweep frequencies, linearly spaced (default 991: 0.1 Hz steps on 1–100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
    /// Modal damping ratio ζ on every mode (default 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_damping: Option<f64>,
    /// Hysteretic loss factor η of the mounts (`K* = K + iηK_mounts`), default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount_loss_factor: Option<f64>,
}

/// `[vehicle]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Variant used by a plain `mountopt vehicle` run and by the reduced model.
    #[serde(default)]
    pub frame: FrameVariant,
    /// Young's-modulus factor of the rigid variant (default 1e4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rigid_factor: Option<f64>,
    /// Largest beam element after subdivision, `units.length`.
    pub max_element_length: f64,
    /// Modes listed per stage up to this frequency, Hz (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes_up_to_hz: Option<f64>,
    /// Torsional mass convention (default `polar_moment`, ρ·Ip).
    #[serde(default)]
    pub torsional_mass: TorsionalMassSpec,
    /// Beam theory of every member (default `euler_bernoulli`).
    #[serde(default)]
    pub beam_theory: BeamTheorySpec,
    /// Default material of the members.
    pub material: MaterialSpec,
    /// Default section of the members.
    pub section: SectionSpec,
    /// Frame nodes.
    #[serde(rename = "node")]
    pub nodes: Vec<NodeSpec>,
    /// Frame members.
    #[serde(rename = "member")]
    pub members: Vec<MemberSpec>,
    /// One per mount.
    #[serde(rename = "attachment")]
    pub attachments: Vec<AttachmentSpec>,
    /// Suspension corners.
    #[serde(rename = "corner", default)]
    pub corners: Vec<CornerSpec>,
    /// Lumped masses at frame nodes.
    #[serde(rename = "mass", default, skip_serializing_if = "Vec::is_empty")]
    pub masses: Vec<MassSpec>,
    /// Response points of the forced response.
    #[serde(
        rename = "response_point",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub response_points: Vec<ResponsePointSpec>,
    /// Harmonic-response settings.
    #[serde(default)]
    pub transmissibility: TransmissibilitySpec,
}
