//! One writer per run folder: an exclusive advisory lock on `DIR/.lock`.
//!
//! Two processes writing one run folder (two `scope evolve --resume` on the same `--out`, a
//! Slurm task requeued while the old one still runs) would interleave their rows in
//! `evaluations.csv` and overwrite each other's checkpoints. [`RunLock::acquire`] takes a
//! non-blocking exclusive `flock(2)` lock on `DIR/.lock` (through `std::fs::File::try_lock`)
//! and writes `host pid` of the holder into it, so the loser's error names who has the folder.
//!
//! The kernel drops the lock when the holder's file is closed: when the [`RunLock`] is dropped,
//! and also when the process dies in any way, SIGKILL and out-of-memory kills included. So a
//! stale `.lock` file is harmless: it is left in place, and the next acquirer locks it again
//! and overwrites the holder line.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Name of the lock file inside a run folder.
pub const LOCK_FILE: &str = ".lock";

/// Why a run folder could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another process (or another [`RunLock`] in this one) holds the lock.
    #[error(
        "run folder {dir} is in use by {holder} (lock file {lock}); wait for it to finish or \
         stop it"
    )]
    InUse {
        /// The run folder.
        dir: String,
        /// Who holds it, from the lock file: `pid 123 on host h`.
        holder: String,
        /// The lock file.
        lock: String,
    },
    /// The lock file could not be opened, locked or written.
    #[error("cannot lock run folder {dir} (lock file {lock}): {source}")]
    Io {
        /// The run folder.
        dir: String,
        /// The lock file.
        lock: String,
        /// The underlying error (e.g. a file system without `flock` support).
        source: std::io::Error,
    },
}

/// An exclusive lock on a run folder, held for as long as this value lives.
#[derive(Debug)]
pub struct RunLock {
    /// Kept open: closing it is what releases the lock.
    _file: File,
    path: PathBuf,
}

impl RunLock {
    /// Takes the exclusive lock on `dir/.lock` without waiting, creating the file if needed
    /// (`dir` must exist), and records `host pid` of this process in it.
    ///
    /// Fails with [`LockError::InUse`], naming the holder's pid and host, if another open lock
    /// file (in any process, this one included) holds the lock.
    pub fn acquire(dir: &Path) -> Result<RunLock, LockError> {
        let path = dir.join(LOCK_FILE);
        let io = |source| LockError::Io {
            dir: dir.display().to_string(),
            lock: path.display().to_string(),
            source,
        };
        // No truncation on open: the file may belong to a live holder whose line we must
        // still be able to read. Written in place, never by `write_atomic`: a rename would put
        // a new, unlocked inode where the next acquirer looks.
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                return Err(LockError::InUse {
                    dir: dir.display().to_string(),
                    holder: read_holder(&path),
                    lock: path.display().to_string(),
                });
            }
            Err(fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        file.set_len(0).map_err(io)?;
        file.write_all(format!("{} {}\n", crate::io::host_name(), std::process::id()).as_bytes())
            .map_err(io)?;
        Ok(RunLock { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// `pid P on host H` from the lock file's `H P` line. The holder writes its line just after
/// locking, so an empty file is retried briefly before giving up on naming it.
fn read_holder(path: &Path) -> String {
    for attempt in 0..10 {
        if let Ok(text) = fs::read_to_string(path) {
            let mut parts = text.split_whitespace();
            if let (Some(host), Some(pid)) = (parts.next(), parts.next()) {
                return format!("pid {pid} on host {host}");
            }
        }
        if attempt < 9 {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    "another process (which has not recorded its pid)".into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_acquire_fails_naming_the_holder_and_drop_releases() {
        let dir = tempfile::tempdir().unwrap();
        let first = RunLock::acquire(dir.path()).unwrap();
        let content = fs::read_to_string(first.path()).unwrap();
        let pid = std::process::id().to_string();
        assert_eq!(content, format!("{} {pid}\n", crate::io::host_name()));

        let err = RunLock::acquire(dir.path()).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, LockError::InUse { .. }), "{msg}");
        let want = format!(
            "run folder {} is in use by pid {pid} on host {} (lock file {}); wait for it to \
             finish or stop it",
            dir.path().display(),
            crate::io::host_name(),
            dir.path().join(LOCK_FILE).display()
        );
        assert_eq!(msg, want);

        drop(first);
        let again = RunLock::acquire(dir.path()).unwrap();
        // The file stays (harmless) and now names the new holder.
        assert!(again.path().exists());
        drop(again);
        assert!(dir.path().join(LOCK_FILE).exists());
    }

    #[test]
    fn stale_holder_line_is_overwritten() {
        let dir = tempfile::tempdir().unwrap();
        // What a SIGKILLed holder leaves behind: its line, but no lock.
        fs::write(
            dir.path().join(LOCK_FILE),
            "some-old-host 999999 and a long tail\n",
        )
        .unwrap();
        let lock = RunLock::acquire(dir.path()).unwrap();
        let content = fs::read_to_string(lock.path()).unwrap();
        assert_eq!(
            content,
            format!("{} {}\n", crate::io::host_name(), std::process::id())
        );
    }

    #[test]
    fn missing_folder_is_an_io_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("nope");
        let err = RunLock::acquire(&missing).unwrap_err();
        assert!(matches!(err, LockError::Io { .. }));
        assert!(err.to_string().contains("nope"), "{err}");
    }
}
