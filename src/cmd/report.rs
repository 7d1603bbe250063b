//! `mountopt report DIR… [--out FILE] [--pdf]`, and the `--report` flag of the other
//! commands (the page of their own `--out` directory, written as `report.html` there).
//! A directory that is not a mountopt output, or a broken file in it, is an
//! [`InputError`] (exit 2); so is `--pdf` without Chromium, checked before anything is
//! written.

use super::InputError;
use anyhow::Context;
use mountopt::html::{self, pdf, HtmlError};
use std::path::{Path, PathBuf};

fn input(e: HtmlError) -> anyhow::Error {
    if e.is_input() {
        InputError::Argument(format!("report: {e}")).into()
    } else {
        anyhow::Error::new(e).context("writing the report")
    }
}

/// Write the page of `dirs` to `out` (default `DIRS[0]/report.html`), and with `pdf`
/// the same page printed to PDF beside it (`.pdf` in place of the extension).
pub fn report(dirs: &[PathBuf], out: Option<&Path>, pdf: bool) -> anyhow::Result<()> {
    let browser = if pdf {
        Some(pdf::find_chromium().map_err(|e| InputError::Argument(e.to_string()))?)
    } else {
        None
    };
    let file = match out {
        Some(f) => f.to_path_buf(),
        None => dirs[0].join(html::REPORT_FILE),
    };
    if file.is_dir() {
        return Err(InputError::Argument(format!(
            "--out `{}`: expected a file name for the page, found a directory",
            file.display()
        ))
        .into());
    }
    let text = html::html(dirs).map_err(input)?;
    mountopt::io::write_atomic(&file, text.as_bytes())
        .with_context(|| format!("writing `{}`", file.display()))?;
    println!("report: {}", file.display());
    if let Some(b) = browser {
        let target = file.with_extension("pdf");
        pdf::print(&b, &file, &target)?;
        println!("report: {}", target.display());
    }
    Ok(())
}

/// The `--report` of a command: `report.html` in its output directory `dir`.
pub fn write_in(dir: &Path) -> anyhow::Result<()> {
    let out = html::output(&[dir.to_path_buf()], html::REPORT_FILE).map_err(input)?;
    mountopt::io::write_outputs(dir, &[out])?;
    eprintln!("report: {}", dir.join(html::REPORT_FILE).display());
    Ok(())
}
