//! Integrity of run directories, end to end through the binary (issue "Reliability"):
//! a second run on a directory in use is refused (exit 2, nothing changed) and a killed
//! holder leaves no stale lock; a checkpoint of another run (or of an older version) does
//! not resume; `--resume DIR` alone continues an interrupted run to the uninterrupted
//! result; `merge` refuses a `partial.json` whose count, one histogram bin or one mean was
//! edited; no exit 2 leaves anything in the output directory.
//!
//! Each refusal is checked against a control that succeeds (the unedited shards merge, a
//! fresh run on the released directory works), so the tests can fail.

mod optimize_common;

use optimize_common::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

fn os(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<OsString> {
    args.iter().map(|a| a.as_ref().to_os_string()).collect()
}

/// Every file under `dir` (recursively: a run directory holds `spec/`) with its bytes,
/// by its path relative to `dir`.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).expect("read dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                todo.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(name, std::fs::read(&p).expect("read file"));
            }
        }
    }
    out
}

/// The stiffness example with frequent checkpoints (seed and budget come from the
/// command line, so a resume that does not take them from the run would differ).
fn checkpointing_problem(dir: &Path) -> PathBuf {
    let text = format!("{STIFFNESS}\n[optimize.solver]\ncheckpoint_seconds = 0.05\n");
    write(dir, "stiffness-ck.toml", &text)
}

fn spawn(args: &[OsString], cwd: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn mountopt")
}

/// Wait until `dir/checkpoint.json` records at least `min_evals` evaluations (the run
/// holds its lock from before its first checkpoint to its end).
fn wait_for_checkpoint(dir: &Path, child: &mut Child, min_evals: u64) {
    let start = Instant::now();
    loop {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its checkpoint reached {min_evals} evaluations"
        );
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        if let Ok(bytes) = std::fs::read(dir.join("checkpoint.json")) {
            let v: Value = serde_json::from_slice(&bytes).expect("checkpoint parses");
            if v["state"]["evaluations"].as_u64().unwrap() >= min_evals {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .expect("kill")
        .success();
    assert!(ok, "kill {sig}");
}

#[test]
fn a_second_run_on_a_directory_in_use_is_refused() {
    let d = tmp();
    let file = checkpointing_problem(d.path());
    let dir = d.path().join("run");
    let long = os(&[
        &"optimize",
        &file,
        &"--out",
        &dir,
        &"--seed",
        &"1",
        &"--budget",
        &"500000000",
        &"--quiet",
    ]);
    let mut first = spawn(&long, d.path());
    wait_for_checkpoint(&dir, &mut first, 1);
    let held = snapshot(&dir);
    let run_json = held["run.json"].clone();

    // Another optimize run, and a robust run, into the same directory: exit 2, a message
    // that says why, and the first run's files as they were.
    let second = run_env(
        &os(&[
            &"optimize",
            &file,
            &"--out",
            &dir,
            &"--seed",
            &"2",
            &"--quiet",
        ]),
        &[],
        d.path(),
    );
    assert_eq!(second.code, Some(2), "stderr:\n{}", second.stderr);
    assert!(
        second.stderr.contains("in use by another mountopt run"),
        "{}",
        second.stderr
    );
    let robust = run_env(
        &os(&[
            &"robust",
            &problem_path("thesis-robust.toml"),
            &"--samples",
            &"64",
            &"--out",
            &dir,
            &"--quiet",
        ]),
        &[],
        d.path(),
    );
    assert_eq!(robust.code, Some(2), "stderr:\n{}", robust.stderr);
    assert!(robust.stderr.contains("in use"), "{}", robust.stderr);
    let resume = run_env(
        &os(&[&"optimize", &file, &"--resume", &dir, &"--quiet"]),
        &[],
        d.path(),
    );
    assert_eq!(resume.code, Some(2), "stderr:\n{}", resume.stderr);
    assert_eq!(std::fs::read(dir.join("run.json")).unwrap(), run_json);
    assert!(!dir.join("meta.json").exists() && !dir.join("partial.json").exists());

    // Killed outright: the operating system drops the lock; a new run takes the
    // directory (and removes the lock file when it ends).
    signal(&first, "-KILL");
    let _ = first.wait();
    optimize_ok(&file, &dir, &["--seed", "2", "--budget", "300"], &[]);
    assert_eq!(summary(&dir)["seed"], 2);
    assert!(!dir.join(".lock").exists(), "lock file left behind");
}

/// A finished quick run of `file` with `seed` into `dir`.
fn quick_run(file: &Path, dir: &Path, seed: &str) {
    optimize_ok(file, dir, &["--seed", seed, "--budget", "3000"], &[]);
}

#[test]
fn a_checkpoint_of_another_run_does_not_resume() {
    let d = tmp();
    let file = checkpointing_problem(d.path());
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    quick_run(&file, &a, "1");
    quick_run(&file, &b, "2");
    // A control: its own checkpoint resumes (a finished run resumes to its end).
    let resume = |dir: &Path| {
        run_env(
            &os(&[
                &"optimize",
                &file,
                &"--resume",
                &dir,
                &"--seed",
                &"1",
                &"--budget",
                &"3000",
                &"--quiet",
            ]),
            &[],
            d.path(),
        )
    };
    let r = resume(&a);
    assert_eq!(r.code, Some(0), "stderr:\n{}", r.stderr);

    // Run b's checkpoint in run a's directory (what two runs on one directory left).
    std::fs::copy(b.join("checkpoint.json"), a.join("checkpoint.json")).unwrap();
    let before = snapshot(&a);
    let r = resume(&a);
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(
        r.stderr.contains("another run than run.json")
            && r.stderr
                .contains("seed 2 in the checkpoint, seed 1 in run.json"),
        "{}",
        r.stderr
    );
    assert!(snapshot(&a) == before, "nothing written on exit 2");

    // A checkpoint without its run's identity (as older versions wrote) is refused too.
    let mut ck: Value =
        serde_json::from_slice(&std::fs::read(b.join("checkpoint.json")).unwrap()).unwrap();
    assert!(ck["run"]["seed"] == 2, "the checkpoint carries its run");
    ck.as_object_mut().unwrap().remove("run");
    let b_run = std::fs::read(b.join("run.json")).unwrap();
    std::fs::write(
        b.join("checkpoint.json"),
        serde_json::to_string(&ck).unwrap(),
    )
    .unwrap();
    let before = snapshot(&b);
    let r = run_env(
        &os(&[&"optimize", &file, &"--resume", &b, &"--quiet"]),
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(r.stderr.contains("older mountopt version"), "{}", r.stderr);
    assert!(snapshot(&b) == before, "nothing written on exit 2");
    assert_eq!(std::fs::read(b.join("run.json")).unwrap(), b_run);
}

/// summary.json without what differs between a resumed and an uninterrupted run.
fn comparable_summary(dir: &Path) -> Value {
    let mut s = summary(dir);
    let o = s.as_object_mut().unwrap();
    o.remove("wall_seconds");
    o.remove("resumed");
    s
}

#[test]
fn sigterm_then_resume_alone_finishes_the_run() {
    let d = tmp();
    let file = checkpointing_problem(d.path());
    let dir = d.path().join("run");
    let args = os(&[
        &"optimize",
        &file,
        &"--out",
        &dir,
        &"--seed",
        &"7",
        &"--budget",
        &"40000",
        &"--quiet",
    ]);
    let mut child = spawn(&args, d.path());
    wait_for_checkpoint(&dir, &mut child, 1000);
    signal(&child, "-TERM");
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "stderr:\n{stderr}");
    let hint = format!("--resume {}", dir.display());
    assert!(stderr.contains(&hint), "{stderr}");
    let stopped = summary(&dir);
    assert_eq!(stopped["interrupted"], true);
    let evals = stopped["evaluations"].as_u64().unwrap();
    assert!(evals < 40000, "{evals}");

    // The hint as printed: no --seed, no --budget.
    let r = run_env(
        &os(&[&"optimize", &file, &"--resume", &dir, &"--quiet"]),
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(0), "stderr:\n{}", r.stderr);
    let resumed = summary(&dir);
    assert_eq!(resumed["resumed"], true);
    assert_eq!(resumed["interrupted"], false);
    assert_eq!(
        (resumed["seed"].clone(), resumed["budget"].clone()),
        (7.into(), 40000.into())
    );
    assert!(!dir.join(".lock").exists(), "lock file left behind");

    let reference = d.path().join("ref");
    optimize_ok(
        &file,
        &reference,
        &["--seed", "7", "--budget", "40000"],
        &[],
    );
    assert!(resumed["evaluations"].as_u64().unwrap() > evals);
    assert_eq!(comparable_summary(&dir), comparable_summary(&reference));
    for f in ["best.toml", "history.csv", "mounts.csv"] {
        assert!(
            std::fs::read(dir.join(f)).unwrap() == std::fs::read(reference.join(f)).unwrap(),
            "{f}: resumed differs from uninterrupted"
        );
    }
}

/// Two shards of a small sweep of the robust example, in `dir/s0` and `dir/s1`.
fn shards(dir: &Path) -> [PathBuf; 2] {
    let p = problem_path("thesis-robust.toml");
    [0, 1].map(|i| {
        let out = dir.join(format!("s{i}"));
        let shard = format!("{i}/2");
        let r = run_env(
            &os(&[
                &"robust",
                &p,
                &"--samples",
                &"3000",
                &"--seed",
                &"3",
                &"--shard",
                &shard,
                &"--out",
                &out,
                &"--quiet",
            ]),
            &[],
            dir,
        );
        assert_eq!(r.code, Some(0), "shard {i}:\n{}", r.stderr);
        out
    })
}

fn merge(dir: &Path, parts: &[PathBuf], out: &Path) -> Run {
    let mut args: Vec<OsString> = vec!["merge".into()];
    args.extend(parts.iter().map(|p| p.as_os_str().to_os_string()));
    args.extend(["--out".into(), out.as_os_str().to_os_string()]);
    run_env(&args, &[], dir)
}

#[test]
fn merge_refuses_edited_partials() {
    let d = tmp();
    let parts = shards(d.path());
    // Control: the shards as written merge.
    let r = merge(d.path(), &parts, &d.path().join("merged"));
    assert_eq!(r.code, Some(0), "stderr:\n{}", r.stderr);
    let meta: Value =
        serde_json::from_slice(&std::fs::read(parts[1].join("meta.json")).unwrap()).unwrap();
    assert!(meta["partial_checksum"].is_string(), "{meta}");

    let original = std::fs::read_to_string(parts[1].join("partial.json")).unwrap();
    type Edit = fn(&mut Value);
    let edits: [(&str, Edit, &str); 3] = [
        (
            "a mode's count",
            |p| {
                let c = &mut p["outputs"][2]["moments"]["count"];
                *c = (c.as_u64().unwrap() - 1).into();
            },
            "non-finite values, but the shard has 1500 samples",
        ),
        (
            "one histogram bin",
            |p| {
                let counts = p["outputs"][0]["histogram"]["counts"]
                    .as_array_mut()
                    .unwrap();
                let i = counts.iter().position(|c| c.as_u64() > Some(0)).unwrap();
                counts[i] = (counts[i].as_u64().unwrap() + 1).into();
            },
            "the histogram holds",
        ),
        (
            "a mean",
            |p| {
                let m = &mut p["outputs"][1]["moments"]["mean"];
                *m = (m.as_f64().unwrap() * (1.0 + 1e-9)).into();
            },
            "checksum",
        ),
    ];
    for (k, (what, edit, says)) in edits.into_iter().enumerate() {
        let mut p: Value = serde_json::from_str(&original).unwrap();
        edit(&mut p);
        std::fs::write(
            parts[1].join("partial.json"),
            serde_json::to_string(&p).unwrap(),
        )
        .unwrap();
        // Into a new directory, and into an existing empty one: neither gets anything.
        let out = d.path().join(format!("out{k}"));
        let r = merge(d.path(), &parts, &out);
        assert_eq!(r.code, Some(2), "{what}: stderr:\n{}", r.stderr);
        let file = format!("{}", parts[1].join("partial.json").display());
        assert!(
            r.stderr.contains(&file) && r.stderr.contains(says),
            "{what}: {}",
            r.stderr
        );
        assert!(!out.exists(), "{what}: merge created {out:?}");
        std::fs::create_dir(&out).unwrap();
        let r = merge(d.path(), &parts, &out);
        assert_eq!(r.code, Some(2), "{what}: stderr:\n{}", r.stderr);
        assert!(
            snapshot(&out).is_empty(),
            "{what}: merge wrote into {out:?}"
        );
    }
    // The original file merges again (the edits were what was refused).
    std::fs::write(parts[1].join("partial.json"), &original).unwrap();
    let r = merge(d.path(), &parts, &d.path().join("merged-again"));
    assert_eq!(r.code, Some(0), "stderr:\n{}", r.stderr);
}

#[test]
fn refused_runs_write_nothing() {
    let d = tmp();
    let file = checkpointing_problem(d.path());
    // A resume of a directory that is not a run, one of a run with another budget, and a
    // run with a bad argument into a new directory.
    let empty = d.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let r = run_env(
        &os(&[&"optimize", &file, &"--resume", &empty, &"--quiet"]),
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(snapshot(&empty).is_empty(), "written into {empty:?}");
    let done = d.path().join("done");
    quick_run(&file, &done, "1");
    let before = snapshot(&done);
    let r = run_env(
        &os(&[
            &"optimize",
            &file,
            &"--resume",
            &done,
            &"--budget",
            &"4000",
            &"--quiet",
        ]),
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(snapshot(&done) == before, "nothing written on exit 2");
    let new = d.path().join("new");
    let r = run_env(
        &os(&[&"optimize", &file, &"--out", &new, &"--budget", &"0"]),
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(!new.exists());
    let r = run_env(
        &os(&[
            &"robust",
            &problem_path("thesis-robust.toml"),
            &"--shard",
            &"2/2",
            &"--out",
            &new,
        ]),
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(2), "stderr:\n{}", r.stderr);
    assert!(!new.exists());
}
