//! `scope replay` (not implemented yet).

/// Arguments of `scope replay`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope replay`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope replay` is not implemented yet")
}
