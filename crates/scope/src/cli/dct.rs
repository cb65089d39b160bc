//! `scope dct` (not implemented yet).

/// Arguments of `scope dct`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope dct`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope dct` is not implemented yet")
}
