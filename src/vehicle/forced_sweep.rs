//! The engine's excitation (`[excitation]`) on the complete vehicle: every component at
//! its own frequency at every speed of the sweep ([`super::forced`] per frequency), and
//! the files `mountopt vehicle` writes from it.
//!
//! Per speed, component and mount: the engine-side and frame-side (bracket) acceleration
//! amplitudes (vector norms of the complex 3-D amplitudes, m/s²) and the isolation
//! `20 log₁₀(|a_engine| / |a_frame|)` (dB); per response point its acceleration (m/s²).
//! The modes are kept up to [`CUTOFF_FACTOR`] × the highest frequency of the sweep; the
//! modal damping is the transmissibility's (`[vehicle.transmissibility] modal_damping`).
//! Outputs: `vehicle_response.csv`, `vehicle_response.json` and `isolation.svg` (isolation
//! in dB against engine speed, one panel per mount, a colour per component), and the idle
//! table. Units SI.

use super::forced::{ForcedOptions, VehicleForced};
use super::spec::{VehicleError, VehicleModel};
use crate::excitation::Excitation;
use crate::io::{csv_bytes, Output};
use crate::model::Problem;
use nalgebra::Complex;
use serde::Serialize;

/// Modes kept up to this multiple of the sweep's highest frequency.
pub const CUTOFF_FACTOR: f64 = 5.0;

/// One speed and component on the vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehiclePoint {
    /// Engine speed, rpm.
    pub rpm: f64,
    /// Frequency, Hz.
    pub f_hz: f64,
    /// Per mount, the engine-side acceleration amplitude, m/s².
    pub engine_m_s2: Vec<f64>,
    /// Per mount, the frame-side (bracket) acceleration amplitude, m/s².
    pub frame_m_s2: Vec<f64>,
    /// Per mount, the isolation, dB.
    pub isolation_db: Vec<f64>,
    /// Per response point, the acceleration amplitude, m/s².
    pub points_m_s2: Vec<f64>,
}

/// The sweep on the vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleResponse {
    /// Mount names.
    pub mounts: Vec<String>,
    /// Response point names.
    pub points: Vec<String>,
    /// Component labels.
    pub components: Vec<String>,
    /// Modes kept up to, Hz.
    pub cutoff_hz: f64,
    /// Modal damping ratio on the kept modes.
    pub modal_damping: f64,
    /// Per component at idle.
    pub idle: Vec<VehiclePoint>,
    /// `sweep[r * components + c]`.
    pub sweep: Vec<VehiclePoint>,
}

fn norm3(v: &[Complex<f64>; 3]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// The excitation's sweep on `vehicle` (stage 4 of its frame variant).
pub fn run(
    problem: &Problem,
    vehicle: &VehicleModel,
    excitation: &Excitation,
) -> Result<VehicleResponse, VehicleError> {
    let top = excitation
        .components
        .iter()
        .flat_map(|c| excitation.rpm.iter().map(|&r| c.frequency.at(r)))
        .chain(
            excitation
                .components
                .iter()
                .map(|c| c.frequency.at(excitation.idle_rpm)),
        )
        .fold(0.0, f64::max);
    let options = ForcedOptions {
        cutoff_hz: (CUTOFF_FACTOR * top).max(vehicle.modal_limit_hz()),
        modal_damping: vehicle.transmissibility.modal_damping,
    };
    let forced = VehicleForced::with_options(problem, vehicle, &options)?;
    let (mut ws, mut out) = (forced.workspace(), forced.output());
    let mut point =
        |rpm: f64, c: &crate::excitation::Component| -> Result<VehiclePoint, VehicleError> {
            let f = c.frequency.at(rpm);
            forced.solve_into(f, &c.load_at(rpm), &mut ws, &mut out)?;
            let n = forced.mount_count();
            Ok(VehiclePoint {
                rpm,
                f_hz: f,
                engine_m_s2: out.engine_side.iter().map(norm3).collect(),
                frame_m_s2: out.frame_side.iter().map(norm3).collect(),
                isolation_db: (0..n).map(|i| out.isolation_db(i)).collect(),
                points_m_s2: out.points.iter().map(norm3).collect(),
            })
        };
    let idle = excitation
        .components
        .iter()
        .map(|c| point(excitation.idle_rpm, c))
        .collect::<Result<Vec<_>, _>>()?;
    let mut sweep = Vec::with_capacity(excitation.rpm.len() * excitation.components.len());
    for &rpm in &excitation.rpm {
        for c in &excitation.components {
            sweep.push(point(rpm, c)?);
        }
    }
    Ok(VehicleResponse {
        mounts: problem
            .layout
            .mounts
            .iter()
            .map(|m| m.name.clone())
            .collect(),
        points: forced.point_names().to_vec(),
        components: excitation.components.iter().map(|c| c.label()).collect(),
        cutoff_hz: options.cutoff_hz,
        modal_damping: options.modal_damping,
        idle,
        sweep,
    })
}

/// The idle table: per mount and component the engine- and frame-side accelerations and
/// the isolation; per response point its acceleration.
pub fn idle_table(r: &VehicleResponse) -> String {
    use std::fmt::Write;
    let mut t = String::new();
    let rpm = r.idle.first().map_or(0.0, |p| p.rpm);
    let _ = writeln!(t, "Forced response on the vehicle at idle ({rpm} rpm): acceleration amplitudes, m/s^2; isolation = 20 log10(engine side / frame side), dB");
    let w = r
        .components
        .iter()
        .map(|l| l.len())
        .max()
        .unwrap_or(0)
        .max(12);
    let _ = writeln!(
        t,
        "{:<16} {:<w$} {:>8} {:>10} {:>10} {:>9}",
        "mount", "component", "f (Hz)", "engine", "frame", "isolation"
    );
    for (i, m) in r.mounts.iter().enumerate() {
        for (c, label) in r.components.iter().enumerate() {
            let p = &r.idle[c];
            let _ = writeln!(
                t,
                "{:<16} {:<w$} {:>8.2} {:>10.4} {:>10.4} {:>9.1}",
                m, label, p.f_hz, p.engine_m_s2[i], p.frame_m_s2[i], p.isolation_db[i]
            );
        }
    }
    for (j, name) in r.points.iter().enumerate() {
        for (c, label) in r.components.iter().enumerate() {
            let p = &r.idle[c];
            let _ = writeln!(
                t,
                "{:<16} {:<w$} {:>8.2} {:>10.4}",
                format!("point {name}"),
                label,
                p.f_hz,
                p.points_m_s2[j]
            );
        }
    }
    t
}

/// `vehicle_response.csv`: per speed and component, per mount `<m>_engine_m_s2`,
/// `<m>_frame_m_s2`, `<m>_isolation_db`, and per point `<p>_m_s2`.
pub fn csv(r: &VehicleResponse) -> Result<Vec<u8>, csv::Error> {
    let mut header = vec!["rpm".to_string(), "component".into(), "f_hz".into()];
    for m in &r.mounts {
        for c in ["engine_m_s2", "frame_m_s2", "isolation_db"] {
            header.push(format!("{m}_{c}"));
        }
    }
    header.extend(r.points.iter().map(|p| format!("{p}_m_s2")));
    let nc = r.components.len();
    let rows = r.sweep.iter().enumerate().map(|(k, p)| {
        let mut row = vec![
            format!("{}", p.rpm),
            r.components[k % nc].clone(),
            format!("{:.6}", p.f_hz),
        ];
        for i in 0..r.mounts.len() {
            row.push(format!("{:.6e}", p.engine_m_s2[i]));
            row.push(format!("{:.6e}", p.frame_m_s2[i]));
            row.push(format!("{:.3}", p.isolation_db[i]));
        }
        row.extend(p.points_m_s2.iter().map(|v| format!("{v:.6e}")));
        row
    });
    csv_bytes(header, rows)
}

/// `isolation.svg`.
pub fn isolation_svg(problem_name: &str, r: &VehicleResponse) -> Result<String, String> {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let n = r.mounts.len();
    let cols = if n > 1 { 2 } else { 1 };
    let rows = n.div_ceil(cols);
    let nc = r.components.len();
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (1200, 60 + 380 * rows as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root
            .titled(
                &format!(
                    "{problem_name}: isolation of each mount on the vehicle against engine speed"
                ),
                ("sans-serif", 22),
            )
            .map_err(|x| e(&x))?;
        let rpm: Vec<f64> = r.sweep.iter().step_by(nc).map(|p| p.rpm).collect();
        let (r0, r1) = (rpm[0], rpm[rpm.len() - 1]);
        for (i, area) in root.split_evenly((rows, cols)).iter().enumerate().take(n) {
            let vals = r
                .sweep
                .iter()
                .map(|p| p.isolation_db[i])
                .filter(|v| v.is_finite());
            let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let (lo, hi) = ((lo / 10.0).floor() * 10.0, (hi / 10.0).ceil() * 10.0 + 10.0);
            let mut chart = ChartBuilder::on(area)
                .caption(format!("mount {:?}", r.mounts[i]), ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(r0..r1, lo..hi)
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_desc("engine speed (rpm)")
                .y_desc("isolation (dB)")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|x| e(&x))?;
            for (c, label) in r.components.iter().enumerate() {
                let color = crate::html::plots::series(c);
                let pts: Vec<(f64, f64)> = (0..rpm.len())
                    .map(|k| (rpm[k], r.sweep[k * nc + c].isolation_db[i]))
                    .filter(|p| p.1.is_finite())
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .label_font(("sans-serif", 13))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// The files of the sweep.
pub fn outputs(problem_name: &str, r: &VehicleResponse) -> Result<Vec<Output>, String> {
    Ok(vec![
        Output::new("vehicle_response.csv", csv(r).map_err(|e| e.to_string())?),
        Output::json("vehicle_response.json", r).map_err(|e| e.to_string())?,
        Output::new(
            "isolation.svg",
            isolation_svg(problem_name, r)?.into_bytes(),
        ),
    ])
}
