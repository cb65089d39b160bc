//! Why a run could not be done: the engine's error, from a bad config to a full disk.

use std::path::Path;

use crate::Interrupted;
use crate::config::ConfigError;

/// Why a run could not be done.
#[derive(Debug, thiserror::Error)]
pub enum EvolveError {
    /// The config is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The run folder already holds something this command would overwrite.
    #[error("{dir}: {why}")]
    Folder {
        /// The run folder.
        dir: String,
        /// What is there and what to do about it.
        why: String,
    },
    /// The checkpoint cannot be used.
    #[error("{path}: {why}")]
    Checkpoint {
        /// The checkpoint file.
        path: String,
        /// What is wrong with it.
        why: String,
    },
    /// The simulator could not be built or restored.
    #[error("simulator: {0}")]
    Sim(String),
    /// The GA rejected a call (a bug or a corrupt state).
    #[error("GA: {0}")]
    Ga(String),
    /// Reading or writing a run file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Stopped on a signal after writing a checkpoint.
    #[error(transparent)]
    Interrupted(#[from] Interrupted),
    /// The run folder could not be locked: another process is writing it, or the lock file
    /// could not be opened or locked.
    #[error(transparent)]
    Lock(#[from] crate::run_lock::LockError),
}

/// Maps an I/O error on `path` to [`EvolveError::Io`].
pub fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> EvolveError + '_ {
    move |source| EvolveError::Io {
        path: path.display().to_string(),
        source,
    }
}
