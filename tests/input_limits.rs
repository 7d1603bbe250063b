//! End-to-end tests of the input bounds (issue 15, input side): physically absurd
//! magnitudes, sizes that would take unbounded memory or time, values that used to
//! panic, arrays longer than their shape, exit codes and messages.
//!
//! Contract for every rejected input ([`reject_cmd`]), for each command that reads the
//! file: exit code 2, nothing on stdout, one paragraph on stderr (one `error:` line)
//! naming the file and the key path, and nothing written to `--out DIR`.
//! Each case is a shipped example with one defect put in by [`replace_once`].

mod common;

use common::*;
use std::path::Path;
use std::process::Command;

const STIFFNESS: &str = include_str!("../problems/thesis-stiffness.toml");
const VEHICLE: &str = include_str!("../problems/vehicle.toml");
const ROBUST_OPT: &str = include_str!("../problems/thesis-robust-opt.toml");
const ROBUST: &str = include_str!("../problems/thesis-robust.toml");
const CATALOGUE: &str = include_str!("../problems/thesis-catalogue.toml");

/// The first `[[optimize.mount]]`'s bounds in `STIFFNESS` (the pattern occurs once).
const FIRST: &str = "stiffness = { factor = [0.3, 3.0] }\n\n[[optimize.mount]]\nname = \"mid\"";
/// The front-left corner of `VEHICLE`.
const FL: &str = "name = \"FL\"\nnode = \"L_z-0.50\"\ndirection = \"y\"\nspring_rate = 25\nunsprung_mass = 12\ntyre_rate = 200\n";

/// `FIRST` with `to` for its bounds.
fn first(to: &str) -> String {
    replace_once(
        STIFFNESS,
        FIRST,
        &format!("{to}\n\n[[optimize.mount]]\nname = \"mid\""),
    )
}

/// `FL` with `key = value` replacing its line.
fn fl(from: &str, to: &str) -> String {
    replace_once(VEHICLE, FL, &replace_once(FL, from, to))
}

/// The arguments of `command` on `file` with `--out out`.
fn args(command: &str, file: &Path, out: &Path) -> Vec<std::ffi::OsString> {
    let mut a: Vec<std::ffi::OsString> = vec![command.into(), file.into()];
    match command {
        "optimize" => a.extend(["--budget".into(), "2000".into(), "--quiet".into()]),
        "robust" => a.extend(["--samples".into(), "200".into(), "--quiet".into()]),
        _ => {}
    }
    a.extend(["--out".into(), out.into()]);
    a
}

/// Check the rejection contract for `command` on `dir/file` (stderr returned).
fn check_rejected(command: &str, dir: &Path, file: &Path, env: &[(&str, &str)]) -> String {
    let out_dir = dir.join(format!("out_{command}"));
    let o = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(args(command, file, &out_dir))
        .envs(env.iter().copied())
        .current_dir(dir)
        .output()
        .expect("run mountopt");
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        o.status.code(),
        Some(2),
        "`{command}` on {}: expected exit code 2; stderr:\n{stderr}",
        file.display()
    );
    assert!(o.stdout.is_empty(), "nothing on stdout on error");
    let msg = stderr.trim_end();
    let errors: Vec<&str> = msg.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "one error, stated once:\n{msg}");
    assert!(!msg.contains("\n\n"), "one paragraph expected:\n{msg}");
    assert!(!msg.contains("panicked"), "a panic:\n{msg}");
    assert!(
        errors[0].contains(&format!("`{}`", file.display())),
        "the message does not name the file {}:\n{msg}",
        file.display()
    );
    assert!(!out_dir.exists(), "--out DIR was created on bad input");
    errors[0].to_string()
}

/// Write `text` as `dir/name` and check that every command in `commands` rejects it
/// naming `key`; returns the first command's error line.
fn reject_cmd(commands: &[&str], name: &str, text: &str, key: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), name, text);
    let mut first = None;
    for c in commands {
        let msg = check_rejected(c, dir.path(), &file, &[]);
        assert_names_key(&msg, key);
        first.get_or_insert(msg);
    }
    first.unwrap()
}

// ------------------------------------------------------- 1. physically absurd magnitudes

#[test]
fn absurd_magnitudes_are_errors_with_the_key() {
    let t = THESIS;
    let cases: &[(&str, &str, &str, &str)] = &[
        // (base, from, to, key)
        (
            t,
            "stiffness = [150, 700, 150]",
            "stiffness = [150, 1e306, 150]",
            "mount[0].stiffness",
        ),
        (
            t,
            "stiffness = [150, 700, 150]",
            "stiffness = [150, 2e9, 150]",
            "mount[0].stiffness",
        ),
        (
            t,
            "position = [-50, 275, -1420]",
            "position = [-50, 275, 1e200]",
            "mount[0].position",
        ),
        (
            t,
            "position = [-50, 275, -1420]",
            "position = [-50, 275, 2e6]",
            "mount[0].position",
        ),
        (t, "mass = 150", "mass = 1e300", "powertrain.mass"),
        (t, "mass = 150", "mass = 1e-12", "powertrain.mass"),
        (
            t,
            "cg = [-45, 450, -1650]",
            "cg = [-45, 450, -1e300]",
            "powertrain.cg",
        ),
        (t, "xx = 4.0e7", "xx = 4.0e300", "powertrain.inertia"),
        (
            t,
            "idle_rpm = 1000",
            "idle_rpm = 1000\n[criteria]\ngravity = 1e300",
            "criteria.gravity",
        ),
        (
            t,
            "idle_rpm = 1000",
            "idle_rpm = 1000\nmax_torque = 1e300",
            "engine.max_torque",
        ),
        (
            t,
            "idle_rpm = 1000",
            "idle_rpm = 1000\nmax_torque = 300\ngear_ratio = 1e300",
            "engine.gear_ratio",
        ),
        (t, "idle_rpm = 1000", "idle_rpm = 1e300", "engine.idle_rpm"),
        (
            t,
            "euler_zxz = [0, -20, 0]",
            "euler_zxz = [0, -1e300, 0]",
            "mount[0].orientation.euler_zxz",
        ),
        // the design space: an optimized design cannot leave the bounds
        // the tolerances: a sampled design cannot be non-finite
        (
            ROBUST,
            "sigma_percent = 5",
            "sigma = 1e300",
            "tolerance.mount[0].stiffness.sigma",
        ),
        (
            ROBUST,
            "sigma_percent = 5",
            "sigma_percent = 1e6",
            "tolerance.mount[0].stiffness.sigma_percent",
        ),
        // the vehicle
        (
            VEHICLE,
            "youngs_modulus_gpa = 200",
            "youngs_modulus_gpa = 1e300",
            "vehicle.material.youngs_modulus_gpa",
        ),
        (
            VEHICLE,
            "density_kg_m3 = 7850",
            "density_kg_m3 = 1e300",
            "vehicle.material.density_kg_m3",
        ),
        (
            VEHICLE,
            "rigid_factor = 1e4",
            "rigid_factor = 1e300",
            "vehicle.rigid_factor",
        ),
        (
            VEHICLE,
            "height = 100\n",
            "height = 1e200\n",
            "vehicle.section",
        ),
    ];
    let mut texts: Vec<(String, &str)> = cases
        .iter()
        .map(|(base, from, to, key)| (replace_once(base, from, to), *key))
        .collect();
    // the design space: an optimized design cannot leave the bounds
    let space = [
        (
            "stiffness = { min = 1, max = 1.7e308 }",
            "optimize.mount[0].stiffness",
        ),
        (
            "stiffness = { factor = [0.3, 1e300] }",
            "optimize.mount[0].stiffness",
        ),
        (
            "stiffness = { min = 1e-300, max = 100 }",
            "optimize.mount[0].stiffness",
        ),
        (
            "stiffness = { factor = [0.3, 3.0] }\nposition = { delta = 1e300 }",
            "optimize.mount[0].position",
        ),
        (
            "stiffness = { factor = [0.3, 3.0] }\nangles = { delta = 1e300 }",
            "optimize.mount[0].angles",
        ),
    ];
    texts.extend(space.iter().map(|(to, key)| (first(to), *key)));
    // the vehicle's corners
    texts.push((
        fl("spring_rate = 25", "spring_rate = 1e306"),
        "vehicle.corner[0].spring_rate",
    ));
    texts.push((
        fl("tyre_rate = 200", "tyre_rate = 1e306"),
        "vehicle.corner[0].tyre_rate",
    ));
    texts.push((
        fl("unsprung_mass = 12", "unsprung_mass = 1e300"),
        "vehicle.corner[0].unsprung_mass",
    ));
    for (text, key) in &texts {
        let msg = reject_cmd(&["analyze"], "p.toml", text, key);
        assert!(msg.contains("limit") || msg.contains("range"), "{msg}");
    }
}

#[test]
fn values_at_the_bounds_give_finite_results() {
    // 10⁹ N/mm = 10¹² N/m (the rate limit), a mount 900 m out (inside the 1 km limit).
    for (from, to) in [
        ("stiffness = [150, 700, 150]", "stiffness = [150, 1e9, 150]"),
        (
            "position = [-50, 275, -1420]",
            "position = [-50, 275, -9e5]",
        ),
        ("mass = 150", "mass = 1e6"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let p = write(dir.path(), "p.toml", &replace_once(THESIS, from, to));
        let (json, out) = analyze_json(&p);
        assert_eq!(out.code, Some(0), "{to}: {}", out.stderr);
        let text = json.to_string();
        assert!(!text.contains("null"), "{to}: a non-finite result:\n{text}");
    }
}

// ------------------------------------------------------- 2. bounded memory and time

#[test]
fn sizes_from_input_are_bounded() {
    let cases: &[(&[&str], &str, &str, &str, &str)] = &[
        (
            &["vehicle", "analyze"],
            VEHICLE,
            "max_element_length = 100 ",
            "max_element_length = 1 ",
            "vehicle.max_element_length",
        ),
        (
            &["vehicle"],
            VEHICLE,
            "position = [400, 200, -200]",
            "position = [400, 200, 12345678901]",
            "vehicle.node[0].position",
        ),
        (
            &["optimize", "analyze"],
            STIFFNESS,
            "[optimize.objective]",
            "[optimize.solver]\npolish = 1000000000\n[optimize.objective]",
            "optimize.solver.polish",
        ),
        (
            &["optimize"],
            STIFFNESS,
            "[optimize.objective]",
            "[optimize.solver]\nparticles = 1000000000\n[optimize.objective]",
            "optimize.solver.particles",
        ),
        (
            &["optimize"],
            STIFFNESS,
            "[optimize.objective]",
            "[optimize.solver]\nrestarts = 1000000000000\n[optimize.objective]",
            "optimize.solver.restarts",
        ),
        (
            &["optimize"],
            ROBUST_OPT,
            "samples = 32",
            "samples = 1000000000",
            "optimize.robust.samples",
        ),
        (
            &["vehicle"],
            VEHICLE,
            "points = 991",
            "points = 1000000000",
            "vehicle.transmissibility.points",
        ),
    ];
    for (commands, base, from, to, key) in cases {
        let msg = reject_cmd(commands, "p.toml", &replace_once(base, from, to), key);
        assert!(msg.contains("at most") || msg.contains("limit"), "{msg}");
    }
}

#[test]
fn the_mesh_limit_is_stated_with_the_way_to_raise_it() {
    let text = replace_once(
        VEHICLE,
        "max_element_length = 100 ",
        "max_element_length = 1e-300 ",
    );
    let msg = reject_cmd(&["vehicle"], "p.toml", &text, "vehicle.max_element_length");
    assert_contains_all(&msg, &["1000", "larger `vehicle.max_element_length`"]);
}

#[test]
fn input_files_are_read_with_a_bound() {
    let dir = tempfile::tempdir().unwrap();
    // A problem file over the limit set by the environment, and the default limit.
    let file = write(dir.path(), "p.toml", THESIS);
    let env = [("MOUNTOPT_MAX_INPUT_BYTES", "1000")];
    let msg = check_rejected("analyze", dir.path(), &file, &env);
    assert_contains_all(&msg, &["1000 bytes", "MOUNTOPT_MAX_INPUT_BYTES"]);
    let padded = format!("{THESIS}\n{}", "# padding\n".repeat(500_000));
    let big = write(dir.path(), "big.toml", &padded);
    let msg = check_rejected("analyze", dir.path(), &big, &[]);
    assert_contains_all(&msg, &["4194304 bytes", "MOUNTOPT_MAX_INPUT_BYTES"]);
    let ok = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .args(["analyze".as_ref(), big.as_os_str()])
        .env("MOUNTOPT_MAX_INPUT_BYTES", "10000000")
        .output()
        .unwrap();
    assert_eq!(ok.status.code(), Some(0), "a raised limit reads the file");
    let msg = check_rejected(
        "analyze",
        dir.path(),
        &file,
        &[("MOUNTOPT_MAX_INPUT_BYTES", "lots")],
    );
    assert_contains_all(&msg, &["MOUNTOPT_MAX_INPUT_BYTES", "lots"]);

    // An endless catalogue, and one with too many parts.
    let endless = replace_once(
        CATALOGUE,
        "catalogue/rear-mounts.csv\"   #",
        "/dev/zero\"   #",
    );
    let msg = reject_cmd(
        &["analyze", "optimize"],
        "c.toml",
        &endless,
        "optimize.mount[2].catalogue",
    );
    assert_contains_all(&msg, &["/dev/zero", "MOUNTOPT_MAX_INPUT_BYTES"]);
    let mut csv = String::from("part,ku,kv,kw\n");
    for i in 0..100_001 {
        csv.push_str(&format!("p{i},50,300,50\n"));
    }
    let cat = tempfile::tempdir().unwrap();
    write(cat.path(), "many.csv", &csv);
    let text = replace_once(
        CATALOGUE,
        "catalogue/rear-mounts.csv\"   #",
        &format!("{}/many.csv\"   #", cat.path().display()),
    );
    let msg = reject_cmd(&["analyze"], "c.toml", &text, "optimize.mount[2].catalogue");
    assert_contains_all(&msg, &["more than 100000 parts"]);
}

// ------------------------------------------------------- 3. values that used to panic

#[test]
fn values_that_used_to_panic_are_rejected() {
    let cases: &[(&[&str], &str, &str, &str, &str)] = &[
        (
            &["optimize", "analyze"],
            STIFFNESS,
            "[optimize.objective]",
            "[optimize.solver]\ncheckpoint_seconds = 1e20\n[optimize.objective]",
            "optimize.solver.checkpoint_seconds",
        ),
        (
            &["optimize"],
            STIFFNESS,
            "[optimize.objective]",
            "[optimize.solver]\npolish = 9223372036854775807\n[optimize.objective]",
            "optimize.solver.polish",
        ),
        (
            &["vehicle", "analyze"],
            VEHICLE,
            "mass = 150",
            "mass = 1e-12",
            "powertrain.mass",
        ),
    ];
    for (commands, base, from, to, key) in cases {
        reject_cmd(commands, "p.toml", &replace_once(base, from, to), key);
    }
}

// ------------------------------------------------------- 4. exact array shapes

#[test]
fn fixed_size_arrays_are_exactly_their_size_in_toml() {
    let t = THESIS;
    let cases: &[(&str, &str, &str, &str)] = &[
        (t, "position = [-50, 275, -1420]", "position = [-50, 275, -1420, 7]", "mount[0].position"),
        (t, "stiffness = [150, 700, 150]", "stiffness = [150, 700, 150, \"junk\"]", "mount[0].stiffness"),
        (t, "euler_zxz = [0, -20, 0]", "euler_zxz = [0, -20, 0, 45]", "mount[0].orientation.euler_zxz"),
        (t, "euler_zxz = [0, -20, 0]", "euler_zxz = [0, -20]", "mount[0].orientation.euler_zxz"),
        (t, "cg = [-45, 450, -1650]", "cg = [-45, 450, -1650, 0]", "powertrain.cg"),
        (STIFFNESS, FIRST, "stiffness = { factor = [0.3, 3.0, 9] }\n\n[[optimize.mount]]\nname = \"mid\"", "optimize.mount[0].stiffness.factor"),
        (STIFFNESS, FIRST, "stiffness = { factor = [0.3, 3.0] }\nposition = { delta = [1, 2, 3, 4] }\n\n[[optimize.mount]]\nname = \"mid\"", "optimize.mount[0].position.delta"),
        (VEHICLE, "position = [400, 200, -200]", "position = [400, 200, -200, 1]", "vehicle.node[0].position"),
    ];
    for (base, from, to, key) in cases {
        let msg = reject_cmd(&["analyze"], "p.toml", &replace_once(base, from, to), key);
        assert!(msg.contains("exactly"), "{msg}");
    }
    // The undocumented positional form of `inertia`, with junk after six numbers.
    let msg = reject_cmd(
        &["analyze"],
        "p.toml",
        &replace_once(
            t,
            "inertia = { xx = 4.0e7, yy = 1.3e7, zz = 8.0e6, xy = 1.5e5, xz = 7.0e5, yz = 4.5e5 }",
            "inertia = [4.0e7, 1.3e7, 8.0e6, 1.5e5, 7.0e5, 4.5e5, \"junk\"]",
        ),
        "powertrain.inertia",
    );
    assert!(msg.contains("table"), "{msg}");
}

#[test]
fn fixed_size_arrays_are_exactly_their_size_in_json() {
    let v: toml::Value = toml::from_str(THESIS).unwrap();
    let base = serde_json::to_value(v).unwrap();
    let edits: [(&str, serde_json::Value, &str); 3] = [
        (
            "/mount/0/position",
            serde_json::json!([-50, 275, -1420, 7]),
            "mount[0].position",
        ),
        (
            "/mount/0/orientation/euler_zxz",
            serde_json::json!([0, -20]),
            "mount[0].orientation.euler_zxz",
        ),
        (
            "/powertrain/inertia",
            serde_json::json!([4e7, 1.3e7, 8e6, 1.5e5, 7e5, 4.5e5]),
            "powertrain.inertia",
        ),
    ];
    for (ptr, value, key) in edits {
        let mut j = base.clone();
        *j.pointer_mut(ptr).unwrap() = value;
        reject_cmd(&["analyze"], "p.json", &j.to_string(), key);
    }
}

// ------------------------------------------------------- 7. exit codes

#[test]
fn bad_input_is_exit_code_2_never_1() {
    // --budget below one swarm initialisation names --budget; particles name particles.
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "p.toml", STIFFNESS);
    let o = mountopt(
        &[
            "optimize".as_ref(),
            file.as_os_str(),
            "--budget".as_ref(),
            "1".as_ref(),
            "--out".as_ref(),
            dir.path().join("o").as_os_str(),
        ],
        None,
    );
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    assert_names_key(&o.stderr, "--budget");
    let cases: &[(&[&str], &str, &str, &str, &str)] = &[
        (
            &["analyze"],
            STIFFNESS,
            "[optimize.objective]",
            "[optimize.solver]\nbudget = 10\n[optimize.objective]",
            "optimize.solver.budget",
        ),
        (
            &["optimize"],
            STIFFNESS,
            "[optimize.objective]",
            "[optimize.solver]\nparticles = 1000000000\n[optimize.objective]",
            "optimize.solver.particles",
        ),
        (
            &["optimize", "analyze"],
            ROBUST_OPT,
            "k = 3",
            "k = 3\nrho = nan",
            "optimize.robust.rho",
        ),
        (
            &["optimize"],
            ROBUST_OPT,
            "k = 3",
            "k = 1e300",
            "optimize.robust.k",
        ),
    ];
    let rate = fl("spring_rate = 25", "spring_rate = 1e303");
    reject_cmd(
        &["vehicle"],
        "p.toml",
        &rate,
        "vehicle.corner[0].spring_rate",
    );
    for (commands, base, from, to, key) in cases {
        let msg = reject_cmd(commands, "p.toml", &replace_once(base, from, to), key);
        if key.ends_with("particles") {
            assert!(!msg.contains("budget"), "blames the budget:\n{msg}");
        }
    }
}

// ------------------------------------------------------- 9. messages

#[test]
fn messages_name_the_file_and_a_key_or_position_and_echo_no_foreign_file() {
    // Invalid UTF-8: line, column and byte.
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = THESIS.as_bytes().to_vec();
    let at = THESIS.find("M.Tech").unwrap();
    bytes[at] = 0xff;
    let p = dir.path().join("u.toml");
    std::fs::write(&p, &bytes).unwrap();
    let msg = check_rejected("analyze", dir.path(), &p, &[]);
    let line = THESIS[..at].matches('\n').count() + 1;
    assert_contains_all(&msg, &["invalid UTF-8", &format!("line {line}, column")]);

    // A value of the wrong shape for "one or three": no serde internals.
    let text = first("stiffness = { factor = [0.3, 3.0] }\nposition = { delta = \"x\" }");
    let msg = reject_cmd(
        &["analyze"],
        "p.toml",
        &text,
        "optimize.mount[0].position.delta",
    );
    assert!(
        !msg.contains("untagged") && !msg.contains("OneOrThree"),
        "{msg}"
    );
    assert_contains_all(&msg, &["a number", "exactly 3 numbers"]);

    // A catalogue path naming a file that is not a catalogue: its content is not shown.
    let secret = write(dir.path(), "secret.txt", "password=hunter2\nmore\n");
    let text = replace_once(
        CATALOGUE,
        "catalogue/rear-mounts.csv\"   #",
        &format!("{}\"   #", secret.display()),
    );
    let msg = reject_cmd(&["analyze"], "c.toml", &text, "optimize.mount[2].catalogue");
    assert!(!msg.contains("hunter2"), "echoes a foreign file:\n{msg}");
    assert_contains_all(&msg, &["not a catalogue header", "part, ku, kv, kw"]);

    // A vehicle rate is named by its key, not by the frame's internal name.
    let text = fl("tyre_rate = 200", "tyre_rate = 1e307");
    let msg = reject_cmd(&["vehicle"], "p.toml", &text, "vehicle.corner[0].tyre_rate");
    assert!(!msg.contains("tyre_stiffness"), "{msg}");
}
