//! The one output layer: the library returns its files as named [`Output`]s (a file
//! name and its bytes), and [`write_outputs`] puts them down in a directory, each file
//! atomically: written to a temporary file in the target directory, flushed to disk,
//! then renamed over the target, so a reader (or an interrupted run) never sees a
//! half-written file. The file's mode is `0o666` less the process umask (as a plain
//! `File::create` gives), not the `0o600` of a bare temporary file.
//!
//! CSV outputs are built with the `csv` crate ([`csv_bytes`]): a field is quoted only
//! when it must be (a comma, a quote or a line break in it; and a record's only field
//! when it is empty). The shipped examples' names need no quotes, so their bytes are as
//! before; a mount named `front, left` is now one quoted field, not two.

use std::io::Write;
use std::path::{Path, PathBuf};

/// One output file of a command: its name (relative to the output directory) and contents.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Output {
    /// File name, e.g. `"summary.json"`.
    pub name: String,
    /// The bytes written.
    pub contents: Vec<u8>,
}

impl Output {
    /// An output named `name` with `contents`.
    pub fn new(name: impl Into<String>, contents: impl Into<Vec<u8>>) -> Self {
        Self {
            name: name.into(),
            contents: contents.into(),
        }
    }

    /// A pretty-printed JSON output. A non-finite number in `value` (which JSON would
    /// carry as `null`) is an error naming the file and the key path
    /// ([`crate::finite::check_value`]).
    pub fn json<T: serde::Serialize + ?Sized>(
        name: impl Into<String>,
        value: &T,
    ) -> serde_json::Result<Self> {
        let name = name.into();
        crate::finite::check_value(value).map_err(|e| {
            <serde_json::Error as serde::ser::Error>::custom(format!("{name}: {e}"))
        })?;
        Ok(Self::new(name, serde_json::to_string_pretty(value)?))
    }
}

/// Writing an output failed: which file, and why.
#[derive(Debug, thiserror::Error)]
#[error("writing `{}`", path.display())]
pub struct WriteError {
    /// The file (or the directory that could not be created).
    pub path: PathBuf,
    /// The error.
    #[source]
    pub source: std::io::Error,
}

/// Rendering an output failed (serialisation; not expected for finite results).
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// JSON serialisation.
    #[error("serialising JSON")]
    Json(#[from] serde_json::Error),
    /// CSV writing.
    #[error("writing CSV")]
    Csv(#[from] csv::Error),
    /// Rendering a plot.
    #[error("plotting: {0}")]
    Plot(String),
    /// Other (a message).
    #[error("{0}")]
    Other(String),
}

/// Create `dir` (and its parents) if needed, then write every output into it atomically
/// (each file on its own: temporary file + rename), in order. Every CSV and TOML output is
/// checked first for non-finite numbers ([`crate::finite::check_bytes`]); if one has any,
/// nothing is written and the error names the file and the cell or key.
pub fn write_outputs(dir: &Path, outputs: &[Output]) -> Result<(), WriteError> {
    for o in outputs {
        crate::finite::check_bytes(&o.name, &o.contents).map_err(|e| WriteError {
            path: dir.join(&o.name),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        })?;
    }
    std::fs::create_dir_all(dir).map_err(|source| WriteError {
        path: dir.to_path_buf(),
        source,
    })?;
    for o in outputs {
        let path = dir.join(&o.name);
        write_atomic(&path, &o.contents).map_err(|source| WriteError { path, source })?;
    }
    Ok(())
}

/// Write `bytes` to `path` atomically (temporary file in the same directory + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Write `path` atomically from a writer: `fill` streams the contents (buffered) into a
/// temporary file in the same directory, which is then flushed and renamed over `path`.
/// If `fill` fails, the temporary file is removed and `path` is untouched. For outputs
/// too large to hold in memory (e.g. every sample of a sweep).
pub fn write_atomic_with<F>(path: &Path, fill: F) -> std::io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    let dir = dir.unwrap_or_else(|| Path::new("."));
    let mut builder = tempfile::Builder::new();
    builder.prefix(".mountopt-").suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // Created with open(2)'s mode 0o666, so the umask applies as for a plain file.
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir)?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file());
        fill(&mut w)?;
        w.flush()?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// A CSV document from its header and rows, written with the `csv` crate (fields quoted
/// only where needed).
pub fn csv_bytes<H, R, I, S>(header: H, rows: R) -> Result<Vec<u8>, csv::Error>
where
    H: IntoIterator,
    H::Item: AsRef<[u8]>,
    R: IntoIterator<Item = I>,
    I: IntoIterator<Item = S>,
    S: AsRef<[u8]>,
{
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(r)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn failed_fill_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"old").unwrap();
        let r = write_atomic_with(&p, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("stopped"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn outputs_go_into_a_new_directory() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("x/y");
        let outs = [Output::new("a.csv", "a\n"), Output::new("b.json", "{}")];
        write_outputs(&d, &outs).unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "a\n");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
    }

    #[cfg(unix)]
    #[test]
    fn mode_follows_the_umask_not_0600() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.txt");
        write_atomic(&p, b"x").unwrap();
        let plain = dir.path().join("plain.txt");
        std::fs::write(&plain, b"x").unwrap();
        let mode = |q: &Path| std::fs::metadata(q).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&p), mode(&plain));
    }

    #[test]
    fn csv_quotes_only_where_needed() {
        let b = csv_bytes(["name", "x"], [["front, left", "1"], ["rear", "2"]]).unwrap();
        assert_eq!(
            String::from_utf8(b).unwrap(),
            "name,x\n\"front, left\",1\nrear,2\n"
        );
    }
}
