//! `mountopt spec FILE [--out DIR]`: the supplier specification of a problem file's
//! layout (e.g. an optimize `best.toml`): per mount a sheet as CSV, JSON and a printable
//! HTML page, and an index ([`mountopt::spec`]).

use super::{check_out_dir, InputError};
use anyhow::Context;
use std::path::Path;

/// Write the specification of `file`'s layout into `out` (default `results/<name>-spec/`).
pub fn spec(file: &Path, out: Option<&Path>) -> anyhow::Result<()> {
    check_out_dir(out)?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let tolerances = problem.tolerance.as_ref().map(|t| &t.tolerances);
    let input = mountopt::spec::SpecInput::of_problem(&problem, tolerances);
    let spec =
        mountopt::spec::build(&input).with_context(|| format!("specifying {}", file.display()))?;
    let files = mountopt::spec::outputs(&spec)?;
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => Path::new("results").join(format!("{}-spec", problem.name)),
    };
    mountopt::io::write_outputs(&dir, &files)?;
    println!(
        "supplier specification of {} ({} mounts): {} files in {} (open index.html)",
        problem.name,
        spec.mounts.len(),
        files.len(),
        dir.display()
    );
    Ok(())
}
