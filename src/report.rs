//! Human-readable and CSV renderings of an [`Analysis`].
//!
//! The text report shows frequencies in Hz, KED in %, deflections in mm and forces in N
//! (stated in each header); the JSON form (serde) stays in SI. [`outputs`] gives the
//! files of `mountopt analyze --out`: `analysis.json`, `modes.csv` and, with load cases,
//! `load_cases.csv`.

use crate::analysis::Analysis;
use crate::frames::COORDINATE_NAMES;
use crate::io::{Output, OutputError};
use crate::ked::KedTable;
use crate::load_solve::{CaseResult, LoadCaseResults};
use crate::statics::StaticCase;
use std::fmt::Write;

fn ked_table(out: &mut String, title: &str, t: &KedTable) {
    let _ = writeln!(out, "\n{title}");
    let _ = write!(out, "  {:<6}", "coord");
    for j in 0..6 {
        let _ = write!(out, "{:>9}", format!("mode {}", j + 1));
    }
    out.push('\n');
    for (k, name) in COORDINATE_NAMES.iter().enumerate() {
        let _ = write!(out, "  {name:<6}");
        for j in 0..6 {
            let _ = write!(out, "{:>9.1}", t.percent_by_mode[j][k]);
        }
        out.push('\n');
    }
}

/// The line of a CG translation `d` (m, printed in mm) and rotation `r` (rad, in mrad).
fn cg_motion(out: &mut String, d: [f64; 3], r: [f64; 3]) {
    let _ = writeln!(
        out,
        "  CG translation (mm): {:>8.3} {:>8.3} {:>8.3}    rotation (mrad): {:>8.3} {:>8.3} {:>8.3}",
        d[0] * 1e3,
        d[1] * 1e3,
        d[2] * 1e3,
        r[0] * 1e3,
        r[1] * 1e3,
        r[2] * 1e3
    );
}

fn static_case(out: &mut String, title: &str, c: &StaticCase) {
    let _ = writeln!(out, "\n{title}");
    cg_motion(out, c.cg_displacement_m, c.rotation_rad);
    let _ = writeln!(
        out,
        "  {:<12} {:>27}   {:>30}",
        "mount", "deflection u, v, w (mm)", "reaction on powertrain u, v, w (N)"
    );
    for m in &c.mounts {
        let dl = m.deflection_local_m;
        let fl = m.reaction_local_n;
        let _ = writeln!(
            out,
            "  {:<12} {:>9.3}{:>9.3}{:>9.3}   {:>10.1}{:>10.1}{:>10.1}",
            m.name,
            dl[0] * 1e3,
            dl[1] * 1e3,
            dl[2] * 1e3,
            fl[0],
            fl[1],
            fl[2]
        );
    }
}

/// The text report printed by `mountopt analyze`: header, modes, the three KED tables,
/// TRA / inertia / elastic centre, the static cases, the verdicts and the warnings.
pub fn text(a: &Analysis) -> String {
    let mut out = String::new();
    header(&mut out, a);
    modes_table(&mut out, a);
    dynamic_rates(&mut out, a);
    ked_tables(&mut out, a);
    axes_and_centre(&mut out, a);
    static_cases(&mut out, a);
    if let Some(l) = &a.load_cases {
        load_cases(&mut out, l);
    }
    verdicts(&mut out, a);
    for w in &a.warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    out
}

fn header(out: &mut String, a: &Analysis) {
    let _ = writeln!(out, "mountopt analysis: {}", a.name);
    let _ = writeln!(
        out,
        "idle firing frequency {:.2} Hz; upper limit {:.3} x idle = {:.2} Hz",
        a.firing_frequency_hz, a.upper_limit_factor, a.upper_limit_hz
    );
}

/// One line per mode: frequency, dominant DOF and its KED share, principal and TRA DOFs.
fn modes_table(out: &mut String, a: &Analysis) {
    let _ = writeln!(out, "\nModes (KED in vehicle axes)");
    let _ = writeln!(
        out,
        "  {:<5}{:>10}  {:<9}{:>7}   {:<10}{:<9}",
        "mode", "freq (Hz)", "dominant", "KED %", "principal", "TRA"
    );
    for m in &a.modes {
        let _ = writeln!(
            out,
            "  {:<5}{:>10.3}  {:<9}{:>7.1}   {:<10}{:<9}",
            m.mode,
            m.frequency_hz,
            m.dominant,
            m.ked_max_percent,
            m.dominant_principal,
            m.dominant_tra
        );
    }
}

/// With frequency-dependent mounts: the modal rates used, each mode's damping and
/// iterations, and each mount's storage rate and loss angle at the modes and at idle.
fn dynamic_rates(out: &mut String, a: &Analysis) {
    let dynamic: Vec<_> = a
        .mount_rates
        .iter()
        .filter(|m| m.models.iter().any(|n| *n != "static"))
        .collect();
    if dynamic.is_empty() {
        return;
    }
    let choice = match a.modal_rates.frequency_hz {
        Some(f) => format!("{} ({f} Hz)", a.modal_rates.choice),
        None => a.modal_rates.choice.to_string(),
    };
    let _ = writeln!(
        out,
        "\nModal rates: {choice}; damping by the modal strain-energy method"
    );
    let _ = writeln!(
        out,
        "  {:<5}{:>10}{:>16}{:>12}{:>12}",
        "mode", "freq (Hz)", "rates at (Hz)", "damping %", "iterations"
    );
    for m in &a.modes {
        let at = if m.rate_frequency_hz == 0.0 {
            "static".to_string()
        } else {
            format!("{:.3}", m.rate_frequency_hz)
        };
        let _ = writeln!(
            out,
            "  {:<5}{:>10.3}{:>16}{:>12.2}{:>12}",
            m.mode,
            m.frequency_hz,
            at,
            100.0 * m.damping_ratio,
            m.iterations
        );
    }
    let _ = writeln!(
        out,
        "\nDynamic rates: storage rate K' (N/mm) / loss angle (deg) along u, v, w"
    );
    for m in dynamic {
        let _ = writeln!(
            out,
            "  {} ({}; laws {}, {}, {})",
            m.name, m.kind, m.models[0], m.models[1], m.models[2]
        );
        for r in &m.at {
            let mut line = format!("    {:<12}{:>8.2} Hz ", r.at, r.frequency_hz);
            for ax in 0..3 {
                if m.static_n_per_m[ax] > 0.0 {
                    let _ = write!(
                        line,
                        "  {:>8.1} / {:>4.1}",
                        r.storage_n_per_m[ax] / 1e3,
                        r.loss_angle_deg[ax]
                    );
                } else {
                    line.push_str("         -       ");
                }
            }
            let _ = writeln!(out, "{}", line.trim_end());
        }
    }
}

fn ked_tables(out: &mut String, a: &Analysis) {
    ked_table(out, "KED, vehicle axes (%)", &a.ked.vehicle);
    ked_table(out, "KED, principal inertia axes (%)", &a.ked.principal);
    ked_table(out, "KED, torque-roll-axis frame (%)", &a.ked.tra);
}

/// Torque roll axis and its closest mode, principal moments of inertia, elastic centre.
fn axes_and_centre(out: &mut String, a: &Analysis) {
    let t = &a.tra;
    let _ = writeln!(
        out,
        "\nTorque roll axis: ({:.4}, {:.4}, {:.4}), {:.2} deg from the crank axis",
        t.direction[0], t.direction[1], t.direction[2], t.angle_to_crank_deg
    );
    let _ = writeln!(
        out,
        "  closest mode: {} at {:.3} Hz, {:.1} % roll about the TRA, rotation axis {:.2} deg from the TRA",
        t.closest_mode,
        t.closest_mode_frequency_hz,
        t.closest_mode_roll_percent,
        t.angle_to_mode_axis_deg
    );
    let p = &a.principal_inertia;
    let _ = writeln!(
        out,
        "Principal moments of inertia (kg*m^2): {:.3}, {:.3}, {:.3}",
        p.moments_kg_m2[0], p.moments_kg_m2[1], p.moments_kg_m2[2]
    );
    if let Some(e) = &a.elastic_centre {
        let _ = writeln!(
            out,
            "Elastic centre: {} at ({:.1}, {:.1}, {:.1}) mm (coupling residual {:.3})",
            if e.exists {
                "exists"
            } else {
                "does not exist; least-squares point"
            },
            e.position_m[0] * 1e3,
            e.position_m[1] * 1e3,
            e.position_m[2] * 1e3,
            e.residual
        );
    }
}

fn static_cases(out: &mut String, a: &Analysis) {
    static_case(out, "Static, gravity", &a.statics.gravity);
    if let Some(c) = &a.statics.torque_reaction {
        let m = c.applied;
        let tq = (m[3] * m[3] + m[4] * m[4] + m[5] * m[5]).sqrt();
        static_case(
            out,
            &format!("Static, torque reaction {tq:.1} N*m about the crank axis"),
            c,
        );
    }
}

/// The load cases: one summary line per case (largest deflection, snubbers engaged,
/// iterations, pass/fail), the modes about the `modes_at` case, then each case's mounts.
fn load_cases(out: &mut String, l: &LoadCaseResults) {
    let _ = writeln!(
        out,
        "\nLoad cases on the nonlinear mounts ({})",
        if l.pass { "all pass" } else { "FAIL" }
    );
    let _ = writeln!(
        out,
        "  {:<18}{:>14}  {:<20}{:>9}{:>7}  verdict",
        "case", "max defl (mm)", "at", "snubbers", "iter"
    );
    for c in &l.cases {
        let _ = writeln!(
            out,
            "  {:<18}{:>14.3}  {:<20}{:>9}{:>7}  {}",
            c.name,
            c.largest_deflection_m * 1e3,
            c.largest_deflection_at,
            c.snubbers_engaged,
            c.iterations,
            if c.pass { "pass" } else { "FAIL" }
        );
    }
    if let Some(m) = &l.modes_at {
        let _ = writeln!(
            out,
            "\nModes about the {} equilibrium with the tangent rates",
            m.case
        );
        let _ = writeln!(
            out,
            "  {:<5}{:>14}{:>15}{:>10}",
            "mode", "static (Hz)", "tangent (Hz)", "change"
        );
        for j in 0..6 {
            let _ = writeln!(
                out,
                "  {:<5}{:>14.3}{:>15.3}{:>9.2}%",
                j + 1,
                m.static_frequencies_hz[j],
                m.frequencies_hz[j],
                m.change_percent[j]
            );
        }
    }
    for c in &l.cases {
        load_case(out, c);
    }
}

fn load_case(out: &mut String, c: &CaseResult) {
    let _ = writeln!(out, "\nLoad case {}", c.name);
    cg_motion(out, c.cg_displacement_m, c.rotation_rad);
    let _ = writeln!(
        out,
        "  {:<12} {:>27}   {:>30}   {:>24}",
        "mount", "deflection u, v, w (mm)", "reaction u, v, w (N)", "snubber u, v, w (mm)"
    );
    for m in &c.mounts {
        let dl = m.deflection_local_m;
        let fl = m.reaction_local_n;
        let s = m.snubber_engagement_m;
        let _ = writeln!(
            out,
            "  {:<12} {:>9.3}{:>9.3}{:>9.3}   {:>10.1}{:>10.1}{:>10.1}   {:>8.3}{:>8.3}{:>8.3}",
            m.name,
            dl[0] * 1e3,
            dl[1] * 1e3,
            dl[2] * 1e3,
            fl[0],
            fl[1],
            fl[2],
            s[0] * 1e3,
            s[1] * 1e3,
            s[2] * 1e3
        );
    }
    for r in &c.reasons {
        let _ = writeln!(out, "  fails: {r}");
    }
}

/// Pass/fail of the frequency limits and the mode separation: the limits and where they
/// come from, one line per verdict, then why a failing layout fails, with the amounts.
fn verdicts(out: &mut String, a: &Analysis) {
    let v = &a.verdicts;
    let l = &v.limits;
    let mark = |ok: bool| if ok { "pass" } else { "FAIL" };
    let _ = writeln!(out, "\nVerdicts (limits: {})", l.describe());
    let _ = writeln!(
        out,
        "  [{}] first mode >= {:.2} Hz (lowest {:.2} Hz)",
        mark(v.above_lower_limit),
        l.lower_hz,
        v.min_frequency_hz
    );
    let _ = writeln!(
        out,
        "  [{}] every mode <= {:.2} Hz (highest {:.2} Hz)",
        mark(v.all_below_upper_limit),
        l.upper_hz,
        v.max_frequency_hz
    );
    let pairs: Vec<String> = v
        .close_pairs
        .iter()
        .map(|p| format!("{}-{}", p[0], p[1]))
        .collect();
    let need = match l.separation {
        crate::limits::Separation::Hz(d) => format!("{d:.2} Hz"),
        crate::limits::Separation::Ratio(r) => format!("{:.1} % of the lower mode", r * 100.0),
    };
    let _ = writeln!(
        out,
        "  [{}] adjacent modes >= {need} apart (smallest gap {:.3} Hz{})",
        mark(v.separation_ok),
        v.min_gap_hz,
        if pairs.is_empty() {
            String::new()
        } else {
            format!("; too close: {}", pairs.join(", "))
        }
    );
    for r in &v.reasons {
        let _ = writeln!(out, "  fails: {r}");
    }
}

/// `modes.csv`: one row per mode with frequency, dominant DOFs and the vehicle-axes KED.
pub fn modes_csv(a: &Analysis) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "mode",
        "frequency_hz",
        "dominant",
        "ked_max_percent",
        "ked_x_percent",
        "ked_y_percent",
        "ked_z_percent",
        "ked_rx_percent",
        "ked_ry_percent",
        "ked_rz_percent",
        "dominant_principal",
        "dominant_tra",
        "damping_ratio",
        "rate_frequency_hz",
    ])?;
    for m in &a.modes {
        let mut row = vec![
            m.mode.to_string(),
            format!("{:.6}", m.frequency_hz),
            m.dominant.to_string(),
            format!("{:.4}", m.ked_max_percent),
        ];
        row.extend(m.ked_percent.iter().map(|v| format!("{v:.4}")));
        row.push(m.dominant_principal.to_string());
        row.push(m.dominant_tra.to_string());
        row.push(format!("{:.6}", m.damping_ratio));
        row.push(format!("{:.6}", m.rate_frequency_hz));
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// `load_cases.csv`: one row per load case and mount, SI: the local deflections,
/// reactions, tangent rates and snubber engagements along u, v, w, the smallest margins
/// to the end of travel and to the load limit (empty without one), the case's verdict.
pub fn load_cases_csv(l: &LoadCaseResults) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec!["case".to_string(), "mount".to_string()];
    for q in [
        "deflection_m",
        "reaction_n",
        "tangent_rate_n_per_m",
        "snubber_m",
    ] {
        head.extend(["u", "v", "w"].map(|a| format!("{q}_{a}")));
    }
    head.extend(["travel_margin_m", "force_margin_n", "case_pass"].map(String::from));
    w.write_record(&head)?;
    let min = |v: &[Option<f64>; 3]| {
        v.iter()
            .flatten()
            .copied()
            .reduce(f64::min)
            .map_or(String::new(), |x| format!("{x:.9e}"))
    };
    for c in &l.cases {
        for m in &c.mounts {
            let mut row = vec![c.name.clone(), m.name.clone()];
            for v in [
                m.deflection_local_m,
                m.reaction_local_n,
                m.tangent_rate_n_per_m,
                m.snubber_engagement_m,
            ] {
                row.extend(v.iter().map(|x| format!("{x:.9e}")));
            }
            row.push(min(&m.travel_margin_m));
            row.push(min(&m.force_margin_n));
            row.push(c.pass.to_string());
            w.write_record(&row)?;
        }
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// The files of `mountopt analyze --out DIR`: `analysis.json` (the JSON contract, SI)
/// and `modes.csv`; with load cases also `load_cases.csv`.
pub fn outputs(a: &Analysis) -> Result<Vec<Output>, OutputError> {
    let mut out = vec![
        Output::json("analysis.json", a)?,
        Output::new("modes.csv", modes_csv(a)?),
    ];
    if let Some(l) = &a.load_cases {
        out.push(Output::new("load_cases.csv", load_cases_csv(l)?));
    }
    Ok(out)
}
