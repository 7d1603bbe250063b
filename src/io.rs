//! The one output layer: the library returns its files as named [`Output`]s (a file
//! name and its bytes), and [`write_outputs`] puts them down in a directory, each file
//! atomically: written to a temporary file in the target directory, flushed to disk,
//! then renamed over the target, so a reader (or an interrupted run) never sees a
//! half-written file. The file's mode is `0o666` less the process umask (as a plain
//! `File::create` gives), not the `0o600` of a bare temporary file.
//!
//! A run that writes a directory over time (`optimize`'s checkpoints, `robust`'s shard
//! files) holds a [`DirLock`] on it for the whole run: an advisory lock (`File::try_lock`,
//! `flock` on Unix) on the file `DIR/.lock`. A second run on the same directory gets
//! [`LockError::Busy`] at once; the operating system releases the lock when the holder
//! ends, however it ends, so a killed run never leaves a stale lock. The holder removes
//! `.lock` when it lets go (and the directory too if it created it and left it empty),
//! so a run that fails before writing leaves nothing behind.
//!
//! CSV outputs are built with the `csv` crate ([`csv_bytes`]): a field is quoted only
//! when it must be (a comma, a quote or a line break in it; and a record's only field
//! when it is empty). The shipped examples' names need no quotes, so their bytes are as
//! before; a mount named `front, left` is now one quoted field, not two.

use std::fs::{File, OpenOptions, TryLockError};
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

/// Create `dir` (and its parents, and the directory of a name such as `spec/index.html`)
/// if needed, then write every output into it atomically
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
        // A name with a directory (`spec/index.html`) gets its directory.
        if let Some(sub) = path.parent().filter(|p| *p != dir) {
            std::fs::create_dir_all(sub).map_err(|source| WriteError {
                path: sub.to_path_buf(),
                source,
            })?;
        }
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

/// Name of the lock file inside a locked directory.
pub const LOCK_FILE: &str = ".lock";

/// Locking an output directory failed.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process holds the lock: another run is writing this directory.
    #[error(
        "`{}` is in use by another mountopt run (it holds `{}`); wait for that run to end or choose another directory",
        dir.display(),
        lock.display()
    )]
    Busy {
        /// The directory.
        dir: PathBuf,
        /// Its lock file.
        lock: PathBuf,
    },
    /// The directory or its lock file could not be created, opened or locked.
    #[error("locking `{}`", path.display())]
    Io {
        /// The directory or lock file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
}

/// An advisory lock on a directory, held until dropped (see the module docs).
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
    dir: PathBuf,
    created_dir: bool,
}

impl DirLock {
    /// Lock `dir` (created with its parents if missing) through `dir/.lock`, without
    /// waiting: [`LockError::Busy`] if another process holds it.
    pub fn acquire(dir: &Path) -> Result<Self, LockError> {
        let path = dir.join(LOCK_FILE);
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| LockError::Io { path, source }
        };
        let created_dir = !dir.exists();
        // A holder removes the file before it unlocks: a lock taken on a file that is no
        // longer (or no more this one) at `path` is worthless, so open and lock again.
        for _ in 0..100 {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
            let file = match OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
            {
                Ok(f) => f,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(io(&path)(e)),
            };
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    return Err(LockError::Busy {
                        dir: dir.to_path_buf(),
                        lock: path,
                    })
                }
                Err(TryLockError::Error(e)) => return Err(io(&path)(e)),
            }
            if is_same_file(&file, &path) {
                return Ok(Self {
                    file,
                    path,
                    dir: dir.to_path_buf(),
                    created_dir,
                });
            }
        }
        Err(io(&path)(std::io::Error::other(
            "the lock file keeps being replaced",
        )))
    }

    /// The locked directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Removed while still locked (see `acquire`), then unlocked by closing the file.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
        if self.created_dir {
            // Only succeeds if the run wrote nothing into it.
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

/// Whether the open `file` is the file now at `path`.
#[cfg(unix)]
fn is_same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether the open `file` is the file now at `path` (not checked off Unix).
#[cfg(not(unix))]
fn is_same_file(_file: &File, path: &Path) -> bool {
    path.exists()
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
    fn a_locked_directory_refuses_a_second_lock_and_is_left_clean() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("run");
        let held = DirLock::acquire(&d).unwrap();
        assert!(d.join(LOCK_FILE).is_file());
        // flock locks belong to the open file, so a second open in this process conflicts.
        let err = DirLock::acquire(&d).unwrap_err();
        assert!(matches!(err, LockError::Busy { .. }), "{err}");
        assert!(err.to_string().contains("in use by another mountopt run"));
        drop(held);
        // The directory it created and left empty is gone; a new lock works.
        assert!(!d.exists());
        std::fs::create_dir(&d).unwrap();
        std::fs::write(d.join("keep.txt"), "x").unwrap();
        let again = DirLock::acquire(&d).unwrap();
        drop(again);
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "only keep.txt");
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
