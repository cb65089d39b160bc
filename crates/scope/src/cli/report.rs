//! `scope report` (not implemented yet).

/// Arguments of `scope report`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope report`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope report` is not implemented yet")
}
