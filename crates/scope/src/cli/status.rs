//! `scope status DIR`: runs finished / running / interrupted / failed / not started per method.

use std::path::PathBuf;

use scope::status;

/// Arguments of `scope status`.
#[derive(clap::Args)]
pub struct Args {
    /// A tree of runs (`scope compare --out` or `scope slurm --out`).
    pub dir: PathBuf,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// List every run, not only those that are running, interrupted, failed or unreadable.
    #[arg(long)]
    pub all: bool,
}

/// Runs `scope status`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let tree = status::scan(&args.dir)?;
    if args.json {
        print!("{}", status::render_json(&tree));
    } else {
        print!("{}", status::render_table(&tree, args.all));
    }
    Ok(())
}
