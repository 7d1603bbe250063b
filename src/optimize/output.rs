//! Outputs of `mountopt optimize`: `best.toml` (a complete problem file of the best
//! layout, accepted as is by `mountopt analyze`), `mounts.csv` (the supplier sheet),
//! `history.csv`, `summary.json`, and the before/after table.
//!
//! Values in `best.toml` and `mounts.csv` are in the problem file's own units (stated in
//! the CSV's column names); `summary.json` is SI like every JSON output.

use super::evaluator::{Assessment, DesignEvaluator};
use super::vehicle::{Candidate, Figures, VehicleOutcome};
use crate::frames::COORDINATE_NAMES;
use crate::ked::ked_percent;
use crate::objective::Term;
use crate::problem::raw_optimize::VehicleEvaluate;
use crate::search::HistoryRow;
use crate::spec::{mount_part, PartInfo, SpecInput};
use crate::statics::{gravity_load, solve_case};
use std::fmt::Write;

pub use super::best_toml::best_problem_file;

/// `mounts.csv`: per mount its name, part, position, orientation (Euler angles of its
/// sequence and the u, v, w axes), rates, gravity reaction and deflection (local axes).
pub fn mounts_csv(ev: &DesignEvaluator, a: &Assessment) -> Result<Vec<u8>, csv::Error> {
    let u = &ev.problem.units;
    let (ls, ks, an) = (u.length_symbol(), u.stiffness_symbol(), u.angle_symbol());
    let k = a.layout.stiffness_matrix(ev.cg());
    let grav = solve_case(&a.layout, ev.cg(), &k, "gravity", gravity_load(&ev.problem));
    let parts = ev.space.parts_at(&a.u);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["mount".into(), "part".into()];
    header.extend(["x", "y", "z"].iter().map(|c| format!("{c}_{ls}")));
    header.push("euler_sequence".into());
    header.extend(["a", "b", "c"].iter().map(|c| format!("euler_{c}_{an}")));
    for ax in ["u", "v", "w"] {
        header.extend(["x", "y", "z"].iter().map(|c| format!("{ax}_{c}")));
    }
    header.extend(["ku", "kv", "kw"].iter().map(|c| format!("{c}_{ks}")));
    header.extend(["u", "v", "w"].iter().map(|c| format!("static_load_{c}_N")));
    header.extend(
        ["u", "v", "w"]
            .iter()
            .map(|c| format!("static_deflection_{c}_{ls}")),
    );
    w.write_record(&header)?;
    for (i, m) in a.layout.mounts.iter().enumerate() {
        let (seq, ang) = ev.space.angles_at(i, &a.u);
        let part = parts
            .iter()
            .find(|(mi, _)| *mi == i)
            .map(|(_, p)| p.part.clone())
            .unwrap_or_default();
        let mut row = vec![m.name.clone(), part];
        row.extend((0..3).map(|c| format!("{:.6}", m.position[c] / u.length_to_si())));
        row.push(seq.key().trim_start_matches("euler_").to_string());
        row.extend(ang.iter().map(|x| format!("{:.6}", x / u.angle_to_si())));
        for c in 0..3 {
            row.extend((0..3).map(|r| format!("{:.9}", m.axes[(r, c)])));
        }
        row.extend((0..3).map(|c| format!("{:.6}", m.rate.static_rate(c) / u.stiffness_to_si())));
        let s = &grav.mounts[i];
        row.extend(s.reaction_local_n.iter().map(|x| format!("{x:.3}")));
        row.extend(
            s.deflection_local_m
                .iter()
                .map(|x| format!("{:.6}", x / u.length_to_si())),
        );
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// The supplier specification's input for design `a`: its layout, orientations as the
/// design space states them, the catalogue part each mount picked (else the mount's own
/// `part` / `rate_tolerance` while its rates are the file's), the `[tolerance]` section.
pub fn spec_input<'a>(ev: &'a DesignEvaluator, a: &'a Assessment) -> SpecInput<'a> {
    let parts = ev.space.parts_at(&a.u);
    SpecInput {
        problem: &ev.problem,
        layout: &a.layout,
        orientations: (0..a.layout.mounts.len())
            .map(|i| ev.space.angles_at(i, &a.u))
            .collect(),
        parts: a
            .layout
            .mounts
            .iter()
            .enumerate()
            .map(|(i, m)| match parts.iter().find(|(mi, _)| *mi == i) {
                Some((_, p)) => Some(PartInfo {
                    part: p.part.clone(),
                    tolerance: p.tolerance,
                    source: format!("catalogue part {} (tol_ku, tol_kv, tol_kw)", p.part),
                }),
                None => {
                    let nominal = &ev.problem.layout.mounts[i];
                    (nominal.rate == m.rate)
                        .then(|| mount_part(nominal, "[[mount]] rate_tolerance"))
                        .flatten()
                }
            })
            .collect(),
        tolerances: ev.tolerances.as_ref(),
        subject: "the best design of mountopt optimize".into(),
    }
}

/// `history.csv`: `evaluations,best_objective`.
pub fn history_csv(rows: &[HistoryRow]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["evaluations", "best_objective"])?;
    for r in rows {
        w.write_record([r.evaluations.to_string(), format!("{:.9}", r.best_cost)])?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// One line per mode: frequency, dominant DOF and its KE share (vehicle axes).
fn mode_cells(ev: &DesignEvaluator, a: &Assessment) -> Vec<String> {
    let ked = ked_percent(ev.objective.mass(), &a.modal.modes);
    (0..6)
        .map(|j| {
            let c = ked.column(j);
            let k = (0..6).max_by(|&x, &y| c[x].total_cmp(&c[y])).unwrap_or(0);
            format!(
                "{:>8.3} Hz {:<3}{:>5.1} %",
                a.modal.frequencies_hz[j], COORDINATE_NAMES[k], c[k]
            )
        })
        .collect()
}

/// The before/after table printed at the end of a run.
pub fn before_after(ev: &DesignEvaluator, before: &Assessment, after: &Assessment) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{:<6}{:>26}   {:>26}", "mode", "before", "after");
    let (b, a) = (mode_cells(ev, before), mode_cells(ev, after));
    for j in 0..6 {
        let _ = writeln!(out, "{:<6}{:>26}   {:>26}", j + 1, b[j], a[j]);
    }
    // The response term only where the objective has one (the table stays as it was).
    let rows = Term::ALL
        .iter()
        .filter(|&&t| t != Term::Response || ev.objective.response.is_some())
        .map(|&t| (t.name(), before.terms.get(t), after.terms.get(t)))
        .chain([("objective J", before.terms.total, after.terms.total)]);
    for (name, x, y) in rows {
        let _ = writeln!(out, "{name:<12}{x:>20.6}   {y:>26.6}");
    }
    let f = |v: bool| if v { "yes" } else { "no" };
    let _ = writeln!(
        out,
        "{:<12}{:>20}   {:>26}",
        "feasible",
        f(before.violations.feasible),
        f(after.violations.feasible)
    );
    let _ = writeln!(out, "limits: {}", ev.objective.limits().describe());
    for (name, a) in [("before", before), ("after", after)] {
        let freq = a
            .vehicle_frequencies_hz
            .unwrap_or_else(|| a.modal.frequencies_hz.into());
        for r in ev.objective.reasons(&freq, &a.violations) {
            let _ = writeln!(out, "{name} infeasible: {r}");
        }
    }
    out
}

fn figures_row(out: &mut String, lead: &str, f: &Figures) {
    let name = match f.model {
        "rigid_base" => "rigid base",
        "full" => "vehicle",
        _ => "reduced",
    };
    let _ = write!(out, "{lead:<24}{name:<12}");
    for x in f.frequencies_hz {
        let _ = write!(out, "{x:>8.3}");
    }
    let feasible = if f.violations.feasible { "yes" } else { "no" };
    let _ = write!(out, "{:>14.6}  {feasible}", f.terms.total);
    if let Some(e) = &f.error {
        let _ = write!(out, "  ({e})");
    }
    out.push('\n');
}

fn candidate_rows(out: &mut String, lead: &str, c: &Candidate) {
    figures_row(out, lead, &c.rigid_base);
    if let Some(r) = &c.reduced {
        figures_row(out, "", r);
    }
    figures_row(out, "", &c.vehicle);
}

/// The full-vehicle table printed after the before/after table: per design its six
/// (powertrain) mode frequencies (Hz), objective J and feasibility on the rigid base, on
/// the full stage-4 vehicle, and (with `"every"`) on the reduced vehicle; then which
/// design was written to `best.toml` and why.
pub fn vehicle_table(v: &VehicleOutcome) -> String {
    let s = &v.settings;
    let mut out = String::new();
    let how = match s.evaluate {
        VehicleEvaluate::Final => format!(
            "evaluate = \"final\": {} candidate{} re-ranked on the full model",
            v.candidates.len(),
            if v.candidates.len() == 1 { "" } else { "s" }
        ),
        VehicleEvaluate::Every => {
            "evaluate = \"every\": reduced model in the loop, the best checked on the full model"
                .to_string()
        }
    };
    let _ = writeln!(
        out,
        "Full vehicle (stage {}, {} frame; {how})",
        s.stage, s.frame
    );
    let _ = write!(out, "{:<24}{:<12}", "design (search/vehicle)", "model");
    for j in 1..=6 {
        let _ = write!(out, "{:>8}", format!("f{j} Hz"));
    }
    let _ = writeln!(out, "{:>14}  feasible", "J");
    candidate_rows(&mut out, "nominal", &v.nominal);
    for c in &v.candidates {
        let lead = format!("#{} ({}/{})", c.vehicle_rank, c.search_rank, c.vehicle_rank);
        candidate_rows(&mut out, &lead, c);
    }
    if s.evaluate == VehicleEvaluate::Every {
        let _ = writeln!(
            out,
            "(reduced: decoupling and targets from the rigid-base shapes, as in the search; vehicle: from the powertrain part of the vehicle modes)"
        );
    }
    let _ = writeln!(out, "best.toml: {}", v.chosen);
    out
}
