//! `scope simulate` (not implemented yet).

/// Arguments of `scope simulate`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope simulate`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope simulate` is not implemented yet")
}
