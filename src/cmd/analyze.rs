//! `mountopt analyze FILE [--json] [--out DIR]`.

use super::{check_out_dir, InputError};
use anyhow::Context;
use std::path::Path;

/// Analyse one layout; print the report or JSON; optionally write `analysis.json` and
/// `modes.csv`.
pub fn analyze(file: &Path, json: bool, out: Option<&Path>) -> anyhow::Result<()> {
    check_out_dir(out)?;
    let problem = mountopt::problem::load(file).map_err(InputError::Problem)?;
    let analysis = mountopt::analysis::analyze(&problem)
        .with_context(|| format!("analysing {}", file.display()))?;
    for w in &analysis.warnings {
        eprintln!("warning: {w}");
    }
    let json_text = serde_json::to_string_pretty(&analysis)?;
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating output directory {}", dir.display()))?;
        let csv = mountopt::report::modes_csv(&analysis)?;
        mountopt::io::write_atomic(&dir.join("analysis.json"), json_text.as_bytes())
            .with_context(|| format!("writing {}", dir.join("analysis.json").display()))?;
        mountopt::io::write_atomic(&dir.join("modes.csv"), &csv)
            .with_context(|| format!("writing {}", dir.join("modes.csv").display()))?;
    }
    if json {
        println!("{json_text}");
    } else {
        let text = mountopt::report::text(&analysis);
        // Warnings already went to stderr; keep stdout to the report proper.
        for line in text.lines().filter(|l| !l.starts_with("warning: ")) {
            println!("{line}");
        }
    }
    Ok(())
}
