//! The report's pages of an optimization (`summary.json`, `history.csv`, `best.toml`):
//! before and after side by side (the six frequencies against the band, the objective
//! terms), the convergence curve, the design variables against their bounds, and which
//! constraints bind.
//!
//! A constraint *binds* when its violation amount is positive (the design pays a
//! penalty for it) or when a design variable sits within [`plots::AT_BOUND`] of a bound
//! in the search's normalised coordinate `u` (0 = lower, 1 = upper). The band of the
//! modes plot comes from analysing `best.toml` (upper limit, idle firing frequency)
//! when it is there; the page then also shows the best design's KED in vehicle axes.

use super::analyze::{self as an, DEFAULT_F_LO_HZ};
use super::page::{Block, Cell, Section};
use super::plots::{self, Band, ModeSet, Variable};
use super::read::{self, Analysis, Summary, Terms};
use super::HtmlError;
use std::path::Path;

/// Variables per page of the variables plot.
const VARS_PER_PAGE: usize = 36;

/// Titles of the optimization plots, in page order.
pub fn plot_titles(s: &Summary, best: Option<&Analysis>) -> Vec<String> {
    let mut t = vec![
        format!("Modes before and after against the band: {}", s.problem),
        format!(
            "Convergence: best objective J against evaluations, {}",
            s.problem
        ),
    ];
    let pages = s.variables.len().div_ceil(VARS_PER_PAGE);
    for i in 0..pages {
        t.push(variables_title(i, pages));
    }
    if best.is_some() {
        t.push("KED heatmap of the best design on the rigid base, vehicle axes (%)".to_string());
    }
    t
}

fn variables_title(i: usize, pages: usize) -> String {
    if pages > 1 {
        format!(
            "Design variables against their bounds ({} of {pages})",
            i + 1
        )
    } else {
        "Design variables against their bounds".to_string()
    }
}

/// Analyse `best.toml` in `dir`, if it is there and loads (its warnings are dropped:
/// the report states the design, the analysis of the source states its warnings).
pub fn best_analysis(dir: &Path) -> Option<Analysis> {
    let file = dir.join("best.toml");
    if !file.is_file() {
        return None;
    }
    let problem = crate::problem::load(&file).ok()?;
    let a = crate::analysis::analyze(&problem).ok()?;
    serde_json::from_value(serde_json::to_value(&a).ok()?).ok()
}

/// The file unit of a design variable by its name (`front.ku` a rate, `front.x` a
/// position, `front.euler_zxz[1]` an angle, `left_rear.part` a catalogue index), from
/// best.toml's `[units]` (empty when unknown).
pub fn variable_unit(name: &str, units: &toml::Table) -> String {
    let tail = name.rsplit('.').next().unwrap_or("");
    let key = match tail {
        "ku" | "kv" | "kw" => "stiffness",
        "x" | "y" | "z" => "length",
        t if t.starts_with("euler") => "angle",
        _ => return String::new(),
    };
    units
        .get(key)
        .and_then(toml::Value::as_str)
        .unwrap_or("")
        .to_string()
}

/// best.toml's `[units]` table (empty when missing or unreadable).
fn best_units(dir: &Path) -> toml::Table {
    std::fs::read_to_string(dir.join("best.toml"))
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("units").and_then(toml::Value::as_table).cloned())
        .unwrap_or_default()
}

fn p(e: String) -> HtmlError {
    HtmlError::Plot(e)
}

/// The pages of one optimization output directory.
pub fn sections(dir: &Path, label: &str) -> Result<Vec<Section>, HtmlError> {
    let s: Summary = read::json(&dir.join("summary.json"))?;
    let history = read::numeric_csv(&dir.join("history.csv"))?;
    let best = best_analysis(dir);
    let titles = plot_titles(&s, best.as_ref());
    let band = match &best {
        Some(a) => an::band(a).0,
        None => Band {
            lower_hz: Some(DEFAULT_F_LO_HZ),
            upper_hz: f64::NAN,
            factor: 0.707,
            idle_hz: f64::NAN,
        },
    };
    let mut s1 = Section::new(format!(
        "Optimization of {}: before and after ({label})",
        s.problem
    ));
    s1.push(Block::Facts {
        items: vec![
            (
                "objective J".into(),
                Cell::text(format!("{:.6} → {:.6}", s.nominal.total, s.objective)),
            ),
            (
                "feasible".into(),
                Cell::verdict(
                    s.violations.feasible,
                    if s.violations.feasible {
                        "yes"
                    } else {
                        "no (see the constraints)"
                    },
                ),
            ),
            (
                "evaluations".into(),
                Cell::text(format!(
                    "{} of a budget of {}{}",
                    s.evaluations,
                    s.budget,
                    if s.interrupted { " (interrupted)" } else { "" }
                )),
            ),
            ("seed".into(), Cell::text(s.seed.to_string())),
        ],
    });
    if band.upper_hz.is_finite() {
        s1.plots(
            vec![plots::modes_band(
                &titles[0],
                &[
                    ModeSet {
                        label: "before (nominal)",
                        frequencies_hz: &s.nominal_frequencies_hz,
                    },
                    ModeSet {
                        label: "after (best)",
                        frequencies_hz: &s.frequencies_hz,
                    },
                ],
                band,
            )
            .map_err(p)?],
            1,
        );
    } else {
        s1.push(Block::Note {
            text: "best.toml is missing or does not load: the band is not drawn.".into(),
        });
    }
    s1.push(side_by_side(&s));
    s1.push(terms_table(&s.nominal, &s.terms));
    let mut out = vec![s1, convergence_section(&s, &history, &titles[1])?];
    out.extend(variables_sections(&s, &best_units(dir))?);
    if let Some(v) = s.vehicle.as_ref().and_then(vehicle_section) {
        out.push(v);
    }
    if let Some(a) = &best {
        let mut sb = Section::new(format!(
            "Best design of {}: KED and torque roll axis",
            s.problem
        ));
        let freqs: Vec<f64> = a.modes.iter().map(|m| m.frequency_hz).collect();
        sb.plots(
            vec![plots::ked_heatmap(
                titles.last().map_or("", String::as_str),
                &a.ked.vehicle.coordinates,
                &freqs,
                &a.ked.vehicle.percent_by_mode,
            )
            .map_err(p)?],
            1,
        );
        sb.text(format!(
            "Torque roll axis {:.2}° from the crank axis; closest mode {} at {:.3} Hz with {:.1} % \
             roll about the TRA, its rotation axis {:.2}° from the TRA. Run `mountopt analyze \
             best.toml --out DIR --report` for the full analysis pages.",
            a.tra.angle_to_crank_deg,
            a.tra.closest_mode,
            a.tra.closest_mode_frequency_hz,
            a.tra.closest_mode_roll_percent,
            a.tra.angle_to_mode_axis_deg
        ));
        out.push(sb);
    }
    Ok(out)
}

fn side_by_side(s: &Summary) -> Block {
    let rows = (0..s.frequencies_hz.len().max(s.nominal_frequencies_hz.len()))
        .map(|j| {
            let b = s.nominal_frequencies_hz.get(j).copied().unwrap_or(f64::NAN);
            let a = s.frequencies_hz.get(j).copied().unwrap_or(f64::NAN);
            vec![
                Cell::num((j + 1).to_string()),
                Cell::num(format!("{b:.3}")),
                Cell::num(format!("{a:.3}")),
                Cell::num(format!("{:+.3}", a - b)),
            ]
        })
        .collect();
    Block::Table {
        caption: "Frequencies before and after, Hz".into(),
        header: ["mode", "before (Hz)", "after (Hz)", "change (Hz)"]
            .map(String::from)
            .to_vec(),
        rows,
    }
}

fn terms_table(before: &Terms, after: &Terms) -> Block {
    let pairs = [
        ("decoupling", before.decoupling, after.decoupling),
        ("band", before.band, after.band),
        ("separation", before.separation, after.separation),
        ("targets", before.targets, after.targets),
        ("statics", before.statics, after.statics),
        ("rate ratios", before.ratio, after.ratio),
        ("total J", before.total, after.total),
    ];
    Block::Table {
        caption: "Objective terms before and after (dimensionless)".into(),
        header: ["term", "before", "after"].map(String::from).to_vec(),
        rows: pairs
            .iter()
            .map(|(n, b, a)| {
                vec![
                    Cell::text(*n),
                    Cell::num(format!("{b:.6}")),
                    Cell::num(format!("{a:.6}")),
                ]
            })
            .collect(),
    }
}

/// The constraints of the written design: `(name, amount with unit, binds)`.
pub fn constraints(s: &Summary) -> Vec<(String, String, bool)> {
    let v = &s.violations;
    let mut c = vec![
        (
            "band (modes outside f_lo..f_hi)".to_string(),
            format!("{:.4} Hz", v.band_hz),
            v.band_hz > 0.0,
        ),
        (
            "separation of adjacent modes".to_string(),
            format!("{:.4} Hz short", v.separation_hz),
            v.separation_hz > 0.0,
        ),
        (
            "KE targets".to_string(),
            format!("{:.3} points short", v.target_percent),
            v.target_percent > 0.0,
        ),
        (
            "static deflection and load limits".to_string(),
            format!("{:.4} (relative excess)", v.statics_relative),
            v.statics_relative > 0.0,
        ),
        (
            "rate-ratio limits".to_string(),
            format!("{:.4} (relative excess)", v.ratio_relative),
            v.ratio_relative > 0.0,
        ),
    ];
    for ((name, value), u) in s.variables.iter().zip(&s.best_point) {
        if *u < plots::AT_BOUND || *u > 1.0 - plots::AT_BOUND {
            let side = if *u < 0.5 { "lower" } else { "upper" };
            c.push((
                format!("{name} at its {side} bound"),
                format!("{} (file units)", plots::fmt_sig(*value)),
                true,
            ));
        }
    }
    c
}

fn convergence_section(
    s: &Summary,
    history: &read::Table,
    title: &str,
) -> Result<Section, HtmlError> {
    let col = |name: &str| {
        history
            .header
            .iter()
            .position(|h| h == name)
            .map(|i| history.columns[i].as_slice())
            .unwrap_or(&[])
    };
    let svg = plots::convergence(title, col("evaluations"), col("best_objective")).map_err(p)?;
    let mut sec = Section::new(format!("Convergence and constraints: {}", s.problem));
    sec.plots(vec![svg], 1);
    let c = constraints(s);
    let binding: Vec<&str> = c.iter().filter(|x| x.2).map(|x| x.0.as_str()).collect();
    sec.text(if binding.is_empty() {
        "No constraint binds: every violation is zero and no variable is at a bound.".to_string()
    } else {
        format!("Binding: {}.", binding.join("; "))
    });
    sec.push(Block::Table {
        caption: "Constraints of the written design (violation amounts; 0 = satisfied) and the \
                  variables at a bound"
            .into(),
        header: ["constraint", "amount", "binds"].map(String::from).to_vec(),
        rows: c
            .into_iter()
            .map(|(n, a, b)| {
                vec![
                    Cell::text(n),
                    Cell::num(a),
                    Cell {
                        text: if b { "binds" } else { "slack" }.into(),
                        class: if b { "warn" } else { "" },
                    },
                ]
            })
            .collect(),
    });
    if let Some(r) = s.robust.as_ref().and_then(robust_table) {
        sec.push(r);
    }
    Ok(sec)
}

/// The robust figures of a robust optimization (summary.json `robust`), if present.
fn robust_table(r: &serde_json::Value) -> Option<Block> {
    let row = |key: &str| -> Option<Vec<Cell>> {
        let v = r.get(key)?;
        let f = |k: &str| {
            v.get(k)
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        Some(vec![
            Cell::text(key),
            Cell::num(format!("{:.6}", f("mean"))),
            Cell::num(format!("{:.6}", f("std"))),
            Cell::num(format!("{:.3}", f("p_infeasible"))),
            Cell::num(format!("{:.6}", f("cost"))),
        ])
    };
    Some(Block::Table {
        caption: "Robust objective over the tolerance samples (J dimensionless)".into(),
        header: ["design", "mean J", "σ of J", "P(infeasible)", "cost"]
            .map(String::from)
            .to_vec(),
        rows: vec![row("before")?, row("after")?],
    })
}

fn variables_sections(s: &Summary, units: &toml::Table) -> Result<Vec<Section>, HtmlError> {
    let unit: Vec<String> = s
        .variables
        .iter()
        .map(|(n, _)| variable_unit(n, units))
        .collect();
    let vars: Vec<Variable> = s
        .variables
        .iter()
        .zip(&s.best_point)
        .zip(&unit)
        .map(|(((name, value), u), unit)| Variable {
            name,
            value: *value,
            unit,
            u: *u,
        })
        .collect();
    let pages = vars.len().div_ceil(VARS_PER_PAGE);
    vars.chunks(VARS_PER_PAGE)
        .enumerate()
        .map(|(i, chunk)| {
            let title = variables_title(i, pages);
            let mut sec = Section::new(format!("{title}: {}", s.problem));
            sec.plots(vec![plots::variables(&title, chunk).map_err(p)?], 1);
            Ok(sec)
        })
        .collect()
}

/// The full-vehicle re-ranking of `[optimize.vehicle]` (summary.json `vehicle`), if present.
fn vehicle_section(v: &serde_json::Value) -> Option<Section> {
    let f = |x: &serde_json::Value, k: &str| x.get(k).and_then(serde_json::Value::as_f64);
    let total = |x: &serde_json::Value, k: &str| {
        x.get(k)
            .and_then(|m| m.get("terms"))
            .and_then(|t| f(t, "total"))
            .map_or("–".to_string(), |j| format!("{j:.4}"))
    };
    let freqs = |x: &serde_json::Value| {
        x.get("vehicle")
            .and_then(|m| m.get("frequencies_hz"))
            .and_then(serde_json::Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(serde_json::Value::as_f64)
                    .map(|h| format!("{h:.2}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default()
    };
    let rows: Vec<Vec<Cell>> = v
        .get("candidates")?
        .as_array()?
        .iter()
        .map(|c| {
            let rank = |k: &str| {
                c.get(k)
                    .and_then(serde_json::Value::as_u64)
                    .map_or("–".into(), |r| r.to_string())
            };
            vec![
                Cell::num(rank("vehicle_rank")),
                Cell::num(rank("search_rank")),
                Cell::num(total(c, "rigid_base")),
                Cell::num(total(c, "vehicle")),
                Cell::num(
                    c.get("vehicle")
                        .and_then(|m| f(m, "margin_percent"))
                        .map_or("–".into(), |m| format!("{m:.3}")),
                ),
                Cell::text(freqs(c)),
            ]
        })
        .collect();
    let mut sec = Section::new("Full-vehicle re-ranking of the candidates");
    if let Some(chosen) = v.get("chosen").and_then(serde_json::Value::as_str) {
        sec.text(format!("best.toml: {chosen}."));
    }
    sec.push(Block::Table {
        caption: "Candidates on the rigid base and on the full stage-4 vehicle (J dimensionless; \
                  margin: 6th minus 7th powertrain share, points; frequencies of the six \
                  powertrain modes, Hz)"
            .into(),
        header: [
            "vehicle rank",
            "search rank",
            "J rigid base",
            "J full vehicle",
            "margin",
            "full-vehicle powertrain modes (Hz)",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    Some(sec)
}
