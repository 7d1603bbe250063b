//! The subcommands of the `mountopt` binary: each parses nothing itself (clap did),
//! calls the library, prints, hands the library's named outputs to
//! [`mountopt::io::write_outputs`], and maps bad input to [`InputError`] (exit code 2).

pub mod analyze;
pub mod export;
pub mod optimize;
pub mod report;
pub mod response;
pub mod robust;
pub mod spec;
pub mod vehicle;

use mountopt::error::ProblemError;
use std::path::Path;

/// An error that maps to exit code 2: bad problem file or bad arguments.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error(transparent)]
    Problem(#[from] ProblemError),
    #[error("{0}")]
    Argument(String),
}

/// `--out DIR` must be a directory or not exist yet; checked before any work is done.
pub fn check_out_dir(dir: Option<&Path>) -> Result<(), InputError> {
    match dir {
        Some(d) if d.exists() && !d.is_dir() => Err(InputError::Argument(format!(
            "--out `{}`: expected a directory (or a path to create), found an existing file",
            d.display()
        ))),
        _ => Ok(()),
    }
}
