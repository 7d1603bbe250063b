//! mountopt: powertrain mounting-system analysis and design.
//!
//! The powertrain is a 6-DOF rigid body on N mounts (three orthogonal springs each).
//! Problem files are validated once at the edge ([`problem`]) into SI-unit structs
//! ([`model`]); the core computes modes ([`modal`]), kinetic-energy distributions
//! ([`ked`]), the torque roll axis ([`tra`]), statics ([`statics`]) and the assembled
//! [`analysis`]. See `ARCHITECTURE.md` for the map.

pub mod analysis;
pub mod design;
pub mod eigen6;
pub mod elastic;
pub mod error;
pub mod excitation;
pub mod export;
pub mod finite;
pub mod frames;
pub mod geometry;
pub mod html;
pub mod io;
pub mod ked;
pub mod limits;
pub mod load_case;
pub mod load_solve;
pub mod modal;
pub mod modal_rates;
pub mod model;
pub mod mount_curve;
pub mod mount_rate;
pub mod objective;
pub mod optimize;
pub mod problem;
pub mod rate_curves;
pub mod report;
pub mod response;
pub mod robust;
pub mod search;
pub mod simd;
pub mod spec;
pub mod statics;
pub mod tolerance;
pub mod tra;
pub mod units;
pub mod vehicle;
