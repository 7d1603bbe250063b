//! The report's plots: SVG documents drawn with `plotters` (SVG backend), each given a
//! `<title>` naming it (the first child of its `<svg>`, what a browser shows as the
//! plot's tooltip and what the checks count) and stripped of its namespace URL, so the
//! page carries no `http` address at all (HTML5 parses inline `<svg>` without it).
//!
//! Colours: data series take [`SERIES`] (the Okabe–Ito colour-blind-safe palette, less
//! black and yellow); reference lines (limits, firing frequency) are black or grey and
//! dashed, so a curve is never the colour of a reference. Every axis is labelled with
//! its unit. Frequencies in Hz, deflections in mm, KE shares in %.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Data-series colours (Okabe–Ito: blue, orange, bluish green, vermillion, reddish
/// purple, sky blue), then darker variants for more than six series.
pub const SERIES: [RGBColor; 9] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 70, 110),
    RGBColor(140, 90, 0),
    RGBColor(0, 95, 70),
];

/// The colour of series `i`.
pub fn series(i: usize) -> RGBColor {
    SERIES[i % SERIES.len()]
}

/// Reference-line colours: black (idle firing), dark grey (isolation limit), mid grey
/// (lower limit, other limits).
const REF_DARK: RGBColor = RGBColor(90, 90, 90);
const REF_MID: RGBColor = RGBColor(140, 140, 140);
const FONT: &str = "sans-serif";

/// A plot error (plotters' message).
pub type PlotResult<T> = Result<T, String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Give `svg` its `<title>` and drop the namespace attribute (no URL in the page).
pub fn finish(svg: &str, title: &str) -> String {
    let svg = svg.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    let escaped = title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    match svg.find('>') {
        Some(i) => format!(
            "{} role=\"img\">\n<title>{escaped}</title>{}",
            &svg[..i],
            &svg[i + 1..]
        ),
        None => svg,
    }
}

/// Draw into an SVG of `size` pixels with `draw`, then [`finish`] it with `title`.
fn svg_with<F>(size: (u32, u32), title: &str, draw: F) -> PlotResult<String>
where
    F: FnOnce(&DrawingArea<SVGBackend, Shift>) -> PlotResult<()>,
{
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(finish(&s, title))
}

fn text_style(size: u32, color: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle {
        // plotters' SVG backend writes a font of size s as s / 1.24 px; undo that.
        font: (FONT, f64::from(size) * 1.24).into_font(),
        color: color.to_backend_color(),
        pos: Pos::new(h, v),
    }
}

/// White → blue colour scale for a share in % (clamped to 0..100).
fn heat(p: f64) -> RGBColor {
    let t = (p / 100.0).clamp(0.0, 1.0).powf(0.7);
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(lerp(255.0, 8.0), lerp(255.0, 69.0), lerp(255.0, 148.0))
}

/// KED heatmap: modes (columns, with their frequencies in Hz) × coordinates (rows),
/// each cell the KE share in % (written in the cell, colour from white 0 % to blue 100 %).
pub fn ked_heatmap(
    title: &str,
    coordinates: &[String],
    frequencies_hz: &[f64],
    percent_by_mode: &[Vec<f64>],
) -> PlotResult<String> {
    let (nm, nc) = (percent_by_mode.len(), coordinates.len());
    let (cw, ch, left, top) = (78i32, 30i32, 90i32, 78i32);
    let w = (left + cw * nm as i32 + 120) as u32;
    let h = (top + ch * nc as i32 + 50) as u32;
    svg_with((w, h), title, |root| {
        let black = RGBColor(0, 0, 0);
        root.draw(&Text::new(
            title.to_string(),
            (10, 8),
            text_style(16, black, HPos::Left, VPos::Top),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            "mode (frequency, Hz)",
            (left + cw * nm as i32 / 2, 32),
            text_style(13, black, HPos::Center, VPos::Top),
        ))
        .map_err(err)?;
        for (j, col) in percent_by_mode.iter().enumerate() {
            let x0 = left + cw * j as i32;
            let f = frequencies_hz.get(j).copied().unwrap_or(f64::NAN);
            root.draw(&Text::new(
                format!("{} ({f:.2})", j + 1),
                (x0 + cw / 2, top - 8),
                text_style(12, black, HPos::Center, VPos::Bottom),
            ))
            .map_err(err)?;
            for (k, p) in col.iter().enumerate().take(nc) {
                let y0 = top + ch * k as i32;
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + cw, y0 + ch)],
                    heat(*p).filled(),
                ))
                .map_err(err)?;
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + cw, y0 + ch)],
                    RGBColor(220, 220, 220).stroke_width(1),
                ))
                .map_err(err)?;
                let tc = if *p > 55.0 { WHITE } else { black };
                // No "-0.0": shares that round to zero are zero.
                let shown = if p.abs() < 0.05 { 0.0 } else { *p };
                root.draw(&Text::new(
                    format!("{shown:.1}"),
                    (x0 + cw / 2, y0 + ch / 2),
                    text_style(13, tc, HPos::Center, VPos::Center),
                ))
                .map_err(err)?;
            }
        }
        for (k, c) in coordinates.iter().enumerate() {
            root.draw(&Text::new(
                c.clone(),
                (left - 10, top + ch * k as i32 + ch / 2),
                text_style(13, black, HPos::Right, VPos::Center),
            ))
            .map_err(err)?;
        }
        root.draw(&Text::new(
            "coordinate",
            (10, top + ch * nc as i32 + 14),
            text_style(12, black, HPos::Left, VPos::Top),
        ))
        .map_err(err)?;
        // Colour bar, KE share in %.
        let bx = left + cw * nm as i32 + 30;
        let steps = 20;
        let bh = ch * nc as i32;
        for s in 0..steps {
            let p = 100.0 * (steps - 1 - s) as f64 / (steps - 1) as f64;
            let y0 = top + bh * s / steps;
            root.draw(&Rectangle::new(
                [(bx, y0), (bx + 16, top + bh * (s + 1) / steps)],
                heat(p).filled(),
            ))
            .map_err(err)?;
        }
        for (p, y) in [(100, top), (50, top + bh / 2), (0, top + bh)] {
            root.draw(&Text::new(
                format!("{p}"),
                (bx + 22, y),
                text_style(11, black, HPos::Left, VPos::Center),
            ))
            .map_err(err)?;
        }
        root.draw(&Text::new(
            "KE share (%)",
            (bx - 6, top - 8),
            text_style(11, black, HPos::Left, VPos::Bottom),
        ))
        .map_err(err)?;
        Ok(())
    })
}

/// The band limits of the modes plot, Hz.
#[derive(Debug, Clone, Copy)]
pub struct Band {
    /// Lower limit `f_lo` and where it comes from (`None`: not drawn).
    pub lower_hz: Option<f64>,
    /// Upper limit (`factor × idle`).
    pub upper_hz: f64,
    /// Its factor (0.707 by default).
    pub factor: f64,
    /// Idle firing frequency.
    pub idle_hz: f64,
}

/// One set of six frequencies for [`modes_band`].
pub struct ModeSet<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Frequencies, Hz, ascending.
    pub frequencies_hz: &'a [f64],
}

/// The modes against the band: each mode's frequency (x, Hz) on its own row (y, mode
/// number), the band between `f_lo` and `factor × idle` shaded, and the lower limit,
/// the isolation limit and the idle firing frequency as dashed/solid reference lines.
/// Several sets (e.g. before and after) are drawn side by side on each row.
pub fn modes_band(title: &str, sets: &[ModeSet], band: Band) -> PlotResult<String> {
    let fmax = sets
        .iter()
        .flat_map(|s| s.frequencies_hz.iter().copied())
        .fold(band.idle_hz, f64::max);
    let x1 = (fmax * 1.12).ceil();
    let n = sets
        .iter()
        .map(|s| s.frequencies_hz.len())
        .max()
        .unwrap_or(6);
    svg_with((760, 340), title, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 21))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..x1, 0.4..(n as f64 + 0.6))
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_desc("frequency (Hz)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_desc("mode")
            .y_labels(n + 1)
            .y_label_formatter(&|y| {
                if (y - y.round()).abs() < 1e-9 && *y >= 1.0 {
                    format!("{}", y.round() as i64)
                } else {
                    String::new()
                }
            })
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(err)?;
        let lo = band.lower_hz.unwrap_or(0.0);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(lo, 0.4), (band.upper_hz, n as f64 + 0.6)],
                RGBColor(0, 158, 115).mix(0.10).filled(),
            )))
            .map_err(err)?
            .label(format!("band {lo:.1}–{:.2} Hz (shaded)", band.upper_hz))
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 5), (x + 20, y + 5)],
                    RGBColor(0, 158, 115).mix(0.25).filled(),
                )
            });
        let mut refs = vec![
            (
                band.idle_hz,
                format!("idle firing {:.2} Hz", band.idle_hz),
                BLACK,
                0u32,
            ),
            (
                band.upper_hz,
                format!("{} × idle {:.2} Hz", band.factor, band.upper_hz),
                REF_DARK,
                6,
            ),
        ];
        if let Some(l) = band.lower_hz {
            refs.push((l, format!("f_lo {l:.2} Hz"), REF_MID, 3));
        }
        for (f, label, color, dash) in refs {
            vline(&mut chart, f, 0.4, n as f64 + 0.6, color, dash, label)?;
        }
        let k = sets.len().max(1) as f64;
        for (s, set) in sets.iter().enumerate() {
            let color = series(s);
            let dy = if k > 1.0 {
                0.18 * (s as f64 - (k - 1.0) / 2.0) * 2.0 / (k - 1.0)
            } else {
                0.0
            };
            let pts: Vec<(f64, f64)> = set
                .frequencies_hz
                .iter()
                .enumerate()
                .map(|(j, f)| (*f, j as f64 + 1.0 - dy))
                .collect();
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 5, color.filled())))
                .map_err(err)?
                .label(set.label.to_string())
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
            chart
                .draw_series(pts.iter().map(|(f, y)| {
                    EmptyElement::at((*f, *y))
                        + Text::new(
                            format!("{f:.2}"),
                            (9, 0),
                            text_style(11, color, HPos::Left, VPos::Center),
                        )
                }))
                .map_err(err)?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)
    })
}

/// The legend box every plot of the page uses, at `position`.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> PlotResult<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(180, 180, 180))
        .label_font((FONT, 15))
        .draw()
        .map_err(err)
}

/// A vertical reference line at `x` from `y0` to `y1`, solid (`dash` 0) or dashed.
fn vline<'a, DB: DrawingBackend + 'a, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
    x: f64,
    y0: Y::ValueType,
    y1: Y::ValueType,
    color: RGBColor,
    dash: u32,
    label: String,
) -> PlotResult<()>
where
    Y: Ranged,
    Y::ValueType: Clone + 'static,
{
    let style = color.stroke_width(2);
    let anno = if dash == 0 {
        chart
            .draw_series(LineSeries::new(vec![(x, y0), (x, y1)], style))
            .map_err(|e| e.to_string())?
    } else {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x, y0), (x, y1)],
                dash * 2,
                dash * 2,
                style,
            ))
            .map_err(|e| e.to_string())?
    };
    // The legend shows a dashed line dashed (two strokes), a solid one solid.
    anno.label(label).legend(move |(x, y)| {
        let s = color.stroke_width(2);
        let gap = if dash == 0 { 0 } else { 5 };
        EmptyElement::at((x, y))
            + PathElement::new(vec![(0, 0), (8, 0)], s)
            + PathElement::new(vec![(8 + gap, 0), (20, 0)], s)
    });
    Ok(())
}

/// The torque roll axis against the crank axis, seen along the crank axis: the crank
/// axis is the centre, a direction `d` is drawn at radius = its angle from the crank
/// axis (degrees) in the direction it leans (towards the plot's two vehicle axes `e2`,
/// `e3`); rings every 5° (or 10°, 20°).
pub fn tra_target(title: &str, crank: [f64; 3], items: &[(&str, [f64; 3])]) -> PlotResult<String> {
    let (e1, e2, e3, n2, n3) = crank_basis(crank);
    let polar: Vec<(String, f64, f64, f64)> = items
        .iter()
        .map(|(name, d)| {
            let d = unit(*d);
            let s = if dot(d, e1) < 0.0 { -1.0 } else { 1.0 };
            let d = [s * d[0], s * d[1], s * d[2]];
            let theta = dot(d, e1).clamp(-1.0, 1.0).acos().to_degrees();
            let phi = dot(d, e3).atan2(dot(d, e2));
            (
                name.to_string(),
                theta,
                theta * phi.cos(),
                theta * phi.sin(),
            )
        })
        .collect();
    let rmax = polar.iter().map(|p| p.1).fold(1.0, f64::max);
    let step = if rmax <= 15.0 {
        5.0
    } else if rmax <= 40.0 {
        10.0
    } else {
        20.0
    };
    let r = ((rmax * 1.15) / step).ceil() * step;
    // Plot area 440 × 440 px: 12 + 52 + 440 + 12 wide, 12 + caption + 440 + 42 + 12 high.
    svg_with((516, 540), title, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 21))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(52)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_desc(format!("angle from crank axis towards {n2} (deg)"))
            .y_desc(format!("angle from crank axis towards {n3} (deg)"))
            .light_line_style(WHITE)
            .draw()
            .map_err(err)?;
        let mut ring = step;
        while ring <= r + 1e-9 {
            let pts: Vec<(f64, f64)> = (0..=90)
                .map(|i| {
                    let a = i as f64 / 90.0 * std::f64::consts::TAU;
                    (ring * a.cos(), ring * a.sin())
                })
                .collect();
            chart
                .draw_series(LineSeries::new(pts, RGBColor(200, 200, 200)))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{ring:.0}°"),
                    (
                        ring * std::f64::consts::FRAC_1_SQRT_2,
                        ring * std::f64::consts::FRAC_1_SQRT_2,
                    ),
                    text_style(11, REF_MID, HPos::Left, VPos::Bottom),
                )))
                .map_err(err)?;
            ring += step;
        }
        chart
            .draw_series(std::iter::once(Cross::new(
                (0.0, 0.0),
                8,
                BLACK.stroke_width(2),
            )))
            .map_err(err)?
            .label("crank axis (centre)")
            .legend(|(x, y)| Cross::new((x + 10, y), 6, BLACK.stroke_width(2)));
        for (i, (name, theta, x, y)) in polar.iter().enumerate() {
            let color = series(i);
            chart
                .draw_series(LineSeries::new(
                    vec![(0.0, 0.0), (*x, *y)],
                    color.stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Circle::new((*x, *y), 6, color.filled())))
                .map_err(err)?
                .label(format!("{name}: {theta:.2}° from crank"))
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft)
    })
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

/// The crank axis `e1` and two vehicle axes orthogonalised against it, with names.
fn crank_basis(crank: [f64; 3]) -> ([f64; 3], [f64; 3], [f64; 3], String, String) {
    let e1 = unit(crank);
    let main = (0..3)
        .max_by(|&a, &b| e1[a].abs().total_cmp(&e1[b].abs()))
        .unwrap_or(0);
    let names = ["+x", "+y", "+z"];
    let others: Vec<usize> = (0..3).filter(|&i| i != main).collect();
    let axis = |i: usize| {
        let mut a = [0.0; 3];
        a[i] = 1.0;
        let p = dot(a, e1);
        unit([a[0] - p * e1[0], a[1] - p * e1[1], a[2] - p * e1[2]])
    };
    let e2 = axis(others[0]);
    let e3 = {
        let c = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        // Keep e3 pointing along the second remaining vehicle axis.
        if c[others[1]] < 0.0 {
            [-c[0], -c[1], -c[2]]
        } else {
            c
        }
    };
    (
        e1,
        e2,
        e3,
        names[others[0]].to_string(),
        names[others[1]].to_string(),
    )
}

/// The angle in degrees between two axes (sign of either ignored).
pub fn axis_angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(unit(a), unit(b))
        .abs()
        .clamp(0.0, 1.0)
        .acos()
        .to_degrees()
}

/// Grouped bars: per group (e.g. a mount) one bar per component (e.g. u, v, w), signed
/// values; `y_desc` names the quantity with its unit.
pub fn grouped_bars(
    title: &str,
    groups: &[String],
    components: &[&str],
    values: &[Vec<f64>],
    y_desc: &str,
) -> PlotResult<String> {
    let ng = groups.len().max(1);
    let nc = components.len().max(1);
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for v in values.iter().flatten() {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let pad = ((hi - lo) * 0.15).max(1e-9);
    let (lo, hi) = (if lo < 0.0 { lo - pad } else { 0.0 }, hi + pad);
    let width = (180 + 110 * ng as u32).clamp(520, 900);
    svg_with((width, 340), title, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 21))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..ng as f64, lo..hi)
            .map_err(err)?;
        let names = groups.to_vec();
        chart
            .configure_mesh()
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .y_desc(y_desc)
            .x_labels(2 * ng + 1)
            .x_label_formatter(&|x| {
                let i = (x - 0.5).round();
                if (x - 0.5 - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .disable_x_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                vec![(0.0, 0.0), (ng as f64, 0.0)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
        let bw = 0.8 / nc as f64;
        for (c, comp) in components.iter().enumerate() {
            let color = series(c);
            chart
                .draw_series(values.iter().enumerate().map(|(g, v)| {
                    let x0 = g as f64 + 0.1 + bw * c as f64;
                    let y = v.get(c).copied().unwrap_or(0.0);
                    Rectangle::new([(x0, 0.0), (x0 + bw * 0.9, y)], color.filled())
                }))
                .map_err(err)?
                .label(comp.to_string())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled())
                });
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    })
}

/// The convergence curve: best objective J against evaluations (log x; log y when
/// every J is positive, else linear), as the step function it is.
pub fn convergence(title: &str, evaluations: &[f64], best: &[f64]) -> PlotResult<String> {
    let n = evaluations.len().min(best.len());
    let x0 = evaluations.first().copied().unwrap_or(1.0).max(1.0);
    let x1 = evaluations.iter().copied().fold(x0 * 10.0, f64::max) * 1.2;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in &best[..n] {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let mut pts = Vec::with_capacity(2 * n + 1);
    for i in 0..n {
        if i > 0 {
            pts.push((evaluations[i].max(x0), best[i - 1]));
        }
        pts.push((evaluations[i].max(x0), best[i]));
    }
    if let Some(last) = best[..n].last() {
        pts.push((x1 / 1.2, *last));
    }
    let color = series(0);
    svg_with((760, 340), title, |root| {
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(title, (FONT, 21))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(70);
        let xr = (x0..x1).log_scale();
        let xf = |x: &f64| format!("{x:.0}");
        if lo > 0.0 && hi / lo > 20.0 {
            let mut chart = builder
                .build_cartesian_2d(xr, ((lo / 1.5)..(hi * 1.5)).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .label_style((FONT, 15))
                .axis_desc_style((FONT, 16))
                .x_desc("evaluations (log scale)")
                .x_label_formatter(&xf)
                .y_desc("best objective J (log scale)")
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(err)?;
        } else {
            let pad = ((hi - lo) * 0.08).max(1e-9);
            let mut chart = builder
                .build_cartesian_2d(xr, (lo - pad)..(hi + pad))
                .map_err(err)?;
            chart
                .configure_mesh()
                .label_style((FONT, 15))
                .axis_desc_style((FONT, 16))
                .x_desc("evaluations (log scale)")
                .x_label_formatter(&xf)
                .y_desc("best objective J")
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(err)?;
        }
        Ok(())
    })
}

/// A design variable for [`variables`].
pub struct Variable<'a> {
    /// Name, e.g. `front.ku`.
    pub name: &'a str,
    /// Value in file units.
    pub value: f64,
    /// Its unit (empty for a catalogue index).
    pub unit: &'a str,
    /// Normalised search coordinate, 0 = lower bound, 1 = upper bound.
    pub u: f64,
}

/// Distance from a bound (in normalised coordinates) below which a variable is drawn
/// (and listed) as at its bound.
pub const AT_BOUND: f64 = 1e-3;

/// The design variables in their bounds: one row per variable, a track from the lower
/// (0) to the upper bound (1) in the search's normalised coordinate, the variable's
/// position on it (vermillion when within [`AT_BOUND`] of a bound) and its value.
pub fn variables(title: &str, vars: &[Variable]) -> PlotResult<String> {
    let (left, row, top, track) = (170i32, 20i32, 56i32, 360i32);
    let h = (top + row * vars.len() as i32 + 46) as u32;
    svg_with((680, h), title, |root| {
        let black = RGBColor(0, 0, 0);
        root.draw(&Text::new(
            title.to_string(),
            (10, 8),
            text_style(16, black, HPos::Left, VPos::Top),
        ))
        .map_err(err)?;
        for (t, label) in [(0.0, "lower bound"), (0.5, "0.5"), (1.0, "upper bound")] {
            let x = left + (t * track as f64) as i32;
            root.draw(&Text::new(
                label,
                (x, top - 6),
                text_style(11, REF_DARK, HPos::Center, VPos::Bottom),
            ))
            .map_err(err)?;
        }
        for (i, v) in vars.iter().enumerate() {
            let y = top + row * i as i32 + row / 2;
            root.draw(&Text::new(
                v.name.to_string(),
                (left - 10, y),
                text_style(12, black, HPos::Right, VPos::Center),
            ))
            .map_err(err)?;
            root.draw(&Rectangle::new(
                [(left, y - 3), (left + track, y + 3)],
                RGBColor(225, 225, 225).filled(),
            ))
            .map_err(err)?;
            let at = v.u < AT_BOUND || v.u > 1.0 - AT_BOUND;
            let color = if at { series(3) } else { series(0) };
            let x = left + (v.u.clamp(0.0, 1.0) * track as f64).round() as i32;
            root.draw(&Circle::new((x, y), 6, color.filled()))
                .map_err(err)?;
            root.draw(&Text::new(
                format!(
                    "{} {}{}",
                    fmt_sig(v.value),
                    v.unit,
                    if at { "  at bound" } else { "" }
                ),
                (left + track + 14, y),
                text_style(
                    12,
                    if at { series(3) } else { black },
                    HPos::Left,
                    VPos::Center,
                ),
            ))
            .map_err(err)?;
        }
        root.draw(&Text::new(
            "normalised search coordinate u (0 = lower bound, 1 = upper bound; rates on the scale of their bounds, log by default)",
            (10, top + row * vars.len() as i32 + 16),
            text_style(11, REF_DARK, HPos::Left, VPos::Top),
        ))
        .map_err(err)?;
        Ok(())
    })
}

/// A number to 4 significant figures, plainly written.
pub fn fmt_sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

/// One output's distribution for [`histogram`].
pub struct Distribution<'a> {
    /// Plot title.
    pub title: &'a str,
    /// Axis label with unit.
    pub x_desc: &'a str,
    /// Bin edges `lo`, `hi` and counts of equal bins.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Counts.
    pub counts: &'a [u64],
    /// Lower and upper limits.
    pub limits: (Option<f64>, Option<f64>),
    /// Mean.
    pub mean: f64,
}

/// Re-bin `counts` over `lo..hi` into at most `bins` bins spanning the occupied range;
/// returns `(edges lo, bin width, counts)`.
pub fn rebin(lo: f64, hi: f64, counts: &[u64], bins: usize) -> (f64, f64, Vec<u64>) {
    let n = counts.len();
    let first = counts.iter().position(|c| *c > 0).unwrap_or(0);
    let last = counts
        .iter()
        .rposition(|c| *c > 0)
        .unwrap_or(n.saturating_sub(1));
    let w = (hi - lo) / n.max(1) as f64;
    let span = last + 1 - first;
    let group = span.div_ceil(bins.max(1)).max(1);
    let out: Vec<u64> = counts[first..=last.max(first).min(n.saturating_sub(1))]
        .chunks(group)
        .map(|c| c.iter().sum())
        .collect();
    (lo + w * first as f64, w * group as f64, out)
}

/// A histogram of one output with its limits (dashed grey; an off-scale limit is named
/// with an arrow at the edge) and its mean (solid black).
pub fn histogram(d: &Distribution) -> PlotResult<String> {
    let (x0, bw, bins) = rebin(d.lo, d.hi, d.counts, 40);
    let x1 = x0 + bw * bins.len() as f64;
    let span = (x1 - x0).max(1e-12);
    let (mut a, mut b) = (x0 - 0.05 * span, x1 + 0.05 * span);
    // A limit near the data widens the axis to show it; a far one is named at the edge.
    for l in [d.limits.0, d.limits.1].into_iter().flatten() {
        if l < a && a - l < 0.5 * span {
            a = l - 0.05 * span;
        }
        if l > b && l - b < 0.5 * span {
            b = l + 0.05 * span;
        }
    }
    let top = bins.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.25;
    svg_with((420, 250), d.title, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(d.title, (FONT, 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(a..b, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_desc(d.x_desc)
            .y_desc("samples")
            .x_labels(5)
            .y_labels(4)
            .y_label_formatter(&|y| format!("{y:.0}"))
            .disable_x_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(err)?;
        let color = series(0);
        chart
            .draw_series(bins.iter().enumerate().map(|(i, c)| {
                let l = x0 + bw * i as f64;
                Rectangle::new([(l, 0.0), (l + bw, *c as f64)], color.mix(0.8).filled())
            }))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                vec![(d.mean, 0.0), (d.mean, top)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
        for (row, (l, name)) in [(d.limits.0, "lower limit"), (d.limits.1, "upper limit")]
            .into_iter()
            .enumerate()
        {
            let Some(l) = l else { continue };
            let ty = top * (0.97 - 0.09 * row as f64);
            if l >= a && l <= b {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(l, 0.0), (l, top)],
                        6,
                        4,
                        REF_DARK.stroke_width(2),
                    ))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!(" {name} {} ", fmt_sig(l)),
                        (l, ty),
                        // Written on the side of the line away from the nearer edge.
                        text_style(
                            10,
                            REF_DARK,
                            if l < (a + b) / 2.0 {
                                HPos::Left
                            } else {
                                HPos::Right
                            },
                            VPos::Top,
                        ),
                    )))
                    .map_err(err)?;
            } else {
                let (x, h, arrow) = if l < a {
                    (a, HPos::Left, "◀ ")
                } else {
                    (b, HPos::Right, "")
                };
                let tail = if l > b { " ▶" } else { "" };
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{arrow}{name} {} off scale{tail}", fmt_sig(l)),
                        (x, ty),
                        text_style(10, REF_DARK, h, VPos::Top),
                    )))
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}

/// A set of curves over frequency for [`sweep`].
pub struct Sweep<'a> {
    /// Plot title (also its `<title>`).
    pub title: &'a str,
    /// y-axis label with unit.
    pub y_desc: &'a str,
    /// Frequencies, Hz.
    pub frequencies_hz: &'a [f64],
    /// Curve names (mounts).
    pub names: &'a [String],
    /// One curve per name.
    pub curves: &'a [Vec<f64>],
    /// Idle firing frequency and the isolation limit, Hz.
    pub idle_hz: f64,
    /// `factor × idle`, Hz.
    pub limit_hz: f64,
    /// Draw the unit line (transmissibility 1).
    pub unit_line: bool,
}

/// Two curves *overlap* when they are within [`OVERLAP`] of each other (relative to
/// the larger) at [`OVERLAP_SHARE`] of the frequencies or more: on a log plot they are
/// then one line to the eye.
pub fn overlaps(a: &[f64], b: &[f64]) -> bool {
    let n = a.len().min(b.len());
    if n == 0 {
        return false;
    }
    let close = a
        .iter()
        .zip(b)
        .filter(|(x, y)| {
            let m = x.abs().max(y.abs());
            m == 0.0 || (x.abs() - y.abs()).abs() / m < OVERLAP
        })
        .count();
    close as f64 >= OVERLAP_SHARE * n as f64
}

/// Which curves overlap another one ([`overlaps`]).
pub fn overlapping(curves: &[Vec<f64>]) -> Vec<bool> {
    (0..curves.len())
        .map(|i| (0..curves.len()).any(|j| j != i && overlaps(&curves[i], &curves[j])))
        .collect()
}

/// Relative closeness of two overlapping curves.
pub const OVERLAP: f64 = 0.10;
/// Share of the frequencies at which they must be that close.
pub const OVERLAP_SHARE: f64 = 0.8;

/// The title of a [`sweep`] plot: its base title, plus a note when curves overlap.
pub fn sweep_title(base: &str, curves: &[Vec<f64>]) -> String {
    if overlapping(curves).iter().any(|x| *x) {
        format!("{base} (overlapping curves marked with symbols)")
    } else {
        base.to_string()
    }
}

/// Curves over frequency (log y), distinct colours per mount and, when the curves lie
/// within [`OVERLAP`] of each other, a distinct marker shape per mount at staggered
/// frequencies and a note in the title; reference lines black (idle) and grey dashed
/// (isolation limit), and the unit line dotted.
pub fn sweep(s: &Sweep) -> PlotResult<String> {
    let f = s.frequencies_hz;
    let (f0, f1) = (
        f.first().copied().unwrap_or(1.0),
        f.last().copied().unwrap_or(100.0),
    );
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in s.curves.iter().flatten().filter(|v| **v > 0.0) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !lo.is_finite() {
        (lo, hi) = (1e-3, 1.0);
    }
    let (lo, hi) = (lo / 2.0, hi.max(1.0) * 2.0);
    let marked = overlapping(s.curves);
    let caption = sweep_title(s.title, s.curves);
    svg_with((900, 460), &caption, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(&caption, (FONT, 21))
            .margin(12)
            .margin_right(34)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(f0..f1, (lo..hi).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_desc("frequency (Hz)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_desc(s.y_desc)
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(err)?;
        let nc = s.curves.len().max(1);
        for (i, (name, c)) in s.names.iter().zip(s.curves).enumerate() {
            let color = series(i);
            let pts: Vec<(f64, f64)> = f.iter().copied().zip(c.iter().map(|v| v.max(lo))).collect();
            let overlap = marked[i];
            if overlap {
                // Markers at staggered indices, so each mount's are visible.
                let every = (pts.len() / 12).max(1);
                let offset = every * i / nc;
                let marks: Vec<(f64, f64)> =
                    pts.iter().skip(offset).step_by(every).copied().collect();
                draw_marks(&mut chart, &marks, i, color)?;
            }
            let anno = chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(err)?;
            if overlap {
                anno.label(name.clone())
                    .legend(move |(x, y)| marker((x + 10, y), i, color));
            } else {
                anno.label(name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        if s.unit_line {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(f0, 1.0), (f1, 1.0)],
                    2,
                    4,
                    REF_MID.stroke_width(1),
                ))
                .map_err(err)?
                .label("ratio 1")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], REF_MID));
        }
        for (x, label, color, dash) in [
            (
                s.idle_hz,
                format!("idle firing {:.1} Hz", s.idle_hz),
                BLACK,
                0,
            ),
            (
                s.limit_hz,
                format!("isolation limit {:.1} Hz", s.limit_hz),
                REF_DARK,
                6,
            ),
        ] {
            if x >= f0 && x <= f1 {
                vline(&mut chart, x, lo, hi, color, dash, label)?;
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    })
}

/// Marker shape `i` (circle, triangle, square, cross, …) at pixel `p`.
fn marker<DB: DrawingBackend>(
    p: (i32, i32),
    i: usize,
    color: RGBColor,
) -> DynElement<'static, DB, (i32, i32)> {
    let s = color.stroke_width(2);
    match i % 4 {
        0 => Circle::new(p, 5, s).into_dyn(),
        1 => TriangleMarker::new(p, 6, s).into_dyn(),
        2 => Rectangle::new([(p.0 - 4, p.1 - 4), (p.0 + 4, p.1 + 4)], s).into_dyn(),
        _ => Cross::new(p, 5, s).into_dyn(),
    }
}

fn draw_marks<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<DB, Cartesian2d<X, Y>>,
    marks: &[(f64, f64)],
    i: usize,
    color: RGBColor,
) -> PlotResult<()> {
    let s = color.stroke_width(2);
    let r = match i % 4 {
        0 => chart
            .draw_series(marks.iter().map(|p| Circle::new(*p, 5, s)))
            .map(|_| ()),
        1 => chart
            .draw_series(marks.iter().map(|p| TriangleMarker::new(*p, 6, s)))
            .map(|_| ()),
        2 => chart
            .draw_series(
                marks
                    .iter()
                    .map(|p| EmptyElement::at(*p) + Rectangle::new([(-4, -4), (4, 4)], s)),
            )
            .map(|_| ()),
        _ => chart
            .draw_series(marks.iter().map(|p| Cross::new(*p, 5, s)))
            .map(|_| ()),
    };
    r.map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finish_puts_the_title_first_and_drops_the_namespace_url() {
        let svg = svg_with((50, 40), "a <b> & c", |_| Ok(())).unwrap();
        assert!(!svg.contains("http"), "{svg}");
        let open = svg.find('>').unwrap();
        assert!(svg[..open].starts_with("<svg") && svg[..open].ends_with("role=\"img\""));
        assert!(svg[open + 1..]
            .trim_start()
            .starts_with("<title>a &lt;b&gt; &amp; c</title>"));
    }

    #[test]
    fn rebin_keeps_every_sample_and_spans_the_occupied_bins() {
        let mut counts = vec![0u64; 4096];
        for (i, c) in counts.iter_mut().enumerate().skip(1000).take(1500) {
            *c = (i % 7) as u64;
        }
        let total: u64 = counts.iter().sum();
        let (x0, w, bins) = rebin(0.0, 4096.0, &counts, 40);
        assert_eq!(bins.iter().sum::<u64>(), total);
        assert!(bins.len() <= 40);
        // Bin 1000 is the first occupied one (1000 % 7 = 6).
        assert_eq!(x0, 1000.0);
        assert!(x0 + w * bins.len() as f64 >= 2500.0);
    }

    #[test]
    fn overlap_is_pairwise_and_needs_most_of_the_range() {
        let a: Vec<f64> = (0..100).map(|i| 1.0 + i as f64).collect();
        let close: Vec<f64> = a.iter().map(|v| v * 1.05).collect();
        let far: Vec<f64> = a.iter().map(|v| v * 2.0).collect();
        // Close at 79 % of the points only: not overlapping.
        let partly: Vec<f64> = a
            .iter()
            .enumerate()
            .map(|(i, v)| if i < 79 { *v } else { v * 3.0 })
            .collect();
        assert!(overlaps(&a, &close));
        assert!(!overlaps(&a, &far));
        assert!(!overlaps(&a, &partly));
        assert_eq!(
            overlapping(&[a.clone(), close, far]),
            vec![true, true, false]
        );
        assert!(sweep_title("T", &[a.clone(), a.clone()]).contains("overlapping"));
        assert_eq!(sweep_title("T", &[a, partly]), "T");
    }

    #[test]
    fn numbers_to_four_significant_figures() {
        assert_eq!(fmt_sig(1709.227), "1709");
        assert_eq!(fmt_sig(45.00000004), "45.00");
        assert_eq!(fmt_sig(-0.0123456), "-0.01235");
        assert_eq!(fmt_sig(1.5e7), "1.500e7");
    }

    #[test]
    fn axis_angle_ignores_the_sign_of_an_axis() {
        let a = [1.0, 0.0, 0.0];
        let b = [-1.0, -(5.0f64).to_radians().tan(), 0.0];
        assert!((axis_angle_deg(a, b) - 5.0).abs() < 1e-9);
    }
}
