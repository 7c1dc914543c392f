//! Locking an output folder, so that two processes never write into one (two sweeps
//! into the same `--out` would tear each other's files).
//!
//! [`FolderLock::acquire`] creates (or opens) the file `.powerbond.lock` in the folder and
//! takes an exclusive advisory lock on it without waiting; the lock is the operating
//! system's (`flock` on Unix), so it is released when the process ends, however it ends,
//! and a lock file left behind by a killed process does not block the next run. The lock
//! file holds the process id of its holder, for the message.

use std::fmt;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file's name inside a locked folder.
pub const LOCK_FILE: &str = ".powerbond.lock";

/// An exclusive lock on an output folder, held until dropped.
#[derive(Debug)]
pub struct FolderLock {
    file: std::fs::File,
    path: PathBuf,
}

/// Why a folder could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds the lock.
    InUse {
        /// The folder.
        dir: PathBuf,
        /// The holder's process id, if its lock file says.
        pid: Option<u32>,
    },
    /// The lock file could not be created or locked.
    Io {
        /// The lock file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
}

impl fmt::Display for LockError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LockError::InUse { dir, pid } => write!(
                f,
                "the output folder {} is in use by another powerbond process{}: wait for it to finish or choose another output folder",
                dir.display(),
                pid.map(|p| format!(" (process {p})")).unwrap_or_default()
            ),
            LockError::Io { path, source } => {
                write!(f, "locking {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for LockError {}

impl FolderLock {
    /// Lock the folder `dir` (which must exist), or say who holds it.
    pub fn acquire(dir: &Path) -> Result<FolderLock, LockError> {
        FolderLock::acquire_named(dir, LOCK_FILE)
    }

    /// Lock one set of outputs in `dir` with the lock file `name` (a sweep shard locks
    /// `.sweep-shard-I-of-N.csv.lock`, so the shards of one sweep may share a folder
    /// while two processes writing the same table may not).
    pub fn acquire_named(dir: &Path, name: &str) -> Result<FolderLock, LockError> {
        let path = dir.join(name);
        let io = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut s = String::new();
                let _ = file.read_to_string(&mut s);
                return Err(LockError::InUse {
                    dir: dir.to_path_buf(),
                    pid: s.trim().parse().ok(),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        // Best effort: the holder's pid, for the message of a second process.
        let _ = file.set_len(0);
        let _ = file.rewind();
        let _ = writeln!(file, "{}", std::process::id());
        let _ = file.flush();
        Ok(FolderLock { file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_a_folder_is_refused_until_the_first_is_dropped() {
        let d = tempfile::tempdir().unwrap();
        let a = FolderLock::acquire(d.path()).unwrap();
        let e = FolderLock::acquire(d.path()).unwrap_err();
        assert!(
            matches!(&e, LockError::InUse { pid: Some(p), .. } if *p == std::process::id()),
            "{e}"
        );
        assert!(e
            .to_string()
            .contains("in use by another powerbond process"));
        drop(a);
        FolderLock::acquire(d.path()).unwrap();
    }
}
