//! `scope config`: show resolved configurations.

use super::ConfigArgs;

/// Subcommands of `scope config`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Print the resolved config (defaults, then preset or file, then flags) as TOML.
    Show(ConfigArgs),
}

/// Runs `scope config`.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Show(args) => {
            let cfg = args.resolve()?;
            print!("{}", cfg.to_toml());
            Ok(())
        }
    }
}
