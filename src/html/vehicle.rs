//! The report's pages of a full-vehicle run (`vehicle.json`, `transmissibility_<frame>.csv`,
//! `transmitted_force_<frame>.csv`): the stage tables (one column per stage, one row per
//! powertrain mode: frequency Hz, powertrain KE share %, dominant DOF; then the margin
//! and the mount strain-energy shares) and, per frame variant, the transmissibility and
//! the transmitted force over frequency against the idle firing frequency and the
//! isolation limit.
//!
//! On the rigid frame the mounts' curves lie nearly on top of each other (the frame
//! moves as one body); [`super::plots::sweep`] then marks each mount with its own marker
//! and says so in the plot's title, and the page says it in words.

use super::page::{Block, Cell, Section};
use super::plots::{self, Sweep};
use super::read::{self, Stage, Vehicle};
use super::HtmlError;
use std::path::Path;

/// The sweep files of one frame variant that are present in `dir`.
fn sweep_files(dir: &Path, frame: &str) -> (Option<read::Table>, Option<read::Table>) {
    let get = |name: String| {
        let p = dir.join(name);
        p.is_file().then(|| read::numeric_csv(&p))
    };
    (
        get(format!("transmissibility_{frame}.csv")).and_then(Result::ok),
        get(format!("transmitted_force_{frame}.csv")).and_then(Result::ok),
    )
}

/// Titles of the vehicle plots for the frames with sweep files in `dir`, page order.
pub fn plot_titles(v: &Vehicle, dir: &Path) -> Vec<String> {
    let mut t = Vec::new();
    for tr in &v.transmissibility {
        let (a, b) = sweep_files(dir, &tr.frame);
        for (table, base) in [(a, trans_title(&tr.frame)), (b, force_title(&tr.frame))] {
            if let Some(table) = table {
                t.push(plots::sweep_title(&base, &table.columns[1..]));
            }
        }
    }
    t
}

fn trans_title(frame: &str) -> String {
    format!("Transmissibility |u_frame|/|u_engine| per mount, {frame} frame, stage 4")
}

fn force_title(frame: &str) -> String {
    format!("Transmitted force per mount, {frame} frame, stage 4")
}

/// The pages of one vehicle output directory.
pub fn sections(dir: &Path, label: &str) -> Result<Vec<Section>, HtmlError> {
    let v: Vehicle = read::json(&dir.join("vehicle.json"))?;
    let mut s1 = Section::new(format!("Full vehicle {}: stages ({label})", v.problem));
    s1.push(Block::Facts {
        items: vec![
            (
                "frame mass".into(),
                Cell::text(format!("{:.2} kg", v.frame_mass_kg)),
            ),
            (
                "idle firing frequency".into(),
                Cell::text(format!("{:.2} Hz", v.idle_firing_hz)),
            ),
            (
                "isolation limit".into(),
                Cell::text(format!("{:.2} Hz", v.isolation_limit_hz)),
            ),
        ],
    });
    s1.text(
        "Stages: 1 powertrain on its mounts, frame side grounded; 2 + frame held at the \
         suspension points; 3 + suspension springs; 4 + unsprung masses and tyres. Each cell: \
         frequency (Hz), powertrain share of the mode's kinetic energy (%), dominant powertrain \
         DOF. Margin: 6th minus 7th powertrain share (points); a small margin means a vehicle \
         mode shares the powertrain's motion. Mount SE: share of the strain energy in the \
         mounts (%).",
    );
    let mut frames: Vec<&str> = Vec::new();
    for s in &v.stages {
        if !frames.contains(&s.frame.as_str()) {
            frames.push(&s.frame);
        }
    }
    for f in &frames {
        let stages: Vec<&Stage> = v.stages.iter().filter(|s| s.frame == *f).collect();
        s1.push(stage_table(f, &stages, v.isolation_limit_hz));
    }
    let mut out = vec![s1];
    for tr in &v.transmissibility {
        out.push(sweep_section(dir, &v, tr)?);
    }
    Ok(out)
}

fn stage_table(frame: &str, stages: &[&Stage], limit_hz: f64) -> Block {
    let n = stages
        .iter()
        .map(|s| s.powertrain_modes.len())
        .max()
        .unwrap_or(0);
    let mut rows = Vec::new();
    for j in 0..n {
        let mut row = vec![Cell::num((j + 1).to_string())];
        for s in stages {
            row.push(match s.powertrain_modes.get(j) {
                Some(m) => Cell::verdict(
                    m.frequency_hz <= limit_hz,
                    format!(
                        "{:.2} Hz  {:.0} %  {}",
                        m.frequency_hz, m.powertrain_energy_percent, m.dominant
                    ),
                ),
                None => Cell::text("–"),
            });
        }
        rows.push(row);
    }
    let mut margin = vec![Cell::text("margin (points)")];
    let mut se = vec![Cell::text("mount SE, min (%)")];
    for s in stages {
        margin.push(Cell::num(
            s.margin_percent.map_or("–".into(), |m| format!("{m:.2}")),
        ));
        let min_se = s
            .powertrain_modes
            .iter()
            .filter_map(|m| m.mount_strain_energy_percent)
            .fold(f64::INFINITY, f64::min);
        se.push(Cell::num(if min_se.is_finite() {
            format!("{min_se:.1}")
        } else {
            "–".into()
        }));
    }
    rows.push(margin);
    rows.push(se);
    let mut header = vec!["mode".to_string()];
    header.extend(
        stages
            .iter()
            .map(|s| format!("stage {} ({} DOF)", s.stage, s.dofs)),
    );
    Block::Table {
        caption: format!(
            "Powertrain modes by stage, {frame} frame (green: at or below the isolation limit)"
        ),
        header,
        rows,
    }
}

fn sweep_section(
    dir: &Path,
    v: &Vehicle,
    tr: &read::Transmissibility,
) -> Result<Section, HtmlError> {
    let (trans, force) = sweep_files(dir, &tr.frame);
    let mut sec = Section::new(format!(
        "Transmissibility and transmitted force: {} frame",
        tr.frame
    ));
    sec.text(format!(
        "Harmonic force at the powertrain, stage 4 ({} modes kept). Above the isolation limit \
         the ratio should fall below 1; a peak there is a frame mode at a mount bracket. \
         Reference lines: idle firing (black), isolation limit (grey, dashed), ratio 1 (grey, \
         dotted).",
        tr.kept_modes
    ));
    let mut svgs = Vec::new();
    let mut overlap = false;
    for (table, title, y_desc, unit_line) in [
        (
            trans,
            trans_title(&tr.frame),
            "transmissibility (ratio, log scale)",
            true,
        ),
        (
            force,
            force_title(&tr.frame),
            "transmitted force amplitude (N, log scale)",
            false,
        ),
    ] {
        let Some(t) = table else { continue };
        let names: Vec<String> = t.header[1..].to_vec();
        let curves: Vec<Vec<f64>> = t.columns[1..].to_vec();
        overlap |= plots::overlapping(&curves).iter().any(|x| *x);
        svgs.push(
            plots::sweep(&Sweep {
                title: &title,
                y_desc,
                frequencies_hz: &t.columns[0],
                names: &names,
                curves: &curves,
                idle_hz: v.idle_firing_hz,
                limit_hz: v.isolation_limit_hz,
                unit_line,
            })
            .map_err(HtmlError::Plot)?,
        );
    }
    if overlap {
        sec.push(Block::Note {
            text: format!(
                "On the {} frame some mounts' curves lie within {:.0} % of each other over \
                 most of the range: they are marked with a symbol per mount (circle, \
                 triangle, square, cross in legend order).",
                tr.frame,
                plots::OVERLAP * 100.0
            ),
        });
    }
    sec.plots(svgs, 1);
    sec.push(peaks_table(tr));
    Ok(sec)
}

fn peaks_table(tr: &read::Transmissibility) -> Block {
    let rows = tr
        .mounts
        .iter()
        .map(|m| {
            let peaks: Vec<String> = tr
                .peaks
                .iter()
                .filter(|p| &p.mount == m)
                .map(|p| {
                    format!(
                        "{:.1} Hz: {} ({} N)",
                        p.frequency_hz,
                        plots::fmt_sig(p.ratio),
                        plots::fmt_sig(p.force_n)
                    )
                })
                .collect();
            vec![Cell::text(m.clone()), Cell::text(peaks.join("; "))]
        })
        .collect();
    Block::Table {
        caption: "Peaks per mount: frequency (Hz), transmissibility ratio, transmitted force (N)"
            .into(),
        header: ["mount", "peaks"].map(String::from).to_vec(),
        rows,
    }
}
