//! End-to-end tests of the load cases on nonlinear mounts through `mountopt analyze`:
//! the standard set with snubbers, the table and JSON it prints, warnings for exceeded
//! limits, a case without equilibrium (exit 2, naming the case), and the independence of
//! the results from the order of the cases and from the file's units.

mod common;

use common::*;
use serde_json::Value;

/// The thesis with an engine torque, a forward direction, the standard cases, snubbers on
/// every mount and `extra` appended.
fn problem(extra: &str) -> String {
    let mut t = replace_once(
        THESIS,
        "name = \"thesis\"\n",
        "name = \"thesis\"\nload_cases = \"standard\"\n",
    );
    t = replace_once(&t, "crank = \"+x\"", "crank = \"+x\"\nforward = \"+z\"");
    t = replace_once(
        &t,
        "idle_rpm = 1000",
        "idle_rpm = 1000\nmax_torque = 200\ngear_ratio = 14.4",
    );
    for (i, o) in [
        "orientation = { euler_zxz = [0, -20, 0] }",
        "orientation = { euler_zxz = [0, 0, 0] }",
    ]
    .iter()
    .enumerate()
    {
        t = replace_once(
            &t,
            o,
            &format!(
                "{o}\ncurve.all = {{ free_travel_mm = {}, snubber_rate = [900, 1500] }}\ncurve.v = {{ free_travel_mm = [1.5, 5], snubber_rate = 4000 }}",
                4 + i
            ),
        );
    }
    format!("{t}\n{extra}")
}

fn run(text: &str) -> (Value, Output) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "problem.toml", text);
    analyze_json(&p)
}

fn case<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["load_cases"]["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no case {name}"))
}

/// Every number of `a` and `b` (same shape) within `tol` relative to `scale`.
fn assert_close(a: &Value, b: &Value, tol: f64, at: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= tol * x.abs().max(y.abs()).max(1e-6),
                "{at}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                assert_close(p, q, tol, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, p) in x {
                if k != "iterations" && k != "residual" {
                    assert_close(p, &y[k], tol, &format!("{at}.{k}"));
                }
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn the_standard_cases_with_snubbers() {
    let (v, out) = run(&problem(""));
    let cases = v["load_cases"]["cases"].as_array().unwrap();
    let names: Vec<&str> = cases.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "curb",
            "bump",
            "rebound",
            "cornering_left",
            "cornering_right",
            "braking",
            "full_throttle",
            "reverse"
        ]
    );
    for c in cases {
        assert!(c["residual"].as_f64().unwrap() <= 1e-9, "{c}");
    }
    // 3 g bump compresses the front and mid mounts into their snubbers.
    let bump = case(&v, "bump");
    assert!(bump["snubbers_engaged"].as_u64().unwrap() >= 2, "{bump}");
    // Curb is the gravity statics where no snubber is engaged.
    let curb = case(&v, "curb");
    assert_eq!(curb["snubbers_engaged"], 0);
    assert_close(
        &curb["cg_displacement_m"],
        &v["statics"]["gravity"]["cg_displacement_m"],
        1e-9,
        "curb",
    );
    let (text_out, _) = {
        let dir = tempfile::tempdir().unwrap();
        let p = write(dir.path(), "problem.toml", &problem(""));
        let o = mountopt(&["analyze".as_ref(), p.as_os_str()], None);
        (o.stdout, o.code)
    };
    assert_contains_all(
        &text_out,
        &[
            "Load cases on the nonlinear mounts",
            "full_throttle",
            "snubber u, v, w (mm)",
        ],
    );
    assert_eq!(out.code, Some(0));
}

#[test]
fn an_exceeded_limit_warns_and_fails_the_case() {
    let text = problem("").replacen(
        "stiffness = [160, 710, 160]",
        "stiffness = [160, 710, 160]\nmax_deflection_mm = [50, 1, 50]",
        1,
    );
    let (v, out) = run(&text);
    let bump = case(&v, "bump");
    assert_eq!(bump["pass"], false);
    assert_eq!(v["load_cases"]["pass"], false);
    let w = stderr_warnings(&out.stderr);
    assert!(
        w.iter()
            .any(|l| l.contains("load case \"bump\" fails: mount \"mid\" deflects")),
        "{w:?}"
    );
    let margin = bump["mounts"][1]["travel_margin_m"][1].as_f64().unwrap();
    assert!(margin < 0.0, "{margin}");
}

#[test]
fn a_case_without_equilibrium_names_the_case() {
    let text = problem(
        "[[load_case]]\nname = \"drop\"\nacceleration_g = [0, -8, 0]\nstart_from = \"curb\"\n",
    )
    .replacen(
        "stiffness = [50, 300, 50]",
        "stiffness = [50, 300, 50]\ncurve.w = { deflection_mm = [-6, 0, 6], force_n = [-300, 0, 300] }",
        1,
    );
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "problem.toml", &text);
    let out = mountopt(&["analyze".as_ref(), p.as_os_str()], None);
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    assert_contains_all(
        &out.stderr,
        &["load case \"", "\"left_rear\"", "runs out", "problem.toml"],
    );
}

#[test]
fn results_do_not_depend_on_the_order_of_the_cases() {
    let a = "[[load_case]]\nname = \"pothole\"\nacceleration_g = [0.3, -4, 0]\n\n[[load_case]]\nname = \"tow\"\npoint_load = [{ point = [0, 300, -2100], force_n = [0, 0, 2000] }]\nstart_from = \"curb\"\n\n[[load_case]]\nname = \"full_throttle\"\ndynamic_factor = 1.6\n";
    let b = "[[load_case]]\nname = \"full_throttle\"\ndynamic_factor = 1.6\n\n[[load_case]]\nname = \"tow\"\npoint_load = [{ point = [0, 300, -2100], force_n = [0, 0, 2000] }]\nstart_from = \"curb\"\n\n[[load_case]]\nname = \"pothole\"\nacceleration_g = [0.3, -4, 0]\n";
    let (va, _) = run(&problem(a));
    let (vb, _) = run(&problem(b));
    for name in ["curb", "bump", "pothole", "tow", "full_throttle", "reverse"] {
        assert_eq!(case(&va, name), case(&vb, name), "{name}");
    }
    // The override took: the full-throttle torque is 1.6 x 200 x 14.4 N*m about +x.
    let t = case(&va, "full_throttle")["applied"][3].as_f64().unwrap();
    assert!((t - 1.6 * 200.0 * 14.4).abs() < 1e-9, "{t}");
}

/// The problem of [`problem`] in SI units (m, N/m, kg*m^2, rad).
fn in_si(text: &str) -> String {
    let mut v: toml::Value = toml::from_str(text).unwrap();
    let scale = |x: &mut toml::Value, f: f64| {
        if let Some(a) = x.as_array_mut() {
            for e in a {
                *e = toml::Value::Float(
                    e.as_float().or(e.as_integer().map(|i| i as f64)).unwrap() * f,
                );
            }
        } else {
            let y = x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap();
            *x = toml::Value::Float(y * f);
        }
    };
    v["units"] = toml::from_str::<toml::Value>(
        "length = \"m\"\nmass = \"kg\"\nstiffness = \"N/m\"\ninertia = \"kg*m^2\"\nangle = \"rad\"",
    )
    .unwrap();
    scale(&mut v["powertrain"]["cg"], 1e-3);
    for k in ["xx", "yy", "zz", "xy", "xz", "yz"] {
        scale(&mut v["powertrain"]["inertia"][k], 1e-6);
    }
    for m in v["mount"].as_array_mut().unwrap() {
        scale(&mut m["position"], 1e-3);
        scale(&mut m["stiffness"], 1e3);
        scale(
            &mut m["orientation"]["euler_zxz"],
            std::f64::consts::PI / 180.0,
        );
        if let Some(c) = m.get_mut("curve").and_then(|c| c.as_table_mut()) {
            for (_, axis) in c.iter_mut() {
                if let Some(r) = axis.get_mut("snubber_rate") {
                    scale(r, 1e3);
                }
            }
        }
    }
    for c in v["load_case"].as_array_mut().into_iter().flatten() {
        for p in c
            .get_mut("point_load")
            .and_then(|p| p.as_array_mut())
            .into_iter()
            .flatten()
        {
            scale(&mut p["point"], 1e-3);
        }
    }
    // Top-level keys before the tables.
    let t = v.as_table().unwrap();
    let mut out = String::new();
    for (k, x) in t.iter().filter(|(_, x)| !x.is_table() && !x.is_array()) {
        out.push_str(&format!("{k} = {x}\n"));
    }
    let mut rest = t.clone();
    rest.retain(|_, x| x.is_table() || x.is_array());
    out + &toml::to_string(&rest).unwrap()
}

#[test]
fn results_do_not_depend_on_the_file_units() {
    let extra = "[[load_case]]\nname = \"tow\"\npoint_load = [{ point = [0, 300, -2100], force_n = [0, 0, 2000], moment_n_m = [10, 0, 0] }]\n";
    let (mm, _) = run(&problem(extra));
    let (si, _) = run(&in_si(&problem(extra)));
    assert_close(&mm["load_cases"], &si["load_cases"], 1e-9, "load_cases");
}

#[test]
fn modes_about_the_curb_with_the_tangent_rates() {
    // The shipped example: its left rear mount's table is 70 N/mm at the curb position
    // (50 N/mm at zero), so the modes about the curb move up.
    let (v, _) = analyze_json(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases.toml"),
    );
    let m = &v["load_cases"]["modes_at"];
    assert_eq!(m["case"], "curb");
    let change: Vec<f64> = m["change_percent"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        change.iter().all(|c| *c >= -1e-9) && change[0] > 1.0,
        "{change:?}"
    );
    let f0: Vec<f64> = m["static_frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(f0, frequencies(&v));
    // With linear curves the tangent rates are the static ones: no change.
    let text = format!(
        "{}\n[[load_case]]\nname = \"rest\"\n",
        replace_once(
            THESIS,
            "name = \"thesis\"\n",
            "name = \"thesis\"\nmodes_at = \"rest\"\n"
        )
    );
    let (v, _) = run(&text);
    for c in v["load_cases"]["modes_at"]["change_percent"]
        .as_array()
        .unwrap()
    {
        assert!(c.as_f64().unwrap().abs() < 1e-9, "{c}");
    }
}

/// `problems/load-cases.toml` with an `[optimize]` section whose static limits take the
/// load cases (`static_keys`).
fn with_optimize(static_keys: &str) -> String {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases.toml"),
    )
    .unwrap();
    format!(
        "{text}\n[optimize.objective]\nframe = \"vehicle\"\nstatic = {{ {static_keys} }}\n\n[[optimize.mount]]\nname = \"front\"\nstiffness = {{ factor = [0.5, 2.0] }}\n"
    )
}

/// The nominal design's static term and its largest relative violation.
fn nominal_statics(text: &str) -> (f64, f64) {
    let p = mountopt::problem::from_str(
        text,
        mountopt::problem::Format::Toml,
        std::path::Path::new("p.toml"),
    )
    .unwrap();
    let o = &p.optimize.as_ref().unwrap().objective;
    let k = p.stiffness_matrix();
    let m = mountopt::modal::solve(&p.mass_matrix(), &k).unwrap();
    let f: [f64; 6] = m.frequencies_hz.into();
    let (t, v) = o.evaluate(&f, &m.modes, &p.layout, &p.powertrain.cg, &k);
    assert!(!v.feasible || v.statics_relative == 0.0);
    (t.statics, v.statics_relative)
}

#[test]
fn the_optimizer_sees_the_load_case_limits_and_snubber_contact() {
    let (v, _) = analyze_json(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases.toml"),
    );
    // The largest excess over a max_force_n / max_deflection_mm in any case, from the
    // analysis (every mount of the example has limits on all three directions but the
    // left and right rear's forces).
    let mut worst: f64 = 0.0;
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases.toml"),
    )
    .unwrap();
    let p = mountopt::problem::from_str(
        &text,
        mountopt::problem::Format::Toml,
        std::path::Path::new("p.toml"),
    )
    .unwrap();
    let lc = p.load_cases.as_ref().unwrap();
    for c in v["load_cases"]["cases"].as_array().unwrap() {
        for (m, curves) in c["mounts"].as_array().unwrap().iter().zip(&lc.mounts) {
            for a in 0..3 {
                let d = m["deflection_local_m"][a].as_f64().unwrap().abs();
                let f = m["reaction_local_n"][a].as_f64().unwrap().abs();
                if let Some(l) = curves.max_deflection_m[a] {
                    worst = worst.max(d / l - 1.0);
                }
                if let Some(l) = curves.max_force_n[a] {
                    worst = worst.max(f / l - 1.0);
                }
            }
        }
    }
    assert!(worst > 0.0, "the example exceeds a limit in full_throttle");
    let (term, viol) = nominal_statics(&with_optimize("load_cases = true"));
    assert!(term > 0.0);
    assert!((viol - worst).abs() < 1e-8, "{viol} vs {worst}");
    // Snubber contact forbidden in full throttle: the front w is 3.885 mm into its
    // snubber past 5 mm of free travel (the analysis's numbers), the largest relative.
    let ft = case(&v, "full_throttle");
    let e = ft["mounts"][0]["snubber_engagement_m"][2].as_f64().unwrap();
    let (_, viol) = nominal_statics(&with_optimize("no_snubber = [\"full_throttle\"]"));
    assert!((viol - e / 0.005).abs() < 1e-8, "{viol} vs {}", e / 0.005);
    // Curb has no snubber contact: no violation.
    let (term, viol) = nominal_statics(&with_optimize("no_snubber = [\"curb\"]"));
    assert_eq!((term, viol), (0.0, 0.0));
}

#[test]
fn no_snubber_names_a_known_case() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "p.toml",
        &with_optimize("no_snubber = [\"curbb\"]"),
    );
    let out = mountopt(&["analyze".as_ref(), p.as_os_str()], None);
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    assert_names_key(&out.stderr, "optimize.objective.static.no_snubber[0]");
    assert_contains_all(&out.stderr, &["unknown load case", "\"curbb\""]);
}

#[test]
fn analyze_out_writes_load_cases_csv() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "problem.toml", &problem(""));
    let out_dir = dir.path().join("out");
    let out = mountopt(
        &[
            "analyze".as_ref(),
            p.as_os_str(),
            "--out".as_ref(),
            out_dir.as_os_str(),
        ],
        None,
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    assert_eq!(
        entries(&out_dir),
        ["analysis.json", "load_cases.csv", "modes.csv"]
    );
    let text = std::fs::read_to_string(out_dir.join("load_cases.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("case,mount,deflection_m_u,"));
    // 8 standard cases x 4 mounts.
    assert_eq!(lines.count(), 32);
    // Without load cases: no such file (the thesis).
    let bare = dir.path().join("bare");
    let out = mountopt(
        &[
            "analyze".as_ref(),
            thesis_path().as_os_str(),
            "--out".as_ref(),
            bare.as_os_str(),
        ],
        None,
    );
    assert_eq!(out.code, Some(0));
    assert_eq!(entries(&bare), ["analysis.json", "modes.csv"]);
}

#[test]
fn the_html_report_lists_the_load_cases() {
    let dir = tempfile::tempdir().unwrap();
    let an = dir.path().join("an");
    let example = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases.toml");
    let out = mountopt(
        &[
            "analyze".as_ref(),
            example.as_os_str(),
            "--out".as_ref(),
            an.as_os_str(),
        ],
        None,
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let page = dir.path().join("report.html");
    let out = mountopt(
        &[
            "report".as_ref(),
            an.as_os_str(),
            "--out".as_ref(),
            page.as_os_str(),
        ],
        None,
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let html = std::fs::read_to_string(&page).unwrap();
    assert_contains_all(
        &html,
        &[
            "Load cases on the nonlinear mounts: load-cases",
            "full_throttle",
            "pothole",
        ],
    );
}

/// Through the file: a curb case and a drive case without gravity (at the engine's
/// gear ratio) on linear mounts are the linear statics' gravity and torque-reaction cases.
#[test]
fn file_cases_on_linear_mounts_are_the_linear_statics() {
    let text = format!(
        "{}\n[[load_case]]\nname = \"rest\"\n\n[[load_case]]\nname = \"tq\"\ntorque = \"drive\"\ngravity = false\n",
        replace_once(THESIS, "idle_rpm = 1000", "idle_rpm = 1000\nmax_torque = 200\ngear_ratio = 14.4")
    );
    let (v, _) = run(&text);
    for (name, st) in [("rest", "gravity"), ("tq", "torque_reaction")] {
        let c = case(&v, name);
        let s = &v["statics"][st];
        assert_close(&c["applied"], &s["applied"], 1e-15, name);
        assert_close(
            &c["cg_displacement_m"],
            &s["cg_displacement_m"],
            1e-12,
            name,
        );
        assert_close(&c["rotation_rad"], &s["rotation_rad"], 1e-12, name);
        for (m, sm) in c["mounts"]
            .as_array()
            .unwrap()
            .iter()
            .zip(s["mounts"].as_array().unwrap())
        {
            assert_close(
                &m["deflection_local_m"],
                &sm["deflection_local_m"],
                1e-11,
                name,
            );
        }
    }
}
