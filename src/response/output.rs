//! The files and the console table of `mountopt response`: `response.json` (everything,
//! SI, units stated), `response.csv` (per speed and component the force on the body per
//! mount and axis), `response-force.svg` (transmitted force against speed per mount, log
//! scale, components distinguished, their RMS sum dashed) and the idle table.
//!
//! Amplitudes are phasor magnitudes (N, m, m/s²); `peak` is `max_t |F(t)|`; `rms` rows are
//! the RMS over the components (module docs of [`super::sweep`]).

use super::sweep::{MountAmplitude, MountRms, ResponseSweep, SweepPoint};
use crate::excitation::{Excitation, Frequency};
use crate::io::{csv_bytes, Output};
use crate::model::Problem;
use serde::Serialize;

/// What went wrong writing the outputs.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A JSON document.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The CSV table.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// The plot.
    #[error("plotting: {0}")]
    Plot(String),
}

#[derive(Serialize)]
struct Units {
    speed: &'static str,
    frequency: &'static str,
    force: &'static str,
    deflection: &'static str,
    acceleration: &'static str,
    cg_displacement: &'static str,
    cg_acceleration: &'static str,
}

const UNITS: Units = Units {
    speed: "rpm",
    frequency: "Hz",
    force: "N (amplitude per vehicle axis; force_peak_n = max over a cycle of |F(t)|)",
    deflection: "m (amplitude per vehicle axis)",
    acceleration: "m/s^2 (engine side, amplitude per vehicle axis)",
    cg_displacement: "m for x, y, z; rad for rx, ry, rz (amplitudes)",
    cg_acceleration: "m/s^2 for x, y, z; rad/s^2 for rx, ry, rz (amplitudes)",
};

#[derive(Serialize)]
struct ComponentInfo {
    label: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    order: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    frequency_hz: Option<f64>,
    sources: Vec<String>,
}

#[derive(Serialize)]
struct Speed<'a> {
    rpm: f64,
    components: &'a [SweepPoint],
    rms: Vec<MountRms>,
}

#[derive(Serialize)]
struct Report<'a> {
    kind: &'static str,
    problem: &'a str,
    units: Units,
    rms: &'static str,
    mounts: Vec<&'a str>,
    components: Vec<ComponentInfo>,
    damping_ratio: f64,
    idle: Speed<'a>,
    sweep: Vec<Speed<'a>>,
}

/// The component labels, e.g. `order 1.5 (firing)`.
pub fn labels(excitation: &Excitation) -> Vec<String> {
    excitation.components.iter().map(|c| c.label()).collect()
}

/// `response.json`.
pub fn json(
    problem: &Problem,
    excitation: &Excitation,
    s: &ResponseSweep,
) -> serde_json::Result<Output> {
    let nc = s.components();
    let report = Report {
        kind: "response",
        problem: &problem.name,
        units: UNITS,
        rms:
            "sqrt(sum over components of amplitude^2 / 2) per axis; resultant = sqrt(sum over axes)",
        mounts: problem
            .layout
            .mounts
            .iter()
            .map(|m| m.name.as_str())
            .collect(),
        components: excitation
            .components
            .iter()
            .map(|c| ComponentInfo {
                label: c.label(),
                order: match c.frequency {
                    Frequency::Order(q) => Some(q),
                    Frequency::Fixed(_) => None,
                },
                frequency_hz: match c.frequency {
                    Frequency::Fixed(f) => Some(f),
                    Frequency::Order(_) => None,
                },
                sources: c.terms.iter().map(|t| t.source.clone()).collect(),
            })
            .collect(),
        damping_ratio: excitation.damping_ratio,
        idle: Speed {
            rpm: s.idle_rpm,
            components: &s.idle,
            rms: ResponseSweep::rms_of(&s.idle),
        },
        sweep: (0..s.rpm.len())
            .map(|r| Speed {
                rpm: s.rpm[r],
                components: &s.points[r * nc..(r + 1) * nc],
                rms: s.rms(r),
            })
            .collect(),
    };
    Output::json("response.json", &report)
}

/// `response.csv`: per speed, one row per component (`quantity = amplitude`: the force's
/// amplitude per axis and its peak) and one RMS row (`quantity = rms`: RMS per axis and
/// the resultant RMS).
pub fn csv(
    problem: &Problem,
    excitation: &Excitation,
    s: &ResponseSweep,
) -> Result<Output, csv::Error> {
    let mut header = vec![
        "rpm".to_string(),
        "component".into(),
        "quantity".into(),
        "f_hz".into(),
    ];
    for m in &problem.layout.mounts {
        for c in ["fx_n", "fy_n", "fz_n", "f_n"] {
            header.push(format!("{}_{c}", m.name));
        }
    }
    let labels = labels(excitation);
    let num = |v: f64| format!("{v:.6e}");
    let mut rows = Vec::new();
    for r in 0..s.rpm.len() {
        for (c, label) in labels.iter().enumerate() {
            let p = s.point(r, c);
            let mut row = vec![
                format!("{}", p.rpm),
                label.clone(),
                "amplitude".into(),
                format!("{:.6}", p.f_hz),
            ];
            for m in &p.mounts {
                row.extend(m.force_n.iter().map(|v| num(*v)));
                row.push(num(m.force_peak_n));
            }
            rows.push(row);
        }
        let mut row = vec![
            format!("{}", s.rpm[r]),
            "all".into(),
            "rms".into(),
            String::new(),
        ];
        for m in s.rms(r) {
            row.extend(m.force_n.iter().map(|v| num(*v)));
            row.push(num(m.force_n_resultant));
        }
        rows.push(row);
    }
    Ok(Output::new("response.csv", csv_bytes(header, rows)?))
}

/// The idle table: per mount and component the force on the body (amplitudes per axis,
/// peak) and the engine-side acceleration, then the RMS over components.
pub fn idle_table(problem: &Problem, excitation: &Excitation, s: &ResponseSweep) -> String {
    use std::fmt::Write;
    let labels = labels(excitation);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Forced response at idle ({} rpm): force on the body per mount, N (amplitudes; peak = max over a cycle of |F(t)|), engine-side acceleration, m/s^2",
        s.idle_rpm
    );
    let w = labels.iter().map(|l| l.len()).max().unwrap_or(0).max(12);
    let _ = writeln!(
        t,
        "{:<14} {:<w$} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "mount", "component", "f (Hz)", "Fx", "Fy", "Fz", "peak", "|a|"
    );
    let rms = ResponseSweep::rms_of(&s.idle);
    for (i, m) in problem.layout.mounts.iter().enumerate() {
        for (c, label) in labels.iter().enumerate() {
            let p = &s.idle[c];
            let a: &MountAmplitude = &p.mounts[i];
            let acc = a
                .acceleration_m_s2
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt();
            let _ = writeln!(
                t,
                "{:<14} {:<w$} {:>8.2} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.4}",
                m.name,
                label,
                p.f_hz,
                a.force_n[0],
                a.force_n[1],
                a.force_n[2],
                a.force_peak_n,
                acc
            );
        }
        let r = &rms[i];
        let acc = r
            .acceleration_m_s2
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        let _ = writeln!(
            t,
            "{:<14} {:<w$} {:>8} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.4}",
            m.name,
            "all (RMS)",
            "",
            r.force_n[0],
            r.force_n[1],
            r.force_n[2],
            r.force_n_resultant,
            acc
        );
    }
    t
}

/// Every output file of a sweep.
pub fn outputs(
    problem: &Problem,
    excitation: &Excitation,
    s: &ResponseSweep,
) -> Result<Vec<Output>, OutputError> {
    let svg = super::plot::force_svg(problem, excitation, s).map_err(OutputError::Plot)?;
    Ok(vec![
        json(problem, excitation, s)?,
        csv(problem, excitation, s)?,
        Output::new("response-force.svg", svg.into_bytes()),
    ])
}
