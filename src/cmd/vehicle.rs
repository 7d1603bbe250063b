//! `mountopt vehicle FILE [--stages] [--json] [--out DIR]`: the powertrain on the full
//! vehicle (frame, suspension, tyres; thesis chapters 6–7). Bad `[vehicle]` input (and a
//! free rigid-body mode) is an [`InputError`] (exit 2).

use super::{check_out_dir, InputError};
use anyhow::Context;
use mountopt::vehicle::report;
use mountopt::vehicle::spec::{VehicleError, VehicleModel};
use std::path::Path;

fn input(file: &Path, e: VehicleError) -> anyhow::Error {
    match e {
        VehicleError::Eigen(_) => {
            anyhow::Error::new(e).context(format!("solving {}", file.display()))
        }
        e => InputError::Argument(format!("{}: {e}", file.display())).into(),
    }
}

/// Runs the stages (all four for both frame variants with `stages`, else stage 4 of the
/// file's variant) and the transmissibility; prints text or JSON; optionally writes
/// `stages.csv`, `modes.csv`, `transmissibility.csv` (file's variant),
/// `transmissibility_<frame>.csv`, `transmitted_force_<frame>.csv`,
/// `transmissibility_<frame>.svg` and `vehicle.json` into `out`.
pub fn vehicle(file: &Path, stages: bool, json: bool, out: Option<&Path>) -> anyhow::Result<()> {
    check_out_dir(out)?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let v = VehicleModel::from_problem(&problem).map_err(|e| input(file, e))?;
    let rep = report::evaluate(&problem, &v, stages).map_err(|e| input(file, e))?;
    let json_text = serde_json::to_string_pretty(&rep)?;
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating output directory {}", dir.display()))?;
        let write = |name: &str, text: &[u8]| {
            mountopt::io::write_atomic(&dir.join(name), text)
                .with_context(|| format!("writing {}", dir.join(name).display()))
        };
        write("vehicle.json", json_text.as_bytes())?;
        write("stages.csv", report::stages_csv(&rep).as_bytes())?;
        write("modes.csv", report::modes_csv(&rep).as_bytes())?;
        let chosen = mountopt::vehicle::coupled::variant_name(v.variant);
        for t in &rep.transmissibility {
            let ratio = report::sweep_csv(t, false);
            if t.frame == chosen {
                write("transmissibility.csv", ratio.as_bytes())?;
            }
            write(
                &format!("transmissibility_{}.csv", t.frame),
                ratio.as_bytes(),
            )?;
            write(
                &format!("transmitted_force_{}.csv", t.frame),
                report::sweep_csv(t, true).as_bytes(),
            )?;
            let svg = dir.join(format!("transmissibility_{}.svg", t.frame));
            report::plot_svg(t, rep.idle_firing_hz, rep.isolation_limit_hz, &svg)
                .map_err(|e| anyhow::anyhow!("plotting {}: {e}", svg.display()))?;
        }
    }
    if json {
        println!("{json_text}");
    } else {
        print!("{}", report::text(&rep));
    }
    Ok(())
}
