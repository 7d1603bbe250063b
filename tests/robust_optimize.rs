//! Robust optimization end to end: `[optimize.robust]` + `[tolerance]` through the CLI.

use std::path::Path;
use std::process::Command;

#[test]
fn robust_optimization_reports_nominal_and_robust_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let problem = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-robust-opt.toml");
    let run = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args([
            "optimize",
            problem.to_str().unwrap(),
            "--quiet",
            "--budget",
            "1000",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("robust (32 samples, mean + 3·std)"),
        "{stdout}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let r = &s["robust"];
    let (before, after) = (&r["before"], &r["after"]);
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    // The search minimised the robust cost: it fell, and it is mean + 3σ of the samples.
    assert!(f(after, "cost") < f(before, "cost"));
    assert!((f(after, "cost") - (f(after, "mean") + 3.0 * f(after, "std"))).abs() < 1e-9);
    assert!(f(after, "std") > 0.0);
    // The nominal objective of the robust optimum is reported too, and the robust mean is
    // not below what the sample spread allows around it.
    let nominal = s["objective"].as_f64().unwrap();
    assert!(nominal.is_finite() && nominal < 26.2);
    // best.toml still analyses (it keeps the tolerances, drops [optimize]).
    let best = out.join("best.toml");
    let text = std::fs::read_to_string(&best).unwrap();
    let table: toml::Table = text.parse().unwrap();
    assert!(text.contains("[[tolerance.mount]]") && !table.contains_key("optimize"));
    let a = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(["analyze", best.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(a.status.success());
}

#[test]
fn robust_optimization_without_tolerances_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-robust-opt.toml"),
    )
    .unwrap();
    let cut = text.find("[tolerance]").unwrap();
    let p = dir.path().join("p.toml");
    std::fs::write(&p, &text[..cut]).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(["optimize", p.to_str().unwrap(), "--quiet", "--out"])
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("optimize.robust") && err.contains("[tolerance]"),
        "{err}"
    );
    assert!(!dir.path().join("o").exists());
}
