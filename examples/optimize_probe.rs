//! Yardstick probe: the default strategy on a problem for seeds 0–9, printing
//! seed, J, evaluations and wall seconds.
//! Run: `cargo run --release --example optimize_probe -- problems/thesis-stiffness.toml`.

use mountopt::optimize::DesignEvaluator;
use mountopt::search::{search, RunControl, SearchConfig};
use std::path::Path;
use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| "problems/thesis-stiffness.toml".into());
    let seeds: u64 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let p = mountopt::problem::load(Path::new(&path)).expect("problem");
    let ev = DesignEvaluator::new(&p, Path::new(&path).parent().unwrap()).expect("design space");
    let budget = p.source.optimize.as_ref().and_then(|o| o.solver.budget).unwrap_or(20_000);
    let budget: u64 = std::env::args().nth(3).and_then(|s| s.parse().ok()).unwrap_or(budget);
    let nominal = ev.assess(&ev.space.nominal_coordinates());
    println!(
        "problem {path}: {} variables, budget {budget}, nominal J {:.6}",
        ev.space.dim(),
        nominal.terms.total
    );
    println!("{:>4} {:>12} {:>8} {:>8}", "seed", "J", "evals", "seconds");
    for seed in 0..seeds {
        let env = |k: &str, d: f64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
        let cfg = SearchConfig::default()
            .with_seed(seed)
            .with_budget(budget)
            .unwrap()
            .with_swarm_fraction(env("SF", 0.8))
            .unwrap()
            .with_polish_count(env("PC", 3.0) as usize)
            .unwrap()
            .with_polish_distinct(env("PD", 0.05))
            .unwrap()
            .with_swarm_size(env("SS", 40.0) as usize)
            .unwrap();
        let t = Instant::now();
        let r = search(&ev, cfg, &mut RunControl::default()).expect("search");
        let secs = t.elapsed().as_secs_f64();
        let a = ev.assess(&r.best_point);
        println!("{seed:>4} {:>12.6} {:>8} {:>8.3}   (engine J {:.6})", a.terms.total, r.evaluations, secs, r.best_cost);
    }
}
