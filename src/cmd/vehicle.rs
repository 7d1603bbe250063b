//! `mountopt vehicle FILE [--stages] [--json] [--out DIR]`: the powertrain on the full
//! vehicle (frame, suspension, tyres; thesis chapters 6–7). Bad `[vehicle]` input (and a
//! free rigid-body mode) is an [`InputError`] (exit 2).

use super::{check_out_dir, InputError};
use mountopt::vehicle::report;
use mountopt::vehicle::spec::VehicleError;
use std::path::Path;

fn input(file: &Path, e: VehicleError) -> anyhow::Error {
    match e {
        VehicleError::Eigen(_) => {
            anyhow::Error::new(e).context(format!("solving {}", file.display()))
        }
        e => InputError::Argument(format!("problem file `{}`: {e}", file.display())).into(),
    }
}

/// Runs the stages (all four for both frame variants with `stages`, else stage 4 of the
/// file's variant) and the transmissibility; prints text or JSON; optionally writes
/// `stages.csv`, `modes.csv`, `transmissibility.csv` (file's variant),
/// `transmissibility_<frame>.csv`, `transmitted_force_<frame>.csv`,
/// `transmissibility_<frame>.svg` and `vehicle.json` into `out`; with `[excitation]` also
/// the forced response on the vehicle (`vehicle_response.csv`, `.json`, `isolation.svg`).
pub fn vehicle(file: &Path, stages: bool, json: bool, out: Option<&Path>) -> anyhow::Result<()> {
    check_out_dir(out)?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let v = problem
        .vehicle
        .as_ref()
        .ok_or_else(|| input(file, VehicleError::NoVehicleSection))?;
    let rep = report::evaluate(&problem, v, stages).map_err(|e| input(file, e))?;
    // Nothing non-finite is printed or written, whatever the output form.
    mountopt::finite::check_value(&rep).map_err(|e| {
        anyhow::Error::new(e).context(format!(
            "solving {}: the results are not finite",
            file.display()
        ))
    })?;
    // With [excitation]: the engine's orders on the vehicle (isolation per mount).
    let forced = match &problem.excitation {
        Some(e) => {
            Some(mountopt::vehicle::forced_sweep::run(&problem, v, e).map_err(|e| input(file, e))?)
        }
        None => None,
    };
    if let Some(dir) = out {
        let mut files = report::outputs(&rep, v.variant)?;
        if let Some(f) = &forced {
            files.extend(
                mountopt::vehicle::forced_sweep::outputs(&problem.name, f)
                    .map_err(|e| anyhow::anyhow!("writing the forced response: {e}"))?,
            );
        }
        mountopt::io::write_outputs(dir, &files)?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rep)?);
    } else {
        print!("{}", report::text(&rep));
        if let Some(f) = &forced {
            print!("\n{}", mountopt::vehicle::forced_sweep::idle_table(f));
        }
    }
    Ok(())
}
