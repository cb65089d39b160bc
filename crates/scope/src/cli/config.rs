//! `scope config` (not implemented yet).

/// Subcommands of `scope config`.
#[derive(clap::Subcommand)]
pub enum Command {}

/// Runs `scope config`.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {}
}
