//! The HTML report (`mountopt report`, `--report`), without a browser: the page's
//! structure per command (one `<svg>` per plot, each with its `<title>`, in the order and
//! with the names `mountopt::html::plot_titles` gives, and the plots each command must
//! have), a self-contained page (no http(s) URL, no script, no src/href, a CSP that
//! forbids fetching), tolerant reading (unknown fields ignored), and the CLI's errors
//! (not an output directory, broken file, `--pdf` without Chromium: exit 2, nothing
//! written). The physics drawn is checked against the analysis it comes from: the
//! closest mode's rotation axis, taken from its shape at the CG, makes the analysis's
//! `angle_to_mode_axis_deg` with the TRA. Chromium's own checks (console, network,
//! screenshot, PDF pages) are `scripts/report/run.sh`, which `.ci/run` runs.

mod common;

use common::*;
use mountopt::html;
use std::path::{Path, PathBuf};

/// The plots each command's page must have (title prefixes), shared with the Chromium check.
fn required(kind: &str) -> Vec<String> {
    let v: serde_json::Value =
        serde_json::from_str(include_str!("../scripts/report/required_titles.json")).unwrap();
    v[kind]
        .as_array()
        .unwrap_or_else(|| panic!("no required titles for {kind}"))
        .iter()
        .map(|t| t.as_str().unwrap().to_string())
        .collect()
}

fn problem(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name)
}

/// Run a command with `--out DIR --report`; the directory.
fn run(tmp: &Path, name: &str, args: &[&str]) -> PathBuf {
    let dir = tmp.join(name);
    let mut a: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    a.extend(["--out".into(), dir.display().to_string(), "--report".into()]);
    let o = mountopt(&a, None);
    assert_eq!(o.code, Some(0), "{args:?}: {}", o.stderr);
    assert!(
        dir.join("report.html").is_file(),
        "{args:?}: no report.html"
    );
    dir
}

/// The `<title>` texts of the page's `<svg>`s, in order (the first child of each).
fn svg_titles(page: &str) -> Vec<String> {
    page.match_indices("<svg")
        .map(|(i, _)| {
            let rest = &page[i..];
            let open_end = rest.find('>').expect("svg tag closes");
            let after = rest[open_end + 1..].trim_start();
            assert!(
                after.starts_with("<title>"),
                "svg without a first-child title: {}",
                &rest[..200.min(rest.len())]
            );
            let t = &after["<title>".len()..];
            t[..t.find("</title>").expect("title closes")].to_string()
        })
        .collect()
}

/// Whether a plot draws the text `t` (plotters writes `<text …>\nT\n</text>`).
fn draws(page: &str, t: &str) -> bool {
    page.contains(&format!(">\n{t}\n</text>"))
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// The page is self-contained and its SVG titles are the library's list.
fn check_page(dir: &Path, required: &[String]) -> Vec<String> {
    let page = std::fs::read_to_string(dir.join("report.html")).expect("read page");
    for bad in [
        "http://", "https://", "<script", " src=", " href=", "url(", "@import",
    ] {
        assert!(
            !page.contains(bad),
            "{}: page contains {bad:?}",
            dir.display()
        );
    }
    assert!(
        page.contains("content=\"default-src 'none'; style-src 'unsafe-inline'\""),
        "no CSP"
    );
    let titles: Vec<String> = svg_titles(&page).iter().map(|t| unescape(t)).collect();
    let want = html::plot_titles(dir).expect("plot titles");
    assert_eq!(titles, want, "{}: SVG titles", dir.display());
    for r in required {
        assert!(
            titles.iter().any(|t| t.starts_with(r)),
            "{}: no plot titled {r:?} in {titles:?}",
            dir.display()
        );
    }
    // One printed page per section, as the page says.
    let sections = page.matches("<section class=\"page\">").count();
    assert!(page.contains(&format!(
        "<meta name=\"mountopt-pages\" content=\"{sections}\">"
    )));
    titles
}

#[test]
fn analyze_report_has_band_ked_tra_statics() {
    let tmp = tempfile::tempdir().unwrap();
    let p = problem("thesis.toml");
    let dir = run(tmp.path(), "an", &["analyze", p.to_str().unwrap()]);
    let titles = check_page(&dir, &required("analyze"));
    assert_eq!(titles.len(), 6, "{titles:?}");
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    // The band's lines are labelled with their values (thesis: idle 33.33 Hz, 23.57 Hz).
    assert!(page.contains("idle firing 33.33 Hz"));
    assert!(page.contains("0.707 × idle 23.57 Hz"));
    // Every KED cell of the vehicle table is printed: mode 1 is 31.6 % x and 63.4 % rz.
    assert!(draws(&page, "31.6") && draws(&page, "63.4"));
    // A failing design says which verdict fails and why, with the analysis's reason:
    // the thesis's mode 1 (3.408 Hz) is below the 5 Hz floor of its [criteria].
    assert!(page.contains("first mode ≥ f_lo"));
    assert!(page.contains("mode 1 at 3.408 Hz is 1.592 Hz below the lower limit 5.00 Hz"));
    assert!(
        page.contains("the problem&#x27;s [criteria] limits")
            || page.contains("the problem's [criteria] limits")
    );
}

#[test]
fn tra_plot_mode_axis_is_the_analysis_axis() {
    let tmp = tempfile::tempdir().unwrap();
    let p = problem("thesis.toml");
    let dir = run(tmp.path(), "an", &["analyze", p.to_str().unwrap()]);
    let a: html::read::Analysis = html::read::json(&dir.join("analysis.json")).unwrap();
    let axis = html::analyze::mode_axis(&a, a.tra.closest_mode - 1).unwrap();
    let angle = html::plots::axis_angle_deg(axis, a.tra.direction);
    assert!(
        (angle - a.tra.angle_to_mode_axis_deg).abs() < 1e-6,
        "mode axis from the shape {angle}°, analysis {}°",
        a.tra.angle_to_mode_axis_deg
    );
    let to_crank = html::plots::axis_angle_deg(a.tra.direction, a.tra.crank);
    assert!((to_crank - a.tra.angle_to_crank_deg).abs() < 1e-6);
}

#[test]
fn optimize_report_has_before_after_convergence_bounds() {
    let tmp = tempfile::tempdir().unwrap();
    let p = problem("thesis-stiffness.toml");
    let dir = run(
        tmp.path(),
        "opt",
        &[
            "optimize",
            p.to_str().unwrap(),
            "--budget",
            "600",
            "--quiet",
        ],
    );
    let mut req = required("optimize");
    req.push("KED heatmap of the best design".into());
    let titles = check_page(&dir, &req);
    assert_eq!(titles.len(), 4, "{titles:?}");
    // Every variable of summary.json is drawn with its unit, and the constraints listed.
    let s: html::read::Summary = html::read::json(&dir.join("summary.json")).unwrap();
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for (name, _) in &s.variables {
        assert!(draws(&page, name), "variable {name} not drawn");
    }
    assert!(page.contains(" N/mm"), "rates without their unit");
    for (name, _, binds) in html::optimize::constraints(&s) {
        assert!(page.contains(&name), "constraint {name} not listed");
        let _ = binds;
    }
}

#[test]
fn robust_report_has_a_histogram_per_output() {
    let tmp = tempfile::tempdir().unwrap();
    let p = problem("thesis-robust.toml");
    let dir = run(
        tmp.path(),
        "rob",
        &["robust", p.to_str().unwrap(), "--samples", "400", "--quiet"],
    );
    let titles = check_page(&dir, &required("robust"));
    let r: html::read::Robust = html::read::json(&dir.join("robust.json")).unwrap();
    let outputs = 2 * r.modes.len()
        + r.separations.len()
        + r.objective.len()
        + usize::from(r.max_static_deflection_m.is_some());
    assert_eq!(titles.len(), outputs, "one histogram per output");
    // A histogram with limits says its σ-level and Cpk; f2's are robust.json's.
    let f2 = &r.modes[1].frequency_hz.capability;
    let want = format!(
        "{:.2} σ, Cpk {:.2}",
        f2.sigma_level.unwrap(),
        f2.cpk.unwrap()
    );
    assert!(titles[1].contains(&want), "{} lacks {want}", titles[1]);
}

#[test]
fn vehicle_report_marks_overlapping_rigid_frame_curves() {
    let tmp = tempfile::tempdir().unwrap();
    let p = problem("vehicle.toml");
    let dir = run(
        tmp.path(),
        "veh",
        &["vehicle", p.to_str().unwrap(), "--stages"],
    );
    let mut req = required("vehicle");
    req.push("Transmissibility |u_frame|/|u_engine| per mount, rigid frame".into());
    req.push("Transmitted force per mount, rigid frame".into());
    let titles = check_page(&dir, &req);
    assert_eq!(titles.len(), 4);
    // The rigid frame's transmissibility curves lie on top of each other: said and marked.
    let rigid = titles
        .iter()
        .find(|t| t.starts_with("Transmissibility") && t.contains("rigid"))
        .unwrap();
    assert!(rigid.contains("overlapping curves marked"), "{rigid}");
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(page.contains("stage 4 (584 DOF)"), "stage table");
}

#[test]
fn several_directories_make_one_page_and_unknown_fields_are_ignored() {
    let tmp = tempfile::tempdir().unwrap();
    let p = problem("thesis.toml");
    let dir = run(tmp.path(), "an", &["analyze", p.to_str().unwrap()]);
    // A newer analysis.json with fields this version does not know still renders.
    let path = dir.join("analysis.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["mount_dynamics"] = serde_json::json!({"frequencies_hz": [10.0, 20.0]});
    v["modes"][0]["dynamic_stiffness"] = serde_json::json!([1, 2, 3]);
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let out = tmp.path().join("both.html");
    let o = mountopt(
        &[
            "report",
            dir.to_str().unwrap(),
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    let page = std::fs::read_to_string(&out).unwrap();
    assert_eq!(svg_titles(&page).len(), 12, "two analyses, six plots each");
}

#[test]
fn bad_directories_are_exit_2_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = mountopt(&["report", empty.to_str().unwrap()], None);
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    assert!(
        o.stderr.contains("analysis.json") && o.stderr.contains("empty"),
        "{}",
        o.stderr
    );
    assert!(entries(&empty).is_empty());
    // A broken file: the message names it and the key path.
    let broken = tmp.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::write(broken.join("analysis.json"), r#"{"name": "x", "modes": 3}"#).unwrap();
    let o = mountopt(&["report", broken.to_str().unwrap()], None);
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    assert!(o.stderr.contains("analysis.json"), "{}", o.stderr);
    assert_eq!(entries(&broken), ["analysis.json"]);
    // --report without --out is refused by analyze and vehicle.
    let p = problem("thesis.toml");
    let o = mountopt(&["analyze", p.to_str().unwrap(), "--report"], None);
    assert_eq!(o.code, Some(2), "{}", o.stderr);
}

#[test]
fn pdf_without_chromium_is_a_clear_error_before_writing() {
    let tmp = tempfile::tempdir().unwrap();
    let p = problem("thesis.toml");
    let dir = tmp.path().join("an");
    let o = mountopt(
        &[
            "analyze",
            p.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(o.code, Some(0));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(["report", dir.to_str().unwrap(), "--pdf"])
        .env("MOUNTOPT_CHROMIUM", tmp.path().join("no-such-browser"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("Chromium not found") && err.contains("apt-get install chromium"),
        "{err}"
    );
    assert_eq!(
        entries(&dir),
        ["analysis.json", "modes.csv"],
        "nothing written"
    );
}
