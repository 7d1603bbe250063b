//! The report's pages of an analysis (`analysis.json`): the modes against the band, the
//! KED heatmaps in the vehicle, principal and TRA frames, the torque roll axis against
//! the crank axis (with the closest mode's rotation axis), and the static deflections.
//!
//! The lower band limit `f_lo` is the file's when it states one (`lower_limit_hz`, at
//! the top level or in the verdicts), else the optimizer's default (5 Hz,
//! [`DEFAULT_F_LO_HZ`]), and the page says which. The mode's rotation axis is the
//! rotational part `(rx, ry, rz)` of its M-normalised shape at the CG.

use super::page::{Block, Cell, Section};
use super::plots::{self, Band, ModeSet};
use super::read::{Analysis, KedTable, LoadCases, StaticCase};
use super::HtmlError;

/// The optimizer's default lower band limit, Hz (`[optimize.objective] f_lo`).
pub const DEFAULT_F_LO_HZ: f64 = 5.0;

/// Titles of the analysis plots, in page order (the checks count them).
pub fn plot_titles(a: &Analysis) -> Vec<String> {
    let mut t = vec![format!("Modes against the band: {}", a.name)];
    for k in ked_tables(a) {
        t.push(ked_title(k));
    }
    t.push("Torque roll axis against the crank axis".to_string());
    t.push(statics_title(&a.statics.gravity));
    if let Some(c) = &a.statics.torque_reaction {
        t.push(statics_title(c));
    }
    t
}

fn ked_tables(a: &Analysis) -> Vec<&KedTable> {
    std::iter::once(&a.ked.vehicle)
        .chain(a.ked.principal.as_ref())
        .chain(a.ked.tra.as_ref())
        .collect()
}

fn ked_title(k: &KedTable) -> String {
    let frame = match k.frame.as_str() {
        "vehicle" => "vehicle axes",
        "principal" => "principal inertia axes",
        "tra" => "torque-roll-axis frame",
        other => other,
    };
    format!("KED heatmap, {frame} (% of each mode's kinetic energy)")
}

fn statics_title(c: &StaticCase) -> String {
    let load = match c.load.as_str() {
        "gravity" => "gravity",
        "torque_reaction" => "torque reaction",
        other => other,
    };
    format!("Static mount deflections under {load}, local axes")
}

/// The band of an analysis: lower limit and where it came from.
pub fn band(a: &Analysis) -> (Band, &'static str) {
    let from_limits = a.verdicts.limits.as_ref().and_then(|l| {
        let src = match l.source.as_deref() {
            Some("criteria") => "the problem's [criteria] limits",
            Some(_) => "the [optimize.objective] band",
            None => "the verdicts' limits",
        };
        l.lower_hz.map(|lo| (lo, src))
    });
    let (lo, from) = match (from_limits, a.lower_limit_hz.or(a.verdicts.lower_limit_hz)) {
        (Some(x), _) => x,
        (None, Some(l)) => (l, "the problem's lower limit"),
        (None, None) => (DEFAULT_F_LO_HZ, "the optimizer's default f_lo"),
    };
    (
        Band {
            lower_hz: Some(lo),
            upper_hz: a.upper_limit_hz,
            factor: a.upper_limit_factor,
            idle_hz: a.firing_frequency_hz,
        },
        from,
    )
}

/// The rotation axis of mode `j` (0-based): the rotational part of its shape.
pub fn mode_axis(a: &Analysis, j: usize) -> Option<[f64; 3]> {
    let s = &a.modes.get(j)?.shape;
    (s.len() == 6).then(|| [s[3], s[4], s[5]])
}

fn p(e: String) -> HtmlError {
    HtmlError::Plot(e)
}

/// The pages of one analysis; `label` names it (e.g. the directory).
pub fn sections(a: &Analysis, label: &str) -> Result<Vec<Section>, HtmlError> {
    let titles = plot_titles(a);
    let freqs: Vec<f64> = a.modes.iter().map(|m| m.frequency_hz).collect();
    let (band, from) = band(a);
    let mut s1 = Section::new(format!(
        "Analysis of {}: modes and verdicts ({label})",
        a.name
    ));
    s1.push(Block::Facts {
        items: vec![
            (
                "idle firing frequency".into(),
                Cell::text(format!("{:.2} Hz", a.firing_frequency_hz)),
            ),
            (
                "upper limit".into(),
                Cell::text(format!(
                    "{} × idle = {:.2} Hz",
                    a.upper_limit_factor, a.upper_limit_hz
                )),
            ),
            (
                "f_lo (band lower edge)".into(),
                Cell::text(format!("{:.2} Hz ({from})", band.lower_hz.unwrap_or(0.0))),
            ),
            (
                "first mode ≥ f_lo".into(),
                match a.verdicts.above_lower_limit {
                    Some(ok) => Cell::verdict(
                        ok,
                        format!(
                            "{} (mode 1 at {:.3} Hz)",
                            if ok { "pass" } else { "fail" },
                            freqs.first().copied().unwrap_or(f64::NAN)
                        ),
                    ),
                    None => Cell::text("not checked (no lower limit)".to_string()),
                },
            ),
            (
                "every mode ≤ upper limit".into(),
                verdict(a.verdicts.all_below_upper_limit),
            ),
            (
                "separation".into(),
                Cell::verdict(
                    a.verdicts.separation_ok,
                    format!(
                        "smallest gap {:.3} Hz (required {:.2} Hz)",
                        a.verdicts.min_gap_hz, a.verdicts.required_separation_hz
                    ),
                ),
            ),
            ("overall".into(), verdict(a.verdicts.pass)),
        ]
        .into_iter()
        .chain(
            a.verdicts
                .reasons
                .iter()
                .map(|r| ("fails because".to_string(), Cell::verdict(false, r.clone()))),
        )
        .collect(),
    });
    s1.plots(
        vec![plots::modes_band(
            &titles[0],
            &[ModeSet {
                label: "modes",
                frequencies_hz: &freqs,
            }],
            band,
        )
        .map_err(p)?],
        1,
    );
    s1.push(modes_table(a, band.lower_hz.unwrap_or(0.0)));
    for w in &a.warnings {
        s1.push(Block::Note {
            text: format!("warning: {w}"),
        });
    }
    let mut s2 = Section::new(format!("Kinetic-energy distribution: {}", a.name));
    s2.text(
        "Each column is one mode (its frequency in Hz above it); each cell the share of that \
         mode's kinetic energy in one coordinate, %, summing to 100 per column. A decoupled \
         mode has one dark cell.",
    );
    let heat: Result<Vec<String>, HtmlError> = ked_tables(a)
        .into_iter()
        .map(|k| {
            plots::ked_heatmap(&ked_title(k), &k.coordinates, &freqs, &k.percent_by_mode).map_err(p)
        })
        .collect();
    s2.plots(heat?, 1);
    let mut out = vec![s1, s2, tra_section(a)?, statics_section(a)?];
    if let Some(l) = &a.load_cases {
        out.push(load_cases_section(&a.name, l));
    }
    Ok(out)
}

/// The load cases on the nonlinear mounts: one row per case (largest local deflection
/// and where, snubbers engaged, Newton iterations, pass/fail) and the limits exceeded.
fn load_cases_section(name: &str, l: &LoadCases) -> Section {
    let mut s = Section::new(format!("Load cases on the nonlinear mounts: {name}"));
    s.text(
        "Each case's equilibrium on the mounts' force–deflection curves: the largest \
         deflection along a mount's local u, v or w, mm, the mounts with a snubber engaged, \
         and the verdict against the mounts' travel and load limits.",
    );
    let rows = l
        .cases
        .iter()
        .map(|c| {
            vec![
                Cell::text(c.name.clone()),
                Cell::num(format!("{:.3}", c.largest_deflection_m * 1e3)),
                Cell::text(c.largest_deflection_at.clone()),
                Cell::num(c.snubbers_engaged.to_string()),
                Cell::num(c.iterations.to_string()),
                verdict(c.pass),
            ]
        })
        .collect();
    s.push(Block::Table {
        caption: "Load cases (deflections in mm)".to_string(),
        header: [
            "case",
            "max deflection (mm)",
            "at",
            "snubbers",
            "iterations",
            "verdict",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    for c in &l.cases {
        for r in &c.reasons {
            s.push(Block::Note {
                text: format!("load case {:?} fails: {r}", c.name),
            });
        }
    }
    s
}

fn verdict(ok: bool) -> Cell {
    Cell::verdict(ok, if ok { "pass" } else { "fail" })
}

fn modes_table(a: &Analysis, f_lo: f64) -> Block {
    let rows = a
        .modes
        .iter()
        .map(|m| {
            let ok = m.frequency_hz <= a.upper_limit_hz;
            let text = format!("{:.3}", m.frequency_hz);
            vec![
                Cell::num(m.mode.to_string()),
                if ok && m.frequency_hz < f_lo {
                    Cell {
                        text: format!("{text} (below f_lo)"),
                        class: "warn",
                    }
                } else {
                    Cell::verdict(ok, text)
                },
                Cell::text(m.dominant.clone()),
                Cell::num(format!("{:.1}", m.ked_max_percent)),
            ]
        })
        .collect();
    Block::Table {
        caption: "Modes (frequency in Hz: green at or below the upper limit, red above, amber \
                  below f_lo; dominant coordinate and its KE share in vehicle axes, %)"
            .into(),
        header: vec![
            "mode".into(),
            "frequency (Hz)".into(),
            "dominant".into(),
            "KE share (%)".into(),
        ],
        rows,
    }
}

fn tra_section(a: &Analysis) -> Result<Section, HtmlError> {
    let t = &a.tra;
    let mut items: Vec<(&str, [f64; 3])> = vec![("torque roll axis", t.direction)];
    let axis = mode_axis(a, t.closest_mode.saturating_sub(1));
    if let Some(ax) = axis {
        items.push(("closest mode's rotation axis", ax));
    }
    let svg =
        plots::tra_target("Torque roll axis against the crank axis", t.crank, &items).map_err(p)?;
    let mut s = Section::new(format!("Torque roll axis: {}", a.name));
    s.text(
        "Seen along the crank axis (the centre): each axis is drawn at its angle from the \
         crank axis, in the direction it leans. Under an idle torque pulse about the crank the \
         free powertrain starts to rotate about the TRA; a mode whose rotation axis lies on \
         the TRA takes the pulse alone.",
    );
    s.plots(vec![svg], 1);
    let v = |d: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", d[0], d[1], d[2]);
    let mut facts = vec![
        (
            "crank axis (unit, vehicle axes)".to_string(),
            Cell::text(v(t.crank)),
        ),
        (
            "TRA direction (unit, vehicle axes)".to_string(),
            Cell::text(v(t.direction)),
        ),
        (
            "TRA angle to the crank axis".to_string(),
            Cell::text(format!("{:.2}°", t.angle_to_crank_deg)),
        ),
        (
            "closest mode".to_string(),
            Cell::text(format!(
                "mode {} at {:.3} Hz, {:.1} % roll about the TRA",
                t.closest_mode, t.closest_mode_frequency_hz, t.closest_mode_roll_percent
            )),
        ),
        (
            "its rotation axis to the TRA".to_string(),
            Cell::text(format!("{:.2}°", t.angle_to_mode_axis_deg)),
        ),
    ];
    if let Some(ax) = axis {
        facts.push((
            "its rotation axis (direction, vehicle axes)".to_string(),
            Cell::text(v(unit(ax))),
        ));
    }
    s.push(Block::Facts { items: facts });
    Ok(s)
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

fn statics_section(a: &Analysis) -> Result<Section, HtmlError> {
    let mut s = Section::new(format!("Static deflections: {}", a.name));
    s.text(
        "Mount deflections in each mount's local u, v, w axes, mm (compression and \
         extension signed as in the mount frame), and the reaction on the powertrain, N.",
    );
    let cases: Vec<&StaticCase> = std::iter::once(&a.statics.gravity)
        .chain(a.statics.torque_reaction.as_ref())
        .collect();
    let mut svgs = Vec::new();
    for c in &cases {
        let names: Vec<String> = c.mounts.iter().map(|m| m.name.clone()).collect();
        let values: Vec<Vec<f64>> = c
            .mounts
            .iter()
            .map(|m| m.deflection_local_m.iter().map(|d| d * 1e3).collect())
            .collect();
        svgs.push(
            plots::grouped_bars(
                &statics_title(c),
                &names,
                &["u", "v", "w"],
                &values,
                "deflection (mm)",
            )
            .map_err(p)?,
        );
    }
    s.plots(svgs, 1);
    for c in cases {
        s.push(statics_table(c));
    }
    Ok(s)
}

fn statics_table(c: &StaticCase) -> Block {
    let rows = c
        .mounts
        .iter()
        .map(|m| {
            let d = m.deflection_local_m;
            let r = m.reaction_local_n;
            vec![
                Cell::text(m.name.clone()),
                Cell::num(format!("{:.3}", d[0] * 1e3)),
                Cell::num(format!("{:.3}", d[1] * 1e3)),
                Cell::num(format!("{:.3}", d[2] * 1e3)),
                Cell::num(format!("{:.3}", m.deflection_magnitude_m * 1e3)),
                Cell::num(format!("{:.1}", r[0])),
                Cell::num(format!("{:.1}", r[1])),
                Cell::num(format!("{:.1}", r[2])),
                Cell::num(format!("{:.1}", m.reaction_magnitude_n)),
            ]
        })
        .collect();
    Block::Table {
        caption: format!(
            "{} (deflections mm, reactions on the powertrain N, local axes)",
            statics_title(c)
        ),
        header: [
            "mount",
            "δu (mm)",
            "δv (mm)",
            "δw (mm)",
            "|δ| (mm)",
            "Fu (N)",
            "Fv (N)",
            "Fw (N)",
            "|F| (N)",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }
}
