//! Reading input files (problem files, supplier catalogues) with a bound on their size.
//!
//! A problem file is parsed whole, and the TOML parser's memory is many times the text
//! (a 50 MB file peaked at 3.9 GB), so no input file is read past
//! [`max_input_bytes`]: [`DEFAULT_MAX_INPUT_BYTES`] unless the environment variable
//! [`MAX_INPUT_BYTES_ENV`] says otherwise. The read itself is bounded
//! ([`std::io::Read::take`]), so a path naming an endless file (`/dev/zero`, a pipe) ends
//! with an error, not with the memory exhausted. Problem files must be UTF-8; an invalid
//! byte is reported with its line, column and byte offset.

use std::io::Read;
use std::path::Path;

/// Default largest input file, bytes (4 MiB). The shipped problems are about 10 kB and
/// a frame of a thousand nodes about 100 kB; 4 MiB keeps the parser's peak memory
/// (tens of times the text) in the hundreds of MB.
pub const DEFAULT_MAX_INPUT_BYTES: u64 = 4 * 1024 * 1024;

/// Environment variable that sets the largest input file, in bytes (a positive integer).
pub const MAX_INPUT_BYTES_ENV: &str = "MOUNTOPT_MAX_INPUT_BYTES";

/// Why an input file could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// The operating system's error, or the file exceeds the size limit (a message
    /// stating the limit and how to raise it).
    Io(std::io::Error),
    /// The file is not UTF-8 text: where the first invalid byte is.
    Utf8(String),
}

/// The largest input file in bytes: [`MAX_INPUT_BYTES_ENV`] if set, else
/// [`DEFAULT_MAX_INPUT_BYTES`].
pub fn max_input_bytes() -> Result<u64, String> {
    match std::env::var(MAX_INPUT_BYTES_ENV) {
        Err(_) => Ok(DEFAULT_MAX_INPUT_BYTES),
        Ok(v) => match v.trim().parse::<u64>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(format!(
                "{MAX_INPUT_BYTES_ENV} = {v:?}: expected a positive whole number of bytes"
            )),
        },
    }
}

/// The bytes of `path`, at most [`max_input_bytes`] of them (else an error stating the
/// limit and how to raise it).
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, std::io::Error> {
    let limit = max_input_bytes().map_err(std::io::Error::other)?;
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::other(format!(
            "the file is larger than the input limit of {limit} bytes; \
             set {MAX_INPUT_BYTES_ENV} to a larger number of bytes to read it"
        )));
    }
    Ok(bytes)
}

/// The text of `path` ([`read_bytes`], then UTF-8 with the position of a bad byte).
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    let bytes = read_bytes(path).map_err(ReadError::Io)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        // Valid UTF-8 up to `at`: count characters, not bytes.
        let column = String::from_utf8_lossy(&before[start..]).chars().count() + 1;
        ReadError::Utf8(format!(
            "invalid UTF-8 at line {line}, column {column} (byte {at}): problem files must be UTF-8 text"
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utf8_error_gives_line_column_and_byte() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.toml");
        std::fs::write(&p, b"a = 1\nb = \"\xc3\xa9\xff\"\n").unwrap();
        let ReadError::Utf8(m) = read_text(&p).unwrap_err() else {
            panic!("expected a UTF-8 error")
        };
        assert!(m.contains("line 2, column 7 (byte 13)"), "{m}");
    }
}
