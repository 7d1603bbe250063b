//! End-to-end tests of `mountopt analyze` on valid input, through the built binary.
//!
//! Reference numbers come from outside the code under test:
//! - `shared/pms-model.md`: the thesis example gives 3.41, 5.90, 8.31, 9.90, 12.69,
//!   15.83 Hz (two decimals, so ±0.006 Hz covers the rounding), mode 1 ≈ 32 % x + 63 % rz,
//!   mode 4 ≈ 66 % x + 31 % rz (KED in vehicle axes), firing frequency
//!   `rpm/60 · cylinders · 2/strokes` = 33.33 Hz and the 0.707 criterion;
//! - the thesis, Table 6 (analytical column): 3.4, 5.9, 8.2, 10.0, 12.7, 15.8 Hz (within 2 %);
//! - the TRA closed form `J⁻¹ e / |J⁻¹ e|` (Jeong & Singh 2000), with J built here from
//!   Table 1 in the integral convention (`J_xy = −Ixy`).
//!
//! Invariances: the same problem as JSON gives the identical analysis; the same problem
//! in SI units (m, N/m, kg·m², rad) gives frequencies equal to 1e-9 relative.

mod common;

use common::*;
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;

/// Frequencies from `shared/pms-model.md` (rounded to 0.01 Hz).
const PMS_MODEL_HZ: [f64; 6] = [3.41, 5.90, 8.31, 9.90, 12.69, 15.83];
/// Thesis Table 6, analytical column, Hz.
const TABLE6_ANALYTICAL_HZ: [f64; 6] = [3.4, 5.9, 8.2, 10.0, 12.7, 15.8];
/// Coordinate names in KED order.
const COORDS: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The example problem file of the issue, kept verbatim here (comments included) so that
/// the documented example stays accepted even if `problems/thesis.toml` evolves.
const ISSUE_EXAMPLE: &str = r#"# The reference example: IIT Indore M.Tech thesis (2022), tables 1-5.
# See shared/pms-model.md for the conventions and the numbers it must give
# (3.41, 5.90, 8.31, 9.90, 12.69, 15.83 Hz).
name = "thesis"
description = "IIT Indore M.Tech thesis (2022), tables 1-5"

[units]
length = "mm"         # "mm" | "m"
mass = "kg"           # "kg" | "t"
stiffness = "N/mm"    # "N/mm" | "N/m" | "kN/m"
inertia = "kg*mm^2"   # "kg*mm^2" | "kg*m^2"
angle = "deg"         # "deg" | "rad"

[axes]
vertical = "+y"       # 'up'; gravity acts along -vertical
crank = "+x"          # crankshaft axis (transverse engine: lateral)

[powertrain]
mass = 150
cg = [-45, 450, -1650]
# Table 1. Note: its principal moments (7.94, 13.04, 40.02 kg*m^2) break the triangle
# inequality, which no real body can have; mountopt analyses it with a warning.
inertia = { xx = 4.0e7, yy = 1.3e7, zz = 8.0e6, xy = 1.5e5, xz = 7.0e5, yz = 4.5e5 }
products_of_inertia = "integral"   # Ixy = integral of x*y dm

[engine]
cylinders = 4
strokes = 4
idle_rpm = 1000

# Table 3 positions are in the same global frame as the CG (r = p - CG reproduces
# Table 6); Table 4 rates along local u, v, w; Table 5 Z-X-Z Euler angles.
[[mount]]
name = "front"
position = [-50, 275, -1420]
stiffness = [150, 700, 150]
orientation = { euler_zxz = [0, -20, 0] }

[[mount]]
name = "mid"
position = [-40, 275, -1750]
stiffness = [160, 710, 160]
orientation = { euler_zxz = [0, 0, 0] }

[[mount]]
name = "left_rear"
position = [155, 450, -2000]
stiffness = [50, 300, 50]
orientation = { euler_zxz = [0, 75, 0] }

[[mount]]
name = "right_rear"
position = [-155, 450, -2000]
stiffness = [50, 300, 50]
orientation = { euler_zxz = [0, 75, 0] }
note = "y = 450 mm is assumed: Table 3 omits it; 450 mirrors the left rear and reproduces Table 6 (275 does not)"
"#;

/// Assert the thesis frequencies against pms-model.md and the thesis's Table 6.
fn assert_thesis_frequencies(f: &[f64]) {
    assert_eq!(f.len(), 6);
    for j in 0..6 {
        assert!(
            (f[j] - PMS_MODEL_HZ[j]).abs() <= 0.006,
            "mode {}: {} Hz, pms-model.md says {} Hz",
            j + 1,
            f[j],
            PMS_MODEL_HZ[j]
        );
        let rel = (f[j] - TABLE6_ANALYTICAL_HZ[j]).abs() / TABLE6_ANALYTICAL_HZ[j];
        assert!(
            rel <= 0.02,
            "mode {}: {} Hz is {:.2} % from Table 6's {} Hz",
            j + 1,
            f[j],
            rel * 100.0,
            TABLE6_ANALYTICAL_HZ[j]
        );
    }
}

fn num(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, found {v}"))
}

#[test]
fn thesis_text_report_prints_six_frequencies() {
    let out = mountopt(&["analyze".as_ref(), thesis_path().as_os_str()], None);
    assert_eq!(out.code, Some(0), "stderr:\n{}", out.stderr);
    let (json, _) = analyze_json(&thesis_path());
    let f = frequencies(&json);
    assert_thesis_frequencies(&f);
    // The report's mode table prints each frequency to 0.001 Hz.
    for (j, fj) in f.iter().enumerate() {
        let shown = format!("{fj:.3}");
        let row = out
            .stdout
            .lines()
            .find(|l| {
                let mut w = l.split_whitespace();
                w.next() == Some(&(j + 1).to_string()) && w.next() == Some(shown.as_str())
            })
            .unwrap_or_else(|| {
                panic!(
                    "no mode-table row `{} {shown}` in the report:\n{}",
                    j + 1,
                    out.stdout
                )
            });
        assert!(row.contains(json["modes"][j]["dominant"].as_str().unwrap()));
    }
    // Warnings go to stderr only; stdout is the report proper.
    assert!(!out.stdout.contains("warning:"), "{}", out.stdout);
    assert!(out.stderr.contains("warning: "), "{}", out.stderr);
}

#[test]
fn thesis_json_modes_ked_and_dominant() {
    let (v, _) = analyze_json(&thesis_path());
    let modes = v["modes"].as_array().expect("modes array");
    assert_eq!(modes.len(), 6);
    let f = frequencies(&v);
    assert!(
        f.windows(2).all(|w| w[0] < w[1]),
        "not strictly ascending: {f:?}"
    );
    assert_thesis_frequencies(&f);
    for (j, m) in modes.iter().enumerate() {
        assert_eq!(m["mode"].as_u64(), Some(j as u64 + 1));
        let ked: Vec<f64> = m["ked_percent"]
            .as_array()
            .expect("ked_percent array")
            .iter()
            .map(num)
            .collect();
        assert_eq!(ked.len(), 6);
        let sum: f64 = ked.iter().sum();
        assert!(
            (sum - 100.0).abs() <= 1e-9,
            "mode {}: KED sums to {sum}",
            j + 1
        );
        let dominant = m["dominant"].as_str().expect("dominant is a string");
        assert!(COORDS.contains(&dominant), "dominant {dominant:?}");
        // `dominant` is the coordinate with the largest share, and `ked_max_percent` it.
        let (imax, kmax) = ked
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert_eq!(dominant, COORDS[imax], "mode {}: {ked:?}", j + 1);
        assert_eq!(num(&m["ked_max_percent"]), kmax);
        // ω = 2π f.
        let lambda = num(&m["eigenvalue"]);
        let w = 2.0 * std::f64::consts::PI * f[j];
        assert!((lambda - w * w).abs() <= 1e-9 * lambda);
    }
    // x–yaw coupling of modes 1 and 4 (pms-model.md), to ±1 percentage point.
    let ked = |j: usize, k: usize| num(&modes[j]["ked_percent"][k]);
    for (j, k, want) in [(0, 0, 32.0), (0, 5, 63.0), (3, 0, 66.0), (3, 5, 31.0)] {
        let got = ked(j, k);
        assert!(
            (got - want).abs() <= 1.0,
            "mode {} {}: {got:.2} %, expected {want} ± 1 %",
            j + 1,
            COORDS[k]
        );
    }
}

#[test]
fn thesis_json_firing_frequency_limit_tra_and_warning() {
    let (v, out) = analyze_json(&thesis_path());
    // 1000 rpm, 4 cylinders, 4 strokes: 1000/60 · 4 · 2/4.
    let firing = 1000.0 / 60.0 * 4.0 * 2.0 / 4.0;
    assert!((num(&v["firing_frequency_hz"]) - firing).abs() <= 1e-9);
    assert!((num(&v["upper_limit_hz"]) - 0.707 * firing).abs() <= 1e-9);

    // TRA: unit vector along J⁻¹ e_crank (crank +x), J from Table 1 (integral convention).
    let d: Vec<f64> = v["tra"]["direction"]
        .as_array()
        .expect("tra.direction array")
        .iter()
        .map(num)
        .collect();
    assert_eq!(d.len(), 3);
    let d = Vector3::new(d[0], d[1], d[2]);
    assert!(
        (d.norm() - 1.0).abs() <= 1e-12,
        "|tra.direction| = {}",
        d.norm()
    );
    let (ixx, iyy, izz, ixy, ixz, iyz) = (4.0e7, 1.3e7, 8.0e6, 1.5e5, 7.0e5, 4.5e5);
    let j = Matrix3::new(ixx, -ixy, -ixz, -ixy, iyy, -iyz, -ixz, -iyz, izz) * 1e-6;
    let expect = (j.try_inverse().unwrap() * Vector3::x()).normalize();
    assert!(
        (d - expect).norm() <= 1e-9,
        "tra.direction {d:?}, J⁻¹x/|J⁻¹x| = {expect:?}"
    );

    let w = warnings(&v);
    assert!(
        w.iter().any(|s| s.contains("triangle inequality")),
        "warnings: {w:?}"
    );
    assert!(out.stderr.contains("triangle inequality"), "{}", out.stderr);
}

#[test]
fn issue_example_is_accepted_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "example.toml", ISSUE_EXAMPLE);
    let (v, _) = analyze_json(&p);
    assert_thesis_frequencies(&frequencies(&v));
    assert_eq!(v["name"], "thesis");
}

#[test]
fn json_problem_gives_identical_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let toml_value: toml::Value = toml::from_str(THESIS).expect("thesis parses as TOML");
    let json_text = serde_json::to_string_pretty(&toml_value).unwrap();
    let pt = write(dir.path(), "thesis.toml", THESIS);
    let pj = write(dir.path(), "thesis.json", &json_text);
    let (vt, ot) = analyze_json(&pt);
    let (vj, oj) = analyze_json(&pj);
    assert_eq!(frequencies(&vt), frequencies(&vj));
    // Same numbers in, so the same analysis out, field for field.
    assert_eq!(vt, vj);
    assert_eq!(ot.stderr, oj.stderr);
}

/// Multiply every number of a TOML array by `f`.
fn scale_array(v: &mut toml::Value, f: f64) {
    for x in v.as_array_mut().expect("array") {
        let n = x
            .as_float()
            .or_else(|| x.as_integer().map(|i| i as f64))
            .expect("number");
        *x = toml::Value::Float(n * f);
    }
}

/// The thesis problem rewritten in m, kg, N/m, kg*m^2, rad.
fn thesis_in_si() -> String {
    let mut v: toml::Value = toml::from_str(THESIS).unwrap();
    let t = v.as_table_mut().unwrap();
    let units = t["units"].as_table_mut().unwrap();
    // The conversions below assume these file units.
    for (k, u) in [
        ("length", "mm"),
        ("mass", "kg"),
        ("stiffness", "N/mm"),
        ("inertia", "kg*mm^2"),
        ("angle", "deg"),
    ] {
        assert_eq!(units[k].as_str(), Some(u), "units.{k}");
    }
    for (k, u) in [
        ("length", "m"),
        ("stiffness", "N/m"),
        ("inertia", "kg*m^2"),
        ("angle", "rad"),
    ] {
        units.insert(k.into(), toml::Value::String(u.into()));
    }
    let pt = t["powertrain"].as_table_mut().unwrap();
    scale_array(pt.get_mut("cg").unwrap(), 1e-3);
    for (_, x) in pt["inertia"].as_table_mut().unwrap().iter_mut() {
        let n = x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        *x = toml::Value::Float(n.unwrap() * 1e-6);
    }
    for m in t["mount"].as_array_mut().unwrap() {
        let m = m.as_table_mut().unwrap();
        scale_array(m.get_mut("position").unwrap(), 1e-3);
        scale_array(m.get_mut("stiffness").unwrap(), 1e3);
        let o = m.get_mut("orientation").unwrap().as_table_mut().unwrap();
        assert_eq!(o.len(), 1, "only euler_zxz expected in the thesis");
        scale_array(
            o.get_mut("euler_zxz").unwrap(),
            std::f64::consts::PI / 180.0,
        );
    }
    toml::to_string(&v).unwrap()
}

#[test]
fn si_units_give_the_same_frequencies() {
    let dir = tempfile::tempdir().unwrap();
    let si = thesis_in_si();
    assert!(si.contains("\"N/m\"") && si.contains("\"rad\""), "{si}");
    let p_si = write(dir.path(), "thesis_si.toml", &si);
    let (v_si, _) = analyze_json(&p_si);
    let (v_mm, _) = analyze_json(&thesis_path());
    let (a, b) = (frequencies(&v_mm), frequencies(&v_si));
    for j in 0..6 {
        assert!(
            (a[j] - b[j]).abs() <= 1e-9 * a[j],
            "mode {}: {} Hz (mm file) vs {} Hz (SI file)",
            j + 1,
            a[j],
            b[j]
        );
    }
}

#[test]
fn out_dir_gets_exactly_analysis_json_and_modes_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("results").join("thesis");
    let out = mountopt(
        &[
            "analyze".as_ref(),
            thesis_path().as_os_str(),
            "--json".as_ref(),
            "--out".as_ref(),
            out_dir.as_os_str(),
        ],
        None,
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    assert_eq!(entries(&out_dir), ["analysis.json", "modes.csv"]);

    let stdout_json: Value = serde_json::from_str(&out.stdout).unwrap();
    let file_json: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("analysis.json")).unwrap())
            .expect("analysis.json parses");
    assert_eq!(file_json, stdout_json);
    let f = frequencies(&file_json);
    assert_thesis_frequencies(&f);

    let mut rdr = csv::Reader::from_path(out_dir.join("modes.csv")).expect("modes.csv");
    let header = rdr.headers().unwrap().clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("modes.csv has no column {name:?}: {header:?}"))
    };
    let (c_mode, c_f, c_dom) = (col("mode"), col("frequency_hz"), col("dominant"));
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 6, "header + 6 rows expected");
    for (j, r) in rows.iter().enumerate() {
        assert_eq!(&r[c_mode], (j + 1).to_string());
        let fc: f64 = r[c_f].parse().expect("frequency_hz is a number");
        // The CSV prints 6 decimals: equal to the JSON value at that precision.
        assert!(
            (fc - f[j]).abs() <= 5e-7,
            "mode {}: {fc} vs {}",
            j + 1,
            f[j]
        );
        assert_eq!(
            &r[c_dom],
            file_json["modes"][j]["dominant"].as_str().unwrap()
        );
    }

    // A second run into the same directory replaces the files and leaves nothing else.
    let again = mountopt(
        &[
            "analyze".as_ref(),
            thesis_path().as_os_str(),
            "--out".as_ref(),
            out_dir.as_os_str(),
        ],
        None,
    );
    assert_eq!(again.code, Some(0), "{}", again.stderr);
    assert_eq!(entries(&out_dir), ["analysis.json", "modes.csv"]);
}

#[test]
fn without_out_nothing_is_written() {
    for extra in [None, Some("--json")] {
        let cwd = tempfile::tempdir().unwrap();
        let mut args = vec!["analyze".into(), thesis_path().into_os_string()];
        args.extend(extra.map(Into::into));
        let out = mountopt(&args, Some(cwd.path()));
        assert_eq!(out.code, Some(0), "{}", out.stderr);
        assert!(!out.stdout.is_empty());
        assert_eq!(entries(cwd.path()), Vec::<String>::new(), "args {args:?}");
    }
    // A relative problem path resolved against the working directory still writes nothing.
    let cwd = tempfile::tempdir().unwrap();
    write(cwd.path(), "p.toml", THESIS);
    let out = mountopt(&["analyze", "p.toml"], Some(cwd.path()));
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    assert_eq!(entries(cwd.path()), ["p.toml"]);
}

#[test]
fn warnings_go_to_stderr_and_into_json() {
    let (v, out) = analyze_json(&thesis_path());
    let json_w = warnings(&v);
    assert!(!json_w.is_empty());
    // Every stderr line is a warning, and they are exactly the JSON's, in order.
    assert!(
        out.stderr.lines().all(|l| l.starts_with("warning: ")),
        "{}",
        out.stderr
    );
    assert_eq!(stderr_warnings(&out.stderr), json_w);
}
