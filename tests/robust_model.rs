//! `mountopt robust` through the real mount model, against closed forms and the numpy
//! reference of the thesis example.
//!
//! Closed form. Four identical axis-aligned mounts at (±a, 0, ±b) around the CG and a fifth
//! ("centre") at the CG itself, diagonal inertia, `vertical = +y`. By symmetry every
//! coupling `Σ k r` vanishes, so the six modes are pure (x, y, z, rx, ry, rz). The centre
//! mount has no lever arm, so it adds only to the translational block; with rates
//! (C, ε, ε) it changes only the x mode (ε = 1e-6 N/m leaves the others within 1e-11):
//!
//!   ω_x² = (A + F·C) / m,   A = 4 k_x (corners),   f_x = √(A + F C) / (2π √m),
//!
//! where F is the centre mount's `stiffness_factor` (nominal 1). The x mode is the highest
//! (mode 6) over the whole range of F used here, so `f6 = g(F)` exactly. With
//! `[optimize.objective] f_hi`, the violation event `f6 > f_hi` is `F > F*`,
//! `F* = (4π² m f_hi² − A)/C`.
//!
//! Reference values: the mean, variance, fourth central moment of `g(F)` and `P(F > F*)` by
//! composite Simpson quadrature against the density of F (uniform ±h, or normal σ over
//! ±12σ) — 20 000 intervals, error far below 1e-12 relative for these smooth integrands.
//! For F uniform the mean also has the closed form
//! `E[√(A + C F)] = [(A + C(1+h))^{3/2} − (A + C(1−h))^{3/2}] / (3 C h)`, checked against
//! the quadrature.
//!
//! Monte Carlo bounds: 4 standard errors, from the reference moments: mean `σ/√N`,
//! standard deviation `√((μ₄ − σ⁴)/(4σ²N))`, probability `√(p(1−p)/N)`.
//! LHS with one variable puts exactly one sample in each of the N strata of F, so the error
//! of the mean is O(N^{-3/2}) instead of O(N^{-1/2}): we require it below MC error / 50.

use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

const M: f64 = 100.0; // kg
const KX: f64 = 1.0e4; // N/m, corner mounts' x rate
const C: f64 = 2.0e5; // N/m, centre mount's x rate
const A: f64 = 4.0 * KX;
const F_HI: f64 = 8.0; // Hz

fn problem(factor: &str) -> String {
    let mut s = format!(
        r#"name = "symmetric-centre"
[units]
length = "m"
mass = "kg"
stiffness = "N/m"
inertia = "kg*m^2"
angle = "deg"
[axes]
vertical = "+y"
crank = "+x"
[powertrain]
mass = {M}
cg = [0, 0, 0]
inertia = {{ xx = 20, yy = 12, zz = 10, xy = 0, xz = 0, yz = 0 }}
products_of_inertia = "tensor"
[engine]
cylinders = 4
strokes = 4
idle_rpm = 1000
"#
    );
    for (i, (x, z)) in [(0.3, 0.4), (-0.3, 0.4), (0.3, -0.4), (-0.3, -0.4)]
        .iter()
        .enumerate()
    {
        s += &format!(
            "[[mount]]\nname = \"c{i}\"\nposition = [{x}, 0, {z}]\nstiffness = [{KX}, 2e4, 3e4]\norientation = {{ euler_zxz = [0, 0, 0] }}\n"
        );
    }
    s += &format!(
        "[[mount]]\nname = \"centre\"\nposition = [0, 0, 0]\nstiffness = [{C}, 1e-6, 1e-6]\norientation = {{ euler_zxz = [0, 0, 0] }}\n"
    );
    s += &format!(
        "[optimize.objective]\nf_lo = 1.0\nf_hi = {F_HI}\n[tolerance]\n[[tolerance.mount]]\nname = \"centre\"\nstiffness_factor = {factor}\n"
    );
    s
}

/// f6 as a function of the centre factor, Hz.
fn g(f: f64) -> f64 {
    (A + C * f).sqrt() / (2.0 * PI * M.sqrt())
}

/// Composite Simpson of `h` over [lo, hi].
fn simpson(h: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let n = 20_000;
    let dx = (hi - lo) / n as f64;
    let mut s = h(lo) + h(hi);
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        s += w * h(lo + i as f64 * dx);
    }
    s * dx / 3.0
}

/// Reference (mean, σ, μ₄, P(f6 > F_HI)) for F with `density` on [lo, hi].
fn reference(density: impl Fn(f64) -> f64 + Copy, lo: f64, hi: f64) -> (f64, f64, f64, f64) {
    let norm = simpson(density, lo, hi);
    let mean = simpson(|f| g(f) * density(f), lo, hi) / norm;
    let var = simpson(|f| (g(f) - mean).powi(2) * density(f), lo, hi) / norm;
    let mu4 = simpson(|f| (g(f) - mean).powi(4) * density(f), lo, hi) / norm;
    let f_star = ((2.0 * PI * F_HI).powi(2) * M - A) / C;
    let p = if f_star >= hi {
        0.0
    } else {
        simpson(density, f_star.max(lo), hi) / norm
    };
    (mean, var.sqrt(), mu4, p)
}

fn run(dir: &Path, factor: &str, method: &str, samples: u64, keep: bool) -> Value {
    let p = dir.join(format!("{method}.toml"));
    std::fs::write(&p, problem(factor)).unwrap();
    let out = dir.join(format!("out-{method}"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mountopt"));
    cmd.arg("robust")
        .arg(&p)
        .args(["--samples", &samples.to_string(), "--method", method])
        .args(["--seed", "11", "--quiet", "--out"])
        .arg(&out);
    if keep {
        cmd.arg("--keep-samples");
    }
    let o = cmd.output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(out.join("robust.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn f6(r: &Value) -> &Value {
    &r["modes"][5]["frequency_hz"]
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Check MC mean, σ and P(f6 > f_hi) against the reference within 4 standard errors.
fn check_mc(r: &Value, refs: (f64, f64, f64, f64), n: f64, what: &str) {
    let (mean, sd, mu4, p) = refs;
    let s = f6(r);
    assert_eq!(num(&r["failed_samples"]), 0.0);
    assert_eq!(num(&s["count"]), n);
    let se_mean = sd / n.sqrt();
    let se_sd = ((mu4 - sd.powi(4)) / (4.0 * sd * sd * n)).sqrt();
    let se_p = (p * (1.0 - p) / n).sqrt();
    let (m, s_, pv) = (
        num(&s["mean"]),
        num(&s["std"]),
        num(&s["capability"]["p_violation"]),
    );
    eprintln!(
        "{what}: mean {m:.6} vs {mean:.6} ({:.2} SE), std {s_:.6} vs {sd:.6} ({:.2} SE), \
         P {pv:.5} vs {p:.5} ({:.2} SE)",
        (m - mean) / se_mean,
        (s_ - sd) / se_sd,
        (pv - p) / se_p
    );
    assert!(
        (m - mean).abs() <= 4.0 * se_mean,
        "{what}: mean {m} vs {mean} ± 4·{se_mean}"
    );
    assert!(
        (s_ - sd).abs() <= 4.0 * se_sd,
        "{what}: std {s_} vs {sd} ± 4·{se_sd}"
    );
    assert!(
        (pv - p).abs() <= 4.0 * se_p,
        "{what}: P {pv} vs {p} ± 4·{se_p}"
    );
    assert_eq!(
        num(&s["capability"]["above"]),
        (pv * n).round(),
        "{what}: counts and probability disagree"
    );
    assert_eq!(
        num(&s["capability"]["below"]),
        0.0,
        "{what}: f_lo = 1 Hz is never crossed"
    );
}

#[test]
fn uniform_stiffness_factor_matches_closed_form_mc_and_lhs() {
    let dir = tempfile::tempdir().unwrap();
    let h = 0.2;
    let density = |_f: f64| 1.0 / (2.0 * h);
    let refs = reference(density, 1.0 - h, 1.0 + h);
    // The closed form of the mean agrees with the quadrature.
    let closed = ((A + C * (1.0 + h)).powf(1.5) - (A + C * (1.0 - h)).powf(1.5))
        / (3.0 * C * h)
        / (2.0 * PI * M.sqrt());
    assert!(
        (closed - refs.0).abs() < 1e-12 * closed,
        "{closed} vs {}",
        refs.0
    );
    // The x mode stays the highest over the whole range (mode 6 = g(F)).
    let n = 40_000u64;
    let factor = "{ uniform_percent = 20 }";
    let mc = run(dir.path(), factor, "mc", n, false);
    check_mc(&mc, refs, n as f64, "uniform MC");
    // Exact range: min and max lie inside g([1−h, 1+h]) and close to its ends.
    let s = f6(&mc);
    assert!(num(&s["min"]) >= g(1.0 - h) && num(&s["max"]) <= g(1.0 + h));
    assert!(num(&s["min"]) - g(1.0 - h) < 1e-3 && g(1.0 + h) - num(&s["max"]) < 1e-3);
    // Modes 1..5 do not depend on the centre factor (closed forms of the pure modes).
    let pure = [
        (4.0 * 2e4 * 0.16 / 20.0_f64).sqrt(), // rx: Σ k_y r_z² / Ixx
        (4.0 * 2e4 * 0.09 / 10.0_f64).sqrt(), // rz: Σ k_y r_x² / Izz
        (4.0 * 2e4 / M).sqrt(),               // y
        (4.0 * 3e4 / M).sqrt(),               // z
        (4.0 * (KX * 0.16 + 3e4 * 0.09) / 12.0_f64).sqrt(), // ry
    ];
    for (j, w) in pure.iter().enumerate() {
        let fj = w / (2.0 * PI);
        let st = &mc["modes"][j]["frequency_hz"];
        assert!(
            (num(&st["mean"]) - fj).abs() < 1e-9 * fj,
            "mode {}: {st} vs {fj}",
            j + 1
        );
        assert!(num(&st["std"]) < 1e-9 * fj, "mode {} must not vary", j + 1);
    }

    let lhs = run(dir.path(), factor, "lhs", n, true);
    let s = f6(&lhs);
    let se_mc = refs.1 / (n as f64).sqrt();
    let err = (num(&s["mean"]) - refs.0).abs();
    eprintln!(
        "uniform LHS: |mean − exact| = {err:.3e} Hz, MC standard error {se_mc:.3e} Hz (ratio {:.2e})",
        err / se_mc
    );
    assert!(
        err < se_mc / 50.0,
        "LHS mean error {err} not far below MC error {se_mc}"
    );
    // Stratified: the violation count is within 1 of N·p (one sample per stratum).
    let above = num(&s["capability"]["above"]);
    assert!(
        (above - refs.3 * n as f64).abs() <= 1.0,
        "LHS violations {above} vs N·p = {}",
        refs.3 * n as f64
    );
    // Each of the N strata of F holds exactly one sample.
    let csv = std::fs::read_to_string(dir.path().join("out-lhs/samples.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "centre.k_factor").unwrap();
    let mut hit = vec![0u32; n as usize];
    for l in lines {
        let v: f64 = l.split(',').nth(col).unwrap().parse().unwrap();
        let u = (v - (1.0 - h)) / (2.0 * h);
        assert!((0.0..1.0).contains(&u), "factor {v} outside ±20 %");
        hit[(u * n as f64) as usize] += 1;
    }
    assert!(
        hit.iter().all(|&c| c == 1),
        "a stratum is not sampled exactly once"
    );
}

#[test]
fn normal_stiffness_factor_matches_quadrature_mc_and_lhs() {
    let dir = tempfile::tempdir().unwrap();
    let sigma = 0.05;
    let density = |f: f64| (-0.5 * ((f - 1.0) / sigma).powi(2)).exp();
    let refs = reference(density, 1.0 - 12.0 * sigma, 1.0 + 12.0 * sigma);
    // Sanity of the reference against the delta method: E ≈ g(1) + g''(1) σ²/2.
    let g2 = -C * C / (4.0 * (A + C).powf(1.5) * 2.0 * PI * M.sqrt());
    assert!((refs.0 - (g(1.0) + 0.5 * g2 * sigma * sigma)).abs() < 1e-4);
    let n = 40_000u64;
    let factor = "{ sigma_percent = 5 }";
    let mc = run(dir.path(), factor, "mc", n, false);
    check_mc(&mc, refs, n as f64, "normal MC");
    let lhs = run(dir.path(), factor, "lhs", n, false);
    let se_mc = refs.1 / (n as f64).sqrt();
    let err = (num(&f6(&lhs)["mean"]) - refs.0).abs();
    eprintln!(
        "normal LHS: |mean − exact| = {err:.3e} Hz, MC standard error {se_mc:.3e} Hz (ratio {:.2e})",
        err / se_mc
    );
    assert!(
        err < se_mc / 50.0,
        "LHS mean error {err} not far below MC error {se_mc}"
    );
    let p = num(&f6(&lhs)["capability"]["p_violation"]);
    assert!(
        (p - refs.3).abs() <= 2.0 / n as f64,
        "LHS P {p} vs {}",
        refs.3
    );
}

/// The numpy reference of issue 4 (100k samples): mean ± σ per mode, Hz.
const NUMPY: [(f64, f64); 6] = [
    (3.407, 0.034),
    (5.896, 0.062),
    (8.302, 0.098),
    (9.906, 0.140),
    (12.692, 0.160),
    (15.835, 0.257),
];

#[test]
fn thesis_robust_100k_matches_numpy_reference() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-robust.toml");
    let out = dir.path().join("out");
    // Sample count and seed come from the file's [tolerance] section (100000, seed 0).
    let o = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .arg("robust")
        .arg(&file)
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("robust.json")).unwrap()).unwrap();
    assert_eq!(r["samples"].as_u64(), Some(100_000));
    let modes = r["modes"].as_array().expect("modes array");
    assert_eq!(modes.len(), 6);
    let mut last = 0.0;
    for (j, (m, (mean_ref, sd_ref))) in modes.iter().zip(NUMPY).enumerate() {
        let f = &m["frequency_hz"];
        let k = ["min", "p01", "p05", "p50", "p95", "p99", "max"].map(|k| num(&f[k]));
        assert!(k.windows(2).all(|w| w[0] <= w[1]), "mode {}: {f}", j + 1);
        let (mean, sd) = (num(&f["mean"]), num(&f["std"]));
        assert!(mean > last, "modes not in frequency order");
        last = mean;
        assert!(k[0] <= mean && mean <= k[6]);
        // Rounding of the printed reference (±0.0005) plus MC error of two independent
        // 100k runs (√2·σ/√N ≤ 0.0012 Hz for mode 6): ±0.002 holds for this fixed seed.
        eprintln!(
            "mode {}: {mean:.4} ± {sd:.4} Hz (numpy {mean_ref} ± {sd_ref}; MC SE of mean {:.5})",
            j + 1,
            sd / 1e5f64.sqrt()
        );
        assert!(
            (mean - mean_ref).abs() <= 0.002,
            "mode {} mean {mean} vs {mean_ref}",
            j + 1
        );
        assert!(
            (sd - sd_ref).abs() <= 0.002,
            "mode {} std {sd} vs {sd_ref}",
            j + 1
        );
    }
}

/// `robust.json` of the thesis example with the KE frame `frame` and, if `mass`, an
/// additional (negligible, 1e-6 %) mass tolerance, which switches the sweep to per-sample
/// mass matrices.
fn thesis_in_frame(dir: &Path, frame: &str, mass: bool) -> Value {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-robust.toml"),
    )
    .unwrap();
    assert_eq!(base.matches("[tolerance]\n").count(), 1);
    let mut text = base.replace(
        "[tolerance]\n",
        &format!("[optimize.objective]\nframe = \"{frame}\"\n\n[tolerance]\n"),
    );
    if mass {
        text += "\n[tolerance.powertrain]\nmass = { sigma_percent = 1e-6 }\n";
    }
    let name = format!("{frame}-{mass}");
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    let out = dir.join(&name);
    let o = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .arg("robust")
        .arg(&p)
        .args(["--samples", "600", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("robust.json")).unwrap()).unwrap()
}

/// KE shares in the principal and TRA frames must not fall back to vehicle axes when the
/// mass properties are toleranced: a 1e-6 % mass tolerance leaves every KE share and
/// objective term where it was (the rates' samples are the same: same seed, and the mass
/// parameter comes after them in the sample vector).
#[test]
fn ke_frame_is_kept_when_mass_varies() {
    let dir = tempfile::tempdir().unwrap();
    for frame in ["principal", "tra"] {
        let fixed = thesis_in_frame(dir.path(), frame, false);
        let varying = thesis_in_frame(dir.path(), frame, true);
        let vehicle = thesis_in_frame(dir.path(), "vehicle", false);
        let mut differs_from_vehicle = false;
        for j in 0..6 {
            let a = num(&fixed["modes"][j]["ke_max_percent"]["mean"]);
            let b = num(&varying["modes"][j]["ke_max_percent"]["mean"]);
            let v = num(&vehicle["modes"][j]["ke_max_percent"]["mean"]);
            assert!(
                (a - b).abs() < 1e-4,
                "{frame}, mode {}: KE {a} vs {b} with mass tolerance",
                j + 1
            );
            differs_from_vehicle |= (a - v).abs() > 0.5;
            let sa = num(&fixed["modes"][j]["dominant_switch_probability"]);
            let sb = num(&varying["modes"][j]["dominant_switch_probability"]);
            assert_eq!(sa, sb, "{frame}, mode {}: switch probability", j + 1);
        }
        assert!(
            differs_from_vehicle,
            "{frame}: the frame makes no difference, test is void"
        );
        let ja = num(&fixed["objective"][1]["mean"]);
        let jb = num(&varying["objective"][1]["mean"]);
        assert!(
            (ja - jb).abs() < 1e-6 * ja.abs().max(1e-12),
            "{frame}: decoupling {ja} vs {jb}"
        );
    }
}

/// With σ = 60 % per rate, a rate is ≤ 0 with probability Φ(−1/0.6); such samples are not
/// physical and must be failed as a whole (not clipped to 0 Hz and averaged in). The
/// failed fraction is `1 − (1 − Φ(−1/0.6))¹²` (12 independent rates), checked within 4
/// binomial standard errors; every frequency statistic counts exactly the other samples.
#[test]
fn non_physical_samples_are_failed_not_averaged() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis-robust.toml"),
    )
    .unwrap();
    let from = "stiffness = { sigma_percent = 5 }";
    assert_eq!(base.matches(from).count(), 1);
    let p = dir.path().join("wide.toml");
    std::fs::write(&p, base.replace(from, "stiffness = { sigma_percent = 60 }")).unwrap();
    let out = dir.path().join("out");
    let n = 3000u64;
    let o = Command::new(env!("CARGO_BIN_EXE_mountopt"))
        .arg("robust")
        .arg(&p)
        .args(["--samples", &n.to_string(), "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("robust.json")).unwrap()).unwrap();
    let phi = simpson(
        |z| (-0.5 * z * z).exp() / (2.0 * PI).sqrt(),
        -12.0,
        -1.0 / 0.6,
    );
    let p_fail = 1.0 - (1.0 - phi).powi(12);
    let failed = num(&r["failed_samples"]);
    let se = (p_fail * (1.0 - p_fail) / n as f64).sqrt();
    eprintln!(
        "failed {failed} of {n}: {:.4} vs {p_fail:.4} ({:.2} SE)",
        failed / n as f64,
        (failed / n as f64 - p_fail) / se
    );
    assert!((failed / n as f64 - p_fail).abs() <= 4.0 * se);
    for m in r["modes"].as_array().unwrap() {
        let f = &m["frequency_hz"];
        assert_eq!(num(&f["count"]) + failed, n as f64);
        assert_eq!(num(&f["non_finite"]), failed);
        assert!(
            num(&f["min"]) > 0.0,
            "a clipped 0 Hz frequency was counted: {f}"
        );
    }
}
