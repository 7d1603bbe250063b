//! `mountopt response FILE [--json] [--out DIR]`: the forced response to the engine's own
//! excitation (`[excitation]`) over the speed range; prints the idle table (or the JSON),
//! optionally writes `response.json`, `response.csv` and `response-force.svg`.

use super::{check_out_dir, InputError};
use anyhow::Context;
use std::path::Path;

/// Sweep, print, write.
pub fn response(file: &Path, json: bool, out: Option<&Path>) -> anyhow::Result<()> {
    check_out_dir(out)?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    for w in &problem.warnings {
        eprintln!("warning: {w}");
    }
    let excitation = problem.excitation.as_ref().ok_or_else(|| {
        InputError::Argument(format!(
            "problem file `{}`: `excitation`: the response needs an [excitation] section (README \"Excitation\")",
            file.display()
        ))
    })?;
    let sweep = mountopt::response::sweep::run(&problem, excitation).map_err(|e| {
        InputError::Argument(format!(
            "problem file `{}`: `excitation`: {e}",
            file.display()
        ))
    })?;
    let files = mountopt::response::output::outputs(&problem, excitation, &sweep)
        .with_context(|| format!("writing the response of {}", file.display()))?;
    if let Some(dir) = out {
        mountopt::io::write_outputs(dir, &files)?;
    }
    if json {
        let doc = files
            .iter()
            .find(|f| f.name == "response.json")
            .expect("response.json");
        println!("{}", String::from_utf8_lossy(&doc.contents));
    } else {
        print!(
            "{}",
            mountopt::response::output::idle_table(&problem, excitation, &sweep)
        );
    }
    Ok(())
}
