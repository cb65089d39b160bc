//! Experiments with any number of arms: a plan ([`plan`]: a base config, arms as overlays,
//! seeds shared across arms), its folder ([`folder`]: what ran, so that re-running resumes and
//! a changed arm is refused) and the work queue ([`queue`]). `scope compare` is the two-arm
//! case; `scope report` reads the tree; `scope experiment slurm` runs the same runs as a job
//! array (the `scope` crate's `slurm` module).
//!
//! The tree: `DIR/experiment.toml`, `DIR/<arm>/arm.toml`, `DIR/<arm>/run-<i>/` (a `scope
//! evolve` run folder, docs/design.md).

pub mod folder;
pub mod plan;
pub mod queue;

pub use folder::{ARM_FILE, EXPERIMENT_FILE, FolderError, Recorded, prepare, read_recorded};
pub use plan::{
    Arm, ArmTable, ExperimentFile, ExperimentPlan, ExperimentTable, Overrides, PlanError, RunId,
    check_arm_name, run_seed,
};
pub use queue::{Observer, QueueOutcome, Silent, run_all};
