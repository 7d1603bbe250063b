//! `mountopt export FILE --format nastran|calculix [--vehicle] --out DIR`: the FE deck
//! of the 6-DOF powertrain (or, with `--vehicle`, the stage-4 complete vehicle) for
//! Nastran or CalculiX. Bad input (problem file, format, a missing `[vehicle]`, a
//! section the format cannot take) is an [`InputError`] (exit 2), with nothing written.

use super::{check_out_dir, InputError};
use mountopt::export::{self, DeckInfo, ExportError, Format};
use std::path::Path;

/// Writes `DIR/powertrain.{bdf,inp}` or `DIR/vehicle.{bdf,inp}` and prints its path.
pub fn export(file: &Path, format: &str, vehicle: bool, out: &Path) -> anyhow::Result<()> {
    check_out_dir(Some(out))?;
    let format = Format::parse(format).ok_or_else(|| {
        InputError::Argument(format!(
            "--format `{format}`: expected `nastran` or `calculix`"
        ))
    })?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let info = DeckInfo::new(file.display().to_string());
    let files = export::export(&problem, format, vehicle, &info).map_err(|e| match e {
        ExportError::Vehicle(mountopt::vehicle::spec::VehicleError::Eigen(_)) => {
            anyhow::Error::new(e).context(format!("exporting {}", file.display()))
        }
        e => InputError::Argument(format!("problem file `{}`: {e}", file.display())).into(),
    })?;
    mountopt::io::write_outputs(out, &files)?;
    for f in &files {
        println!("wrote {}", out.join(&f.name).display());
    }
    Ok(())
}
