//! Mutation fuzzing of the shipped problem files through every command (issue 15).
//!
//! Each mutant is a shipped problem (`problems/*.toml`, some converted to JSON) with one to
//! three seeded edits: a line deleted or duplicated; a number replaced by 0, −1, 1e308,
//! −1e308, 1e-300, NaN, inf, a huge integer or a string; an array made one longer or
//! shorter; a key renamed; a quoted string (a unit, a mount name, a path) swapped for
//! another of the file's; the file truncated; bytes inserted (NUL, invalid UTF-8, quotes,
//! brackets); deep nesting. Mutant `i` comes from ChaCha8 seeded with `seed + i`, so any
//! failure can be replayed alone (`MOUNTOPT_FUZZ_ONLY=i`); failing mutants are also
//! saved under `target/fuzz-failures/`.
//!
//! Every mutant goes through `analyze --json --out`, through one more command in
//! turn that its sections make meaningful (`optimize --budget 200`, `robust --samples
//! 64`, `vehicle --stages`), and through `export` (Nastran for even mutants, CalculiX for
//! odd ones; `--vehicle` when it has a `[vehicle]` table), each under an address-space
//! limit (`prlimit --as`, 4 GiB) and a wall-time limit. The contract:
//! - the exit code is 0 or 2 (never 1, a signal, a timeout or an allocation abort);
//! - after exit 2 the `--out` directory does not exist or is empty, and the message (one
//!   `error:` paragraph) names the file and a key or a position;
//! - after exit 0 no output holds a non-finite number (CSV cells, TOML values, deck data
//!   lines, stdout text), every JSON output parses, and a written `best.toml` analyses
//!   with exit 0.
//!
//! Knobs (environment): `MOUNTOPT_FUZZ_MUTANTS` (default 40, for the debug binary of a
//! plain `cargo test`), `MOUNTOPT_FUZZ_SEED` (default 0), `MOUNTOPT_FUZZ_BIN` (default the
//! test's own binary; CI passes the release build with 3000 mutants), `MOUNTOPT_FUZZ_ONLY`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address-space limit of every run, bytes.
const ADDRESS_SPACE: u64 = 4 << 30;
/// Wall-time limit of one run.
const TIMEOUT: Duration = Duration::from_secs(60);

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn binary() -> PathBuf {
    std::env::var_os("MOUNTOPT_FUZZ_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_mountopt")))
}

/// A shipped problem: its name, text and top-level tables.
struct Seed {
    name: String,
    text: String,
    tables: Vec<String>,
}

fn seeds() -> Vec<Seed> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let mut out: Vec<Seed> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| {
                let text = std::fs::read_to_string(&p).unwrap();
                let v: toml::Value = toml::from_str(&text).unwrap();
                Seed {
                    name: p.file_stem().unwrap().to_string_lossy().into_owned(),
                    tables: v.as_table().unwrap().keys().cloned().collect(),
                    text,
                }
            })
        })
        .collect();
    out.sort_by(|a, b| a.name.cmp(&b.name));
    assert!(
        out.len() >= 5,
        "shipped problems not found in {}",
        dir.display()
    );
    out
}

/// Byte spans of the numbers in the value parts of `text` (after a line's first `=`,
/// outside quotes and comments).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut line_start = 0;
    for line in text.split_inclusive('\n') {
        let lb = line.as_bytes();
        if let Some(eq) = line.find('=') {
            let mut i = eq + 1;
            let mut quoted = false;
            while i < lb.len() {
                let c = lb[i];
                if c == b'"' {
                    quoted = !quoted;
                } else if !quoted && c == b'#' {
                    break;
                } else if !quoted
                    && (c.is_ascii_digit() || c == b'-' || c == b'+')
                    && (i == 0 || !(lb[i - 1].is_ascii_alphanumeric() || lb[i - 1] == b'_'))
                {
                    let s = i;
                    i += 1;
                    while i < lb.len()
                        && (lb[i].is_ascii_digit()
                            || matches!(lb[i], b'.' | b'e' | b'E' | b'_')
                            || (matches!(lb[i], b'-' | b'+') && matches!(lb[i - 1], b'e' | b'E')))
                    {
                        i += 1;
                    }
                    if b[line_start + s..line_start + i]
                        .iter()
                        .any(u8::is_ascii_digit)
                    {
                        spans.push((line_start + s, line_start + i));
                    }
                    continue;
                }
                i += 1;
            }
        }
        line_start += line.len();
    }
    spans
}

/// Byte spans of the quoted strings in value parts.
fn string_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        if let Some(eq) = line.find('=') {
            let value = &line[eq..];
            let value = value.split('#').next().unwrap_or("");
            let mut it = value.match_indices('"').map(|(i, _)| i);
            while let (Some(a), Some(b)) = (it.next(), it.next()) {
                spans.push((start + eq + a, start + eq + b + 1));
            }
        }
        start += line.len();
    }
    spans
}

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "18446744073709551616",
    "123456789012",
    "\"junk\"",
    "[]",
    "1.5",
];

const INSERTS: &[&[u8]] = &[
    b"\0",
    b"\xff\xfe",
    b"\xc3",
    b"\"",
    b"[",
    b"]]",
    b"{",
    b"=",
    b"\n[[mount]]\n",
    b"\n[optimize.solver]\npolish = 1000000000\n",
    b"\n[optimize.solver]\nparticles = 1000000000\n",
    b"\n[optimize.solver]\ncheckpoint_seconds = 1e20\n",
];

/// One edit of `text`; returns its description.
fn mutate(text: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let s = String::from_utf8_lossy(text).into_owned();
    let lines: Vec<&str> = s.split_inclusive('\n').collect();
    match rng.random_range(0..11) {
        10 => {
            // A plausible change (a number scaled by 0.5–2): mutants that reach the physics.
            let spans = number_spans(&s);
            if spans.is_empty() {
                return "no number".into();
            }
            let (a, b) = spans[rng.random_range(0..spans.len())];
            let Ok(x) = s[a..b].replace('_', "").parse::<f64>() else {
                return "number not parsed".into();
            };
            let is_int = !s[a..b].contains(['.', 'e', 'E']);
            let y = x * rng.random_range(0.5..2.0);
            let to = if is_int {
                format!("{}", y.round() as i64)
            } else {
                format!("{y}")
            };
            let desc = format!("number {:?} -> {to}", &s[a..b]);
            text.splice(a..b, to.bytes());
            desc
        }
        0 | 1 => {
            let spans = number_spans(&s);
            if spans.is_empty() {
                return "no number".into();
            }
            let (a, b) = spans[rng.random_range(0..spans.len())];
            let to = NUMBERS[rng.random_range(0..NUMBERS.len())];
            let desc = format!("number {:?} -> {to}", &s[a..b]);
            text.splice(a..b, to.bytes());
            desc
        }
        2 => {
            let i = rng.random_range(0..lines.len());
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            let desc = format!("delete line {}: {}", i + 1, out[i].trim_end());
            out.remove(i);
            *text = out.concat().into_bytes();
            desc
        }
        3 => {
            let i = rng.random_range(0..lines.len());
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            let desc = format!("duplicate line {}: {}", i + 1, out[i].trim_end());
            out.insert(i, out[i].clone());
            *text = out.concat().into_bytes();
            desc
        }
        4 => {
            // An array one longer or one shorter.
            let arrays: Vec<usize> = lines
                .iter()
                .enumerate()
                .filter(|(_, l)| l.contains("= [") && l.contains(']'))
                .map(|(i, _)| i)
                .collect();
            if arrays.is_empty() {
                return "no array".into();
            }
            let i = arrays[rng.random_range(0..arrays.len())];
            let l = lines[i];
            let close = l.find(']').unwrap();
            let new = if rng.random_bool(0.5) {
                let extra = ["7", "\"junk\"", "0", "1e308"][rng.random_range(0..4)];
                format!("{}, {extra}{}", &l[..close], &l[close..])
            } else {
                match l[..close].rfind(',') {
                    Some(c) => format!("{}{}", &l[..c], &l[close..]),
                    None => format!("{}{}", &l[..l.find('[').unwrap() + 1], &l[close..]),
                }
            };
            let desc = format!("array line {}: {}", i + 1, new.trim_end());
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            out[i] = new;
            *text = out.concat().into_bytes();
            desc
        }
        5 => {
            // Rename a key.
            let keyed: Vec<usize> = lines
                .iter()
                .enumerate()
                .filter(|(_, l)| {
                    let t = l.trim_start();
                    t.contains('=') && !t.starts_with('#') && !t.starts_with('[')
                })
                .map(|(i, _)| i)
                .collect();
            if keyed.is_empty() {
                return "no key".into();
            }
            let i = keyed[rng.random_range(0..keyed.len())];
            let l = lines[i];
            let eq = l.find('=').unwrap();
            let key = l[..eq].trim();
            let new = format!("{key}x {}", &l[eq..]);
            let desc = format!("rename key line {}: {key}", i + 1);
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            out[i] = new;
            *text = out.concat().into_bytes();
            desc
        }
        6 => {
            // Swap a quoted string for another of the file's.
            let spans = string_spans(&s);
            if spans.len() < 2 {
                return "no strings".into();
            }
            let (a, b) = spans[rng.random_range(0..spans.len())];
            let (c, d) = spans[rng.random_range(0..spans.len())];
            let to = s[c..d].to_string();
            let desc = format!("string {} -> {to}", &s[a..b]);
            text.splice(a..b, to.bytes());
            desc
        }
        7 => {
            let at = rng.random_range(0..text.len());
            text.truncate(at);
            format!("truncate at byte {at}")
        }
        8 => {
            let at = rng.random_range(0..=text.len());
            let ins = INSERTS[rng.random_range(0..INSERTS.len())];
            text.splice(at..at, ins.iter().copied());
            format!("insert {:?} at byte {at}", String::from_utf8_lossy(ins))
        }
        _ => {
            let depth = [64, 1000, 100_000][rng.random_range(0..3)];
            let nest = format!("\nzz = {}{}\n", "[".repeat(depth), "]".repeat(depth));
            text.extend_from_slice(nest.as_bytes());
            format!("nesting depth {depth}")
        }
    }
}

/// The problem as JSON (the same structure), when it converts.
fn as_json(text: &str) -> Option<String> {
    let v: toml::Value = toml::from_str(text).ok()?;
    serde_json::to_string_pretty(&v).ok()
}

struct Mutant {
    index: u64,
    seed: String,
    tables: Vec<String>,
    json: bool,
    bytes: Vec<u8>,
    edits: Vec<String>,
}

fn make_mutant(seeds: &[Seed], root_seed: u64, index: u64) -> Mutant {
    let mut rng = ChaCha8Rng::seed_from_u64(root_seed.wrapping_add(index));
    let seed = &seeds[rng.random_range(0..seeds.len())];
    let json = rng.random_bool(0.2);
    let base = if json {
        as_json(&seed.text).expect("shipped problems convert to JSON")
    } else {
        seed.text.clone()
    };
    let mut bytes = base.into_bytes();
    let n = [1, 1, 1, 2, 2, 3][rng.random_range(0..6)];
    let edits = (0..n).map(|_| mutate(&mut bytes, &mut rng)).collect();
    Mutant {
        index,
        seed: seed.name.clone(),
        tables: seed.tables.clone(),
        json,
        bytes,
        edits,
    }
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    timed_out: bool,
}

fn run(args: &[&std::ffi::OsStr], cwd: &Path) -> Run {
    let mut cmd = Command::new("prlimit");
    cmd.arg(format!("--as={ADDRESS_SPACE}"))
        .arg("--")
        .arg(binary())
        .args(args)
        .current_dir(cwd)
        .env("RAYON_NUM_THREADS", "1")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = cmd
        .spawn()
        .expect("spawn prlimit (util-linux) and mountopt");
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let out_t = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut so, &mut v).ok();
        v
    });
    let err_t = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut se, &mut v).ok();
        v
    });
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            timed_out = true;
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    Run {
        code: status.code(),
        stdout: String::from_utf8_lossy(&out_t.join().unwrap()).into_owned(),
        stderr: String::from_utf8_lossy(&err_t.join().unwrap()).into_owned(),
        timed_out,
    }
}

/// Whether `text` holds a word that is a rendering of a non-finite number.
fn non_finite_word(text: &str) -> Option<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '.'))
        .find(|w| {
            matches!(
                w.to_ascii_lowercase().as_str(),
                "nan" | "inf" | "-inf" | "infinity" | "-infinity"
            )
        })
        .map(str::to_string)
}

/// Problems with the outputs of a successful run in `out`.
fn check_outputs(out: &Path, cwd: &Path) -> Vec<String> {
    let mut bad = Vec::new();
    let Ok(entries) = std::fs::read_dir(out) else {
        return bad;
    };
    for e in entries {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let Ok(bytes) = std::fs::read(&p) else {
            continue;
        };
        let text = String::from_utf8_lossy(&bytes);
        if name.ends_with(".csv") {
            for (row, line) in text.lines().enumerate().skip(1) {
                if let Some(cell) = line
                    .split(',')
                    .find(|c| matches!(c.trim(), "NaN" | "inf" | "-inf"))
                {
                    bad.push(format!("{name} row {row}: cell {cell}"));
                    break;
                }
            }
        } else if name.ends_with(".bdf") || name.ends_with(".inp") {
            // Data lines only: comments, the title and the heading echo the problem's name.
            let mut heading = false;
            for line in text.lines() {
                let skip = heading || line.starts_with('$') || line.starts_with("**");
                heading = line.starts_with("*HEADING");
                if skip || line.starts_with("TITLE") {
                    continue;
                }
                if let Some(w) = non_finite_word(line) {
                    bad.push(format!("{name}: non-finite `{w}` in {line:?}"));
                    break;
                }
            }
        } else if name.ends_with(".json") {
            if serde_json::from_slice::<serde_json::Value>(&bytes).is_err() {
                bad.push(format!("{name} does not parse as JSON"));
            }
        } else if name.ends_with(".toml") {
            match toml::from_str::<toml::Value>(&text) {
                Err(e) => bad.push(format!("{name} does not parse: {e}")),
                Ok(v) => {
                    if let Some(w) = non_finite_toml(&v) {
                        bad.push(format!("{name}: non-finite {w}"));
                    }
                }
            }
            if name == "best.toml" {
                let r = run(&["analyze".as_ref(), p.as_os_str()], cwd);
                if r.code != Some(0) {
                    bad.push(format!(
                        "best.toml does not analyse (exit {:?}): {}",
                        r.code,
                        r.stderr.trim()
                    ));
                }
            }
        }
    }
    bad
}

fn non_finite_toml(v: &toml::Value) -> Option<String> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some(x.to_string()),
        toml::Value::Array(a) => a.iter().find_map(non_finite_toml),
        toml::Value::Table(t) => t.values().find_map(non_finite_toml),
        _ => None,
    }
}

/// Whether an error message locates the fault: a key in backquotes besides the file's, a
/// dotted key path (`vehicle.corner[3].spring_rate`), a table (`[vehicle]`,
/// `[[vehicle.attachment]]`), an entry by its name (`node "L_z-2.00"`), or a position in
/// the text (line, column, byte).
fn names_a_key_or_position(msg: &str) -> bool {
    if msg.matches('`').count() >= 4 {
        return true;
    }
    if ["line ", "column ", "byte "]
        .iter()
        .any(|w| msg.contains(w))
    {
        return true;
    }
    let entry = [
        "node \"",
        "member \"",
        "mount \"",
        "corner \"",
        "part \"",
        "name \"",
    ];
    if entry.iter().any(|w| msg.contains(w)) {
        return true;
    }
    msg.split(|c: char| c.is_whitespace() || matches!(c, ':' | ',' | '(' | ')' | '='))
        .any(|tok| {
            let t = tok.trim_matches(|c| c == '[' || c == ']' || c == '`');
            if t.contains('/') || t.ends_with(".toml") || t.ends_with(".json") {
                return false;
            }
            let parts: Vec<&str> = t.split('.').collect();
            let ident = |p: &str| {
                let p = p.split('[').next().unwrap_or("");
                !p.is_empty() && p.chars().all(|c| c.is_ascii_lowercase() || c == '_')
            };
            (parts.len() >= 2 && parts.iter().all(|p| ident(p)))
                || (tok.starts_with('[') && tok.ends_with(']') && ident(t))
        })
}

/// The contract for one run; the failures found.
fn judge(r: &Run, file: &Path, out: &Path, cwd: &Path) -> Vec<String> {
    let mut bad = Vec::new();
    if r.timed_out {
        bad.push(format!("did not finish within {} s", TIMEOUT.as_secs()));
        return bad;
    }
    match r.code {
        Some(0) => {
            if let Some(w) = non_finite_word(&r.stdout) {
                bad.push(format!("stdout holds a non-finite number `{w}`"));
            }
            bad.extend(check_outputs(out, cwd));
        }
        Some(2) => {
            if std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_some()) {
                bad.push("exit 2 but --out holds files".into());
            }
            // The error paragraph, without the warnings before it.
            let msg = r.stderr.trim();
            let msg = msg.find("error:").map_or(msg, |i| &msg[i..]);
            let file_named = msg.contains(&file.display().to_string())
                || msg.contains(&*file.file_name().unwrap().to_string_lossy());
            let located = names_a_key_or_position(msg);
            if !file_named || !located {
                bad.push(format!(
                    "exit 2 message names {}{}: {msg}",
                    if file_named {
                        "the file"
                    } else {
                        "not the file"
                    },
                    if located {
                        ""
                    } else {
                        ", and no key or position"
                    }
                ));
            }
        }
        code => bad.push(format!(
            "exit {code:?} (only 0 or 2 allowed): {}",
            r.stderr.trim().chars().take(400).collect::<String>()
        )),
    }
    bad
}

/// The second command of mutant `i` (besides `analyze`), in turn among those its seed's
/// sections make meaningful.
fn second_command(tables: &[String], i: u64) -> Option<&'static str> {
    let mut cmds = Vec::new();
    for (section, cmd) in [
        ("optimize", "optimize"),
        ("tolerance", "robust"),
        ("vehicle", "vehicle"),
        ("excitation", "response"),
    ] {
        if tables.iter().any(|t| t == section) {
            cmds.push(cmd);
        }
    }
    (!cmds.is_empty()).then(|| cmds[(i as usize / 2) % cmds.len()])
}

fn args_of(cmd: &str, file: &Path, out: &Path) -> Vec<std::ffi::OsString> {
    let mut a: Vec<std::ffi::OsString> = vec![cmd.into(), file.into()];
    match cmd {
        "analyze" => a.push("--json".into()),
        "optimize" => a.extend(["--budget", "200", "--seed", "1", "--quiet"].map(Into::into)),
        "robust" => a.extend(["--samples", "64", "--quiet"].map(Into::into)),
        "vehicle" => a.push("--stages".into()),
        "response" => {}
        "export-nastran"
        | "export-calculix"
        | "export-nastran-vehicle"
        | "export-calculix-vehicle" => {
            a[0] = "export".into();
            let format = if cmd.contains("nastran") {
                "nastran"
            } else {
                "calculix"
            };
            a.extend(["--format", format].map(Into::into));
            if cmd.ends_with("-vehicle") {
                a.push("--vehicle".into());
            }
        }
        _ => unreachable!(),
    }
    a.push("--out".into());
    a.push(out.into());
    a
}

/// Failures of mutant `m`, run in a fresh directory under `root`.
fn fuzz_one(
    m: &Mutant,
    root: &Path,
    catalogue: &Path,
) -> (Vec<String>, Vec<(&'static str, Option<i32>)>) {
    let dir = root.join(format!("m{}", m.index));
    std::fs::create_dir_all(&dir).unwrap();
    // Catalogue paths are relative to the problem file.
    std::os::unix::fs::symlink(catalogue, dir.join("catalogue")).unwrap();
    let file = dir.join(if m.json {
        "problem.json"
    } else {
        "problem.toml"
    });
    std::fs::write(&file, &m.bytes).unwrap();
    let mut cmds = vec!["analyze"];
    cmds.extend(second_command(&m.tables, m.index));
    let vehicle = m.tables.iter().any(|t| t == "vehicle");
    cmds.push(match (m.index.is_multiple_of(2), vehicle) {
        (true, false) => "export-nastran",
        (false, false) => "export-calculix",
        (true, true) => "export-nastran-vehicle",
        (false, true) => "export-calculix-vehicle",
    });
    let mut failures = Vec::new();
    let mut codes = Vec::new();
    for cmd in cmds {
        let out = dir.join(format!("out-{cmd}"));
        let args = args_of(cmd, &file, &out);
        let argv: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        let r = run(&argv, &dir);
        for f in judge(&r, &file, &out, &dir) {
            failures.push(format!("{cmd}: {f}"));
        }
        codes.push((cmd, r.code));
    }
    let _ = std::fs::remove_dir_all(&dir);
    (failures, codes)
}

#[test]
fn mutants_of_every_shipped_problem_keep_the_contract() {
    let n = env_u64("MOUNTOPT_FUZZ_MUTANTS", 40);
    let root_seed = env_u64("MOUNTOPT_FUZZ_SEED", 0);
    let only = std::env::var("MOUNTOPT_FUZZ_ONLY")
        .ok()
        .and_then(|v| v.parse::<u64>().ok());
    let seeds = seeds();
    let catalogue = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/catalogue");
    let tmp = tempfile::tempdir().unwrap();
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
    let indices: Vec<u64> = match only {
        Some(i) => vec![i],
        None => (0..n).collect(),
    };
    let start = Instant::now();
    type Outcome = (u64, Vec<String>, String, Vec<(&'static str, Option<i32>)>);
    let results: Vec<Outcome> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let (indices, seeds, tmp, catalogue) = (&indices, &seeds, tmp.path(), &catalogue);
                s.spawn(move || {
                    let mut out = Vec::new();
                    for &i in indices.iter().skip(w).step_by(workers) {
                        let m = make_mutant(seeds, root_seed, i);
                        let (f, codes) = fuzz_one(&m, tmp, catalogue);
                        if !f.is_empty() {
                            let failures_dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
                                .join("..")
                                .join("fuzz-failures");
                            let _ = std::fs::create_dir_all(&failures_dir);
                            let ext = if m.json { "json" } else { "toml" };
                            let _ = std::fs::write(
                                failures_dir.join(format!("mutant-{i}.{ext}")),
                                &m.bytes,
                            );
                        }
                        let what = format!(
                            "{}{} [{}]",
                            m.seed,
                            if m.json { " (JSON)" } else { "" },
                            m.edits.join("; ")
                        );
                        out.push((i, f, what, codes));
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let failed: Vec<_> = results
        .iter()
        .filter(|(_, f, _, _)| !f.is_empty())
        .collect();
    let mut tally = std::collections::BTreeMap::<(&str, Option<i32>), usize>::new();
    for (_, _, _, codes) in &results {
        for &c in codes {
            *tally.entry(c).or_default() += 1;
        }
    }
    eprintln!(
        "fuzz: {} mutants (seed {root_seed}) in {:.1} s, {} failed; exit codes {tally:?}",
        results.len(),
        start.elapsed().as_secs_f64(),
        failed.len()
    );
    // A fuzzer whose every mutant is rejected tests nothing past the parser: enough of
    // them must get through to the physics and the writers.
    if only.is_none() && n >= 40 {
        let count = |cmd: &str, code: i32| tally.get(&(cmd, Some(code))).copied().unwrap_or(0);
        let analyzed = count("analyze", 0) + count("analyze", 2);
        assert!(
            count("analyze", 0) * 10 >= analyzed,
            "under a tenth of the mutants analyse (exit codes {tally:?}): the mutator or the binary is broken"
        );
    }
    if !failed.is_empty() {
        let mut report = String::new();
        for (i, f, what, _) in failed.iter().take(25) {
            report.push_str(&format!("mutant {i}: {what}\n"));
            for line in f {
                report.push_str(&format!("    {line}\n"));
            }
        }
        panic!(
            "{} of {} mutants broke the contract (replay one with MOUNTOPT_FUZZ_ONLY=i; files in target/fuzz-failures):\n{report}",
            failed.len(),
            results.len()
        );
    }
}

#[test]
fn the_shipped_problems_unmutated_keep_the_contract_and_exit_0() {
    let seeds = seeds();
    let catalogue = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/catalogue");
    let tmp = tempfile::tempdir().unwrap();
    for (k, seed) in seeds.iter().enumerate() {
        for i in 0..3 {
            let m = Mutant {
                index: (k * 3 + i) as u64,
                seed: seed.name.clone(),
                tables: seed.tables.clone(),
                json: false,
                bytes: seed.text.clone().into_bytes(),
                edits: Vec::new(),
            };
            let (failures, codes) = fuzz_one(&m, tmp.path(), &catalogue);
            assert!(failures.is_empty(), "{}: {failures:?}", seed.name);
            assert!(
                codes.iter().all(|&(_, c)| c == Some(0)),
                "{}: {codes:?}",
                seed.name
            );
        }
    }
}

#[test]
fn the_mutator_is_deterministic_and_edits_the_text() {
    let seeds = seeds();
    for i in 0..50 {
        let a = make_mutant(&seeds, 7, i);
        let b = make_mutant(&seeds, 7, i);
        assert_eq!(a.bytes, b.bytes, "mutant {i}");
        assert_eq!(a.edits, b.edits);
    }
    let spans = number_spans("a = [1, -2.5e3, 4]  # 9\nname = \"x1\"\nb = 1_000\n");
    let text = "a = [1, -2.5e3, 4]  # 9\nname = \"x1\"\nb = 1_000\n";
    let found: Vec<&str> = spans.iter().map(|&(a, b)| &text[a..b]).collect();
    assert_eq!(found, ["1", "-2.5e3", "4", "1_000"]);
}

#[test]
fn the_message_check_knows_a_located_error_from_an_unlocated_one() {
    for located in [
        "error: problem file `p.toml`: `mount[2].stiffness`: expected 3 numbers",
        "error: problem file `p.toml`: vehicle.corner[3].spring_rate = -1 is invalid",
        "error: problem file `p.toml`: TOML syntax error at line 3, column 7: expected `]`",
        "error: problem file `p.toml`: vehicle frame: node \"L_z-2.00\" has a non-finite position",
        "error: p.toml: the problem file has no [vehicle] section",
    ] {
        assert!(names_a_key_or_position(located), "{located}");
    }
    for unlocated in [
        "error: cannot read problem file `p.toml`: stream did not contain valid UTF-8",
        "error: the pilot produced no finite value",
        "error: p.toml: untagged enum OneOrThree",
    ] {
        assert!(!names_a_key_or_position(unlocated), "{unlocated}");
    }
}
