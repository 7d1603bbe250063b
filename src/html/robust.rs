//! The report's pages of a tolerance sweep (`robust.json`, histograms from
//! `partial.json`): a capability table (mean, σ, limits, probability of violation,
//! σ-level = distance from the mean to the nearest limit in σ, Cpk), the switch
//! probabilities, and a histogram per output with its limits, grouped on pages
//! (frequencies, largest KE shares, gaps, objective and deflection).
//!
//! Units: frequencies and gaps in Hz, KE shares in %, the static deflection in mm
//! (robust.json's metres × 1000), objective terms dimensionless.

use super::page::{Block, Cell, Section};
use super::plots::{self, fmt_sig, Distribution};
use super::read::{self, Partial, Robust, Stat};
use super::HtmlError;
use std::collections::HashMap;
use std::path::Path;

/// An output of the sweep with its group, axis label and display scale.
struct Item<'a> {
    stat: &'a Stat,
    group: usize,
    label: String,
    unit: &'static str,
    scale: f64,
}

const GROUPS: [&str; 4] = [
    "Mode frequencies",
    "Largest KE share of each mode",
    "Gaps between adjacent modes",
    "Objective terms and static deflection",
];

fn items(r: &Robust) -> Vec<Item<'_>> {
    let mut v = Vec::new();
    for m in &r.modes {
        v.push(Item {
            stat: &m.frequency_hz,
            group: 0,
            label: format!("f{} (nominal {})", m.mode, m.nominal_dominant),
            unit: "Hz",
            scale: 1.0,
        });
    }
    for m in &r.modes {
        v.push(Item {
            stat: &m.ke_max_percent,
            group: 1,
            label: format!("largest KE share of mode {}", m.mode),
            unit: "%",
            scale: 1.0,
        });
    }
    for (i, g) in r.separations.iter().enumerate() {
        v.push(Item {
            stat: g,
            group: 2,
            label: format!("gap f{}–f{}", i + 2, i + 1),
            unit: "Hz",
            scale: 1.0,
        });
    }
    for o in &r.objective {
        v.push(Item {
            stat: o,
            group: 3,
            label: if o.name == "objective" {
                "objective J".to_string()
            } else {
                format!("{} term", o.name)
            },
            unit: "",
            scale: 1.0,
        });
    }
    if let Some(d) = &r.max_static_deflection_m {
        v.push(Item {
            stat: d,
            group: 3,
            label: "largest static mount deflection".to_string(),
            unit: "mm",
            scale: 1e3,
        });
    }
    v
}

fn title(it: &Item) -> String {
    let c = &it.stat.capability;
    let st = it.stat;
    let cap = match (c.sigma_level, c.cpk) {
        _ if st.max == st.min => format!(
            ": constant, {} {} in every sample",
            fmt_sig(st.min * it.scale),
            it.unit
        )
        .trim_end()
        .to_string(),
        (Some(s), Some(k)) => format!(": {s:.2} σ, Cpk {k:.2}"),
        _ => ": no limit".to_string(),
    };
    format!("Histogram of {}{cap}", it.label)
}

/// Titles of the robust plots, in page order.
pub fn plot_titles(r: &Robust) -> Vec<String> {
    let mut its = items(r);
    its.sort_by_key(|i| i.group);
    its.iter().map(title).collect()
}

fn x_desc(it: &Item) -> String {
    if it.unit.is_empty() {
        format!("{} (dimensionless)", it.label)
    } else {
        format!("{} ({})", it.label, it.unit)
    }
}

/// The pages of one sweep output directory.
pub fn sections(dir: &Path, label: &str) -> Result<Vec<Section>, HtmlError> {
    let r: Robust = read::json(&dir.join("robust.json"))?;
    let partial_path = dir.join("partial.json");
    let hist: HashMap<String, read::Histogram> = if partial_path.is_file() {
        let p: Partial = read::json(&partial_path)?;
        p.outputs
            .into_iter()
            .map(|o| (o.name, o.histogram))
            .collect()
    } else {
        HashMap::new()
    };
    let its = items(&r);
    let mut s1 = Section::new(format!(
        "Tolerance sweep of {}: capability ({label})",
        r.problem
    ));
    s1.push(Block::Facts {
        items: vec![
            (
                "samples".into(),
                Cell::text(format!(
                    "{} ({}, seed {}), {} failed",
                    r.samples, r.method, r.seed, r.failed_samples
                )),
            ),
            (
                "toleranced parameters".into(),
                Cell::text(r.parameters.join(", ")),
            ),
            (
                "mode-order switch probability".into(),
                Cell::text(format!("{:.4}", r.mode_order_switch_probability)),
            ),
        ],
    });
    s1.push(capability_table(&its));
    s1.push(switch_table(&r));
    let mut out = vec![s1];
    for (g, name) in GROUPS.iter().enumerate() {
        let group: Vec<&Item> = its.iter().filter(|i| i.group == g).collect();
        if group.is_empty() {
            continue;
        }
        let mut sec = Section::new(format!("{name}: {}", r.problem));
        sec.text(
            "Histogram of the samples; solid black line: the mean; dashed grey: the limits \
             (named at the edge when off scale). Title: σ-level (mean to the nearest limit, in σ) \
             and Cpk.",
        );
        let mut svgs = Vec::new();
        for it in group {
            svgs.push(histogram_svg(it, hist.get(&it.stat.name))?);
        }
        sec.plots(svgs, 2);
        out.push(sec);
    }
    Ok(out)
}

fn histogram_svg(it: &Item, h: Option<&read::Histogram>) -> Result<String, HtmlError> {
    let st = it.stat;
    let t = title(it);
    let xd = x_desc(it);
    // Without partial.json, a one-bin histogram over [min, max] still shows the range.
    let one = [st.count.max(1)];
    let (lo, hi, counts) = match h {
        Some(h) => (h.lo, h.hi, h.counts.as_slice()),
        None => (st.min, st.max.max(st.min + 1e-12), &one[..]),
    };
    let s = it.scale;
    plots::histogram(&Distribution {
        title: &t,
        x_desc: &xd,
        lo: lo * s,
        hi: hi * s,
        counts,
        limits: (
            st.limits.lower.map(|l| l * s),
            st.limits.upper.map(|u| u * s),
        ),
        mean: st.mean * s,
    })
    .map_err(HtmlError::Plot)
}

fn capability_table(its: &[Item]) -> Block {
    let opt = |v: Option<f64>, s: f64| v.map_or("–".to_string(), |x| fmt_sig(x * s));
    let rows = its
        .iter()
        .map(|it| {
            let st = it.stat;
            let c = &st.capability;
            let has_limit = st.limits.lower.is_some() || st.limits.upper.is_some();
            let ok = c.p_violation == 0.0;
            vec![
                Cell::text(if it.unit.is_empty() {
                    it.label.clone()
                } else {
                    format!("{} ({})", it.label, it.unit)
                }),
                Cell::num(fmt_sig(st.mean * it.scale)),
                Cell::num(fmt_sig(st.std * it.scale)),
                Cell::num(opt(st.limits.lower, it.scale)),
                Cell::num(opt(st.limits.upper, it.scale)),
                if has_limit {
                    Cell {
                        text: format!("{:.4}", c.p_violation),
                        class: if ok { "pass" } else { "fail" },
                    }
                } else {
                    Cell::num("–")
                },
                Cell::num(c.sigma_level.map_or("–".into(), |x| format!("{x:.2}"))),
                Cell::num(c.cpk.map_or("–".into(), |x| format!("{x:.2}"))),
            ]
        })
        .collect();
    Block::Table {
        caption: "Capability of each output against its limits (units in the first column)".into(),
        header: [
            "output",
            "mean",
            "σ",
            "lower limit",
            "upper limit",
            "P(violation)",
            "σ-level",
            "Cpk",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }
}

fn switch_table(r: &Robust) -> Block {
    Block::Table {
        caption: "Probability that each mode's dominant DOF differs from the nominal design's"
            .into(),
        header: ["mode", "nominal f (Hz)", "nominal dominant", "P(switch)"]
            .map(String::from)
            .to_vec(),
        rows: r
            .modes
            .iter()
            .map(|m| {
                vec![
                    Cell::num(m.mode.to_string()),
                    Cell::num(format!("{:.3}", m.nominal_frequency_hz)),
                    Cell::text(m.nominal_dominant.clone()),
                    Cell::num(format!("{:.4}", m.dominant_switch_probability)),
                ]
            })
            .collect(),
    }
}
