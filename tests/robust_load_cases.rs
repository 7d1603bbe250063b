//! The load cases in `mountopt robust` end to end (issue 14, item 5): with zero
//! tolerances every sample's load-case outputs are `analyze`'s results; a case near its
//! travel limit under a rate tolerance has the probability of exceeding it that the rate's
//! distribution gives; the results do not depend on the thread count or the shard split;
//! a case without equilibrium in a sample is counted, not dropped.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn load_cases_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases.toml"))
        .unwrap()
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn ok(o: Output) -> Output {
    assert_eq!(o.code, Some(0), "stdout {}\nstderr {}", o.stdout, o.stderr);
    o
}

/// `mountopt robust FILE --quiet --out OUT` with `extra` arguments and environment.
fn robust(file: &Path, out: &Path, extra: &[&str], envs: &[(&str, &str)]) -> Output {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_mountopt"));
    c.arg("robust")
        .arg(file)
        .args(["--quiet", "--out"])
        .arg(out)
        .args(extra)
        .current_dir(out.parent().unwrap());
    for (k, v) in envs {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    ok(Output {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    })
}

/// `samples.csv` as its header and rows of numbers (an empty cell is NaN).
fn samples_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// Every sample of a sweep with zero tolerances gives, per case, what `analyze` gives:
/// the largest deflection, the utilisation of the travel limits (from analyze's mount
/// deflections and the file's limits), pass/fail and snubber contact; on the path with
/// the sample's own mass and CG (mass, CG tolerances) and on the rates-only path.
#[test]
fn zero_tolerances_give_analyze_s_load_cases_in_every_sample() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = write(dir.path(), "nominal.toml", &load_cases_text());
    let (analysis, _) = analyze_json(&nominal);
    let cases = analysis["load_cases"]["cases"].as_array().unwrap();
    let loaded = mountopt::problem::load(&nominal).unwrap();
    let limits: Vec<[Option<f64>; 3]> = loaded
        .load_cases
        .as_ref()
        .unwrap()
        .mounts
        .iter()
        .map(|m| m.max_deflection_m)
        .collect();
    let tolerances = [
        "[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 0 }\n\
         [tolerance.powertrain]\nmass = { sigma = 0 }\ncg = { sigma = 0 }\n",
        "[[tolerance.mount]]\nname = \"*\"\nstiffness = { sigma_percent = 0 }\n",
    ];
    let mut compared = 0;
    for (t, tol) in tolerances.iter().enumerate() {
        let text = format!("{}\n[tolerance]\n{tol}", load_cases_text());
        let file = write(dir.path(), &format!("zero{t}.toml"), &text);
        let out = dir.path().join(format!("out{t}"));
        robust(&file, &out, &["--samples", "12", "--keep-samples"], &[]);
        let (header, rows) = samples_csv(&out.join("samples.csv"));
        assert_eq!(rows.len(), 12);
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("no column {name}"))
        };
        for c in cases {
            let name = c["name"].as_str().unwrap();
            let mut utilisation = 0.0f64;
            for (m, lim) in c["mounts"].as_array().unwrap().iter().zip(&limits) {
                for a in 0..3 {
                    let d = m["deflection_local_m"][a].as_f64().unwrap().abs();
                    if let Some(l) = lim[a] {
                        utilisation = utilisation.max(d / l);
                    }
                }
            }
            let want = [
                ("utilisation", utilisation),
                (
                    "max_deflection_m",
                    c["largest_deflection_m"].as_f64().unwrap(),
                ),
                ("exceed", f64::from(u8::from(!c["pass"].as_bool().unwrap()))),
                (
                    "snubber",
                    f64::from(u8::from(c["snubbers_engaged"].as_u64().unwrap() > 0)),
                ),
            ];
            for (what, w) in want {
                let j = col(&format!("lc_{name}_{what}"));
                for (k, r) in rows.iter().enumerate() {
                    assert!(
                        (r[j] - w).abs() <= 1e-12 * w.abs().max(1e-9),
                        "tolerances {t}, sample {k}, {name} {what}: {} vs analyze {w}",
                        r[j]
                    );
                    compared += 1;
                }
            }
        }
        let report = read(&out.join("robust.json"));
        let lc = report["load_cases"].as_array().unwrap();
        assert_eq!(lc.len(), cases.len());
        for (r, c) in lc.iter().zip(cases) {
            assert_eq!(r["case"], c["name"]);
            assert_eq!(r["no_equilibrium_samples"], 0);
            let p = f64::from(u8::from(!c["pass"].as_bool().unwrap()));
            assert_eq!(r["exceed_probability"].as_f64().unwrap(), p);
        }
    }
    // Both examples' sets: enough cases to pass and to fail, with and without snubbers.
    let failing = cases.iter().filter(|c| c["pass"] == false).count();
    let snubbing = cases.iter().filter(|c| c["snubbers_engaged"] != 0).count();
    assert!(failing > 0 && failing < cases.len(), "{failing} failing");
    assert!(snubbing > 0, "no snubber contact: the test is void");
    assert_eq!(compared, 2 * 12 * 4 * cases.len());
}

/// One mount at the CG carries a vertical push alone (the others restrain the rotations
/// and the horizontal translations, with vertical rates of 10⁻³ N/m), so its deflection is
/// `d = F/k` and the utilisation of its 7.5 mm travel limit `u = F/(k D)`, 0.981 at the
/// nominal rate. With `k = k₀(1 + 0.02 z)`, `z` standard normal,
/// `P(u > 1) = Φ((u₀ − 1)/0.02)`: the sweep's P(exceed) agrees within 4 standard errors.
#[test]
fn p_exceed_of_a_single_dominant_mount_is_the_rate_distribution_s() {
    let (k0, d_max_mm, mass, g0) = (2.0e5, 7.5, 150.0, 9.80665);
    let text = format!(
        "name = \"one-mount\"\n\
         [units]\nlength = \"m\"\nmass = \"kg\"\nstiffness = \"N/m\"\ninertia = \"kg*m^2\"\nangle = \"rad\"\n\
         [axes]\nvertical = \"+z\"\ncrank = \"+x\"\n\
         [powertrain]\nmass = {mass}\ncg = [0, 0, 0]\ninertia = {{ xx = 10, yy = 12, zz = 14 }}\n\
         products_of_inertia = \"tensor\"\n\
         [engine]\ncylinders = 4\nstrokes = 4\nidle_rpm = 1000\n\
         [[mount]]\nname = \"carrier\"\nposition = [0, 0, 0]\nstiffness = [1e-3, 1e-3, {k0}]\n\
         orientation = {{ euler_zxz = [0, 0, 0] }}\nmax_deflection_mm = [100, 100, {d_max_mm}]\n\
         [[mount]]\nname = \"top\"\nposition = [0, 0, 0.3]\nstiffness = [1e5, 1e5, 1e-3]\n\
         orientation = {{ euler_zxz = [0, 0, 0] }}\n\
         [[mount]]\nname = \"bottom\"\nposition = [0, 0, -0.3]\nstiffness = [1e5, 1e5, 1e-3]\n\
         orientation = {{ euler_zxz = [0, 0, 0] }}\n\
         [[mount]]\nname = \"side\"\nposition = [0.3, 0, 0]\nstiffness = [1e-3, 1e5, 1e-3]\n\
         orientation = {{ euler_zxz = [0, 0, 0] }}\n\
         [[load_case]]\nname = \"push\"\ngravity = false\nacceleration_g = [0, 0, 1]\n"
    );
    let dir = tempfile::tempdir().unwrap();
    let nominal = write(dir.path(), "nominal.toml", &text);
    let (analysis, _) = analyze_json(&nominal);
    let push = &analysis["load_cases"]["cases"][0];
    let u0 = mass * g0 / (k0 * d_max_mm * 1e-3);
    let d = push["mounts"][0]["deflection_local_m"][2].as_f64().unwrap();
    assert!(
        (d.abs() / (d_max_mm * 1e-3) - u0).abs() < 1e-6,
        "the carrier is not dominant: {d}"
    );
    let file = write(
        dir.path(),
        "robust.toml",
        &format!(
            "{text}\n[tolerance]\n[[tolerance.mount]]\nname = \"carrier\"\n\
             stiffness = {{ sigma_percent = 2 }}\n"
        ),
    );
    let n = 20_000u32;
    let out = dir.path().join("out");
    robust(
        &file,
        &out,
        &["--samples", &n.to_string(), "--seed", "11"],
        &[],
    );
    let r = read(&out.join("robust.json"));
    let lc = &r["load_cases"][0];
    let p = lc["exceed_probability"].as_f64().unwrap();
    let want = mountopt::robust::normal_cdf((u0 - 1.0) / 0.02);
    let se = (want * (1.0 - want) / f64::from(n)).sqrt();
    assert!(p > 0.0 && p < 1.0, "{p}");
    assert!(
        (p - want).abs() < 4.0 * se,
        "P(exceed) {p} vs {want} ± {se}"
    );
    // Only the travel limit can be exceeded here: P(exceed) is the utilisation's P(u > 1).
    assert_eq!(
        lc["utilisation"]["capability"]["p_violation"],
        lc["exceed_probability"]
    );
    let [lo, hi] = [0, 1].map(|i| lc["exceed_probability_wilson95"][i].as_f64().unwrap());
    assert!(lo < p && p < hi && hi - lo < 10.0 * se, "[{lo}, {hi}]");
    assert_eq!(lc["no_equilibrium_samples"], 0);
}

/// `problems/load-cases-robust.toml` (rates, positions, mass and CG toleranced).
fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/load-cases-robust.toml")
}

/// `a` and `b` equal, but for the moments and what follows from them (`mean`, `std`,
/// `sigma_level`, `cpk`, the probabilities and their intervals), which a shard merge
/// gives to rounding: those to 1e-12 relative.
fn equal_to_rounding(a: &Value, b: &Value, at: &str) {
    const ROUNDING: [&str; 7] = [
        "mean",
        "std",
        "sigma_level",
        "cpk",
        "exceed_probability",
        "snubber_probability",
        "exceed_probability_wilson95",
    ];
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (k, v) in x {
                let w = y.get(k).unwrap_or_else(|| panic!("{at}.{k} missing"));
                if ROUNDING.contains(&k.as_str()) {
                    close(v, w, &format!("{at}.{k}"));
                } else {
                    equal_to_rounding(v, w, &format!("{at}.{k}"));
                }
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                equal_to_rounding(v, w, &format!("{at}[{i}]"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

fn close(a: &Value, b: &Value, at: &str) {
    match (a, b) {
        (Value::Array(x), Value::Array(y)) => {
            for (v, w) in x.iter().zip(y) {
                close(v, w, at);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                "{at}: {x} vs {y}"
            );
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// The same seed gives the same load-case statistics with 1 and 2 threads (bit for bit)
/// and from 2 shards merged (counts, extremes and percentiles exactly, moments to
/// rounding), over several chunks.
#[test]
fn load_case_statistics_do_not_depend_on_threads_or_shards() {
    let dir = tempfile::tempdir().unwrap();
    // Two chunks of 4096 samples, the shard boundary inside the first.
    let base = ["--samples", "4200", "--seed", "4"];
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    robust(&example(), &one, &base, &[("RAYON_NUM_THREADS", "1")]);
    let printed = robust(&example(), &two, &base, &[("RAYON_NUM_THREADS", "2")]).stdout;
    let a = read(&one.join("robust.json"));
    assert_eq!(a, read(&two.join("robust.json")));
    let cases = a["load_cases"].as_array().unwrap();
    let loaded = mountopt::problem::load(&example()).unwrap();
    assert_eq!(cases.len(), loaded.load_cases.unwrap().cases.len());
    let p: Vec<f64> = cases
        .iter()
        .map(|c| c["exceed_probability"].as_f64().unwrap())
        .collect();
    assert!(p.iter().any(|&x| x > 0.0 && x < 1.0), "{p:?}");
    for c in cases {
        let name = c["case"].as_str().unwrap();
        assert!(
            printed.contains(name),
            "{name} not in the table:\n{printed}"
        );
    }
    assert!(printed.contains("P(exceed)"), "{printed}");
    let mut shards = Vec::new();
    for i in 0..2 {
        let d = dir.path().join(format!("shard{i}"));
        let shard = format!("{i}/2");
        let mut args = base.to_vec();
        args.extend(["--shard", shard.as_str()]);
        robust(&example(), &d, &args, &[]);
        shards.push(d);
    }
    let merged = dir.path().join("merged");
    let mut args: Vec<&std::ffi::OsStr> = vec!["merge".as_ref()];
    args.extend(shards.iter().map(|d| d.as_os_str()));
    args.extend(["--out".as_ref(), merged.as_os_str()]);
    ok(mountopt(&args, None));
    let mut m = read(&merged.join("robust.json"));
    let mut a = a;
    for v in [&mut m, &mut a] {
        v.as_object_mut().unwrap().remove("version");
    }
    equal_to_rounding(&a, &m, "robust.json");
}

/// A lateral 8 g puts the left rear's table (±30 mm along w) within 0.5 mm of its end at
/// the nominal rates: with 5 % rate tolerances it runs out in some samples. Those samples
/// count as exceeding and as without equilibrium (their other outputs of the case empty:
/// the same rows of `samples.csv`), and the other cases' statistics keep every sample.
#[test]
fn a_case_without_equilibrium_is_counted_not_dropped() {
    let text = format!(
        "{}\n[[load_case]]\nname = \"crash\"\nacceleration_g = [8, 0, 0]\n\
         \n[tolerance]\n[[tolerance.mount]]\nname = \"*\"\nstiffness = {{ sigma_percent = 5 }}\n",
        load_cases_text()
    );
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "crash.toml", &text);
    let (analysis, _) = analyze_json(&file);
    let nominal = analysis["load_cases"]["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "crash")
        .unwrap();
    assert_eq!(nominal["pass"], false);
    let n = 400;
    let out = dir.path().join("out");
    robust(
        &file,
        &out,
        &["--samples", &n.to_string(), "--keep-samples"],
        &[],
    );
    let r = read(&out.join("robust.json"));
    assert_eq!(r["failed_samples"], 0);
    let case = |name: &str| {
        r["load_cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["case"] == name)
            .unwrap()
            .clone()
    };
    let crash = case("crash");
    let none = crash["no_equilibrium_samples"].as_u64().unwrap();
    assert!(none > 0 && none < n, "{none} of {n} without equilibrium");
    assert_eq!(crash["exceed"]["count"], n);
    assert_eq!(crash["exceed_probability"], 1.0);
    assert_eq!(crash["max_deflection_m"]["count"], n - none);
    assert_eq!(crash["max_deflection_m"]["non_finite"], none);
    assert_eq!(crash["utilisation"]["non_finite"], none);
    let (header, rows) = samples_csv(&out.join("samples.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (d, e) = (col("lc_crash_max_deflection_m"), col("lc_crash_exceed"));
    let empty = rows.iter().filter(|r| r[d].is_nan()).count() as u64;
    assert_eq!(empty, none);
    assert!(rows.iter().all(|r| r[e] == 1.0));
    let curb = case("curb");
    assert_eq!(curb["no_equilibrium_samples"], 0);
    assert_eq!(curb["max_deflection_m"]["count"], n);
}
