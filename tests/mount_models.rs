//! Mount rate models and rods end to end (issue 12): the hydraulic model against an
//! independent numpy solve of its chamber equations (`tests/data/hydraulic_reference.csv`,
//! written by `scripts/validate/hydraulic_reference.py`), a rod-only degree of freedom
//! against its closed form, a measured table through the CLI, the shipped
//! `problems/dynamic-mounts.toml` with static and own-frequency rates, and `best.toml` of
//! an optimization with dynamic laws re-analysing to the optimizer's modes.

mod common;

use common::*;
use mountopt::mount_rate::Hydraulic;
use std::f64::consts::PI;

fn notes_hydraulic(decoupler: bool) -> Hydraulic {
    Hydraulic {
        rubber_rate: 2e5,
        rubber_damping: 50.0,
        piston_area: 4e-3,
        compliance_upper: 6.4e-11,
        compliance_lower: 5e-9,
        track_inertance: 4e6,
        track_resistance: 1.5e8,
        open_decoupler: decoupler.then_some((2e4, 1e6)),
    }
}

#[test]
fn hydraulic_model_matches_the_independent_numpy_solve() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/hydraulic_reference.csv"),
    )
    .unwrap();
    let mut n = 0;
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let h = notes_hydraulic(c[0] == "decoupler");
        let f: f64 = c[1].parse().unwrap();
        let (re, im): (f64, f64) = (c[2].parse().unwrap(), c[3].parse().unwrap());
        let k = h.dynamic(f);
        let scale = re.hypot(im);
        assert!(
            (k.re - re).abs() <= 1e-9 * scale && (k.im - im).abs() <= 1e-9 * scale,
            "{} at {f} Hz: {k} vs numpy {re} + {im}i",
            c[0]
        );
        n += 1;
    }
    assert_eq!(n, 130);
}

const ROD_ONLY: &str = r#"
name = "rod-only x"
[units]
length = "m"
mass = "kg"
stiffness = "N/m"
inertia = "kg*m^2"
angle = "rad"
[axes]
vertical = "+z"
crank = "+y"
[powertrain]
mass = 100
cg = [0, 0, 0]
inertia = { xx = 8, yy = 10, zz = 12, xy = 0, xz = 0, yz = 0 }
products_of_inertia = "integral"
[engine]
cylinders = 4
strokes = 4
idle_rpm = 800
[[mount]]
name = "fl"
position = [0.3, 0.25, 0]
stiffness = [0, 2e5, 3e5]
[[mount]]
name = "fr"
position = [0.3, -0.25, 0]
stiffness = [0, 2e5, 3e5]
[[mount]]
name = "rl"
position = [-0.3, 0.25, 0]
stiffness = [0, 2e5, 3e5]
[[mount]]
name = "rr"
position = [-0.3, -0.25, 0]
stiffness = [0, 2e5, 3e5]
[[mount]]
name = "rod"
kind = "rod"
position = [0.4, 0, 0]
body_point = [0.7, 0, 0]
axial_stiffness = 4e5
"#;

#[test]
fn a_rod_only_degree_of_freedom_has_the_closed_form_frequency() {
    // The four mounts carry nothing along x; the rod along x through the CG is the only
    // spring of the x translation, which it does not couple to anything: f = √(k/m)/2π.
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "rod.toml", ROD_ONLY);
    let (v, out) = analyze_json(&p);
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let want = (4e5_f64 / 100.0).sqrt() / (2.0 * PI);
    let modes = v["modes"].as_array().unwrap();
    let x = modes
        .iter()
        .find(|m| m["dominant"] == "x")
        .expect("an x mode");
    let f = x["frequency_hz"].as_f64().unwrap();
    assert!((f - want).abs() <= 1e-10 * want, "{f} vs {want}");
    assert!(x["ked_max_percent"].as_f64().unwrap() > 99.999_999);
    // The rod is reported as a rod, its two lateral directions without a rate, and no
    // rate-ratio warning names it.
    let rod = &v["mount_rates"][4];
    assert_eq!(rod["kind"], "rod");
    assert_eq!(rod["static_n_per_m"][1], 0.0);
    assert!(!warnings(&v)
        .iter()
        .any(|w| w.contains("\"rod\"") && w.contains("ratio")));
}

#[test]
fn a_measured_table_gives_its_rates_at_the_modes() {
    let dir = tempfile::tempdir().unwrap();
    // Storage rate rising 150 → 195 N/mm from 1 to 100 Hz (a power law: 1.3 over two
    // decades), loss angle 4° → 6°.
    write(
        dir.path(),
        "front.csv",
        "# front mount, all directions scaled below\nfrequency_hz,storage_rate,loss_angle_deg\n1,150,4\n10,171.0264,5\n100,195,6\n",
    );
    let text = replace_once(
        THESIS,
        "stiffness = [150, 700, 150]",
        "stiffness = [150, 700, 150]\nrate_model.u = { model = \"table\", file = \"front.csv\" }",
    );
    let p = write(
        dir.path(),
        "t.toml",
        &format!("{text}\n[criteria]\nmodal_rates = \"at_mode\"\n"),
    );
    let (v, out) = analyze_json(&p);
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let front = &v["mount_rates"][0];
    assert_eq!(front["models"][0], "table");
    for r in front["at"].as_array().unwrap() {
        let f = r["frequency_hz"].as_f64().unwrap();
        let k = r["storage_n_per_m"][0].as_f64().unwrap() / 1e3;
        let want = 150.0 * (f.clamp(1.0, 100.0)).powf(1.3_f64.log10() / 2.0);
        assert!((k - want).abs() < 1e-3 * want, "{f} Hz: {k} vs {want}");
    }
}

fn dynamic_mounts(modal_rates: &str) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/dynamic-mounts.toml"),
    )
    .unwrap();
    let p = write(
        dir.path(),
        "d.toml",
        &replace_once(
            &text,
            "\nmodal_rates = \"at_mode\"\n",
            &format!("\n{modal_rates}\n"),
        ),
    );
    let (v, out) = analyze_json(&p);
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    v
}

#[test]
fn the_shipped_dynamic_example_moves_its_modes_up_with_their_own_rates() {
    let st = frequencies(&dynamic_mounts("modal_rates = \"static\""));
    let own = dynamic_mounts("modal_rates = \"at_mode\"");
    let fo = frequencies(&own);
    for j in 0..6 {
        // Rubber stiffens with frequency: every mode rises, by 3–25 % here.
        let r = fo[j] / st[j];
        assert!(
            r > 1.03 && r < 1.25,
            "mode {}: {} → {} Hz",
            j + 1,
            st[j],
            fo[j]
        );
        let m = &own["modes"][j];
        assert!((m["rate_frequency_hz"].as_f64().unwrap() - fo[j]).abs() < 1e-9 * fo[j]);
        let z = m["damping_ratio"].as_f64().unwrap();
        assert!(z > 0.01 && z < 0.2, "mode {}: ζ = {z}", j + 1);
    }
    // At one frequency: the modes of the rates at 10 Hz lie between.
    let at10 = frequencies(&dynamic_mounts(
        "modal_rates = \"at_frequency\"\nmodal_frequency_hz = 10",
    ));
    assert!(at10.iter().zip(&st).all(|(a, s)| a > s));
}

#[test]
fn best_toml_of_dynamic_laws_reanalyses_to_the_optimizers_modes() {
    let dir = tempfile::tempdir().unwrap();
    let problem =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/dynamic-mounts.toml");
    let out_dir = dir.path().join("run");
    let out = mountopt(
        &[
            "optimize".as_ref(),
            problem.as_os_str(),
            "--out".as_ref(),
            out_dir.as_os_str(),
            "--quiet".as_ref(),
            "--budget".as_ref(),
            "400".as_ref(),
        ],
        None,
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    let (v, out) = analyze_json(&out_dir.join("best.toml"));
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let f = frequencies(&v);
    let want: Vec<f64> = summary["best"]["frequencies_hz"]
        .as_array()
        .or_else(|| summary["frequencies_hz"].as_array())
        .expect("frequencies in summary.json")
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    // best.toml rounds rates to 4 significant figures (≤ 5e-5 relative, ≤ 2.5e-5 in a
    // frequency); unscaled laws would be off by the design's rate factors (up to 2×).
    for j in 0..6 {
        assert!(
            (f[j] - want[j]).abs() < 1e-4 * want[j],
            "mode {}: {} vs {}",
            j + 1,
            f[j],
            want[j]
        );
    }
}

#[test]
fn the_tolerance_sweep_samples_modes_with_their_own_rates() {
    // With the rates' spread shrunk to nothing every sample is the nominal design: the
    // sweep's frequencies must be the at_mode analysis's, not the static ones.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/dynamic-mounts.toml"),
    )
    .unwrap();
    let text = format!(
        "{text}\n[tolerance]\nsamples = 64\nseed = 1\nmethod = \"mc\"\n\n[[tolerance.mount]]\nname = \"*\"\nstiffness = {{ sigma_percent = 1e-9 }}\n"
    );
    let p = write(dir.path(), "tol.toml", &text);
    let (v, out) = analyze_json(&p);
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let f = frequencies(&v);
    let out_dir = dir.path().join("robust");
    let out = mountopt(
        &[
            "robust".as_ref(),
            p.as_os_str(),
            "--out".as_ref(),
            out_dir.as_os_str(),
            "--quiet".as_ref(),
        ],
        None,
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("robust.json")).unwrap())
            .unwrap();
    for j in 0..6 {
        let name = format!("f{}_hz", j + 1);
        let mode = &r["modes"][j];
        assert!((mode["nominal_frequency_hz"].as_f64().unwrap() - f[j]).abs() < 1e-9 * f[j]);
        let mean = mode["frequency_hz"]["mean"].as_f64().unwrap();
        assert_eq!(r["failed_samples"], 0);
        assert!(
            (mean - f[j]).abs() < 1e-6 * f[j],
            "{name}: sweep {mean} vs analysis {}",
            f[j]
        );
    }
}

/// problems/vehicle.toml with fractional rubber on every mount and `criteria` lines.
fn vehicle_with_fractional(criteria: &str) -> String {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml"),
    )
    .unwrap();
    let mut out = String::new();
    for line in text.lines() {
        out.push_str(line);
        out.push('\n');
        if line.starts_with("stiffness = [") {
            out.push_str(
                "rate_model.all = { model = \"fractional\", alpha = 0.2, k1_ratio = 0.127 }\n",
            );
        }
    }
    replace_once(
        &out,
        "\n[vehicle]\n",
        &format!("\n[criteria]\n{criteria}\n\n[vehicle]\n"),
    )
}

fn vehicle_json(dir: &std::path::Path, name: &str, text: &str) -> serde_json::Value {
    let p = write(dir, name, text);
    let out = mountopt(
        &["vehicle".as_ref(), p.as_os_str(), "--json".as_ref()],
        None,
    );
    assert_eq!(out.code, Some(0), "{}", out.stderr);
    serde_json::from_str(&out.stdout).unwrap()
}

#[test]
fn the_vehicle_solves_each_powertrain_mode_at_its_own_rates() {
    let dir = tempfile::tempdir().unwrap();
    let own = vehicle_json(
        dir.path(),
        "own.toml",
        &vehicle_with_fractional("modal_rates = \"at_mode\""),
    );
    let st = vehicle_json(
        dir.path(),
        "st.toml",
        &vehicle_with_fractional("modal_rates = \"static\""),
    );
    let (o, s) = (&own["stages"][0], &st["stages"][0]);
    assert_eq!(o["modal_rates"], "at_mode");
    let fo: Vec<f64> = o["powertrain_modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    let fs: Vec<f64> = s["powertrain_modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    // Rubber stiffens with frequency: every powertrain mode rises.
    for j in 0..6 {
        assert!(
            fo[j] > fs[j] * 1.01,
            "mode {}: {} vs static {}",
            j + 1,
            fo[j],
            fs[j]
        );
    }
    // The fixed point: with the rates frozen at mode 1's own frequency (at_frequency),
    // the vehicle has a mode at exactly that frequency.
    let at = vehicle_json(
        dir.path(),
        "at.toml",
        &vehicle_with_fractional(&format!(
            "modal_rates = \"at_frequency\"\nmodal_frequency_hz = {:.17e}",
            fo[0]
        )),
    );
    let all: Vec<f64> = at["stages"][0]["modes_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let closest = all
        .iter()
        .map(|f| (f - fo[0]).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(closest <= 1e-8 * fo[0], "no mode at {} Hz: {all:?}", fo[0]);
}
