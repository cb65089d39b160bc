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
            print!("{}", omitted_conventions(&cfg.sim));
            Ok(())
        }
    }
}

/// The comment `config show` ends with: the release-convention switches left out of the TOML
/// because they hold their defaults (they are not written, so existing configs keep their text
/// and hash), with their choices, so a reader of the printout still sees that they exist.
fn omitted_conventions(sim: &scope_sim::SimConfig) -> String {
    let d = scope_sim::SimConfig::default();
    let rows = [
        (
            sim.coxa_sign == d.coxa_sign,
            "coxa_sign = \"mirrored\"",
            "\"mirrored\" | \"release\"",
        ),
        (
            sim.history_layout == d.history_layout,
            "history_layout = \"fifty\"",
            "\"fifty\" | \"release\"",
        ),
        (
            sim.window == d.window,
            "window = \"trial\"",
            "\"trial\" | \"handover\"",
        ),
    ];
    let mut out = String::new();
    for (omitted, line, choices) in rows {
        if omitted {
            if out.is_empty() {
                out.push_str("\n# [sim] defaults not written above (docs/physics.md, \"The release's conventions\"):\n");
            }
            out.push_str(&format!("#   {line:<26} # {choices}\n"));
        }
    }
    out
}
