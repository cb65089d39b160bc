//! # scope-run
//!
//! The run engine of scope: what turns a config into an evolved controller and a run folder.
//! Below it: compression ([`scope_dct`]), optimisers ([`scope_evo`]) and the robot world
//! ([`scope_sim`]); above it: the `scope` crate's command line, statistics, plots and file
//! formats, none of which the engine imports.
//!
//! Data flows one way: config ([`config`]) → pose history ([`scope_sim`]) → input encoder
//! ([`inputs`]) → policy ([`policy`]) → gait and physics ([`scope_sim`]) → fitness → optimiser
//! ([`scope_evo`]) → the run loop and its folder ([`evolve`]) → experiments of many runs
//! ([`experiment`], [`compare`]).
//!
//! The rooms:
//! - [`config`]: the plain schema (parse, layers, hash, field checks); [`setup`]: a config
//!   resolved once for its robot ([`RunSetup`]), which everything below takes.
//! - [`inputs`] (one file per encoder) and [`policy`] (one file per head).
//! - [`eval`]: the one door to the robot ([`Evaluator`], in order; [`par_evaluate`] for
//!   independent trials), over [`pool`], the one work pool.
//! - [`evolve`]: the executor (ask → evaluate → tell → observers → checkpoint);
//!   [`run_folder`]: the records it writes; [`run_lock`]: one writer per folder; [`io`]:
//!   atomic writes; [`error`]: why a run could not be done.
//! - [`experiment`]: plans of arms × runs, their folder and queue; [`compare`]: its two-arm case.
//! - [`robustness`]: evolved genomes × a suite of conditions (`scope evaluate`), resumable.

pub mod adapt;
pub mod alternative;
pub mod compare;
pub mod config;
pub mod error;
pub mod eval;
pub mod evolve;
pub mod experiment;
pub mod inputs;
pub mod io;
pub mod policy;
pub mod pool;
pub mod robustness;
pub mod run_folder;
pub mod run_lock;
pub mod setup;

pub use alternative::Alternative;
pub use eval::{Eval, Evaluator, Watch, par_evaluate, par_evaluate_watched};
pub use setup::RunSetup;

/// Exit code of a run that was asked to stop by a signal (SIGINT, SIGTERM, SIGUSR1) and wrote a
/// checkpoint first; `--resume` continues it. 75 is `EX_TEMPFAIL` from sysexits.h.
pub const EXIT_CHECKPOINTED: i32 = 75;

/// The error returned when a run stopped on a signal after writing its checkpoint.
#[derive(Debug, thiserror::Error)]
#[error("interrupted by {signal}; checkpoint written to {checkpoint}; continue with --resume")]
pub struct Interrupted {
    /// Name of the signal that stopped the run.
    pub signal: String,
    /// Where the checkpoint was written.
    pub checkpoint: String,
}
