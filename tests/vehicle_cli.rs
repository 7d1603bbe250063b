//! `mountopt vehicle` end to end: the JSON schema of `--stages --json`, the `--out` files,
//! and bad input (exit 2 with a message naming the problem). The JSON run uses the
//! example with 0.4 m elements to stay fast in debug builds; the physics tests on the
//! shipped mesh are in `vehicle_stages.rs`.

use std::path::Path;
use std::process::Command;

fn example() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/vehicle.toml"
    ))
    .unwrap()
}

fn run(text: &str, args: &[&str]) -> (i32, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("v.toml");
    std::fs::write(&file, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .arg("vehicle")
        .arg(&file)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn stages_json_and_out_files() {
    let text = example().replace("max_element_length = 100", "max_element_length = 400");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let (code, stdout, stderr) = run(
        &text,
        &["--stages", "--json", "--out", out.to_str().unwrap()],
    );
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let stages = v["stages"].as_array().unwrap();
    assert_eq!(stages.len(), 8);
    let mut seen = Vec::new();
    for s in stages {
        let stage = s["stage"].as_u64().unwrap();
        let frame = s["frame"].as_str().unwrap().to_string();
        assert!((1..=4).contains(&stage) && (frame == "flexible" || frame == "rigid"));
        seen.push((stage, frame));
        let modes = s["powertrain_modes"].as_array().unwrap();
        assert_eq!(modes.len(), 6);
        let f: Vec<f64> = modes
            .iter()
            .map(|m| m["frequency_hz"].as_f64().unwrap())
            .collect();
        assert!(f.windows(2).all(|w| w[0] < w[1]), "{f:?}");
        for m in modes {
            let e = m["powertrain_energy_percent"].as_f64().unwrap();
            assert!(e > 0.0 && e <= 100.0 + 1e-9);
            let d = m["dominant"].as_str().unwrap();
            assert!(["x", "y", "z", "rx", "ry", "rz"].contains(&d));
        }
    }
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 8);
    let csv = std::fs::read_to_string(out.join("transmissibility.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(header, "frequency_hz,front,mid,left_rear,right_rear");
    assert_eq!(csv.lines().count(), 1 + 991);
    for f in [
        "stages.csv",
        "modes.csv",
        "transmissibility_flexible.svg",
        "transmissibility_rigid.svg",
    ] {
        assert!(Path::new(&out.join(f)).exists(), "{f}");
    }
    let svg = std::fs::read_to_string(out.join("transmissibility_flexible.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("idle firing"));
}

fn bad(text: &str, expect: &str) {
    let (code, _, stderr) = run(text, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains(expect), "expected {expect:?} in {stderr}");
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let t = example();
    bad(
        &t.replace("node = \"mount_mid\"\n", "node = \"nowhere\"\n"),
        "unknown frame node \"nowhere\"",
    );
    bad(
        &t.replacen("end = \"L_z-0.30\"", "end = \"L_z-0.20\"", 1),
        "zero length",
    );
    bad(&t.replace("wall = 4", "wall = -4"), "wall must be positive");
    let no_corners: String =
        t.split("[[vehicle.corner]]").next().unwrap().to_string() + "[vehicle.transmissibility]\n";
    bad(&no_corners, "not connected to the suspension");
    bad(
        &t.replace(
            "[[vehicle.attachment]]\nmount = \"mid\"",
            "[[vehicle.attachment]]\nmount = \"middle\"",
        ),
        "unknown mount \"middle\"",
    );
    bad(
        &t.replace("restrained = [\"x\", \"z\"]\n", ""),
        "free rigid-body mode",
    );
    // a Timoshenko frame needs shear areas; an explicit section without them is refused
    let explicit = t
        .replace(
            "beam_theory = \"euler_bernoulli\"",
            "beam_theory = \"timoshenko\"",
        )
        .replace(
            "kind = \"rectangular_hollow\"\nheight = 100\nwidth = 50\nwall = 4\n",
            "kind = \"explicit\"\narea = 1136\niy = 4.4e5\niz = 1.49e6\nj = 1.1e6\n",
        );
    bad(&explicit, "shear_area_y");
    // [[vehicle.mass]] and [[vehicle.response_point]]: unknown nodes, bad values, by key path
    let mass = |body: &str| format!("{t}\n[[vehicle.mass]]\nname = \"body\"\n{body}\n");
    bad(
        &mass("node = \"L_z-9\"\nmass = 300"),
        "vehicle.mass[0] (\"body\") refers to unknown frame node \"L_z-9\"",
    );
    bad(
        &mass("node = \"L_z-1.20\"\nmass = -3"),
        "vehicle.mass[0].mass",
    );
    bad(
        &mass("node = \"L_z-1.20\"\nmass = 3\ninertia = { xx = -1, yy = 1, zz = 1 }"),
        "vehicle.mass[0].inertia.xx",
    );
    bad(
        // problems/vehicle.toml has its own seat rail: the added point is the second.
        &format!("{t}\n[[vehicle.response_point]]\nname = \"seat\"\nnode = \"seat_rail\"\n"),
        "vehicle.response_point[1] (\"seat\") refers to unknown frame node \"seat_rail\"",
    );
}

/// `beam_theory = "timoshenko"` end to end: shear flexibility and rotary inertia lower
/// the frame-dominated modes a little (a 100 mm deep box on 0.1 m elements) and leave
/// the powertrain modes, which sit on much softer mounts, nearly where they were.
#[test]
fn timoshenko_frame_runs_and_softens_frame_modes() {
    let t = example().replace("max_element_length = 100", "max_element_length = 200");
    let modes = |text: &str| {
        let (code, stdout, stderr) = run(text, &["--json"]);
        assert_eq!(code, 0, "{stderr}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        let s = &v["stages"][0];
        let all: Vec<f64> = s["modes_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let pt: Vec<f64> = s["powertrain_modes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m["frequency_hz"].as_f64().unwrap())
            .collect();
        (all, pt)
    };
    let (eb_all, eb_pt) = modes(&t);
    let (ti_all, ti_pt) = modes(&t.replace(
        "beam_theory = \"euler_bernoulli\"",
        "beam_theory = \"timoshenko\"",
    ));
    assert_eq!(eb_all.len(), ti_all.len());
    let mut lowered = 0;
    for (a, b) in ti_all.iter().zip(&eb_all) {
        // shear flexibility lowers K (K_T ≤ K_EB at the nodes); the consistent masses
        // differ too, so "every mode lower or equal" is what this frame shows, checked
        assert!(*a <= b * (1.0 + 1e-9), "{a} > {b}");
        if *a < b * (1.0 - 1e-4) {
            lowered += 1;
        }
    }
    assert!(lowered > 0, "shear deformation changes some frame mode");
    for (a, b) in ti_pt.iter().zip(&eb_pt) {
        assert!((a - b).abs() < 0.02 * b, "powertrain mode {a} vs {b}");
    }
}
