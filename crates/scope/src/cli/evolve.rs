//! `scope evolve` (not implemented yet).

/// Arguments of `scope evolve`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope evolve`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope evolve` is not implemented yet")
}
