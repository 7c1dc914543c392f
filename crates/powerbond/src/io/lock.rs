//! Locking an output folder, so that two processes never write into one (two sweeps
//! into the same `--out` would tear each other's files).
//!
//! [`FolderLock::acquire`] takes an exclusive advisory lock on the folder itself,
//! [`FolderLock::acquire_named`] on a named lock file in the folder, without waiting.
//! The lock is the operating system's (`flock`, Unix only: elsewhere the lock file is
//! written but nothing is excluded), so it is released when the process ends, however
//! it ends, and a lock file left behind by a killed process does not block the next run.
//! A lock file holds the process id of its holder, for the message.

use std::fmt;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file's name inside a folder locked by [`FolderLock::acquire`] where a folder
/// cannot be locked itself (not Unix).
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

/// Take an exclusive lock on `file` without waiting: `Ok(true)` taken, `Ok(false)` held
/// by another open file (another process).
#[cfg(unix)]
fn try_lock(file: &std::fs::File) -> std::io::Result<bool> {
    use rustix::fs::{flock, FlockOperation};
    match flock(file, FlockOperation::NonBlockingLockExclusive) {
        Ok(()) => Ok(true),
        Err(e) if e == rustix::io::Errno::WOULDBLOCK => Ok(false),
        Err(e) => Err(e.into()),
    }
}

#[cfg(unix)]
fn unlock(file: &std::fs::File) {
    let _ = rustix::fs::flock(file, rustix::fs::FlockOperation::Unlock);
}

/// Without `flock`: the lock file's existence is not a lock; no exclusion is promised.
#[cfg(not(unix))]
fn try_lock(_file: &std::fs::File) -> std::io::Result<bool> {
    Ok(true)
}

#[cfg(not(unix))]
fn unlock(_file: &std::fs::File) {}

impl FolderLock {
    /// Lock the folder `dir` (which must exist), or say who holds it.
    pub fn acquire(dir: &Path) -> Result<FolderLock, LockError> {
        #[cfg(unix)]
        {
            // the folder's own descriptor: no file is added to the folder
            let file = std::fs::File::open(dir).map_err(|source| LockError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
            match try_lock(&file) {
                Ok(true) => Ok(FolderLock {
                    file,
                    path: dir.to_path_buf(),
                }),
                Ok(false) => Err(LockError::InUse {
                    dir: dir.to_path_buf(),
                    pid: None,
                }),
                Err(source) => Err(LockError::Io {
                    path: dir.to_path_buf(),
                    source,
                }),
            }
        }
        #[cfg(not(unix))]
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
        match try_lock(&file) {
            Ok(true) => {}
            Ok(false) => {
                let mut s = String::new();
                let _ = file.read_to_string(&mut s);
                return Err(LockError::InUse {
                    dir: dir.to_path_buf(),
                    pid: s.trim().parse().ok(),
                });
            }
            Err(e) => return Err(io(e)),
        }
        // Best effort: the holder's pid, for the message of a second process.
        let _ = file.set_len(0);
        let _ = file.rewind();
        let _ = writeln!(file, "{}", std::process::id());
        let _ = file.flush();
        Ok(FolderLock { file, path })
    }

    /// The lock file (the folder itself for [`FolderLock::acquire`] on Unix).
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        unlock(&self.file);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_a_folder_is_refused_until_the_first_is_dropped() {
        let d = tempfile::tempdir().unwrap();
        let a = FolderLock::acquire_named(d.path(), ".t.lock").unwrap();
        let e = FolderLock::acquire_named(d.path(), ".t.lock").unwrap_err();
        assert!(
            matches!(&e, LockError::InUse { pid: Some(p), .. } if *p == std::process::id()),
            "{e}"
        );
        assert!(e
            .to_string()
            .contains("in use by another powerbond process"));
        // another name is another lock
        let b = FolderLock::acquire_named(d.path(), ".u.lock").unwrap();
        drop((a, b));
        FolderLock::acquire_named(d.path(), ".t.lock").unwrap();
        // the folder itself
        let f = FolderLock::acquire(d.path()).unwrap();
        assert!(FolderLock::acquire(d.path()).is_err());
        drop(f);
        FolderLock::acquire(d.path()).unwrap();
        #[cfg(unix)]
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            2,
            "only .t.lock and .u.lock"
        );
    }
}
