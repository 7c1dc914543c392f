//! Writing output files atomically.
//!
//! An output file is written to a temporary file beside its target (same folder, so the
//! rename cannot cross file systems), named `.NAME.XXXXXX.tmp`, and renamed onto the target
//! only once everything is written and flushed. A failure (a full disk, a file-size limit,
//! an interruption) leaves the target as it was (absent, or the previous complete file)
//! and removes the temporary file; the error names the target and the cause.

use std::fmt;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writing an output file failed.
#[derive(Debug)]
pub struct WriteError {
    /// The file that was to be written.
    pub path: PathBuf,
    /// What went wrong.
    pub source: std::io::Error,
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "writing {}: {}", self.path.display(), self.source)
    }
}

/// The I/O error is part of the message, so it is not also given as the source (a chain
/// printer such as `anyhow`'s `{:#}` would repeat it).
impl std::error::Error for WriteError {}

/// An output file being written: a buffered temporary file beside the target, renamed
/// onto it by [`AtomicFile::commit`]. Dropped without a commit, the temporary file is
/// removed and the target is untouched.
///
/// A target that is a symbolic link is written through it (the temporary file goes beside
/// the file the link points to, the link stays). A target that exists and is not a regular
/// file (a device such as `/dev/null` or `/dev/full`, a FIFO, a terminal) cannot be
/// replaced by a rename: it is written directly, and its write errors are reported as
/// for any file.
pub struct AtomicFile {
    tmp: Sink,
    path: PathBuf,
}

/// Where the bytes of an [`AtomicFile`] go.
enum Sink {
    /// A temporary file beside the target.
    Temp(BufWriter<tempfile::NamedTempFile>),
    /// The target itself (a device or a FIFO).
    Direct(BufWriter<std::fs::File>),
}

impl AtomicFile {
    /// Start writing `path` (its folder must exist).
    pub fn create(path: &Path) -> Result<AtomicFile, WriteError> {
        let err = |source| WriteError {
            path: path.to_path_buf(),
            source,
        };
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.is_empty() {
            return Err(err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a file name",
            )));
        }
        if path.is_dir() {
            return Err(err(std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "it is a directory",
            )));
        }
        if let Ok(meta) = std::fs::metadata(path) {
            if !meta.is_file() {
                // a device or a FIFO: renaming onto it would replace the node itself
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(err)?;
                return Ok(AtomicFile {
                    tmp: Sink::Direct(BufWriter::with_capacity(1 << 16, f)),
                    path: path.to_path_buf(),
                });
            }
        }
        let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
        let real = match is_link {
            // write the file the link points to, keep the link
            true => std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
            false => path.to_path_buf(),
        };
        let (dir, name) = match is_link {
            true => (
                real.parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| PathBuf::from(".")),
                real.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or(name),
            ),
            false => (dir.to_path_buf(), name),
        };
        let prefix = format!(".{name}.");
        let mut b = tempfile::Builder::new();
        b.prefix(&prefix).suffix(".tmp");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // the usual mode of a new file (the umask applies), not tempfile's 0600
            b.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = b.tempfile_in(&dir).map_err(err)?;
        Ok(AtomicFile {
            tmp: Sink::Temp(BufWriter::with_capacity(1 << 16, tmp)),
            path: real,
        })
    }

    /// The target path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flush and rename onto the target.
    pub fn commit(self) -> Result<(), WriteError> {
        let path = self.path;
        let err = |source| WriteError {
            path: path.clone(),
            source,
        };
        match self.tmp {
            Sink::Temp(b) => {
                let tmp = b.into_inner().map_err(|e| err(e.into_error()))?;
                tmp.persist(&path).map_err(|e| err(e.error))?;
            }
            Sink::Direct(b) => {
                b.into_inner().map_err(|e| err(e.into_error()))?;
            }
        }
        Ok(())
    }

    /// Wrap an error of a write into this file as a [`WriteError`] naming it.
    pub fn error(&self, source: std::io::Error) -> WriteError {
        WriteError {
            path: self.path.clone(),
            source,
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.tmp {
            Sink::Temp(b) => b.write(buf),
            Sink::Direct(b) => b.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match &mut self.tmp {
            Sink::Temp(b) => b.write_all(buf),
            Sink::Direct(b) => b.write_all(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.tmp {
            Sink::Temp(b) => b.flush(),
            Sink::Direct(b) => b.flush(),
        }
    }
}

/// Write `path` atomically with `body` (see the [module docs](self)).
pub fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let mut f = AtomicFile::create(path)?;
    if let Err(e) = body(&mut f) {
        return Err(f.error(e));
    }
    f.commit()
}

/// Write `bytes` to `path` atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_appears_only_when_complete() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.csv");
        std::fs::write(&p, "old\n").unwrap();
        let e = write_atomic(&p, |w| {
            w.write_all(b"new, but")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), format!("writing {}: disk full", p.display()));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old\n");
        // no temporary file is left
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
        write_bytes(&p, b"new\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new\n");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn the_cause_is_printed_once() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("no-such-folder").join("out.csv");
        let e = write_bytes(&p, b"x").unwrap_err();
        let chain = crate::error::chain(&e);
        let cause = std::fs::File::open(d.path().join("no-such-folder"))
            .unwrap_err()
            .to_string();
        assert_eq!(chain.matches(&cause).count(), 1, "{chain}");
        assert!(chain.contains(&p.display().to_string()), "{chain}");
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_written_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        // /dev/null takes the bytes and stays a device
        write_bytes(Path::new("/dev/null"), b"rows\n").unwrap();
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        // /dev/full refuses them: an error naming it, and it stays a device
        if let Ok(m) = std::fs::metadata("/dev/full") {
            if m.file_type().is_char_device() {
                let e = write_bytes(Path::new("/dev/full"), &[b'x'; 1 << 17]).unwrap_err();
                assert!(e.to_string().starts_with("writing /dev/full: "), "{e}");
                assert!(std::fs::metadata("/dev/full")
                    .unwrap()
                    .file_type()
                    .is_char_device());
            }
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_link_is_written_through() {
        let d = tempfile::tempdir().unwrap();
        let real = d.path().join("real.csv");
        let link = d.path().join("link.csv");
        std::fs::write(&real, "old\n").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_bytes(&link, b"new\n").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new\n");
    }

    #[test]
    fn a_directory_is_not_a_target() {
        let d = tempfile::tempdir().unwrap();
        let e = write_bytes(d.path(), b"x").unwrap_err();
        assert!(e.to_string().contains("directory"), "{e}");
    }
}
