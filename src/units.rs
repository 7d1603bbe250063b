//! Units declared in a problem file and their conversion to SI.
//!
//! A problem file states the unit of every kind of quantity in its `[units]` table;
//! values are converted to SI (m, kg, N/m, kg·m², rad, N·m) once, at load time, and the
//! core never sees anything else. The factors here multiply a file value to give SI.

use serde::{Deserialize, Serialize};

/// Length unit (positions, CG).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Millimetre.
    #[serde(rename = "mm")]
    Millimetre,
    /// Metre.
    #[serde(rename = "m")]
    Metre,
}

/// Mass unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MassUnit {
    /// Kilogram.
    #[serde(rename = "kg")]
    Kilogram,
    /// Tonne (1000 kg).
    #[serde(rename = "t")]
    Tonne,
}

/// Translational stiffness unit (mount rates).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StiffnessUnit {
    /// Newton per millimetre.
    #[serde(rename = "N/mm")]
    NewtonPerMillimetre,
    /// Newton per metre.
    #[serde(rename = "N/m")]
    NewtonPerMetre,
    /// Kilonewton per metre (= N/mm).
    #[serde(rename = "kN/m")]
    KilonewtonPerMetre,
}

/// Moment-of-inertia unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InertiaUnit {
    /// Kilogram square millimetre.
    #[serde(rename = "kg*mm^2")]
    KilogramSquareMillimetre,
    /// Kilogram square metre.
    #[serde(rename = "kg*m^2")]
    KilogramSquareMetre,
}

/// Angle unit (mount orientations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AngleUnit {
    /// Degree.
    #[serde(rename = "deg")]
    Degree,
    /// Radian.
    #[serde(rename = "rad")]
    Radian,
}

/// Torque unit (engine torque for the torque-reaction load case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum TorqueUnit {
    /// Newton metre (the default).
    #[default]
    #[serde(rename = "N*m")]
    NewtonMetre,
    /// Newton millimetre.
    #[serde(rename = "N*mm")]
    NewtonMillimetre,
}

/// The `[units]` table of a problem file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// Unit of positions and the CG.
    pub length: LengthUnit,
    /// Unit of the powertrain mass.
    pub mass: MassUnit,
    /// Unit of mount rates.
    pub stiffness: StiffnessUnit,
    /// Unit of moments and products of inertia.
    pub inertia: InertiaUnit,
    /// Unit of orientation angles.
    pub angle: AngleUnit,
    /// Unit of `engine.max_torque` (default `N*m`).
    #[serde(default, skip_serializing_if = "is_default_torque")]
    pub torque: TorqueUnit,
}

fn is_default_torque(t: &TorqueUnit) -> bool {
    *t == TorqueUnit::default()
}

impl Units {
    /// SI units: m, kg, N/m, kg·m², rad, N·m.
    pub const SI: Units = Units {
        length: LengthUnit::Metre,
        mass: MassUnit::Kilogram,
        stiffness: StiffnessUnit::NewtonPerMetre,
        inertia: InertiaUnit::KilogramSquareMetre,
        angle: AngleUnit::Radian,
        torque: TorqueUnit::NewtonMetre,
    };

    /// Metres per file length unit.
    pub fn length_to_si(&self) -> f64 {
        match self.length {
            LengthUnit::Millimetre => 1e-3,
            LengthUnit::Metre => 1.0,
        }
    }
    /// Kilograms per file mass unit.
    pub fn mass_to_si(&self) -> f64 {
        match self.mass {
            MassUnit::Kilogram => 1.0,
            MassUnit::Tonne => 1e3,
        }
    }
    /// N/m per file stiffness unit.
    pub fn stiffness_to_si(&self) -> f64 {
        match self.stiffness {
            StiffnessUnit::NewtonPerMillimetre | StiffnessUnit::KilonewtonPerMetre => 1e3,
            StiffnessUnit::NewtonPerMetre => 1.0,
        }
    }
    /// kg·m² per file inertia unit.
    pub fn inertia_to_si(&self) -> f64 {
        match self.inertia {
            InertiaUnit::KilogramSquareMillimetre => 1e-6,
            InertiaUnit::KilogramSquareMetre => 1.0,
        }
    }
    /// Radians per file angle unit.
    pub fn angle_to_si(&self) -> f64 {
        match self.angle {
            AngleUnit::Degree => std::f64::consts::PI / 180.0,
            AngleUnit::Radian => 1.0,
        }
    }
    /// N·m per file torque unit.
    pub fn torque_to_si(&self) -> f64 {
        match self.torque {
            TorqueUnit::NewtonMetre => 1.0,
            TorqueUnit::NewtonMillimetre => 1e-3,
        }
    }
    /// Human-readable symbols, e.g. for table headers.
    pub fn length_symbol(&self) -> &'static str {
        match self.length {
            LengthUnit::Millimetre => "mm",
            LengthUnit::Metre => "m",
        }
    }
    /// Symbol of the stiffness unit.
    pub fn stiffness_symbol(&self) -> &'static str {
        match self.stiffness {
            StiffnessUnit::NewtonPerMillimetre => "N/mm",
            StiffnessUnit::NewtonPerMetre => "N/m",
            StiffnessUnit::KilonewtonPerMetre => "kN/m",
        }
    }
    /// Symbol of the angle unit.
    pub fn angle_symbol(&self) -> &'static str {
        match self.angle {
            AngleUnit::Degree => "deg",
            AngleUnit::Radian => "rad",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_match_definitions() {
        let u = Units {
            length: LengthUnit::Millimetre,
            mass: MassUnit::Tonne,
            stiffness: StiffnessUnit::NewtonPerMillimetre,
            inertia: InertiaUnit::KilogramSquareMillimetre,
            angle: AngleUnit::Degree,
            torque: TorqueUnit::NewtonMillimetre,
        };
        assert_eq!(u.length_to_si(), 1e-3);
        assert_eq!(u.mass_to_si(), 1e3);
        assert_eq!(u.stiffness_to_si(), 1e3);
        assert_eq!(u.inertia_to_si(), 1e-6);
        assert!((u.angle_to_si() * 180.0 - std::f64::consts::PI).abs() < 1e-15);
        assert_eq!(u.torque_to_si(), 1e-3);
        let si = Units::SI;
        assert_eq!(
            si.length_to_si() * si.stiffness_to_si() * si.inertia_to_si(),
            1.0
        );
    }
}
