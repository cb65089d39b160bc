//! `scope export`: every evaluation of a run folder, arm folder or run tree as one tidy Parquet
//! or CSV table.

use std::path::PathBuf;

use anyhow::Context;
use scope::export::{self, Format};

/// Arguments of `scope export`.
#[derive(clap::Args)]
pub struct Args {
    /// A run folder (`scope evolve --out DIR`), an arm folder (DIR/run-<i>/) or a run tree
    /// (DIR/<arm>/run-<i>/, as `scope compare` and `scope experiment run` write it);
    /// unfinished runs are exported with their rows so far.
    dir: PathBuf,
    /// The table to write (atomically): one row per evaluation, columns arm, run, seed,
    /// generation, individual, evaluation, fitness, then the other columns of
    /// evaluations.csv.
    #[arg(long)]
    out: PathBuf,
    /// parquet or csv; by default from the extension of --out (.parquet or .csv).
    #[arg(long)]
    format: Option<Format>,
}

/// Runs `scope export`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let format = match args.format {
        Some(f) => f,
        None => Format::from_extension(&args.out)?,
    };
    let s = export::export(&args.dir, &args.out, format)
        .with_context(|| format!("scope export {}", args.dir.display()))?;
    for k in &s.skipped {
        eprintln!("warning: skipped {}: {}", k.path.display(), k.reason);
    }
    for n in &s.notes {
        eprintln!("warning: {n}");
    }
    println!(
        "wrote {} ({}): {} rows from {} runs of {}, {} columns",
        s.out.display(),
        s.format,
        s.rows,
        s.runs,
        super::count(s.arms, "arm"),
        export::FIXED_COLUMNS.len() + s.extra_columns.len()
    );
    Ok(())
}
