//! An inertia table of a problem file (`[powertrain] inertia`, `[[vehicle.mass]] inertia`)
//! as plain data, in the file's `units.inertia`; its products read as
//! `[powertrain] products_of_inertia` says.

use serde::{Deserialize, Serialize};

/// Moments and products of inertia about the CG, in the file's inertia unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaSpec {
    /// Ixx.
    pub xx: f64,
    /// Iyy.
    pub yy: f64,
    /// Izz.
    pub zz: f64,
    /// Ixy (meaning set by `products_of_inertia`).
    #[serde(default)]
    pub xy: f64,
    /// Ixz.
    #[serde(default)]
    pub xz: f64,
    /// Iyz.
    #[serde(default)]
    pub yz: f64,
}

/// `inertia` as a table `{ xx, yy, zz, xy, xz, yz }` only (serde would also take the six
/// numbers positionally, and TOML would drop anything after them).
pub(super) fn inertia_table<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<InertiaSpec, D::Error> {
    super::exact::table(
        d,
        "a table { xx, yy, zz } with optional xy, xz, yz (e.g. inertia = { xx = 4.0e7, yy = 1.3e7, zz = 8.0e6 })",
    )
}

/// An optional `inertia` as a table only (see [`inertia_table`]).
pub(super) fn opt_inertia_table<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<InertiaSpec>, D::Error> {
    inertia_table(d).map(Some)
}
