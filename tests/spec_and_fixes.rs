//! End to end through the binary: the supplier specification (`mountopt spec`, `spec/` of
//! optimize) and the new-user fixes of issue 16 item 4.
//!
//! - spec values against an independent source: `analyze --json` of the same file (the
//!   statics' reactions, negated: force on the mount; the modes' frequencies), the file's
//!   rates, the `[tolerance]` σ (±3σ); rounding (4 significant figures, 0.1 mm); the
//!   tolerance precedence (part > `[tolerance]` > not specified); bad input exit 2 with
//!   nothing written;
//! - one set of limits: `analyze` fails the thesis layout on the optimizer's 5 Hz floor
//!   and says by how much; an `[optimize.objective]` band is what `analyze` judges by;
//!   optimize's table names the broken constraint;
//! - outputs follow the umask (022 gives 0644, 027 gives 0640), checkpoints included;
//! - `best.toml` keeps the source's comments, rounds, and re-analyses to the same verdicts;
//! - the rigid frame's transmissibility plot says its curves overlap, and no curve has a
//!   reference line's colour.

mod common;

use common::*;
use serde_json::Value;
use std::path::Path;

fn problem(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name)
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// `x` to 4 significant figures, computed here independently of the library.
fn sig4(x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let e = x.abs().log10().floor() as i32;
    let s = 10f64.powi(3 - e);
    (x * s).round() / s
}

fn spec(file: &Path, out: &Path) -> Output {
    mountopt(
        &[
            "spec".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        None,
    )
}

#[test]
fn spec_sheets_carry_the_analysis_values_rounded() {
    let d = tempfile::tempdir().unwrap();
    let file = problem("thesis-robust.toml");
    let r = spec(&file, d.path());
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let names = entries(d.path());
    for n in [
        "index.html",
        "index.csv",
        "spec.json",
        "01-front.html",
        "04-right_rear.json",
    ] {
        assert!(names.contains(&n.to_string()), "{n} missing: {names:?}");
    }
    let s = read_json(&d.path().join("spec.json"));
    let (a, _) = analyze_json(&file);
    assert_eq!(s["units"]["stiffness"], "N/mm");
    // The frequencies: idle firing, the six modes of the analysis, 10/25/50/100 Hz.
    let f = s["frequencies"].as_array().unwrap();
    assert_eq!(f.len(), 11);
    assert_eq!(num(&f[0]["hz"]), sig4(num(&a["firing_frequency_hz"])));
    for (j, fa) in frequencies(&a).iter().enumerate() {
        assert_eq!(num(&f[j + 1]["hz"]), sig4(*fa), "mode {}", j + 1);
    }
    let fixed: Vec<f64> = f[7..].iter().map(|x| num(&x["hz"])).collect();
    assert_eq!(fixed, [10.0, 25.0, 50.0, 100.0]);
    let file_rates = [
        [150.0, 700.0, 150.0],
        [160.0, 710.0, 160.0],
        [50.0, 300.0, 50.0],
        [50.0, 300.0, 50.0],
    ];
    let grav = a["statics"]["gravity"]["mounts"].as_array().unwrap();
    for (i, m) in s["mounts"].as_array().unwrap().iter().enumerate() {
        for (k, dir) in m["directions"].as_array().unwrap().iter().enumerate() {
            let rate = num(&dir["static_rate"]);
            assert_eq!(rate, file_rates[i][k]);
            // Preload: the force ON the mount = minus the reaction on the powertrain.
            let reaction = num(&grav[i]["reaction_local_n"][k]);
            assert_eq!(
                num(&dir["preload_n"]),
                sig4(-reaction),
                "mount {i} axis {k}"
            );
            let defl_mm = num(&grav[i]["deflection_local_m"][k]) * 1e3;
            assert_eq!(num(&dir["deflection"]), sig4(defl_mm));
            // [tolerance]: sigma 5 % normal, window ±3 sigma = ±15 %.
            let w = &dir["window"];
            assert!((num(&w["min"]) - sig4(0.85 * rate)).abs() < 1e-9, "{w}");
            assert!((num(&w["max"]) - sig4(1.15 * rate)).abs() < 1e-9, "{w}");
            assert!(w["source"].as_str().unwrap().contains("sigma 5 %"), "{w}");
            // A constant rate: |K*| = static rate and no loss at every frequency.
            for dy in dir["dynamic"].as_array().unwrap() {
                assert_eq!(num(&dy["magnitude"]), rate);
                assert_eq!(num(&dy["loss_angle"]), 0.0);
            }
        }
    }
    // The sum of the forces on the mounts along vertical (+y) is minus the weight (to
    // the rounding): forces on mounts in vehicle axes from local ones and the axes.
    let mut fy = 0.0;
    for m in s["mounts"].as_array().unwrap() {
        for dir in m["directions"].as_array().unwrap() {
            fy += num(&dir["preload_n"]) * num(&dir["vector"][1]);
        }
    }
    let weight = 150.0 * 9.80665;
    assert!((fy + weight).abs() < 2e-3 * weight, "{fy} vs -{weight}");
    // CSV: units in the headers, positions to 0.1 mm.
    let csv = std::fs::read_to_string(d.path().join("03-left_rear.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for c in [
        "x_mm",
        "euler_b_deg",
        "static_rate_N/mm",
        "rate_min_N/mm",
        "preload_on_mount_N",
        "dynamic_rate_idle_firing_33.33Hz_N/mm",
        "loss_angle_fixed_100Hz_deg",
    ] {
        assert!(header.split(',').any(|h| h == c), "{c} not in {header}");
    }
    assert!(
        csv.lines()
            .nth(1)
            .unwrap()
            .contains(",155.0,450.0,-2000.0,zxz,0.00,75.00,0.00,"),
        "{csv}"
    );
    // HTML: self-contained (no external resource, no script), states the conventions.
    let html = std::fs::read_to_string(d.path().join("01-front.html")).unwrap();
    assert!(!html.contains("<script") && !html.contains("http://") && !html.contains("https://"));
    assert!(html.contains("<style>") && html.contains("@media print"));
    for phrase in [
        "force the powertrain applies to the mount",
        "Rz(a)·Rx(b)·Rz(c)",
        "static rate (N/mm)",
    ] {
        assert!(html.contains(phrase), "{phrase}");
    }
}

#[test]
fn tolerance_windows_follow_their_precedence() {
    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(problem("thesis-robust.toml")).unwrap();
    // front: its own part tolerances (beat [tolerance]); mid: [tolerance] only;
    // rear mounts: nothing at all.
    let text = replace_once(
        &text,
        "orientation = { euler_zxz = [0, -20, 0] }",
        "orientation = { euler_zxz = [0, -20, 0] }\npart = \"HM-150\"\nrate_tolerance = [0.2, 0.1, 0.2]",
    );
    let text = replace_once(&text, "name = \"*\"\nstiffness = { sigma_percent = 5 }", "name = \"front\"\nstiffness = { sigma_percent = 5 }\n\n[[tolerance.mount]]\nname = \"mid\"\nstiffness = { uniform = 16 }");
    let file = write(d.path(), "p.toml", &text);
    let out = d.path().join("out");
    let r = spec(&file, &out);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let s = read_json(&out.join("spec.json"));
    let m = s["mounts"].as_array().unwrap();
    assert_eq!(m[0]["part"], "HM-150");
    let w = |i: usize, k: usize| m[i]["directions"][k]["window"].clone();
    // front: ±20 %, ±10 %, ±20 % of 150, 700, 150 N/mm from rate_tolerance.
    assert_eq!((num(&w(0, 0)["min"]), num(&w(0, 0)["max"])), (120.0, 180.0));
    assert_eq!((num(&w(0, 1)["min"]), num(&w(0, 1)["max"])), (630.0, 770.0));
    assert!(w(0, 1)["source"]
        .as_str()
        .unwrap()
        .contains("rate_tolerance"));
    // mid: uniform ±16 N/mm (absolute).
    assert_eq!((num(&w(1, 1)["min"]), num(&w(1, 1)["max"])), (694.0, 726.0));
    assert!(
        w(1, 1)["source"]
            .as_str()
            .unwrap()
            .contains("uniform ±16 N/mm"),
        "{}",
        w(1, 1)
    );
    // rear: never invented.
    assert!(w(2, 0).is_null() && w(3, 2).is_null());
    let csv = std::fs::read_to_string(out.join("03-left_rear.csv")).unwrap();
    assert!(csv.contains(",,,not specified,"), "{csv}");
}

#[test]
fn spec_bad_input_is_exit_2_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let r = spec(&d.path().join("missing.toml"), &out);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("missing.toml"), "{}", r.stderr);
    let bad = replace_once(
        THESIS,
        "stiffness = [150, 700, 150]",
        "stiffness = [150, 700, 150]\nrate_tolerance = [2, 0.1, 0.1]",
    );
    let file = write(d.path(), "bad.toml", &bad);
    let r = spec(&file, &out);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert_names_key(&r.stderr, "mount[0].rate_tolerance");
    assert!(
        r.stderr.contains("bad.toml") && r.stderr.contains("found 2"),
        "{}",
        r.stderr
    );
    assert!(!out.exists(), "nothing written after exit 2");
}

#[test]
fn analyze_judges_by_the_optimizers_limits_and_says_why() {
    // The thesis layout: mode 1 at 3.41 Hz under the 5 Hz floor the optimizer always had.
    let r = mountopt(&["analyze".as_ref(), thesis_path().as_os_str()], None);
    assert_eq!(r.code, Some(0));
    assert!(r.stdout.contains("Verdicts (limits: band 5.00 to 23.57 Hz, adjacent modes >= 1.00 Hz apart (from [criteria]))"), "{}", r.stdout);
    assert!(
        r.stdout
            .contains("[FAIL] first mode >= 5.00 Hz (lowest 3.41 Hz)"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout
            .contains("fails: mode 1 at 3.408 Hz is 1.592 Hz below the lower limit 5.00 Hz"),
        "{}",
        r.stdout
    );
    let (a, _) = analyze_json(&thesis_path());
    assert_eq!(a["verdicts"]["pass"], false);
    assert_eq!(a["verdicts"]["limits"]["source"], "criteria");
    // A file whose [optimize.objective] lowers the band: analyze uses that band.
    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(problem("thesis-stiffness.toml")).unwrap();
    let text = replace_once(
        &text,
        "[optimize.objective]\n",
        "[optimize.objective]\nf_lo = 3\n",
    );
    let file = write(d.path(), "lo.toml", &text);
    let (a, r) = analyze_json(&file);
    assert_eq!(a["verdicts"]["pass"], true, "{}", r.stdout);
    assert_eq!(a["verdicts"]["limits"]["source"], "optimize_objective");
    assert_eq!(num(&a["verdicts"]["limits"]["lower_hz"]), 3.0);
    // The optimizer names the constraint the nominal design breaks, with the amount.
    let out = d.path().join("out");
    let r = mountopt(
        &[
            "optimize".as_ref(),
            problem("thesis-stiffness.toml").as_os_str(),
            "--budget".as_ref(),
            "2000".as_ref(),
            "--quiet".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        None,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stdout.contains("limits: band 5.00 to 23.57 Hz"),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains(
            "before infeasible: mode 1 at 3.408 Hz is 1.592 Hz below the lower limit 5.00 Hz"
        ),
        "{}",
        r.stdout
    );
    let s = read_json(&out.join("summary.json"));
    // Every "after infeasible" line matches summary.json's feasibility.
    let after = r
        .stdout
        .lines()
        .any(|l| l.starts_with("after infeasible: "));
    assert_eq!(after, s["violations"]["feasible"] == false, "{}", r.stdout);
}

/// Every file under `dir`, recursively.
fn files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            v.extend(files(&p));
        } else {
            v.push(p);
        }
    }
    v
}

#[cfg(unix)]
#[test]
fn outputs_follow_the_umask() {
    use std::os::unix::fs::PermissionsExt;
    let d = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_mountopt");
    for (mask, args) in [
        (
            "022",
            format!(
                "optimize {} --budget 2000 --quiet --out {}",
                problem("thesis-catalogue.toml").display(),
                d.path().join("o").display()
            ),
        ),
        (
            "027",
            format!(
                "analyze {} --out {}",
                thesis_path().display(),
                d.path().join("a").display()
            ),
        ),
        (
            "022",
            format!(
                "spec {} --out {}",
                problem("thesis-robust.toml").display(),
                d.path().join("s").display()
            ),
        ),
    ] {
        let st = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!("umask {mask}; exec {bin} {args}"))
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{args}: {}",
            String::from_utf8_lossy(&st.stderr)
        );
    }
    for (sub, want) in [("o", 0o644), ("a", 0o640), ("s", 0o644)] {
        let fs = files(&d.path().join(sub));
        assert!(fs.len() >= 2);
        for f in fs {
            let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, want, "{}: {mode:o}", f.display());
        }
    }
    // The optimize directory holds the checkpoint and the spec sheets too.
    assert!(d.path().join("o/checkpoint.json").is_file());
    assert!(d.path().join("o/spec/index.html").is_file());
}

#[test]
fn best_toml_keeps_comments_rounds_and_re_analyses_to_the_same_verdicts() {
    let d = tempfile::tempdir().unwrap();
    let src = problem("thesis-catalogue.toml");
    let out = d.path().join("o");
    let r = mountopt(
        &[
            "optimize".as_ref(),
            src.as_os_str(),
            "--budget".as_ref(),
            "3000".as_ref(),
            "--quiet".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        None,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let best = std::fs::read_to_string(out.join("best.toml")).unwrap();
    let source = std::fs::read_to_string(&src).unwrap();
    // Every comment line of the source outside [optimize] survives.
    let cut = source.find("[optimize]").unwrap_or(source.len());
    let cut = source[..cut].rfind("\n\n").unwrap_or(cut);
    for line in source[..cut]
        .lines()
        .filter(|l| l.trim_start().starts_with('#'))
    {
        assert!(best.contains(line), "comment lost: {line}\n{best}");
    }
    assert!(
        best.contains("length = \"mm\"         # \"mm\" | \"m\""),
        "inline comments kept"
    );
    // Rates to 4 significant figures, positions to 0.1 mm.
    let t: toml::Table = best.parse().unwrap();
    assert!(!t.contains_key("optimize"), "no [optimize]");
    for m in t["mount"].as_array().unwrap() {
        for k in m["stiffness"].as_array().unwrap() {
            let k = k.as_float().or(k.as_integer().map(|i| i as f64)).unwrap();
            assert_eq!(k, sig4(k), "{k} has more than 4 significant figures");
        }
        for x in m["position"].as_array().unwrap() {
            let x = x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap();
            assert!((x * 10.0 - (x * 10.0).round()).abs() < 1e-9, "{x}");
        }
    }
    // The same verdicts as the design the optimizer reported.
    let s = read_json(&out.join("summary.json"));
    let (a, _) = analyze_json(&out.join("best.toml"));
    let f: Vec<f64> = s["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    let v = &a["verdicts"];
    assert_eq!(v["above_lower_limit"], f[0] >= 5.0);
    assert_eq!(v["all_below_upper_limit"], f[5] <= 0.707 * 100.0 / 3.0);
    let sep_ok = f.windows(2).all(|w| w[1] - w[0] >= 1.0);
    assert_eq!(v["separation_ok"], sep_ok, "{f:?}");
    // spec of best.toml: the same sheets as the run's spec/ (parts and windows kept).
    let again = d.path().join("again");
    let r = spec(&out.join("best.toml"), &again);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let (x, y) = (
        read_json(&out.join("spec/spec.json")),
        read_json(&again.join("spec.json")),
    );
    for (mx, my) in x["mounts"]
        .as_array()
        .unwrap()
        .iter()
        .zip(y["mounts"].as_array().unwrap())
    {
        assert_eq!(mx["part"], my["part"]);
        assert_eq!(mx["position"], my["position"]);
        for (dx, dy) in mx["directions"]
            .as_array()
            .unwrap()
            .iter()
            .zip(my["directions"].as_array().unwrap())
        {
            assert_eq!(dx["static_rate"], dy["static_rate"]);
            let (px, py) = (num(&dx["preload_n"]), num(&dy["preload_n"]));
            assert!((px - py).abs() <= 2e-3 * px.abs().max(1.0), "{px} vs {py}");
            assert_eq!(dx["window"]["min"], dy["window"]["min"]);
        }
    }
    assert!(
        x["mounts"][2]["part"].is_string(),
        "a rear mount has a catalogue part"
    );
}

#[test]
fn rigid_frame_plot_says_its_curves_overlap_and_keeps_colours_apart() {
    let d = tempfile::tempdir().unwrap();
    let r = mountopt(
        &[
            "vehicle".as_ref(),
            problem("vehicle.toml").as_os_str(),
            "--stages".as_ref(),
            "--out".as_ref(),
            d.path().as_os_str(),
        ],
        None,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let rigid = std::fs::read_to_string(d.path().join("transmissibility_rigid.svg")).unwrap();
    let flexible = std::fs::read_to_string(d.path().join("transmissibility_flexible.svg")).unwrap();
    assert!(
        rigid.contains("lie on top of each other"),
        "rigid plot says so"
    );
    assert!(
        !flexible.contains("lie on top of each other"),
        "the flexible frame's curves differ"
    );
    for svg in [&rigid, &flexible] {
        // Stroke colours of the drawn lines: the reference lines are black; every other
        // stroke colour is a curve's, distinct, and not a grey (the grid's family).
        let mut colours: Vec<&str> = svg
            .match_indices("stroke=\"#")
            .map(|(i, _)| &svg[i + 8..i + 15])
            .collect();
        colours.sort();
        colours.dedup();
        let curves: Vec<&&str> = colours
            .iter()
            .filter(|c| {
                let h = |k: usize| u8::from_str_radix(&c[k..k + 2], 16).unwrap();
                !(h(1) == h(3) && h(3) == h(5))
            })
            .collect();
        assert!(curves.len() >= 4, "{colours:?}");
        assert!(
            colours.contains(&"#000000"),
            "black reference lines: {colours:?}"
        );
    }
}
