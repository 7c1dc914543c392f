//! Reading an input file within a size limit.
//!
//! [`read_bounded`] checks the file type before opening (a directory, a FIFO, a character
//! or block device such as `/dev/zero` or `/dev/urandom`, a socket is refused with a
//! message naming the path and what it is), opens without blocking (a FIFO swapped in
//! after the check does not hang the process), checks the type again on the open file,
//! and reads at most `limit + 1` bytes, so a file that grows while it is read cannot
//! exhaust memory either.

use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest result table (CSV written by `simulate`, `run` or `sweep`) read back by
/// `plot`, `metrics` and `merge`: 1 GiB.
pub const MAX_TABLE_BYTES: u64 = 1 << 30;

/// Why a file could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// Opening or reading failed (no such file, permission denied, ...).
    Io {
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The path is not a regular file.
    NotRegular {
        /// The path.
        path: PathBuf,
        /// What it is: "a directory", "a FIFO (named pipe)", "a character device", ...
        kind: &'static str,
    },
    /// The file is larger than the limit.
    TooLarge {
        /// The path.
        path: PathBuf,
        /// The limit (bytes).
        limit: u64,
        /// The file's size where known (bytes); else more than `limit`.
        size: Option<u64>,
    },
}

impl ReadError {
    /// The path concerned.
    pub fn path(&self) -> &Path {
        match self {
            ReadError::Io { path, .. }
            | ReadError::NotRegular { path, .. }
            | ReadError::TooLarge { path, .. } => path,
        }
    }

    /// The reason without the path (for messages that give the place separately).
    pub fn reason(&self) -> String {
        match self {
            ReadError::Io { source, .. } => source.to_string(),
            ReadError::NotRegular { kind, .. } => {
                format!("it is {kind}, not a regular file")
            }
            ReadError::TooLarge { limit, size, .. } => {
                let size = match size {
                    Some(s) => format!("{:.1} MB", *s as f64 / 1e6),
                    None => format!("more than {:.1} MB", *limit as f64 / 1e6),
                };
                format!("the file is {size}; the limit is {}", fmt_limit(*limit))
            }
        }
    }
}

/// A limit in bytes as "16 MB" / "1024 MB" (binary megabytes, as the limits are set).
fn fmt_limit(limit: u64) -> String {
    if limit >= 1 << 20 && limit % (1 << 20) == 0 {
        format!("{} MB", limit >> 20)
    } else {
        format!("{limit} bytes")
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path().display(), self.reason())
    }
}

/// The I/O error of [`ReadError::Io`] is part of the message, so it is not also given as
/// the source (a chain printer would repeat it).
impl std::error::Error for ReadError {}

/// What a file type is, for messages; `None` for a regular file.
fn not_regular(ft: std::fs::FileType) -> Option<&'static str> {
    if ft.is_file() {
        return None;
    }
    if ft.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if ft.is_char_device() {
            return Some("a character device");
        }
        if ft.is_block_device() {
            return Some("a block device");
        }
        if ft.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// Open for reading without blocking on a FIFO (O_NONBLOCK has no effect on regular
/// files).
fn open(path: &Path) -> std::io::Result<std::fs::File> {
    let mut o = std::fs::OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NONBLOCK);
    }
    o.open(path)
}

/// The bytes of the regular file `path`, at most `limit` of them (see the
/// [module docs](self)).
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let check = |meta: &std::fs::Metadata| -> Result<(), ReadError> {
        if let Some(kind) = not_regular(meta.file_type()) {
            return Err(ReadError::NotRegular {
                path: path.to_path_buf(),
                kind,
            });
        }
        if meta.len() > limit {
            return Err(ReadError::TooLarge {
                path: path.to_path_buf(),
                limit,
                size: Some(meta.len()),
            });
        }
        Ok(())
    };
    check(&std::fs::metadata(path).map_err(io)?)?;
    let f = open(path).map_err(io)?;
    let meta = f.metadata().map_err(io)?;
    check(&meta)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    f.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            limit,
            size: None,
        });
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text; a file that is not UTF-8 is an
/// [`std::io::ErrorKind::InvalidData`] [`ReadError::Io`] naming the byte offset.
pub fn read_text_bounded(path: &Path, limit: u64) -> Result<String, ReadError> {
    let bytes = read_bounded(path, limit)?;
    String::from_utf8(bytes).map_err(|e| ReadError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (binary data?) at byte {}",
                e.utf8_error().valid_up_to()
            ),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_file_reads_whole_within_the_limit() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        std::fs::write(&p, b"hello").unwrap();
        assert_eq!(read_bounded(&p, 5).unwrap(), b"hello");
        let e = read_bounded(&p, 4).unwrap_err();
        assert!(
            matches!(e, ReadError::TooLarge { size: Some(5), .. }),
            "{e}"
        );
    }

    #[test]
    fn directories_and_devices_are_refused_by_type() {
        let d = tempfile::tempdir().unwrap();
        let e = read_bounded(d.path(), 100).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        #[cfg(unix)]
        for dev in ["/dev/zero", "/dev/urandom", "/dev/null"] {
            let e = read_bounded(Path::new(dev), 100).unwrap_err();
            assert!(
                e.to_string() == format!("{dev}: it is a character device, not a regular file"),
                "{e}"
            );
        }
        let e = read_bounded(&d.path().join("none"), 100).unwrap_err();
        assert!(matches!(e, ReadError::Io { .. }));
        assert!(e
            .to_string()
            .starts_with(&d.path().join("none").display().to_string()));
    }
}
