//! # scope
//!
//! Experiments of the SCOPE study (O'Connor et al., 2025): evolve a linear policy on the
//! low-frequency 2D DCT-II coefficients of a hexapod's pose history, and compare it with the same
//! steady-state GA on the raw inputs.
//!
//! Data flows one way: pose history ([`scope_sim`]) → compression ([`scope_dct`]) → policy
//! ([`policy`]) → gait and physics ([`scope_sim`]) → fitness → evolution ([`scope_evo`]) →
//! report. Everything up to the run loop is the run engine, [`scope_run`]; this crate adds the
//! command line, the statistics, the report and plots, and the file formats (export, import,
//! Slurm).

pub mod dct_view;
pub mod export;
pub mod import_authors;
pub mod map_table;
pub mod matrix;
pub mod physics_check;
pub mod plots;
pub mod replay;
pub mod report;
pub mod robustness_report;
pub mod slurm;
pub mod stats;
pub mod status;
pub mod template;

// The run engine lives in `scope-run`; its modules are re-exported so that `scope::config`,
// `scope::evolve` and the rest keep their paths.
pub use scope_run::{
    EXIT_CHECKPOINTED, Eval, Evaluator, Interrupted, RunSetup, adapt, compare, config, error, eval,
    evolve, experiment, inputs, io, par_evaluate, policy, pool, robustness, run_folder, run_lock,
    setup,
};
