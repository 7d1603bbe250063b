//! Yardstick probe: `mountopt optimize`'s default strategy on a problem for seeds
//! 0..N, printing seed, J, evaluations and wall seconds (the table in the README).
//! Run: `cargo run --release --example optimize_probe -- problems/thesis-stiffness.toml [N] [BUDGET]`.

use mountopt::optimize::run::search_config;
use mountopt::optimize::DesignEvaluator;
use mountopt::search::{search, RunControl};
use std::path::Path;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "problems/thesis-stiffness.toml".into());
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let budget: Option<u64> = args.next().and_then(|s| s.parse().ok());
    let p = mountopt::problem::load(Path::new(&path)).expect("problem");
    let ev = DesignEvaluator::new(&p).expect("design space");
    let nominal = ev.assess(&ev.space.nominal_coordinates());
    let threads = rayon::current_num_threads();
    println!(
        "problem {path}: {} variables, nominal J {:.6}, {threads} threads",
        ev.space.dim(),
        nominal.terms.total
    );
    println!(
        "{:>4} {:>12} {:>8} {:>8} {:>8}",
        "seed", "J", "evals", "seconds", "feasible"
    );
    let mut worst: f64 = f64::NEG_INFINITY;
    let mut slowest: f64 = 0.0;
    for seed in 0..seeds {
        let cfg = search_config(&ev, Some(seed), budget).expect("config");
        let t = Instant::now();
        let r = search(&ev, cfg, &mut RunControl::default()).expect("search");
        let secs = t.elapsed().as_secs_f64();
        let a = ev.assess(&r.best_point);
        worst = worst.max(a.terms.total);
        slowest = slowest.max(secs);
        println!(
            "{seed:>4} {:>12.6} {:>8} {:>8.3} {:>8}",
            a.terms.total, r.evaluations, secs, a.violations.feasible
        );
    }
    println!("worst J {worst:.6}, slowest run {slowest:.3} s");
}
