//! mountopt: powertrain mounting-system analysis and design.
pub mod vehicle;
