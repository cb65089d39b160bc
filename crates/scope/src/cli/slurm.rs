//! `scope slurm` (not implemented yet).

/// Arguments of `scope slurm`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope slurm`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope slurm` is not implemented yet")
}
