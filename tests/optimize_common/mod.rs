//! Shared helpers for the `mountopt optimize` tests: the shipped example problems, a
//! symmetric powertrain for the mirror tests, running the binary with an environment,
//! reading `summary.json`, `mounts.csv` and `best.toml`.
//!
//! Every edit of a shipped problem goes through [`replace_once`], which fails the test if
//! the pattern is not found exactly once, so a mutation can never silently leave the valid
//! problem in place.

// Each test binary uses a different subset of these helpers.
#![allow(dead_code)]

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `problems/thesis-stiffness.toml` (12 rates free).
pub const STIFFNESS: &str = include_str!("../../problems/thesis-stiffness.toml");
/// `problems/thesis-layout.toml` (36 variables).
pub const LAYOUT: &str = include_str!("../../problems/thesis-layout.toml");
/// `problems/thesis-mirror.toml` (right rear mirrors left rear about x = 0).
pub const MIRROR: &str = include_str!("../../problems/thesis-mirror.toml");
/// `problems/thesis-catalogue.toml` (rear mounts pick supplier parts).
pub const CATALOGUE: &str = include_str!("../../problems/thesis-catalogue.toml");
/// `problems/catalogue/rear-mounts.csv`.
pub const REAR_MOUNTS_CSV: &str = include_str!("../../problems/catalogue/rear-mounts.csv");

/// Absolute path of a file under `problems/`.
pub fn problem_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name)
}

/// What one run of the binary produced.
#[derive(Debug)]
pub struct Run {
    /// Exit code (`None` if killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Run `mountopt` with `args` and extra environment `env`, in `cwd`.
pub fn run_env<S: AsRef<std::ffi::OsStr>>(args: &[S], env: &[(&str, &str)], cwd: &Path) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mountopt"));
    cmd.args(args).current_dir(cwd);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("run mountopt");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// `mountopt optimize FILE --out DIR --quiet [extra...]`, asserting exit code 0.
pub fn optimize_ok(file: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Run {
    let mut args: Vec<std::ffi::OsString> = vec![
        "optimize".into(),
        file.into(),
        "--out".into(),
        out.into(),
        "--quiet".into(),
    ];
    args.extend(extra.iter().map(Into::into));
    let cwd = out.parent().expect("out has a parent");
    let r = run_env(&args, env, cwd);
    assert_eq!(
        r.code,
        Some(0),
        "optimize {} failed:\n{}",
        file.display(),
        r.stderr
    );
    r
}

/// `mountopt analyze FILE --json`, parsed; asserts exit code 0.
pub fn analyze_json(file: &Path) -> Value {
    let cwd = file.parent().expect("file has a parent");
    let r = run_env(
        &["analyze".as_ref(), file.as_os_str(), "--json".as_ref()],
        &[],
        cwd,
    );
    assert_eq!(
        r.code,
        Some(0),
        "analyze {} failed:\n{}",
        file.display(),
        r.stderr
    );
    serde_json::from_str(&r.stdout).expect("analyze --json parses")
}

/// `modes[*].frequency_hz` of an analysis JSON.
pub fn analysis_frequencies(v: &Value) -> Vec<f64> {
    v["modes"]
        .as_array()
        .expect("modes")
        .iter()
        .map(|m| m["frequency_hz"].as_f64().expect("frequency_hz"))
        .collect()
}

/// `dir/summary.json`, parsed.
pub fn summary(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json parses")
}

/// An array of numbers of a JSON value, as f64.
pub fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("expected an array, found {v}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// `mounts.csv` as one map (column → cell) per row, in file order.
pub fn mounts_csv(dir: &Path) -> Vec<BTreeMap<String, String>> {
    let mut rdr = csv::Reader::from_path(dir.join("mounts.csv")).expect("mounts.csv");
    let headers = rdr.headers().expect("header").clone();
    rdr.records()
        .map(|r| {
            let r = r.expect("mounts.csv row");
            headers
                .iter()
                .zip(r.iter())
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

/// The row of mount `name` in `mounts.csv`.
pub fn csv_row<'a>(
    rows: &'a [BTreeMap<String, String>],
    name: &str,
) -> &'a BTreeMap<String, String> {
    rows.iter()
        .find(|r| r["mount"] == name)
        .unwrap_or_else(|| panic!("mounts.csv has no row for {name:?}"))
}

/// A numeric cell of a `mounts.csv` row.
pub fn cell(row: &BTreeMap<String, String>, col: &str) -> f64 {
    row.get(col)
        .unwrap_or_else(|| panic!("mounts.csv has no column {col:?}"))
        .parse()
        .unwrap_or_else(|_| panic!("column {col:?} is not a number: {:?}", row[col]))
}

/// `dir/best.toml`, parsed as a TOML table.
pub fn best_toml(dir: &Path) -> toml::Table {
    let text = std::fs::read_to_string(dir.join("best.toml")).expect("best.toml");
    text.parse().expect("best.toml parses as TOML")
}

/// The `[[mount]]` entry `name` of a parsed problem file.
pub fn toml_mount<'a>(t: &'a toml::Table, name: &str) -> &'a toml::Table {
    t["mount"]
        .as_array()
        .expect("[[mount]]")
        .iter()
        .filter_map(|m| m.as_table())
        .find(|m| m["name"].as_str() == Some(name))
        .unwrap_or_else(|| panic!("no [[mount]] named {name:?}"))
}

/// A 3-array of numbers of a TOML value (integers accepted).
pub fn toml3(v: &toml::Value) -> [f64; 3] {
    let a = v.as_array().expect("array");
    assert_eq!(a.len(), 3, "expected 3 numbers, found {v}");
    let f = |x: &toml::Value| {
        x.as_float()
            .or_else(|| x.as_integer().map(|i| i as f64))
            .expect("number")
    };
    [f(&a[0]), f(&a[1]), f(&a[2])]
}

/// `text` with the single occurrence of `from` replaced by `to`; panics unless `from`
/// occurs exactly once.
pub fn replace_once(text: &str, from: &str, to: &str) -> String {
    let n = text.matches(from).count();
    assert_eq!(n, 1, "pattern {from:?} occurs {n} times, expected once");
    text.replacen(from, to, 1)
}

/// Write `text` to `dir/name` and return the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write file");
    p
}

/// The names of the entries of `dir`, sorted.
pub fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Relative difference `|a − b| / max(|a|, |b|, tiny)`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// A powertrain symmetric about the plane `x_axis = offset` (axis 0, 1, 2 for x, y, z):
/// CG on the plane, products of inertia only between the two in-plane axes (the ones a
/// reflection leaves unchanged), and two mirror pairs of mounts (`left_*` free: rates,
/// angles ± 40°, position ± 40 mm; `right_*` mirror them). The right mounts' own values are
/// deliberately wrong, so that only the mirror can make them right.
pub fn symmetric_problem(axis: usize, offset_mm: f64) -> String {
    let names = ["x", "y", "z"];
    // CG and mount offsets, written for axis x and permuted so that `axis` takes x's role.
    let place = |v: [f64; 3]| -> [f64; 3] {
        let mut p = [0.0; 3];
        // component 0 of v goes to `axis`; the other two fill the remaining slots in order.
        let others: Vec<usize> = (0..3).filter(|&i| i != axis).collect();
        p[axis] = v[0];
        p[others[0]] = v[1];
        p[others[1]] = v[2];
        p
    };
    let mut cg = place([0.0, 450.0, -1650.0]);
    cg[axis] = offset_mm;
    let pos = |d: [f64; 3]| {
        let p = place(d);
        [cg[0] + p[0], cg[1] + p[1], cg[2] + p[2]]
    };
    let lf = pos([140.0, -150.0, 230.0]);
    let lr = pos([170.0, 20.0, -350.0]);
    let others: Vec<usize> = (0..3).filter(|&i| i != axis).collect();
    // Product of inertia allowed by the symmetry: between the two in-plane axes.
    let key = format!("{}{}", names[others[0]], names[others[1]]);
    let v = |p: [f64; 3]| format!("[{}, {}, {}]", p[0], p[1], p[2]);
    format!(
        r#"name = "symmetric-{ax}"
[units]
length = "mm"
mass = "kg"
stiffness = "N/mm"
inertia = "kg*mm^2"
angle = "deg"

[axes]
vertical = "+y"
crank = "+x"

[powertrain]
mass = 150
cg = {cg}
inertia = {{ xx = 1.6e7, yy = 1.3e7, zz = 9.0e6, {key} = 1.2e6 }}
products_of_inertia = "integral"

[engine]
cylinders = 4
strokes = 4
idle_rpm = 1000

[[mount]]
name = "left_front"
position = {lf}
stiffness = [150, 700, 150]
orientation = {{ euler_zxz = [10, -20, 5] }}

[[mount]]
name = "right_front"
position = [1, 2, 3]
stiffness = [1, 1, 1]

[[mount]]
name = "left_rear"
position = {lr}
stiffness = [50, 300, 80]
orientation = {{ euler_zxz = [-15, 75, 20] }}

[[mount]]
name = "right_rear"
position = [-4, 5, -6]
stiffness = [2, 2, 2]

[[optimize.mount]]
name = "left_front"
stiffness = {{ factor = [0.3, 3.0] }}
angles = {{ delta = 40 }}
position = {{ delta = 40 }}

[[optimize.mount]]
name = "left_rear"
stiffness = {{ factor = [0.3, 3.0] }}
angles = {{ delta = 40 }}
position = {{ delta = 40 }}

[[optimize.mirror]]
mount = "right_front"
source = "left_front"
normal = "{ax}"
offset = {off}

[[optimize.mirror]]
mount = "right_rear"
source = "left_rear"
normal = "{ax}"
offset = {off}
"#,
        ax = names[axis],
        cg = v(cg),
        lf = v(lf),
        lr = v(lr),
        off = offset_mm,
    )
}

/// Terms of the issue's default objective from an analysis JSON (vehicle axes):
/// decoupling `Σ_j (1 − max_k KE_kj)`, band `10 Σ_j [max(0, 5 − f_j)² + max(0, f_j − 0.707 f_idle)²]`,
/// separation `10 Σ_j max(0, 1 − (f_{j+1} − f_j))²`.
/// How close `best.toml` re-analyses to the design it writes: it rounds rates to 4
/// significant figures (frequencies move by about half their relative change, at most
/// 2.5e-4), positions to 0.1 mm and angles to 0.01 deg; 1e-3 relative bounds the effect on
/// frequencies and KE shares.
pub const ROUNDED: f64 = 1e-3;

pub fn hand_terms(analysis: &Value) -> (f64, f64, f64) {
    hand_terms_at(analysis, &analysis_frequencies(analysis))
}

/// [`hand_terms`] with the band and separation from frequencies `f` (Hz) and the
/// decoupling from the analysis's KED.
pub fn hand_terms_at(analysis: &Value, f: &[f64]) -> (f64, f64, f64) {
    let f_hi = 0.707 * analysis["firing_frequency_hz"].as_f64().unwrap();
    let modes = analysis["modes"].as_array().unwrap();
    let decoupling: f64 = modes
        .iter()
        .map(|m| {
            let ked = f64s(&m["ked_percent"]);
            1.0 - ked.iter().copied().fold(f64::MIN, f64::max) / 100.0
        })
        .sum();
    let band: f64 = f
        .iter()
        .map(|&fj| 10.0 * ((5.0 - fj).max(0.0).powi(2) + (fj - f_hi).max(0.0).powi(2)))
        .sum();
    let separation: f64 = f
        .windows(2)
        .map(|w| 10.0 * (1.0 - (w[1] - w[0])).max(0.0).powi(2))
        .sum();
    (decoupling, band, separation)
}
