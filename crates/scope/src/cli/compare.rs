//! `scope compare` (not implemented yet).

/// Arguments of `scope compare`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope compare`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope compare` is not implemented yet")
}
