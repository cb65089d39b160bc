//! `scope status` (not implemented yet).

/// Arguments of `scope status`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope status`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope status` is not implemented yet")
}
