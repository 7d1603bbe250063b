//! `[optimize.vehicle]` end to end, through the library and the binary, on
//! `problems/thesis-vehicle-optimize.toml` (the thesis mounts, 12 rates free, on the
//! issue-5 ladder frame):
//! - `"final"`: the candidates are re-ranked by their full-vehicle objective, both figures
//!   are reported, and `best.toml` is the vehicle-best candidate; its figures are checked
//!   against independent runs of `mountopt vehicle` and `mountopt analyze` on `best.toml`,
//!   and the vehicle objective's terms are recomputed by hand from `mountopt vehicle`'s
//!   powertrain modes;
//! - `"every"`: the reported reduced-vehicle frequencies of the written design equal an
//!   independent [`ReducedVehicle`] evaluation of `best.toml`, and agree with the full
//!   model within 0.5 %; the candidates are ranked by the full model; bit-identical for
//!   one and two threads; an interrupted search resumes to the uninterrupted result;
//! - without the option the search is bit for bit the one of the same problem without a
//!   `[vehicle]` section, and `"final"` does not change the search;
//! - bad option values exit 2 naming the key.
//!
//! Budgets are small (debug build; one reduced-vehicle evaluation takes ~60 ms there, one
//! full stage-4 solve a few seconds): quality is not what these tests check.

mod optimize_common;

use mountopt::optimize::run::{run_hash, search_config};
use mountopt::optimize::DesignEvaluator;
use mountopt::search::{resume, search, Checkpoint, CheckpointPolicy, RunControl};
use mountopt::vehicle::cb::ReducedVehicle;
use optimize_common::*;
use serde_json::Value;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

const EXAMPLE: &str = include_str!("../problems/thesis-vehicle-optimize.toml");
const OPTION: &str = "[optimize.vehicle]\nevaluate = \"final\"\ncandidates = 5\n";
const EVERY: &str = "[optimize.vehicle]\nevaluate = \"every\"\n";

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// The example with `[optimize.vehicle]` replaced by `option` ("" removes it).
fn with_option(option: &str) -> String {
    replace_once(EXAMPLE, OPTION, option)
}

fn load(text: &str) -> mountopt::problem::LoadedProblem {
    mountopt::problem::from_str(text, mountopt::problem::Format::Toml, Path::new("t.toml"))
        .expect("valid problem")
}

fn num(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, found {v}"))
}

/// Stage-4 powertrain modes of `mountopt vehicle FILE --json` (the file's frame variant,
/// flexible here): frequencies (Hz) and KED over the powertrain DOFs (%).
fn vehicle_stage4(file: &Path) -> (Vec<f64>, Vec<[f64; 6]>, Value) {
    let r = run_env(
        &["vehicle".as_ref(), file.as_os_str(), "--json".as_ref()],
        &[],
        file.parent().unwrap(),
    );
    assert_eq!(r.code, Some(0), "vehicle failed:\n{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).expect("vehicle --json");
    let st = v["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["stage"] == 4 && s["frame"] == "flexible")
        .expect("stage 4, flexible")
        .clone();
    let modes = st["powertrain_modes"].as_array().unwrap();
    let f = modes.iter().map(|m| num(&m["frequency_hz"])).collect();
    let ked = modes
        .iter()
        .map(|m| {
            let k = f64s(&m["ked_percent"]);
            [k[0], k[1], k[2], k[3], k[4], k[5]]
        })
        .collect();
    (f, ked, st)
}

/// Band term `10 Σ [max(0, 5 − f)² + max(0, f − 0.707·33.33)²]` and separation term
/// `10 Σ max(0, 1 − Δf)²` of the example's objective, by hand.
fn band_and_separation(f: &[f64]) -> (f64, f64) {
    let hi = 0.707 * 1000.0 / 60.0 * 4.0 * 2.0 / 4.0;
    let band = f
        .iter()
        .map(|&x| 10.0 * ((5.0 - x).max(0.0).powi(2) + (x - hi).max(0.0).powi(2)))
        .sum();
    let sep = f
        .windows(2)
        .map(|w| 10.0 * (1.0 - (w[1] - w[0])).max(0.0).powi(2))
        .sum();
    (band, sep)
}

#[test]
fn final_reranks_candidates_on_the_vehicle_and_writes_the_vehicle_best() {
    let d = tmp();
    let text = with_option("[optimize.vehicle]\nevaluate = \"final\"\ncandidates = 2\n");
    let file = write(d.path(), "final.toml", &text);
    let out = d.path().join("out");
    let r = optimize_ok(&file, &out, &["--budget", "3000", "--seed", "1"], &[]);
    let s = summary(&out);
    let v = &s["vehicle"];
    assert_eq!(v["settings"]["evaluate"], "final");
    assert_eq!(v["settings"]["stage"], 4);
    let cands = v["candidates"].as_array().expect("candidates");
    assert!(
        cands.len() == 2,
        "expected 2 distinct candidates, found {}",
        cands.len()
    );
    // Vehicle ranks follow the vehicle objective; search ranks the rigid-base objective.
    let jv: Vec<f64> = cands
        .iter()
        .map(|c| num(&c["vehicle"]["terms"]["total"]))
        .collect();
    assert!(jv.windows(2).all(|w| w[0] <= w[1]), "{jv:?}");
    let mut by_search: Vec<(u64, f64)> = cands
        .iter()
        .map(|c| {
            (
                c["search_rank"].as_u64().unwrap(),
                num(&c["rigid_base"]["terms"]["total"]),
            )
        })
        .collect();
    for (i, c) in cands.iter().enumerate() {
        assert_eq!(c["vehicle_rank"].as_u64(), Some(i as u64 + 1));
        assert_eq!(f64s(&c["rigid_base"]["frequencies_hz"]).len(), 6);
        assert_eq!(f64s(&c["vehicle"]["frequencies_hz"]).len(), 6);
        // Rigid and vehicle figures are different models, not copies.
        assert_ne!(
            c["rigid_base"]["frequencies_hz"],
            c["vehicle"]["frequencies_hz"]
        );
    }
    by_search.sort_by_key(|x| x.0);
    assert_eq!(
        by_search.iter().map(|x| x.0).collect::<Vec<_>>(),
        (1..=cands.len() as u64).collect::<Vec<_>>()
    );
    assert!(
        by_search.windows(2).all(|w| w[0].1 <= w[1].1),
        "{by_search:?}"
    );
    // The design in summary.json and best.toml is the vehicle-best candidate.
    let best = &cands[0];
    assert_eq!(s["best_point"], best["point"]);
    assert_eq!(
        num(&s["objective"]),
        num(&best["rigid_base"]["terms"]["total"])
    );
    // best.toml through `mountopt analyze` gives the rigid-base figures ...
    let f_rigid = f64s(&best["rigid_base"]["frequencies_hz"]);
    let f_an = analysis_frequencies(&analyze_json(&out.join("best.toml")));
    for j in 0..6 {
        assert!(
            rel(f_an[j], f_rigid[j]) < ROUNDED,
            "{f_an:?} vs {f_rigid:?}"
        );
    }
    // ... and through `mountopt vehicle` the vehicle figures.
    let f_veh = f64s(&best["vehicle"]["frequencies_hz"]);
    let (f_full, ked, _) = vehicle_stage4(&out.join("best.toml"));
    for j in 0..6 {
        assert!(
            rel(f_full[j], f_veh[j]) < ROUNDED,
            "{f_full:?} vs {f_veh:?}"
        );
    }
    // The vehicle objective's terms by hand: band and separation from the vehicle's
    // frequencies, decoupling Σ (1 − max share) from the powertrain part's KED.
    let t = &best["vehicle"]["terms"];
    // Band and separation from the candidate's own vehicle frequencies (exact); the
    // decoupling from best.toml's vehicle KED (to best.toml's rounding).
    let (band, sep) = band_and_separation(&f_veh);
    let dec: f64 = ked
        .iter()
        .map(|k| 1.0 - k.iter().cloned().fold(f64::MIN, f64::max) / k.iter().sum::<f64>())
        .sum();
    assert!((num(&t["band"]) - band).abs() < 1e-9 * band.max(1.0), "{t}");
    assert!((num(&t["separation"]) - sep).abs() < 1e-9, "{t}");
    assert!(
        (num(&t["decoupling"]) - dec).abs() < ROUNDED,
        "{t} vs {dec}"
    );
    // The console shows the table with both objectives of the chosen design.
    assert!(r.stdout.contains("Full vehicle (stage 4"), "{}", r.stdout);
    let chosen = r
        .stdout
        .lines()
        .find(|l| l.starts_with("best.toml: "))
        .unwrap_or_else(|| panic!("no best.toml line:\n{}", r.stdout));
    for j in [
        num(&best["vehicle"]["terms"]["total"]),
        num(&best["rigid_base"]["terms"]["total"]),
    ] {
        assert!(chosen.contains(&format!("{j:.6}")), "{chosen}");
    }
    assert_eq!(v["chosen"].as_str(), chosen.strip_prefix("best.toml: "));
    assert_eq!(v["warnings"], Value::Array(vec![]));
}

#[test]
fn every_reports_the_reduced_vehicle_of_best_toml_same_for_one_and_two_threads() {
    let d = tmp();
    let file = write(d.path(), "every.toml", &with_option(EVERY));
    let mut got = Vec::new();
    for threads in ["1", "2"] {
        let out = d.path().join(format!("out{threads}"));
        optimize_ok(
            &file,
            &out,
            &["--budget", "80", "--seed", "2"],
            &[("RAYON_NUM_THREADS", threads)],
        );
        let s = summary(&out);
        got.push((
            num(&s["objective"]).to_bits(),
            s["best_point"].clone(),
            s["vehicle"]["candidates"][0]["reduced"].clone(),
        ));
    }
    assert_eq!(got[0], got[1], "1 and 2 threads differ");
    let out = d.path().join("out2");
    let s = summary(&out);
    let c = &s["vehicle"]["candidates"][0];
    assert_eq!(s["vehicle"]["settings"]["evaluate"], "every");
    // The objective the search minimised is the reduced-vehicle one.
    let red = &c["reduced"];
    assert_eq!(num(&s["objective"]), num(&red["terms"]["total"]));
    let f_red = f64s(&red["frequencies_hz"]);
    let (band, sep) = band_and_separation(&f_red);
    assert!((num(&red["terms"]["band"]) - band).abs() < 1e-9 * band.max(1.0));
    assert!((num(&red["terms"]["separation"]) - sep).abs() < 1e-9);
    // An independent reduction of best.toml (file units, read back) gives the same.
    let p = mountopt::problem::load(&out.join("best.toml")).expect("best.toml loads");
    let f_ind = ReducedVehicle::new(&p, p.vehicle.as_ref().expect("[vehicle]"))
        .expect("reduction")
        .powertrain_modes(&p.layout);
    for j in 0..6 {
        assert!(rel(f_ind[j], f_red[j]) < ROUNDED, "{f_ind:?} vs {f_red:?}");
    }
    // The full model: every reduced powertrain frequency is a full-model mode within
    // 0.5 %; when the selection is unambiguous (margin between the 6th and 7th
    // powertrain shares over 0.1 points) the six selected modes match one to one.
    let (f_full, _, st) = vehicle_stage4(&out.join("best.toml"));
    let all = f64s(&st["modes_hz"]);
    for &f in &f_red {
        let near = all.iter().map(|&g| rel(f, g)).fold(f64::MAX, f64::min);
        assert!(near < 5e-3, "{f} Hz: nearest full-model mode {near:e} away");
    }
    let f_veh = f64s(&c["vehicle"]["frequencies_hz"]);
    for j in 0..6 {
        assert!(
            rel(f_veh[j], f_full[j]) < ROUNDED,
            "{f_veh:?} vs {f_full:?}"
        );
    }
    if num(&st["margin_percent"]) > 0.1 {
        for j in 0..6 {
            assert!(rel(f_full[j], f_red[j]) < 5e-3, "{f_full:?} vs {f_red:?}");
        }
    }
    // A reduced/full gap over 0.5 % (nominal or best) is warned about, and only then.
    let gap = |c: &Value| {
        f64s(&c["reduced"]["frequencies_hz"])
            .iter()
            .zip(f64s(&c["vehicle"]["frequencies_hz"]))
            .map(|(&a, b)| rel(a, b))
            .fold(0.0, f64::max)
    };
    let cands = s["vehicle"]["candidates"].as_array().expect("candidates");
    let expect = std::iter::once(&s["vehicle"]["nominal"])
        .chain(cands)
        .filter(|c| gap(c) > 5e-3)
        .count();
    // The candidates are ranked by the full model, as with "final".
    let jv: Vec<f64> = cands
        .iter()
        .map(|c| num(&c["vehicle"]["terms"]["total"]))
        .collect();
    assert!(jv.windows(2).all(|w| w[0] <= w[1]), "{jv:?}");
    let warnings = s["vehicle"]["warnings"].as_array().expect("warnings");
    assert_eq!(warnings.len(), expect, "{warnings:?}");
}

#[test]
fn without_the_option_the_search_is_unchanged_and_final_keeps_the_rigid_search() {
    // The same design space and objective without any [vehicle] section.
    let start = EXAMPLE.find("[units]").unwrap();
    let end = EXAMPLE.find("# Full vehicle.").unwrap();
    let rigid_only = replace_once(&EXAMPLE[start..end], OPTION, "");
    let rigid_only = format!("name = \"rigid-only\"\n{rigid_only}");
    let texts = [
        rigid_only,
        with_option(""),
        with_option("[optimize.vehicle]\nevaluate = \"final\"\n"),
    ];
    let mut costs = Vec::new();
    let mut hashes = Vec::new();
    for t in &texts {
        let p = load(t);
        let ev = DesignEvaluator::new(&p).unwrap();
        let cfg = search_config(&ev, Some(5), Some(2000)).unwrap();
        let r = search(&ev, cfg, &mut RunControl::new()).unwrap();
        costs.push((r.best_cost.to_bits(), r.best_point.clone(), r.evaluations));
        hashes.push(run_hash(&ev));
    }
    assert!(texts[0].find("[vehicle]").is_none());
    assert_eq!(
        costs[0], costs[1],
        "a [vehicle] section alone changed the search"
    );
    assert_eq!(
        costs[1], costs[2],
        "evaluate = \"final\" changed the search"
    );
    // The run hash tells them apart (a checkpoint of one cannot resume the other).
    assert_ne!(hashes[1], hashes[2]);
    let every = DesignEvaluator::new(&load(&with_option(EVERY))).unwrap();
    assert_ne!(run_hash(&every), hashes[2]);
}

#[test]
fn every_resumes_to_the_uninterrupted_result() {
    let p = load(&with_option(EVERY));
    let ev = DesignEvaluator::new(&p).unwrap();
    assert!(ev.vehicle().and_then(|v| v.reduced()).is_some());
    let cfg = || search_config(&ev, Some(6), Some(100)).unwrap();
    let full = search(&ev, cfg(), &mut RunControl::new()).unwrap();
    // Stopped after a few iterations (checkpoint written on stop), then resumed.
    let d = tmp();
    let path = d.path().join("checkpoint.json");
    let stop = AtomicBool::new(false);
    let mut cb = |i: &mountopt::search::ProgressInfo| {
        if i.evaluations >= 40 {
            stop.store(true, Ordering::SeqCst);
        }
    };
    let cut = search(
        &ev,
        cfg(),
        &mut RunControl::new()
            .with_stop(&stop)
            .with_progress(&mut cb)
            .with_checkpoint(CheckpointPolicy::new(&path)),
    )
    .unwrap();
    assert!(cut.interrupted && cut.evaluations < full.evaluations);
    let resumed = resume(
        &ev,
        Checkpoint::load(&path).unwrap(),
        &mut RunControl::new(),
    )
    .unwrap();
    assert!(!resumed.interrupted);
    assert_eq!(resumed.best_cost.to_bits(), full.best_cost.to_bits());
    assert_eq!(resumed.best_point, full.best_point);
    assert_eq!(resumed.phases, full.phases);
}

/// Optimize `text` and expect exit 2, the file and `key` named, nothing written.
fn expect_bad(text: &str, key: &str, also: &str) {
    let d = tmp();
    let file = write(d.path(), "bad.toml", text);
    let out = d.path().join("out");
    let r = run_env(
        &[
            "optimize".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        &[],
        d.path(),
    );
    assert_eq!(r.code, Some(2), "{key}: expected exit 2:\n{}", r.stderr);
    assert!(
        r.stderr.contains(&format!("`{}`", file.display())),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains(&format!("`{key}`")),
        "{key}:\n{}",
        r.stderr
    );
    assert!(
        r.stderr.contains(also),
        "{key}: lacks {also:?}:\n{}",
        r.stderr
    );
    assert!(!out.exists(), "{key}: --out was created");
}

#[test]
fn bad_vehicle_options_exit_2_naming_the_key() {
    expect_bad(
        &with_option("[optimize.vehicle]\nevaluate = \"sometimes\"\n"),
        "optimize.vehicle.evaluate",
        "final",
    );
    expect_bad(
        &with_option("[optimize.vehicle]\nevaluate = 3\n"),
        "optimize.vehicle.evaluate",
        "string",
    );
    expect_bad(
        &with_option("[optimize.vehicle]\ncandidates = 3\n"),
        "optimize.vehicle.evaluate",
        "missing",
    );
    expect_bad(
        &with_option("[optimize.vehicle]\nevaluate = \"final\"\ncandidate = 3\n"),
        "optimize.vehicle.candidate",
        "candidate",
    );
    expect_bad(
        &with_option("[optimize.vehicle]\nevaluate = \"final\"\ncandidates = 0\n"),
        "optimize.vehicle.candidates",
        "at least 1",
    );
    expect_bad(
        &with_option("[optimize.vehicle]\nevaluate = \"final\"\ncandidates = -2\n"),
        "optimize.vehicle.candidates",
        "",
    );
    expect_bad(
        &with_option("[optimize.vehicle]\nevaluate = \"every\"\ncandidates = 0\n"),
        "optimize.vehicle.candidates",
        "at least 1",
    );
    // The option without a [vehicle] section.
    expect_bad(
        &format!("{STIFFNESS}\n[optimize.vehicle]\nevaluate = \"final\"\n"),
        "optimize.vehicle",
        "[vehicle]",
    );
}
