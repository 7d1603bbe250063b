//! Quality probe: 10-D Rosenbrock (x = −5 + 10u), 40 particles, 80 000 evaluations,
//! seeds 0–9. Prints, per seed, the best cost of one SPSO-2011 swarm run through
//! argmin's Executor (no restarts; default radius law and uniform-in-volume), of
//! argmin 0.11's own `ParticleSwarm` on the same box (ChaCha8 seeded the same way),
//! and of the full default strategy (multi-start swarm + Nelder–Mead polish).
//!
//! `cargo run --release --example swarm_probe`

use argmin::core::Executor;
use mountopt::search::testfns::Rosenbrock;
use mountopt::search::{search, Evaluator, RadiusLaw, RunControl, SearchConfig, Spso, SpsoConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let f = Rosenbrock { dim: 10 };
    let budget = 80_000u64;
    println!("seed  swarm_best_f (default)  swarm_best_f (volume)   argmin_pso_best_f       strategy_best_f         strategy_evals  swarms");
    let (mut worst_swarm, mut worst_strategy) = (0.0f64, 0.0f64);
    for seed in 0..10u64 {
        let swarm_best = swarm_only(&f, seed, budget, RadiusLaw::UniformRadius)?;
        let volume_best = swarm_only(&f, seed, budget, RadiusLaw::UniformVolume)?;
        let argmin_best = argmin_pso(seed, budget)?;

        let config = SearchConfig::default()
            .with_seed(seed)
            .with_budget(budget)?;
        let r = search(&f, config, &mut RunControl::new())?;
        let swarms = r.phases.iter().filter(|p| p.kind.name() == "swarm").count();
        println!(
            "{seed:>4}  {swarm_best:<22.6e}  {volume_best:<22.6e}  {argmin_best:<22.6e}  {:<22.6e}  {:>14}  {swarms:>6}",
            r.best_cost, r.evaluations
        );
        worst_swarm = worst_swarm.max(swarm_best);
        worst_strategy = worst_strategy.max(r.best_cost);
    }
    println!("worst over seeds: swarm {worst_swarm:.3e}, strategy {worst_strategy:.3e}");
    Ok(())
}

/// One swarm through argmin's Executor, no stagnation stop:
/// 40 (init) + 1999 × 40 = 80 000 evaluations.
fn swarm_only(
    f: &Rosenbrock,
    seed: u64,
    budget: u64,
    radius_law: RadiusLaw,
) -> Result<f64, Box<dyn std::error::Error>> {
    let cfg = SpsoConfig {
        stall_iterations: u64::MAX,
        radius_law,
        ..SpsoConfig::default()
    };
    let solver = Spso::new(10, cfg, seed, 0)?;
    let res = Executor::new(Evaluator::with_defaults(f)?, solver)
        .configure(|s| s.max_iters(budget / 40 - 1))
        .ctrlc(false)
        .run()?;
    assert_eq!(res.problem().counts["cost_count"], budget);
    Ok(res.state().get_best_cost())
}

struct RosenbrockCost;

impl argmin::core::CostFunction for RosenbrockCost {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(Rosenbrock::value(u))
    }
}

/// argmin 0.11's `ParticleSwarm` on [0,1]^10, 40 particles, 40 + 1999 × 40 evaluations.
fn argmin_pso(seed: u64, budget: u64) -> Result<f64, Box<dyn std::error::Error>> {
    use argmin::solver::particleswarm::ParticleSwarm;
    use rand::SeedableRng;
    let solver = ParticleSwarm::new((vec![0.0; 10], vec![1.0; 10]), 40)
        .with_rng_generator(rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    let res = Executor::new(RosenbrockCost, solver)
        .configure(|s| s.max_iters(budget / 40 - 1))
        .ctrlc(false)
        .run()?;
    assert_eq!(res.problem().counts["cost_count"], budget);
    Ok(res.state().get_best_cost())
}
