//! mountopt: powertrain mounting-system analysis and design.
