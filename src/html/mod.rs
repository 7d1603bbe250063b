//! `mountopt report`: one self-contained, offline HTML page from the output directories
//! of any command (`analyze --out`, `optimize`, `robust` / `merge`, `vehicle --out`).
//!
//! Each directory is recognised by its main file ([`read::detect`]: `analysis.json`,
//! `summary.json`, `robust.json`, `vehicle.json`; a directory may hold several) and
//! read tolerantly ([`read`]: unknown fields are ignored, optional ones defaulted, so a
//! newer output still renders). Its pages are built as plain data ([`page::Section`]s of
//! paragraphs, facts, tables and SVG plots from [`plots`]) and rendered through the
//! `minijinja` template `page.html` ([`page::render`]).
//!
//! The page loads nothing: every style is inline, there is no script, no font and no
//! image file, and its Content-Security-Policy forbids any fetch; the SVGs carry no
//! namespace URL. Every plot is an `<svg>` whose first child is a `<title>` naming it
//! ([`plot_titles`] lists them per directory, in page order). Each section prints on
//! one A4 page; `<meta name="mountopt-pages">` gives that count.
//!
//! [`pdf`] prints a written page to PDF through headless Chromium.

pub mod analyze;
pub mod optimize;
pub mod page;
pub mod pdf;
pub mod plots;
pub mod read;
pub mod robust;
pub mod vehicle;

use crate::io::Output;
use read::Kind;
use std::path::{Path, PathBuf};

/// The report's file name in a command's output directory.
pub const REPORT_FILE: &str = "report.html";

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum HtmlError {
    /// The path is not a directory.
    #[error("`{}`: expected an output directory of mountopt, found no directory", .0.display())]
    NotADirectory(PathBuf),
    /// The directory holds none of the outputs the report reads.
    #[error(
        "`{}`: expected a mountopt output directory (with analysis.json, summary.json, \
         robust.json or vehicle.json), found none of them",
        .0.display()
    )]
    NotAnOutput(PathBuf),
    /// A file could not be read.
    #[error("cannot read `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A file does not parse (or misses a field the report needs).
    #[error("`{}`: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Key path (JSON) or row and column (CSV), and what was expected.
        message: String,
    },
    /// A plot could not be drawn.
    #[error("plotting: {0}")]
    Plot(String),
    /// The template failed.
    #[error("rendering the page: {0}")]
    Template(#[from] minijinja::Error),
}

impl HtmlError {
    /// Whether the error is the input's (a missing, foreign or broken directory or
    /// file), as opposed to a failure of the report itself.
    pub fn is_input(&self) -> bool {
        !matches!(self, HtmlError::Plot(_) | HtmlError::Template(_))
    }
}

fn label(dir: &Path) -> String {
    dir.display().to_string()
}

/// The sections of one directory (every kind found in it, in [`Kind::ALL`] order).
pub fn sections(dir: &Path) -> Result<Vec<page::Section>, HtmlError> {
    let mut out = Vec::new();
    for kind in read::detect(dir)? {
        let l = label(dir);
        out.extend(match kind {
            Kind::Analyze => {
                let a: read::Analysis = read::json(&dir.join(kind.marker()))?;
                analyze::sections(&a, &l)?
            }
            Kind::Optimize => optimize::sections(dir, &l)?,
            Kind::Robust => robust::sections(dir, &l)?,
            Kind::Vehicle => vehicle::sections(dir, &l)?,
        });
    }
    Ok(out)
}

/// The titles of the plots a report of `dir` draws, in page order.
pub fn plot_titles(dir: &Path) -> Result<Vec<String>, HtmlError> {
    let mut t = Vec::new();
    for kind in read::detect(dir)? {
        let file = dir.join(kind.marker());
        match kind {
            Kind::Analyze => t.extend(analyze::plot_titles(&read::json(&file)?)),
            Kind::Optimize => {
                let s: read::Summary = read::json(&file)?;
                let best = optimize::best_analysis(dir);
                t.extend(optimize::plot_titles(&s, best.as_ref()));
            }
            Kind::Robust => t.extend(robust::plot_titles(&read::json(&file)?)),
            Kind::Vehicle => t.extend(vehicle::plot_titles(&read::json(&file)?, dir)),
        }
    }
    Ok(t)
}

/// The page of `dirs` as HTML text.
pub fn html(dirs: &[PathBuf]) -> Result<String, HtmlError> {
    let mut sections = Vec::new();
    let mut kinds = Vec::new();
    for d in dirs {
        kinds.extend(read::detect(d)?.into_iter().map(Kind::command));
        sections.extend(self::sections(d)?);
    }
    kinds.dedup();
    let page = page::Page {
        title: format!("mountopt report: {}", kinds.join(", ")),
        sources: dirs.iter().map(|d| label(d)).collect(),
        version: env!("CARGO_PKG_VERSION"),
        sections,
    };
    Ok(page::render(&page)?)
}

/// The page of `dirs` as an output named `name`.
pub fn output(dirs: &[PathBuf], name: &str) -> Result<Output, HtmlError> {
    Ok(Output::new(name, html(dirs)?))
}
