//! End-to-end tests of `mountopt optimize` through the built binary: outputs that
//! round-trip through `mountopt analyze`, exact mirror pairs in the outputs, determinism
//! across thread counts, resume after SIGTERM equal to the uninterrupted run, catalogue
//! parts, and bad `[optimize]` input (exit 2, file and key named, nothing written).
//!
//! The checks compare the binary with itself under changed conditions (analyze vs
//! optimize, 1 vs 2 threads, interrupted vs not) or with facts from outside it (the
//! catalogue CSV written here, the reflection about x = 0: `(x, y, z) ↦ (−x, y, z)`, Z-X-Z
//! angles `(a, b, c) ↦ (−a, b, −c)`, axes `S R S` with `S = diag(−1, 1, 1)`).
//! Budgets are small (debug build): quality is not what these tests check.

mod optimize_common;

use optimize_common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Budget of the runs whose quality does not matter.
const QUICK: &str = "3000";

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// Optimize `file` into `dir/out` with the quick budget, then analyze `out/best.toml`:
/// its frequencies must equal summary.json's to the rounding of best.toml ([`ROUNDED`]).
fn round_trip(file: &Path, dir: &Path) -> PathBuf {
    let out = dir.join("out");
    let r = optimize_ok(file, &out, &["--budget", QUICK, "--seed", "3"], &[]);
    for f in ["best.toml", "summary.json", "history.csv", "mounts.csv"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let s = summary(&out);
    // The before/after table ends the run: its J line shows both objectives.
    let j_line = r
        .stdout
        .lines()
        .find(|l| l.starts_with("objective J"))
        .unwrap_or_else(|| panic!("no objective line in:\n{}", r.stdout));
    let shown: Vec<f64> = j_line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let (j0, j1) = (
        s["nominal"]["total"].as_f64().unwrap(),
        s["objective"].as_f64().unwrap(),
    );
    assert_eq!(shown.len(), 2, "{j_line}");
    assert!(
        (shown[0] - j0).abs() < 1e-6 && (shown[1] - j1).abs() < 1e-6,
        "{j_line}"
    );
    let f_opt = f64s(&s["frequencies_hz"]);
    let analysis = analyze_json(&out.join("best.toml"));
    let f_an = analysis_frequencies(&analysis);
    assert_eq!(f_an.len(), 6);
    for j in 0..6 {
        assert!(
            rel(f_an[j], f_opt[j]) < ROUNDED,
            "{}: mode {}: analyze {} Hz vs summary {} Hz",
            file.display(),
            j + 1,
            f_an[j],
            f_opt[j]
        );
    }
    // Its objective terms, recomputed by hand from the analysis, are summary.json's.
    // Band and separation from summary's frequencies (exact), decoupling from best.toml's
    // KED (to its rounding).
    let (dec, band, sep) = hand_terms_at(&analysis, &f_opt);
    let t = &s["terms"];
    let num = |k: &str| t[k].as_f64().unwrap();
    assert!(
        rel(num("decoupling"), dec) < ROUNDED,
        "{} vs {dec}",
        num("decoupling")
    );
    assert!(
        (num("band") - band).abs() < 1e-9,
        "{} vs {band}",
        num("band")
    );
    assert!(
        (num("separation") - sep).abs() < 1e-9,
        "{} vs {sep}",
        num("separation")
    );
    assert!(rel(s["objective"].as_f64().unwrap(), dec + band + sep) < ROUNDED);
    // The header says how best.toml was rounded.
    let text = std::fs::read_to_string(out.join("best.toml")).unwrap();
    assert!(text.contains("# Rounded for people: rates to 4 significant figures"));
    // The optimum moved away from the nominal design (else the round trip proves little).
    let f_nom = f64s(&s["nominal_frequencies_hz"]);
    assert!(
        (0..6).any(|j| rel(f_nom[j], f_opt[j]) > 1e-3),
        "best = nominal?"
    );
    assert!(s["objective"].as_f64().unwrap() < s["nominal"]["total"].as_f64().unwrap());
    // best.toml is a plain problem file: no [optimize] section.
    assert!(!best_toml(&out).contains_key("optimize"));
    out
}

#[test]
fn best_toml_round_trips_stiffness() {
    let d = tmp();
    let out = round_trip(&problem_path("thesis-stiffness.toml"), d.path());
    // Only the rates were free: positions and angles are the nominal ones.
    let best = best_toml(&out);
    let nominal: toml::Table = STIFFNESS.parse().unwrap();
    for name in ["front", "mid", "left_rear", "right_rear"] {
        let (b, n) = (toml_mount(&best, name), toml_mount(&nominal, name));
        assert_eq!(toml3(&b["position"]), toml3(&n["position"]));
        assert_ne!(toml3(&b["stiffness"]), toml3(&n["stiffness"]), "{name}");
    }
}

#[test]
fn best_toml_round_trips_layout() {
    let d = tmp();
    let out = round_trip(&problem_path("thesis-layout.toml"), d.path());
    // Angles and positions changed, and the file carries them.
    let best = best_toml(&out);
    let nominal: toml::Table = LAYOUT.parse().unwrap();
    let mut moved = (0, 0);
    for name in ["front", "mid", "left_rear", "right_rear"] {
        let (b, n) = (toml_mount(&best, name), toml_mount(&nominal, name));
        if toml3(&b["position"]) != toml3(&n["position"]) {
            moved.0 += 1;
        }
        let ang = |t: &toml::Table| toml3(&t["orientation"]["euler_zxz"]);
        if ang(b) != ang(n) {
            moved.1 += 1;
        }
    }
    assert_eq!(moved, (4, 4), "positions and angles of all mounts are free");
}

#[test]
fn mirror_problem_outputs_exact_mirror_and_round_trips() {
    let d = tmp();
    let out = round_trip(&problem_path("thesis-mirror.toml"), d.path());
    let s = summary(&out);
    assert!((s["nominal"]["total"].as_f64().unwrap() - 26.2015).abs() < 1e-4);
    // best.toml: position (−x, y, z) and rates identical, bit for bit; angles (−a, b, −c).
    let best = best_toml(&out);
    let (l, r) = (
        toml_mount(&best, "left_rear"),
        toml_mount(&best, "right_rear"),
    );
    let (pl, pr) = (toml3(&l["position"]), toml3(&r["position"]));
    assert_eq!(pr, [-pl[0], pl[1], pl[2]], "best.toml positions");
    assert_ne!(
        pl,
        [155.0, 450.0, -2000.0],
        "left rear position is free and moved"
    );
    assert_eq!(
        toml3(&r["stiffness"]),
        toml3(&l["stiffness"]),
        "best.toml rates"
    );
    let (al, ar) = (
        toml3(&l["orientation"]["euler_zxz"]),
        toml3(&r["orientation"]["euler_zxz"]),
    );
    let expect = [-al[0], al[1], -al[2]];
    for k in 0..3 {
        assert!(
            (ar[k] - expect[k]).abs() < 1e-9,
            "best.toml angles {ar:?} vs {expect:?}"
        );
    }
    // mounts.csv: the same, at its printed precision.
    let rows = mounts_csv(&out);
    let (l, r) = (csv_row(&rows, "left_rear"), csv_row(&rows, "right_rear"));
    assert_eq!(cell(r, "x_mm"), -cell(l, "x_mm"));
    for c in [
        "y_mm",
        "z_mm",
        "ku_N/mm",
        "kv_N/mm",
        "kw_N/mm",
        "euler_b_deg",
    ] {
        assert_eq!(r[c], l[c], "mounts.csv column {c}");
    }
    for c in ["euler_a_deg", "euler_c_deg"] {
        assert!(
            (cell(r, c) + cell(l, c)).abs() < 2e-6,
            "mounts.csv column {c}"
        );
    }
    // Axes S R S, S = diag(−1, 1, 1): u ↦ (u_x, −u_y, −u_z), v, w ↦ (−x, y, z).
    let sign = |axis: &str, comp: &str| -> f64 {
        match (axis, comp) {
            ("u", "x") => 1.0,
            ("u", _) => -1.0,
            (_, "x") => -1.0,
            _ => 1.0,
        }
    };
    for axis in ["u", "v", "w"] {
        for comp in ["x", "y", "z"] {
            let c = format!("{axis}_{comp}");
            assert!(
                (cell(r, &c) - sign(axis, comp) * cell(l, &c)).abs() < 1e-12,
                "mounts.csv column {c}: {} vs {}",
                r[&c],
                l[&c]
            );
        }
    }
    // The values in summary.json carry no right_rear variable.
    let vars = s["variables"].as_array().unwrap();
    assert_eq!(vars.len(), 15);
    assert!(vars
        .iter()
        .all(|v| !v[0].as_str().unwrap().starts_with("right_rear")));
}

/// The layout problem with swarms large enough (150 particles) that each batch splits into
/// several rayon chunks (64 points each).
fn big_swarm_layout() -> String {
    format!("{LAYOUT}\n[optimize.solver]\nparticles = 150\n")
}

#[test]
fn same_seed_is_bit_identical_for_one_and_two_threads() {
    let d = tmp();
    let file = write(d.path(), "layout-big.toml", &big_swarm_layout());
    let mut runs = Vec::new();
    for threads in ["1", "2"] {
        let out = d.path().join(format!("t{threads}"));
        optimize_ok(
            &file,
            &out,
            &["--budget", "4000", "--seed", "17"],
            &[("RAYON_NUM_THREADS", threads)],
        );
        runs.push(out);
    }
    let (a, b) = (summary(&runs[0]), summary(&runs[1]));
    let bits = |v: &Value| -> Vec<u64> { f64s(v).iter().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&a["best_point"]), bits(&b["best_point"]));
    assert_eq!(a["best_point"].as_array().unwrap().len(), 36);
    assert_eq!(
        a["objective"].as_f64().unwrap().to_bits(),
        b["objective"].as_f64().unwrap().to_bits()
    );
    assert_eq!(a["evaluations"], b["evaluations"]);
    for f in ["history.csv", "mounts.csv", "best.toml"] {
        let (x, y) = (
            std::fs::read(runs[0].join(f)).unwrap(),
            std::fs::read(runs[1].join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between 1 and 2 threads");
    }
    // A different seed gives a different search (the comparison above can fail).
    let out = d.path().join("other");
    optimize_ok(&file, &out, &["--budget", "4000", "--seed", "18"], &[]);
    assert_ne!(bits(&summary(&out)["best_point"]), bits(&a["best_point"]));
}

/// Wait until `path` has been rewritten at least once since first seen and its search
/// state has done at least `min_evals` evaluations.
fn wait_for_checkpoint(path: &Path, child: &mut std::process::Child, min_evals: u64) {
    let start = Instant::now();
    let mut first: Option<Vec<u8>> = None;
    loop {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its checkpoint reached {min_evals} evaluations"
        );
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        if let Ok(bytes) = std::fs::read(path) {
            match &first {
                None => first = Some(bytes),
                Some(f) if *f != bytes => {
                    // Written atomically (rename): a read sees a whole file.
                    let v: Value = serde_json::from_slice(&bytes).expect("checkpoint parses");
                    if v["state"]["evaluations"].as_u64().unwrap() >= min_evals {
                        return;
                    }
                }
                _ => {}
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Start `mountopt args...` in `cwd`, wait for a rewritten checkpoint in `dir` with at
/// least `min_evals` evaluations, send SIGTERM, and expect exit 130 with the outputs
/// written. Returns summary.json.
fn interrupt(args: &[std::ffi::OsString], cwd: &Path, dir: &Path, min_evals: u64) -> Value {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn mountopt");
    wait_for_checkpoint(&dir.join("checkpoint.json"), &mut child, min_evals);
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "stderr:\n{stderr}");
    assert!(
        stderr.contains("--resume"),
        "tells how to continue:\n{stderr}"
    );
    let s = summary(dir);
    assert_eq!(s["interrupted"], Value::Bool(true));
    for f in ["best.toml", "mounts.csv", "history.csv", "checkpoint.json"] {
        assert!(dir.join(f).is_file(), "{f} not written on interrupt");
    }
    let fs = f64s(&s["frequencies_hz"]);
    let fa = analysis_frequencies(&analyze_json(&dir.join("best.toml")));
    assert!(
        (0..6).all(|j| rel(fs[j], fa[j]) < ROUNDED),
        "best so far round-trips"
    );
    s
}

#[test]
fn resume_after_sigterm_equals_uninterrupted_run() {
    let d = tmp();
    // 20000 evaluations last about 2–3 s in a debug build; checkpoints every 0.05 s.
    let text =
        format!("{STIFFNESS}\n[optimize.solver]\nbudget = 20000\ncheckpoint_seconds = 0.05\n");
    let file = write(d.path(), "stiffness-ck.toml", &text);
    let dir = d.path().join("run");
    let args = |f: &Path, how: &str, seed: &str| -> Vec<std::ffi::OsString> {
        vec![
            "optimize".into(),
            f.into(),
            how.into(),
            dir.clone().into(),
            "--seed".into(),
            seed.into(),
            "--quiet".into(),
        ]
    };

    // Interrupted early (first swarms), then resumed and interrupted again in the
    // Nelder–Mead polish (the swarms of the first round end at 0.2 × budget = 4000).
    let first = interrupt(&args(&file, "--out", "5"), d.path(), &dir, 0);
    let evals_1 = first["evaluations"].as_u64().unwrap();
    assert!(evals_1 > 0 && evals_1 < 20000, "{evals_1}");
    let second = interrupt(&args(&file, "--resume", "5"), d.path(), &dir, 6000);
    let evals_2 = second["evaluations"].as_u64().unwrap();
    assert_eq!(second["resumed"], Value::Bool(true));
    assert!(
        evals_2 > evals_1 && evals_2 < 20000,
        "{evals_1} then {evals_2}"
    );
    let phase = |s: &Value| s["phases"].as_array().unwrap().last().unwrap()["kind"].clone();
    eprintln!(
        "stopped at {evals_1} ({}) and {evals_2} ({}) evaluations",
        phase(&first),
        phase(&second)
    );

    // Refused resumes: another seed, another problem file. Exit 2, nothing changed.
    let ck_before = std::fs::read(dir.join("checkpoint.json")).unwrap();
    let r = run_env(&args(&file, "--resume", "6"), &[], d.path());
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(
        r.stderr.contains("seed 5") && r.stderr.contains("seed 6"),
        "{}",
        r.stderr
    );
    let other = write(
        d.path(),
        "other.toml",
        &replace_once(&text, "budget = 20000", "budget = 20000\nparticles = 30"),
    );
    let r = run_env(&args(&other, "--resume", "5"), &[], d.path());
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(r.stderr.contains("different problem"), "{}", r.stderr);
    assert!(std::fs::read(dir.join("checkpoint.json")).unwrap() == ck_before);

    // Resume to the end.
    let r = run_env(&args(&file, "--resume", "5"), &[], d.path());
    assert_eq!(r.code, Some(0), "stderr:\n{}", r.stderr);
    let resumed = summary(&dir);
    assert_eq!(resumed["resumed"], Value::Bool(true));
    assert_eq!(resumed["interrupted"], Value::Bool(false));

    // Uninterrupted reference run.
    let reference = d.path().join("ref");
    optimize_ok(&file, &reference, &["--seed", "5"], &[]);
    let full = summary(&reference);
    let bits = |v: &Value| -> Vec<u64> { f64s(v).iter().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&resumed["best_point"]), bits(&full["best_point"]));
    assert_eq!(
        resumed["objective"].as_f64().unwrap().to_bits(),
        full["objective"].as_f64().unwrap().to_bits()
    );
    assert_eq!(resumed["evaluations"], full["evaluations"]);
    assert!(resumed["evaluations"].as_u64().unwrap() > evals_2);
    for f in ["history.csv", "mounts.csv", "best.toml"] {
        assert!(
            std::fs::read(dir.join(f)).unwrap() == std::fs::read(reference.join(f)).unwrap(),
            "{f}: resumed differs from uninterrupted"
        );
    }
}

/// The catalogue's parts: number → rates (N/mm), read here with the csv crate.
fn catalogue_parts(text: &str) -> Vec<(String, [f64; 3])> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            let n = |i: usize| r[i].trim().parse::<f64>().unwrap();
            (r[0].trim().to_string(), [n(1), n(2), n(3)])
        })
        .collect()
}

/// Each named mount uses a catalogue part: the part column names it, the rates in
/// mounts.csv and best.toml are its rates, best.toml's note names it.
fn check_parts(out: &Path, mounts: &[&str], parts: &[(String, [f64; 3])]) -> Vec<String> {
    let rows = mounts_csv(out);
    let best = best_toml(out);
    let mut chosen = Vec::new();
    for name in mounts {
        let row = csv_row(&rows, name);
        let part = &row["part"];
        let (_, rates) = parts
            .iter()
            .find(|(p, _)| p == part)
            .unwrap_or_else(|| panic!("{name}: part {part:?} is not in the catalogue"));
        for (k, c) in ["ku_N/mm", "kv_N/mm", "kw_N/mm"].iter().enumerate() {
            assert_eq!(cell(row, c), rates[k], "{name}: mounts.csv {c}");
        }
        let m = toml_mount(&best, name);
        let k = toml3(&m["stiffness"]);
        for i in 0..3 {
            assert!(
                rel(k[i], rates[i]) < 1e-12,
                "{name}: best.toml {k:?} vs {rates:?}"
            );
        }
        assert_eq!(m["part"].as_str(), Some(part.as_str()), "{name}: part");
        assert!(
            m.contains_key("rate_tolerance"),
            "{name}: the part's tolerances"
        );
        chosen.push(part.clone());
    }
    chosen
}

#[test]
fn catalogue_problem_picks_valid_parts() {
    let d = tmp();
    let out = d.path().join("out");
    optimize_ok(
        &problem_path("thesis-catalogue.toml"),
        &out,
        &["--budget", QUICK],
        &[],
    );
    let parts = catalogue_parts(REAR_MOUNTS_CSV);
    assert_eq!(parts.len(), 8);
    let chosen = check_parts(&out, &["left_rear", "right_rear"], &parts);
    // The continuous mounts name no part.
    let rows = mounts_csv(&out);
    for name in ["front", "mid"] {
        assert_eq!(csv_row(&rows, name)["part"], "");
    }
    // summary.json's part variables are the indices of the chosen parts.
    let s = summary(&out);
    for (name, part) in ["left_rear", "right_rear"].iter().zip(&chosen) {
        let label = format!("{name}.part");
        let v = s["variables"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v[0] == label.as_str())
            .unwrap_or_else(|| panic!("no variable {label}"));
        let idx = v[1].as_f64().unwrap() as usize;
        assert_eq!(&parts[idx].0, part);
    }
    // best.toml analyses as is.
    let fs = f64s(&s["frequencies_hz"]);
    let fa = analysis_frequencies(&analyze_json(&out.join("best.toml")));
    assert!((0..6).all(|j| rel(fs[j], fa[j]) < ROUNDED));
}

#[test]
fn catalogue_mount_mirrored_uses_the_same_part() {
    let d = tmp();
    std::fs::create_dir(d.path().join("catalogue")).unwrap();
    write(
        &d.path().join("catalogue"),
        "rear-mounts.csv",
        REAR_MOUNTS_CSV,
    );
    let text = replace_once(
        CATALOGUE,
        "[[optimize.mount]]\nname = \"right_rear\"\ncatalogue = \"catalogue/rear-mounts.csv\"\n",
        "[[optimize.mirror]]\nmount = \"right_rear\"\nsource = \"left_rear\"\nnormal = \"x\"\n",
    );
    let file = write(d.path(), "cat-mirror.toml", &text);
    let out = d.path().join("out");
    optimize_ok(&file, &out, &["--budget", QUICK], &[]);
    let parts = catalogue_parts(REAR_MOUNTS_CSV);
    let chosen = check_parts(&out, &["left_rear", "right_rear"], &parts);
    assert_eq!(chosen[0], chosen[1]);

    // A run depends on its catalogue: resuming after the catalogue changed is refused.
    let resume = |d: &Path| {
        run_env(
            &[
                "optimize".as_ref(),
                file.as_os_str(),
                "--resume".as_ref(),
                out.as_os_str(),
                "--budget".as_ref(),
                QUICK.as_ref(),
                "--quiet".as_ref(),
            ],
            &[],
            d,
        )
    };
    let r = resume(d.path());
    assert_eq!(r.code, Some(0), "resume of a finished run:\n{}", r.stderr);
    write(
        &d.path().join("catalogue"),
        "rear-mounts.csv",
        &REAR_MOUNTS_CSV.replace("RB-2040-A,40,200,40", "RB-2040-A,41,200,40"),
    );
    let r = resume(d.path());
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("different problem"), "{}", r.stderr);
}

/// Run optimize on `text` (written as `name` into a fresh directory, with `extra` files)
/// and expect exit 2, an error naming the file and `key`, and no output directory.
fn expect_bad(name: &str, text: &str, key: &str, also: &[&str], extra: &[(&str, &str)]) {
    let d = tmp();
    for (f, body) in extra {
        let p = d.path().join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, body).unwrap();
    }
    let file = write(d.path(), name, text);
    let out = d.path().join("out");
    let r = run_env(
        &[
            "optimize".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        &[],
        d.path(),
    );
    assert_eq!(
        r.code,
        Some(2),
        "{name}: expected exit 2\nstdout:\n{}\nstderr:\n{}",
        r.stdout,
        r.stderr
    );
    assert!(
        r.stderr.contains(&format!("`{}`", file.display())),
        "{name}: the message does not name the file:\n{}",
        r.stderr
    );
    assert!(
        r.stderr.contains(&format!("`{key}`")),
        "{name}: the message does not name the key `{key}`:\n{}",
        r.stderr
    );
    for a in also {
        assert!(
            r.stderr.contains(a),
            "{name}: message lacks {a:?}:\n{}",
            r.stderr
        );
    }
    assert!(!out.exists(), "{name}: --out was created");
    assert!(r.stdout.is_empty(), "{name}: printed a result");
}

const FRONT: &str = "[[optimize.mount]]\nname = \"front\"\nstiffness = { factor = [0.3, 3.0] }\n";

fn front(spec: &str) -> String {
    replace_once(
        STIFFNESS,
        FRONT,
        &format!("[[optimize.mount]]\nname = \"front\"\n{spec}\n"),
    )
}

#[test]
fn bad_bounds_are_refused() {
    expect_bad(
        "min-gt-max.toml",
        &front("stiffness = { min = [100, 700, 100], max = [50, 800, 200] }"),
        "optimize.mount[0].stiffness",
        &["min", "max"],
        &[],
    );
    expect_bad(
        "pos-min-gt-max.toml",
        &front("position = { min = [-40, 280, -1400], max = [-60, 290, -1390] }"),
        "optimize.mount[0].position",
        &["min", "max"],
        &[],
    );
    expect_bad(
        "factor-lo-gt-hi.toml",
        &front("stiffness = { factor = [3.0, 0.3] }"),
        "optimize.mount[0].stiffness.factor",
        &["lo <= hi"],
        &[],
    );
    expect_bad(
        "log-zero.toml",
        &front("stiffness = { min = 0, max = 300 }"),
        "optimize.mount[0].stiffness",
        &["log"],
        &[],
    );
    expect_bad(
        "log-zero-factor.toml",
        &front("stiffness = { factor = [0.0, 3.0], scale = \"log\" }"),
        "optimize.mount[0].stiffness",
        &["log"],
        &[],
    );
}

#[test]
fn bad_mount_references_are_refused() {
    expect_bad(
        "unknown-mount.toml",
        &replace_once(
            STIFFNESS,
            "name = \"mid\"\nstiffness = { factor",
            "name = \"middle\"\nstiffness = { factor",
        ),
        "optimize.mount[1].name",
        &["\"middle\"", "\"mid\""],
        &[],
    );
    expect_bad(
        "mirror-missing.toml",
        &replace_once(MIRROR, "source = \"left_rear\"", "source = \"left_rare\""),
        "optimize.mirror[0].source",
        &["\"left_rare\""],
        &[],
    );
    expect_bad(
        "mirror-missing-target.toml",
        &replace_once(MIRROR, "mount = \"right_rear\"", "mount = \"rear_right\""),
        "optimize.mirror[0].mount",
        &["\"rear_right\""],
        &[],
    );
    expect_bad(
        "mirror-self.toml",
        &replace_once(MIRROR, "source = \"left_rear\"", "source = \"right_rear\""),
        "optimize.mirror[0]",
        &["itself"],
        &[],
    );
    expect_bad(
        "mirror-with-variables.toml",
        &format!("{MIRROR}\n[[optimize.mount]]\nname = \"right_rear\"\nstiffness = {{ factor = [0.5, 2.0] }}\n"),
        "optimize.mount[3].name",
        &["mirrors"],
        &[],
    );
}

#[test]
fn empty_design_space_is_refused() {
    let cut = STIFFNESS.find("[[optimize.mount]]").unwrap();
    expect_bad(
        "no-variables.toml",
        &STIFFNESS[..cut],
        "optimize.mount",
        &["empty"],
        &[],
    );
    // Bounds that coincide fix the parameter: still no variable.
    let fixed = STIFFNESS.replace(
        "stiffness = { factor = [0.3, 3.0] }",
        "stiffness = { factor = [1.0, 1.0] }",
    );
    expect_bad("all-fixed.toml", &fixed, "optimize.mount", &["empty"], &[]);
}

#[test]
fn bad_catalogues_are_refused() {
    expect_bad(
        "catalogue-missing.toml",
        CATALOGUE,
        "optimize.mount[2].catalogue",
        &["rear-mounts.csv"],
        &[],
    );
    let bad_number = REAR_MOUNTS_CSV.replace("RB-3060-A,60,300,60", "RB-3060-A,60,3OO,60");
    expect_bad(
        "catalogue-nan.toml",
        CATALOGUE,
        "optimize.mount[2].catalogue",
        &["rear-mounts.csv", "line 7,", "kv", "3OO"],
        &[("catalogue/rear-mounts.csv", &bad_number)],
    );
    let negative = REAR_MOUNTS_CSV.replace("RB-4095-A,95,420,95", "RB-4095-A,-95,420,95");
    expect_bad(
        "catalogue-negative.toml",
        CATALOGUE,
        "optimize.mount[2].catalogue",
        &["rear-mounts.csv", "line 9,", "ku", "-95"],
        &[("catalogue/rear-mounts.csv", &negative)],
    );
    let duplicate = REAR_MOUNTS_CSV.replace("RB-4095-A,95", "RB-2055-B,95");
    expect_bad(
        "catalogue-duplicate.toml",
        CATALOGUE,
        "optimize.mount[2].catalogue",
        &["\"RB-2055-B\"", "line 9", "line 6"],
        &[("catalogue/rear-mounts.csv", &duplicate)],
    );
    expect_bad(
        "catalogue-short-row.toml",
        CATALOGUE,
        "optimize.mount[2].catalogue",
        &["line: 3", "fields"],
        &[(
            "catalogue/rear-mounts.csv",
            "part,ku,kv,kw\nA,1,2,3\nB,1,2\n",
        )],
    );
    expect_bad(
        "catalogue-partial-tolerances.toml",
        CATALOGUE,
        "optimize.mount[2].catalogue",
        &["tol_ku, tol_kv, tol_kw"],
        &[(
            "catalogue/rear-mounts.csv",
            "part,ku,kv,kw,tol_ku\nA,1,2,3,0.1\n",
        )],
    );
    let header_only = "part,ku,kv,kw\n";
    expect_bad(
        "catalogue-empty.toml",
        CATALOGUE,
        "optimize.mount[2].catalogue",
        &["no parts"],
        &[("catalogue/rear-mounts.csv", header_only)],
    );
    expect_bad(
        "catalogue-and-stiffness.toml",
        &replace_once(
            CATALOGUE,
            "name = \"left_rear\"\ncatalogue",
            "name = \"left_rear\"\nstiffness = { factor = [0.5, 2.0] }\ncatalogue",
        ),
        "optimize.mount[2].catalogue",
        &["not both"],
        &[("catalogue/rear-mounts.csv", REAR_MOUNTS_CSV)],
    );
}

#[test]
fn unknown_keys_and_missing_section_are_refused() {
    expect_bad(
        "typo-solver.toml",
        &format!("{STIFFNESS}\n[optimize.solver]\nbudgett = 100\n"),
        "optimize.solver.budgett",
        &["unknown field"],
        &[],
    );
    expect_bad(
        "typo-mirror.toml",
        &replace_once(
            MIRROR,
            "[[optimize.mirror]]\nmount",
            "[[optimize.mirrors]]\nmount",
        ),
        "optimize.mirrors",
        &["unknown field"],
        &[],
    );
    expect_bad(
        "typo-bounds.toml",
        &front("stiffness = { factr = [0.3, 3.0] }"),
        "optimize.mount[0].stiffness.factr",
        &["unknown field"],
        &[],
    );
    let cut = STIFFNESS.find("[optimize.objective]").unwrap();
    expect_bad(
        "no-optimize.toml",
        &STIFFNESS[..cut],
        "optimize",
        &["no [optimize] section"],
        &[],
    );
}

#[test]
fn bad_solver_settings_are_refused() {
    let solver = |body: &str| format!("{STIFFNESS}\n[optimize.solver]\n{body}\n");
    for (name, body, key) in [
        (
            "ck-negative.toml",
            "checkpoint_seconds = -1",
            "optimize.solver.checkpoint_seconds",
        ),
        (
            "ck-zero.toml",
            "checkpoint_seconds = 0",
            "optimize.solver.checkpoint_seconds",
        ),
        ("budget-zero.toml", "budget = 0", "optimize.solver.budget"),
        (
            "fraction.toml",
            "swarm_fraction = 1.5",
            "optimize.solver.swarm_fraction",
        ),
        (
            "particles.toml",
            "particles = 0",
            "optimize.solver.particles",
        ),
    ] {
        expect_bad(name, &solver(body), key, &[], &[]);
    }
    // The command line's budget is named as such.
    let d = tmp();
    let out = d.path().join("out");
    let r = run_env(
        &[
            "optimize".as_ref(),
            problem_path("thesis-stiffness.toml").as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--budget".as_ref(),
            "0".as_ref(),
        ],
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("--budget"), "{}", r.stderr);
    assert!(!out.exists());
}

#[test]
fn more_bad_mirrors_are_refused() {
    let extra = |m: &str| format!("{MIRROR}\n{m}");
    expect_bad(
        "mirror-chain.toml",
        &extra("[[optimize.mirror]]\nmount = \"mid\"\nsource = \"right_rear\"\nnormal = \"x\"\n"),
        "optimize.mirror[1].source",
        &["mirrored"],
        &[],
    );
    expect_bad(
        "mirror-twice.toml",
        &extra("[[optimize.mirror]]\nmount = \"right_rear\"\nsource = \"front\"\nnormal = \"x\"\n"),
        "optimize.mirror[1].mount",
        &["already mirrored"],
        &[],
    );
    expect_bad(
        "mirror-zero-normal.toml",
        &replace_once(MIRROR, "normal = \"x\"", "normal = [0.0, 0.0, 0.0]"),
        "optimize.mirror[0].normal",
        &[],
        &[],
    );
}

#[test]
fn stop_before_the_first_iteration_reports_the_nominal_design() {
    use mountopt::optimize::run;
    use std::sync::atomic::AtomicBool;
    let d = tmp();
    let file = problem_path("thesis-stiffness.toml");
    let problem = mountopt::problem::load(&file).unwrap();
    let ev = mountopt::optimize::DesignEvaluator::new(&problem).unwrap();
    let config = run::search_config(&ev, Some(1), Some(1000)).unwrap();
    let stop = AtomicBool::new(true);
    let dir = d.path().join("out");
    let o = run::optimize(&ev, None, config, &dir, false, Some(&stop), None).unwrap();
    assert!(o.result.interrupted);
    assert_eq!(o.result.evaluations, 0);
    mountopt::io::write_outputs(&dir, &run::outputs(&ev, &o).unwrap()).unwrap();
    let s = summary(&dir);
    assert_eq!(s["interrupted"], Value::Bool(true));
    // Nothing was searched: the best so far is the nominal design, stated as numbers.
    let u = f64s(&s["best_point"]);
    let nominal = ev.space.nominal_coordinates();
    assert_eq!(u, nominal);
    assert!((s["objective"].as_f64().unwrap() - 26.2015).abs() < 1e-4);
    let fs = f64s(&s["frequencies_hz"]);
    let fa = analysis_frequencies(&analyze_json(&dir.join("best.toml")));
    assert!((0..6).all(|j| rel(fs[j], fa[j]) < ROUNDED));
    // Its checkpoint resumes to the uninterrupted result.
    let config = || run::search_config(&ev, Some(1), Some(1000)).unwrap();
    let resumed = run::optimize(&ev, None, config(), &dir, true, None, None).unwrap();
    let full = run::optimize(
        &ev,
        None,
        config(),
        &d.path().join("full"),
        false,
        None,
        None,
    )
    .unwrap();
    assert!(resumed.resumed && !resumed.result.interrupted);
    assert_eq!(resumed.result.evaluations, full.result.evaluations);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&resumed.result.best_point),
        bits(&full.result.best_point)
    );
    assert_eq!(
        resumed.after.terms.total.to_bits(),
        full.after.terms.total.to_bits()
    );
}

#[test]
fn resume_and_out_arguments_are_checked() {
    let d = tmp();
    let file = problem_path("thesis-stiffness.toml");
    let run = |args: &[&std::ffi::OsStr]| run_env(args, &[], d.path());
    let f = file.as_os_str();
    // --out naming an existing file.
    let not_dir = write(d.path(), "a-file", "x");
    let r = run(&[
        "optimize".as_ref(),
        f,
        "--out".as_ref(),
        not_dir.as_os_str(),
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("--out"), "{}", r.stderr);
    assert_eq!(std::fs::read_to_string(&not_dir).unwrap(), "x");
    // --resume of a directory that holds no run.
    let empty = d.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let r = run(&[
        "optimize".as_ref(),
        f,
        "--resume".as_ref(),
        empty.as_os_str(),
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("run.json"), "{}", r.stderr);
    assert!(entries(&empty).is_empty(), "nothing written into {empty:?}");
    // --resume with another budget.
    let out = d.path().join("out");
    optimize_ok(&file, &out, &["--budget", "200"], &[]);
    let r = run(&[
        "optimize".as_ref(),
        f,
        "--resume".as_ref(),
        out.as_os_str(),
        "--budget".as_ref(),
        "300".as_ref(),
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("budget 200") && r.stderr.contains("budget 300"),
        "{}",
        r.stderr
    );
}
