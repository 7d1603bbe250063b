//! The forced response to the engine's excitation (issue 13), end to end: the 6-DOF sweep
//! against an independent numpy solve of the same problem file
//! (`tests/data/response_reference.{toml,csv}`, `scripts/validate/response_reference.py`),
//! invariance under a rigid translation of everything and under the file's units, the
//! crank train of a balanced engine transmitting nothing, the CLI's files and idle table
//! on the shipped `problems/i3-transverse.toml`, and bad input (exit 2 with the key path).

// Index loops mirror the columns of the reference table.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use mountopt::response::sweep::{run, ResponseSweep};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn i3_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/i3-transverse.toml")
}

fn sweep_of_text(text: &str) -> ResponseSweep {
    let p = mountopt::problem::from_str(text, mountopt::problem::Format::Toml, Path::new("t.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    run(&p, p.excitation.as_ref().unwrap()).unwrap()
}

fn sweep_of(path: &Path) -> ResponseSweep {
    sweep_of_text(&std::fs::read_to_string(path).unwrap())
}

#[test]
fn the_sweep_matches_an_independent_numpy_solve() {
    let s = sweep_of(&data("response_reference.toml"));
    let text = std::fs::read_to_string(data("response_reference.csv")).unwrap();
    let mut n = 0;
    let close = |a: f64, b: f64, scale: f64, what: &str| {
        assert!((a - b).abs() <= 1e-9 * scale, "{what}: {a} vs numpy {b}");
    };
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let r = n / s.components();
        let c = v[1] as usize;
        assert_eq!(c, n % s.components());
        let p = s.point(r, c);
        close(p.rpm, v[0], v[0], "rpm");
        close(p.f_hz, v[2], v[2], "frequency");
        let xs = v[3..9].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for k in 0..6 {
            // Translations and rotations differ in size; each is compared on its own
            // group's scale.
            let scale = if k < 3 {
                v[3..6].iter().fold(0.0, |a: f64, b| a.max(*b))
            } else {
                v[6..9].iter().fold(0.0, |a: f64, b| a.max(*b))
            };
            close(
                p.cg_displacement[k],
                v[3 + k],
                scale.max(1e-12 * xs),
                &format!("rpm {} comp {c} cg {k}", v[0]),
            );
        }
        for (i, m) in p.mounts.iter().enumerate() {
            let f = &v[9 + 3 * i..12 + 3 * i];
            let scale = f.iter().fold(0.0f64, |a, b| a.max(*b));
            for k in 0..3 {
                close(
                    m.force_n[k],
                    f[k],
                    scale,
                    &format!("rpm {} comp {c} mount {i} axis {k}", v[0]),
                );
            }
        }
        n += 1;
    }
    assert_eq!(n, s.points.len());
    assert_eq!(n, 75);
}

/// The i3 example moved rigidly by `d` (mm): every position in the file.
fn translated(text: &str, d: [f64; 3]) -> String {
    let shift = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!("{key} = ["))? + key.len() + 4;
        let end = start + line[start..].find(']')?;
        let v: Vec<f64> = line[start..end]
            .split(',')
            .map(|x| x.trim().parse().unwrap())
            .collect();
        let moved: Vec<String> = v.iter().zip(d).map(|(a, b)| format!("{}", a + b)).collect();
        Some(format!(
            "{}{}{}",
            &line[..start],
            moved.join(", "),
            &line[end..]
        ))
    };
    text.lines()
        .map(|l| {
            ["cg", "position", "body_point", "centre"]
                .iter()
                .find_map(|k| if l.starts_with(k) { shift(l, k) } else { None })
                .unwrap_or_else(|| l.to_string())
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_rigid_translation_of_everything_changes_nothing() {
    let text = std::fs::read_to_string(i3_path()).unwrap();
    let moved = translated(&text, [250.0, -120.0, 75.0]);
    assert_eq!(moved.matches("+ 0").count(), 0);
    assert_ne!(moved, text, "the translation edited nothing");
    let (a, b) = (sweep_of_text(&text), sweep_of_text(&moved));
    let top = a
        .points
        .iter()
        .flat_map(|p| p.mounts.iter().map(|m| m.force_peak_n))
        .fold(0.0, f64::max);
    for (p, q) in a.points.iter().zip(&b.points) {
        for (m, n) in p.mounts.iter().zip(&q.mounts) {
            for k in 0..3 {
                assert!(
                    (m.force_n[k] - n.force_n[k]).abs() <= 1e-9 * top,
                    "{} vs {}",
                    m.force_n[k],
                    n.force_n[k]
                );
            }
        }
    }
}

#[test]
fn the_files_units_do_not_change_the_response() {
    let text = std::fs::read_to_string(data("response_reference.toml")).unwrap();
    // The same problem in metres and N/m (inertia already SI; Kelvin-Voigt damping in
    // N/m·s scales with the stiffness unit).
    let mut si = replace_once(&text, "length = \"mm\"", "length = \"m\"");
    si = replace_once(&si, "stiffness = \"N/mm\"", "stiffness = \"N/m\"");
    si = replace_once(&si, "cg = [100, 10, 420]", "cg = [0.1, 0.01, 0.42]");
    for (from, to) in [
        ("position = [80, 390, 630]", "position = [0.08, 0.39, 0.63]"),
        (
            "position = [110, -340, 600]",
            "position = [0.11, -0.34, 0.6]",
        ),
        ("position = [340, 20, 190]", "position = [0.34, 0.02, 0.19]"),
        (
            "stiffness = [120, 90, 200]",
            "stiffness = [120e3, 90e3, 200e3]",
        ),
        (
            "stiffness = [100, 80, 160]",
            "stiffness = [100e3, 80e3, 160e3]",
        ),
        (
            "stiffness = [260, 40, 60]",
            "stiffness = [260e3, 40e3, 60e3]",
        ),
        ("damping = 0.4", "damping = 400"),
        ("point = [250, 300, 500]", "point = [0.25, 0.3, 0.5]"),
        ("point = [-50, -200, 300]", "point = [-0.05, -0.2, 0.3]"),
    ] {
        si = replace_once(&si, from, to);
    }
    let (a, b) = (sweep_of_text(&text), sweep_of_text(&si));
    for (p, q) in a.points.iter().zip(&b.points) {
        for (m, n) in p.mounts.iter().zip(&q.mounts) {
            for k in 0..3 {
                assert!((m.force_n[k] - n.force_n[k]).abs() <= 1e-9 * m.force_peak_n.max(1e-9));
            }
        }
    }
}

#[test]
fn a_balanced_inline_six_transmits_round_off_and_an_inline_four_does_not() {
    let text = std::fs::read_to_string(i3_path()).unwrap();
    let crank_only = |cylinders: &str| {
        let mut t = replace_once(&text, "cylinders = 3", &format!("cylinders = {cylinders}"));
        // The crank train alone.
        t = replace_once(&t, "[excitation.firing]\n", "[excitation.unused]\n");
        t = t.replace("[excitation.unused]\namplitude = { rpm = [900, 1500, 2500, 4000, 6000], torque = [110, 300, 360, 340, 260] }\n", "");
        t = replace_once(
            &t,
            "counterweight_fraction = 0.5",
            "counterweight_fraction = 0",
        );
        sweep_of_text(&t)
    };
    let peak = |s: &ResponseSweep| {
        s.points
            .iter()
            .flat_map(|p| p.mounts.iter().map(|m| m.force_peak_n))
            .fold(0.0, f64::max)
    };
    let (i6, i4) = (crank_only("6"), crank_only("4"));
    let (p6, p4) = (peak(&i6), peak(&i4));
    assert!(p4 > 50.0, "inline-4 2nd order: {p4} N");
    assert!(
        p6 < 1e-9 * p4,
        "inline-6: {p6} N against the inline-4's {p4} N"
    );
}

#[test]
fn response_writes_its_files_and_prints_the_idle_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let r = mountopt(
        &[
            "response".as_ref(),
            i3_path().as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        None,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(
        entries(&out),
        ["response-force.svg", "response.csv", "response.json"]
    );
    assert_contains_all(
        &r.stdout,
        &[
            "Forced response at idle (900 rpm)",
            "order 1.5 (firing)",
            "all (RMS)",
            "torque_rod",
        ],
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("response.json")).unwrap()).unwrap();
    assert_eq!(v["kind"], "response");
    assert_eq!(v["sweep"].as_array().unwrap().len(), 200);
    assert_eq!(v["components"].as_array().unwrap().len(), 3);
    assert_eq!(v["idle"]["rpm"], 900.0);
    let csv = std::fs::read_to_string(out.join("response.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 200 * 4);
    let svg = std::fs::read_to_string(out.join("response-force.svg")).unwrap();
    assert!(
        svg.contains("force on the body (N)") && svg.contains("torque_rod"),
        "{}",
        &svg[..400]
    );
    // The idle table's numbers are the JSON's.
    let idle_fz = v["idle"]["components"][1]["mounts"][0]["force_n"][2]
        .as_f64()
        .unwrap();
    assert!(
        r.stdout.contains(&format!("{idle_fz:.3}")),
        "{idle_fz}\n{}",
        r.stdout
    );
}

#[test]
fn bad_excitation_input_is_exit_2_with_the_key_path() {
    let text = std::fs::read_to_string(i3_path()).unwrap();
    let cases: &[(&str, &str, &str)] = &[
        ("max_rpm = 6000", "max_rpm = 700", "excitation.max_rpm"),
        ("rpm_points = 200", "rpm_points = 1", "excitation.rpm_points"),
        ("orders = [1, 2]", "orders = [0, 2]", "excitation.crank_train.orders"),
        ("layout = \"inline\"", "layout = \"v6-60\"", "excitation.crank_train.layout"),
        ("conrod_length = 137", "conrod_length = 30", "excitation.crank_train.conrod_length"),
        // A fluid parameter that would overflow K*(f) (found by the fuzz test).
        (
            "track_inertance_kg_per_m4 = 4e6",
            "track_inertance_kg_per_m4 = 1e308",
            "mount[0].rate_model.w.track_inertance_kg_per_m4",
        ),
        (
            "amplitude = { rpm = [900, 1500, 2500, 4000, 6000], torque = [110, 300, 360, 340, 260] }",
            "mean_multiple = 2.0",
            "excitation.firing.mean_multiple",
        ),
        (
            "amplitude = { rpm = [900, 1500, 2500, 4000, 6000], torque = [110, 300, 360, 340, 260] }",
            "amplitude = { rpm = [900, 800], torque = [110, 300] }",
            "excitation.firing.amplitude.rpm",
        ),
        (
            "amplitude = { rpm = [900, 1500, 2500, 4000, 6000], torque = [110, 300, 360, 340, 260] }",
            "order = -1.5\namplitude = { rpm = [900, 1500], torque = [110, 300] }",
            "excitation.firing.order",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (from, to, key) in cases {
        let p = write(dir.path(), "bad.toml", &replace_once(&text, from, to));
        let r = mountopt(&["response".as_ref(), p.as_os_str()], None);
        assert_eq!(r.code, Some(2), "{to}: {}", r.stderr);
        assert_names_key(&r.stderr, key);
        assert!(r.stderr.contains("bad.toml"), "{}", r.stderr);
    }
    let load =
        "\n[[excitation.load]]\nname = \"x\"\npoint = [0, 0, 0]\nforce_n = [1, 0, 0]\norder = 0\n";
    let p = write(dir.path(), "bad.toml", &format!("{text}{load}"));
    let r = mountopt(&["response".as_ref(), p.as_os_str()], None);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert_names_key(&r.stderr, "excitation.load[0].order");
    // No [excitation] at all.
    let r = mountopt(&["response".as_ref(), thesis_path().as_os_str()], None);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("[excitation]"), "{}", r.stderr);
}

/// The optimizer's response term on the shipped i3 design equals what the `response`
/// sweep gives for the same design: idle and range parts apart, the limit's penalty and
/// violation.
#[test]
fn the_objectives_response_term_is_the_sweeps_idle_and_range_force() {
    let text = std::fs::read_to_string(i3_path()).unwrap();
    // The range grid as the excitation's own (200 speeds), so both see the same speeds.
    let edit = |idle: &str, range: &str, limit: &str| {
        let mut t = replace_once(&text, "idle_weight = 1.0", &format!("idle_weight = {idle}"));
        t = replace_once(&t, "range_weight = 0.5", &format!("range_weight = {range}"));
        t = replace_once(&t, "rpm_points = 12", "rpm_points = 200");
        replace_once(&t, "max_force_n = 400", &format!("max_force_n = {limit}"))
    };
    let load = |t: &str| {
        mountopt::problem::from_str(t, mountopt::problem::Format::Toml, Path::new("t.toml"))
            .unwrap()
    };
    let s = sweep_of_text(&text);
    let idle = ResponseSweep::rms_of(&s.idle)
        .iter()
        .map(|m| m.force_n_resultant)
        .fold(0.0, f64::max);
    let worst: Vec<f64> = (0..s.rpm.len())
        .map(|r| {
            s.rms(r)
                .iter()
                .map(|m| m.force_n_resultant)
                .fold(0.0, f64::max)
        })
        .collect();
    let range = (worst.iter().map(|w| w * w).sum::<f64>() / worst.len() as f64).sqrt();
    let term = |t: &str| {
        let p = load(t);
        let r = p
            .optimize
            .as_ref()
            .unwrap()
            .objective
            .response
            .clone()
            .unwrap();
        r.evaluate(&p.layout, &p.powertrain.cg, &p.mass_matrix())
            .unwrap()
    };
    let (j, ex) = term(&edit("1", "0", "1e9"));
    assert!(
        (j - idle / 100.0).abs() <= 1e-9 * j,
        "{j} vs {}",
        idle / 100.0
    );
    assert_eq!(ex, 0.0);
    let (j, _) = term(&edit("0", "1", "1e9"));
    assert!(
        (j - range / 100.0).abs() <= 1e-9 * j,
        "{j} vs {}",
        range / 100.0
    );
    // A limit at half the largest force anywhere: the largest excess is exactly 1.
    let top = worst.iter().copied().fold(idle, f64::max);
    let (_, ex) = term(&edit("0", "0", &format!("{}", top / 2.0)));
    assert!((ex - 1.0).abs() < 1e-9, "{ex}");
}

#[test]
fn optimizing_the_i3_for_its_idle_force_lowers_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let r = mountopt(
        &[
            "optimize".as_ref(),
            i3_path().as_os_str(),
            "--budget".as_ref(),
            "1500".as_ref(),
            "--quiet".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        None,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("response"), "{}", r.stdout);
    let idle_max = |path: &Path| {
        let s = sweep_of(path);
        ResponseSweep::rms_of(&s.idle)
            .iter()
            .map(|m| m.force_n_resultant)
            .fold(0.0, f64::max)
    };
    let (before, after) = (idle_max(&i3_path()), idle_max(&out.join("best.toml")));
    assert!(after < 0.6 * before, "idle force {before} N -> {after} N");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        v.to_string().contains("\"response\""),
        "summary.json names the response term"
    );
}

#[test]
fn a_response_objective_without_excitation_is_exit_2() {
    let text = std::fs::read_to_string(i3_path()).unwrap();
    let i = text.find("[excitation]").unwrap();
    let j = text.find("[optimize.objective]").unwrap();
    let cut = format!("{}{}", &text[..i], &text[j..]);
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "bad.toml", &cut);
    let r = mountopt(&["analyze".as_ref(), p.as_os_str()], None);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert_names_key(&r.stderr, "optimize.objective.response");
    let bad = replace_once(&text, "max_force_n = 400", "max_force_n = [400, 300]");
    let p = write(dir.path(), "bad.toml", &bad);
    let r = mountopt(&["analyze".as_ref(), p.as_os_str()], None);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert_names_key(&r.stderr, "optimize.objective.response.max_force_n");
}

#[test]
fn the_vehicle_command_reports_the_isolation_under_the_excitation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let vehicle = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/vehicle.toml");
    let r = mountopt(
        &[
            "vehicle".as_ref(),
            vehicle.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        None,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_contains_all(
        &r.stdout,
        &[
            "Forced response on the vehicle at idle (1000 rpm)",
            "point seat_rail",
            "isolation",
        ],
    );
    let csv = std::fs::read_to_string(out.join("vehicle_response.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 100 * 2);
    assert!(
        csv.lines().next().unwrap().contains("front_isolation_db")
            && csv.contains("seat_rail_m_s2")
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("vehicle_response.json")).unwrap())
            .unwrap();
    // The isolation is the ratio of the two accelerations it is printed beside.
    let p = &v["idle"][0];
    let (e, f, db) = (
        p["engine_m_s2"][0].as_f64().unwrap(),
        p["frame_m_s2"][0].as_f64().unwrap(),
        p["isolation_db"][0].as_f64().unwrap(),
    );
    assert!((db - 20.0 * (e / f).log10()).abs() < 1e-9);
    assert!(std::fs::read_to_string(out.join("isolation.svg"))
        .unwrap()
        .contains("isolation (dB)"));
}
