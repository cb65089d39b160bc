//! `scope evolve`: one evolutionary run, resumable.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use scope::config::Method;
use scope::evolve::{self, EvolveError, Outcome, RunOptions};

use super::ConfigArgs;

/// Arguments of `scope evolve`.
#[derive(clap::Args)]
pub struct Args {
    /// The input kind (run.method): `scope` (the 2D DCT block), `raw` (every raw input), or
    /// any of dct3, open-loop, noise-inputs, random-projection, pca, haar, weight-dct, conv
    /// (docs/inputs.md).
    #[arg(long)]
    pub method: Option<String>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// The run folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from the folder's checkpoint (a finished run is left as it is).
    #[arg(long)]
    pub resume: bool,
    /// Overwrite a run already in the folder.
    #[arg(long)]
    pub force: bool,
    /// Threads for a gait map's batches (optimizer.algorithm = "map-elites"; default: every
    /// core). The other optimisers evaluate in order on one thread. Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// Runs `scope evolve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut cfg = args.config.resolve()?;
    if let Some(m) = &args.method {
        cfg.run.method = Method::parse(m)?;
    }
    let jobs = super::jobs(args.jobs)?;
    let stop = super::stop_flag()?;
    let total = cfg.run.generations;
    let every = cfg.run.checkpoint_every;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] gen {pos}/{len} {msg} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(format!("{} seed {}", cfg.run.method, cfg.run.seed));
    let started = std::time::Instant::now();
    let mut first_evals: Option<u64> = None;
    let mut observer = |b: &evolve::BatchInfo| {
        let base = *first_evals.get_or_insert(b.evaluations - b.batch_evaluations);
        let rate = (b.evaluations - base) as f64 / started.elapsed().as_secs_f64().max(1e-9);
        // The run's own count: a budget in evaluations sets the generations at resolve time.
        bar.set_length(b.generations);
        bar.set_position(b.generation);
        let msg = format!(
            "{rate:.0} evals/s  best {:.2} m  mean {:.2} m",
            b.best_so_far, b.batch_mean
        );
        // Without a terminal (a cluster log, a pipe) the bar is hidden: log a line at every
        // checkpoint interval instead.
        if bar.is_hidden() && b.generation.is_multiple_of(every) {
            eprintln!("gen {}/{}  {msg}", b.generation, b.generations);
        }
        bar.set_message(msg);
    };
    let result = evolve::run(
        &cfg,
        &args.out,
        RunOptions {
            resume: args.resume,
            force: args.force,
            stop,
            observer: Some(&mut observer),
            jobs,
        },
    );
    bar.finish_and_clear();
    match result {
        Ok(outcome) => {
            let s = outcome.summary();
            if matches!(outcome, Outcome::Finished(_))
                && let Some(p) =
                    scope::map_table::convert_run(&args.out).context("archive.parquet")?
            {
                eprintln!("wrote {}", p.display());
            }
            let what = match outcome {
                Outcome::Finished(_) => "finished",
                Outcome::AlreadyFinished(_) => "already finished",
            };
            eprintln!(
                "{} seed {}: {what}: {} generations, final mean {:.3} m, best {:.3} m, {:.0} evals/s, {} sim faults -> {}",
                s.method,
                s.seed,
                s.generations_done,
                s.final_mean,
                s.best_so_far,
                s.timing.evals_per_s,
                s.sim_faults,
                args.out.display()
            );
            Ok(())
        }
        Err(EvolveError::Interrupted(i)) => Err(anyhow::Error::new(i)),
        Err(e) => Err(e).context("scope evolve"),
    }
}
