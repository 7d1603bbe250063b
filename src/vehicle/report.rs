//! `mountopt vehicle`: runs the stages (thesis chapter 6) and the transmissibility sweep
//! (chapter 7), and renders them as text tables (like the thesis's Tables 7 and 8), CSV
//! (the `csv` crate: mount names are quoted where needed), JSON and an SVG plot; [`outputs`]
//! gives every file of `mountopt vehicle --out` as a named output.
//!
//! Reading the stage table: one column per stage (1 powertrain on grounded mounts, 2 +
//! frame held at the suspension points, 3 + suspension springs, 4 + unsprung masses and
//! tyres), one row per powertrain mode (the six modes with the largest kinetic-energy
//! share in the powertrain DOFs, ascending); each cell is `frequency Hz share% dominant`.
//! The `margin` row is the 6th share minus the 7th (a small margin means a frame or
//! suspension mode competes with a powertrain mode), the `MAC` rows the best mass-
//! weighted match of each mode with a stage-1 mode.

use super::coupled::{
    assemble_stage, solve_stage_below, stage1_shapes, variant_name, PowertrainMode, StageResult,
};
use super::eigen::lambda_to_hz;
use super::own_rates::powertrain_modes_at_own_rates;
use super::spec::{VehicleError, VehicleModel, CUTOFF_FACTOR};
use super::transmissibility::{peaks, HarmonicModel, Peak, SweepResult};
use crate::io::{csv_bytes, Output, OutputError};
use crate::model::{ModalRates, Problem};
use crate::problem::raw_vehicle::FrameVariant;
use serde::Serialize;
use std::fmt::Write;

/// One stage of one frame variant.
#[derive(Debug, Clone, Serialize)]
pub struct StageReport {
    /// Stage 1–4.
    pub stage: u8,
    /// `"flexible"` or `"rigid"`.
    pub frame: &'static str,
    /// The six powertrain modes, ascending.
    pub powertrain_modes: Vec<PowertrainMode>,
    /// 6th minus 7th largest powertrain share, percentage points.
    pub margin_percent: Option<f64>,
    /// All modes up to `modes_up_to_hz`, Hz.
    pub modes_hz: Vec<f64>,
    /// Powertrain share of each of those modes, %.
    pub modes_powertrain_percent: Vec<f64>,
    /// Share of each of those modes' strain energy in the mounts, %.
    pub modes_mount_strain_percent: Vec<f64>,
    /// Degrees of freedom of the stage model.
    pub dofs: usize,
    /// The mount rates of `powertrain_modes`: `static`, `at_frequency`, or `at_mode`
    /// (each powertrain mode at its own rates; the list of all modes, the margin and the
    /// transmissibility keep the static rates).
    pub modal_rates: &'static str,
    /// `at_mode`: stage solves per powertrain mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_solves: Option<Vec<u32>>,
}

/// The transmissibility of one frame variant (complete vehicle, stage 4).
#[derive(Debug, Clone, Serialize)]
pub struct TransmissibilityReport {
    /// `"flexible"` or `"rigid"`.
    pub frame: &'static str,
    /// Modes kept in the superposition (plus the static residual).
    pub kept_modes: usize,
    /// Local maxima per mount (three highest each).
    pub peaks: Vec<Peak>,
    /// Mount names, column order of the sweep.
    pub mounts: Vec<String>,
    /// The sweep.
    #[serde(skip)]
    pub sweep: SweepResult,
}

/// Everything `mountopt vehicle` prints.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleReport {
    /// Problem name.
    pub problem: String,
    /// Frame structural mass Σ ρ A L, kg.
    pub frame_mass_kg: f64,
    /// Idle firing frequency, Hz.
    pub idle_firing_hz: f64,
    /// Isolation limit `upper_limit_factor × f_idle`, Hz.
    pub isolation_limit_hz: f64,
    /// Stage results.
    pub stages: Vec<StageReport>,
    /// Transmissibility per frame variant.
    pub transmissibility: Vec<TransmissibilityReport>,
}

fn stage_report(r: &StageResult, limit_hz: f64) -> StageReport {
    let f: Vec<f64> = r
        .modes
        .eigenvalues
        .iter()
        .map(|&l| lambda_to_hz(l))
        .collect();
    let keep = f.iter().take_while(|&&x| x <= limit_hz).count();
    let shares = super::coupled::powertrain_shares(
        &r.modes.shapes.columns(0, keep).into_owned(),
        &r.system.m_powertrain,
    );
    StageReport {
        stage: r.system.stage,
        frame: variant_name(r.system.variant),
        powertrain_modes: r.selection.modes.clone(),
        margin_percent: r.selection.margin_percent,
        modes_hz: f[..keep].to_vec(),
        modes_powertrain_percent: shares,
        modes_mount_strain_percent: (0..keep)
            .map(|j| super::coupled::mount_strain_energy_percent(&r.system, &r.modes, j))
            .collect(),
        dofs: r.system.k.nrows(),
        modal_rates: "static",
        rate_solves: None,
    }
}

/// Transmissibility of stage 4 (`result` must be a stage-4 result).
pub fn transmissibility(
    problem: &Problem,
    vehicle: &VehicleModel,
    result: &StageResult,
) -> Result<TransmissibilityReport, VehicleError> {
    let t = &vehicle.transmissibility;
    let n = result.system.k.nrows();
    let force = t.force(n, &problem.powertrain.cg);
    let model = HarmonicModel::new(
        &result.system,
        &result.modes,
        &force,
        CUTOFF_FACTOR * t.to_hz,
        t.modal_damping,
        t.mount_loss_factor,
    )?;
    let sweep = model.sweep(&t.frequencies_hz());
    let names: Vec<String> = problem
        .layout
        .mounts
        .iter()
        .map(|m| m.name.clone())
        .collect();
    Ok(TransmissibilityReport {
        frame: variant_name(result.system.variant),
        kept_modes: model.kept_modes(),
        peaks: peaks(&sweep, &names, 3),
        mounts: names,
        sweep,
    })
}

/// Runs stages `1..=4` for both variants (`all_stages`) or stage 4 of the chosen variant
/// only, and the transmissibility of every variant run.
pub fn evaluate(
    problem: &Problem,
    vehicle: &VehicleModel,
    all_stages: bool,
) -> Result<VehicleReport, VehicleError> {
    let s1 = stage1_shapes(problem, vehicle)?;
    let variants: Vec<FrameVariant> = if all_stages {
        vec![FrameVariant::Flexible, FrameVariant::Rigid]
    } else {
        vec![vehicle.variant]
    };
    let mut stages = Vec::new();
    let mut trans = Vec::new();
    for v in variants {
        let list: &[u8] = if all_stages { &[1, 2, 3, 4] } else { &[4] };
        for &s in list {
            let r = solve_stage_below(
                assemble_stage(problem, vehicle, s, v)?,
                &s1,
                vehicle.modal_limit_hz(),
            )?;
            let mut rep = stage_report(&r, vehicle.modes_up_to_hz);
            rep.frame = variant_name(v);
            rep.modal_rates = problem.criteria.modal_rates.name();
            if crate::modal_rates::effective(problem) == ModalRates::AtMode {
                let (modes, solves) = powertrain_modes_at_own_rates(
                    problem,
                    vehicle,
                    &r,
                    &s1,
                    vehicle.modal_limit_hz(),
                )?;
                rep.powertrain_modes = modes;
                rep.rate_solves = Some(solves);
            }
            stages.push(rep);
            if s == 4 {
                trans.push(transmissibility(problem, vehicle, &r)?);
            }
        }
    }
    let frame_mass_kg = vehicle.frame.build()?.structural_mass();
    Ok(VehicleReport {
        problem: problem.name.clone(),
        frame_mass_kg,
        idle_firing_hz: problem.firing_frequency_hz(),
        isolation_limit_hz: problem.upper_limit_hz(),
        stages,
        transmissibility: trans,
    })
}

/// The text report: per variant a stage table (Tables 7/8 style), then peaks.
pub fn text(rep: &VehicleReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: frame mass {:.3} kg, idle firing {:.2} Hz, isolation limit {:.2} Hz",
        rep.problem, rep.frame_mass_kg, rep.idle_firing_hz, rep.isolation_limit_hz
    );
    for frame in ["flexible", "rigid"] {
        let st: Vec<&StageReport> = rep.stages.iter().filter(|x| x.frame == frame).collect();
        if st.is_empty() {
            continue;
        }
        let rates = match st[0].modal_rates {
            "at_mode" => ", each at its own mount rates (modal_rates = at_mode)",
            "at_frequency" => ", mount rates at modal_frequency_hz",
            _ => "",
        };
        let _ = writeln!(
            s,
            "\nPowertrain modes, {frame} frame (Hz, powertrain kinetic-energy share %, dominant DOF){rates}"
        );
        let _ = write!(s, "{:<8}", "mode");
        for x in &st {
            let _ = write!(s, "{:>22}", format!("stage {}", x.stage));
        }
        let _ = writeln!(s);
        for i in 0..6 {
            let _ = write!(s, "{:<8}", i + 1);
            for x in &st {
                let m = &x.powertrain_modes[i];
                let _ = write!(
                    s,
                    "{:>22}",
                    format!(
                        "{:7.2} {:5.1}% {:<2}",
                        m.frequency_hz, m.powertrain_energy_percent, m.dominant
                    )
                );
            }
            let _ = writeln!(s);
        }
        let _ = write!(s, "{:<8}", "margin");
        for x in &st {
            let v = x
                .margin_percent
                .map_or("-".to_string(), |m| format!("{m:.1} pts"));
            let _ = write!(s, "{v:>22}");
        }
        let _ = writeln!(s);
        let _ = write!(s, "{:<8}", "mount SE");
        for x in &st {
            let v: Vec<String> = x
                .powertrain_modes
                .iter()
                .map(|m| format!("{:.0}", m.mount_strain_energy_percent))
                .collect();
            let _ = write!(s, "  [{}]", v.join(" "));
        }
        let _ = writeln!(s);
        let _ = write!(s, "{:<8}", "MAC");
        for x in &st {
            let v: Vec<String> = x
                .powertrain_modes
                .iter()
                .map(|m| format!("{}:{:.2}", m.stage1_mode, m.mac))
                .collect();
            let _ = write!(s, "  [{}]", v.join(" "));
        }
        let _ = writeln!(s);
        for x in &st {
            let _ = writeln!(
                s,
                "stage {} ({} DOF): {} modes up to the listing limit",
                x.stage,
                x.dofs,
                x.modes_hz.len()
            );
        }
    }
    for t in &rep.transmissibility {
        let _ = writeln!(
            s,
            "\nTransmissibility |u_frame|/|u_engine|, {} frame ({} modes + static residual); peaks:",
            t.frame, t.kept_modes
        );
        for p in &t.peaks {
            let _ = writeln!(
                s,
                "  {:<12} {:8.2} Hz  ratio {:9.4}  force {:9.3} N",
                p.mount, p.frequency_hz, p.ratio, p.force_n
            );
        }
    }
    s
}

/// The files of `mountopt vehicle --out DIR`: `vehicle.json`, `stages.csv`,
/// `modes.csv`, and per frame variant `transmissibility_<frame>.csv`,
/// `transmitted_force_<frame>.csv` and `transmissibility_<frame>.svg`; the `chosen`
/// variant's ratio is also `transmissibility.csv`.
pub fn outputs(rep: &VehicleReport, chosen: FrameVariant) -> Result<Vec<Output>, OutputError> {
    let mut files = vec![
        Output::json("vehicle.json", rep)?,
        Output::new("stages.csv", stages_csv(rep)?),
        Output::new("modes.csv", modes_csv(rep)?),
    ];
    let chosen = variant_name(chosen);
    for t in &rep.transmissibility {
        let ratio = sweep_csv(t, false)?;
        if t.frame == chosen {
            files.push(Output::new("transmissibility.csv", ratio.clone()));
        }
        files.push(Output::new(
            format!("transmissibility_{}.csv", t.frame),
            ratio,
        ));
        files.push(Output::new(
            format!("transmitted_force_{}.csv", t.frame),
            sweep_csv(t, true)?,
        ));
        let svg = plot_svg(t, rep.idle_firing_hz, rep.isolation_limit_hz)
            .map_err(|e| OutputError::Plot(format!("transmissibility_{}.svg: {e}", t.frame)))?;
        files.push(Output::new(
            format!("transmissibility_{}.svg", t.frame),
            svg,
        ));
    }
    Ok(files)
}

/// `stages.csv`: one row per (frame, stage, powertrain mode).
pub fn stages_csv(rep: &VehicleReport) -> Result<Vec<u8>, csv::Error> {
    let header = [
        "frame",
        "stage",
        "rank",
        "mode",
        "frequency_hz",
        "powertrain_energy_percent",
        "dominant",
        "stage1_mode",
        "mac",
        "mount_strain_energy_percent",
        "margin_percent",
    ];
    let rows = rep.stages.iter().flat_map(|x| {
        x.powertrain_modes.iter().enumerate().map(move |(i, m)| {
            [
                x.frame.to_string(),
                x.stage.to_string(),
                (i + 1).to_string(),
                m.mode.to_string(),
                m.frequency_hz.to_string(),
                m.powertrain_energy_percent.to_string(),
                m.dominant.to_string(),
                m.stage1_mode.to_string(),
                m.mac.to_string(),
                m.mount_strain_energy_percent.to_string(),
                x.margin_percent.map_or(String::new(), |v| v.to_string()),
            ]
        })
    });
    csv_bytes(header, rows)
}

/// `modes.csv`: every mode up to the limit, per frame and stage.
pub fn modes_csv(rep: &VehicleReport) -> Result<Vec<u8>, csv::Error> {
    let header = [
        "frame",
        "stage",
        "mode",
        "frequency_hz",
        "powertrain_energy_percent",
        "mount_strain_energy_percent",
    ];
    let rows = rep.stages.iter().flat_map(|x| {
        x.modes_hz
            .iter()
            .zip(&x.modes_powertrain_percent)
            .zip(&x.modes_mount_strain_percent)
            .enumerate()
            .map(move |(i, ((f, e), se))| {
                [
                    x.frame.to_string(),
                    x.stage.to_string(),
                    (i + 1).to_string(),
                    f.to_string(),
                    e.to_string(),
                    se.to_string(),
                ]
            })
    });
    csv_bytes(header, rows)
}

/// A sweep as CSV: `frequency_hz`, then one column per mount (`values` = ratio or force).
/// Mount names are quoted where CSV needs it.
pub fn sweep_csv(t: &TransmissibilityReport, force: bool) -> Result<Vec<u8>, csv::Error> {
    let header = std::iter::once("frequency_hz").chain(t.mounts.iter().map(String::as_str));
    let v = if force {
        &t.sweep.force_n
    } else {
        &t.sweep.ratio
    };
    let rows = t.sweep.frequencies_hz.iter().enumerate().map(|(i, f)| {
        std::iter::once(f.to_string()).chain(v.iter().map(move |c| c[i].to_string()))
    });
    csv_bytes(header, rows)
}

/// SVG plot of the transmissibility curves (log ratio vs frequency), with the idle firing
/// frequency and `limit_factor × idle` marked; the SVG document as text.
///
/// Legibility: the mounts' colours are the Okabe–Ito palette without its yellow (distinct
/// for colour-blind readers, none black or grey), each curve has its own marker placed at
/// staggered points, and the reference lines are black (idle firing: solid; the 0.707
/// limit: dashed) over a light grid, so no curve shares a colour with a reference line or
/// the grid. When the curves lie nearly on top of each other (the spread
/// `max_i r_i / min_i r_i − 1` is below [`OVERLAP_SPREAD`] over 90 % of the sweep, as on a
/// rigid frame, where every mount sees nearly the same motion) the plot says so.
pub fn plot_svg(t: &TransmissibilityReport, idle_hz: f64, limit_hz: f64) -> Result<String, String> {
    let mut svg = String::new();
    draw_plot(t, idle_hz, limit_hz, &mut svg)?;
    Ok(svg)
}

/// The spread below which (over 90 % of the sweep) the curves are said to overlap.
pub const OVERLAP_SPREAD: f64 = 0.25;

/// The mounts' line colours (Okabe–Ito without yellow).
const CURVE_COLOURS: [(u8, u8, u8); 6] = [
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
];

/// The 90th percentile over the sweep of the curves' spread `max_i r_i / min_i r_i − 1`
/// (`None` with fewer than two curves or no positive point).
pub fn curve_spread(ratio: &[Vec<f64>]) -> Option<f64> {
    if ratio.len() < 2 {
        return None;
    }
    let n = ratio.iter().map(Vec::len).min().unwrap_or(0);
    let mut spread: Vec<f64> = (0..n)
        .filter_map(|j| {
            let (lo, hi) = ratio.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
                (lo.min(r[j]), hi.max(r[j]))
            });
            (lo > 0.0 && hi.is_finite()).then_some(hi / lo - 1.0)
        })
        .collect();
    if spread.is_empty() {
        return None;
    }
    spread.sort_by(f64::total_cmp);
    Some(spread[((spread.len() - 1) as f64 * 0.9).round() as usize])
}

/// Draw the chart of [`plot_svg`] into `svg`.
fn draw_plot(
    t: &TransmissibilityReport,
    idle_hz: f64,
    limit_hz: f64,
    svg: &mut String,
) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let sw = &t.sweep;
    let (f0, f1) = (
        *sw.frequencies_hz.first().unwrap_or(&1.0),
        *sw.frequencies_hz.last().unwrap_or(&100.0),
    );
    let pos = sw.ratio.iter().flatten().copied().filter(|v| *v > 0.0);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in pos {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        (lo, hi) = (1e-3, 1.0);
    }
    let (lo, hi) = (lo / 2.0, hi.max(1.0) * 2.0);
    let root = SVGBackend::with_string(svg, (960, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Transmissibility |u_frame|/|u_engine|, {} frame", t.frame),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(f0..f1, (lo..hi).log_scale())
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc("frequency (Hz)")
        .y_desc("transmissibility")
        .draw()
        .map_err(|x| e(&x))?;
    let n = sw.frequencies_hz.len();
    let every = (n / 12).max(1);
    let count = t.mounts.len().max(1);
    for (i, (name, r)) in t.mounts.iter().zip(&sw.ratio).enumerate() {
        let (cr, cg, cb) = CURVE_COLOURS[i % CURVE_COLOURS.len()];
        let color = RGBColor(cr, cg, cb);
        let points = sw
            .frequencies_hz
            .iter()
            .copied()
            .zip(r.iter().map(|v| v.max(lo)));
        let series = chart
            .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(name.clone());
        // Markers at staggered points, so curves on top of each other stay apart; the
        // legend shows each curve's line and marker.
        let shift = i * every / count;
        let at = points
            .enumerate()
            .filter(move |(j, _)| j % every == shift)
            .map(|(_, p)| p);
        let style = color.filled();
        macro_rules! marked {
            ($shape:expr) => {{
                series.legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (20, 0)], color.stroke_width(2))
                        + $shape((10, 0))
                });
                chart
                    .draw_series(at.map(|p| EmptyElement::at(p) + $shape((0, 0))))
                    .map_err(|x| e(&x))?;
            }};
        }
        match i % 4 {
            0 => marked!(|c| Circle::new(c, 4, style)),
            1 => marked!(|c| TriangleMarker::new(c, 5, style)),
            2 => marked!(|(x, y): (i32, i32)| Rectangle::new(
                [(x - 4, y - 4), (x + 4, y + 4)],
                style
            )),
            _ => marked!(|c| Cross::new(c, 5, color.stroke_width(2))),
        }
    }
    reference_lines(&mut chart, (f0, f1), (lo, hi), idle_hz, limit_hz)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    if let Some(s) = curve_spread(&sw.ratio).filter(|s| *s < OVERLAP_SPREAD) {
        root.draw(&Text::new(
            format!(
                "The {} curves lie on top of each other (within {:.0} % over 90 % of the sweep): on a {} frame every mount sees nearly the same motion; markers tell them apart.",
                t.mounts.len(),
                s * 100.0,
                t.frame
            ),
            (80, 44),
            ("sans-serif", 13).into_font().color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// The idle firing line (black, solid) and the isolation limit (black, dashed), each with
/// its legend entry, where they fall inside the frequency range.
fn reference_lines<'a, DB: plotters::prelude::DrawingBackend + 'a>(
    chart: &mut plotters::prelude::ChartContext<
        'a,
        DB,
        plotters::prelude::Cartesian2d<
            plotters::coord::types::RangedCoordf64,
            plotters::coord::combinators::LogCoord<f64>,
        >,
    >,
    (f0, f1): (f64, f64),
    (lo, hi): (f64, f64),
    idle_hz: f64,
    limit_hz: f64,
) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Display| x.to_string();
    if (f0..=f1).contains(&idle_hz) {
        chart
            .draw_series(LineSeries::new(
                vec![(idle_hz, lo), (idle_hz, hi)],
                BLACK.stroke_width(2),
            ))
            .map_err(|x| e(&x))?
            .label(format!("idle firing {idle_hz:.1} Hz"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    if (f0..=f1).contains(&limit_hz) {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(limit_hz, lo), (limit_hz, hi)],
                8,
                5,
                BLACK.stroke_width(2),
            ))
            .map_err(|x| e(&x))?
            .label(format!("0.707 x idle {limit_hz:.1} Hz (dashed)"))
            .legend(|(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (8, 0)], BLACK.stroke_width(2))
                    + PathElement::new(vec![(13, 0), (20, 0)], BLACK.stroke_width(2))
            });
    }
    Ok(())
}
