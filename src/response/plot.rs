//! `response-force.svg`: the force each mount transmits to the body against engine speed,
//! one panel per mount, log force axis; per component its resultant peak (a colour each)
//! and the RMS over components (black, dashed); the idle speed marked.

use super::sweep::ResponseSweep;
use crate::excitation::Excitation;
use crate::model::Problem;
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The plot as an SVG document.
pub fn force_svg(
    problem: &Problem,
    excitation: &Excitation,
    s: &ResponseSweep,
) -> Result<String, String> {
    let mut svg = String::new();
    let n = problem.layout.mounts.len();
    let cols = if n > 1 { 2 } else { 1 };
    let rows = n.div_ceil(cols);
    let (w, h) = (1200u32, 60 + 420 * rows as u32);
    {
        let e = |x: &dyn std::fmt::Display| x.to_string();
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root
            .titled(
                &format!(
                    "{}: force transmitted to the body against engine speed",
                    problem.name
                ),
                ("sans-serif", 22),
            )
            .map_err(|x| e(&x))?;
        let areas = root.split_evenly((rows, cols));
        for (i, area) in areas.iter().enumerate().take(n) {
            panel(problem, excitation, s, i, area)?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// Mount `i`'s panel.
fn panel(
    problem: &Problem,
    excitation: &Excitation,
    s: &ResponseSweep,
    i: usize,
    area: &Area,
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let nc = s.components();
    let rms: Vec<f64> = (0..s.rpm.len())
        .map(|r| s.rms(r)[i].force_n_resultant)
        .collect();
    let top = rms
        .iter()
        .copied()
        .chain(s.points.iter().map(|p| p.mounts[i].force_peak_n))
        .fold(0.0, f64::max)
        .max(1e-6);
    // Balanced components are round-off: the axis spans four decades below the top.
    let (lo, hi) = (top * 1e-4, top * 2.0);
    let (r0, r1) = (s.rpm[0], s.rpm[s.rpm.len() - 1]);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("mount {:?}", problem.layout.mounts[i].name),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(r0..r1, (lo..hi).log_scale())
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("engine speed (rpm)")
        .y_desc("force on the body (N)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v}"))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;
    for (c, comp) in excitation.components.iter().enumerate() {
        let color = crate::html::plots::series(c);
        let pts: Vec<(f64, f64)> = (0..s.rpm.len())
            .map(|r| {
                (
                    s.rpm[r],
                    s.points[r * nc + c].mounts[i].force_peak_n.max(lo),
                )
            })
            .collect();
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(format!("{} peak", comp.label()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    let pts: Vec<(f64, f64)> = s
        .rpm
        .iter()
        .zip(&rms)
        .map(|(&r, &v)| (r, v.max(lo)))
        .collect();
    chart
        .draw_series(DashedLineSeries::new(pts, 6, 4, BLACK.stroke_width(2)))
        .map_err(|x| e(&x))?
        .label("all components, RMS")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    let idle = s.idle_rpm;
    if idle >= r0 && idle <= r1 {
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(LineSeries::new(
                vec![(idle, lo), (idle, hi)],
                grey.stroke_width(1),
            ))
            .map_err(|x| e(&x))?
            .label(format!("idle {idle} rpm"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    Ok(())
}
