//! FE decks for other solvers: `mountopt export FILE --format nastran|calculix [--vehicle]`.
//!
//! The problem is first written into one solver-neutral description ([`deck::FeDeck`]:
//! nodes, the rigid powertrain, the mounts, the frame's beams, brackets and suspension,
//! the held DOFs), then rendered by [`nastran`] (bulk data, SOL 103) or [`calculix`]
//! (`ccx` input, `*FREQUENCY`). Both decks model exactly what `mountopt analyze` (the
//! powertrain on grounded mounts) or stage 4 of `mountopt vehicle` (`--vehicle`: frame,
//! suspension, unsprung masses, tyres) solve:
//!
//! - the powertrain: a rigid body at the CG with mass `m` and the inertia tensor `J`
//!   about the CG (vehicle axes); the mount points on the engine side follow it rigidly,
//!   `u_p = u + θ × (p − cg)`;
//! - mount `i`: three springs `ku, kv, kw` (its static rates, [`crate::mount_rate`])
//!   along its local axes `R_i e1, R_i e2, R_i e3`, between the engine-side point and a
//!   frame-side point at the same position (grounded for the 6-DOF deck, else tied
//!   rigidly to the attachment node: `u_p = u_n + θ_n × (p − x_n)`);
//! - the frame (`--vehicle`): the meshed members of `[vehicle]` (the file's variant,
//!   `vehicle.frame`) as two-node beams, section properties of [`crate::vehicle::section`];
//!   suspension springs from the corner node to a 1-DOF unsprung mass, tyres from it to
//!   ground, the corner nodes held in their `restrained` directions (stage 4).
//!
//! Units: SI (N, m, kg, s) in every deck, said in its header comment with the source
//! file, the mountopt version and the axes (vehicle axes of the problem file; DOFs 1–6 =
//! x, y, z, rx, ry, rz). Modes come from the static rates; dampers are not written (the
//! decks are for real eigenvalues).
//!
//! What differs between the solvers and mountopt (the `scripts/validate/fe_decks.sh`
//! check measures it): the 6-DOF decks are exact (the same 6×6 `K` and `M`); in the frame
//! decks the beams are the solvers' own elements (Nastran `CBAR` with its mass matrix,
//! CalculiX `B32R` expanded into bricks), not mountopt's consistent Euler–Bernoulli mass.

pub mod calculix;
pub mod deck;
pub mod nastran;

use crate::io::Output;
use crate::problem::LoadedProblem;
use crate::vehicle::frame::FrameError;
use crate::vehicle::spec::VehicleError;
use thiserror::Error;

/// The solver dialect of a deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Nastran bulk data (MSC/NX/Autodesk dialect; MYSTRAN reads it): `.bdf`.
    Nastran,
    /// CalculiX `ccx` input: `.inp`.
    Calculix,
}

impl Format {
    /// Parses `nastran` or `calculix` (case-insensitive).
    pub fn parse(s: &str) -> Option<Format> {
        match s.to_ascii_lowercase().as_str() {
            "nastran" => Some(Format::Nastran),
            "calculix" => Some(Format::Calculix),
            _ => None,
        }
    }
}

/// Why a deck cannot be written.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExportError {
    /// `--vehicle` without a `[vehicle]` section.
    #[error("--vehicle: the problem file has no [vehicle] section")]
    NoVehicleSection,
    /// The stage-4 vehicle could not be built.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// The frame could not be meshed.
    #[error("vehicle frame: {0}")]
    Frame(#[from] FrameError),
    /// A member's section has no counterpart in the target format.
    #[error("vehicle member {member:?}: a {kind} section cannot be written as a CalculiX beam section (only rectangular_hollow, as BOX); use --format nastran")]
    UnsupportedSection {
        /// Member name.
        member: String,
        /// Section kind.
        kind: &'static str,
    },
    /// Something else the target format cannot represent.
    #[error("cannot be written for CalculiX: {0}")]
    Unsupported(String),
}

/// Modes the complete-vehicle CalculiX deck asks for (`*FREQUENCY`).
pub const VEHICLE_CCX_MODES: usize = 40;

/// What the deck's header says about its origin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeckInfo {
    /// The problem file as given on the command line.
    pub source: String,
    /// mountopt's version.
    pub version: String,
}

impl DeckInfo {
    /// The header for `source`, with this crate's version.
    pub fn new(source: impl Into<String>) -> Self {
        DeckInfo {
            source: source.into(),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }
}

/// The file name of a deck: `powertrain` or `vehicle`, `.bdf` or `.inp`.
pub fn file_name(format: Format, vehicle: bool) -> String {
    let stem = if vehicle { "vehicle" } else { "powertrain" };
    let ext = match format {
        Format::Nastran => "bdf",
        Format::Calculix => "inp",
    };
    format!("{stem}.{ext}")
}

/// The deck of `loaded` in `format`: the 6-DOF powertrain on grounded mounts, or with
/// `vehicle` the stage-4 complete vehicle of its `[vehicle]` section (the file's frame
/// variant). One output, named by [`file_name`].
pub fn export(
    loaded: &LoadedProblem,
    format: Format,
    vehicle: bool,
    info: &DeckInfo,
) -> Result<Vec<Output>, ExportError> {
    let fe = if vehicle {
        let v = loaded
            .vehicle
            .as_ref()
            .ok_or(ExportError::NoVehicleSection)?;
        deck::FeDeck::vehicle(loaded, v)?
    } else {
        deck::FeDeck::powertrain(loaded)
    };
    let text = match format {
        Format::Nastran => nastran::write(
            &fe,
            loaded,
            info,
            loaded.vehicle.as_ref().map(|v| v.modes_up_to_hz),
        ),
        Format::Calculix => {
            let n = if vehicle { VEHICLE_CCX_MODES } else { 6 };
            calculix::write(&fe, loaded, info, n)?
        }
    };
    Ok(vec![Output::new(file_name(format, vehicle), text)])
}

/// The header lines shared by both formats (without comment markers).
pub(crate) fn header_lines(
    fe: &deck::FeDeck,
    problem: &crate::model::Problem,
    info: &DeckInfo,
) -> Vec<String> {
    let v = problem.axes.vertical.into_inner();
    let c = problem.axes.crank.into_inner();
    let what = if fe.frame.is_some() {
        "complete vehicle, stage 4 (powertrain, mounts, frame, suspension, unsprung masses, tyres)"
    } else {
        "powertrain as a 6-DOF rigid body on its mounts, frame side grounded"
    };
    vec![
        format!("mountopt {} export of problem {:?}", info.version, problem.name),
        format!("source: {}", info.source),
        format!("model: {what}"),
        "units: SI (N, m, kg, s); stiffness N/m, inertia kg*m^2, E in Pa, density kg/m^3".into(),
        format!(
            "axes: the problem's vehicle axes; vertical ({:.6}, {:.6}, {:.6}), crank ({:.6}, {:.6}, {:.6}); DOF 1-6 = x, y, z, rx, ry, rz",
            v.x, v.y, v.z, c.x, c.y, c.z
        ),
        "mount rates: static rates along each mount's local u, v, w (its axes R e1, R e2, R e3)".into(),
    ]
}
