//! `scope stats` (not implemented yet).

/// Subcommands of `scope stats`.
#[derive(clap::Subcommand)]
pub enum Command {}

/// Runs `scope stats`.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {}
}
