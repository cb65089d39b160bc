//! `scope adapt`: recovery after damage by Intelligent Trial and Error over a gait map.

use std::path::PathBuf;

use anyhow::{Context, bail};
use scope::adapt::{self, AdaptOptions, AdaptTrial, GaitMap};
use scope::io::write_atomic;
use scope_evo::IteConfig;

/// Arguments of `scope adapt`.
#[derive(clap::Args)]
pub struct Args {
    /// A finished gait map: the folder of a MAP-Elites run (archive.json, best.json).
    #[arg(long, value_name = "RUN_DIR")]
    pub archive: PathBuf,
    /// A damaged leg, LEG=KIND with KIND unpowered, locked, missing or shortened[:FRACTION]
    /// (default fraction 0.5); repeatable, e.g. --damage RM=missing --damage LA=shortened.
    #[arg(long, value_name = "LEG=KIND", required = true)]
    pub damage: Vec<String>,
    /// The most trials of the search (and of the random baseline).
    #[arg(long, default_value_t = 20)]
    pub max_trials: usize,
    /// Exploration weight κ of the upper confidence bound μ + κσ (Cully et al.: 0.05).
    #[arg(long, default_value_t = 0.05)]
    pub kappa: f64,
    /// Stop once a trial reaches this fraction of the best predicted (Cully et al.: 0.9).
    #[arg(long, default_value_t = 0.9)]
    pub alpha: f64,
    /// Matérn-5/2 length scale over the descriptors (Cully et al.: 0.4).
    #[arg(long, default_value_t = 0.4)]
    pub length_scale: f64,
    /// Seed of the random baseline and the from-scratch run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The from-scratch baseline's evaluations as a multiple of --max-trials (0: skip it).
    #[arg(long, default_value_t = 100)]
    pub scratch_factor: u64,
    /// Threads for the baselines' trials (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Folder for adapt.json, trials.csv and the from-scratch run (scratch/).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `scope adapt`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let map = GaitMap::read(&args.archive)
        .with_context(|| format!("--archive {}", args.archive.display()))?;
    let damage = args
        .damage
        .iter()
        .map(|d| adapt::parse_damage(d).map_err(anyhow::Error::msg))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let ite = IteConfig {
        length_scale: args.length_scale,
        kappa: args.kappa,
        alpha: args.alpha,
        max_trials: args.max_trials,
        ..IteConfig::default()
    };
    if args.max_trials == 0 {
        bail!("--max-trials = 0: allowed at least 1");
    }
    let opts = AdaptOptions {
        damage,
        ite,
        seed: args.seed,
        scratch_factor: args.scratch_factor,
        jobs: super::jobs(args.jobs)?,
    };
    std::fs::create_dir_all(&args.out).with_context(|| format!("--out {}", args.out.display()))?;
    eprintln!(
        "adapting a map of {} elites to {} ({} trials at most)",
        map.archive.elites.len(),
        args.damage.join(" "),
        args.max_trials
    );
    let mut on_trial = |t: &AdaptTrial| {
        eprintln!(
            "trial {:>2}: cell {:>6}  map {:6.2} m  predicted {:6.2} ± {:.2} m  walked {:6.2} m",
            t.trial, t.cell, t.map_fitness, t.predicted, t.predicted_sd, t.distance
        );
    };
    let scratch = args.out.join("scratch");
    if opts.scratch_factor > 0 {
        eprintln!(
            "then the baselines: the map's best, as many random elites, and the GA from scratch ({} evaluations -> {})",
            opts.scratch_factor * args.max_trials as u64,
            scratch.display()
        );
    }
    let rep = adapt::adapt(&map, &opts, &scratch, &mut on_trial).context("scope adapt")?;
    let json = serde_json::to_string_pretty(&rep)?;
    write_atomic(&args.out.join("adapt.json"), format!("{json}\n").as_bytes())?;
    let mut csv = csv::Writer::from_writer(Vec::new());
    for t in &rep.trials {
        csv.serialize(CsvTrial::from(t))?;
    }
    write_atomic(&args.out.join("trials.csv"), &csv.into_inner()?)?;
    println!("{}", summary(&rep));
    Ok(())
}

/// One row of `trials.csv` (the descriptor as one `;`-joined field).
#[derive(serde::Serialize)]
struct CsvTrial {
    trial: usize,
    cell: usize,
    descriptor: String,
    map_fitness: f64,
    predicted: f64,
    predicted_sd: f64,
    distance: f64,
}

impl From<&AdaptTrial> for CsvTrial {
    fn from(t: &AdaptTrial) -> Self {
        CsvTrial {
            trial: t.trial,
            cell: t.cell,
            descriptor: t
                .descriptor
                .iter()
                .map(|d| format!("{d:.4}"))
                .collect::<Vec<_>>()
                .join(";"),
            map_fitness: t.map_fitness,
            predicted: t.predicted,
            predicted_sd: t.predicted_sd,
            distance: t.distance,
        }
    }
}

fn summary(r: &adapt::AdaptReport) -> String {
    let mut s = format!(
        "intelligent trial and error: {:.3} m after {} trials (best at trial {}, cell {}; stop: {})\n",
        r.best_distance,
        r.trials.len(),
        r.trials_to_best,
        r.best_cell,
        serde_json::to_value(r.stop)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    );
    s += &format!(
        "(a) the map's best gait, unadapted: {:.3} m (it walked {:.3} m undamaged)\n",
        r.map_best.best_distance, r.map_best_undamaged
    );
    s += &format!(
        "(b) {} random elites: {:.3} m (best at trial {})",
        r.random.trials, r.random.best_distance, r.random.trials_to_best
    );
    if let Some(c) = &r.scratch {
        s += &format!(
            "\n(c) the GA from scratch, {} evaluations: {:.3} m",
            c.trials, c.best_distance
        );
    }
    s
}
