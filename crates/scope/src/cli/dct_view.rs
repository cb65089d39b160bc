//! `scope dct-view` (not implemented yet).

/// Arguments of `scope dct-view`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `scope dct-view`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`scope dct-view` is not implemented yet")
}
