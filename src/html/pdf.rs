//! Printing a written report page to PDF through headless Chromium:
//! `chromium --headless --no-sandbox --disable-gpu --disable-background-networking
//! --no-pdf-header-footer --print-to-pdf=TMP file://PAGE`, into a temporary file in the
//! target's directory, renamed over the target when Chromium succeeded (so a failed
//! print leaves no half-written PDF). The page's print style sets A4 portrait, one
//! section per page.
//!
//! The browser is `$MOUNTOPT_CHROMIUM` when set, else the first of [`CANDIDATES`] on
//! `PATH`; [`find_chromium`] says which, or that none is installed.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Browser executables looked for on `PATH`, in order.
pub const CANDIDATES: [&str; 4] = ["chromium", "chromium-browser", "google-chrome", "chrome"];

/// Printing failed.
#[derive(Debug, thiserror::Error)]
pub enum PdfError {
    /// No browser found.
    #[error(
        "--pdf: headless Chromium not found (looked for $MOUNTOPT_CHROMIUM, then {} on PATH); \
         install it (Debian: `apt-get install chromium`) or set MOUNTOPT_CHROMIUM to the browser",
        CANDIDATES.join(", ")
    )]
    NotFound,
    /// The browser could not be run, or failed.
    #[error("--pdf: `{}` failed printing `{}`: {message}", browser.display(), page.display())]
    Failed {
        /// The browser.
        browser: PathBuf,
        /// The page.
        page: PathBuf,
        /// What went wrong (exit status and stderr, or the I/O error).
        message: String,
    },
}

/// The browser to print with: `$MOUNTOPT_CHROMIUM`, else the first candidate on `PATH`.
pub fn find_chromium() -> Result<PathBuf, PdfError> {
    if let Some(p) = std::env::var_os("MOUNTOPT_CHROMIUM") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(PdfError::NotFound)
        };
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for c in CANDIDATES {
            let p = dir.join(c);
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(PdfError::NotFound)
}

/// Print the HTML file `page` to `pdf` with `browser`.
pub fn print(browser: &Path, page: &Path, pdf: &Path) -> Result<(), PdfError> {
    let fail = |message: String| PdfError::Failed {
        browser: browser.to_path_buf(),
        page: page.to_path_buf(),
        message,
    };
    let page_abs = std::fs::canonicalize(page).map_err(|e| fail(e.to_string()))?;
    // Chromium prints into a scratch directory (its profile lives there too); the bytes
    // then go through the one atomic writer.
    let scratch = tempfile::tempdir().map_err(|e| fail(e.to_string()))?;
    let tmp = scratch.path().join("page.pdf");
    let out = Command::new(browser)
        .arg("--headless")
        .arg("--no-sandbox")
        .arg("--disable-gpu")
        .arg("--disable-background-networking")
        .arg("--no-first-run")
        .arg("--no-pdf-header-footer")
        .arg(format!(
            "--user-data-dir={}",
            scratch.path().join("profile").display()
        ))
        .arg(format!("--print-to-pdf={}", tmp.display()))
        .arg(format!("file://{}", page_abs.display()))
        .output()
        .map_err(|e| fail(e.to_string()))?;
    let bytes = std::fs::read(&tmp).unwrap_or_default();
    if !out.status.success() || !bytes.starts_with(b"%PDF") {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        return Err(fail(format!(
            "{} (no PDF written); last stderr lines: {}",
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        )));
    }
    crate::io::write_atomic(pdf, &bytes)
        .map_err(|e| fail(format!("writing `{}`: {e}", pdf.display())))
}
