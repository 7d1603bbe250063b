//! End-to-end tests of `mountopt analyze` on bad and suspicious input.
//!
//! Contract for every rejected input ([`reject`]): exit code 2, nothing on stdout, one
//! paragraph on stderr (one `error:` line, no blank line inside) naming the file and the
//! key path (`mount[2].stiffness`, indices from 0) and saying what was expected; and
//! nothing written to `--out DIR` (a missing DIR is not created, an existing empty DIR
//! stays empty).
//!
//! Each case is the thesis example (`problems/thesis.toml`) with one defect put in by
//! [`replace_once`], so the message must come from that defect and nothing else.
//! Suspicious but valid input must still run (exit 0) with a warning on stderr and in
//! the JSON `warnings`; the unmodified thesis file serves as the negative control.

mod common;

use common::*;
use std::path::Path;

/// Run `analyze` on `path` with `--out` pointing at (a) a directory that does not exist
/// and (b) an existing empty one; check the rejection contract and return stderr.
fn reject_path(dir: &Path, path: &Path) -> String {
    let absent = dir.join("out_absent");
    let existing = dir.join("out_existing");
    std::fs::create_dir(&existing).unwrap();
    let mut first: Option<String> = None;
    for out_dir in [&absent, &existing] {
        let out = mountopt(
            &[
                "analyze".as_ref(),
                path.as_os_str(),
                "--out".as_ref(),
                out_dir.as_os_str(),
            ],
            Some(dir),
        );
        assert_eq!(
            out.code,
            Some(2),
            "expected exit code 2 for {}; stderr:\n{}",
            path.display(),
            out.stderr
        );
        assert_eq!(out.stdout, "", "nothing on stdout on error");
        let msg = out.stderr.trim_end();
        assert!(msg.starts_with("error: "), "stderr:\n{msg}");
        assert_eq!(
            msg.lines().filter(|l| l.starts_with("error:")).count(),
            1,
            "one error, stated once:\n{msg}"
        );
        assert!(!msg.contains("\n\n"), "one paragraph expected:\n{msg}");
        assert!(
            msg.contains(&format!("`{}`", path.display())),
            "message does not name the file {}:\n{msg}",
            path.display()
        );
        match &first {
            None => first = Some(out.stderr.clone()),
            Some(f) => assert_eq!(f, &out.stderr, "same message whatever --out is"),
        }
    }
    assert!(!absent.exists(), "--out DIR was created on bad input");
    assert_eq!(
        entries(&existing),
        Vec::<String>::new(),
        "--out DIR written"
    );
    first.unwrap()
}

/// Write `text` as `dir/name` and [`reject_path`] it.
fn reject(name: &str, text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), name, text);
    reject_path(dir.path(), &p)
}

/// The thesis with one edit, rejected; returns stderr.
fn reject_edit(from: &str, to: &str) -> String {
    reject("problem.toml", &replace_once(THESIS, from, to))
}

/// The thesis as JSON (converted by the `toml` and `serde_json` crates).
fn thesis_json() -> serde_json::Value {
    let v: toml::Value = toml::from_str(THESIS).unwrap();
    serde_json::to_value(v).unwrap()
}

/// 1-based line number of the line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("{needle:?} not found"))
        + 1
}

/// Everything of the thesis before its first `[[mount]]`.
fn thesis_without_mounts() -> &'static str {
    &THESIS[..THESIS.find("[[mount]]").unwrap()]
}

// ---------------------------------------------------------------- unreadable / unparsable

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let msg = reject_path(dir.path(), &dir.path().join("no_such_problem.toml"));
    assert_contains_all(&msg, &["cannot read problem file", "No such file"]);
}

#[test]
fn toml_syntax_error_gives_line_and_column() {
    let text = replace_once(THESIS, "[units]", "[units");
    let line = line_of(&text, "[units");
    let msg = reject("problem.toml", &text);
    // "[units" is 6 characters: the parser expects `]` at column 7.
    assert_contains_all(
        &msg,
        &["TOML", &format!("line {line}, column 7"), "expected `]`"],
    );
}

#[test]
fn json_syntax_error_gives_line_and_column() {
    let good = serde_json::to_string_pretty(&thesis_json()).unwrap();
    let text = replace_once(&good, "\"name\": \"thesis\"", "\"name\" \"thesis\"");
    let line = line_of(&text, "\"name\" \"thesis\"");
    let col = text
        .lines()
        .nth(line - 1)
        .unwrap()
        .find("\"thesis\"")
        .unwrap()
        + 1;
    let msg = reject("problem.json", &text);
    assert_contains_all(
        &msg,
        &["JSON", "expected `:`", &format!("line {line} column {col}")],
    );
}

// ---------------------------------------------------------------- unknown keys

#[test]
fn unknown_key_at_top_level() {
    let msg = reject_edit(
        "name = \"thesis\"\n",
        "name = \"thesis\"\nsolver = \"fast\"\n",
    );
    assert_names_key(&msg, "solver");
    assert_contains_all(
        &msg,
        &["unknown field", "expected one of", "`mount`", "line 5"],
    );
}

#[test]
fn unknown_key_in_units() {
    let msg = reject_edit("angle = \"deg\"", "angle = \"deg\"\nspeed = \"rpm\"");
    assert_names_key(&msg, "units.speed");
    assert_contains_all(&msg, &["unknown field", "expected one of", "`length`"]);
}

#[test]
fn unknown_key_in_a_mount() {
    let from = "stiffness = [50, 300, 50]\norientation = { euler_zxz = [0, 75, 0] }\nnote";
    let msg = reject_edit(from, &from.replacen("stiffness", "stifness", 1));
    assert_names_key(&msg, "mount[3].stifness");
    assert_contains_all(&msg, &["unknown field", "expected one of", "`stiffness`"]);
}

#[test]
fn unknown_key_in_a_mount_json() {
    let mut v = thesis_json();
    let m = v["mount"][3].as_object_mut().unwrap();
    let k = m.remove("stiffness").unwrap();
    m.insert("stifness".into(), k);
    let msg = reject("problem.json", &serde_json::to_string_pretty(&v).unwrap());
    assert_names_key(&msg, "mount[3].stifness");
    assert_contains_all(&msg, &["unknown field", "`stiffness`", "line "]);
}

#[test]
fn unknown_key_in_orientation() {
    let msg = reject_edit("euler_zxz = [0, 0, 0]", "euler_zxy = [0, 0, 0]");
    assert_names_key(&msg, "mount[1].orientation.euler_zxy");
    assert_contains_all(&msg, &["unknown field", "`euler_zxz`", "`u`", "`v`"]);
}

// ---------------------------------------------------------------- missing / mistyped keys

#[test]
fn missing_powertrain_mass() {
    let msg = reject_edit("mass = 150\n", "");
    let tokens = quoted_tokens(&msg);
    let named = tokens.iter().any(|t| t == "powertrain.mass")
        || (tokens.iter().any(|t| t == "powertrain") && tokens.iter().any(|t| t == "mass"));
    assert!(named, "does not name powertrain.mass:\n{msg}");
    assert_contains_all(&msg, &["missing field"]);
}

#[test]
fn missing_units_table() {
    let start = THESIS.find("[units]").unwrap();
    let end = THESIS.find("[axes]").unwrap();
    let text = format!("{}{}", &THESIS[..start], &THESIS[end..]);
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "units");
    assert_contains_all(&msg, &["missing field"]);
}

#[test]
fn string_where_number_expected_in_stiffness() {
    let from = "stiffness = [50, 300, 50]\norientation = { euler_zxz = [0, 75, 0] }\n\n";
    let msg = reject_edit(from, &from.replacen("[50,", "[\"50\",", 1));
    assert_names_key(&msg, "mount[2].stiffness");
    assert_contains_all(&msg, &["invalid type", "string", "expected f64", "line "]);
}

#[test]
fn string_where_number_expected_in_mass() {
    let msg = reject_edit("mass = 150", "mass = \"150\"");
    assert_names_key(&msg, "powertrain.mass");
    assert_contains_all(&msg, &["invalid type", "expected f64"]);
}

#[test]
fn string_where_number_expected_json() {
    let mut v = thesis_json();
    v["mount"][2]["stiffness"][1] = "300".into();
    let msg = reject("problem.json", &serde_json::to_string_pretty(&v).unwrap());
    assert_names_key(&msg, "mount[2].stiffness");
    assert_contains_all(&msg, &["invalid type", "expected f64"]);
}

#[test]
fn unknown_unit() {
    let msg = reject_edit("length = \"mm\"", "length = \"cm\"");
    assert_names_key(&msg, "units.length");
    assert_contains_all(&msg, &["`cm`", "expected `mm` or `m`"]);
}

// ---------------------------------------------------------------- bad values

#[test]
fn infinite_mass() {
    let msg = reject_edit("mass = 150", "mass = inf");
    assert_names_key(&msg, "powertrain.mass");
    assert_contains_all(&msg, &["expected a finite number", "inf"]);
}

#[test]
fn nan_stiffness() {
    let msg = reject_edit("[160, 710, 160]", "[160, nan, 160]");
    assert_names_key(&msg, "mount[1].stiffness");
    assert_contains_all(&msg, &["finite", "NaN", "index 1"]);
}

#[test]
fn infinite_product_of_inertia_names_the_component() {
    let msg = reject_edit("xy = 1.5e5", "xy = -inf");
    assert_names_key(&msg, "powertrain.inertia.xy");
    assert_contains_all(&msg, &["finite", "-inf"]);
}

#[test]
fn zero_mass() {
    let msg = reject_edit("mass = 150", "mass = 0");
    assert_names_key(&msg, "powertrain.mass");
    assert_contains_all(&msg, &["expected a mass > 0", "found 0"]);
}

#[test]
fn negative_mass() {
    let msg = reject_edit("mass = 150", "mass = -150");
    assert_names_key(&msg, "powertrain.mass");
    assert_contains_all(&msg, &["expected a mass > 0", "found -150"]);
}

#[test]
fn inertia_negative_moment_is_not_positive_definite() {
    let msg = reject_edit("xx = 4.0e7", "xx = -4.0e7");
    assert_names_key(&msg, "powertrain.inertia");
    assert_contains_all(&msg, &["not positive definite", "products_of_inertia"]);
}

#[test]
fn inertia_large_product_is_not_positive_definite() {
    // Positive moments, but the 2×2 minor 1.3e7·8.0e6 − (2e7)² < 0.
    let msg = reject_edit("yz = 4.5e5", "yz = 2.0e7");
    assert_names_key(&msg, "powertrain.inertia");
    assert_contains_all(&msg, &["not positive definite"]);
}

#[test]
fn negative_stiffness() {
    let msg = reject_edit("[160, 710, 160]", "[160, -710, 160]");
    assert_names_key(&msg, "mount[1].stiffness");
    assert_contains_all(&msg, &["expected rates >= 0", "-710"]);
}

#[test]
fn non_orthonormal_axes() {
    let msg = reject_edit("euler_zxz = [0, 0, 0]", "u = [1,0,0], v = [0.5,0.5,0]");
    assert_names_key(&msg, "mount[1].orientation");
    assert_contains_all(&msg, &["orthonormal", "|v| = 0.707107", "u·v = 0.500000"]);
}

#[test]
fn two_orientation_sequences() {
    let msg = reject_edit(
        "euler_zxz = [0, 0, 0]",
        "euler_zxz = [0, 0, 0], euler_zyx = [0, 0, 0]",
    );
    assert_names_key(&msg, "mount[1].orientation");
    assert_contains_all(&msg, &["expected exactly one of", "euler_zyx"]);
}

#[test]
fn duplicate_mount_names() {
    let msg = reject_edit("name = \"mid\"", "name = \"front\"");
    assert_names_key(&msg, "mount[1].name");
    assert_contains_all(&msg, &["duplicate", "\"front\"", "mount[0]"]);
}

#[test]
fn vertical_parallel_to_crank() {
    let msg = reject_edit("crank = \"+x\"", "crank = \"-y\"");
    assert_names_key(&msg, "axes.crank");
    assert_contains_all(&msg, &["parallel to the vertical"]);
}

#[test]
fn three_strokes() {
    let msg = reject_edit("strokes = 4", "strokes = 3");
    assert_names_key(&msg, "engine.strokes");
    assert_contains_all(&msg, &["expected 2 or 4", "found 3"]);
}

// ---------------------------------------------------------------- singular stiffness

/// Thesis mass data with the given mounts `(position mm, rates N/mm)`, no orientation
/// (local axes = vehicle axes, y vertical).
fn with_mounts(mounts: &[([f64; 3], [f64; 3])]) -> String {
    let mut s = thesis_without_mounts().to_owned();
    for (i, (p, k)) in mounts.iter().enumerate() {
        s += &format!("[[mount]]\nname = \"m{i}\"\nposition = {p:?}\nstiffness = {k:?}\n\n",);
    }
    s
}

#[test]
fn only_vertical_rates_leave_horizontal_motions_free() {
    // Three mounts around the CG (−45, 450, −1650) with rates along y only: nothing resists
    // x, z or yaw (rotation about the vertical).
    let k = [0.0, 500.0, 0.0];
    let text = with_mounts(&[
        ([-200.0, 400.0, -1500.0], k),
        ([200.0, 400.0, -1500.0], k),
        ([0.0, 400.0, -1900.0], k),
    ]);
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "mount");
    assert_contains_all(
        &msg,
        &[
            "singular",
            "translation along x",
            "translation along z",
            "rotation about an axis along y",
        ],
    );
}

#[test]
fn mounts_on_one_line_leave_a_rotation_free() {
    // Three full mounts on the line y = 400 mm, z = −1650 mm, parallel to x: a rotation
    // about that line moves none of them.
    let k = [200.0, 500.0, 200.0];
    let text = with_mounts(&[
        ([-200.0, 400.0, -1650.0], k),
        ([0.0, 400.0, -1650.0], k),
        ([200.0, 400.0, -1650.0], k),
    ]);
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "mount");
    assert_contains_all(&msg, &["singular", "rotation about an axis along x"]);
    // The axis named is that line: through y = 0.4 m, z = −1.65 m.
    assert_contains_all(&msg, &["0.4000, -1.6500) m"]);
    assert!(!msg.contains("translation"), "{msg}");
}

#[test]
fn tilted_single_direction_rates_name_two_translations_and_one_rotation() {
    // Every rate along v = Rz(30°)·y = (−0.5, 0.866, 0): the free motions are the two
    // translations perpendicular to v (along z and along (0.866, 0.5, 0)) and the rotation
    // about v. A basis-independent description has one rotation, the rest translations.
    let mut s = thesis_without_mounts().to_owned();
    for (i, p) in [[-200, 300, -1500], [200, 400, -1500], [0, 500, -1900]]
        .iter()
        .enumerate()
    {
        s += &format!(
            "[[mount]]\nname = \"m{i}\"\nposition = {p:?}\nstiffness = [0, 500, 0]\n\
             orientation = {{ euler_zxz = [30, 0, 0] }}\n\n"
        );
    }
    let msg = reject("problem.toml", &s);
    assert_contains_all(&msg, &["singular", "translation along"]);
    assert_eq!(msg.matches("rotation about").count(), 1, "{msg}");
}

// ---------------------------------------------------------------- suspicious but valid

/// Run `analyze --json` on `text`; expect exit 0 and return (JSON, stderr warnings).
fn accept(text: &str) -> (serde_json::Value, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "problem.toml", text);
    let (v, out) = analyze_json(&p);
    let on_stderr = stderr_warnings(&out.stderr);
    assert_eq!(on_stderr, warnings(&v), "stderr and JSON warnings differ");
    (v, on_stderr)
}

#[test]
fn thesis_inertia_warns_about_the_triangle_inequality() {
    let (_, w) = accept(THESIS);
    assert!(
        w.iter()
            .any(|s| s.contains("powertrain.inertia") && s.contains("triangle inequality")),
        "{w:?}"
    );
    // A physically possible inertia (diagonal, 13 + 8 ≥ 20) has no such warning.
    let (_, w) = accept(&replace_once(THESIS, "xx = 4.0e7", "xx = 2.0e7"));
    assert!(!w.iter().any(|s| s.contains("triangle")), "{w:?}");
}

#[test]
fn rate_ratio_30_warns() {
    let (_, w) = accept(THESIS);
    assert!(!w.iter().any(|s| s.contains("rate ratio")), "{w:?}");
    let (v, w) = accept(&replace_once(THESIS, "[160, 710, 160]", "[160, 720, 24]"));
    assert!(
        w.iter()
            .any(|s| s.contains("mount[1]") && s.contains("rate ratio") && s.contains("30.0")),
        "{w:?}"
    );
    assert_eq!(frequencies(&v).len(), 6);
}

#[test]
fn mode_below_2_hz_warns() {
    let (v0, w0) = accept(THESIS);
    assert!(!w0.iter().any(|s| s.contains("< 2 Hz")), "{w0:?}");
    // All rates ÷ 4: K/4, so every frequency halves exactly (f ∝ √λ).
    let mut text = THESIS.to_owned();
    for (from, to) in [
        ("[150, 700, 150]", "[37.5, 175, 37.5]"),
        ("[160, 710, 160]", "[40, 177.5, 40]"),
    ] {
        text = replace_once(&text, from, to);
    }
    text = text.replace("[50, 300, 50]", "[12.5, 75, 12.5]");
    let (v, w) = accept(&text);
    let (f0, f) = (frequencies(&v0), frequencies(&v));
    for j in 0..6 {
        assert!((f[j] - f0[j] / 2.0).abs() <= 1e-9 * f0[j], "mode {}", j + 1);
    }
    assert!(f[0] < 2.0);
    assert!(
        w.iter()
            .any(|s| s.contains("mode 1") && s.contains(&format!("{:.2} Hz", f[0]))),
        "{w:?}"
    );
}

// ---------------------------------------------------------------- optional sections

// Every section is validated when the file is loaded, whichever command reads it: a
// broken `[optimize]`, `[tolerance]` or `[vehicle]` is bad input for `analyze` too, not a
// surprise for whoever runs `optimize` on the file later.

#[test]
fn analyze_rejects_a_broken_optimize_section() {
    let text = format!(
        "{THESIS}\n[[optimize.mount]]\nname = \"nosuch\"\nstiffness = {{ factor = [0.5, 2.0] }}\n"
    );
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "optimize.mount[0].name");
    assert_contains_all(&msg, &["nosuch"]);
}

#[test]
fn analyze_rejects_a_missing_catalogue() {
    let shipped = include_str!("../problems/thesis-catalogue.toml");
    let text = replace_once(
        shipped,
        "catalogue/rear-mounts.csv\"   #",
        "catalogue/no-such.csv\"   #",
    );
    let msg = reject("problem.toml", &text);
    assert_contains_all(&msg, &["no-such.csv"]);
}

#[test]
fn analyze_rejects_a_broken_tolerance_section() {
    let shipped = include_str!("../problems/thesis-robust.toml");
    let text = replace_once(shipped, "sigma_percent = 5", "sigma_percent = -5");
    let msg = reject("problem.toml", &text);
    assert_contains_all(&msg, &["tolerance.mount[0]", "-5"]);
}

#[test]
fn analyze_rejects_a_broken_vehicle_section() {
    let shipped = include_str!("../problems/vehicle.toml");
    let text = replace_once(
        shipped,
        "mount = \"front\"\nnode",
        "mount = \"frnot\"\nnode",
    );
    let msg = reject("problem.toml", &text);
    assert_contains_all(&msg, &["vehicle.attachment[0]", "frnot"]);
}

// ---------------------------------------------------------------- arguments

#[test]
fn out_path_that_is_a_file_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "not_a_dir", "");
    let out = mountopt(
        &[
            "analyze".as_ref(),
            thesis_path().as_os_str(),
            "--out".as_ref(),
            file.as_os_str(),
        ],
        None,
    );
    assert_eq!(out.code, Some(2), "{}", out.stderr);
    assert!(out.stderr.contains("not_a_dir"), "{}", out.stderr);
}

// --- mount rate models and rods (issue 12) ---------------------------------------

/// The thesis with a rate model on its front mount (after its `stiffness` line).
fn with_front_law(law: &str) -> String {
    replace_once(
        THESIS,
        "stiffness = [150, 700, 150]",
        &format!("stiffness = [150, 700, 150]\nrate_model.all = {law}"),
    )
}

fn reject_front_law(law: &str, key: &str, parts: &[&str]) {
    let msg = reject("problem.toml", &with_front_law(law));
    assert_names_key(&msg, key);
    assert_contains_all(&msg, parts);
}

#[test]
fn rate_model_negative_damping() {
    reject_front_law(
        "{ model = \"kelvin_voigt\", damping = -1 }",
        "mount[0].rate_model.all.damping",
        &[">= 0", "-1"],
    );
}

#[test]
fn rate_model_non_finite_parameter() {
    reject_front_law(
        "{ model = \"fractional\", alpha = 0.2, k1 = nan }",
        "mount[0].rate_model.all.k1",
        &["finite"],
    );
}

#[test]
fn rate_model_alpha_outside_zero_one() {
    reject_front_law(
        "{ model = \"fractional\", alpha = 1.2, k1_ratio = 0.1 }",
        "mount[0].rate_model.all.alpha",
        &["0 < alpha < 1", "1.2"],
    );
    reject_front_law(
        "{ model = \"fractional\", alpha = 0, k1_ratio = 0.1 }",
        "mount[0].rate_model.all.alpha",
        &["> 0"],
    );
}

#[test]
fn rate_model_negative_loss_factor() {
    reject_front_law(
        "{ model = \"hysteretic\", dynamic_ratio = 1.3, loss_factor = -0.1 }",
        "mount[0].rate_model.all.loss_factor",
        &[">= 0"],
    );
}

#[test]
fn rate_model_key_of_another_model_and_unknown_model() {
    reject_front_law(
        "{ model = \"fractional\", alpha = 0.2, k1_ratio = 0.1, damping = 3 }",
        "mount[0].rate_model.all.damping",
        &["not a key of model \"fractional\""],
    );
    reject_front_law(
        "{ model = \"viscous\" }",
        "mount[0].rate_model.all.model",
        &["unknown model", "hydraulic"],
    );
}

#[test]
fn hydraulic_compliance_not_positive() {
    let law = "{ model = \"hydraulic\", rubber_rate = 696.84, rubber_damping = 0.05, piston_area_m2 = 4e-3, compliance_upper_m5_per_n = 0, compliance_lower_m5_per_n = 5e-9, track_inertance_kg_per_m4 = 4e6, track_resistance_n_s_per_m5 = 1.5e8 }";
    let text = replace_once(
        THESIS,
        "stiffness = [150, 700, 150]",
        &format!("stiffness = [150, 700, 150]\nrate_model.v = {law}"),
    );
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "mount[0].rate_model.v.compliance_upper_m5_per_n");
    assert_contains_all(&msg, &["> 0"]);
    // A hydraulic model whose own static rate is not the given one.
    let off = law
        .replace(
            "compliance_upper_m5_per_n = 0",
            "compliance_upper_m5_per_n = 6.4e-11",
        )
        .replace("696.84", "500");
    let text = replace_once(
        THESIS,
        "stiffness = [150, 700, 150]",
        &format!("stiffness = [150, 700, 150]\nrate_model.v = {off}"),
    );
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "mount[0].rate_model.v");
    assert_contains_all(&msg, &["static rate", "700", "1 %"]);
}

/// The thesis with a table law on its front mount reading `table.csv` = `csv`.
fn reject_table(csv: &str, parts: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "table.csv", csv);
    let p = write(
        dir.path(),
        "problem.toml",
        &with_front_law("{ model = \"table\", file = \"table.csv\" }"),
    );
    let msg = reject_path(dir.path(), &p);
    assert_names_key(&msg, "mount[0].rate_model.all.file");
    assert_contains_all(&msg, parts);
}

#[test]
fn rate_table_unsorted_short_or_nan() {
    reject_table(
        "frequency_hz,storage_rate,loss_factor\n1,150,0.05\n10,170,0.08\n5,160,0.07\n",
        &["line 4", "sorted by frequency"],
    );
    reject_table(
        "frequency_hz,storage_rate,loss_factor\n1,150,0.05\n",
        &["at least two rows", "found 1"],
    );
    reject_table(
        "frequency_hz,storage_rate,loss_factor\n1,150,0.05\n10,NaN,0.08\n",
        &["line 3", "storage_rate", "finite"],
    );
    reject_table(
        "frequency_hz,storage_rate\n1,150\n10,160\n",
        &["loss_factor", "loss_angle_deg"],
    );
}

#[test]
fn rod_of_zero_length_and_rod_keys() {
    let rod = |extra: &str| {
        format!(
            "{THESIS}\n[[mount]]\nname = \"rod\"\nkind = \"rod\"\nposition = [-45, 300, -1950]\n{extra}\n"
        )
    };
    let msg = reject(
        "problem.toml",
        &rod("body_point = [-45, 300, -1950]\naxial_stiffness = 60"),
    );
    assert_names_key(&msg, "mount[4].body_point");
    assert_contains_all(&msg, &["zero length"]);
    let msg = reject(
        "problem.toml",
        &rod("body_point = [-45, 300, -2200]\nstiffness = [60, 0, 0]"),
    );
    assert_names_key(&msg, "mount[4].stiffness");
    assert_contains_all(&msg, &["axial_stiffness"]);
    let msg = reject(
        "problem.toml",
        &rod("body_point = [-45, 300, -2200]\naxial_stiffness = 60\nrate_model.v = { model = \"static\" }"),
    );
    assert_names_key(&msg, "mount[4].rate_model.v");
}

#[test]
fn at_mode_that_does_not_converge_names_the_mode() {
    // Rates that rise 10⁶-fold push the front mount's modes beyond any fixed point.
    let text = format!(
        "{}\n[criteria]\nmodal_rates = \"at_mode\"\n",
        with_front_law("{ model = \"maxwell\", terms = [{ ratio = 1e6, tau_s = 1e-3 }] }")
    );
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "criteria.modal_rates");
    assert_contains_all(&msg, &["mode ", "ran past 1e4 Hz", "at_frequency"]);
}

#[test]
fn at_frequency_needs_its_frequency() {
    let text = format!("{THESIS}\n[criteria]\nmodal_rates = \"at_frequency\"\n");
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "criteria.modal_frequency_hz");
}

// ---------------------------------------------------------------- load cases and curves

/// The thesis with `curve` on the front mount.
fn reject_front_curve(curve: &str) -> String {
    let o = "orientation = { euler_zxz = [0, -20, 0] }";
    reject_edit(o, &format!("{o}\ncurve.v = {curve}"))
}

#[test]
fn a_curve_that_is_not_monotone() {
    let msg =
        reject_front_curve("{ deflection_mm = [-2, 0, 1, 2], force_n = [-1400, 0, 700, 600] }");
    assert_names_key(&msg, "mount[0].curve.v.force_n");
    assert_contains_all(&msg, &["not monotone", "strictly increasing"]);
}

#[test]
fn a_curve_not_through_zero() {
    let msg = reject_front_curve(
        "{ deflection_mm = [-2, -1, 1, 2], force_n = [-1400, -700, 700, 1400] }",
    );
    assert_names_key(&msg, "mount[0].curve.v");
    assert_contains_all(&msg, &["through zero"]);
}

#[test]
fn a_curve_with_nan() {
    let msg = reject_front_curve("{ deflection_mm = [-2, 0, 2], force_n = [-1400, nan, 1400] }");
    assert_names_key(&msg, "mount[0].curve.v.force_n");
    assert_contains_all(&msg, &["finite", "NaN", "index 1"]);
}

#[test]
fn a_curve_of_one_point() {
    let msg = reject_front_curve("{ deflection_mm = [0], force_n = [0] }");
    assert_names_key(&msg, "mount[0].curve.v.deflection_mm");
    assert_contains_all(&msg, &["at least two points"]);
}

#[test]
fn a_curve_whose_slope_is_not_the_static_rate() {
    let msg = reject_front_curve("{ deflection_mm = [-2, 0, 2], force_n = [-1000, 0, 1000] }");
    assert_names_key(&msg, "mount[0].curve.v");
    assert_contains_all(&msg, &["slope at zero", "static rate", "1 %"]);
}

#[test]
fn a_load_case_starting_from_an_unknown_case() {
    let text = format!("{THESIS}\n[[load_case]]\nname = \"pothole\"\nacceleration_g = [0, -3, 0]\nstart_from = \"curbb\"\n");
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "load_case[0].start_from");
    assert_contains_all(&msg, &["unknown load case", "\"curbb\"", "pothole"]);
}

#[test]
fn a_torque_case_without_max_torque() {
    let text = format!("{THESIS}\n[[load_case]]\nname = \"launch\"\ntorque = \"drive\"\n");
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "load_case[0].torque");
    assert_contains_all(&msg, &["\"launch\"", "engine.max_torque"]);
}

#[test]
fn the_standard_cases_need_forward_and_max_torque() {
    let msg = reject_edit(
        "name = \"thesis\"\n",
        "name = \"thesis\"\nload_cases = \"standard\"\n",
    );
    assert_names_key(&msg, "axes.forward");
    assert_contains_all(&msg, &["missing", "load_cases = \"standard\""]);
    let text = replace_once(
        &replace_once(
            THESIS,
            "name = \"thesis\"\n",
            "name = \"thesis\"\nload_cases = \"standard\"\n",
        ),
        "crank = \"+x\"",
        "crank = \"+x\"\nforward = \"+z\"",
    );
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "load_cases");
    assert_contains_all(&msg, &["\"full_throttle\"", "engine.max_torque"]);
}

#[test]
fn an_unknown_load_case_set() {
    let msg = reject_edit(
        "name = \"thesis\"\n",
        "name = \"thesis\"\nload_cases = \"severe\"\n",
    );
    assert_names_key(&msg, "load_cases");
    assert_contains_all(&msg, &["unknown variant", "standard"]);
}

#[test]
fn modes_at_an_unknown_case() {
    let text = format!(
        "{}\n[[load_case]]\nname = \"pothole\"\nacceleration_g = [0, -3, 0]\n",
        replace_once(
            THESIS,
            "name = \"thesis\"\n",
            "name = \"thesis\"\nmodes_at = \"curb\"\n"
        )
    );
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "modes_at");
    assert_contains_all(&msg, &["unknown load case", "\"curb\"", "pothole"]);
}

#[test]
fn a_forward_direction_that_is_not_horizontal() {
    let msg = reject_edit("crank = \"+x\"", "crank = \"+x\"\nforward = [0, 1, 1]");
    assert_names_key(&msg, "axes.forward");
    assert_contains_all(&msg, &["horizontal"]);
}

#[test]
fn a_gear_ratio_without_a_torque() {
    let text = format!("{THESIS}\n[[load_case]]\nname = \"coast\"\ngear_ratio = 3.6\n");
    let msg = reject("problem.toml", &text);
    assert_names_key(&msg, "load_case[0].gear_ratio");
    assert_contains_all(&msg, &["\"coast\"", "without a torque"]);
}

#[test]
fn a_curve_in_a_direction_without_a_rate() {
    // The thesis's front mount with a zero rate along u, and a curve there.
    let o = "stiffness = [150, 700, 150]\norientation = { euler_zxz = [0, -20, 0] }";
    let msg = reject_edit(
        o,
        "stiffness = [0, 700, 150]\norientation = { euler_zxz = [0, -20, 0] }\ncurve.u = { free_travel_mm = 3, snubber_rate = 900 }",
    );
    assert_names_key(&msg, "mount[0].curve.u");
    assert_contains_all(&msg, &["no static rate"]);
}
