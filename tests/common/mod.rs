//! Shared helpers for the end-to-end tests: run the `mountopt` binary, write problem files
//! into temporary directories, edit the thesis example, read key paths out of messages.
//!
//! Every edit of the thesis text goes through [`replace_once`], which fails the test if the
//! pattern is not found exactly once, so a mutation can never silently leave the valid
//! thesis problem in place.

// Each test binary uses a different subset of these helpers.
#![allow(dead_code)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The thesis example as shipped in `problems/thesis.toml` (mm, kg, N/mm, kg*mm^2, deg).
pub const THESIS: &str = include_str!("../../problems/thesis.toml");

/// Absolute path of `problems/thesis.toml`.
pub fn thesis_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis.toml")
}

/// What one run of the binary produced.
#[derive(Debug)]
pub struct Output {
    /// Exit code (`None` if killed by a signal).
    pub code: Option<i32>,
    /// Standard output, UTF-8.
    pub stdout: String,
    /// Standard error, UTF-8.
    pub stderr: String,
}

/// Run `mountopt` with `args`, in `cwd` if given (else a fresh empty temporary directory,
/// so that a stray write can never land in the source tree).
pub fn mountopt<S: AsRef<std::ffi::OsStr>>(args: &[S], cwd: Option<&Path>) -> Output {
    let scratch = tempfile::tempdir().expect("temp dir");
    let dir = cwd.unwrap_or(scratch.path());
    let out = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run mountopt");
    Output {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8(out.stderr).expect("stderr is UTF-8"),
    }
}

/// Write `text` to `dir/name` and return the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write problem file");
    p
}

/// `text` with the single occurrence of `from` replaced by `to`; panics unless `from`
/// occurs exactly once.
pub fn replace_once(text: &str, from: &str, to: &str) -> String {
    let n = text.matches(from).count();
    assert_eq!(n, 1, "pattern {from:?} occurs {n} times, expected once");
    text.replacen(from, to, 1)
}

/// The names of the entries of `dir`, sorted.
pub fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    v.sort();
    v
}

/// Run `analyze FILE --json` and parse stdout; asserts exit code 0.
pub fn analyze_json(file: &Path) -> (Value, Output) {
    let out = mountopt(
        &["analyze".as_ref(), file.as_os_str(), "--json".as_ref()],
        None,
    );
    assert_eq!(
        out.code,
        Some(0),
        "analyze {} failed:\n{}",
        file.display(),
        out.stderr
    );
    let v: Value = serde_json::from_str(&out.stdout).expect("--json output parses");
    (v, out)
}

/// `modes[*].frequency_hz` of an analysis JSON.
pub fn frequencies(v: &Value) -> Vec<f64> {
    v["modes"]
        .as_array()
        .expect("modes is an array")
        .iter()
        .map(|m| {
            m["frequency_hz"]
                .as_f64()
                .expect("frequency_hz is a number")
        })
        .collect()
}

/// `warnings` of an analysis JSON.
pub fn warnings(v: &Value) -> Vec<String> {
    v["warnings"]
        .as_array()
        .expect("warnings is an array")
        .iter()
        .map(|w| w.as_str().expect("warning is a string").to_owned())
        .collect()
}

/// The lines of `stderr` that are warnings, without the `warning: ` prefix.
pub fn stderr_warnings(stderr: &str) -> Vec<String> {
    stderr
        .lines()
        .filter_map(|l| l.strip_prefix("warning: "))
        .map(str::to_owned)
        .collect()
}

/// The back-quoted tokens of a message (file names, key paths, key names), with a mount's
/// quoted name after its index removed: `` `mount[1] ("mid").stiffness` `` becomes
/// `mount[1].stiffness`, so parse-time and validation-time paths compare alike.
pub fn quoted_tokens(msg: &str) -> Vec<String> {
    msg.split('`')
        .skip(1)
        .step_by(2)
        .map(|t| {
            let mut s = t.to_owned();
            while let Some(a) = s.find(" (\"") {
                match s[a..].find("\")") {
                    Some(b) => s.replace_range(a..a + b + 2, ""),
                    None => break,
                }
            }
            s
        })
        .collect()
}

/// Assert that `msg` names the key path `path` (exactly, or followed by an array index
/// such as `[0]`).
pub fn assert_names_key(msg: &str, path: &str) {
    let tokens = quoted_tokens(msg);
    assert!(
        tokens
            .iter()
            .any(|t| t == path || t.strip_prefix(path).is_some_and(|r| r.starts_with('['))),
        "message does not name the key path `{path}` (quoted: {tokens:?}):\n{msg}"
    );
}

/// Assert that `msg` contains every one of `parts`.
pub fn assert_contains_all(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message lacks {p:?}:\n{msg}");
    }
}
