//! `mountopt analyze FILE [--json] [--out DIR]`.

use super::{check_out_dir, InputError};
use anyhow::Context;
use std::path::Path;

/// Analyse one layout; print the report or JSON; optionally write `analysis.json` and
/// `modes.csv`.
pub fn analyze(file: &Path, json: bool, out: Option<&Path>) -> anyhow::Result<()> {
    check_out_dir(out)?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    let mut analysis =
        match mountopt::analysis::analyze_with_limits(&problem, &problem.frequency_limits()) {
            // A mode without a fixed point is a property of the problem's rate models.
            Err(mountopt::error::SolveError::ModalRates(e)) => {
                return Err(InputError::Argument(format!(
                    "`{}`: `criteria.modal_rates`: {e}",
                    file.display()
                ))
                .into())
            }
            r => r.with_context(|| format!("analysing {}", file.display()))?,
        };
    if let Some(cases) = &problem.load_cases {
        // A case without equilibrium is a property of the problem's loads and curves.
        match mountopt::analysis::add_load_cases(&mut analysis, &problem, cases) {
            Err(mountopt::error::SolveError::LoadCase(e)) => {
                return Err(
                    InputError::Argument(format!("`{}`: `load_case`: {e}", file.display())).into(),
                )
            }
            r => r.with_context(|| format!("analysing {}", file.display()))?,
        }
    }
    // Nothing non-finite is printed or written, whatever the output form.
    mountopt::finite::check_value(&analysis)
        .with_context(|| format!("analysing {}: the results are not finite", file.display()))?;
    for w in &analysis.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(dir) = out {
        let mut files = mountopt::report::outputs(&analysis)?;
        files.extend(mountopt::rate_curves::outputs(&problem, &analysis)?);
        mountopt::io::write_outputs(dir, &files)?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&analysis)?);
    } else {
        let text = mountopt::report::text(&analysis);
        // Warnings already went to stderr; keep stdout to the report proper.
        for line in text.lines().filter(|l| !l.starts_with("warning: ")) {
            println!("{line}");
        }
    }
    Ok(())
}
