//! The rate curves of the frequency-dependent mounts: per mount a CSV and an SVG plot of
//! `|K*|(f)` and the loss angle `δ = atan(K″/K′)` along u, v, w over a log frequency
//! axis, with the modes' frequencies and the idle firing frequency marked.
//!
//! Written by `mountopt analyze --out DIR` as `rates-<mount>.csv` / `rates-<mount>.svg`
//! for every mount with at least one frequency-dependent law (a static mount's curve is
//! a flat line). Rates in the problem file's stiffness unit (named in the headers), loss
//! angles in degrees, frequencies in Hz; the grid is [`GRID_POINTS`] log-spaced points
//! from [`GRID_FROM_HZ`] to the larger of 200 Hz and 3 × the idle firing frequency.

use crate::analysis::Analysis;
use crate::io::{csv_bytes, Output, OutputError};
use crate::model::{Mount, Problem};
use crate::units::Units;

/// Points of the frequency grid.
pub const GRID_POINTS: usize = 241;
/// Lowest frequency of the grid, Hz.
pub const GRID_FROM_HZ: f64 = 0.5;

/// The log-spaced frequency grid up to `to_hz`, Hz.
pub fn grid(to_hz: f64) -> Vec<f64> {
    let (a, b) = (GRID_FROM_HZ.ln(), to_hz.max(2.0 * GRID_FROM_HZ).ln());
    (0..GRID_POINTS)
        .map(|i| (a + (b - a) * i as f64 / (GRID_POINTS - 1) as f64).exp())
        .collect()
}

/// A file-name-safe form of a mount name.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `|K*|` (file units) and the loss angle (deg) of each axis at each frequency.
fn curves(m: &Mount, grid: &[f64], k_unit: f64) -> Vec<[(f64, f64); 3]> {
    grid.iter()
        .map(|&f| {
            let k = m.rate.dynamic_stiffness(f);
            [0, 1, 2].map(|a| (k[a].norm() / k_unit, k[a].im.atan2(k[a].re).to_degrees()))
        })
        .collect()
}

/// Whether axes `a` and `b` have the same curve of quantity `which` (0: `|K*|`, 1: the
/// loss angle) to plotting precision.
fn same_curve(data: &[[(f64, f64); 3]], a: usize, b: usize, which: usize) -> bool {
    let q = |r: &[(f64, f64); 3], i: usize| if which == 0 { r[i].0 } else { r[i].1 };
    data.iter()
        .all(|r| (q(r, a) - q(r, b)).abs() <= 1e-9 * q(r, a).abs().max(1e-9))
}

/// The CSV of one mount's curves: `frequency_hz`, then per axis the storage rate, the
/// magnitude and the loss angle.
pub fn mount_csv(m: &Mount, units: &Units, grid: &[f64]) -> Result<Vec<u8>, csv::Error> {
    let ku = units.stiffness_to_si();
    let s = units.stiffness_symbol().replace('/', "_per_");
    let mut header = vec!["frequency_hz".to_string()];
    for a in ["u", "v", "w"] {
        header.push(format!("storage_{a}_{s}"));
        header.push(format!("magnitude_{a}_{s}"));
        header.push(format!("loss_angle_{a}_deg"));
    }
    let rows = grid.iter().map(|&f| {
        let k = m.rate.dynamic_stiffness(f);
        let mut row = vec![format!("{f:.6}")];
        for a in 0..3 {
            row.push(format!("{:.6}", k[a].re / ku));
            row.push(format!("{:.6}", k[a].norm() / ku));
            row.push(format!("{:.4}", k[a].im.atan2(k[a].re).to_degrees()));
        }
        row
    });
    csv_bytes(&header, rows)
}

/// The SVG plot of one mount's curves (two panels: `|K*|` and the loss angle).
pub fn mount_svg(
    m: &Mount,
    units: &Units,
    grid: &[f64],
    modes_hz: &[f64],
    idle_hz: f64,
) -> Result<String, String> {
    let mut svg = String::new();
    draw(m, units, grid, modes_hz, idle_hz, &mut svg)?;
    Ok(svg)
}

/// One mount's curves and the plot's reference frequencies.
struct Curves<'a> {
    m: &'a Mount,
    grid: &'a [f64],
    data: Vec<[(f64, f64); 3]>,
    /// The directions with a rate.
    axes: Vec<usize>,
    modes_hz: &'a [f64],
    idle_hz: f64,
}

fn draw(
    m: &Mount,
    units: &Units,
    grid: &[f64],
    modes_hz: &[f64],
    idle_hz: f64,
    svg: &mut String,
) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let c = Curves {
        m,
        grid,
        data: curves(m, grid, units.stiffness_to_si()),
        axes: (0..3).filter(|&a| m.rate.static_rate(a) > 0.0).collect(),
        modes_hz,
        idle_hz,
    };
    let peak = |i: usize| {
        c.data
            .iter()
            .flat_map(|r| {
                c.axes
                    .iter()
                    .map(move |&a| if i == 0 { r[a].0 } else { r[a].1 })
            })
            .fold(0.0, f64::max)
    };
    let root = SVGBackend::with_string(svg, (960, 720)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root
        .titled(
            &format!("Mount {:?}: dynamic stiffness and loss angle", m.name),
            ("sans-serif", 22),
        )
        .map_err(|x| e(&x))?;
    let (top, bottom) = root.split_vertically(400);
    let unit = units.stiffness_symbol();
    panel(&c, &top, 0, peak(0) * 1.1, &format!("|K*| ({unit})"))?;
    panel(
        &c,
        &bottom,
        1,
        (peak(1) * 1.15).max(5.0),
        "loss angle (deg)",
    )?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// One panel: `|K*|` (`which = 0`) or the loss angle (`1`) of each direction, the modes
/// dashed and the idle firing frequency solid.
fn panel(
    c: &Curves,
    area: &plotters::drawing::DrawingArea<plotters::backend::SVGBackend, plotters::coord::Shift>,
    which: usize,
    ymax: f64,
    ydesc: &str,
) -> Result<(), String> {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let (f0, f1) = (c.grid[0], c.grid[c.grid.len() - 1]);
    // Axis colours: distinct from each other and from the black/grey reference lines.
    let colors = [
        RGBColor(0, 90, 181),
        RGBColor(220, 50, 32),
        RGBColor(0, 140, 70),
    ];
    let names = ["u", "v", "w"];
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((f0..f1).log_scale(), 0.0..ymax)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("frequency (Hz)")
        .y_desc(ydesc)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;
    for &a in &c.axes {
        // Axes with the same curve are drawn once and labelled together ("u = w").
        if c.axes
            .iter()
            .any(|&b| b < a && same_curve(&c.data, a, b, which))
        {
            continue;
        }
        let mut shown = names[a].to_string();
        for &b in c
            .axes
            .iter()
            .filter(|&&b| b > a && same_curve(&c.data, a, b, which))
        {
            shown.push_str(" = ");
            shown.push_str(names[b]);
        }
        let color = colors[a];
        let pts = c
            .grid
            .iter()
            .zip(&c.data)
            .map(|(&f, r)| (f, if which == 0 { r[a].0 } else { r[a].1 }));
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(format!("{shown} ({})", c.m.rate.law(a).name()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    let grey = RGBColor(110, 110, 110);
    for (j, &f) in c
        .modes_hz
        .iter()
        .enumerate()
        .filter(|(_, f)| **f >= f0 && **f <= f1)
    {
        let s = chart
            .draw_series(DashedLineSeries::new(
                vec![(f, 0.0), (f, ymax)],
                4,
                4,
                grey.stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
        if j == 0 {
            s.label("modes (dashed)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
        }
    }
    let idle = c.idle_hz;
    if idle >= f0 && idle <= f1 {
        chart
            .draw_series(LineSeries::new(
                vec![(idle, 0.0), (idle, ymax)],
                BLACK.stroke_width(2),
            ))
            .map_err(|x| e(&x))?
            .label(format!("idle firing {idle:.1} Hz"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    Ok(())
}

/// The files of every frequency-dependent mount (none when every mount is static).
pub fn outputs(problem: &Problem, a: &Analysis) -> Result<Vec<Output>, OutputError> {
    let idle = problem.firing_frequency_hz();
    let g = grid((3.0 * idle).max(200.0));
    let modes: Vec<f64> = a.modes.iter().map(|m| m.frequency_hz).collect();
    let mut out = Vec::new();
    for m in &problem.layout.mounts {
        if m.rate.is_frequency_independent() {
            continue;
        }
        let stem = file_stem(&m.name);
        out.push(Output::new(
            format!("rates-{stem}.csv"),
            mount_csv(m, &problem.units, &g)?,
        ));
        let svg = mount_svg(m, &problem.units, &g, &modes, idle).map_err(OutputError::Plot)?;
        out.push(Output::new(format!("rates-{stem}.svg"), svg.into_bytes()));
    }
    Ok(out)
}
