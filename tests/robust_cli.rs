//! `mountopt robust` / `mountopt merge` end to end: shards merged equal one run, thread
//! count does not matter, `--keep-samples` rows reproduce the report, and bad input exits 2
//! with a message naming the file and key, writing nothing.
//!
//! What is exact after a merge: sample counts, min, max, histogram counts (hence the
//! percentiles), violation counts and probabilities. Mean and std come from a Chan merge of
//! per-chunk moments whose grouping depends on the shard boundaries, so they agree to
//! rounding only: we require 1e-12 relative (observed ~1e-15). Quantities derived from
//! them (sigma level, Cpk) get the same tolerance.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn thesis_robust() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-robust.toml")
}

struct Out {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn mountopt(args: &[&str], envs: &[(&str, &str)]) -> Out {
    let scratch = tempfile::tempdir().unwrap();
    let mut c = Command::new(env!("CARGO_BIN_EXE_mountopt"));
    c.args(args).current_dir(scratch.path());
    for (k, v) in envs {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    Out {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

fn ok(o: Out) -> Out {
    assert_eq!(o.code, Some(0), "stdout {}\nstderr {}", o.stdout, o.stderr);
    o
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Run `robust` on the thesis example into `out` with extra arguments.
fn robust(out: &Path, extra: &[&str], envs: &[(&str, &str)]) {
    let file = thesis_robust();
    let mut args = vec![
        "robust",
        s(&file),
        "--quiet",
        "--seed",
        "3",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    ok(mountopt(&args, envs));
}

/// Compare two robust.json values: everything exactly, except the keys in `ROUNDING`
/// (to 1e-12 relative) and `version`. Returns the largest relative difference seen there.
const ROUNDING: [&str; 4] = ["mean", "std", "sigma_level", "cpk"];
fn compare(a: &Value, b: &Value, path: &str, worst: &mut f64) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut kx: Vec<_> = x.keys().collect();
            let mut ky: Vec<_> = y.keys().collect();
            kx.sort();
            ky.sort();
            assert_eq!(kx, ky, "keys differ at {path}");
            for (k, v) in x {
                compare(v, &y[k], &format!("{path}.{k}"), worst);
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "length differs at {path}");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                compare(u, v, &format!("{path}[{i}]"), worst);
            }
        }
        (Value::Number(x), Value::Number(y)) if ROUNDING.iter().any(|k| path.ends_with(k)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
            *worst = worst.max(rel);
            assert!(rel <= 1e-12, "{path}: {x} vs {y} (relative {rel:e})");
        }
        _ => assert_eq!(a, b, "differs at {path}"),
    }
}

/// Shard into `n` pieces, merge, and compare with `single`.
fn check_shards(dir: &Path, samples: u64, n: u32, extra: &[&str], single: &Value) -> f64 {
    let total = samples.to_string();
    let mut dirs = Vec::new();
    for i in 0..n {
        let d = dir.join(format!("n{n}-{i}"));
        let shard = format!("{i}/{n}");
        let mut args = vec!["--samples", &total, "--shard", &shard];
        args.extend_from_slice(extra);
        robust(&d, &args, &[]);
        if n > 1 {
            assert!(
                !d.join("robust.json").exists(),
                "a shard writes no robust.json"
            );
        }
        let p = read(&d.join("partial.json"));
        assert_eq!(p["shard"]["index"].as_u64(), Some(u64::from(i)));
        dirs.push(d);
    }
    let merged = dir.join(format!("merged{n}"));
    let mut args = vec!["merge"];
    args.extend(dirs.iter().map(|d| s(d)));
    args.extend(["--out", s(&merged)]);
    ok(mountopt(&args, &[]));
    let m = read(&merged.join("robust.json"));
    assert_eq!(m["samples"].as_u64(), Some(samples));
    let mut worst = 0.0;
    compare(&m, single, "", &mut worst);
    worst
}

#[test]
fn shards_merged_equal_one_run_mc() {
    let dir = tempfile::tempdir().unwrap();
    // 10007 is prime: every split is uneven and crosses the 4096-sample chunks.
    let samples = 10_007u64;
    let total = samples.to_string();
    let single_dir = dir.path().join("single");
    robust(&single_dir, &["--samples", &total], &[]);
    let single = read(&single_dir.join("robust.json"));
    for n in [1, 3, 7] {
        let worst = check_shards(dir.path(), samples, n, &[], &single);
        eprintln!("MC, {n} shards: largest relative difference in mean/std/sigma/Cpk {worst:e}");
    }
    // One shard of one is the whole run: its partial merges to the same report.
    // Thread count: identical bytes with 1 and 2 rayon threads.
    let t1 = dir.path().join("t1");
    let t2 = dir.path().join("t2");
    robust(&t1, &["--samples", &total], &[("RAYON_NUM_THREADS", "1")]);
    robust(&t2, &["--samples", &total], &[("RAYON_NUM_THREADS", "2")]);
    let a = std::fs::read(t1.join("robust.json")).unwrap();
    let b = std::fs::read(t2.join("robust.json")).unwrap();
    assert!(a == b, "robust.json differs between 1 and 2 threads");
    assert_eq!(
        std::fs::read(t1.join("partial.json")).unwrap(),
        std::fs::read(t2.join("partial.json")).unwrap()
    );
    // The statistics are not trivially equal: the first mode's σ is the expected ~0.034 Hz.
    let sd = single["modes"][0]["frequency_hz"]["std"].as_f64().unwrap();
    assert!((0.030..0.038).contains(&sd), "{sd}");
}

#[test]
fn shards_merged_equal_one_run_lhs() {
    let dir = tempfile::tempdir().unwrap();
    let samples = 9_001u64;
    let total = samples.to_string();
    let single_dir = dir.path().join("single");
    robust(&single_dir, &["--samples", &total, "--method", "lhs"], &[]);
    let single = read(&single_dir.join("robust.json"));
    assert_eq!(single["method"], "lhs");
    let worst = check_shards(dir.path(), samples, 3, &["--method", "lhs"], &single);
    eprintln!("LHS, 3 shards: largest relative difference {worst:e}");
    let t1 = dir.path().join("t1");
    robust(
        &t1,
        &["--samples", &total, "--method", "lhs"],
        &[("RAYON_NUM_THREADS", "1")],
    );
    assert!(
        std::fs::read(t1.join("robust.json")).unwrap()
            == std::fs::read(single_dir.join("robust.json")).unwrap(),
        "LHS robust.json depends on the thread count"
    );
}

#[test]
fn keep_samples_rows_reproduce_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    robust(&out, &["--samples", "5003", "--keep-samples"], &[]);
    let r = read(&out.join("robust.json"));
    let csv = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "sample");
    assert!(header.contains(&"front.kv"), "{header:?}");
    let cols: Vec<usize> = (1..=6)
        .map(|j| {
            header
                .iter()
                .position(|h| *h == format!("f{j}_hz"))
                .unwrap_or_else(|| panic!("no f{j}_hz column in {header:?}"))
        })
        .collect();
    let mut sums = [0.0f64; 6];
    let mut rows = 0u64;
    let mut maxima = [f64::MIN; 6];
    for (k, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(
            f[0].parse::<u64>().unwrap(),
            k as u64,
            "rows not in sample order"
        );
        for (j, &c) in cols.iter().enumerate() {
            let v: f64 = f[c].parse().unwrap();
            sums[j] += v;
            maxima[j] = maxima[j].max(v);
        }
        rows += 1;
    }
    assert_eq!(rows, 5003);
    for j in 0..6 {
        let st = &r["modes"][j]["frequency_hz"];
        let mean = st["mean"].as_f64().unwrap();
        let csv_mean = sums[j] / rows as f64;
        assert!(
            (csv_mean - mean).abs() <= 1e-12 * mean,
            "mode {}: csv mean {csv_mean} vs robust.json {mean}",
            j + 1
        );
        // The exact maximum is one of the rows (printed with full precision).
        let max = st["max"].as_f64().unwrap();
        assert!((maxima[j] - max).abs() <= 1e-15 * max, "mode {}", j + 1);
    }
}

/// Expect exit 2, every `needles` in stderr, and nothing written in `out`.
fn refused(args: &[&str], out: &Path, needles: &[&str]) {
    let o = mountopt(args, &[]);
    assert_eq!(
        o.code,
        Some(2),
        "{args:?}: stdout {}\nstderr {}",
        o.stdout,
        o.stderr
    );
    for n in needles {
        assert!(
            o.stderr.contains(n),
            "{args:?}: {n:?} not in stderr: {}",
            o.stderr
        );
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

const BASE: &str = include_str!("../problems/thesis-robust.toml");

fn edited(dir: &Path, name: &str, from: &str, to: &str) -> PathBuf {
    assert_eq!(BASE.matches(from).count(), 1, "{from:?} must occur once");
    let p = dir.join(name);
    std::fs::write(&p, BASE.replace(from, to)).unwrap();
    p
}

#[test]
fn bad_tolerance_input_exits_2_naming_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("never");
    let stiff = "stiffness = { sigma_percent = 5 }";
    let cases: [(&str, String, &[&str]); 6] = [
        (
            "negative-sigma.toml",
            "stiffness = { sigma_percent = -5 }".into(),
            &["tolerance.mount[0].stiffness.sigma_percent", "-5"],
        ),
        (
            "corr-range.toml",
            format!("{stiff}\nstiffness_correlation = 1.5"),
            &["tolerance.mount[0].stiffness_correlation", "[-1, 1]"],
        ),
        (
            "corr-not-pd.toml",
            format!("{stiff}\nstiffness_correlation = -0.7"),
            &[
                "tolerance.mount[0].stiffness_correlation",
                "positive definite",
            ],
        ),
        (
            "unknown-key.toml",
            format!("{stiff}\nstiffnes_factor = {{ uniform_percent = 3 }}"),
            &["stiffnes_factor"],
        ),
        (
            "two-forms.toml",
            "stiffness = { sigma_percent = 5, uniform_percent = 3 }".into(),
            &["tolerance.mount[0].stiffness", "exactly one"],
        ),
        (
            "truncate-uniform.toml",
            "stiffness = { uniform_percent = 5, truncate_sigma = 2 }".into(),
            &["tolerance.mount[0].stiffness.truncate_sigma"],
        ),
    ];
    for (name, to, needles) in cases {
        let p = edited(d, name, stiff, &to);
        let mut n = needles.to_vec();
        n.push(name);
        refused(
            &["robust", s(&p), "--samples", "10", "--out", s(&out)],
            &out,
            &n,
        );
    }
    // A bounded band that reaches a non-positive rate, and three values for one factor.
    let p = edited(
        d,
        "reach-zero.toml",
        stiff,
        "stiffness = { uniform_percent = 100 }",
    );
    refused(
        &["robust", s(&p), "--out", s(&out)],
        &out,
        &["reach-zero.toml", "front.ku", "positive"],
    );
    let p = edited(
        d,
        "factor3.toml",
        stiff,
        "stiffness_factor = { sigma_percent = [5, 6, 7] }",
    );
    refused(
        &["robust", s(&p), "--out", s(&out)],
        &out,
        &[
            "factor3.toml",
            "tolerance.mount[0].stiffness_factor",
            "one value",
        ],
    );
    // A tolerance on a mount that does not exist.
    let p = edited(d, "no-mount.toml", "name = \"*\"", "name = \"rear\"");
    refused(
        &["robust", s(&p), "--out", s(&out)],
        &out,
        &[
            "no-mount.toml",
            "tolerance.mount[0].name",
            "rear",
            "left_rear",
        ],
    );
    // An unknown key in [tolerance] itself.
    let p = edited(
        d,
        "unknown.toml",
        "method = \"mc\"",
        "method = \"mc\"\nsamplez = 3",
    );
    refused(
        &["robust", s(&p), "--out", s(&out)],
        &out,
        &["unknown.toml", "samplez"],
    );
    // A bad method name in the file.
    let p = edited(d, "method.toml", "method = \"mc\"", "method = \"qmc\"");
    refused(
        &["robust", s(&p), "--out", s(&out)],
        &out,
        &["method.toml", "qmc"],
    );
    // No [tolerance] section at all.
    let thesis = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis.toml");
    refused(
        &["robust", s(&thesis), "--out", s(&out)],
        &out,
        &["thesis.toml", "[tolerance]"],
    );
    // Bad shards and other bad arguments.
    let file = thesis_robust();
    for (shard, why) in [
        ("4/3", "below the count"),
        ("3/3", "below the count"),
        ("x", "--shard"),
        ("1/0", "at least 1"),
        ("1/", "--shard"),
    ] {
        refused(
            &[
                "robust",
                s(&file),
                "--shard",
                shard,
                "--samples",
                "10",
                "--out",
                s(&out),
            ],
            &out,
            &[why],
        );
    }
    refused(
        &["robust", s(&file), "--samples", "0", "--out", s(&out)],
        &out,
        &["--samples"],
    );
    refused(
        &["robust", s(&file), "--method", "sobol", "--out", s(&out)],
        &out,
        &["--method", "sobol"],
    );
}

#[test]
fn merge_never_mixes_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = thesis_robust();
    let other = edited(d, "other.toml", "sigma_percent = 5", "sigma_percent = 6");
    let shard = |name: &str, f: &Path, extra: &[&str]| -> PathBuf {
        let out = d.join(name);
        let mut args = vec!["robust", s(f), "--quiet", "--out", s(&out)];
        if !extra.contains(&"--samples") {
            args.extend(["--samples", "300"]);
        }
        args.extend_from_slice(extra);
        ok(mountopt(&args, &[]));
        out
    };
    let a: Vec<PathBuf> = (0..3)
        .map(|i| shard(&format!("a{i}"), &file, &["--shard", &format!("{i}/3")]))
        .collect();
    let wrong_problem = shard("p1", &other, &["--shard", "1/3"]);
    let wrong_seed = shard("s1", &file, &["--shard", "1/3", "--seed", "4"]);
    let wrong_method = shard("m1", &file, &["--shard", "1/3", "--method", "lhs"]);
    let wrong_total = shard("t1", &file, &["--shard", "1/3", "--samples", "301"]);
    let out = d.join("merged");
    let merge = |dirs: &[&PathBuf], needles: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(dirs.iter().map(|p| s(p)));
        args.extend(["--out", s(&out)]);
        refused(&args, &out, needles);
    };
    merge(&[&a[0], &wrong_problem, &a[2]], &["different", "problem"]);
    merge(&[&a[0], &wrong_seed, &a[2]], &["seed"]);
    merge(&[&a[0], &wrong_method, &a[2]], &["method"]);
    merge(&[&a[0], &wrong_total, &a[2]], &["total_samples"]);
    merge(&[&a[0], &a[1], &a[1], &a[2]], &["shard 1", "twice"]);
    merge(&[&a[0], &a[2]], &["shard 1 of 3", "missing"]);
    merge(&[&a[0], &a[1]], &["shard 2 of 3", "missing"]);
    let nowhere = d.join("nowhere");
    merge(&[&a[0], &nowhere], &["nowhere", "partial.json"]);
    // The complete set in any order merges.
    let mut args = vec!["merge", s(&a[2]), s(&a[0]), s(&a[1]), "--out"];
    args.push(s(&out));
    ok(mountopt(&args, &[]));
    assert_eq!(
        read(&out.join("robust.json"))["samples"].as_u64(),
        Some(300)
    );
}
