//! Beam cross-sections: area, second moments, torsion constant, polar moment.
//!
//! Local section axes follow the beam element ([`super::beam`]): the member axis is
//! local `x`, the section's depth ("up", the orientation vector) is local `y`, and
//! local `z = x × y` is the width direction. Hence
//!
//! - `iz = ∫ y² dA` governs bending in the local x–y plane (deflection along the depth),
//! - `iy = ∫ z² dA` governs bending in the local x–z plane (deflection across the width),
//! - `ip = iy + iz` is the polar second moment about the centroid (used for the default
//!   torsional mass ρ·Ip of the beam element),
//! - `j` is the Saint-Venant torsion constant (torsional stiffness G·J).
//!
//! Torsion constants (thin-walled theory, e.g. Young & Budynas, *Roark's Formulas*, table 10.7):
//!
//! - rectangular hollow (closed, Bredt–Batho): `J = 4 A_m² t / s_m` with the mid-line enclosed
//!   area `A_m = (h − t)(b − t)` and mid-line perimeter `s_m = 2[(h − t) + (b − t)]`;
//! - C-channel and I-section (open): `J = Σ b_k t_k³ / 3` over the walls' mid-line lengths
//!   (flanges `b − t_w/2` for the C and `b` for the I, web `h − t_f`), no fillets.
//!
//! Effective shear areas (Timoshenko beams; thin-walled approximations, e.g. Pilkey,
//! *Formulas for Stress, Strain, and Structural Matrices*, §2.5): the walls parallel to
//! the shear force carry it, box `2t(h − t)` along the depth and `2t(b − t)` across,
//! channel and I web `t_w (h − t_f)` along the depth and the two flanges as rectangles
//! `(5/6)·2 b t_f` across; explicit sections give `shear_area_y`, `shear_area_z`.
//!
//! Areas and second moments are exact for the sharp-cornered shapes. The shear centre of
//! the channel is taken at its centroid (the Euler–Bernoulli element has no offset shear
//! centre), which neglects bending–torsion coupling of the channel.
//!
//! Units: SI, metres; areas m², second moments and J m⁴.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a section is invalid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SectionError {
    /// A dimension or property is zero, negative or not finite.
    #[error("section {what} must be positive and finite, got {value}")]
    NonPositive {
        /// The offending quantity.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A Timoshenko member's explicit section gives no shear areas.
    #[error("section has no {0} (m²), which a Timoshenko beam needs")]
    MissingShearArea(&'static str),
    /// A wall is too thick for the outer dimension it sits in.
    #[error(
        "section wall {wall} m ({what}) leaves no hollow inside the outer dimension {outer} m"
    )]
    WallTooThick {
        /// Which wall / dimension pair.
        what: &'static str,
        /// The wall thickness (m).
        wall: f64,
        /// The outer dimension (m).
        outer: f64,
    },
}

/// A beam cross-section: the plain-data shape of the problem file
/// ([`crate::problem::raw_vehicle::SectionSpec`], one type for both, so the schema and
/// the frame cannot drift apart); in metres once [`Section::scaled`] has converted it.
pub use crate::problem::raw_vehicle::SectionSpec as Section;

/// Derived section properties (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SectionProperties {
    /// Area (m²).
    pub area: f64,
    /// Second moment about local y, `∫ z² dA` (m⁴): bending in the local x–z plane.
    pub iy: f64,
    /// Second moment about local z, `∫ y² dA` (m⁴): bending in the local x–y (depth) plane.
    pub iz: f64,
    /// Saint-Venant torsion constant (m⁴).
    pub j: f64,
    /// Polar second moment about the centroid (m⁴).
    pub ip: f64,
    /// Effective shear area for shear along local y (m²): the Timoshenko x–y plane
    /// (with `iz`). `f64::INFINITY` if not known (an explicit section without it:
    /// shear-rigid, and a Timoshenko member then fails validation).
    pub shear_area_y: f64,
    /// Effective shear area for shear along local z (m²): the x–z plane (with `iy`).
    pub shear_area_z: f64,
}

fn positive(what: &'static str, value: f64) -> Result<(), SectionError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SectionError::NonPositive { what, value })
    }
}

fn wall_fits(what: &'static str, wall: f64, outer: f64) -> Result<(), SectionError> {
    if 2.0 * wall < outer {
        Ok(())
    } else {
        Err(SectionError::WallTooThick { what, wall, outer })
    }
}

impl Section {
    /// The same section with lengths multiplied by `l` (areas by `l²`, second moments
    /// by `l⁴`): file units to SI.
    pub fn scaled(&self, l: f64) -> Section {
        let l4 = l.powi(4);
        match *self {
            Section::RectangularHollow {
                height,
                width,
                wall,
            } => Section::RectangularHollow {
                height: height * l,
                width: width * l,
                wall: wall * l,
            },
            Section::Channel {
                height,
                width,
                web,
                flange,
            } => Section::Channel {
                height: height * l,
                width: width * l,
                web: web * l,
                flange: flange * l,
            },
            Section::ISection {
                height,
                width,
                web,
                flange,
            } => Section::ISection {
                height: height * l,
                width: width * l,
                web: web * l,
                flange: flange * l,
            },
            Section::Explicit {
                area,
                iy,
                iz,
                j,
                ip,
                shear_area_y,
                shear_area_z,
            } => Section::Explicit {
                area: area * l * l,
                iy: iy * l4,
                iz: iz * l4,
                j: j * l4,
                shear_area_y: shear_area_y.map(|v| v * l * l),
                shear_area_z: shear_area_z.map(|v| v * l * l),
                ip: ip.map(|v| v * l4),
            },
        }
    }

    /// Checks the dimensions and returns the derived properties.
    pub fn properties(&self) -> Result<SectionProperties, SectionError> {
        match *self {
            Section::RectangularHollow {
                height,
                width,
                wall,
            } => rectangular_hollow(height, width, wall),
            Section::Channel {
                height,
                width,
                web,
                flange,
            } => channel(height, width, web, flange),
            Section::ISection {
                height,
                width,
                web,
                flange,
            } => i_section(height, width, web, flange),
            Section::Explicit {
                area,
                iy,
                iz,
                j,
                ip,
                shear_area_y,
                shear_area_z,
            } => explicit(area, iy, iz, j, ip, shear_area_y, shear_area_z),
        }
    }
}

/// Thin-walled rectangular tube `h × b`, wall `t` (m): exact A, Iy, Iz; Bredt–Batho J.
fn rectangular_hollow(h: f64, b: f64, t: f64) -> Result<SectionProperties, SectionError> {
    positive("height", h)?;
    positive("width", b)?;
    positive("wall", t)?;
    wall_fits("wall vs height", t, h)?;
    wall_fits("wall vs width", t, b)?;
    let (hi, bi) = (h - 2.0 * t, b - 2.0 * t);
    let area = b * h - bi * hi;
    let iz = (b * h.powi(3) - bi * hi.powi(3)) / 12.0;
    let iy = (h * b.powi(3) - hi * bi.powi(3)) / 12.0;
    // Bredt–Batho: J = 4 A_m² t / s_m.
    let am = (h - t) * (b - t);
    let sm = 2.0 * ((h - t) + (b - t));
    let j = 4.0 * am * am * t / sm;
    Ok(SectionProperties {
        area,
        iy,
        iz,
        j,
        ip: iy + iz,
        // the walls parallel to the shear, mid-line lengths
        shear_area_y: 2.0 * t * (h - t),
        shear_area_z: 2.0 * t * (b - t),
    })
}

/// Checks an open section's flange and web against its height and width.
fn flanged_fits(h: f64, b: f64, tw: f64, tf: f64) -> Result<(), SectionError> {
    positive("height", h)?;
    positive("width", b)?;
    positive("web", tw)?;
    positive("flange", tf)?;
    wall_fits("flange vs height", tf, h)?;
    if tw >= b {
        return Err(SectionError::WallTooThick {
            what: "web vs width",
            wall: tw,
            outer: b,
        });
    }
    Ok(())
}

/// Channel `h × b`, web `tw`, flanges `tf` (m): centroidal Iy, open-section J.
fn channel(h: f64, b: f64, tw: f64, tf: f64) -> Result<SectionProperties, SectionError> {
    flanged_fits(h, b, tw, tf)?;
    let hw = h - 2.0 * tf; // clear web height
    let area = 2.0 * b * tf + hw * tw;
    // Symmetric about local z: Iz by subtraction of the open rectangle.
    let iz = (b * h.powi(3) - (b - tw) * hw.powi(3)) / 12.0;
    // Centroid across the width, measured from the web's outer face.
    let zc = (2.0 * b * tf * (b / 2.0) + hw * tw * (tw / 2.0)) / area;
    let iy = 2.0 * (tf * b.powi(3) / 12.0 + b * tf * (b / 2.0 - zc).powi(2))
        + hw * tw.powi(3) / 12.0
        + hw * tw * (tw / 2.0 - zc).powi(2);
    let j = (2.0 * (b - tw / 2.0) * tf.powi(3) + (h - tf) * tw.powi(3)) / 3.0;
    Ok(SectionProperties {
        area,
        iy,
        iz,
        j,
        ip: iy + iz,
        // web between the flange mid-lines; two flanges as rectangles (5/6)
        shear_area_y: tw * (h - tf),
        shear_area_z: 5.0 / 6.0 * 2.0 * b * tf,
    })
}

/// Symmetric I `h × b`, web `tw`, flanges `tf` (m): open-section J.
fn i_section(h: f64, b: f64, tw: f64, tf: f64) -> Result<SectionProperties, SectionError> {
    flanged_fits(h, b, tw, tf)?;
    let hw = h - 2.0 * tf;
    let area = 2.0 * b * tf + hw * tw;
    let iz = (b * h.powi(3) - (b - tw) * hw.powi(3)) / 12.0;
    let iy = 2.0 * tf * b.powi(3) / 12.0 + hw * tw.powi(3) / 12.0;
    let j = (2.0 * b * tf.powi(3) + (h - tf) * tw.powi(3)) / 3.0;
    Ok(SectionProperties {
        area,
        iy,
        iz,
        j,
        ip: iy + iz,
        shear_area_y: tw * (h - tf),
        shear_area_z: 5.0 / 6.0 * 2.0 * b * tf,
    })
}

/// Explicit properties (SI): all positive; `Ip` defaults to `Iy + Iz`, a missing shear
/// area to ∞ (no shear deformation).
fn explicit(
    area: f64,
    iy: f64,
    iz: f64,
    j: f64,
    ip: Option<f64>,
    shear_area_y: Option<f64>,
    shear_area_z: Option<f64>,
) -> Result<SectionProperties, SectionError> {
    positive("area", area)?;
    positive("iy", iy)?;
    positive("iz", iz)?;
    positive("j", j)?;
    let ip = ip.unwrap_or(iy + iz);
    positive("ip", ip)?;
    let shear = |what, v: Option<f64>| match v {
        Some(v) => positive(what, v).map(|_| v),
        None => Ok(f64::INFINITY),
    };
    Ok(SectionProperties {
        area,
        iy,
        iz,
        j,
        ip,
        shear_area_y: shear("shear_area_y", shear_area_y)?,
        shear_area_z: shear("shear_area_z", shear_area_z)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn box_100x50x4_matches_hand_values() {
        let p = Section::RectangularHollow {
            height: 0.1,
            width: 0.05,
            wall: 0.004,
        }
        .properties()
        .unwrap();
        // A = 0.1·0.05 − 0.092·0.042
        assert!(rel(p.area, 0.005 - 0.092 * 0.042) < 1e-14);
        // Iz = (0.05·0.1³ − 0.042·0.092³)/12
        assert!(rel(p.iz, (0.05e-3 - 0.042 * 0.092f64.powi(3)) / 12.0) < 1e-14);
        assert!(p.iz > p.iy, "depth along local y must give the larger Iz");
        // Bredt: 4·(0.096·0.046)²·0.004 / (2·(0.096+0.046))
        let j = 4.0 * (0.096f64 * 0.046).powi(2) * 0.004 / (2.0 * 0.142);
        assert!(rel(p.j, j) < 1e-14);
        assert!(p.j < p.ip);
    }

    #[test]
    fn thin_box_tends_to_thin_wall_second_moment() {
        // For t → 0: Iz ≈ t h²(h/6 + b/2) (thin-walled box), relative error O(t/h).
        let (h, b, t) = (0.2, 0.1, 1e-5);
        let p = Section::RectangularHollow {
            height: h,
            width: b,
            wall: t,
        }
        .properties()
        .unwrap();
        let thin = t * h * h * (h / 6.0 + b / 2.0);
        assert!(rel(p.iz, thin) < 1e-3);
    }

    #[test]
    fn i_and_channel_against_composite_rectangles() {
        let (h, b, tw, tf) = (0.2, 0.1, 0.006, 0.01);
        let i = Section::ISection {
            height: h,
            width: b,
            web: tw,
            flange: tf,
        }
        .properties()
        .unwrap();
        // parallel-axis sum for Iz of the I: two flanges + web
        let d = (h - tf) / 2.0;
        let iz =
            2.0 * (b * tf.powi(3) / 12.0 + b * tf * d * d) + tw * (h - 2.0 * tf).powi(3) / 12.0;
        assert!(rel(i.iz, iz) < 1e-12);
        let c = Section::Channel {
            height: h,
            width: b,
            web: tw,
            flange: tf,
        }
        .properties()
        .unwrap();
        // Same material placement along y: the channel and the I share A and Iz.
        assert!(rel(c.area, i.area) < 1e-14);
        assert!(rel(c.iz, i.iz) < 1e-12);
        // The channel's flanges are off-centre: its Iy (about the centroid) differs,
        // and must be below the Iy of the flanges about the web's face.
        let iy_face = 2.0 * tf * b.powi(3) / 3.0 + (h - 2.0 * tf) * tw.powi(3) / 3.0;
        assert!(c.iy > 0.0 && c.iy < iy_face);
        assert!(c.j > 0.0 && i.j > 0.0);
    }

    #[test]
    fn invalid_sections_are_typed_errors() {
        let e = Section::RectangularHollow {
            height: 0.1,
            width: 0.05,
            wall: 0.025,
        }
        .properties()
        .unwrap_err();
        assert!(matches!(e, SectionError::WallTooThick { .. }));
        let e = Section::Explicit {
            area: 1.0,
            iy: -1.0,
            iz: 1.0,
            j: 1.0,
            ip: None,
            shear_area_y: None,
            shear_area_z: None,
        }
        .properties()
        .unwrap_err();
        assert!(matches!(e, SectionError::NonPositive { what: "iy", .. }));
        let e = Section::ISection {
            height: 0.1,
            width: 0.05,
            web: f64::NAN,
            flange: 0.01,
        }
        .properties()
        .unwrap_err();
        assert!(matches!(e, SectionError::NonPositive { .. }));
    }

    #[test]
    fn serde_round_trip_with_kind_tag() {
        let s: Section = toml::from_str(
            "kind = \"rectangular_hollow\"\nheight = 0.1\nwidth = 0.05\nwall = 0.004",
        )
        .unwrap();
        assert_eq!(
            s,
            Section::RectangularHollow {
                height: 0.1,
                width: 0.05,
                wall: 0.004
            }
        );
    }
}
