//! One module per subcommand. Each exposes `Args` (clap) and `run(args) -> anyhow::Result<()>`.

pub mod compare;
pub mod config;
pub mod dct;
pub mod dct_view;
pub mod evolve;
pub mod replay;
pub mod report;
pub mod simulate;
pub mod slurm;
pub mod stats;
pub mod status;

/// Exit code for an error: a run stopped by a signal after checkpointing exits with
/// [`scope::EXIT_CHECKPOINTED`] so that schedulers can requeue it; everything else exits 1.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<scope::Interrupted>().is_some() {
        scope::EXIT_CHECKPOINTED
    } else {
        1
    }
}
